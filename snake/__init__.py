"""omnisnake: simulator of the omnidirectional snake robot of Ye, Ma, Li and Wang (2004).

Importing the package sets ``MUJOCO_GL=egl`` when it is unset, the one place this default is made: mujoco fixes
its rendering backend at its first import, and EGL renders headless (Mesa's llvmpipe without a GPU). A value
the user set wins.
"""

import os as _os
import sys as _sys

MUJOCO_IMPORTED_WITHOUT_GL = "mujoco" in _sys.modules and "MUJOCO_GL" not in _os.environ
"""True when mujoco was imported before snake with MUJOCO_GL unset (its renderer then needs a display)."""

_os.environ.setdefault("MUJOCO_GL", "egl")

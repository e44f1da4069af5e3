"""Compatibility of dm_control 1.0.50 with the installed mujoco: drop size-table entries of fields mujoco lacks.

dm_control builds its named indexers (``physics.named.model``, ``physics.named.data``) from a size table
generated against the MuJoCo headers it was released with, ``dm_control.mujoco.wrapper.mjbindings.sizes
.array_sizes`` (field -> size names, for ``mjmodel`` and ``mjdata``), and calls ``getattr(struct, field)`` on
every entry when a ``Physics`` is built. dm_control 1.0.50's table lists seven MjModel fields and two MjData
fields of deformable bodies (flex: ``flex_vertedge``, ``flexvert_J``, ...) that mujoco 4.0.1 no longer has,
so every ``dm_control.mujoco.Physics`` fails with ``AttributeError: 'MjModel' object has no attribute
'flex_vertedge'``. :func:`apply` removes from the table exactly the entries whose field the installed mujoco's
``MjModel`` / ``MjData`` lacks, and nothing else; the snake has no flex, so nothing it uses is lost.

``snake.env`` calls :func:`apply` once on import, before any ``Physics`` exists. Delete this module once a
dm_control release's table matches the mujoco in requirements.lock (``removed_fields()`` is then empty after
``apply``, and tests/test_env.py says so). docs/env.md has the evidence.
"""

from __future__ import annotations

import mujoco
from dm_control.mujoco.wrapper.mjbindings import sizes

__all__ = ["apply", "removed_fields", "missing_fields"]

_STRUCTS = ("mjmodel", "mjdata")
_removed: dict[str, tuple[str, ...]] = {"mjmodel": (), "mjdata": ()}


def _probe() -> dict[str, object]:
    """An empty model and its data: the installed mujoco's MjModel and MjData attributes."""
    model = mujoco.MjModel.from_xml_string("<mujoco/>")
    return {"mjmodel": model, "mjdata": mujoco.MjData(model)}


def missing_fields() -> dict[str, tuple[str, ...]]:
    """Per struct ("mjmodel", "mjdata"), the fields in dm_control's size table that mujoco lacks now."""
    probe = _probe()
    return {s: tuple(f for f in sizes.array_sizes[s] if not hasattr(probe[s], f)) for s in _STRUCTS}


def apply() -> dict[str, tuple[str, ...]]:
    """Remove the size-table entries of fields the installed mujoco lacks (idempotent). Returns every field
    removed so far, per struct."""
    for struct, fields in missing_fields().items():
        for name in fields:
            del sizes.array_sizes[struct][name]
        if fields:
            _removed[struct] = _removed[struct] + fields
    return removed_fields()


def removed_fields() -> dict[str, tuple[str, ...]]:
    """The fields :func:`apply` has removed in this process, per struct."""
    return dict(_removed)

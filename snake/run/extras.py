"""Optional dependencies: which package each extra of pyproject.toml brings, and the one-line error a command
that needs a missing one raises (the CLI prints it and exits 2).

``EXTRAS`` mirrors ``[project.optional-dependencies]`` of pyproject.toml (a test holds the two equal); a command
that needs an extra calls :func:`require` first, and the CLI turns any other ``ModuleNotFoundError`` of such a
package into the same :class:`MissingExtra` line.
"""

from __future__ import annotations

import importlib.util

__all__ = ["EXTRAS", "MissingExtra", "require", "extra_of", "missing_extra"]

#: extra name -> the import names of its packages (pyproject.toml's [project.optional-dependencies])
EXTRAS: dict[str, tuple[str, ...]] = {
    "test": ("pytest", "hypothesis", "xdist"),
    "sweep": ("ray",),
    "env": ("dm_control", "dm_env"),
}


class MissingExtra(ImportError):
    """A command needs a package of an extra that is not installed; the message is one line with the
    ``pip install`` that brings it."""


def extra_of(module: str) -> str | None:
    """The extra whose packages include the top-level package of ``module`` (None: not an optional one)."""
    top = module.split(".")[0]
    return next((extra for extra, packages in EXTRAS.items() if top in packages), None)


def missing_extra(module: str, what: str) -> MissingExtra:
    """The error for ``what`` (a command) needing ``module`` of its extra."""
    extra = extra_of(module)
    install = f'pip install "omnisnake[{extra}]"' if extra else f"pip install {module.split('.')[0]}"
    return MissingExtra(f"{what} needs {module.split('.')[0]}, which is not installed: {install}")


def require(module: str, what: str) -> None:
    """MissingExtra (one line: what to install) unless ``module`` can be imported; ``what`` names the command,
    for example ``python -m snake sweep``."""
    try:
        found = importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a parent package missing, or a module whose __spec__ is None
        found = False
    if not found:
        raise missing_extra(module, what)

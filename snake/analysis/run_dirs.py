"""The run directories a table tool reads (``python -m snake limits-table DIR...``, ``lift-table DIR...``)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_dirs_argument", "checked_dirs"]


def add_dirs_argument(parser: argparse.ArgumentParser) -> None:
    """The positional ``dirs``: one or more output directories of ``python -m snake run``."""
    parser.add_argument("dirs", nargs="+", type=Path, help="output directories of `python -m snake run`")


def checked_dirs(dirs: list[Path]) -> list[Path]:
    """``dirs`` where each holds a config.json; ValueError naming the first that does not."""
    missing = [d for d in dirs if not (d / "config.json").exists()]
    if missing:
        raise ValueError(f"{missing[0]}/config.json not found: is it the output directory of `python -m snake run`?")
    return list(dirs)

"""Entry point shared by the per-figure scripts: ``python -m snake.scenarios.fig9 [run options]`` runs the
scenario on both backends with videos into ``renders/fig9/`` (the same as
``python -m snake run fig9 --backend both --out renders/fig9 --force``; extra options are passed on)."""

from __future__ import annotations

import sys

from snake.cli import main as cli_main

__all__ = ["run_figure"]


def run_figure(name: str) -> None:
    argv = ["run", name, "--backend", "both", "--out", f"renders/{name}", "--force", *sys.argv[1:]]
    print("python -m snake " + " ".join(argv), file=sys.stderr)
    sys.exit(cli_main(argv))

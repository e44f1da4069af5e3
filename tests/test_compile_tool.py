"""`python -m snake compile`: every path it compiles exists and runs, and bad options are one line."""

import subprocess
import sys

import pytest

from snake.tools import compile as compile_tool


@pytest.mark.parametrize("path", compile_tool.PATHS, ids=lambda p: p.label.replace(" ", "-"))
def test_every_compiled_path_runs(path):
    assert compile_tool.compile_path(path) > 0.0


def test_bad_jobs_is_one_line_and_exit_2():
    done = subprocess.run([sys.executable, "-m", "snake", "compile", "--jobs", "0"], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "--jobs" in done.stderr

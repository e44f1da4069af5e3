"""Progress lines on stderr: ``--quiet`` silences every one of them (run, compare, convergence; the sweep's are
in tests/test_sweep.py), and a failing command's one error line starts on a line of its own after them, on a
terminal (the bar redrawn in place) and off one (a line every 10 %)."""

from __future__ import annotations

import io
import re
import signal
import sys
from pathlib import Path

import pytest

from snake.cli import main

BAR_LINE = re.compile(r"[^:]+: \d+%")  # a progress line off a terminal: "fig8 kinematic: 40%"

RAISES = '''
import numpy as np


class Raises:
    def compute(self, s):
        if s.t > 0.05:
            raise KeyError("boom")
        return np.zeros(2 * s.phi.size)
'''


@pytest.fixture(autouse=True)
def sigterm_back():
    previous = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, previous)


def stderr_of(argv: list[str], capfd) -> tuple[int, str]:
    capfd.readouterr()
    status = main(argv)
    return status, capfd.readouterr().err


def test_quiet_silences_the_progress_of_run_compare_and_convergence(tmp_path: Path, capfd) -> None:
    out = str(tmp_path / "out")
    run = ["run", "fig8", "--duration", "0.1", "--backend", "both", "--no-video", "--out", out]
    status, err = stderr_of([*run, "--quiet"], capfd)
    assert (status, err) == (0, "")
    status, err = stderr_of([*run, "--force"], capfd)  # without --quiet: the progress this test silences
    lines = err.splitlines()
    assert status == 0 and "fig8 kinematic: 100%" in lines and "fig8 mujoco: 100%" in lines, err
    assert all(BAR_LINE.fullmatch(line) for line in lines), err
    for command in (["compare", out, "--convergence"], ["convergence", out]):
        status, err = stderr_of([*command, "--quiet"], capfd)
        assert (status, err) == (0, "")
        status, err = stderr_of(command, capfd)
        assert status == 0 and "fig8 mujoco dt=0.001: 100%" in err.splitlines(), err


def failing_run(tmp_path: Path, *extra: str) -> list[str]:
    (tmp_path / "bad_laws.py").write_text(RAISES)
    path = tmp_path / "bad.toml"
    path.write_text('base = "fig8"\nduration = 0.2\n[controller]\nlaw = "bad_laws.py:Raises"\n')
    return ["run", str(path), "--backend", "kinematic", "--no-video", "--out", str(tmp_path / "out"), *extra]


def test_a_failing_run_prints_its_error_on_a_line_of_its_own_after_the_progress(tmp_path: Path, capfd) -> None:
    status, err = stderr_of(failing_run(tmp_path), capfd)
    lines = err.splitlines()
    assert status == 3 and err.endswith("\n")
    assert lines[-1].startswith("error: bad on kinematic stopped: "), err
    assert lines[:-1] and all(BAR_LINE.fullmatch(line) for line in lines[:-1]), err  # progress, then the error
    status, err = stderr_of(failing_run(tmp_path, "--quiet", "--force"), capfd)
    assert status == 3 and len(err.splitlines()) == 1 and err.startswith("error: "), err


class Terminal(io.StringIO):
    """A stderr that says it is a terminal: the progress bar is redrawn in place with carriage returns."""

    def isatty(self) -> bool:
        return True


def test_on_a_terminal_the_bar_is_ended_before_the_error(tmp_path: Path, monkeypatch) -> None:
    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    assert main(failing_run(tmp_path)) == 3
    text = terminal.getvalue()
    assert "\r" in text and "[" in text  # the bar was drawn
    bar, _, error = text.rpartition("\n" + "error: ")
    assert bar and "\n" not in bar.rstrip(" ") and error.endswith("\n") and "\n" not in error[:-1], repr(text)
    # the bar's last state, on the line the error follows, says the run stopped rather than finished
    assert re.search(r"\rbad kinematic: stopped after [\d.]+ s *$", bar), repr(text)


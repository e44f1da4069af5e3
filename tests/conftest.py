"""Shared fixtures."""

import os

import mujoco
import numpy as np
import pytest

import snake  # noqa: F401  (first: sets the MUJOCO_GL default before any test module imports mujoco)


@pytest.fixture(scope="session")
def gl() -> None:
    """Skip a render test when no OpenGL context can be made, unless OMNISNAKE_REQUIRE_GL=1 (CI sets it):
    then it fails, so CI really renders."""
    from snake.render import video

    reason = video.gl_unavailable_reason()
    if reason is not None:
        if os.environ.get("OMNISNAKE_REQUIRE_GL") == "1":
            pytest.fail(f"OMNISNAKE_REQUIRE_GL=1 but {reason}")
        pytest.skip(f"{reason} (OMNISNAKE_REQUIRE_GL=1 turns this skip into a failure)")


def _run_noise_without_warning(model: mujoco.MjModel) -> None:
    """Menagerie's model test: 1 s of seeded uniform random ctrl in ctrlrange, new each step; no MuJoCo
    warning of any kind and a finite state at the end."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2004)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    for _ in range(round(1.0 / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    for kind in mujoco.mjtWarning.__members__.values():
        if kind != mujoco.mjtWarning.mjNWARNING:
            assert data.warning[int(kind)].number == 0, kind
    assert np.all(np.isfinite(data.qpos))


@pytest.fixture(scope="session")
def noise_test():
    """The menagerie noise check as a function of a compiled model (shared by the model tests)."""
    return _run_noise_without_warning


@pytest.fixture
def cli_in_process(capfd, monkeypatch):
    """``python -m snake ARGS`` run in this process (``snake.cli.main``, which the module entry point calls and
    whose status it exits with): ``run(*args, env=None, cwd=None)`` returns the subprocess.CompletedProcess a new
    interpreter would give (exit status, stdout and stderr captured at the file descriptors, argparse's
    SystemExit included), without the ~5 s of a new interpreter importing MuJoCo and loading the JIT cache. For
    checks of what a command does; each command and each exit status keeps a test in a real process. The SIGTERM
    handler main installs is put back afterwards."""
    import signal
    import subprocess

    from snake.cli import main

    previous = signal.getsignal(signal.SIGTERM)

    def run(*args: str, env: dict | None = None, cwd=None) -> subprocess.CompletedProcess:
        capfd.readouterr()
        with monkeypatch.context() as patch:
            for key, value in (env or {}).items():
                patch.setenv(key, value)
            if cwd is not None:
                patch.chdir(cwd)
            try:
                status = main([str(a) for a in args])
            except SystemExit as exc:  # argparse's usage errors
                status = exc.code if isinstance(exc.code, int) else 1
        out, err = capfd.readouterr()
        return subprocess.CompletedProcess(["python", "-m", "snake", *map(str, args)], status, out, err)

    yield run
    signal.signal(signal.SIGTERM, previous)

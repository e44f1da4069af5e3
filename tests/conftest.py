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

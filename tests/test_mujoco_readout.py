"""The MuJoCo readout inverts the pose: right after ``reset`` a MuJoCo backend reports, through ``state()``,
the planar state that ``qpos_for_planar_state`` posed it in (heading, every relative angle, every world roll
with its sign), for random states of both layouts.

The settle of ``reset`` (physics with the joints held, MujocoSettings.settle_time) moves the snake by contact
forces, so after it the pose is no longer exactly the one set; with settle_time = 0 reset poses, runs
mj_forward and reads, so the state read back must equal the state set to rounding. That isolates the readout
(frames -> heading, phi, rho) from the physics."""

import numpy as np
import pytest

from snake.backends.base import PlanarState
from snake.backends.mujoco_backend import MujocoBackend, MujocoSettings
from snake.model.params import ModelParams

# qpos -> quaternions -> xmat -> atan2: a handful of roundings of angles <= a few rad, ~1e-15 each, and the
# chained decoupling of eq. (1)-(3) in between; 1e-9 rad (and m) is far below any error a wrong sign or a
# wrong frame makes (>= 1e-2 at these states).
READBACK_TOL = 1e-9
N_STATES = 8


@pytest.fixture(scope="module", params=["chain", "shell"])
def backend(request):
    params = ModelParams(n_units=6, half_length=0.05, roll_radius=0.1, layout=request.param)
    return MujocoBackend(params=params, control_dt=0.01, settings=MujocoSettings(settle_time=0.0))


def random_states(seed, n):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        omega = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])
        phi = rng.uniform(-1.1, 1.1, n)  # inside the decoupling's domain |phi| < pi/2
        rho = rng.uniform(-3.0, 3.0, n) * rng.choice([-1.0, 1.0], n)  # both signs, up to ~ +-pi
        yield PlanarState(omega, phi, rho)


def test_eq1_eq5_state_read_back_after_reset_equals_the_posed_state(backend):
    for state in random_states(21, backend.n):
        backend.reset(state)
        got = backend.state()
        np.testing.assert_allclose(got.omega, state.omega, atol=READBACK_TOL, err_msg="head x, y, heading")
        np.testing.assert_allclose(got.phi, state.phi, atol=READBACK_TOL, err_msg="relative joint angles")
        np.testing.assert_allclose(got.gamma, state.gamma, atol=READBACK_TOL, err_msg="world rolls")


def test_read_back_state_is_a_copy(backend):
    state = next(random_states(22, backend.n))
    backend.reset(state)
    first = backend.state()
    first.gamma[:] = 99.0
    first.omega[:] = 99.0
    np.testing.assert_allclose(backend.state().gamma, state.gamma, atol=READBACK_TOL)

"""The sinus-lifting law (controllers/sinus_lifting.py) and the lifted units on both backends.

The law's rows are checked against an independent build of eq. (7') (snake.core.lifted's reduced matrices), its
planar limit against the compiled planar grouped law, and the runs against what the log fields promise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.base import Geometry
from controllers.grouped import group_of_units, grouped_u
from controllers.base import common_parameters, SolveSettings
from controllers.python_law import LawFailed, LawInput
from controllers.registry import make_controller
from controllers.sinus_lifting import SinusLifting, SinusLiftingOptions, cosine_ramp, tent_starts
from snake.core.kinematics import constraint_matrices
from snake.core.lifted import reduced_constraint_matrices, reduced_drive_matrix
from snake.core.targets import LineTarget
from snake.run.runner import make_backend, model_params_for
from snake.run.simulate import simulate
from snake.scenarios import get_scenario
from snake.scenarios.catalog import ControllerSpec

GEOMETRY = Geometry(n_units=9, half_length=0.05, roll_radius=0.1)
GROUPS = ((1, 4, 7), (2, 5, 8), (3, 6, 9))


def test_tents_lift_everything_between_the_motion_units():
    # docs/sinus-lifting.md, "Tents": the table of which units each grouping lifts
    assert tent_starts(9, np.array([0, 3, 6])) == (1, 4, 7)
    assert tent_starts(9, np.array([1, 4, 7])) == (2, 5, 8)  # unit 1 (0-based 0) stays grounded, 9 a cantilever
    assert tent_starts(9, np.array([2, 5, 8])) == (0, 3, 6)
    # a gap of 3: one tent and a grounded single unit (units 2, 3 up, 4 down); a gap of 5: two tents, one between
    assert tent_starts(8, np.array([0, 4, 7])) == (1, 5)
    assert tent_starts(10, np.array([0, 6, 9])) == (1, 4, 7)


def test_cosine_ramp_ends_flat_and_its_rate_is_the_derivative():
    e0, e1, t0, T = 0.02, 0.12, 1.0, 0.3
    assert cosine_ramp(0.9, t0, T, e0, e1) == (e0, 0.0)
    assert cosine_ramp(1.31, t0, T, e0, e1) == (e1, 0.0)
    h = 1e-6
    for t in np.linspace(1.01, 1.29, 7):
        e, rate = cosine_ramp(t, t0, T, e0, e1)
        fd = (cosine_ramp(t + h, t0, T, e0, e1)[0] - cosine_ramp(t - h, t0, T, e0, e1)[0]) / (2 * h)
        assert abs(rate - fd) < 1e-8  # central difference of a smooth ramp: O(h^2) ~ 1e-12, rounding ~1e-10
    assert cosine_ramp(t0 + T / 2, t0, T, e0, e1)[0] == pytest.approx((e0 + e1) / 2, abs=1e-15)


def _law_input(law: SinusLifting, t: float, omega, phi, gamma, v) -> LawInput:
    """What controllers.python_law gives the law at (t, state), built here from the law's own lift(t)."""
    from snake.core.lifted import constraint_matrices_lifted

    got = law.lift(t)
    n = phi.size
    if got is None:
        A, B = constraint_matrices(omega, phi, GEOMETRY.half_length)
        L = lift = rate = lifted = None
    else:
        lift, rate, lifted = got
        A, B, L = constraint_matrices_lifted(omega, phi, lift, GEOMETRY.half_length)
    return LawInput(t=t, omega=omega, omega_d=omega, omegadot_d=v, v=v, phi=phi, gamma=gamma, A=A, B=B,
                    R=GEOMETRY.roll_radius, l=GEOMETRY.half_length, K=np.ones(3), target=LineTarget(), L=L,
                    lift=lift, lift_rate=rate, lifted=None if got is None else lifted)


@pytest.mark.parametrize("seed", range(6))
def test_every_grounded_row_of_eq_7_prime_holds_while_tents_rise(seed):
    """A_G v = D_G u + L_G liftdot on the grounded rows, with the matrices of snake.core.lifted built apart from
    the law (reduced_constraint_matrices); 1e-12: the rows are O(0.1 m) sums of a few products."""
    rng = np.random.default_rng(seed)
    n = 9
    law = SinusLifting(groups=GROUPS, shape_gain=0.05 * seed)
    law.validate(GEOMETRY)
    omega = np.array([rng.normal(), rng.normal(), rng.uniform(-np.pi, np.pi)])
    phi = rng.uniform(-0.6, 0.6, n)
    gamma = rng.uniform(-3, 3, n)
    law.reset(_law_input(law, 0.0, omega, phi, gamma, np.zeros(3)))
    law.motion_group = seed % 3
    law._start("lift", 1.0, 0.0)  # noqa: SLF001  (a ramp half-way up: lifts and lift rates both non-zero)
    t = 1.0 + 0.4 * law.options.ramp_time
    v = rng.normal(size=3) * np.array([0.1, 0.1, 0.3])
    s = _law_input(law, t, omega, phi, gamma, v)
    assert s.lifted.any() and np.abs(s.lift_rate).max() > 0
    u = law.compute(s)
    A_g, B_g, L_g = reduced_constraint_matrices(omega, phi, s.lift, s.lifted, GEOMETRY.half_length)
    D_g = reduced_drive_matrix(B_g, GEOMETRY.roll_radius, s.lifted)
    np.testing.assert_allclose(D_g @ u + L_g @ s.lift_rate, A_g @ v, atol=1e-12)
    assert np.all(u[n:][s.lifted] == 0.0)  # a lifted unit's roll moves nothing: the law keeps it still
    assert np.all(u[n:][law.motion_rows] == 0.0)  # section 5: the motion group's rolls are still


def test_with_nothing_lifted_and_no_shaping_it_is_the_planar_grouped_law():
    """On the ground the law is section 5's planar law: the compiled grouped kernel's u, to rounding."""
    rng = np.random.default_rng(7)
    law = SinusLifting(groups=GROUPS, shape_gain=0.0)
    law.validate(GEOMETRY)
    omega, phi, gamma = np.array([0.1, -0.2, 2.0]), rng.uniform(-0.5, 0.5, 9), np.zeros(9)
    v = np.array([0.05, -0.02, 0.1])
    s = _law_input(law, 0.0, omega, phi, gamma, v)
    law.reset(s)
    for group in range(3):
        law.motion_group = group
        assert law.lift(0.5) is None  # before lift_delay: on the ground
        common = common_parameters(GEOMETRY, np.ones(3), SolveSettings())
        u_planar = grouped_u(v, s.A, s.B, common, group_of_units(9, GROUPS), group)[0]
        np.testing.assert_allclose(law.compute(s), u_planar, atol=1e-12)  # same solve, other summation order


def test_options_are_checked_with_the_field_named():
    for bad, field in ((dict(threshold=0.0), "threshold"), (dict(lift_angle=0.5), "lift_angle"),
                       (dict(ramp_time=-1.0), "ramp_time"), (dict(lift_delay=math.nan), "lift_delay"),
                       (dict(shape_gain=-0.1), "shape_gain")):
        with pytest.raises(ValueError, match=field):
            SinusLiftingOptions(**bad)
    with pytest.raises(ValueError, match="partition"):
        make_controller("sinus_lifting", geometry=GEOMETRY, groups=((1, 2, 3), (4, 5, 6)))
    with pytest.raises(ValueError, match=r"motion group \(2, 4, 6\) no unit can be lifted"):  # gaps of one unit
        make_controller("sinus_lifting", geometry=Geometry(n_units=6, half_length=0.05, roll_radius=0.1),
                        groups=((1, 3, 5), (2, 4, 6)))


def test_a_lift_of_the_wrong_shape_stops_the_run_with_one_line():
    class BadLift:
        def compute(self, s):
            return np.zeros(2 * s.n)

        def lift(self, t):
            return np.zeros(3), np.zeros(3), np.zeros(3, bool)

    from controllers.law import LawSpec
    from controllers.python_law import PythonLawController

    spec = LawSpec(name="bad", paper="-", options=BadLift, python=BadLift)
    controller = PythonLawController(spec, BadLift(), GEOMETRY, source="BadLift")
    with pytest.raises(LawFailed, match=r"lift returned shapes"):
        controller(0.0, np.zeros(3), np.full(9, 0.1), np.zeros(9))


@pytest.fixture(scope="module")
def ideal_log():
    scenario = get_scenario("sinus_lifting").replace(duration=12.0)
    return simulate(scenario, make_backend("kinematic", scenario), progress=False)


def test_the_ideal_backend_tracks_exactly_while_units_are_lifted(ideal_log):
    log = ideal_log
    # the grounded rows are consistent at every RK4 stage, so once the pipeline's start ramp is over (u at full
    # scale) the head moves at v = omegadot_d - K e exactly and the error decays as e(t1) exp(-K (t - t1))
    # (K = 1 1/s): the analytic solution, to RK4's O(dt^4) relative error (1e-8 at dt = 0.01 s) plus rounding;
    # any slip of the model (a dropped row that mattered, a wrong L term) would show as a far larger deviation
    k1 = int(np.flatnonzero(log["command_ramp"] == 1.0)[0])
    error = (log["omega"] - log["omega_d"])[k1:]
    analytic = error[0] * np.exp(-(log["t"][k1:] - log["t"][k1]))[:, None]
    assert np.abs(error - analytic).max() < 1e-8 * np.abs(error[0]).max() + 1e-12
    assert log["residual"].max() < 1e-9  # |A_G omegadot - y| of eq. (7'), rounding only
    assert not log["damped"].any()
    lifted = log["lifted"]
    assert lifted.shape == log["phi"].shape and lifted.dtype == bool
    assert lifted.any(axis=0).all()  # every unit is lifted at some time
    assert (~lifted).any(axis=0).all()  # and on the ground at some other
    assert len(log["switch_times"]) >= 3  # the roles pass on
    # the lifts are the tents: a lifted unit's elevation is +-e with 0 < e <= lift_angle (+-0.12 when held), a
    # grounded unit's 0
    lam = np.cumsum(log["lift"], axis=1)
    assert np.all(np.abs(lam[~lifted]) < 1e-12)
    assert np.all((np.abs(lam[lifted]) > 0) & (np.abs(lam[lifted]) <= 0.12 + 1e-12))
    assert np.isclose(np.abs(lam[lifted]), 0.12, atol=1e-12).any()


def test_mujoco_lifts_the_tents_off_the_ground_and_loads_the_motion_group():
    scenario = get_scenario("sinus_lifting").replace(duration=4.0)
    model = model_params_for(scenario)
    log = simulate(scenario, make_backend("mujoco", scenario, model), progress=False)
    n = scenario.geometry.n_units
    for name in ("unit_normal_force", "pitch", "lifted", "lift"):
        assert log[name].shape == (log["t"].size, n), name
    F, lifted, t = log["unit_normal_force"], log["lifted"], log["t"]
    weight = units_weight(model)
    flat = t < 0.9  # before the first lift (lift_delay = 1 s)
    assert 0.6 * weight < F[flat].sum(axis=1).mean() <= 1.02 * weight  # the head's supports carry the rest
    lam = np.abs(np.cumsum(log["lift"], axis=1)).max(axis=1)
    held = np.isclose(lam, 0.12, atol=1e-9)  # the tents at full height (the hold phase)
    assert held.sum() > 20
    # the tents are off the ground and the grounded units carry the snake: a lifted unit's rings clear the ground
    # by ~l sin e = 6 mm when the body is still; what touches is the tail tent's last ring as the body rocks
    on_lifted = F[held][lifted[held]]
    assert (on_lifted < 0.5).mean() > 0.8
    assert on_lifted.sum() < 0.15 * F[held].sum()
    grounded = ~lifted[held]
    assert F[held][grounded].mean() > 1.5 * F[flat].mean()
    # the pitch joints realise the lifts within the servo's sag (docs/sinus-lifting.md: <= 16 mrad under load)
    np.testing.assert_allclose(log["pitch"][held], log["lift"][held], atol=0.04)
    assert np.degrees(np.abs(log["tilt"]).max()) < 15.0


def units_weight(model) -> float:
    """Weight [N] of the n units: the subtree of unit 1 (the chain nests each unit in its parent)."""
    from snake.model import names
    from snake.model.builder import build_model

    m, _ = build_model(model)
    return 9.81 * float(m.body_subtreemass[m.body(names.unit_body(0)).id])


def test_the_scenario_is_listed_and_its_lift_is_configurable():
    from snake.scenarios import SCENARIOS

    assert "sinus_lifting" in SCENARIOS
    sc = SCENARIOS["sinus_lifting"]
    assert sc.geometry.n_units == 9 and sc.controller.law == "sinus_lifting"
    changed = sc.replace(controller=ControllerSpec(law="sinus_lifting", options=(("lift_angle", 0.1),)))
    assert changed.make_controller().law.options.lift_angle == 0.1


def test_the_environment_refuses_a_lifting_law_with_one_line():
    import snake.env

    with pytest.raises(ValueError, match="lifts units"):
        snake.env.load(scenario="sinus_lifting")


def test_a_lifting_law_on_the_wheeled_robot_is_refused_before_anything_runs(tmp_path):
    from snake.run.runner import check_inputs

    scenario = get_scenario("sinus_lifting")
    wheeled = model_params_for(scenario, robot="wheeled")
    with pytest.raises(ValueError, match="wheeled robot has none"):
        check_inputs(scenario, ["mujoco"], wheeled, out_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()

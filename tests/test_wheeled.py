"""The snake on passive wheels (ModelParams.robot = "wheeled", snake.model.wheeled) and its two laws: eq. (8)
with D = B (Fig. 7's law) and the serpenoid gait (controllers.serpenoid)."""

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from controllers import LAWS, make_controller
from controllers.base import Geometry
from snake.core.targets import LineTarget
from controllers.serpenoid import SerpenoidGait, serpenoid_angles, serpenoid_rates, steering_offset
from snake.backends.joint_servo import JointServo
from snake.backends.mujoco_backend import MujocoBackend
from snake.core.kinematics import unit_positions
from snake.model import names
from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state
from snake.model.query import unit_weight
from snake.model.wheeled import wheel_half_track
from snake.run.runner import make_backend
from snake.run.simulate import simulate
from snake.scenarios import get_scenario
from snake.scenarios.files import load_scenario_file

WHEELED = ModelParams(robot="wheeled")
N = WHEELED.n_units

# Resting on the floor: MuJoCo's soft contact sinks by the weight over the contact stiffness. With solref
# timeconst tau = 5 ms and dampratio 1 the stiffness per unit mass is k = 1 / (d_max^2 tau^2) (d_max ~ 0.95), so a
# settled body sinks by about g / k = 9.81 * (0.95 * 0.005)^2 = 0.22 mm; 1 mm is the bound on the axis height.
PENETRATION_TOL = 1e-3  # m


@pytest.fixture(scope="module")
def wheeled_model():
    model, _ = build_model(WHEELED)
    return model


def test_model_has_n_yaw_joints_2n_wheel_hinges_and_n_motors(wheeled_model):
    m = wheeled_model
    hinges = [m.joint(j).name for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert sorted(hinges) == sorted([names.yaw_joint(i) for i in range(N)]
                                    + [names.wheel_joint(i, s) for i in range(N) for s in names.WHEEL_SIDES])
    for i in range(N):  # the yaw hinge about the link's local z, the axles about local x
        np.testing.assert_array_equal(m.joint(names.yaw_joint(i)).axis, [0.0, 0.0, 1.0])
        np.testing.assert_allclose(m.jnt_range[m.joint(names.yaw_joint(i)).id], WHEELED.yaw_range)
        for s in names.WHEEL_SIDES:
            np.testing.assert_array_equal(m.joint(names.wheel_joint(i, s)).axis, [1.0, 0.0, 0.0])
            assert m.body(names.wheel_body(i, s)).pos[0] == pytest.approx((2 * s - 1) * wheel_half_track(WHEELED))
    for roll_or_pitch in (names.roll_joint(0), names.pitch_joint(0)):
        with pytest.raises(KeyError):
            m.joint(roll_or_pitch)
    assert m.nu == N
    for i in range(N):
        act = m.actuator(names.yaw_motor(i))
        assert act.trnid[0] == m.joint(names.yaw_joint(i)).id
        np.testing.assert_allclose(act.ctrlrange, [-WHEELED.ctrl_limit, WHEELED.ctrl_limit])
        np.testing.assert_allclose(act.forcerange, [-WHEELED.force_limit, WHEELED.force_limit])
    assert m.nq == 7 + 3 * N  # head freejoint + yaw + two axles per unit


def test_unit_weighs_the_same_on_both_robots():
    # the two wheels carry the mass of the ring: n_rollers * roller_mass, so unit_weight agrees with the omni's
    assert unit_weight(WHEELED) == pytest.approx(unit_weight(ModelParams()), rel=1e-12)


def test_wheels_touch_the_floor_at_rest_and_axes_sit_at_R(wheeled_model):
    m = wheeled_model
    d = mujoco.MjData(m)
    phi = np.array([math.pi / (10 + k) for k in range(N)])
    d.qpos[:] = qpos_for_planar_state(m, WHEELED, [0.0, 0.0, 2 * math.pi / 3], phi, np.zeros(N))
    for _ in range(round(0.5 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    floor = m.geom(names.FLOOR_GEOM).id
    wheel_geoms = {m.geom(names.wheel_geom(i, s)).id for i in range(N) for s in names.WHEEL_SIDES}
    touching = set()
    for c in range(d.ncon):
        g1, g2 = d.contact.geom[c]
        assert floor in (g1, g2)  # nothing but floor contacts (wheels never touch each other)
        touching |= {g1, g2} & wheel_geoms
    assert touching == wheel_geoms
    heights = np.array([d.site(names.unit_centre_site(i)).xpos[2] for i in range(N)])
    np.testing.assert_allclose(heights, WHEELED.roll_radius, atol=PENETRATION_TOL)
    # the pose's unit centres are eq. (4)'s (the planar readout is the omni robot's)
    np.testing.assert_allclose(
        [d.site(names.unit_centre_site(i)).xpos[:2] for i in range(N)],
        unit_positions(np.array([0.0, 0.0, 2 * math.pi / 3]), phi, WHEELED.half_length), atol=2e-3)


def test_servo_drives_yaw_only_and_ignores_roll_rates():
    servo = JointServo(WHEELED, 0.01, 20.0)
    phi = np.linspace(-0.2, 0.3, N)
    servo.reset(phi, np.zeros(N))
    u = np.concatenate([np.full(N, 0.5), np.full(N, 3.0)])  # gammadot = 3 rad/s must be ignored
    ctrl = servo.step(u, phi[:, None])
    assert ctrl.shape == (N, 1)
    np.testing.assert_allclose(ctrl[:, 0], 0.5, rtol=1e-12)  # feed-forward = the joint rate, no position error
    np.testing.assert_array_equal(servo.rho_desired, np.zeros(N))


def test_bad_robot_names_field_and_choices():
    with pytest.raises(ValueError, match=r"ModelParams.robot = 'legged'.*'omni', 'wheeled'"):
        ModelParams(robot="legged")


# --------------------------------------------------------------------------------------------- serpenoid
A_, W_, B_ = 0.35, 1.0, -math.pi / 3
# Central differences of a sine of frequency w with step h err by (w h)^2 / 6 relative: 1e-10 at h = 1e-5 s,
# on top of rounding eps / h ~ 1e-11; 1e-8 covers both.
FD_TOL = 1e-8  # rad/s


def test_serpenoid_curve_is_the_travelling_sine():
    t = 1.7
    phi_d = serpenoid_angles(t, N, A_, W_, B_, offset=0.1)
    expected = [A_ * math.sin(W_ * t + i * B_) + 0.1 for i in range(N)]
    np.testing.assert_allclose(phi_d, expected, rtol=0, atol=1e-15)
    # a travelling wave: joint i + 1 repeats joint i's angle -b/w seconds later
    later = serpenoid_angles(t - B_ / W_, N, A_, W_, B_)
    np.testing.assert_allclose(later[1:], serpenoid_angles(t, N, A_, W_, B_)[:-1], atol=1e-14)


def test_serpenoid_rates_are_the_finite_difference_of_the_curve():
    h = 1e-5
    for t in (0.0, 0.9, 4.2):
        fd = (serpenoid_angles(t + h, N, A_, W_, B_) - serpenoid_angles(t - h, N, A_, W_, B_)) / (2 * h)
        np.testing.assert_allclose(serpenoid_rates(t, N, A_, W_, B_), fd, rtol=0, atol=FD_TOL)


def test_serpenoid_law_is_rate_plus_p_correction_and_never_rolls():
    geometry = Geometry(n_units=N)
    law = make_controller("serpenoid", geometry=geometry, amplitude=A_, frequency=W_, phase_lag=B_,
                          position_gain=5.0, steer_gain=0.0)
    assert LAWS["serpenoid"].python is SerpenoidGait and not law.compiled
    t, omega, phi = 2.3, np.array([0.1, 0.0, math.pi]), np.linspace(0.1, -0.1, N)
    u = law(t, omega, phi, np.zeros(N))
    expected = serpenoid_rates(t, N, A_, W_, B_) + 5.0 * (serpenoid_angles(t, N, A_, W_, B_) - phi)
    np.testing.assert_allclose(u[:N], expected, rtol=1e-14)
    np.testing.assert_array_equal(u[N:], 0.0)


def test_steering_offset_turns_toward_the_look_ahead_point():
    # a straight snake with its head at the origin travelling along +x (body along -x, heading pi)
    omega, phi, l = np.array([0.0, 0.0, math.pi]), np.zeros(N), 0.05
    assert steering_offset(np.array([1.0, 0.0]), omega, phi, l, 0.5, 0.2) == pytest.approx(0.0, abs=1e-15)
    # a point 30 deg to the left: e = +pi/6, c = -k e (a negative offset turns head-first travel left)
    left = np.array([math.cos(math.pi / 6), math.sin(math.pi / 6)])
    assert steering_offset(left, omega, phi, l, 0.5, 0.3) == pytest.approx(-0.5 * math.pi / 6)
    # a point behind on the right: e = pi/6 - pi = -5 pi/6, c = +k 5 pi/6 = 1.31 rad clipped at c_max
    assert steering_offset(-left, omega, phi, l, 0.5, 0.3) == pytest.approx(0.3)


def test_serpenoid_option_errors_name_the_option():
    with pytest.raises(ValueError, match="amplitude"):
        make_controller("serpenoid", geometry=Geometry(n_units=N), amplitude=2.0)
    with pytest.raises(ValueError, match="lookahead"):
        SerpenoidGait(lookahead=-1.0)


def test_a_law_without_kernel_runs_the_python_path_of_the_ideal_loop():
    scenario = load_scenario_file("wheeled_serpenoid.toml").scenario.replace(duration=1.0)
    assert not scenario.make_controller().compiled
    log = simulate(scenario, make_backend("kinematic", scenario), progress=False)
    assert log["t"].size == scenario.n_steps + 1
    np.testing.assert_array_equal(log["u"][:, N:], 0.0)


# ------------------------------------------------------------------------------------- fig7 on the robots
# Stalled: the ideal twin's head speed below 1 % of the target's 0.1 m/s.
STALL_SPEED = 1e-3  # m/s


def _stall_time(log) -> float:
    speed = np.hypot(log["omegadot"][:, 0], log["omegadot"][:, 1])
    moving = np.flatnonzero(speed > STALL_SPEED)
    return float(log["t"][moving[-1] + 1])


def test_eq8_joints_on_the_ideal_wheeled_snake_stalls_at_the_singular_shape():
    scenario = get_scenario("fig7").replace(duration=20.0)
    log = simulate(scenario, make_backend("kinematic", scenario), progress=False)
    t_stall = _stall_time(log)
    after = log["t"] >= t_stall
    assert t_stall < scenario.duration - 2.0
    # det(A^T A) near 0: three orders below its start when it stalls, six at the end (the paper's Fig. 7 ends
    # there), and the joints straight
    assert log["det_ATA"][after].max() < 1e-3 * log["det_ATA"][0]
    assert log["det_ATA"][-1] < 1e-6 * log["det_ATA"][0]
    assert np.abs(log["phi"][after]).max() < 0.01
    # no more progress while the target runs on: the head stays put
    assert np.ptp(log["omega"][after, 0]) < STALL_SPEED * (scenario.duration - t_stall)
    np.testing.assert_array_equal(log["u"][:, N:], 0.0)


@pytest.fixture(scope="module")
def fig7_wheeled():
    scenario = get_scenario("fig7").replace(duration=18.0)
    ideal = simulate(scenario, make_backend("kinematic", scenario), progress=False)
    backend = MujocoBackend(params=WHEELED, control_dt=scenario.control_dt)
    return scenario, ideal, simulate(scenario, backend, progress=False)


# Momentum balance after the stall: the head's supports are frictionless, so the only horizontal external forces
# are the wheels' ground contacts, whose sum along the (straight, -x pointing) body is -sum(axial_force). The
# straight snake moves as one body; M dv/dt = F. The tolerance covers the servo's residual joint motion (the
# position correction of a stopped joint) moving the centre of mass against the head point: 15 %.
MOMENTUM_TOL = 0.15
# Lateral slip of the wheels on a command the no-slip rows admit exactly (eq. (8) with D = B). A disc of half-width
# a meets the floor at its two rim edges; when the link yaws at psidot both edges slide along the link at -+a psidot,
# so both contacts slide, and Coulomb friction of two sliding points carries a lateral load rho mu N only with a
# lateral sliding speed v = a psidot rho / sqrt(1 - rho^2) (docs/paper-notes.md, "Lateral slip of the wheels").
# Bound: RMS slip <= SCRUB_FACTOR a RMS(psidot) per unit, SCRUB_FACTOR = 2 for loads up to rho = 0.89 of the grip
# (measured 0.5-1.5 a psidot). MuJoCo's soft-contact creep of sticking contacts, (1 - d) / d * d_max * tau / 2 * acc /
# impratio ~ 1e-5 s * acc, is nothing at the snake's ~0.1 m/s^2. The slip is the contact point's lateral
# velocity (the log's "slip": the unit centre's minus its rocking R rhodot; gamma is the unit's small roll).
SCRUB_FACTOR = 2.0
PROGRESS_FRACTION = 0.05
# The mechanism's own prediction: slip proportional to a. A quarter of the width gives 0.25 of the slip; the
# loads rho of a narrower wheel differ a little (the snake's motion is the same), so the ratio is allowed 40 %.
WIDTH_RATIO, WIDTH_RATIO_TOL = 0.25, 0.4
def test_fig7_on_wheeled_mujoco_straightens_stops_the_joints_and_coasts(fig7_wheeled):
    scenario, ideal, log = fig7_wheeled
    t_stall = _stall_time(ideal)
    after = log["t"] >= t_stall + 1.0
    # the MuJoCo snake reaches the same singular shape: joints straight, det ~ 0, the law's command gone
    assert log["det_ATA"][after].max() < 1e-3 * log["det_ATA"][0]
    assert np.abs(log["phi"][after]).max() < 0.01
    assert np.abs(log["u_applied"][after]).max() < 0.01
    np.testing.assert_array_equal(log["u_applied"][:, N:], 0.0)
    # up to the stall it went as far as the ideal twin, within 5 % of the path travelled (the servo's lag and the
    # wheels' scrub, below, are a few percent of the motion)
    i_s = int(np.searchsorted(log["t"], t_stall))
    assert abs(log["omega"][i_s, 0] - ideal["omega"][i_s, 0]) < PROGRESS_FRACTION * ideal["omega"][i_s, 0]
    # after it no law drives it: it coasts on its wheels, decelerated by the wheels' drag alone (momentum balance)
    t, x = log["t"][after], log["omega"][after, 0]
    v = np.gradient(x, t)
    mass = sum(float(b) for b in build_model(WHEELED)[0].body_mass)
    impulse = -np.trapezoid(log["axial_force"][after].sum(axis=1), t)
    assert v[-1] < v[0]
    assert mass * (v[-5:].mean() - v[:5].mean()) == pytest.approx(impulse, rel=MOMENTUM_TOL)


def _slip_and_yaw_rate(log) -> tuple[np.ndarray, np.ndarray]:
    """Per unit RMS of the contact point's lateral slip [m/s] and of the link's yaw rate psidot [rad/s], from
    after the start ramp to before the stall (t in 1..12 s)."""
    moving = (log["t"] >= 1.0) & (log["t"] <= 12.0)
    psi = log["omega"][:, 2:3] + np.cumsum(log["phi"], axis=1)
    psidot = np.gradient(psi, log["t"], axis=0)
    return (np.sqrt(np.mean(log["slip"][moving] ** 2, axis=0)), np.sqrt(np.mean(psidot[moving] ** 2, axis=0)))


def test_fig7_wheels_slip_sideways_only_by_their_scrub(fig7_wheeled):
    _, _, log = fig7_wheeled
    slip, psidot = _slip_and_yaw_rate(log)
    bound = SCRUB_FACTOR * WHEELED.wheel_half_width * psidot
    assert np.all(slip <= bound), (slip, bound)
    assert np.abs(log["gamma"]).max() < 0.01  # units stay upright: gamma is the wheeled robot's ~0 roll


def test_wheel_slip_scales_with_the_wheel_width(fig7_wheeled):
    """The scrub mechanism's prediction: the same run on discs of a quarter of the width slips a quarter as much."""
    scenario, _, log = fig7_wheeled
    narrow = replace(WHEELED, wheel_half_width=WHEELED.wheel_half_width / 4)
    narrow_log = simulate(scenario.replace(duration=12.0), MujocoBackend(params=narrow, control_dt=scenario.control_dt),
                          progress=False)
    ratio = np.sqrt(np.mean(_slip_and_yaw_rate(narrow_log)[0] ** 2)) / np.sqrt(np.mean(_slip_and_yaw_rate(log)[0] ** 2))
    assert ratio == pytest.approx(WIDTH_RATIO, rel=WIDTH_RATIO_TOL)


# The serpenoid's commanded wave is not exactly consistent with the n no-slip rows (n = 6 > 3 head rates): the
# ideal twin's least-squares residual |A omegadot - B thetadot| is > 0, the part the wheels cannot follow without
# slipping, and the MuJoCo wheels slip by the order of it plus the servo's lag. Bound: RMS lateral velocity <= 10 %
# of the RMS axial velocity (twice the fig7 allowance: the gait bends every joint all the time), where a snake
# without the wheels' constraint slides sideways at the order of its axial speed.
SERPENOID_LATERAL_FRACTION = 0.1
# Progress: the MuJoCo snake's mean speed along the path >= half the ideal twin's (the slip costs speed, the
# gait is the same).
SERPENOID_SPEED_FRACTION = 0.5


def test_serpenoid_makes_progress_on_mujoco_with_little_lateral_slip():
    scenario, model = load_scenario_file("wheeled_serpenoid.toml").resolve()
    scenario = scenario.replace(duration=20.0)
    assert model.robot == "wheeled"
    ideal = simulate(scenario, make_backend("kinematic", scenario), progress=False)
    log = simulate(scenario, make_backend("mujoco", scenario, model), progress=False)
    ideal_speed = (ideal["omega"][-1, 0] - ideal["omega"][0, 0]) / scenario.duration
    speed = (log["omega"][-1, 0] - log["omega"][0, 0]) / scenario.duration
    assert ideal_speed > 0.0
    assert speed > SERPENOID_SPEED_FRACTION * ideal_speed, (speed, ideal_speed)
    late = log["t"] >= 2.0
    lateral = np.sqrt(np.mean(log["lateral_velocity"][late] ** 2))
    axial = np.sqrt(np.mean(log["axial_velocity"][late] ** 2))
    assert lateral < SERPENOID_LATERAL_FRACTION * axial, (lateral, axial)
    assert ideal["residual"][late].max() > 1e3 * np.finfo(float).eps  # overdetermined: the twin cannot be exact
    np.testing.assert_array_equal(log["u_applied"][:, N:], 0.0)


def test_cli_runs_fig7_wheeled_on_both_backends(tmp_path, cli_in_process):
    """``python -m snake run --robot wheeled`` in this process (snake.cli.main)."""
    out = tmp_path / "run"
    proc = cli_in_process("run", "fig7", "--robot", "wheeled", "--backend", "both", "--duration", "2", "--no-video",
                          "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    from snake.run.runner import load_config

    _, model, _, _ = load_config(out)
    assert model.robot == "wheeled"
    assert (out / "comparison.json").exists()


def test_cli_bad_robot_is_one_line_and_exit_2(tmp_path, cli_in_process):
    proc = cli_in_process("run", "fig7", "--robot", "x", "--duration", "0.1", "--no-video", "--out",
                          str(tmp_path / "bad"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "robot" in lines[0] and "'wheeled'" in lines[0], proc.stderr

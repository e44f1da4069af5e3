"""The head lifted by the pitch joint(s) behind it (controllers.head_lift, docs/sinus-lifting.md "The head over a
step"): the option's checks, the anchored chain of snake.core.lifted against a 3D chain walked joint by joint
from the head, eq. (7') with a lifted head by finite differences, the ideal backend's lifts and exact grounded
rows, and a short MuJoCo run whose head spheres leave the ground by the commanded height."""


import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from controllers.head_lift import HeadLift, HeadLiftController, support_clearance
from snake.core.lifted import (
    constraint_matrices_anchored_kernel,
    constraint_matrices_lifted,
    constraint_matrices_lifted_kernel,
    head_elevation,
    joint_angles_anchored_kernel,
    joint_angles_lifted,
    joint_angles_lifted_kernel,
    tent_lift,
    unit_positions_lifted,
)
from snake.scenarios.catalog import ControllerSpec, get_scenario
from snake.scenarios.files import load_scenario_file, parse_scenario_text

L = 0.05
N = 6
ROT_TOL = 1e-12  # closed-form rotations composed over <= 7 joints in double precision: a few ulp each
H = 1e-6  # central differences: truncation ~ H^2 |f'''| ~ 1e-12, rounding ~ eps |f| / H ~ 1e-10
FD_TOL = 1e-7
GROUNDED_TOL = 1e-9  # the ideal backend's eq. (7') residual on the grounded rows: a solve of 3-6 rows, ~1e-14


def head_lift_state(t: float, units: int):
    """A moving snake whose head (and first ``units`` units, as a ramp) is lifted: (omega, phi, lift, lifted)."""
    omega = np.array([0.1 * t, 0.02 * np.sin(t), np.pi + 0.3 * np.sin(0.7 * t)])
    phi = 0.4 * np.sin(t + np.arange(N))
    a, b = 0.35 + 0.1 * np.sin(2 * t), 0.2 + 0.05 * np.cos(t)
    lift = np.zeros(N)
    lifted = np.zeros(N, dtype=bool)
    if units == 0:
        lift[0] = a
    else:
        lift[0], lift[units] = a - b, b
        lifted[:units] = True
    rho = 0.5 * np.cos(t + np.arange(N))
    return omega, phi, lift, lifted, rho


def walked_chain(omega, lam_h, angles):
    """Independent forward kinematics from the head: the head frame Rz(theta_h - pi/2) Rx(lam_h) (no roll) at the
    head point, each joint Rot(y, gamma) Rot(x, alpha) Rot(z, beta) of eq. (1) composed by scipy (chain layout),
    links 2l along their +y. Returns (unit frames (n, 3, 3), unit centres (n, 3) m, relative to the head point)."""
    W = Rotation.from_euler("ZX", [omega[2] - np.pi / 2, lam_h]).as_matrix()
    joint = 2 * L * W[:, 1]
    frames, centres = [], []
    for gamma, alpha, beta in angles:
        W = W @ Rotation.from_euler("YXZ", [gamma, alpha, beta]).as_matrix()
        frames.append(W)
        centres.append(joint + L * W[:, 1])
        joint = joint + 2 * L * W[:, 1]
    return np.array(frames), np.array(centres)


# ------------------------------------------------------------------------------------------------ the option
@pytest.mark.parametrize("fields, named", [
    ({"angle": 0.0}, "angle"), ({"angle": 0.9}, "angle"), ({"angle": "high"}, "angle"),
    ({"units": -1}, "units"), ({"units": 1.5}, "units"),
    ({"unit_angle": 0.1}, "unit_angle"),  # a ramp angle without ramp units
    ({"units": 1, "unit_angle": 0.0}, "unit_angle"), ({"units": 1, "angle": 0.3, "unit_angle": 0.4}, "unit_angle"),
    ({"start": -1.0}, "start"), ({"ramp_time": 0.0}, "ramp_time"),
    ({"start": 2.0, "ramp_time": 1.0, "stop": 2.5}, "stop"),
])
def test_the_option_names_the_field_and_its_range(fields, named):
    with pytest.raises(ValueError, match=rf"^{named} must be"):
        HeadLift(**fields)


def test_a_scenario_file_sets_it_for_any_law_and_checks_it():
    file = parse_scenario_text('base = "fig9"\n[controller]\nhead_lift = {angle = 0.3, stop = 5.0}\n', source="x",
                               name="x")
    law = file.scenario.make_controller()
    assert isinstance(law, HeadLiftController) and law.lifts and law.name == "composite"
    assert law.head_lift == HeadLift(angle=0.3, stop=5.0)
    assert file.scenario.to_dict()["controller"]["options"]["head_lift"]["angle"] == 0.3
    with pytest.raises(ValueError, match=r"controller\.head_lift: angle must be in \(0, 0.8\] rad, got 2"):
        parse_scenario_text('base = "fig9"\n[controller]\nhead_lift = {angle = 2}\n', source="x", name="x")
    with pytest.raises(ValueError, match=r"controller\.head_lift\.height is not a key"):
        parse_scenario_text('base = "fig9"\n[controller]\nhead_lift = {height = 0.02}\n', source="x", name="x")
    with pytest.raises(ValueError, match=r"head_lift\.units must be in 0\.\.3 for a snake of 6 units"):
        parse_scenario_text('base = "fig9"\n[controller]\nhead_lift = {angle = 0.3, units = 4, unit_angle = 0.1}\n',
                            source="x", name="x")
    with pytest.raises(ValueError, match=r"head_lift: law 'sinus_lifting' lifts units itself"):
        parse_scenario_text('base = "sinus_lifting"\n[controller]\nhead_lift = {angle = 0.3}\n', source="x",
                            name="x")


def test_the_shipped_step_scenario_lifts_the_head_on_two_centimetre_steps():
    file = load_scenario_file("step_climb.toml")
    scenario, model = file.resolve()
    assert model.terrain == "steps:0.02" and model.roll_radius == 0.045
    head = scenario.controller.kwargs["head_lift"]
    front, rear = support_clearance(head, L, model.roll_radius, model.head_support_radius)
    # the front pair clears the step's 2 cm with the lift up; the rear sphere, 0.3 l ahead of joint 1, cannot
    # while unit 1 is on the ground (docs/sinus-lifting.md, "The head over a step": why a head alone stops there)
    assert front > 0.02 > rear
    assert head.units == 0 and head.angle == 0.5
    from snake.scenarios.catalog import default_camera

    assert default_camera(scenario) == "low"


# --------------------------------------------------------------------------------------- the anchored chain
@pytest.mark.parametrize("units", [0, 1, 2])
def test_the_anchored_joint_angles_lift_the_head_and_keep_the_grounded_units_flat(units):
    """Joint angles of the anchored decoupling, composed from the head frame with its elevation lam_h: every unit
    has azimuth psi_i and world roll rho_i, the ramp units elevation -b, and unit ``units`` on (every grounded
    unit) lies flat."""
    omega, phi, lift, lifted, rho = head_lift_state(0.3, units)
    lam_h, anchor = head_elevation(lift, lifted)
    assert anchor == units and lam_h == pytest.approx(-lift.sum())  # nose up by a: the axis points down
    frames, _ = walked_chain(omega, lam_h, joint_angles_lifted(phi, lift, rho, "chain", lifted))
    axis = frames[:, :, 1]
    psi = omega[2] + np.cumsum(phi)
    azimuth = np.arctan2(axis[:, 1], axis[:, 0])  # +y of Rz(psi - pi/2) points at psi
    assert np.max(np.abs(np.angle(np.exp(1j * (azimuth - psi))))) < ROT_TOL
    elevation = np.arcsin(axis[:, 2])
    expected = np.zeros(N)
    expected[:units] = lam_h + lift[0]  # -b for the ramp
    assert np.max(np.abs(elevation - expected)) < ROT_TOL
    # world roll: the unit's x axis against the horizontal one of its unrolled frame
    for i in range(N):
        unrolled = Rotation.from_euler("ZX", [psi[i] - np.pi / 2, elevation[i]]).as_matrix()
        roll = Rotation.from_matrix(unrolled.T @ frames[i]).as_rotvec()
        assert np.allclose(roll[[0, 2]], 0.0, atol=ROT_TOL)
        assert abs(np.angle(np.exp(1j * (roll[1] - rho[i])))) < ROT_TOL


@pytest.mark.parametrize("units", [0, 1, 2])
def test_eq7_prime_with_a_lifted_head_by_finite_differences_of_the_walked_chain(units):
    """A omegadot - B phidot - L liftdot is each unit's lateral velocity (eq. (5)-(6')) along a motion whose head
    lift and ramp change, the centres from the chain walked from the head: every row to 1e-7. Without the head's
    elevation (the head kept on the ground) the rows are off by far more."""
    t = 0.4

    def centres(s):
        omega, phi, lift, lifted, rho = head_lift_state(s, units)
        lam_h, _ = head_elevation(lift, lifted)
        _, c = walked_chain(omega, lam_h, joint_angles_lifted(phi, lift, rho, "chain", lifted))
        return omega[:2] + c[:, :2]

    omega, phi, lift, lifted, _ = head_lift_state(t, units)
    rates = [(np.asarray(p) - np.asarray(m)) / (2 * H) for p, m in
             zip(head_lift_state(t + H, units)[:3], head_lift_state(t - H, units)[:3])]
    v = (centres(t + H) - centres(t - H)) / (2 * H)
    psi = omega[2] + np.cumsum(phi)
    lateral = v[:, 0] * np.sin(psi) - v[:, 1] * np.cos(psi)
    A, B, Lm = constraint_matrices_lifted(omega, phi, lift, L, lifted)
    assert np.max(np.abs(A @ rates[0] - B @ rates[1] - Lm @ rates[2] - lateral)) < FD_TOL
    np.testing.assert_allclose(unit_positions_lifted(omega, phi, lift, L, lifted), centres(t), atol=1e-12)
    A0, B0, L0 = constraint_matrices_lifted(omega, phi, lift, L)  # the head kept on the ground
    assert np.max(np.abs(A0 @ rates[0] - B0 @ rates[1] - L0 @ rates[2] - lateral)) > 1e-3


@pytest.mark.parametrize("seed", range(3))
def test_with_the_head_on_the_ground_the_anchored_kernels_are_the_plain_ones_to_the_bit(seed):
    """Tents leave every grounded unit at summed lift exactly 0, so nothing any lifting law did before changes."""
    rng = np.random.default_rng(seed)
    n = 9
    phi, rho = rng.uniform(-1, 1, n), rng.uniform(-6, 6, n)
    lift, lifted = tent_lift(n, (1, 4, 7), float(rng.uniform(0.01, 0.3)))
    assert head_elevation(lift, lifted) == (0.0, -1)
    for a, b in zip(constraint_matrices_anchored_kernel(0.7, phi, lift, lifted, L),
                    constraint_matrices_lifted_kernel(0.7, phi, lift, L)):
        assert np.array_equal(a, b)
    for shell in (False, True):
        assert np.array_equal(joint_angles_anchored_kernel(phi, lift, lifted, rho, shell),
                              joint_angles_lifted_kernel(phi, lift, rho, shell))


# ---------------------------------------------------------------------------------------------- the backends
def fig9_with(head: HeadLift, duration: float):
    base = get_scenario("fig9")
    return base.replace(duration=duration, controller=ControllerSpec(
        law="composite", options=base.controller.options + (("head_lift", head),)))


@pytest.mark.parametrize("units", [0, 1])
def test_the_ideal_backend_applies_the_lift_and_stays_exact_on_the_grounded_rows(units):
    from snake.run.runner import make_backend
    from snake.run.simulate import simulate

    head = HeadLift(angle=0.3, units=units, unit_angle=0.2 if units else 0.0, start=0.5, ramp_time=0.5, stop=2.0)
    scenario = fig9_with(head, 3.0)
    log = simulate(scenario, make_backend("kinematic", scenario), progress=False)
    t = log["t"]
    s = np.array([head.scale(x)[0] for x in t])
    expected = np.zeros((t.size, N))
    if units == 0:
        expected[:, 0] = 0.3 * s  # the head's relative pitch at joint 1
    else:
        expected[:, 0], expected[:, units] = 0.1 * s, 0.2 * s
    np.testing.assert_allclose(log["lift"], expected, rtol=0, atol=1e-15)
    assert np.array_equal(log["lifted"][:, :units], np.broadcast_to((s > 0)[:, None], (t.size, units)))
    assert not log["lifted"][:, units:].any()
    assert log["residual"].max() < GROUNDED_TOL
    assert s.max() == 1.0 and s[-1] == 0.0  # the run covers the hold and the landing


def test_mujoco_lifts_the_head_spheres_by_the_commanded_height():
    """fig9 on the clear geometry, flat ground, head lifted 0.35 rad by joint 1: once the ramp is over, each
    support sphere's lowest point is above the ground by support_clearance minus SAG_TOL."""
    from snake.run.runner import make_backend, model_params_for
    from snake.run.simulate import simulate
    from snake.tools.head_step import support_clearances

    head = HeadLift(angle=0.35, start=0.3, ramp_time=0.4)
    scenario = fig9_with(head, 1.5)
    from snake.run.runner import scenario_for_geometry

    scenario = scenario_for_geometry(scenario, "clear")
    model = model_params_for(scenario, geometry="clear")
    log = simulate(scenario, make_backend("mujoco", scenario, model), progress=False)
    up = log["t"] >= head.start + head.ramp_time + 0.2  # 0.2 s for the servo to settle after the ramp
    assert up.sum() > 40
    front, rear = support_clearance(head, scenario.geometry.half_length, model.roll_radius,
                                    model.head_support_radius)
    # SAG_TOL: the realised pitch of joint 1 is within 0.03 rad of the command (the lift probe's elevation bound,
    # docs/sinus-lifting.md: the servo sags <= 16 mrad under a two-unit cantilever; the head weighs less), which
    # moves the front spheres by <= 1.7 l 0.03 = 2.6 mm; plus <= 1 mm by which unit 1's rings sink into the soft
    # floor contact (solref 0.02 s) and the body rocks
    SAG_TOL = 1.7 * L * 0.03 + 1e-3
    clearance = support_clearances(model, log["qpos"][up])
    assert clearance[:, :2].min() > front - SAG_TOL  # the front pair, 1.7 l ahead of joint 1
    assert clearance[:, 2].min() > rear - SAG_TOL  # the rear sphere, 0.3 l ahead of joint 1
    assert front - SAG_TOL > 0.02  # 0.35 rad is enough for the front pair over a 2 cm step
    np.testing.assert_allclose(log["pitch"][up, 0], 0.35, atol=0.03)
    assert np.degrees(np.abs(log["tilt"]).max()) < 5.0  # nothing tips: the head is light

"""The head lifted by the pitch joint(s) behind it (controllers.head_lift, docs/sinus-lifting.md "The head over a
step"): the option's checks, the anchored chain of snake.core.lifted against a 3D chain walked joint by joint
from the head, eq. (7') with a lifted head by finite differences, the ideal backend's lifts and exact grounded
rows, and a short MuJoCo run whose head spheres leave the ground by the commanded height."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from controllers.head_lift import (FaceTrigger, HeadLift, HeadLiftController, stage_pattern, support_clearance,
                                  tent_angles)
from snake.core.lifted import (
    anchored_elevations_kernel,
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
    with pytest.raises(ValueError, match=r"controller\.head_lift\.elevation is not a key"):
        parse_scenario_text('base = "fig9"\n[controller]\nhead_lift = {elevation = 0.02}\n', source="x", name="x")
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


def test_the_shipped_face_scenario_climbs_four_units_over_the_first_face():
    file = load_scenario_file("step_climb_faces.toml")
    scenario, model = file.resolve()
    assert model.terrain == "steps:0.02" and model.roll_radius == 0.045 and scenario.duration == 40.0
    head = scenario.controller.kwargs["head_lift"]
    assert head.faces == (0.5,) and head.climb == 4 and head.height == 0.02  # the terrain's first face
    assert isinstance(scenario.make_controller(), HeadLiftController)  # built: the options fit the snake
    e_f, e_r = tent_angles(head, L)
    # each unit's ring clears the 2 cm face in its tent, the front unit sloping down to the top (e_f > 0)
    assert L * math.sin(e_r) + model.roll_radius * (1 - math.cos(e_r)) > 0.02 and e_f > 0
    # and the tent's tilt, the elevation e_r, stays inside the backend's tip-over check (0.5 rad)
    assert e_r < 0.5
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


# ------------------------------------------------------------------------------------------------ at a face
# docs/sinus-lifting.md, "The head over a step": the lift triggered by where the snake is (faces), the head and
# then the first `climb` units carried over the face in turn as tents.
FACE = 0.5


@pytest.mark.parametrize("fields, named", [
    ({"faces": (0.5, 0.4)}, "faces"), ({"faces": (0.5, math.inf)}, "faces"), ({"faces": ("x",)}, "faces"),
    ({"faces": 0.5}, "faces"),  # one face is a list of one
    ({"faces": (0.5,), "stop": 5.0}, "stop"),  # the face sets the lift down, not the clock
    ({"faces": (0.5,), "lead": -0.01}, "lead"), ({"faces": (0.5,), "past": 0.6}, "past"),
    ({"faces": (0.5,), "climb": -1}, "climb"), ({"climb": 2}, "climb"),  # a climb needs a face
    ({"faces": (0.5,), "climb": 2, "climb_angle": 0.0}, "climb_angle"),
    ({"faces": (0.5,), "climb": 2, "climb_angle": 0.9}, "climb_angle"),
    ({"faces": (0.5,), "height": 0.0}, "height"), ({"faces": (0.5,), "height": 0.2}, "height"),
])
def test_the_face_options_name_the_field_and_its_range(fields, named):
    with pytest.raises(ValueError, match=rf"^{named}(\[\d\])? must"):
        HeadLift(**fields)


def test_the_face_options_are_checked_against_the_snake():
    with pytest.raises(ValueError, match=r"^climb must be in 0\.\.6 for a snake of 6 units, got 7"):
        HeadLift(faces=(0.5,), climb=7).validate(N, L)
    # four units, tents over units 0 and 1 up at once: 2 lifted, 2 < MIN_GROUNDED left
    with pytest.raises(ValueError, match=r"^climb must leave 3 units on the ground"):
        HeadLift(faces=(0.5,), climb=2).validate(4, L)
    HeadLift(faces=(0.5,), climb=1).validate(4, L)  # the head and unit 0: one lifted, three grounded
    # the apex 2 l sin(0.1) = 10 mm is below a 2 cm step's top: the front unit cannot slope down to it
    with pytest.raises(ValueError, match=r"^climb_angle must put the tent's apex"):
        HeadLift(faces=(0.5,), climb=2, climb_angle=0.1).validate(N, L)
    file = parse_scenario_text('base = "fig9"\n[controller]\nhead_lift = {faces = [0.5, 1.5], climb = 4}\n',
                               source="x", name="x")
    head = file.scenario.controller.kwargs["head_lift"]
    assert head.faces == (0.5, 1.5) and head.triggered and head.climb == 4
    with pytest.raises(ValueError, match=r"controller\.head_lift: faces must increase"):
        parse_scenario_text('base = "fig9"\n[controller]\nhead_lift = {faces = [1.5, 0.5]}\n', source="x", name="x")
    with pytest.raises(ValueError, match=r"use FaceTrigger"):
        file.scenario.controller.kwargs["head_lift"].lift(1.0, N)  # the clock's lift() has no state to read


@pytest.mark.parametrize("u", range(N))
def test_a_tent_lifts_the_unit_at_the_face_and_the_one_in_front_to_an_apex_over_the_step(u):
    head = HeadLift(faces=(FACE,), climb=N, climb_angle=0.38, height=0.02)
    pattern, lifted = stage_pattern(head, u + 1, N, L)
    lam, lam_h, _ = anchored_elevations_kernel(pattern, lifted)
    e_f, e_r = tent_angles(head, L)
    expected = np.zeros(N)
    expected[u] = -e_r  # nose up: its rear end on the floor, its front end (the apex) up
    if u >= 1:
        expected[u - 1] = e_f  # rear up: from the apex down to the step's top
    np.testing.assert_allclose(lam, expected, rtol=0, atol=1e-15)  # sums of <= 3 numbers of size 1
    assert lam_h == pytest.approx(e_f if u == 0 else 0.0, abs=1e-15)  # the head is the unit in front of unit 0
    assert list(np.flatnonzero(lifted)) == ([u] if u == 0 else [u - 1, u])
    # the apex is 2 l sin e_r above the floor's axis height, and the front unit's front end 2 l sin e_f below it:
    # on the step's top
    assert 2 * L * math.sin(e_r) - 2 * L * math.sin(e_f) == pytest.approx(0.02, abs=1e-15)
    # the unit at the face clears the floor by l sin e_r + R (1 - cos e_r) at its ring: > 2 cm on the clear ring
    assert L * math.sin(e_r) + 0.045 * (1 - math.cos(e_r)) > 0.02


def straight_snake(x_h: float):
    """A straight snake heading along +x (theta_h = pi: its axis toward the tail), head point at x_h m."""
    return np.array([x_h, 0.0, math.pi]), np.zeros(N)


def drive(trigger, xs, dt, check=None):
    """Advance ``trigger`` at t = k dt with the head point at xs[k] (a straight snake); check(t) after each."""
    for k, x in enumerate(xs):
        omega, phi = straight_snake(x)
        trigger.advance(k * dt, omega, phi)
        if check is not None:
            check(k * dt)


def test_the_stages_go_up_and_down_where_the_straight_snake_reaches_the_face():
    """A straight snake at 0.1 m/s: each stage's trigger point is x_h minus a fixed distance (front spheres
    0.3 l, rear sphere 1.7 l, unit u's centre 3 l + 2 l u), so each event's time follows from the face, lead and
    past; a crossing is seen at the first control step at or after it."""
    dt, v, ramp = 0.01, 0.1, 0.2
    head = HeadLift(faces=(FACE,), climb=3, lead=0.08, past=0.05, ramp_time=ramp, start=0.0)
    trigger = FaceTrigger(head, N, L)
    lifted_most = []

    def check(t):
        got = trigger.lift(t)
        lifted_most.append(0 if got is None else int(got[2].sum()))

    drive(trigger, v * dt * np.arange(1200), dt, check)
    up, down = FACE - 0.08, FACE + 0.05
    expected = {  # stage: (t up, t down) s, from x_h = v t
        0: ((up + 0.3 * L) / v, (down + 0.3 * L) / v),
        1: ((up + 1.7 * L) / v, (down + 3 * L) / v),
        2: ((up + 5 * L) / v, (down + 5 * L) / v),
        3: ((up + 7 * L) / v, (down + 7 * L) / v),
    }
    events = {(k, sign): t for t, k, sign in trigger.events}
    assert len(events) == 8
    for k, (t_up, t_down) in expected.items():
        # each stage here is position-bound: the one before it is fully up (ramp 0.2 s) and the one before that
        # has landed before its point arrives (checked: the expected times are >= those conditions' times)
        assert 0.0 <= events[(k, 1)] - t_up < dt + 1e-9
        assert 0.0 <= events[(k, -1)] - t_down < dt + 1e-9
    assert max(lifted_most) == 3 and lifted_most[-1] == 0  # two tents at once lift units u - 1, u, u + 1
    assert N - max(lifted_most) >= 3  # MIN_GROUNDED


def test_the_tent_over_unit_1_goes_up_while_the_head_waits_at_the_face():
    """The head's rear sphere stops at the face before its front pair is `past` beyond it (measured on MuJoCo,
    head point stuck at 0.548 m): the tent that carries the rear sphere must not wait for the head to go down."""
    dt = 0.01
    trigger = FaceTrigger(HeadLift(faces=(FACE,), climb=2, lead=0.08, past=0.05, start=0.0), N, L)
    drive(trigger, np.concatenate([np.linspace(0.40, 0.548, 100), np.full(200, 0.548)]), dt)
    assert [(k, sign) for _, k, sign in trigger.events] == [(0, 1), (1, 1)]  # the head up, then the tent up
    lift, _, lifted = trigger.lift(299 * dt)
    expected = stage_pattern(trigger.options, 0, N, L)[0] + stage_pattern(trigger.options, 1, N, L)[0]
    np.testing.assert_allclose(lift, expected, rtol=0, atol=1e-15)  # both fully up: s = 1 exactly
    assert list(np.flatnonzero(lifted)) == [0]


def test_the_lift_is_a_function_of_the_time_and_the_state_set_in_advance():
    """Two triggers fed the same poses give the same lifts to the bit; lift() within a step (the RK4 stages)
    changes nothing; reset() starts again; the ramps are C1 (the rate is the lift's derivative)."""
    dt = 0.01
    xs = 0.3 + 0.1 * dt * np.arange(900)
    head = HeadLift(faces=(FACE,), climb=4, ramp_time=0.3, start=0.0)
    a, b = FaceTrigger(head, N, L), FaceTrigger(head, N, L)
    drive(a, xs, dt)
    for _ in range(2):
        b.reset()
        drive(b, xs, dt, check=lambda t: [b.lift(t + s) for s in (0.0, dt / 2, dt)])
    assert a.events == b.events and len(a.events) == 10
    ts = np.arange(0.0, 9.0, dt / 4)
    for t in ts:
        la, lb = a.lift(t), b.lift(t)
        assert (la is None) == (lb is None)
        if la is not None:
            assert all(np.array_equal(x, y) for x, y in zip(la, lb))
    t = a.events[3][0] + 0.1  # in the middle of a ramp
    h = 1e-6
    up, down = a.lift(t + h)[0], a.lift(t - h)[0]
    # central difference of a cosine ramp: truncation ~ h^2 |s'''| ~ 1e-12 rad/s, rounding ~ eps / h ~ 1e-10
    np.testing.assert_allclose((up - down) / (2 * h), a.lift(t)[1], rtol=0, atol=1e-8)


def test_the_ideal_backend_runs_the_face_lift_on_flat_ground_bit_for_bit():
    """The ideal backend models flat ground, but takes the option: fig9 with a face at 0.12 m, 2.5 s; the log's
    lifts are the trigger's, at most 3 units lifted, and a second run is identical."""
    from snake.run.runner import make_backend
    from snake.run.simulate import simulate

    head = HeadLift(faces=(0.12,), climb=1, start=0.5, ramp_time=0.3, lead=0.05, past=0.03)
    scenario = fig9_with(head, 2.5)
    logs = [simulate(scenario, make_backend("kinematic", scenario), progress=False) for _ in range(2)]
    for key in logs[0]:
        assert np.array_equal(logs[0][key], logs[1][key], equal_nan=True), key
    log = logs[0]
    replay = FaceTrigger(head, N, L)
    for k, t in enumerate(log["t"]):  # the logged state is the one advance() saw at each control step
        replay.advance(float(t), log["omega"][k], log["phi"][k])
        got = replay.lift(float(t))
        assert np.array_equal(log["lift"][k], np.zeros(N) if got is None else got[0])
    assert np.abs(log["lift"][:, 0]).max() > 0.4 and log["lifted"][:, 0].any()  # the head, then unit 0's tent
    assert log["lifted"].sum(axis=1).max() <= N - 3
    assert np.isfinite(log["omega"]).all()


def test_mujoco_takes_the_face_lift_through_the_lift_channel():
    """fig9, clear geometry, flat ground, a face at 0.1 m, 2 s: the MuJoCo log carries the triggered head lift
    and joint 1 realises it."""
    from snake.run.runner import make_backend, model_params_for, scenario_for_geometry
    from snake.run.simulate import simulate

    head = HeadLift(faces=(0.1,), angle=0.35, start=0.3, ramp_time=0.4, lead=0.05, past=0.5)
    scenario = scenario_for_geometry(fig9_with(head, 2.0), "clear")
    model = model_params_for(scenario, geometry="clear")
    log = simulate(scenario, make_backend("mujoco", scenario, model), progress=False)
    full = np.all(log["lift"] == stage_pattern(head, 0, N, L)[0], axis=1)  # s == 1 exactly
    first = np.argmax(full)
    assert full.any() and log["t"][first] > head.start
    settled = full & (log["t"] >= log["t"][first] + 0.2)  # 0.2 s for the servo after the ramp
    assert settled.sum() > 20
    # the servo's sag, as in test_mujoco_lifts_the_head_spheres_by_the_commanded_height
    np.testing.assert_allclose(log["pitch"][settled, 0], 0.35, atol=0.03)

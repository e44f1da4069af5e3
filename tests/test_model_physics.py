"""Physics checks of the model: rolling without slip at R * gammadot (eq. 5) with the paper's sign, free axial
motion, rigid sideways translation of a straight snake, the coupled drive, and 1 s of random commands without
a MuJoCo warning. Each run is a few simulated seconds (about 10 s of wall time in all)."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from snake.model import names, scene
from snake.model.builder import build_model, build_spec
from snake.model.coupling import actuator_targets_from_joint_rates, coupling_matrix
from snake.model.params import ModelParams
from snake.model.pose import head_state, qpos_for_planar_state, unit_centres
from snake.model.ring import ring_geometry
from snake.tools.measure import rig_axial_drag, rig_rolling, straight_roll_ctrl

# Slip of one ring rolled at constant rate (measured over whole roller pitches). The ring's mean support
# radius is R by construction (snake/model/ring.py) and whole pitches average its ripple exactly for pure
# rolling, so all that remains is contact softness: the axle sinks by the soft-contact penetration (bounded
# below by RIG_SINK_MAX, i.e. <= 0.1 % of R) and the rig has no lateral load that could make the contact
# creep. 0.2 % is twice that; a wrong roll radius (e.g. the roller centre radius c instead of R) would be
# 20 %.
RIG_SLIP_TOL = 0.002
# Soft contact with solref (0.005, 1) and default solimp sinks a 3.7 N unit by well under 0.1 mm.
RIG_SINK_MAX = 1e-4
# The required bound on axial resistance: "a few percent of its weight at most"; we require 2 % at the worst
# (hand-off) pose. Real omni wheels reach 1-5 %.
AXIAL_DRAG_MAX_FRACTION = 0.02
# With one roller at the bottom the only resistance is its bearing damping d at spin rate v / b: force d v /
# b^2. 10 % covers the soft-contact creep of the held roll servo and the servo's own velocity error.
BEARING_DRAG_RTOL = 0.10
# Straight snake rolling sideways: each unit's lateral speed equals R times its measured world roll rate to
# within the slip bound of a loaded ring. Unlike the rig, every ring here drags the frictionless head and its
# neighbours (lateral contact forces ~0.1 N), so soft-contact creep adds slip; the prototype saw 0.01-0.23 %.
SNAKE_SLIP_TOL = 0.005
# Rigid body: the shape changes by less than 0.5 mm over the measured second (units 0.1 m long) ...
SHAPE_TOL = 5e-4
# ... and the heading turns by less than 1 deg in the whole run. Velocity servos without a position term let
# the relative rolls creep, which turns the snake slowly; the prototype saw <= 0.1 deg with a P term added.
HEADING_TOL = math.radians(1.0)
# Axial velocity of the straight snake (no axial command): below 1 % of the lateral speed.
AXIAL_SPEED_FRACTION = 0.01
# Coupled drive, free-floating snake without gravity: joint rates reach the targets up to the velocity-servo
# error tau / kv, where tau ~ I w^2 ~ 1e-2 kg m^2 * (0.5 rad/s)^2 = 2.5e-3 N m is the chain's inertial
# coupling: 2.5e-3 / 5 = 5e-4 rad/s. 2e-3 rad/s is four times that and far below the ~0.5 rad/s a wrong
# mapping gives.
COUPLED_RATE_TOL = 2e-3


def _ctrl_ids(model: mujoco.MjModel, params: ModelParams) -> np.ndarray:
    """(n, 3) actuator ids by name."""
    return np.array(
        [[model.actuator(names.actuator(i, k)).id for k in range(3)] for i in range(params.n_units)]
    )


def _world_roll(xmat: np.ndarray) -> float:
    """rho of a horizontal link with orientation Rz(psi - pi/2) Ry(rho): its z axis's angle about its y."""
    M = xmat.reshape(3, 3)
    y = M[:, 1]
    psi = math.atan2(y[1], y[0])
    c, s = math.cos(psi - math.pi / 2), math.sin(psi - math.pi / 2)
    local = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) @ M
    return math.atan2(local[0, 2], local[2, 2])


@pytest.mark.parametrize("n_rollers", [6, 8, 16])
def test_eq5_one_unit_rolls_sideways_at_R_gammadot_with_the_papers_sign(n_rollers):
    """Rig: unit on x/y/z slides + roll hinge, axis along world y (psi = pi/2). Positive roll rate about +y
    must move it toward +x_local = (sin psi, -cos psi) = +x at R * gammadot (eq. 5)."""
    p = ModelParams(n_rollers=n_rollers)
    r = rig_rolling(p, rate=2.0)
    assert r["warnings"] == 0
    assert abs(r["rate"] - 2.0) < 0.02  # the roll servo holds its rate (kv 5, little load)
    assert abs(r["slip"]) < RIG_SLIP_TOL, r  # also fails on the wrong sign (slip = 2)
    assert p.roll_radius - r["mean_height"] < RIG_SINK_MAX
    assert r["height_ripple"] < ring_geometry(p).ripple + RIG_SINK_MAX  # the geometric ripple, plus softness


def test_eq5_rolling_speed_scales_with_rate():
    p = ModelParams()
    for rate in (-1.0, 5.0):
        r = rig_rolling(p, rate=rate, duration=1.0)
        assert abs(r["slip"]) < RIG_SLIP_TOL, (rate, r)


def test_axial_motion_meets_only_bearing_drag():
    p = ModelParams()
    speed = 0.1
    bottom = rig_axial_drag(p, speed=speed)
    expected = p.roller_damping * speed / p.roller_radius**2  # one roller at the bottom, lever arm b
    assert abs(bottom["mean"] - expected) < BEARING_DRAG_RTOL * expected, bottom
    for roll0 in (math.pi / p.n_rollers, 0.3 * math.pi / p.n_rollers):  # hand-off and in between
        d = rig_axial_drag(p, speed=speed, roll0=roll0)
        assert d["peak_fraction"] < AXIAL_DRAG_MAX_FRACTION, (roll0, d)


@pytest.mark.parametrize(("layout", "n_units"), [("chain", 6), ("shell", 6), ("chain", 9)])
def test_straight_snake_rolling_translates_sideways_as_a_rigid_body(layout, n_units):
    p = ModelParams(layout=layout, n_units=n_units)
    model, _ = build_model(p)
    data = mujoco.MjData(model)
    theta_h = 2.0
    data.qpos[:] = qpos_for_planar_state(model, p, [0.0, 0.0, theta_h], np.zeros(n_units), np.zeros(n_units))
    ids = _ctrl_ids(model, p).reshape(-1)
    rate = 1.0  # rad/s: 0.1 m/s sideways, the paper's speed
    target = straight_roll_ctrl(p, rate)
    dt = model.opt.timestep
    n_ramp, n_start, n_total = (
        round(1.0 / dt),
        round(1.2 / dt),
        round(2.2 / dt),
    )  # ramp: the head must react it
    ring_bodies = [(names.unit_body if layout == "chain" else names.shell_body)(i) for i in range(n_units)]
    centres, rolls, heads, times = [], [], [], []
    for k in range(n_total):
        s = min(1.0, k / n_ramp)
        data.ctrl[ids] = target * 0.5 * (1.0 - math.cos(math.pi * s))
        mujoco.mj_step(model, data)
        if k >= n_start:
            times.append(data.time)
            centres.append(unit_centres(model, data, p))
            rolls.append([_world_roll(data.body(b).xmat) for b in ring_bodies])
            heads.append(head_state(model, data))
    assert sum(w.number for w in data.warning) == 0
    t, c, h = np.array(times), np.array(centres), np.array(heads)
    rho = np.unwrap(np.array(rolls), axis=0)
    duration = t[-1] - t[0]
    rho_rate = (rho[-1] - rho[0]) / duration
    lateral = np.array([math.sin(theta_h), -math.cos(theta_h), 0.0])  # +x_local of every unit
    axial = np.array([math.cos(theta_h), math.sin(theta_h), 0.0])
    v = (c[-1] - c[0]) / duration  # (n, 3) mean velocity of each unit centre
    slip = 1.0 - (v @ lateral) / (p.roll_radius * rho_rate)
    assert np.all(np.abs(rho_rate - rate) < 0.05 * rate), rho_rate  # every unit rolls at the commanded rate
    assert np.max(np.abs(slip)) < SNAKE_SLIP_TOL, slip
    assert np.max(np.abs(v @ axial)) < AXIAL_SPEED_FRACTION * p.roll_radius * rate
    shape_change = (c[-1] - c[-1].mean(axis=0)) - (c[0] - c[0].mean(axis=0))
    assert np.max(np.abs(shape_change)) < SHAPE_TOL
    assert np.max(np.abs(h[:, 2] - theta_h)) < HEADING_TOL


@pytest.mark.parametrize(
    ("layout", "drive", "actuator"),
    [
        ("chain", "coupled", "velocity"),
        ("shell", "coupled", "velocity"),
        ("chain", "coupled", "intvelocity"),
        ("chain", "direct", "velocity"),
    ],
)
def test_coupled_drive_joint_rate_targets_yield_those_joint_rates(layout, drive, actuator):
    """Free-floating snake, no gravity, no floor: ctrl = C @ qdot_target gives joint rates qdot_target;
    feeding the joint rates to the motors directly does not (for the coupled drive)."""
    p = ModelParams(layout=layout, drive=drive, actuator=actuator)
    spec = build_spec(p)
    scene.apply_options(spec, p)
    spec.option.gravity = [0.0, 0.0, 0.0]
    model = spec.compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    qdot = rng.uniform(-0.5, 0.5, (p.n_units, 3))
    ids = _ctrl_ids(model, p)
    dofs = np.array([[int(model.joint(j).dofadr[0]) for j in names.unit_joints(i)] for i in range(p.n_units)])

    def run(ctrl: np.ndarray) -> float:
        mujoco.mj_resetData(model, data)
        data.ctrl[ids] = ctrl
        mujoco.mj_step(model, data, nstep=round(0.3 / model.opt.timestep))
        assert sum(w.number for w in data.warning) == 0
        return float(np.max(np.abs(data.qvel[dofs] - qdot)))

    assert run(actuator_targets_from_joint_rates(qdot, p)) < COUPLED_RATE_TOL
    if drive == "coupled":
        assert not np.allclose(coupling_matrix(p), np.eye(3))
        assert run(qdot) > 100 * COUPLED_RATE_TOL


@pytest.mark.parametrize(
    ("n_units", "layout", "actuator"),
    [
        (6, "chain", "velocity"),
        (9, "chain", "velocity"),
        (6, "shell", "velocity"),
        (6, "chain", "intvelocity"),
        (9, "shell", "intvelocity"),
    ],
)
def test_one_second_of_random_commands_raises_no_mujoco_warning(n_units, layout, actuator, noise_test):
    """Menagerie's model test: 1 s of seeded uniform random ctrl in ctrlrange, new each step."""
    model, _ = build_model(ModelParams(n_units=n_units, layout=layout, actuator=actuator))
    noise_test(model)


def test_same_seed_gives_bit_identical_runs():
    p = dataclasses.replace(ModelParams(), n_units=3)
    model, _ = build_model(p)
    out = []
    for _ in range(2):
        data = mujoco.MjData(model)
        rng = np.random.default_rng(1)
        for _ in range(100):
            data.ctrl[:] = rng.uniform(-1, 1, model.nu)
            mujoco.mj_step(model, data)
        out.append(data.qpos.copy())
    np.testing.assert_array_equal(out[0], out[1])

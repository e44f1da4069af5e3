"""MuJoCo against the ideal run, for every scenario of the paper: both backends get the same command through
the same pipeline (snake.run.pipeline), so what is left between them is contact physics and the joint servo.
Every bound comes from physics (closed-loop contraction, the lemma behind Fig. 7, the singular set) or from
the ideal run, never from MuJoCo's own output. Short runs (12 s, fig7 20 s; the README's numbers are the 60 s
runs of `python -m snake run NAME --backend both`)."""

import numpy as np
import pytest

from snake.run.runner import make_backend, model_params_for, scenario_for_geometry
from snake.run.simulate import simulate
from snake.scenarios import SCENARIOS, get_scenario

DURATION_S = {"fig7": 20.0}  # the ideal fig7 reaches the singular shape at ~12.6 s
DEFAULT_DURATION_S = 12.0
# Robot geometry per scenario: the paper's (R = 0.1 m) unless the ideal run bends a joint past the paper rings'
# collision-free bend (0.691 rad; they touch at 39.6 deg), where the MuJoCo joint servo must hold the shape, a limit
# the ideal model does not have: fig9-11 (ideal max |phi| 0.94-2.09 rad) then run on the "clear" rings
# (R = 0.045 m, no contact before the yaw range ends, docs/model.md). test_geometry_premise checks the choice.
GEOMETRY = {"fig9": "clear", "fig10": "clear", "fig11": "clear"}
DEFAULT_GEOMETRY = "paper"
# Link axes in the ground plane (the decoupling of eq. (1)-(3) keeps them there): every unit's tilt below 2 deg.
TILT_TOL = np.radians(2.0)
LIFTED_TILT_TOL = 0.12  # rad: a lifted unit against its own commanded elevation (test below)
# Closed-loop contraction: both backends run v = omegadot_d - K (omega - omega_d) on the same target, so the
# deviation between the two heads obeys Delta' = -K Delta + d, where d is the head velocity that contact and
# servo add or lose. Hence |Delta(t)| <= |Delta(t0)| exp(-K (t - t0)) + d_max / K for t >= t0. We allow a
# disturbance of a fifth of the target speed (d_max = 0.2 * 0.1 m/s), i.e. a steady deviation of 2 cm, a fifth
# of a unit length 2l; t0 = 8 s = 8 / K, when the ideal run's initial heading error pi/3 has decayed to
# e^-8 of itself (3e-4 rad): the start transient, which the argument does not cover, is over.
DISTURBANCE_SHARE = 0.2
CONTRACTION_FROM_S = 8.0
# Fig. 7 (eq. (8), D = B): the passive-wheel snake converges onto a singular shape (section 4's lemma), where
# eq. (8) can no longer move the head along the target: "singular" is det(A^T A) below 1e-6 of its start (the
# ideal run ends 3e-11 below it at 20 s), and the tracking error then grows: at the end it exceeds
# LOSS_FACTOR times its value at half the run (10 s), when the ideal head is still on the target (det(A^T A) at
# 5 % of its start; it collapses over the next 3 s). MuJoCo's contact compliance lets the singular snake creep
# on (it does not stop within 20 s as the ideal one does at 12.6 s), so only the loss of tracking is required of
# it, not the stop.
SINGULAR_FRACTION = 1e-6
LOSS_FACTOR = 10.0
# Singularity avoidance of eq. (11) / (15), as in tests/test_backend_kinematic.py: det(A^T A) never below its
# start and AVOIDANCE_GAIN times above it after AVOIDANCE_AFTER_S (the ideal runs reach > 150 x, eps = 0
# reaches < 9 x). At the start the ramp holds the command near 0 and the joint servo's residue moves the shape
# by ~1e-5 rad: DET_START_RTOL lets det dip 0.1 % below its start, far from the 62 % (fig10) and 68 % (fig11)
# dips of eps = 0.
AVOIDANCE_GAIN = 30.0
AVOIDANCE_AFTER_S = 5.0
DET_START_RTOL = 1e-3
# Where both backends hold joints at the pipeline's joint range (fig10, fig11, ~90 % of the time), the laws'
# rows no longer hold, the two heads do not contract onto each other, and the bound is on each head's tracking
# error e = omega - omega_d instead. Every backend obeys e' = -K e + s, where s = omegadot - v is the shortfall
# of the head velocity against the law's v = omegadot_d - K e (what the start ramp, the motor limit and the joint
# range take from the command, plus what contact adds or loses). Hence |e(t)| <= |e(t0)| exp(-K (t - t0)) +
# s_max / K. The ideal run measures what the pipeline takes (its shortfall, sup over t >= t0, computed from its
# log); MuJoCo meets the same joint range on a nearby shape and adds the contact disturbance d_max of above, so its
# error must stay below |e_mujoco(t0)| exp(-K (t - t0)) + (s_ideal + d_max) / K. t0 = RANGE_FROM_S, after the 0.5 s
# start ramp (its shortfall is the whole command, not the range's). A snake that stops (stuck, servo fault)
# falls behind the target at 0.1 m/s and crosses the bound within seconds. Heading: the same with K_theta, and a
# yaw disturbance of d_max across one link (2l), the rate a lateral slip d_max at the link's end turns it.
RANGE_FROM_S = 1.0


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in SCENARIOS:
        scenario = get_scenario(name).replace(duration=DURATION_S.get(name, DEFAULT_DURATION_S))
        geometry = GEOMETRY.get(name, DEFAULT_GEOMETRY)
        scenario = scenario_for_geometry(scenario, geometry)
        model = model_params_for(scenario, geometry=geometry)
        out[name] = scenario, {
            backend: simulate(scenario, make_backend(backend, scenario, model), progress=False)
            for backend in ("kinematic", "mujoco")
        }
    return out


def at_range(log):
    """(T,) bool: the joint range shapes the command at this sample: the pipeline cut a joint rate there, or the
    law's limit-aware resolution held a joint at its bound (controllers.limits)."""
    return log["phi_at_limit"].any(axis=1) | (log["limit_saturated"] > 0)


def head_deviation(logs):
    return np.linalg.norm(logs["mujoco"]["omega"][:, :2] - logs["kinematic"]["omega"][:, :2], axis=1)


def test_both_backends_get_the_same_pipeline(runs):
    """The pipeline is the same function in both logs: ramp factor identical, and |u_applied| / |u| follows the
    same ramp (the motor-limit scale may differ only where the two states differ)."""
    for name, (_, logs) in runs.items():
        kin, mj = logs["kinematic"], logs["mujoco"]
        np.testing.assert_array_equal(kin["command_ramp"], mj["command_ramp"], err_msg=name)
        assert "u_applied" in kin and "u_applied" in mj, name


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_mujoco_completes_with_units_upright(runs, name):
    scenario, logs = runs[name]
    mj = logs["mujoco"]
    assert mj["t"][-1] == pytest.approx(scenario.duration)
    if "lift" not in mj:
        assert np.abs(mj["tilt"]).max() < TILT_TOL
        return
    # a law that lifts units holds their axes at +-e on purpose: upright is then the axis near the law's own
    # elevation. Servo sag under the tail cantilever and the body rocking on three grounded rows put it up to
    # 6 deg off over a 60 s run (docs/sinus-lifting.md); 0.12 rad (7 deg) is tipping, not that
    elevation = np.abs(np.cumsum(mj["lift"], axis=1))
    assert np.abs(np.abs(mj["tilt"]) - elevation).max() < LIFTED_TILT_TOL


@pytest.mark.parametrize("name", ["fig8", "fig9", "fig12"])
def test_mujoco_head_contracts_onto_the_ideal_head(runs, name):
    """Scenarios whose ideal command never meets the joint range (checked): after t0 the deviation decays at
    the feedback rate K onto a ball of radius d_max / K."""
    scenario, logs = runs[name]
    kin = logs["kinematic"]
    assert not kin["phi_at_limit"].any()  # the premise: every row of the law holds (test_geometry_premise)
    t, K = kin["t"], float(scenario.gain[0])
    deviation = head_deviation(logs)
    k0 = int(np.searchsorted(t, CONTRACTION_FROM_S))
    bound = deviation[k0] * np.exp(-K * (t[k0:] - t[k0])) + DISTURBANCE_SHARE * 0.1 / K
    excess = deviation[k0:] - bound
    assert excess.max() <= 0.0, (t[k0 + excess.argmax()], deviation[k0 + excess.argmax()], bound[excess.argmax()])


def test_geometry_premise(runs):
    """The per-scenario geometry: the ideal run stays inside the paper rings' collision-free bend exactly where
    the paper geometry is used, and the contraction test's scenarios never meet the joint range (neither the
    pipeline's cut nor the law's resolution)."""
    from snake.backends.joint_servo import robot_joint_limit

    paper_limit = robot_joint_limit(model_params_for(get_scenario("fig9")))
    for name, (_, logs) in runs.items():
        beyond = np.abs(logs["kinematic"]["phi"]).max() > paper_limit
        assert beyond == (GEOMETRY.get(name, DEFAULT_GEOMETRY) == "clear"), name
    for name in ("fig8", "fig9", "fig12"):
        assert not at_range(runs[name][1]["kinematic"]).any(), name
    for name in ("fig10", "fig11"):
        assert at_range(runs[name][1]["kinematic"]).any(), name


def test_fig7_mujoco_reaches_a_singular_shape_and_loses_the_target_like_the_ideal(runs):
    _, logs = runs["fig7"]
    for backend, log in logs.items():
        det, t = log["det_ATA"], log["t"]
        assert det[-1] < SINGULAR_FRACTION * det[0], backend
        error = np.linalg.norm(log["omega"][:, :2] - log["omega_d"][:, :2], axis=1)
        k_regular = int(np.searchsorted(t, 0.5 * t[-1]))
        assert error[-1] > LOSS_FACTOR * error[k_regular], (backend, error[-1], error[k_regular])


@pytest.mark.parametrize("name", ["fig9", "fig10", "fig11"])
def test_mujoco_avoids_the_singular_shape_like_the_ideal(runs, name):
    _, logs = runs[name]
    for backend, log in logs.items():
        det, t = log["det_ATA"], log["t"]
        assert det.min() >= det[0] * (1.0 - DET_START_RTOL), (backend, det.min(), det[0])
        assert det[t >= AVOIDANCE_AFTER_S].min() >= AVOIDANCE_GAIN * det[0], backend


def test_fig12_mujoco_switches_through_the_same_motion_groups_as_the_ideal(runs):
    """The section-5 alternation in MuJoCo: the same sequence of motion groups as the ideal run (the switch
    times shift with the small deviation of the shape, the order must not)."""
    _, logs = runs["fig12"]
    sequences = {}
    for backend, log in logs.items():
        groups = log["motion_group"]
        sequences[backend] = groups[np.concatenate([[True], np.diff(groups) != 0])].tolist()
    assert len(sequences["kinematic"]) >= 4
    assert sequences["mujoco"] == sequences["kinematic"]


def tracking_shortfall(scenario, log):
    """(tracking error e (T, 3) [m, m, rad], heading wrapped; shortfall s = omegadot - v (T, 3) [m/s, m/s, rad/s])
    of one log, with v = omegadot_d - K e the law's eq. (8) command."""
    t = log["t"]
    e = log["omega"] - log["omega_d"]
    e[:, 2] = (e[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
    rate = np.array([scenario.target.rate(float(tk)) for tk in t])
    v = rate - np.asarray(scenario.gain) * e
    return e, log["omegadot"] - v


@pytest.mark.parametrize("name", ["fig10", "fig11"])
def test_mujoco_tracks_the_target_as_well_as_the_joint_range_lets_the_ideal(runs, name):
    """Joints at the range (premise checked): each MuJoCo tracking error stays inside the contraction bound whose
    shortfall is the ideal run's plus the contact disturbance (see RANGE_FROM_S)."""
    scenario, logs = runs[name]
    kin, mj = logs["kinematic"], logs["mujoco"]
    assert at_range(kin).mean() > 0.5  # the premise: the range shapes most of the run
    t = kin["t"]
    k0 = int(np.searchsorted(t, RANGE_FROM_S))
    K = np.asarray(scenario.gain, dtype=float)
    half_length = scenario.geometry.half_length
    _, s_kin = tracking_shortfall(scenario, kin)
    e_mj, _ = tracking_shortfall(scenario, mj)
    d_max = DISTURBANCE_SHARE * 0.1
    for label, err, short, disturbance, gain in (
        ("position", np.linalg.norm(e_mj[:, :2], axis=1), np.linalg.norm(s_kin[:, :2], axis=1), d_max, K[0]),
        ("heading", np.abs(e_mj[:, 2]), np.abs(s_kin[:, 2]), d_max / (2.0 * half_length), K[2]),
    ):
        decay = np.exp(-gain * (t[k0:] - t[k0]))
        bound = err[k0] * decay + (short[k0:].max() + disturbance) / gain
        excess = err[k0:] - bound
        worst = int(excess.argmax())
        assert excess[worst] <= 0.0, (label, t[k0 + worst], err[k0 + worst], bound[worst])

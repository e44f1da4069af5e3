"""The ring-overlap check (logged qpos posed on models/scene7.xml, mj_geomDistance between the
rollers of neighbouring units): it sees the touch angle, and on a short fig10 run it separates the model with
self-collision (at most 2 mm) from the earlier one whose rings pass through each other."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from snake.backends.mujoco_backend import MujocoBackend, MujocoSettings
from snake.model.bend_range import ring_touch_angle
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state
from snake.run.pipeline import CommandPipeline, PipelineSettings
from snake.run.runner import model_params_for
from snake.run.simulate import RunAborted, simulate
from snake.scenarios import get_scenario
from snake.tools.overlap import ring_overlap

SCENE7 = Path(__file__).resolve().parents[1] / "models" / "scene7.xml"
# The required bound on the deepest overlap of neighbouring rings in a fig10 MuJoCo run at the paper geometry.
OVERLAP_MAX = 2e-3
SHORT_RUN = 1.0  # s of fig10: joints 3, 5 and 6 reach the 40 deg touch angle within 0.4 s


def test_overlap_is_zero_below_the_touch_angle_and_positive_above():
    """Joint 4 yawed 0.5 deg below and 2 deg above the closed-form touch angle; roll 0 puts a roller of each
    ring in the bend plane (N = 8), the worst phase, so the touch angle is exact here."""
    p = ModelParams()
    model = mujoco.MjModel.from_xml_path(str(SCENE7))
    touch = ring_touch_angle(p)
    rows = []
    for angle in (touch - math.radians(0.5), touch + math.radians(2.0), 0.0):
        phi = np.zeros(p.n_units)
        phi[3] = angle
        rows.append(qpos_for_planar_state(model, p, [0.0, 0.0, 0.0], phi, np.zeros(p.n_units)))
    r = ring_overlap(np.array(rows), SCENE7, every=1)
    assert r.depth[0] == 0.0 and r.depth[2] == 0.0
    assert r.depth[1] > 1e-4 and r.deepest_joint == 4


def test_qpos_of_another_model_is_refused():
    with pytest.raises(ValueError, match="needs"):
        ring_overlap(np.zeros((3, 10)), SCENE7)


@pytest.fixture(scope="module")
def short_fig10():
    """{self_collision: log} of SHORT_RUN s of fig10 on MuJoCo at the paper geometry, the command pipeline
    keeping the joints 0.35 rad inside +-pi/2 only (not at the rings' 39.6 deg) and the servo's joint limit off,
    so the rings are driven into
    each other: with self-collision the snake then jams and tips (the run stops before SHORT_RUN; its log up to
    there is used)."""
    scenario = get_scenario("fig10").replace(duration=SHORT_RUN)
    logs = {}
    for on in (True, False):
        params = model_params_for(scenario, self_collision=on)
        margin_only = CommandPipeline(
            PipelineSettings(), dataclasses.replace(params, self_collision=False), scenario.control_dt
        )
        backend = MujocoBackend(
            params=params, control_dt=scenario.control_dt, settings=MujocoSettings(joint_limit=False)
        )
        try:
            logs[on] = simulate(scenario, backend, pipeline=margin_only, progress=False)
        except RunAborted as stopped:
            logs[on] = stopped.log
    return logs


@pytest.mark.parametrize("self_collision", [True, False])
def test_short_fig10_run_keeps_rings_apart_only_with_self_collision(short_fig10, self_collision):
    r = ring_overlap(short_fig10[self_collision]["qpos"], SCENE7, every=5)
    if self_collision:
        assert r.deepest <= OVERLAP_MAX
    else:
        assert r.deepest > 5 * OVERLAP_MAX  # the rings interpenetrate: the check can fail


def test_ring_contact_force_is_logged_at_the_joints_whose_rings_touch(short_fig10):
    """Joints whose |phi| stays 3 deg below the touch angle carry no ring force; the rings of some joint that
    reached the touch angle press; without self-collision no robot-robot force at all."""
    touch = ring_touch_angle(ModelParams())
    log = short_fig10[True]
    force, reach = log["ring_contact_force"], np.abs(log["phi"]).max(axis=0)
    assert force.shape == log["phi"].shape and np.all(force >= 0.0)
    clear_of = reach < touch - math.radians(3.0)
    assert clear_of.any() and np.all(force[:, clear_of] == 0.0)
    assert force[:, reach >= touch - math.radians(0.5)].max() > 0.1
    assert not short_fig10[False]["ring_contact_force"].any()
    assert not short_fig10[False]["other_self_contact_force"].any()


def test_contact_summary_of_a_run_directory(tmp_path):
    """A short fig9 run on both backends: the summary reads both logs and the clear geometry's scene file, and
    its numbers are those of the logs."""
    from snake.run.runner import run_scenario, scenario_for_geometry
    from snake.tools.overlap import contact_summary, contact_table

    scenario = scenario_for_geometry(get_scenario("fig9").replace(duration=0.5), "clear")
    model = model_params_for(scenario, geometry="clear")
    logs = run_scenario(scenario, ["kinematic", "mujoco"], tmp_path, model=model, progress=False)
    models_dir = SCENE7.parent
    s = contact_summary(tmp_path, model_path=models_dir / "scene7_clear.xml")
    assert (s["scenario"], s["geometry"], s["completed"]) == ("fig9", "clear", True)
    assert s["t_end"] == pytest.approx(logs["mujoco"]["t"][-1])
    assert s["deepest_overlap_m"] == 0.0 and s["at_limit_fraction"] == 0.0
    assert s["ring_force_max_n"] == logs["mujoco"]["ring_contact_force"].max()
    for name in ("kinematic", "mujoco"):
        omega, target = logs[name]["omega"][-1, :2], logs[name]["omega_d"][-1, :2]
        assert s["final_error_m"][name] == pytest.approx(float(np.linalg.norm(omega - target)))
    assert contact_table([s]).count("\n") == 2

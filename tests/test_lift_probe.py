"""The lift probe (snake.tools.lift_probe, docs/sinus-lifting.md): a short MuJoCo run of fig12's snake with group
{2, 5, 8} lifted as tents, checked against the weight of the model and the commanded geometry."""

import math

import numpy as np
import pytest

from snake.tools.lift_probe import LiftProbeSettings, lift_probe, support_margin, sway_period


def test_support_margin_is_the_signed_distance_to_the_hull():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]])
    assert support_margin(np.array([0.5, 0.5]), square) == pytest.approx(0.5)
    assert support_margin(np.array([0.9, 0.5]), square) == pytest.approx(0.1)
    assert support_margin(np.array([2.0, 0.5]), square) == pytest.approx(-1.0)
    assert support_margin(np.array([2.0, 2.0]), square) == pytest.approx(-math.sqrt(2))
    assert support_margin(np.array([0.5, 0.5]), square[:2]) == -math.inf


def test_sway_period_of_a_noisy_decaying_sine():
    dt = 0.002
    t = np.arange(0, 10, dt)
    signal = np.exp(-0.2 * t) * np.sin(2 * np.pi * t / 3.1) + 0.01 * np.random.default_rng(0).normal(size=t.size)
    # a decaying signal's mean is off its equilibrium, which shifts the later crossings: 3 % here
    assert sway_period(signal, dt) == pytest.approx(3.1, rel=0.03)
    steady = np.sin(2 * np.pi * t / 3.1) + 0.01 * np.random.default_rng(1).normal(size=t.size)
    assert sway_period(steady, dt) == pytest.approx(3.1, rel=0.005)
    assert math.isnan(sway_period(t, dt))  # a ramp crosses its mean once


def test_settings_are_validated():
    with pytest.raises(ValueError, match="levels"):
        LiftProbeSettings(levels=(0.0, 0.2, 0.1))
    with pytest.raises(ValueError, match="levels"):
        LiftProbeSettings(levels=(-0.1,))
    with pytest.raises(ValueError, match="average_time"):
        LiftProbeSettings(hold_time=0.1, average_time=0.2)
    with pytest.raises(ValueError, match="group"):
        LiftProbeSettings(group=(0, 3))
    with pytest.raises(ValueError, match="tents overlap"):
        lift_probe(LiftProbeSettings(group=(2, 3), levels=(0.0,), settle_time=0.0, hold_time=0.01,
                                     average_time=0.01))


def test_lifting_group_258_as_tents_unloads_the_tents_and_keeps_the_snake_standing():
    result = lift_probe(LiftProbeSettings(levels=(0.0, 0.2), settle_time=0.2, ramp_time=0.2, hold_time=0.3,
                                          average_time=0.1))
    lifted = np.array(result["lifted_units"]) - 1
    assert result["lifted_units"] == [2, 3, 5, 6, 8, 9]
    assert result["grounded_units"] == [1, 4, 7]
    flat, up = result["levels"]
    weight = result["weight"]
    for level in (flat, up):  # at rest the ground carries the whole weight (masses of the compiled model)
        assert level["total_normal"] == pytest.approx(weight, rel=0.02)
        assert level["self_contact_force"] == 0.0
    assert min(np.array(flat["normal_force"])[lifted]) > 1.0  # every tent unit stands on the ground when flat
    assert set(up["off_ground"]) >= set(result["lifted_units"])
    assert np.all(np.array(up["normal_force"])[lifted] == 0.0)
    # the rings of the tents clear the ground by about l sin(e) (1 cm at e = 0.2), less the servo's sag
    assert np.min(np.array(up["clearance"])[lifted]) > 0.005
    np.testing.assert_allclose(up["elevation_measured"], up["elevation_commanded"], atol=0.03)
    assert up["grounded_share"] + up["head_share"] == pytest.approx(1.0)
    assert up["margin"] > 0.01  # the centre of mass stays inside the loaded contacts
    assert up["head_tilt"] < 0.01

"""The comparison metrics on synthetic logs with known answers."""

import numpy as np
import pytest

from snake.analysis.compare import comparison_metrics, path_length

# Metrics are sums and square roots of a few thousand doubles: rounding < 1e-12 relative.
TOL = 1e-9


def synthetic_log(T=201, n=4, offset=(0.0, 0.0), heading_offset=0.0, slip=None):
    t = np.linspace(0.0, 2.0, T)
    omega = np.stack(
        [0.1 * t + offset[0], np.zeros(T) + offset[1], np.full(T, np.pi + heading_offset)], axis=1
    )
    log = {
        "t": t,
        "omega": omega,
        "omega_d": np.stack([0.1 * t, np.zeros(T), np.full(T, np.pi)], axis=1),
        "phi": np.tile(np.linspace(0.1, 0.4, n), (T, 1)),
    }
    if slip is not None:
        log["slip"] = np.full((T, n), slip)
        log["roll_velocity"] = np.full((T, n), 0.2)
        log["axial_force"] = np.full((T, n), 0.037)
        log["tilt"] = np.full((T, n), np.radians(1.0))
    return log


def test_path_offset_by_1cm_gives_1cm():
    kin = synthetic_log()
    mj = synthetic_log(offset=(0.0, 0.01), slip=0.002)
    m = comparison_metrics(kin, mj, unit_weight=3.7)
    assert m["head_deviation_rms_m"] == pytest.approx(0.01, abs=TOL)
    assert m["head_deviation_max_m"] == pytest.approx(0.01, abs=TOL)
    assert m["head_path_length_m"] == pytest.approx(0.2, abs=TOL)  # 0.1 m/s for 2 s
    assert m["head_deviation_rms_percent_of_path"] == pytest.approx(5.0, abs=1e-6)
    assert m["tracking_mujoco"]["position_rms_m"] == pytest.approx(0.01, abs=TOL)
    assert m["tracking_kinematic"]["position_max_m"] == pytest.approx(0.0, abs=TOL)
    assert m["slip_per_unit"]["rms_m_s"] == pytest.approx([0.002] * 4, abs=TOL)
    assert m["slip_per_unit"]["rms_percent_of_roll_speed"] == pytest.approx([1.0] * 4, abs=1e-6)
    assert m["axial_drag_per_unit"]["mean_percent_of_unit_weight"] == pytest.approx([1.0] * 4, abs=1e-6)
    assert m["tilt_max_deg"] == pytest.approx(1.0, abs=1e-9)


def test_heading_and_joint_deviation_wrap_around():
    kin = synthetic_log()
    mj = synthetic_log(heading_offset=2 * np.pi - 0.05)  # 0.05 rad the other way round
    mj["phi"][:, 1] += 0.02
    m = comparison_metrics(kin, mj, unit_weight=3.7)
    assert m["heading_error_rms_rad"] == pytest.approx(0.05, abs=TOL)
    assert m["relative_angle_deviation"]["joint2"]["rms_rad"] == pytest.approx(0.02, abs=TOL)
    assert m["relative_angle_deviation"]["joint4"]["max_rad"] == pytest.approx(0.0, abs=TOL)


def test_mismatched_sampling_is_rejected():
    kin = synthetic_log()
    mj = synthetic_log()
    mj["t"] = mj["t"] * 1.01
    with pytest.raises(ValueError, match="same times"):
        comparison_metrics(kin, mj, unit_weight=3.7)


def test_path_length_of_a_square():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)
    assert path_length(square) == pytest.approx(4.0)

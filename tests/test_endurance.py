"""The endurance check counts every NaN and inf of the log before anything is dropped (a NaN anywhere, even
among otherwise finite values, fails it); only det_ATA_motion's documented NaNs (no motion group) are allowed."""

import numpy as np

from snake.tools import endurance as endurance_tool


def fake_log(T=50, n=6, grouped=False):
    t = np.arange(T) * 0.01
    return {
        "t": t,
        "omega": np.zeros((T, 3)),
        "omega_d": np.zeros((T, 3)),
        "phi": np.full((T, n), 0.3),
        "tilt": np.zeros((T, n)),
        "motion_group": np.zeros(T, dtype=int) if grouped else np.full(T, -1),
        "det_ATA_motion": np.full(T, 2e-3) if grouped else np.full(T, np.nan),
        "damped": np.zeros(T, dtype=bool),
    }


def test_nonfinite_counts_counts_every_nan_and_inf_but_not_the_documented_ones():
    log = fake_log()
    assert endurance_tool.nonfinite_counts(log) == {"nan": {}, "inf": {}}  # det_ATA_motion NaN by design
    log["phi"][3, 2] = np.nan
    log["phi"][7, 0] = np.nan
    log["omega"][4, 1] = -np.inf
    assert endurance_tool.nonfinite_counts(log) == {"nan": {"phi": 2}, "inf": {"omega": 1}}


def test_nonfinite_counts_flags_nan_det_of_an_existing_motion_group():
    log = fake_log(grouped=True)
    log["det_ATA_motion"][10:13] = np.nan  # a motion group exists (motion_group 0): these are real NaNs
    assert endurance_tool.nonfinite_counts(log)["nan"] == {"det_ATA_motion": 3}


def test_endurance_report_is_not_finite_when_the_log_holds_a_nan(monkeypatch, tmp_path):
    """The whole report path (no MuJoCo: the backend and the run are replaced by a log with one NaN)."""
    log = fake_log()
    log["tilt"][20, 4] = np.nan
    monkeypatch.setattr(endurance_tool, "make_backend", lambda name, scenario: None)
    monkeypatch.setattr(endurance_tool, "simulate", lambda scenario, backend, **kwargs: log)
    report = endurance_tool.endurance("fig12", 0.5, progress=False)
    assert report["completed"]
    assert not report["all_finite"]
    assert report["nan_count"] == {"tilt": 1} and report["inf_count"] == {}

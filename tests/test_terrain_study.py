"""The terrain study (snake.tools.terrain_study): each metric on synthetic logs with known answers, the tip-over
classification on a real MuJoCo run, and the CLI on a tiny study (outputs, --force, bad specs)."""

import csv
import json
import math

import numpy as np
import pytest

from snake.cli import main
from snake.run.simulate import RunAborted
from snake.tools import terrain_study as study

DT = 0.01  # s, the paper scenarios' control step
N_UNITS = 6
#: Float round-off of sums over ~10^3 samples of values ~1 (relative).
ROUND_OFF = 1e-9


def moving_log(speed_of_t, duration=20.0, direction=(1.0, 0.0), target_direction=(1.0, 0.0), n=N_UNITS):
    """A synthetic MuJoCo-like log: every unit centre moves along ``direction`` at speed_of_t(t) m/s (integrated
    exactly by the caller's closed form: speed_of_t returns (speed, distance)); the target moves at 0.1 m/s along
    ``target_direction``; no slip, no power."""
    t = np.arange(round(duration / DT) + 1) * DT
    _, distance = speed_of_t(t)
    d = np.asarray(direction, float) / np.hypot(*direction)
    offsets = np.stack([-0.1 * np.arange(n), np.zeros(n)], axis=1)  # a straight snake along -x
    unit_xy = offsets[None, :, :] + distance[:, None, None] * d[None, None, :]
    e = np.asarray(target_direction, float) / np.hypot(*target_direction)
    omega_d = np.zeros((t.size, 3))
    omega_d[:, :2] = 0.1 * t[:, None] * e[None, :]
    omega = omega_d.copy()
    return {"t": t, "unit_xy": unit_xy, "omega_d": omega_d, "omega": omega, "slip": np.zeros((t.size, n)),
            "actuator_power": np.zeros(t.size)}


def constant(v):
    return lambda t: (np.full_like(t, v), v * t)


def stops_at(v, t_stop):
    return lambda t: (np.where(t < t_stop, v, 0.0), v * np.minimum(t, t_stop))


def test_constant_speed_log_gives_its_speed_and_progress_and_never_stalls():
    v, duration = 0.08, 20.0
    log = moving_log(constant(v), duration)
    assert study.progress(log) == pytest.approx(v * duration, rel=ROUND_OFF)
    assert study.mean_speed(log) == pytest.approx(v, rel=ROUND_OFF)
    assert study.stall_time(log["t"], study.centre_progress(log)) is None
    assert study.run_metrics(log)["stall_time_s"] is None


def test_progress_is_the_projection_on_the_targets_direction():
    """A snake moving at 45 deg to the target's line progresses at v cos(45 deg); across it, not at all."""
    v, duration = 0.1, 10.0
    oblique = moving_log(constant(v), duration, direction=(1.0, 1.0), target_direction=(0.0, 1.0))
    assert study.progress(oblique) == pytest.approx(v * duration * math.cos(math.pi / 4), rel=ROUND_OFF)
    across = moving_log(constant(v), duration, direction=(1.0, 0.0), target_direction=(0.0, -1.0))
    assert abs(study.progress(across)) < ROUND_OFF
    np.testing.assert_allclose(study.travel_direction(oblique["omega_d"]), [0.0, 1.0], atol=ROUND_OFF)


def test_travel_direction_of_a_standing_target_is_an_error():
    with pytest.raises(ValueError, match="does not move"):
        study.travel_direction(np.zeros((10, 3)))


def test_a_log_that_stops_at_3_s_stalls_at_8_s():
    """Moving at v until t = 3 s, then still: the progress over [t - 5, t] is v (8 - t) for 3 <= t - 5... i.e.
    for t in [5, 8], so it drops below the threshold at t = 8 - threshold / v; with a vanishing threshold at
    8 s (the 5 s window's definition). One sample of tolerance: the answer is the first sample past it."""
    v = 0.1
    log = moving_log(stops_at(v, 3.0), 20.0)
    p = study.centre_progress(log)
    expected = 8.0 - study.STALL_THRESHOLD / v
    assert study.stall_time(log["t"], p) == pytest.approx(expected, abs=DT + ROUND_OFF)
    assert study.stall_time(log["t"], p, threshold=1e-9) == pytest.approx(8.0, abs=DT + ROUND_OFF)
    assert study.stall_time(log["t"], p, window=2.0, threshold=1e-9) == pytest.approx(5.0, abs=DT + ROUND_OFF)


def test_a_log_shorter_than_the_window_never_stalls():
    log = moving_log(constant(0.0), 4.0)
    assert study.stall_time(log["t"], study.centre_progress(log)) is None


def test_going_backwards_is_a_stall():
    log = moving_log(constant(-0.05), 10.0)
    assert study.stall_time(log["t"], study.centre_progress(log)) == pytest.approx(5.0, abs=ROUND_OFF)


def test_energy_of_constant_power_is_power_times_time_and_of_a_ramp_its_integral():
    P, duration = 3.5, 12.0
    log = moving_log(constant(0.0), duration)
    log["actuator_power"] = np.full(log["t"].size, P)
    assert study.energy(log) == pytest.approx(P * duration, rel=ROUND_OFF)
    a = 0.7  # W/s: the trapezoid rule is exact on a linear power
    log["actuator_power"] = a * log["t"]
    assert study.energy(log) == pytest.approx(a * duration**2 / 2, rel=ROUND_OFF)


def test_lateral_slip_is_the_rms_over_units_and_time():
    log = moving_log(constant(0.0), 10.0)
    amplitude = 0.02  # m/s, sinusoid over whole periods (1 s): RMS amplitude / sqrt(2)
    log["slip"] = amplitude * np.sin(2 * np.pi * log["t"][:-1])[:, None] * np.ones(N_UNITS)[None, :]
    assert study.lateral_slip(log) == pytest.approx(amplitude / math.sqrt(2), rel=1e-6)
    signs = np.where(np.arange(N_UNITS) % 2 == 0, 1.0, -1.0)  # units slipping in opposite senses do not cancel
    log["slip"] = amplitude * np.ones((log["t"].size, 1)) * signs[None, :]
    assert study.lateral_slip(log) == pytest.approx(amplitude, rel=ROUND_OFF)


def test_final_tracking_error_is_the_head_distance_at_the_last_sample():
    log = moving_log(constant(0.0), 2.0)
    log["omega"] = log["omega"].copy()
    log["omega"][-1, :2] += [0.3, -0.4]
    log["omega"][5, :2] += [10.0, 10.0]  # an earlier error does not count
    assert study.final_tracking_error(log) == pytest.approx(0.5, rel=ROUND_OFF)


def test_run_metrics_of_a_log_that_stopped_before_t0():
    metrics = study.run_metrics({"t": np.zeros(0), "unit_xy": np.zeros((0, N_UNITS, 2)),
                                 "omega_d": np.zeros((0, 3)), "omega": np.zeros((0, 3)),
                                 "slip": np.zeros((0, N_UNITS)), "actuator_power": np.zeros(0)}, tip_time=0.0)
    assert metrics["progress_m"] == 0.0 and metrics["energy_J"] == 0.0
    assert metrics["tipped"] and metrics["tip_time_s"] == 0.0 and metrics["stall_time_s"] is None


@pytest.mark.parametrize("spec, slug", [("flat", "flat"), ("slope:5", "slope-5"),
                                        ("rough:0.01:0.2:3", "rough-0.01-0.2-3"), ("slope:-5", "slope--5")])
def test_terrain_slug(spec, slug):
    assert study.terrain_slug(spec) == slug


def test_the_tilt_check_is_recorded_as_a_tip_over_with_its_time_and_partial_log(tmp_path, monkeypatch):
    """A real MuJoCo run on rough ground with the tilt limit lowered to 5 deg (above the units' tilt at rest on
    2 cm bumps, below what they reach crawling over them) stops by the tilt check after t = 0: the study calls it
    a tip-over, keeps the partial log and scores it, the tip at the control step after the last sample."""
    monkeypatch.setattr(study, "TIP_OVER_TILT", math.radians(5.0))
    row = study.run_one("omni-composite", "rough:0.02", out=str(tmp_path), duration=4.0, geometry="clear",
                        video=False, force=False, progress_bar=False, command=None)
    assert row["status"] == "tipped" and row["tipped"], row["failure"]
    assert 0.0 < row["tip_time_s"] < 4.0
    assert row["tip_time_s"] == pytest.approx(row["t_end_s"] + DT, abs=ROUND_OFF)
    assert (tmp_path / "omni-composite" / "rough-0.02" / "mujoco.incomplete.npz").exists()
    assert not (tmp_path / "omni-composite" / "rough-0.02" / "mujoco.npz").exists()


def test_other_divergences_are_failed_not_tipped(tmp_path, monkeypatch):
    log = moving_log(constant(0.1), 3.0)

    def diverge(*args, **kwargs):
        raise RunAborted("fig9 on mujoco stopped: t = 3.010 s: non-finite state at joint unit1_roll", log)

    monkeypatch.setattr(study, "run_scenario", diverge)
    row = study.run_one("omni-composite", "flat", out=str(tmp_path), duration=3.0, geometry="clear",
                        video=False, force=False, progress_bar=False, command=None)
    assert row["status"] == "failed" and not row["tipped"] and row["tip_time_s"] is None
    assert row["progress_m"] == pytest.approx(0.3, rel=ROUND_OFF)
    assert "non-finite" in row["failure"]


TINY = ["terrain-study", "--duration", "1", "--terrains", "flat,slope:5", "--cases", "omni-composite,wheeled-eq8",
        "--quiet"]


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("terrain") / "study"
    assert main([*TINY, "--out", str(out)]) == 0
    return out


def test_cli_writes_the_table_the_json_and_the_plot(tiny_study):
    data = json.loads((tiny_study / "study.json").read_text())
    assert [(r["case"], r["terrain"]) for r in data["runs"]] == [
        ("omni-composite", "flat"), ("omni-composite", "slope:5"), ("wheeled-eq8", "flat"), ("wheeled-eq8", "slope:5")]
    with open(tiny_study / "study.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(study.METRIC_COLUMNS) and len(rows) == 5
    assert (tiny_study / "study.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for r in data["runs"]:
        assert r["status"] == "completed" and r["t_end_s"] == pytest.approx(1.0)
        assert (tiny_study / r["run_dir"] / "config.json").exists()


def test_cli_progress_and_energy_agree_with_the_run_logs(tiny_study):
    """study.json against the run's own npz, recomputed here without the metric functions: the centre's x
    (the target runs along +x) and the trapezoid sum of the power."""
    data = json.loads((tiny_study / "study.json").read_text())
    for r in data["runs"]:
        log = np.load(tiny_study / r["run_dir"] / "mujoco.npz")
        x = log["unit_xy"][:, :, 0].mean(axis=1)
        assert r["progress_m"] == pytest.approx(x[-1] - x[0], rel=1e-9, abs=1e-12)
        p, t = log["actuator_power"], log["t"]
        assert r["energy_J"] == pytest.approx(float(np.sum((p[1:] + p[:-1]) / 2 * np.diff(t))), rel=1e-9)
        config = json.loads((tiny_study / r["run_dir"] / "config.json").read_text())
        assert config["model"]["robot"] == r["robot"]
        assert config["model"]["roll_radius"] == 0.045  # the clear preset for both robots
        assert config["mujoco_settings"]["max_tilt"] == pytest.approx(study.TIP_OVER_TILT)


def test_cli_refuses_to_overwrite_without_force(tiny_study, capsys):
    before = (tiny_study / "study.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main([*TINY, "--out", str(tiny_study)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--force" in err
    assert (tiny_study / "study.json").stat().st_mtime_ns == before


def test_cli_overwrites_with_force(tiny_study):
    """One of TINY's runs (the overwrite does not depend on how many): study.json is rewritten, with that run."""
    before = (tiny_study / "study.json").stat().st_mtime_ns
    one = ["terrain-study", "--duration", "1", "--terrains", "flat", "--cases", "omni-composite", "--quiet"]
    assert main([*one, "--out", str(tiny_study), "--force"]) == 0
    assert (tiny_study / "study.json").stat().st_mtime_ns > before
    runs = json.loads((tiny_study / "study.json").read_text())["runs"]
    assert [(r["case"], r["terrain"]) for r in runs] == [("omni-composite", "flat")]


@pytest.mark.parametrize("argument, value, message", [
    ("--terrains", "flat,slope:abc", "DEG"),
    ("--terrains", "lava", "lava"),
    ("--cases", "omni-composite,hovercraft", "hovercraft"),
    ("--geometry", "huge", "huge"),
])
def test_cli_bad_option_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, argument, value, message):
    out = tmp_path / "study"
    args = {"--terrains": "flat", "--cases": "omni-composite", "--geometry": "clear"} | {argument: value}
    argv = ["terrain-study", "--duration", "1", "--out", str(out), "--quiet"]
    for key, v in args.items():
        argv += [key, v]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error:") and message in err
    assert not out.exists()

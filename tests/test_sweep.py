"""Sweeps (snake.tools.sweep): the spec is checked before anything runs, every point becomes one row, failing
points are rows too, a rerun resumes, and SIGTERM keeps the finished rows. Ray tests share one local instance
on 2 CPUs; the points are short (kinematic runs of 0.3 s, MuJoCo runs of 0.2 s)."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from snake.analysis.compare import load_log
from snake.tools.sweep import build_point, csv_columns, expand_points, parse_spec, run_sweep
from snake.tools.sweep_io import METRICS, MODEL_METRICS, SweepError, parse_cell, read_results, row_text

ROOT = Path(__file__).resolve().parents[1]
SIGTERM_TIMEOUT_S = 120.0  # a generous ceiling for Ray start + 1 point on 2 shared cores; typical is ~15 s


def spec(grid=None, random=None, **top):
    data = {"base": "fig9", "backend": "kinematic", "duration": 0.3, **top}
    if grid is not None:
        data["grid"] = grid
    if random is not None:
        data["random"] = random
    return parse_spec(data)


# ------------------------------------------------------------------------------------------- spec checks
@pytest.mark.parametrize(
    ("grid", "named"),
    [
        ({"model": {"n_roller": [6, 8]}}, "model.n_roller"),  # unknown field
        ({"modle": {"n_rollers": [6, 8]}}, "modle.n_rollers"),  # unknown namespace
        ({"model": {"n_rollers": [6.5, 8]}}, "model.n_rollers"),  # wrong type: int field
        ({"model": {"n_rollers": []}}, "model.n_rollers"),  # empty list
        ({"model": {"n_rollers": 8}}, "model.n_rollers"),  # not a list
        ({"controller": {"eps": ["big"]}}, "controller.eps"),  # wrong type: float option
        ({"controller": {"configuration_rows": [[1, 3.5, 5]]}}, "controller.configuration_rows"),
        ({"scenario": {"gain": [[1.0, 1.0]]}}, "scenario.gain"),  # 3 numbers needed
        ({"scenario": {"name": ["x"]}}, "scenario.name"),  # not a field a sweep may replace
        ({"pipeline": {"motor_rate_budget": ["off"]}}, "pipeline.motor_rate_budget"),
        ({"mujoco": {"settle_tme": [0.1]}}, "mujoco.settle_tme"),
    ],
)
def test_malformed_key_or_value_is_refused_naming_the_key(grid, named) -> None:
    with pytest.raises(SweepError, match=named.replace(".", r"\.")):
        spec(grid=grid)


def test_malformed_top_level_is_refused() -> None:
    with pytest.raises(SweepError, match="backend"):
        spec(grid={"controller": {"eps": [0.1]}}, backend="bullet")
    with pytest.raises(SweepError, match="base"):
        spec(grid={"controller": {"eps": [0.1]}}, base="fig99")
    with pytest.raises(SweepError, match="exactly one"):
        spec()
    with pytest.raises(SweepError, match="seed"):
        spec(random={"n": 2, "seed": -1, "controller": {"eps": {"low": 0.1, "high": 0.2}}})
    with pytest.raises(SweepError, match="controller.law_name"):
        spec(random={"n": 2, "controller": {"law_name": {"low": 0.1, "high": 0.2}}})


def test_grid_is_every_combination_in_spec_order() -> None:
    s = spec(grid={"controller": {"eps": [0.05, 0.1]}, "scenario": {"gain": [[1, 1, 1], [2, 2, 2], [3, 3, 3]]}})
    expected = [
        {"controller.eps": e, "scenario.gain": (g, g, g)} for e in (0.05, 0.1) for g in (1.0, 2.0, 3.0)
    ]
    assert expand_points(s) == expected


def test_random_points_are_seeded_and_within_their_ranges() -> None:
    table = {
        "n": 20,
        "seed": 3,
        "controller": {"eps": {"low": 0.01, "high": 0.2, "log": True}, "configuration_rows": [[1, 3, 5], [2, 4, 5]]},
        "model": {"n_rollers": {"low": 6, "high": 9}, "contact_timeconst": [0.004, 0.04]},
        "pipeline": {"start_ramp": {"choices": [0.0, 0.5]}},
    }
    a, b = expand_points(spec(random=table)), expand_points(spec(random={**table, "seed": 3}))
    c = expand_points(spec(random={**table, "seed": 4}))
    assert a == b and a != c and len(a) == 20
    assert all(0.01 <= p["controller.eps"] <= 0.2 for p in a)
    assert {p["controller.configuration_rows"] for p in a} <= {(1, 3, 5), (2, 4, 5)}
    assert all(isinstance(p["model.n_rollers"], int) and 6 <= p["model.n_rollers"] <= 9 for p in a)
    assert all(0.004 <= p["model.contact_timeconst"] <= 0.04 for p in a)  # a [low, high] list is a range
    assert {p["pipeline.start_ramp"] for p in a} <= {0.0, 0.5}
    with pytest.raises(SweepError, match=r"model\.contact_timeconst.*range is \[low, high\]"):
        spec(random={"n": 2, "model": {"contact_timeconst": [0.004, 0.01, 0.04]}})


def test_build_point_replaces_fields_in_every_namespace() -> None:
    s = spec(grid={"model": {"roll_radius": [0.12]}}, fixed={
        "model": {"n_rollers": 12},
        "controller": {"eps": 0.2},
        "scenario": {"gain": [2, 2, 2]},
        "pipeline": {"motor_rate_budget": "none"},
        "mujoco": {"position_gain": 5.0},
    })
    scenario, model, settings, shaping = build_point(s, expand_points(s)[0])
    assert scenario.geometry.roll_radius == 0.12 and model.roll_radius == 0.12  # both backends see R
    assert model.n_rollers == 12
    assert scenario.controller.kwargs == {"configuration_rows": (1, 3, 5), "eps": 0.2, "xi": 1.0}
    assert scenario.gain == (2.0, 2.0, 2.0) and scenario.duration == 0.3
    assert shaping.motor_rate_budget is None and shaping.start_ramp == 0.5
    assert settings.position_gain == 5.0


def test_a_geometry_preset_sets_the_robot_and_the_control_law_alike() -> None:
    from snake.model.params import GEOMETRIES

    s = spec(grid={"model": {"n_rollers": [8]}}, geometry="clear")
    scenario, model, _, _ = build_point(s, expand_points(s)[0])
    assert model.geometry == "clear"
    assert scenario.geometry.roll_radius == model.roll_radius == GEOMETRIES["clear"]["roll_radius"]
    with pytest.raises(SweepError, match="geometry"):
        spec(grid={"model": {"n_rollers": [8]}}, geometry="round")


def test_a_torn_last_line_is_dropped_and_cut(tmp_path: Path) -> None:
    path = tmp_path / "results.csv"
    path.write_text("point,status\na,ok\nb,failed\nc,o")
    header, rows = read_results(path, repair=True)
    assert header == ["point", "status"] and [r["point"] for r in rows] == ["a", "b"]
    assert path.read_text() == "point,status\na,ok\nb,failed\n"


# ------------------------------------------------------------------------------------------- on Ray
@pytest.mark.parametrize("value", [None, 0.1, 1e-300, -3, "eq8", (1, 3, 5), ((1, 4), (2, 5))])
def test_a_parameter_cell_reads_back_as_the_value_written(value) -> None:
    """sweep writes the cells and sweep-report reads them (snake.tools.sweep_io): floats exactly, None and
    nested tuples included."""
    text = row_text(["a", "b"], {"a": value, "b": "x"})
    cell, other = next(csv.reader([text]))
    assert other == "x"
    assert parse_cell(cell) == value and type(parse_cell(cell)) is type(value)


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_2x2_grid_gives_4_rows_with_finite_metrics(local_ray, tmp_path: Path) -> None:
    s = spec(grid={"controller": {"eps": [0.05, 0.1]}, "scenario": {"gain": [[0.5, 0.5, 0.5], [2, 2, 2]]}})
    summary = run_sweep(s, tmp_path, say=lambda _: None)
    header, rows = read_results(tmp_path / "results.csv")
    assert header == csv_columns(s) and len(rows) == 4 and summary["ran"] == 4
    assert {(r["controller.eps"], r["scenario.gain"]) for r in rows} == {
        (e, g) for e in ("0.05", "0.1") for g in ("[0.5, 0.5, 0.5]", "[2.0, 2.0, 2.0]")
    }
    for r in rows:
        assert r["status"] == "ok", r["error"]
        metrics = [c for c in header if c in METRICS]
        # only what this backend measures, and the model's own bend range
        assert metrics and all(m.startswith("kinematic_") or m in MODEL_METRICS for m in metrics)
        for m in metrics:
            assert math.isfinite(float(r[m])), m
        # the row is the point's own log, recomputed here from its folder
        log = load_log((tmp_path / r["out_dir"]) / "kinematic.npz")
        err = np.hypot(*(log["omega"][-1, :2] - log["omega_d"][-1, :2]))
        assert float(r["kinematic_final_error_m"]) == pytest.approx(err, rel=1e-12)
        config = json.loads(((tmp_path / r["out_dir"]) / "config.json").read_text())
        assert config["scenario"]["controller"]["options"]["eps"] == float(r["controller.eps"])
    # eq. (8): the head error obeys e' = -K e + (terms the gain rejects): a 4x larger K tracks the moving
    # target more closely
    rms = {(r["controller.eps"], json.loads(r["scenario.gain"])[0]): float(r["kinematic_tracking_rms_m"])
           for r in rows}
    for e in ("0.05", "0.1"):
        assert rms[(e, 2.0)] < rms[(e, 0.5)]
    # the report: one figure per varied key, a heatmap for the 2-D grid, a table line per row
    from snake.tools.sweep_report import format_results, plot_sweep

    drawn = {p.name for p in plot_sweep(tmp_path)}
    assert drawn == {"vs_controller.eps.png", "vs_scenario.gain.png", "heatmap.png"}
    assert all((tmp_path / name).stat().st_size > 0 for name in drawn)
    assert sum(line.count(" ok ") for line in format_results(tmp_path).splitlines()) == 4
    # a rerun skips every finished point
    again = run_sweep(s, tmp_path, say=lambda _: None)
    assert (again["skipped"], again["ran"]) == (4, 0)
    assert len(read_results(tmp_path / "results.csv")[1]) == 4


def test_refused_and_diverging_points_are_rows_and_the_others_complete(local_ray, tmp_path: Path) -> None:
    s = spec(
        grid={"model": {"n_rollers": [2, 8]}, "mujoco": {"max_tilt": [1e-9, 0.5]}},
        backend="both",
        duration=0.2,
    )
    run_sweep(s, tmp_path, say=lambda _: None)
    rows = {(r["model.n_rollers"], r["mujoco.max_tilt"]): r for r in read_results(tmp_path / "results.csv")[1]}
    assert len(rows) == 4
    for tilt in ("1e-09", "0.5"):
        assert rows[("2", tilt)]["status"] == "failed"
        assert "n_rollers" in rows[("2", tilt)]["error"] and "\n" not in rows[("2", tilt)]["error"]
    diverged = rows[("8", "1e-09")]
    assert diverged["status"] == "diverged" and "tilt" in diverged["error"]
    assert str(tmp_path) not in diverged["error"]  # paths relative to DIR
    ok = rows[("8", "0.5")]
    assert ok["status"] == "ok", ok["error"]
    for m in ("head_deviation_rms_m", "slip_rms_m_s", "drag_mean_N", "tilt_max_deg", "mujoco_min_det_ATA_m2"):
        assert math.isfinite(float(ok[m])), m
    assert set(METRICS) <= set(ok)  # with both backends every metric has its column


def test_sigterm_keeps_finished_rows_and_the_rerun_resumes(local_ray, tmp_path: Path) -> None:
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(
        'base = "fig9"\nbackend = "kinematic"\nduration = 1.0\n[grid]\ncontroller.eps = [0.02, 0.04, 0.06, 0.08, '
        "0.1, 0.12]\n"
    )
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "snake", "sweep", str(spec_file), "--out", str(out), "--workers", "1", "--no-plots"],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )
    results = out / "results.csv"
    deadline = time.monotonic() + SIGTERM_TIMEOUT_S
    while time.monotonic() < deadline and proc.poll() is None:
        if results.exists() and len(read_results(results)[1]) >= 1:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    output, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, output
    _, kept = read_results(results)
    assert 1 <= len(kept) < 6, output
    assert results.read_text().endswith("\n")  # whole rows only
    from snake.tools.sweep import load_spec

    summary = run_sweep(load_spec(spec_file), out, say=lambda _: None)
    assert summary["skipped"] == len(kept) and summary["ran"] == 6 - len(kept)
    rows = read_results(results)[1]
    assert len(rows) == 6 and len({r["point"] for r in rows}) == 6
    assert all(r["status"] == "ok" for r in rows)


def test_quiet_sweep_prints_nothing_on_stderr_and_progress_goes_to_stderr(tmp_path: Path, cli_in_process) -> None:
    """``--quiet``: no progress line and none of Ray's INFO lines (a local instance is started for it, in a new
    interpreter); without it the progress lines are on stderr, the summary and the table on stdout (the rerun
    skips the point, so it starts no Ray: run in this process, snake.cli.main)."""
    pytest.importorskip("ray")
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text('base = "fig9"\nbackend = "kinematic"\nduration = 0.3\n[grid]\ncontroller.eps = [0.05]\n')
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    command = [sys.executable, "-m", "snake", "sweep", str(spec_file), "--out", str(out), "--workers", "1",
               "--no-plots"]
    quiet = subprocess.run([*command, "--quiet"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0 and quiet.stderr == "", quiet.stderr
    assert quiet.stdout.startswith("ran 1 points (1 ok, 0 failed, 0 diverged)"), quiet.stdout
    again = cli_in_process(*command[3:], cwd=ROOT)
    assert again.returncode == 0, again.stderr
    assert re.fullmatch(r"sweep fig9 \(kinematic\): 1 points, 1 already in .*results\.csv \(skipped\), 0 to run: "
                        r"about 0 steps, [\d.]+ MB of disk\n", again.stderr), again.stderr
    assert again.stdout.startswith("ran 0 points") and "sweep fig9" not in again.stdout

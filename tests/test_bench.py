"""The benchmark runs end to end (its smoke mode: every section of --quick and --full at the smallest sizes):
table and JSON structure, every figure finite and positive. No timing is asserted: the machine is shared, the
numbers are what ``docs/bench.md`` reports."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from snake.tools.bench.harness import REQUIRED_KEYS, TARGETS

ROW_FIELDS = ("section", "case", "metric", "unit", "median", "min", "max", "spread_pct", "repeats")
SECTIONS = ("bare", "closed_loop", "env", "ideal", "ideal_batch", "jit", "controller", "rollout", "memory")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    proc = subprocess.run([sys.executable, "-m", "snake", "bench", "--smoke", "--out", str(out)],
                          capture_output=True, text=True, timeout=300, check=True)
    return proc.stdout, json.loads(out.read_text())


def _finite_positive(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0


def test_bench_quick_json_has_the_required_keys(quick_run):
    _, result = quick_run
    for key in REQUIRED_KEYS:
        assert key in result, key
    assert set(result["closed_loop_over_bare"]) == {"fig9", "fig12"}
    for key in REQUIRED_KEYS:
        value = result[key]
        if key == "render_fps_640x480" and value is None:  # no GL context on this machine
            continue
        values = value.values() if isinstance(value, dict) else [value]
        assert all(_finite_positive(v) for v in values), (key, value)
    assert set(result["targets"]) == set(TARGETS)
    assert len(result["load_average"]["start"]) == 3


def test_bench_quick_rows_are_finite_and_positive(quick_run):
    _, result = quick_run
    rows = result["rows"]
    assert {r["section"] for r in rows} >= set(SECTIONS)
    for r in rows:
        for field in ROW_FIELDS:
            assert field in r, (field, r)
        for field in ("median", "min", "max"):
            # an overhead is a difference of two timings (closed loop - bare replay) of a smoke run's 30 control
            # steps: on a loaded machine it can come out at or below 0, so only finiteness is required of it
            check = math.isfinite if r["metric"].startswith("overhead") else _finite_positive
            assert check(r[field]), (field, r)
        assert r["min"] <= r["median"] <= r["max"], r
        assert r["repeats"] >= 1 and math.isfinite(r["spread_pct"]) and r["spread_pct"] >= 0, r
    ideal_n = {r["n_units"] for r in rows if r["section"] == "ideal" and "n_units" in r}
    assert min(ideal_n) == 6 and max(ideal_n) == 50
    replays = [r["replay_exact"] for r in rows if r["section"] == "closed_loop"]
    assert replays and all(replays), "the bare replay did not follow the closed loop's trajectory"


def test_bench_quick_prints_the_table(quick_run):
    stdout, result = quick_run
    assert stdout.startswith("| section | case | metric | median | unit | min .. max | spread | n |")
    assert stdout.count("\n| ") >= len(result["rows"])
    assert "load average" in stdout


def test_the_main_job_section_times_the_readmes_own_line():
    """`bench --main-job --fresh-clone` runs the README's main-job line verbatim: the line it finds installs the
    main job's lock and runs fig9 on both backends; --fresh-clone without --main-job is a one-line error."""
    import subprocess
    import sys

    from snake.tools.bench.main_job import readme_main_job_line

    line = readme_main_job_line()
    assert "requirements/run.lock" in line and "snake run fig9 --backend both" in line
    bad = subprocess.run([sys.executable, "-m", "snake", "bench", "--fresh-clone"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.strip() == "error: --fresh-clone goes with --main-job"


def test_the_cli_sections_replay_follows_the_clis_own_run_to_the_bit(tmp_path):
    """The `cli` section's ratio divides by a bare replay of the steps between the short and the long run; that
    is only the same physics if the replay visits the CLI's states. `python -m snake run fig9 --backend mujoco
    --no-video --duration 0.5` in a new process, and the replay of its steps after 0.2 s in this one: the same
    final qpos bit for bit, twice (each replay starts again from the state after the short run)."""
    import numpy as np

    from snake.tools.bench.end_to_end import ReplaySegment

    subprocess.run([sys.executable, "-m", "snake", "run", "fig9", "--backend", "mujoco", "--no-video", "--duration",
                    "0.5", "--out", str(tmp_path), "--quiet", "--force"], capture_output=True, check=True, timeout=300)
    with np.load(tmp_path / "mujoco.npz") as log:
        cli_final = log["qpos"][-1].copy()
    replay = ReplaySegment(0.2, 0.5)
    assert replay.steps == 30  # 0.3 s at fig9's 0.01 s control step
    for _ in range(2):
        wall, cpu, qpos = replay.time_once()
        assert wall > 0 and cpu > 0
        assert np.array_equal(qpos, cli_final)
    # a replay of other steps ends elsewhere: the check above can fail
    assert not np.array_equal(ReplaySegment(0.2, 0.4).time_once()[2], cli_final)

"""Every documented bad input raises one clear line before anything is written (docs/robustness.md
lists exactly these rows), divergence stops a run with a partial log, determinism across processes, and
signals never leave a partial file under a final name."""

import hashlib
import math
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from controllers import make_controller
from controllers.base import Geometry
from snake.core.targets import LineTarget
from snake.backends.mujoco_backend import MujocoSettings
from snake.model.params import ModelParams
from snake.run.runner import run_scenario
from snake.run.simulate import RunAborted
from snake.scenarios import get_scenario

DOCS = Path(__file__).resolve().parents[1] / "docs" / "robustness.md"


def composite(**options):
    return make_controller(
        "composite", geometry=Geometry(n_units=6), target=LineTarget(), gain=np.ones(3), **options
    )


#: id -> (callable raising ValueError, regex the message must match: parameter, value and what is allowed)
API_CASES = {
    "length-non-positive": (lambda: Geometry(n_units=6, half_length=0.0), r"half_length.*> 0 m.*got 0\.0"),
    "length-non-finite": (lambda: ModelParams(half_length=math.inf), r"half_length = inf \[m\].*allowed"),
    "radius-non-finite": (lambda: ModelParams(roll_radius=math.nan), r"roll_radius = nan \[m\].*finite"),
    "mass-non-positive": (lambda: ModelParams(unit_mass=0.0), r"unit_mass = 0\.0 \[kg\].*allowed \(0, inf\)"),
    "gain-non-positive": (lambda: ModelParams(kv=-1.0), r"kv = -1\.0 \[N m s/rad\].*allowed \(0, inf\)"),
    "controller-gain-negative": (
        lambda: make_controller("eq8", geometry=Geometry(n_units=6), gain=np.array([1.0, -1.0, 1.0])),
        r"gain.*>= 0.*-1",
    ),
    "timestep-non-positive": (
        lambda: ModelParams(timestep=0.0),
        r"timestep = 0\.0 \[s\].*allowed \(0, inf\)",
    ),
    "duration-non-positive": (lambda: get_scenario("fig9").replace(duration=-1.0), r"duration.*> 0 s.*-1\.0"),
    "control-step-non-finite": (
        lambda: get_scenario("fig9").replace(control_dt=math.nan),
        r"control_dt.*nan",
    ),
    "too-few-units": (lambda: Geometry(n_units=2), r"n_units.*>= 3.*got 2"),
    "roller-too-large": (
        lambda: ModelParams(roller_radius=0.06),
        r"roller_radius = 0\.06 \[m\].*roll_radius/2",
    ),
    "too-few-rollers": (lambda: ModelParams(n_rollers=2), r"n_rollers = 2 .*integer >= 3"),
    "rows-out-of-range": (
        lambda: composite(configuration_rows=(0, 3)),
        r"configuration_rows.*1\.\.6.*bad: \[0\]",
    ),
    "rows-duplicated": (
        lambda: composite(configuration_rows=(3, 3)),
        r"configuration_rows has duplicates.*\(3, 3\)",
    ),
    "rows-leave-few-motion": (
        lambda: composite(configuration_rows=(1, 2, 3, 4)),
        r"leave 2 motion rows.*at least 3",
    ),
    "groups-not-partition": (
        lambda: make_controller(
            "grouped", geometry=Geometry(n_units=9), groups=((1, 2, 3), (4, 5, 6), (7, 8, 8))
        ),
        r"groups must partition the units 1\.\.9.*\(7, 8, 8\)",
    ),
    "unknown-scenario": (lambda: get_scenario("fig99"), r"unknown scenario 'fig99'; known: fig7"),
    "initial-state-non-finite": (
        lambda: get_scenario("fig9").replace(omega0=(0.0, math.inf, 0.0)),
        r"omega0 must be finite.*inf",
    ),
    "initial-shape-outside-limits": (
        lambda: get_scenario("fig9").replace(phi0=(2.0,) * 6),
        r"phi0 must lie in the yaw range \(-pi/2, pi/2\).*2\.0",
    ),
}

#: id -> (extra CLI arguments after `run`, regex of the single stderr line); the --out directory must stay absent
CLI_CASES = {
    "cli-unknown-scenario": (["fig99"], r"unknown scenario 'fig99'"),
    "cli-unknown-backend": (
        ["fig9", "--backend", "bullet"],
        r"unknown backend 'bullet'; known: kinematic, mujoco",
    ),
    "cli-duration-non-positive": (
        ["fig9", "--duration", "0"],
        r"duration must be finite and > 0 s, got 0\.0",
    ),
    "cli-control-step-not-multiple": (
        ["fig9", "--backend", "mujoco", "--control-dt", "0.003"],
        r"control_dt = 0\.003 s must be a whole multiple.*0\.002 s",
    ),
    "cli-video-size-odd": (["fig9", "--width", "641"], r"width=641 px: need an even integer"),
}


@pytest.mark.parametrize("case", sorted(API_CASES))
def test_bad_input_raises_one_clear_line(case):
    make, pattern = API_CASES[case]
    with pytest.raises(ValueError) as info:
        make()
    message = str(info.value)
    assert "\n" not in message
    assert re.search(pattern, message), message


def run_cli(args, env=None, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "snake", "run", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout,
    )


@pytest.mark.parametrize("case", sorted(CLI_CASES))
def test_bad_cli_input_exits_nonzero_before_writing(case, tmp_path, cli_in_process):
    """In this process (snake.cli.main); test_unwritable_output_directory runs a refused command in a new
    interpreter."""
    args, pattern = CLI_CASES[case]
    out = tmp_path / "out"
    result = cli_in_process("run", *args, "--out", str(out), "--quiet")
    lines = result.stderr.strip().splitlines()
    assert result.returncode != 0 and len(lines) == 1 and re.search(pattern, lines[0]), result.stderr
    assert not out.exists()


def test_unwritable_output_directory(tmp_path):
    """A real ``python -m snake run`` (exit status 2 of a refused run from a new interpreter)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    result = run_cli(["fig9", "--out", str(blocker / "sub"), "--quiet"])
    assert result.returncode == 2 and "cannot be created" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_existing_output_needs_force(tmp_path, cli_in_process):
    """In this process; tests/test_closed_loop.py::test_cli_both_backends_smoke is refused in a new one."""
    out = tmp_path / "out"
    first = cli_in_process("run", "fig8", "--duration", "0.1", "--no-video", "--out", str(out), "--quiet")
    assert first.returncode == 0, first.stderr
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    again = cli_in_process("run", "fig8", "--duration", "0.1", "--no-video", "--out", str(out), "--quiet")
    assert again.returncode == 2 and "--force" in again.stderr and "kinematic.npz" in again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before  # nothing touched


def test_docs_table_lists_exactly_the_tested_rows():
    documented = set(re.findall(r"^\| `([a-z0-9-]+)` \|", DOCS.read_text(), flags=re.M))
    tested = set(API_CASES) | set(CLI_CASES) | {"cli-unwritable-output", "cli-existing-output", "cli-no-gl"}
    assert documented == tested
    assert len(tested) >= 15


def test_divergence_stops_within_the_step_and_keeps_a_partial_log(tmp_path):
    """A runaway joint (here: a 0.5 rad/s threshold, which fig8's joints, up to 0.98 rad/s in its first 2 s,
    cross once the start ramp is under way) stops the run with when/where/what, and the log up to that point
    is written under an 'incomplete' name."""
    scenario = get_scenario("fig8").replace(duration=2.0)
    with pytest.raises(RunAborted) as info:
        run_scenario(
            scenario, ["mujoco"], tmp_path, settings=MujocoSettings(max_joint_speed=0.5), progress=False
        )
    message = str(info.value)
    assert re.search(r"t = \d+\.\d+ s: runaway joint unit\d_\w+ at \d+\.\d rad/s", message), message
    partial = np.load(tmp_path / "mujoco.incomplete.npz")
    assert 0 < partial["t"].size < scenario.n_steps + 1
    assert not (tmp_path / "mujoco.npz").exists()


def test_non_finite_command_never_reaches_an_actuator():
    ctrl = make_controller("roll_only", geometry=Geometry(n_units=6))
    with pytest.raises(FloatingPointError, match="non-finite u"):  # a NaN in the measured state
        ctrl(0.0, np.array([math.nan, 0.0, 0.0]), np.full(6, 0.2), np.zeros(6))


def test_same_inputs_give_byte_identical_logs_across_processes(tmp_path):
    digests = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        result = run_cli(
            ["fig12", "--backend", "both", "--duration", "1", "--no-video", "--out", str(out), "--quiet"]
        )
        assert result.returncode == 0, result.stderr
        digests.append(
            {
                name: hashlib.sha256((out / name).read_bytes()).hexdigest()
                for name in ("kinematic.npz", "mujoco.npz")
            }
        )
    assert digests[0] == digests[1]


@pytest.mark.render
def test_sigterm_mid_video_leaves_no_partial_final_file(tmp_path, gl):
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "snake",
            "run",
            "fig9",
            "--backend",
            "kinematic",
            "--duration",
            "30",
            "--out",
            str(out),
            "--quiet",
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not list(out.glob(".kinematic.mp4.partial-*")):  # the MP4 is being written
        assert proc.poll() is None and time.monotonic() < deadline, "the run ended before its video began"
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in stderr
    assert not (out / "kinematic.mp4").exists()
    assert not list(out.glob(".*partial-*"))  # temporary files removed too
    assert (out / "kinematic.npz").exists()  # what finished before the signal is complete
    np.load(out / "kinematic.npz")["t"]


@pytest.mark.slow
def test_endurance_600s_fig12_mujoco():
    """600 s of fig12 on MuJoCo (~5 min wall): no NaN, no warning (the backend would stop), the link axes in
    the plane, and memory flat apart from the log itself (preallocated, so RSS grows by the log's size; 1.3
    leaves room for allocator slack and MuJoCo's arena)."""
    from snake.tools.endurance import endurance

    report = endurance("fig12", 600.0, progress=False)
    assert report["completed"], report["failure"]
    assert report["all_finite"], (report["nan_count"], report["inf_count"])
    assert report["tilt_max_deg"] < 2.0
    assert report["rss_growth_over_log"] < 1.3

"""Resource bounds (snake.run.budget), the n_units range of each backend, optional dependencies and failing
user laws: each refused or stopped run gives one line on stderr, and a refused one writes nothing."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import snake.run.ideal_rollout as ideal_rollout_module
from snake.run.budget import LIMIT_VARIABLES, N_UNITS_RANGE, Limits, check_run, sample_bytes
from snake.run.extras import EXTRAS
from snake.run.runner import model_params_for, run_scenario
from snake.run.simulate import RunAborted
from snake.scenarios import get_scenario

ROOT = Path(__file__).resolve().parents[1]


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    """``python -m snake ARGS`` in a new interpreter (the tests of the exit status seen from outside; the others
    use the ``cli_in_process`` fixture, the same main in this process)."""
    import os

    return subprocess.run([sys.executable, "-m", "snake", *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})})


def one_error_line(result: subprocess.CompletedProcess) -> str:
    lines = result.stderr.strip().splitlines()
    assert result.returncode != 0 and len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.stderr
    return lines[0]


def sized(name: str, n: int, duration: float = 0.05):
    """Scenario ``name`` with n units (its law's paper initial shape for that n) and a short duration."""
    from controllers.base import Geometry
    from snake.scenarios import paper_initial_angles

    s = get_scenario(name)
    return s.replace(geometry=Geometry(n_units=n, half_length=s.geometry.half_length,
                                       roll_radius=s.geometry.roll_radius),
                     phi0=paper_initial_angles(n), gamma0=None, duration=duration)


# ------------------------------------------------------------------------------------------ sizes
@pytest.mark.parametrize("backend", ["kinematic", "mujoco"])
@pytest.mark.parametrize("end", [0, 1])
def test_both_ends_of_the_supported_unit_range_run_and_log_the_estimated_bytes(backend, end, tmp_path):
    """fig8's law (rolls only) at the fewest and the most units each backend supports: the run finishes with
    finite values, and its log takes exactly the bytes per sample the estimate uses."""
    n = N_UNITS_RANGE[backend][end]
    scenario = sized("fig8", n, duration=0.04)
    model = model_params_for(scenario)
    results = run_scenario(scenario, [backend], tmp_path, model=model, progress=False)
    log = results[backend]
    assert log["t"].size == scenario.n_steps + 1 and np.all(np.isfinite(log["omega"]))
    per_sample = sum(v.nbytes for k, v in log.items() if k != "switch_times") / log["t"].size
    assert per_sample == sample_bytes(backend, model)


@pytest.mark.parametrize("backend", ["kinematic", "mujoco"])
def test_units_beyond_the_range_are_refused_before_writing(backend, tmp_path):
    low, high = N_UNITS_RANGE[backend]
    for n in (high + 1, 400):
        with pytest.raises(ValueError) as info:
            run_scenario(sized("fig8", n), [backend], tmp_path / "out", progress=False)
        assert str(info.value) == (f"n_units = {n} is outside the range the {backend} backend supports: "
                                   f"{low}..{high} units")
    assert not (tmp_path / "out").exists()


def test_four_hundred_units_from_a_scenario_file_is_one_line(tmp_path, cli_in_process):
    path = tmp_path / "long.toml"
    path.write_text('base = "fig9"\n[model]\nn_units = 400\n')
    line = one_error_line(cli_in_process("run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--no-video"))
    assert line == "error: n_units = 400 is outside the range the kinematic backend supports: 3..100 units"
    assert not (tmp_path / "out").exists()


def test_an_error_inside_the_compiled_loop_is_one_line_with_the_partial_log(tmp_path, monkeypatch):
    """numba reports some errors raised in compiled code as SystemError (the original as its cause): the run
    stops with the original error on one line and the log up to the failing chunk."""

    def failing(*args, **kwargs):
        try:
            raise ValueError("array is not broadcastable\nto the shape")
        except ValueError as exc:
            raise SystemError("CPUDispatcher(<function rollout_steps>) returned a result with an exception "
                              "set") from exc

    monkeypatch.setattr(ideal_rollout_module, "rollout_steps", failing)
    with pytest.raises(RunAborted) as info:
        run_scenario(get_scenario("fig9").replace(duration=0.1), ["kinematic"], tmp_path, progress=False)
    message = str(info.value)
    assert "\n" not in message and "SystemError" not in message and "CPUDispatcher" not in message
    assert re.search(r"law 'composite' failed in the compiled loop between t = 0 s and 0\.1\d* s: ValueError: "
                     r"array is not broadcastable to the shape", message), message
    assert (tmp_path / "kinematic.incomplete.npz").exists() and not (tmp_path / "kinematic.npz").exists()


# ------------------------------------------------------------------------------------------ resource bounds
def test_tiny_timestep_is_refused_at_once_with_estimate_and_limit(tmp_path, cli_in_process):
    """The case that ran for more than 10 minutes: 1e14 physics steps."""
    out = tmp_path / "out"
    line = one_error_line(cli_in_process("run", "fig9", "--backend", "mujoco", "--timestep", "1e-14", "--duration", "1",
                              "--out", str(out), "--quiet", "--no-video"))
    assert line == ("error: fig9 on mujoco needs 1e+14 physics steps (duration 1 s / timestep 1e-14 s), more than "
                    "the limit 1e+08; set OMNISNAKE_MAX_STEPS to raise it")
    assert not out.exists()


def test_huge_duration_in_a_file_is_refused_before_writing(tmp_path, cli_in_process):
    """The case that gave a numpy ArrayMemoryError traceback after writing config.json."""
    path = tmp_path / "long.toml"
    path.write_text('base = "fig9"\nduration = 1e9\n')
    out = tmp_path / "out"
    line = one_error_line(cli_in_process("run", str(path), "--out", str(out), "--quiet", "--no-video"))
    assert "needs 1e+11 control steps (duration 1e+09 s / control_dt 0.01 s), more than the limit 1e+08" in line
    # raising the step limit reaches the memory bound, whose limit is raised the same way
    line = one_error_line(cli_in_process("run", str(path), "--out", str(out), "--quiet", "--no-video",
                                         env={"OMNISNAKE_MAX_STEPS": "1e12"}))
    assert re.fullmatch(r"error: long needs [\d.e+]+ GB of memory for its logs \(1e\+11 samples on kinematic\), "
                        r"more than the limit [\d.]+ [GM]B; set OMNISNAKE_MAX_LOG_BYTES to raise it \(bytes\)", line)
    assert not out.exists()


def test_limits_refuse_just_above_the_estimate_and_pass_at_it():
    """Each limit, set to the estimate, passes; set just below it, refuses with the estimate in the line."""
    scenario = get_scenario("fig9").replace(duration=1.0)
    model = model_params_for(scenario)
    est = check_run(scenario, ["kinematic", "mujoco"], model, limits=Limits())
    assert est.steps == {"kinematic": 100.0, "mujoco": 500.0}
    exact = Limits(max_steps=500, max_log_bytes=sum(est.log_bytes.values()), max_disk_bytes=est.disk_bytes)
    check_run(scenario, ["kinematic", "mujoco"], model, limits=exact)
    for field, pattern in (("max_steps", "500 physics steps"), ("max_log_bytes", "of memory"),
                           ("max_disk_bytes", "of disk")):
        tight = Limits(**{**{k: getattr(exact, k) for k in ("max_steps", "max_log_bytes", "max_disk_bytes")},
                          field: getattr(exact, field) * (1 - 1e-9)})
        with pytest.raises(ValueError, match=pattern):
            check_run(scenario, ["kinematic", "mujoco"], model, limits=tight)


def test_video_frames_bound_and_window(tmp_path):
    from snake.render.video import VideoOptions

    scenario = get_scenario("fig9").replace(duration=2.0)
    model = model_params_for(scenario)
    assert check_run(scenario, ["kinematic"], model, VideoOptions(fps=30.0), limits=Limits()).frames == 60
    with pytest.raises(ValueError, match=r"needs 60 video frames per backend \(30 fps\), more than the limit 59"):
        check_run(scenario, ["kinematic"], model, VideoOptions(fps=30.0), limits=Limits(max_frames=59))
    with pytest.raises(ValueError, match=r"t_start = 5 s \.\. t_end = 2 s .* duration = 2 s"):
        check_run(scenario, ["kinematic"], model, VideoOptions(t_start=5.0), limits=Limits())


def test_a_bad_limit_variable_is_one_line(tmp_path, cli_in_process):
    line = one_error_line(cli_in_process("run", "fig8", "--duration", "0.1", "--out", str(tmp_path / "o"),
                                         "--quiet", "--no-video", env={"OMNISNAKE_MAX_STEPS": "abc"}))
    assert line == "error: OMNISNAKE_MAX_STEPS = 'abc': need a number > 0 (for example 1e9)"
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("variable", ["OMNISNAKE_MAX_STEPS", "OMNISNAKE_MAX_LOG_BYTES", "OMNISNAKE_MAX_FRAMES",
                                      "OMNISNAKE_MAX_DISK_BYTES"])
@pytest.mark.parametrize("value", ["0", "-5", "nan", "inf", "1e9"])
def test_limit_variables(variable, value, monkeypatch):
    monkeypatch.setenv(variable, value)
    if value == "1e9":
        field = {v: k for k, v in LIMIT_VARIABLES.items()}[variable]
        assert getattr(Limits.from_env(), field) == 1e9
        return
    with pytest.raises(ValueError) as info:
        Limits.from_env()
    assert str(info.value) == f"{variable} = {value!r}: need a number > 0 (for example 1e9)"


# ------------------------------------------------------------------------------------------ optional dependencies
def test_extras_match_pyproject():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    import_name = {"pytest-xdist": "xdist", "dm-control": "dm_control", "dm-env": "dm_env"}  # import names differ
    declared = {extra: tuple(import_name.get(n, n) for n in (re.split(r"[<>=!~ \[]", r)[0] for r in reqs))
                for extra, reqs in extras.items()}
    assert declared == EXTRAS


def test_sweep_without_ray_says_what_to_install(tmp_path, cli_in_process, monkeypatch):
    spec = tmp_path / "spec.toml"
    spec.write_text('base = "fig9"\nbackend = "kinematic"\nduration = 0.1\n[grid]\ncontroller.eps = [0.05]\n')
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    result = cli_in_process("sweep", str(spec), "--out", str(tmp_path / "sw"))
    assert one_error_line(result) == ('error: python -m snake sweep needs ray, which is not installed: '
                                      'pip install "omnisnake[sweep]"')
    assert result.returncode == 2 and not (tmp_path / "sw").exists()


def test_env_view_without_dm_control_says_what_to_install(cli_in_process, monkeypatch):
    monkeypatch.setitem(sys.modules, "dm_control", None)  # as if the env extra were not installed (run.lock)
    result = cli_in_process("env-view", "fig9", "--headless")
    assert one_error_line(result) == ('error: python -m snake env-view needs dm_control, which is not installed: '
                                      'pip install "omnisnake[env]"')
    assert result.returncode == 2


def test_argparse_errors_are_one_line():
    """From a new interpreter: argparse exits through SystemExit, not main's return value."""
    line = one_error_line(cli("run", "fig9", "--duration", "abc"))
    assert line == ("error: python -m snake run: argument --duration: invalid float value: 'abc' "
                    "(see python -m snake run --help)")


# ------------------------------------------------------------------------------------------ failing user laws
BAD_LAWS = '''
import numpy as np


class Raises:
    def compute(self, s):
        if s.t > 0.05:
            raise KeyError("boom")
        return np.zeros(2 * s.phi.size)


class ReturnsNan:
    def compute(self, s):
        u = np.zeros(2 * s.phi.size)
        u[1] = np.nan if s.t > 0.05 else 0.0
        return u


class WrongShape:
    def compute(self, s):
        return np.zeros(3 if s.t > 0.05 else 2 * s.phi.size)


class FailsToStart:
    def __init__(self):
        1 / 0

    def compute(self, s):
        return None
'''

LAW_MESSAGES = {
    "Raises": r"raised KeyError: 'boom' at t = 0\.0\d+ s",
    "ReturnsNan": r"returned a non-finite value \(u\[1\] = nan\) at t = 0\.0\d+ s",
    "WrongShape": r"returned shape \(3,\), expected \(2n,\) = \(12,\) \[thetadot; gammadot\], at t = 0\.0\d+ s",
}


@pytest.mark.parametrize(("law", "backend"), [("Raises", "kinematic"), ("ReturnsNan", "kinematic"),
                                             ("Raises", "mujoco"), ("WrongShape", "mujoco"), ("ReturnsNan", "both")])
def test_a_failing_user_law_is_one_line_and_keeps_the_partial_log(law, backend, tmp_path, cli_in_process):
    (tmp_path / "bad_laws.py").write_text(BAD_LAWS)
    path = tmp_path / "bad.toml"
    path.write_text(f'base = "fig8"\nduration = 0.2\n[controller]\nlaw = "bad_laws.py:{law}"\n')
    out = tmp_path / "out"
    # one case from a new interpreter (the exit status 3 of a stopped run seen from outside), the rest in this one
    run = cli if (law, backend) == ("ReturnsNan", "both") else cli_in_process
    result = run("run", str(path), "--backend", backend, "--out", str(out), "--quiet", "--no-video")
    line = one_error_line(result)
    stopped = "kinematic" if backend == "both" else backend  # both: the ideal backend runs first
    assert result.returncode == 3
    assert re.fullmatch(rf"error: bad on {stopped} stopped: law .*bad_laws\.py:{law} {LAW_MESSAGES[law]}; the log "
                        rf"up to t = 0\.050 s is in {re.escape(str(out))}/{stopped}\.incomplete\.npz", line), line
    partial = np.load(out / f"{stopped}.incomplete.npz")
    assert partial["t"][-1] == pytest.approx(0.05) and np.all(np.isfinite(partial["u"]))
    assert sorted(p.name for p in out.iterdir()) == ["config.json", f"{stopped}.incomplete.npz"]


def test_a_user_law_whose_constructor_raises_is_one_line(tmp_path, cli_in_process):
    (tmp_path / "bad_laws.py").write_text(BAD_LAWS)
    path = tmp_path / "bad.toml"
    path.write_text('base = "fig8"\n[controller]\nlaw = "bad_laws.py:FailsToStart"\n')
    result = cli_in_process("run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--no-video")
    assert re.fullmatch(r"error: .*bad\.toml: controller: law .*bad_laws\.py:FailsToStart failed to start: "
                        r"ZeroDivisionError: division by zero", one_error_line(result))
    assert result.returncode == 2 and not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------------------ the live viewer
@pytest.fixture
def in_process(monkeypatch):
    """``python -m snake`` in this process: the SIGTERM handler main installs is put back afterwards, and the
    viewer itself, should a check let a command through to it, fails the test instead of opening a window."""
    import signal

    import snake.render.viewer as viewer
    import snake.run.live as live

    def no_window(*args, **kwargs):
        raise AssertionError("the viewer was reached: the check should have refused first")

    monkeypatch.setattr(viewer, "view_live", no_window)
    monkeypatch.setattr(live, "LiveRun", no_window)
    previous = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, previous)


def main_lines(argv: list[str], capfd) -> tuple[int, list[str]]:
    from snake.cli import main

    capfd.readouterr()
    status = main(argv)
    return status, capfd.readouterr().err.strip().splitlines()


@pytest.mark.parametrize(("argv", "message"), [
    (["view", "fig9", "--timestep", "1e-9", "--seconds", "1"],
     "error: fig9 view on mujoco needs 1e+09 physics steps (--seconds 1 s / timestep 1e-09 s), more than the "
     "limit 1e+08; set OMNISNAKE_MAX_STEPS to raise it"),
    (["view", "fig9", "--duration", "1e9"],
     "error: fig9 view on mujoco needs 5e+11 physics steps (duration 1e+09 s / timestep 0.002 s), more than the "
     "limit 1e+08; set OMNISNAKE_MAX_STEPS to raise it"),
])
def test_view_over_the_step_bound_is_refused_before_a_window_opens(argv, message, in_process, capfd, monkeypatch):
    monkeypatch.setenv("DISPLAY", ":99")  # a display that is never used: the check comes first
    status, lines = main_lines(argv, capfd)
    assert (status, lines) == (2, [message])


def test_view_step_bound_counts_the_shown_window_and_the_ghost(in_process, capfd, monkeypatch):
    """fig9 for 1 s: 500 MuJoCo steps (0.002 s) and 100 ideal RK4 steps of the ghost (0.01 s). At a limit of
    500 the check passes and the command goes on to look for a display (none here: exit 4); at 499 it refuses;
    a long scenario shown for 1 s (--seconds) is 1 s of steps."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", "500")
    status, lines = main_lines(["view", "fig9", "--seconds", "1"], capfd)
    assert status == 4 and "needs a display" in lines[0]
    status, lines = main_lines(["view", "fig9", "--duration", "1e6", "--seconds", "1"], capfd)
    assert status == 4 and "needs a display" in lines[0]
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", "499")
    status, lines = main_lines(["view", "fig9", "--seconds", "1"], capfd)
    assert status == 2 and lines == ["error: fig9 view on mujoco needs 500 physics steps (--seconds 1 s / "
                                     "timestep 0.002 s), more than the limit 499; set OMNISNAKE_MAX_STEPS to "
                                     "raise it"]
    from snake.run.budget import check_view

    scenario = get_scenario("fig9")
    model = model_params_for(scenario)
    assert check_view(scenario, model, seconds=1.0, limits=Limits()) == {"mujoco": 500.0, "kinematic": 100.0}
    assert check_view(scenario, model, ghost=False, limits=Limits()) == {"mujoco": scenario.duration / 0.002}


def test_view_of_more_units_than_mujoco_supports_is_refused(in_process, capfd, monkeypatch, tmp_path):
    monkeypatch.setenv("DISPLAY", ":99")
    path = tmp_path / "n40.toml"
    path.write_text('base = "fig9"\n[model]\nn_units = 40\n')
    status, lines = main_lines(["view", str(path)], capfd)
    assert (status, lines) == (2, ["error: n_units = 40 is outside the range the mujoco backend supports: "
                                   "3..29 units"])


def test_a_bad_limit_variable_stops_the_view_in_one_line(in_process, capfd, monkeypatch):
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", "-1")
    assert main_lines(["view", "fig9"], capfd) == (
        2, ["error: OMNISNAKE_MAX_STEPS = '-1': need a number > 0 (for example 1e9)"])


# ------------------------------------------------------------------------------------------ a whole sweep
SWEEP_SPEC = 'base = "fig9"\nbackend = "kinematic"\nduration = 0.5\n[grid]\ncontroller.eps = [0.02, 0.04, 0.06, 0.08]\n'
#: one point of SWEEP_SPEC: 0.5 s / 0.01 s = 50 RK4 steps; its log 51 samples
POINT_STEPS = 50


def sweep_cli(tmp_path, capfd, monkeypatch, *extra: str) -> tuple[int, list[str]]:
    """``python -m snake sweep`` in this process on SWEEP_SPEC, as if Ray were not installed: a sweep the
    bounds refuse never gets to Ray; one they pass stops at the missing-Ray line."""
    spec = tmp_path / "spec.toml"
    spec.write_text(SWEEP_SPEC)
    monkeypatch.setitem(sys.modules, "ray", None)
    return main_lines(["sweep", str(spec), "--out", str(tmp_path / "sw"), *extra], capfd)


NO_RAY = 'error: python -m snake sweep needs ray, which is not installed: pip install "omnisnake[sweep]"'


def test_sweep_whose_points_fit_but_whose_total_does_not_is_refused(tmp_path, capfd, monkeypatch, in_process):
    from snake.run.runner import check_inputs
    from snake.tools.sweep import build_point, expand_points, load_spec

    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", str(3 * POINT_STEPS))
    (tmp_path / "spec.toml").write_text(SWEEP_SPEC)
    spec = load_spec(tmp_path / "spec.toml")
    for point in expand_points(spec):  # each point alone is within the bound
        scenario, model, _, _ = build_point(spec, point)
        assert check_inputs(scenario, ["kinematic"], model).steps == {"kinematic": POINT_STEPS}
    status, lines = sweep_cli(tmp_path, capfd, monkeypatch)
    assert (status, lines) == (2, [
        "error: sweep fig9 (4 points on kinematic) needs 200 steps in all (MuJoCo physics steps and ideal RK4 "
        "steps of every run added), more than the limit 150; set OMNISNAKE_MAX_STEPS to raise it"])
    assert not (tmp_path / "sw").exists()
    # at the total the bound passes, and the sweep goes on to need Ray (still nothing written)
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", str(4 * POINT_STEPS))
    assert sweep_cli(tmp_path, capfd, monkeypatch) == (2, [NO_RAY])
    assert not (tmp_path / "sw").exists()


def test_sweep_memory_is_the_logs_of_the_points_that_run_at_once(tmp_path, capfd, monkeypatch, in_process):
    """Between one point's log and two: --workers 2 is refused, --workers 1 passes (on to the missing Ray)."""
    model = model_params_for(get_scenario("fig9"))
    one_log = (POINT_STEPS + 1) * sample_bytes("kinematic", model)
    monkeypatch.setenv("OMNISNAKE_MAX_LOG_BYTES", str(1.5 * one_log))
    status, lines = sweep_cli(tmp_path, capfd, monkeypatch, "--workers", "2")
    assert status == 2 and len(lines) == 1
    assert re.fullmatch(r"error: sweep fig9 \(4 points on kinematic\) needs [\d.]+ MB of memory for the logs of the 2 "
                        r"runs at once, more than the limit [\d.]+ MB; pass --workers below 2, or set "
                        r"OMNISNAKE_MAX_LOG_BYTES to raise it \(bytes\)", lines[0]), lines
    assert sweep_cli(tmp_path, capfd, monkeypatch, "--workers", "1") == (2, [NO_RAY])
    assert not (tmp_path / "sw").exists()


def test_sweep_disk_is_every_point_with_the_table_and_plots(tmp_path, capfd, monkeypatch, in_process):
    """Each point writes its log and one figure; the sweep adds a row per point and a plot per varied key and
    the heatmap: above one point's disk, below the four together (and --no-plots takes the plots off)."""
    from snake.run.budget import FIGURE_BYTES
    from snake.tools.sweep import ROW_BYTES, check_sweep, load_spec

    model = model_params_for(get_scenario("fig9"))
    point = (POINT_STEPS + 1) * sample_bytes("kinematic", model) + FIGURE_BYTES
    total = 4 * (point + ROW_BYTES) + 2 * FIGURE_BYTES
    (tmp_path / "spec.toml").write_text(SWEEP_SPEC)
    spec = load_spec(tmp_path / "spec.toml")
    assert check_sweep(spec, tmp_path / "sw", limits=Limits()).disk_bytes == pytest.approx(total, rel=1e-12)
    monkeypatch.setenv("OMNISNAKE_MAX_DISK_BYTES", str(total - 1))
    status, lines = sweep_cli(tmp_path, capfd, monkeypatch)
    assert status == 2 and re.fullmatch(
        r"error: sweep fig9 \(4 points on kinematic\) needs about [\d.]+ MB of disk in all, more than the limit "
        r"[\d.]+ MB \(OMNISNAKE_MAX_DISK_BYTES\); free space, or set OMNISNAKE_MAX_DISK_BYTES to raise it "
        r"\(bytes\)", lines[0]), lines
    assert point < total - 1
    assert sweep_cli(tmp_path, capfd, monkeypatch, "--no-plots") == (2, [NO_RAY])
    assert not (tmp_path / "sw").exists()


def test_sweep_estimate_leaves_out_refused_and_finished_points(tmp_path):
    """A point its own checks refuse (n_units beyond the range) costs nothing; nor do the points an earlier run
    of the sweep finished (results.csv); a point over a bound on its own makes the sweep over it."""
    from snake.tools.sweep import check_sweep, expand_points, parse_spec, point_id

    spec = parse_spec({"base": "fig9", "backend": "kinematic", "duration": 0.5,
                       "grid": {"model.n_units": [6, 400], "controller.eps": [0.02, 0.04]}})
    assert check_sweep(spec, tmp_path, limits=Limits()).runs == 2
    done = [p for p in expand_points(spec) if p["model.n_units"] == 6][0]
    (tmp_path / "results.csv").write_text(f"point,status\n{point_id(done)},ok\n")
    est = check_sweep(spec, tmp_path, limits=Limits())
    assert (est.runs, est.steps) == (1, POINT_STEPS)
    long = parse_spec({"base": "fig9", "backend": "kinematic", "duration": 0.5,
                       "grid": {"scenario.duration": [0.5, 1e9]}})
    with pytest.raises(ValueError, match=r"needs 1e\+11 steps in all"):
        check_sweep(long, tmp_path / "other", limits=Limits())


# ------------------------------------------------------------------------------------------ env-view
@pytest.fixture
def no_env_window(monkeypatch):
    from dm_control import viewer

    def no_window(*args, **kwargs):
        raise AssertionError("the dm_control viewer was reached: the check should have refused first")

    monkeypatch.setattr(viewer, "launch", no_window)


@pytest.mark.parametrize(("argv", "message"), [
    (["--time-limit", "nan"], "error: --time-limit must be a finite number > 0 s, got nan"),
    (["--time-limit", "-1", "--headless"], "error: --time-limit must be a finite number > 0 s, got -1.0"),
    (["--time-limit", "0", "--headless"], "error: --time-limit must be a finite number > 0 s, got 0.0"),
    (["--time-limit", "1e9"], "error: fig9 env-view on mujoco needs 5e+11 physics steps (--time-limit 1e+09 s / "
                              "timestep 0.002 s), more than the limit 1e+08; set OMNISNAKE_MAX_STEPS to raise it"),
])
def test_env_view_episode_length_and_steps_are_checked_first(argv, message, in_process, no_env_window, capfd):
    """A NaN or huge --time-limit ran without end, and 0 or -1 ran a one-step episode."""
    assert main_lines(["env-view", "fig9", *argv], capfd) == (2, [message])


def test_env_view_headless_steps_count_every_episode(in_process, no_env_window, capfd, monkeypatch):
    """Two episodes of 0.02 s: 2 x 10 MuJoCo steps; at a limit of 20 they run, at 19 they are refused."""
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", "19")
    argv = ["env-view", "fig9", "--headless", "--time-limit", "0.02", "--episodes", "2"]
    assert main_lines(argv, capfd) == (2, [
        "error: fig9 env-view on mujoco needs 20 physics steps (2 episodes x --time-limit 0.02 s / timestep "
        "0.002 s), more than the limit 19; set OMNISNAKE_MAX_STEPS to raise it"])
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", "20")
    from snake.cli import main

    capfd.readouterr()
    assert main(argv) == 0
    assert [json.loads(line)["steps"] for line in capfd.readouterr().out.splitlines()] == [2, 2]


# ------------------------------------------------------------------------------------------ convergence
def test_the_half_timestep_rerun_is_held_to_the_step_bound(tmp_path, capfd, monkeypatch, in_process):
    """fig8 for 0.1 s: 50 MuJoCo steps at 0.002 s, so 100 for the rerun at 0.001 s: refused at a limit of 99
    (nothing written), run at 100."""
    out = tmp_path / "out"
    assert main_lines(["run", "fig8", "--duration", "0.1", "--backend", "both", "--no-video", "--quiet",
                       "--out", str(out)], capfd) == (0, [])
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", "99")
    for command in (["compare", str(out), "--convergence", "--quiet"], ["convergence", str(out), "--quiet"]):
        assert main_lines(command, capfd) == (2, [
            "error: fig8 on mujoco needs 100 physics steps (duration 0.1 s / timestep 0.001 s), more than the "
            "limit 99; set OMNISNAKE_MAX_STEPS to raise it"])
    assert not (out / "half_timestep").exists() and not (out / "convergence.json").exists()
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", "100")
    assert main_lines(["convergence", str(out), "--quiet"], capfd) == (0, [])
    assert (out / "half_timestep" / "mujoco.npz").exists()

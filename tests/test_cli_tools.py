"""The CLI tools that work on a finished run directory, on a short real run: `compare` rebuilds the comparison
from the logs, `convergence` reruns MuJoCo at half the timestep, `preview` draws the GIF, and `load_config`
gives back exactly the scenario, model and command pipeline the run used."""

import json
import subprocess
import sys

import numpy as np
import pytest

from snake.analysis.compare import load_log
from snake.run.pipeline import PipelineSettings
from snake.run.runner import load_config, model_params_for, pipeline_settings_of
from snake.scenarios import get_scenario

DURATION_S = 1.0
TIMESTEP_S = 0.002  # the model default, passed explicitly so load_config must bring it back from config.json


def snake_cli(*args, check=True):
    return subprocess.run([sys.executable, "-m", "snake", *args], capture_output=True, text=True, check=check)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """The run, by ``python -m snake run`` in this process (snake.cli.main; the SIGTERM handler it installs put
    back): the tools below are the commands run in new interpreters."""
    import signal

    from snake.cli import main

    out = tmp_path_factory.mktemp("cli") / "fig9"
    previous = signal.getsignal(signal.SIGTERM)
    try:
        assert main(["run", "fig9", "--backend", "both", "--duration", str(DURATION_S), "--timestep",
                     str(TIMESTEP_S), "--out", str(out), "--no-video", "--quiet"]) == 0
    finally:
        signal.signal(signal.SIGTERM, previous)
    return out


def test_load_config_returns_the_scenario_and_model_of_the_run(run_dir):
    scenario, model, _, config = load_config(run_dir)
    expected = get_scenario("fig9").replace(duration=DURATION_S)
    assert scenario == expected
    assert model == model_params_for(expected, timestep=TIMESTEP_S)
    assert config["scenario_name"] == "fig9"
    assert pipeline_settings_of(config) == PipelineSettings()  # the default pipeline, recorded


def test_load_config_of_a_directory_without_config_names_the_file(tmp_path):
    with pytest.raises(ValueError, match="config.json not found"):
        load_config(tmp_path)


def test_compare_rebuilds_the_comparison_from_the_logs(run_dir):
    """Delete comparison.json, rebuild it with `compare`: the head deviation it reports is the one computed
    here from the two logs (max over samples of |xy_mujoco - xy_kinematic|)."""
    (run_dir / "comparison.json").unlink()
    proc = snake_cli("compare", str(run_dir))
    metrics = json.loads((run_dir / "comparison.json").read_text())
    kin, mj = load_log(run_dir / "kinematic.npz"), load_log(run_dir / "mujoco.npz")
    deviation = np.linalg.norm(mj["omega"][:, :2] - kin["omega"][:, :2], axis=1)
    assert metrics["head_deviation_max_m"] == pytest.approx(deviation.max(), rel=1e-12)
    assert metrics["samples"] == kin["t"].size == round(DURATION_S / get_scenario("fig9").control_dt) + 1
    printed = json.loads(proc.stdout.splitlines()[0])
    assert printed["head_deviation_max_m"] == pytest.approx(deviation.max(), rel=1e-12)


def test_compare_of_a_directory_without_logs_fails_with_one_line(tmp_path, cli_in_process):
    proc = cli_in_process("compare", str(tmp_path))  # in this process: compare's own test runs in a new one
    assert proc.returncode != 0
    assert "config.json not found" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_convergence_reruns_mujoco_at_half_the_timestep(run_dir):
    snake_cli("convergence", str(run_dir), "--quiet")
    report = json.loads((run_dir / "convergence.json").read_text())
    assert report["timestep_coarse_s"] == TIMESTEP_S
    assert report["timestep_fine_s"] == TIMESTEP_S / 2
    fine = load_log(run_dir / "half_timestep" / "mujoco.npz")
    coarse = load_log(run_dir / "mujoco.npz")
    np.testing.assert_array_equal(fine["t"], coarse["t"])  # same control samples, finer physics
    change = np.linalg.norm(fine["omega"][:, :2] - coarse["omega"][:, :2], axis=1).max()
    assert report["head_path_change_max_m"] == pytest.approx(change, rel=1e-12)
    assert change > 0.0  # it really is a different simulation


@pytest.mark.render
def test_preview_writes_a_gif_of_the_run(run_dir, gl):
    proc = snake_cli("preview", str(run_dir), "--t-end", "0.5")
    gif = run_dir / "preview.gif"
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    assert "frames" in proc.stdout

"""`python -m snake compile`: every path it compiles exists and runs, and bad options are one line."""

import subprocess
import sys

import pytest

from snake.tools import compile as compile_tool


@pytest.mark.parametrize("path", compile_tool.compile_paths(), ids=lambda p: p.label.replace(" ", "-"))
def test_every_compiled_path_runs(path):
    assert compile_tool.compile_path(path) > 0.0


def test_every_law_is_compiled_from_its_own_declaration():
    """The paths come from the registry: each law's declared scenarios, so a new law needs no list here."""
    from controllers import LAWS
    from snake.scenarios import get_scenario
    from snake.scenarios.files import load_scenario

    paths = compile_tool.compile_paths()
    assert len(set(paths)) == len(paths)
    for name, spec in LAWS.items():
        assert spec.compile_scenarios, f"law {name!r} declares no scenario to compile"
        for scenario in spec.compile_scenarios:
            assert any(p.scenario == scenario and p.backend == "kinematic" for p in paths), (name, scenario)
            loaded = load_scenario(scenario) if scenario.endswith(".toml") else get_scenario(scenario)
            assert loaded.controller.law == name, f"{scenario} does not run law {name!r}"


def test_bad_jobs_is_one_line_and_exit_2():
    """In a new interpreter: the command's exit status seen from outside."""
    done = subprocess.run([sys.executable, "-m", "snake", "compile", "--jobs", "0"], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "--jobs" in done.stderr


def test_scenario_option_picks_the_loops_a_run_of_that_scenario_takes(cli_in_process):
    """`--scenario fig9` (the README's main job) compiles fig9's ideal and MuJoCo loops at its own size, not the
    larger snake or the batched loop of the same law; an unknown name is a one-line error."""
    chosen = compile_tool.paths_of(("fig9",))
    assert sorted(chosen) == sorted([compile_tool.CompiledPath("kinematic", "fig9"),
                                     compile_tool.CompiledPath("mujoco", "fig9")])
    assert set(chosen) < set(compile_tool.compile_paths())
    assert compile_tool.paths_of(None) == compile_tool.compile_paths()
    done = cli_in_process("compile", "--scenario", "fig99")  # in this process (snake.cli.main)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "fig99" in done.stderr

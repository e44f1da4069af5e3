"""A control law is one module: the registry finds the laws' declarations, compiled dispatch needs no per-law
code, a user law from a file runs on both backends (and reproduces the built-in law it re-implements), one ideal
loop serves every law and target, and the log schema is defined once."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from controllers import LAWS, make_controller
from controllers.base import Geometry
from controllers.law import LawOptions
from controllers.python_law import LawFailed
from controllers.registry import law_modules, resolve_law
from snake.backends.base import PlanarState
from snake.core.targets import CircleTarget
from snake.io import log_schema
from snake.run.ideal_rollout import batched_ideal_rollouts, ideal_rollout
from snake.run.pipeline import ShapedController
from snake.run.runner import make_backend
from snake.run.simulate import pipeline_for, simulate, step_loop
from snake.scenarios import get_scenario
from snake.scenarios.files import EXAMPLES_DIR, load_scenario_file

ROOT = Path(__file__).resolve().parents[1]
USER_LAW = EXAMPLES_DIR / "user_law.toml"


def _same(a: dict, b: dict, keys=None) -> list[str]:
    """Fields of two logs that differ (bit for bit; nan equals nan)."""
    keys = sorted(set(a) | set(b)) if keys is None else keys
    return [k for k in keys if k not in a or k not in b or a[k].shape != b[k].shape
            or not np.array_equal(a[k], b[k], equal_nan=True)]


# ------------------------------------------------------------------------------------------- the registry
def test_every_module_that_declares_a_law_is_registered():
    declared = sorted(f"controllers.{p.stem}" for p in (ROOT / "controllers").glob("*.py")
                      if re.search(r"^LAW = LawSpec\(", p.read_text(), re.M))
    assert sorted(law_modules().values()) == declared
    assert list(LAWS)[:5] == ["eq8", "roll_only", "composite", "null_space", "grouped"]  # the paper's order


@pytest.mark.parametrize("name", list(LAWS))
def test_every_law_declares_frozen_validated_options_with_defaults(name):
    spec = LAWS[name]
    assert dataclasses.is_dataclass(spec.options) and spec.options.__dataclass_params__.frozen
    defaults = spec.options()  # every option has a default
    assert all(f.kw_only for f in dataclasses.fields(spec.options))
    if spec.compiled:
        assert isinstance(defaults, LawOptions) and spec.tags and spec.pack is not None
    with pytest.raises(ValueError, match=f"nonsense is not an option of law '{name}'"):
        spec.make_options(nonsense=1.0)


# ------------------------------------------------------------------------------------------- one ideal loop
def _reference_and_loop(scenario, backend_factory=None):
    """(Python reference step_loop log, the one ideal loop's log) of ``scenario`` on the ideal backend."""
    logs = []
    for loop in ("reference", "ideal"):
        backend = make_backend("kinematic", scenario)
        omega0, phi0, gamma0 = scenario.initial_state()
        backend.reset(PlanarState(omega0, phi0, gamma0))
        controller = ShapedController(scenario.make_controller(), pipeline_for(scenario))
        controller.reset(0.0, omega0, phi0, gamma0)
        n = scenario.n_steps + 1
        log, failure = (step_loop(scenario, backend, controller, n) if loop == "reference"
                        else ideal_rollout(backend, controller, n))
        assert failure is None
        logs.append(log)
    return logs


@pytest.mark.parametrize("name", ["fig9", "fig12"])
def test_the_compiled_loop_follows_a_curved_target_as_the_python_reference_does(name):
    """Any target reaches the compiled loop (tabulated at the RK4 stage times): bit for bit the reference."""
    target = CircleTarget(centre=(0.0, 0.2), radius=0.2, speed=0.05, start_angle=-np.pi / 2)
    scenario = get_scenario(name).replace(duration=1.0, target=target)
    reference, loop = _reference_and_loop(scenario)
    assert not _same(reference, loop)
    assert np.ptp(loop["omega_d"][:, 2]) > 0.1  # the target really turns


def test_a_python_law_takes_the_same_step_as_the_reference():
    scenario = load_scenario_file(USER_LAW).scenario.replace(duration=0.5)
    reference, loop = _reference_and_loop(scenario)
    assert not _same(reference, loop)


def test_batched_rollouts_take_any_target():
    target = CircleTarget(centre=(0.0, 0.2), radius=0.2, speed=0.05, start_angle=-np.pi / 2)
    scenarios = [get_scenario("fig9").replace(duration=0.5, target=t) for t in (target, get_scenario("fig9").target)]
    laws, states, singles = [], [], []
    for s in scenarios:
        law = s.make_controller()
        omega0, phi0, gamma0 = s.initial_state()
        law.reset(0.0, omega0, phi0, gamma0)
        laws.append(law)
        states.append(np.concatenate([omega0, phi0, gamma0]))
        singles.append(simulate(s, make_backend("kinematic", s), progress=False))
    batch = batched_ideal_rollouts(laws, states, make_backend("kinematic", scenarios[0]),
                                   pipeline_for(scenarios[0]), scenarios[0].n_steps + 1, workers=1)
    assert list(batch.status) == [0, 0]
    for b, single in enumerate(singles):
        assert not _same({k: v[b] for k, v in batch.log.items()}, single, keys=list(batch.log))


# ------------------------------------------------------------------------------------------- user laws
def test_the_user_law_example_reproduces_the_builtin_law_bit_for_bit_on_the_ideal_backend():
    user = load_scenario_file(USER_LAW).scenario.replace(duration=3.0)
    builtin = get_scenario("fig8").replace(duration=3.0)
    assert user.controller.law.endswith("rolls_in_python.py:RollsOnly")
    a = simulate(user, make_backend("kinematic", user), progress=False)
    b = simulate(builtin, make_backend("kinematic", builtin), progress=False)
    assert not _same(a, b)


def test_the_user_law_example_runs_on_mujoco_as_the_builtin_does():
    user = load_scenario_file(USER_LAW).scenario.replace(duration=0.3)
    builtin = get_scenario("fig8").replace(duration=0.3)
    a = simulate(user, make_backend("mujoco", user), progress=False)
    b = simulate(builtin, make_backend("mujoco", builtin), progress=False)
    assert not _same(a, b)  # the same u to the bit, so the same physics


def _law_file(tmp_path: Path, body: str, *, toml: str = "") -> Path:
    (tmp_path / "bad_law.py").write_text(textwrap.dedent(body))
    scenario = tmp_path / "bad.toml"
    scenario.write_text(f'base = "fig8"\nduration = 1.0\n[controller]\nlaw = "bad_law.py:Bad"\n{toml}')
    return scenario


@pytest.mark.parametrize("body,message", [
    ("""
     class Bad:
         def compute(self, s):
             if s.t >= 0.5:
                 raise ZeroDivisionError("float division by zero")
             return [0.0] * (2 * s.n)
     """, r"raised ZeroDivisionError: float division by zero at t = 0\.5 s"),
    ("""
     class Bad:
         def compute(self, s):
             return [0.0] * s.n
     """, r"returned shape \(6,\), expected \(2n,\) = \(12,\)"),
    ("""
     import math
     class Bad:
         def compute(self, s):
             return [math.nan if s.t >= 0.5 else 0.0] * (2 * s.n)
     """, r"returned a non-finite value \(u\[0\] = nan\) at t = 0\.5 s"),
])
def test_a_failing_user_law_stops_the_run_in_one_line_and_keeps_the_log(tmp_path, body, message, cli_in_process):
    """``python -m snake run`` in this process (snake.cli.main); a stopped run's exit status from a new
    interpreter is tests/test_budget.py's (test_a_failing_user_law_is_one_line_and_keeps_the_partial_log)."""
    scenario = _law_file(tmp_path, body)
    out = tmp_path / "out"
    done = cli_in_process("run", str(scenario), "--backend", "kinematic", "--no-video", "--quiet", "--out", str(out),
                          cwd=ROOT)
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert re.search(message, lines[0]) and "bad_law.py:Bad" in lines[0], lines[0]
    if "t = 0.5" in message:
        log = np.load(out / "kinematic.incomplete.npz")
        assert log["t"][-1] == pytest.approx(0.49, abs=1e-12) or log["t"][-1] == pytest.approx(0.5)
    assert not (out / "kinematic.npz").exists()


def test_a_law_that_raises_is_lawfailed_naming_file_class_and_time(tmp_path):
    (tmp_path / "boom.py").write_text("class Boom:\n    def compute(self, s):\n        raise KeyError('x')\n")
    spec, canonical = resolve_law("boom.py:Boom", tmp_path)
    law = make_controller(canonical, geometry=Geometry(n_units=6))
    with pytest.raises(LawFailed, match=r"boom\.py:Boom raised KeyError: 'x' at t = 1\.25 s"):
        law(1.25, np.zeros(3), np.full(6, 0.1), np.zeros(6))


@pytest.mark.parametrize("law,message", [
    ("missing.py:X", "law file 'missing.py' not found"),
    ("rolls_in_python.py:Nope", "has no class 'Nope'"),
    ("no_such_package.mod:X", "law module 'no_such_package.mod' cannot be imported"),
    ("rolls_in_python.py:", "law must be a built-in name"),
])
def test_bad_law_references_are_one_line_errors(tmp_path, law, message):
    text = f'base = "fig8"\n[controller]\nlaw = "{law}"\n'
    (tmp_path / "s.toml").write_text(text)
    (tmp_path / "rolls_in_python.py").write_text((EXAMPLES_DIR / "rolls_in_python.py").read_text())
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        load_scenario_file(tmp_path / "s.toml")
    assert "\n" not in str(info.value) and str(info.value).startswith(str(tmp_path / "s.toml"))


def test_user_law_options_reach_its_constructor_and_bad_ones_name_the_law(tmp_path):
    (tmp_path / "rolls_in_python.py").write_text((EXAMPLES_DIR / "rolls_in_python.py").read_text())
    (tmp_path / "s.toml").write_text('base = "fig8"\n[controller]\nlaw = "rolls_in_python.py:RollsOnly"\n'
                                     'xi = 0.5\n')
    law = load_scenario_file(tmp_path / "s.toml").scenario.make_controller()
    assert law.law.xi == 0.5
    (tmp_path / "s.toml").write_text('base = "fig8"\n[controller]\nlaw = "rolls_in_python.py:RollsOnly"\n'
                                     'zeta = 0.5\n')
    with pytest.raises(ValueError, match="RollsOnly.*zeta"):
        load_scenario_file(tmp_path / "s.toml")


def test_a_law_file_absent_on_a_ray_worker_is_found_where_the_job_shipped_its_folder(tmp_path, monkeypatch):
    """On a cluster the sweep ships the law's folder as a package of its name (snake.tools.sweep.shipped_folders);
    a worker without the file at the driver's path loads it from there."""
    shipped = tmp_path / "site" / "lawdir"
    shipped.mkdir(parents=True)
    (shipped / "rolls_in_python.py").write_text((EXAMPLES_DIR / "rolls_in_python.py").read_text())
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    spec, _ = resolve_law("/nowhere/on/this/node/lawdir/rolls_in_python.py:RollsOnly")
    assert spec.python.__name__ == "RollsOnly"


def test_a_sweep_ships_the_scenario_and_law_folders():
    from snake.tools.sweep import parse_spec, shipped_folders

    spec = parse_spec({"base": str(USER_LAW), "backend": "kinematic", "duration": 1.0,
                       "grid": {"controller.xi": [0.5, 1.0]}})
    assert shipped_folders(spec) == [str(EXAMPLES_DIR.resolve())]


# ------------------------------------------------------------------------------------------- compiled dispatch
NEW_LAW = '''
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from controllers.base import C_ROLL_RADIUS
from controllers.law import LawOptions, LawSpec, Packed


@dataclass(frozen=True, kw_only=True)
class HalfRollsOptions(LawOptions):
    share: float = 0.5


class HalfRollsTag(NamedTuple):
    law: int = 0


@numba.njit
def half_rolls_command(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B):
    n = phi.size
    u = np.zeros(2 * n)
    u2 = floats[0] * (A @ v) / common[C_ROLL_RADIUS]
    for i in range(n):
        u[n + i] = u2[i]
    return u, False, np.nan, np.nan


LAW = LawSpec(name="half_rolls", paper="a test law", options=HalfRollsOptions,
              pack=lambda options, geometry: Packed(HalfRollsTag(), np.array([options.share])),
              command=half_rolls_command, tags=(HalfRollsTag,))
'''

NEW_LAW_CHECK = '''
import numpy as np
import half_rolls
from controllers.base import Controller
from snake.backends.base import PlanarState
from snake.run.ideal_rollout import ideal_rollout
from snake.run.pipeline import ShapedController
from snake.run.runner import make_backend
from snake.run.simulate import pipeline_for, step_loop
from snake.scenarios import get_scenario

scenario = get_scenario("fig8").replace(duration=0.3)
logs = []
for loop in (step_loop, ideal_rollout):
    backend = make_backend("kinematic", scenario)
    omega0, phi0, gamma0 = scenario.initial_state()
    backend.reset(PlanarState(omega0, phi0, gamma0))
    law = Controller(half_rolls.LAW, half_rolls.LAW.make_options(share=0.25), scenario.geometry, scenario.target)
    shaped = ShapedController(law, pipeline_for(scenario))
    shaped.reset(0.0, omega0, phi0, gamma0)
    args = (scenario, backend, shaped, scenario.n_steps + 1) if loop is step_loop else (backend, shaped,
                                                                                       scenario.n_steps + 1)
    log, failure = loop(*args)
    assert failure is None
    logs.append(log)
same = all(np.array_equal(logs[0][k], logs[1][k], equal_nan=True) for k in logs[1])
print("RESULT", same, float(np.abs(logs[1]["u"][-1, 6:]).max()))
'''


def test_a_new_compiled_law_runs_in_the_compiled_loop_without_any_other_edit(tmp_path):
    """Dispatch is on the tag type: a law declared in a module of its own (here outside the package, in a
    JIT cache of its own so nothing of it stays behind) runs compiled, equal to the Python reference loop. That
    cache starts as a copy of this clone's (what `python -m snake compile` filled: the kernels the new law shares
    with the built-in ones load instead of compiling again); the loop and the law's dispatch, whose types
    include the new law's tag, compile in it."""
    import shutil

    from snake.core import jit

    (tmp_path / "half_rolls.py").write_text(NEW_LAW)
    (tmp_path / "check.py").write_text(NEW_LAW_CHECK)
    shutil.copytree(jit.CACHE_DIR, tmp_path / "cache" / Path(jit.CACHE_DIR).name)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)]),
           "NUMBA_CACHE_DIR_BASE": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, str(tmp_path / "check.py")], capture_output=True, text=True,
                          timeout=900, cwd=ROOT, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    result = done.stdout.split("RESULT")[-1].split()
    assert result[0] == "True" and float(result[1]) > 0.0  # identical logs, and the rolls really turn


# ------------------------------------------------------------------------------------------- the log schema
def test_both_backends_log_exactly_the_schema_with_its_dtypes_and_shapes():
    scenario = get_scenario("fig9").replace(duration=0.05)
    n = scenario.geometry.n_units
    sizes = {"3": 3, "n": n, "2n": 2 * n, "2": 2, "n_motors": 3 * n}
    for backend, fields in (("kinematic", log_schema.COMMON), ("mujoco", (*log_schema.COMMON,
                                                                          *log_schema.MUJOCO))):
        log = simulate(scenario, make_backend(backend, scenario), progress=False)
        assert set(log) == {f.name for f in fields} | {"switch_times"}
        for f in fields:
            expected = tuple(sizes.get(d, -1) for d in f.shape)
            got = log[f.name].shape[1:]
            assert log[f.name].dtype == np.dtype(f.dtype), f.name
            assert log[f.name].shape[0] == scenario.n_steps + 1, f.name
            assert all(e in (-1, g) for e, g in zip(expected, got, strict=True)), (f.name, got)


def test_the_docs_table_of_the_log_is_generated_from_the_schema():
    from snake.tools.export import generated_block

    assert generated_block((ROOT / "docs" / "logs.md").read_text()).strip() == log_schema.markdown_table()


def test_config_json_records_the_user_law_reference(tmp_path, cli_in_process):
    out = tmp_path / "out"
    done = cli_in_process("run", str(USER_LAW), "--backend", "kinematic", "--no-video", "--duration", "0.2",
                          "--out", str(out), cwd=ROOT)
    assert done.returncode == 0, done.stderr
    config = json.loads((out / "config.json").read_text())
    assert json.dumps(config).count("rolls_in_python.py:RollsOnly") >= 1



def test_the_environments_observations_share_the_log_schema():
    """An observation that is a logged quantity names that field (snake.env.tables.LOG_FIELD) and takes its unit;
    the unit written in OBSERVATION_DOCS beside it agrees, and docs/env.md's table shows the field."""
    from snake.env.tables import LOG_FIELD, OBSERVATION_DOCS, observation_unit

    assert set(LOG_FIELD) <= set(OBSERVATION_DOCS) and set(LOG_FIELD.values()) <= set(log_schema.FIELDS)
    for key in LOG_FIELD:
        assert OBSERVATION_DOCS[key][0] == observation_unit(key), key
    doc = (ROOT / "docs" / "env.md").read_text()
    for key, field in LOG_FIELD.items():
        assert re.search(rf"\| `{key}` \|.*\| `{field}` \|", doc), key

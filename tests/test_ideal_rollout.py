"""The compiled ideal closed loop (snake.run.ideal_rollout) against the Python loop of snake.run.simulate, which
drives the same backend through observe/step with the Python controller and pipeline classes: a different
orchestration of the same kernels, so every log field must agree to the bit. Batched rollouts against single
ones, and the JIT cache location."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from snake.backends.base import PlanarState
from snake.core import jit
from snake.io.progress import Progress
from snake.run.ideal_rollout import batched_ideal_rollouts
from snake.run.pipeline import PipelineSettings, ShapedController
from snake.run.runner import make_backend
from snake.run.simulate import pipeline_for, simulate, step_loop
from snake.scenarios import SCENARIOS, get_scenario

ROOT = Path(__file__).resolve().parents[1]


def python_loop(scenario, pipeline):
    """snake.run.simulate's per-step loop, which it runs for every backend but the ideal one."""
    backend = make_backend("kinematic", scenario)
    omega, phi, gamma = scenario.initial_state()
    backend.reset(PlanarState(omega, phi, gamma))
    controller = ShapedController(scenario.make_controller(), pipeline)
    controller.reset(0.0, omega, phi, gamma)
    with Progress(scenario.n_steps + 1, "python loop", enabled=False) as bar:
        log, failure = step_loop(scenario, backend, controller, scenario.n_steps + 1, bar.update)
    assert failure is None
    return log, controller


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("bare", [False, True])
def test_compiled_rollout_is_bit_identical_to_the_python_loop(name, bare):
    scenario = get_scenario(name).replace(duration=2.0)
    pipeline = pipeline_for(scenario, PipelineSettings.bare() if bare else None)
    compiled = simulate(scenario, make_backend("kinematic", scenario), pipeline=pipeline, progress=False)
    log, controller = python_loop(scenario, pipeline)
    assert list(compiled)[:-1] == list(log)  # same fields, same order (switch_times last)
    for key, value in log.items():
        assert value.dtype == compiled[key].dtype, key
        assert np.array_equal(value, compiled[key], equal_nan=True), key
    np.testing.assert_array_equal(compiled["switch_times"], getattr(controller.law, "switch_times", []))


def test_batched_rollouts_equal_single_rollouts_on_two_workers():
    """Three runs that differ in initial shape, gain and law option, and one of another law (fig12's grouped
    alternation on fig9's six units: a second compiled loop in the same call), batched on 2 threads, each equal
    to the bit to its own simulate(). The other law is the one test_batched_grouped_rollouts_keep_their_switch_times
    batches too: one compiled batch loop (numba compiles it per law) serves both tests."""
    base = get_scenario("fig9").replace(duration=1.0)
    variants = [
        base,
        base.replace(phi0=tuple(0.9 * p for p in base.phi0), gain=(2.0, 1.0, 0.5)),
        base.replace(controller=base.controller.__class__(
            law="composite", options=(("configuration_rows", (2, 4, 5)), ("eps", 0.1), ("xi", 1.0)))),
        base.replace(controller=base.controller.__class__(
            law="grouped", options=(("groups", ((1, 3, 5), (2, 4, 6))), ("threshold", 0.001)))),
    ]
    singles = [simulate(s, make_backend("kinematic", s), progress=False) for s in variants]
    laws, states = [], []
    for s in variants:
        law = s.make_controller()
        omega, phi, gamma = s.initial_state()
        law.reset(0.0, omega, phi, gamma)
        laws.append(law)
        states.append(np.concatenate([omega, phi, gamma]))
    batch = batched_ideal_rollouts(laws, states, make_backend("kinematic", base), pipeline_for(base),
                                   base.n_steps + 1, workers=2)
    assert np.all(batch.status == 0) and np.all(batch.filled == base.n_steps + 1)
    for b, single in enumerate(singles):
        for key in batch.log:
            assert np.array_equal(batch.log[key][b], single[key], equal_nan=True), (b, key)


def test_batched_grouped_rollouts_keep_their_switch_times():
    scenario = get_scenario("fig12").replace(duration=12.0)
    single = simulate(scenario, make_backend("kinematic", scenario), progress=False)
    assert single["switch_times"].size >= 1  # the case exercises the discrete state
    law = scenario.make_controller()
    omega, phi, gamma = scenario.initial_state()
    law.reset(0.0, omega, phi, gamma)
    batch = batched_ideal_rollouts([law], [np.concatenate([omega, phi, gamma])], make_backend("kinematic", scenario),
                                   pipeline_for(scenario), scenario.n_steps + 1, workers=1)
    np.testing.assert_array_equal(batch.switch_times[0], single["switch_times"])
    np.testing.assert_array_equal(batch.log["motion_group"][0], single["motion_group"])


def test_every_kernel_module_is_in_the_jit_cache_digest():
    """A module with compiled kernels missing from KERNEL_MODULES would let a stale cache survive its edits."""
    users = set()
    for folder in ("snake", "controllers"):
        for path in (ROOT / folder).rglob("*.py"):
            text = path.read_text()
            if re.search(r"^from snake\.core\.jit import|^import numba|^from numba import", text, re.M):
                users.add(path.relative_to(ROOT).as_posix())
    assert users <= set(jit.KERNEL_MODULES), sorted(users - set(jit.KERNEL_MODULES))
    assert all((ROOT / rel).is_file() for rel in jit.KERNEL_MODULES)


def test_jit_cache_lives_in_the_clone_not_in_home():
    cache = Path(jit.CACHE_DIR).resolve()
    base = os.environ.get("NUMBA_CACHE_DIR_BASE")
    expected = Path(base).resolve() if base else (ROOT / ".jit-cache").resolve()
    assert cache.parent == expected
    assert not cache.is_relative_to(Path.home()) or ROOT.is_relative_to(Path.home())


def test_law_tags_cover_every_compiled_law():
    """Every compiled law's packed tag (each catalog scenario's, and every tag class a LawSpec declares) maps
    back to that law's declaration in compiled dispatch; a class that is no law's tag is refused."""
    from typing import NamedTuple

    from controllers import LAWS
    from controllers.compiled import spec_of_tag

    for name in sorted(SCENARIOS):
        law = get_scenario(name).make_controller()
        if law.compiled:
            assert spec_of_tag(type(law.packed.tag)) is law.spec, name
    for spec in LAWS.values():
        for tag_class in spec.tags:
            assert spec_of_tag(tag_class) is spec, tag_class

    class NotATag(NamedTuple):
        law: int = 0

    with pytest.raises(TypeError, match="is not the tag of a compiled law"):
        spec_of_tag(NotATag)


@pytest.mark.slow
def test_a_closed_loop_compiles_only_its_own_law(tmp_path):
    """With an empty JIT cache, a fig9 (composite) ideal run compiles the composite law and none of the others:
    the law is resolved when the loop is compiled (controllers.compiled), not dispatched at run time (the
    loop runs the composite law's buffered kernel, composite_u_into)."""
    import subprocess
    import sys

    code = (
        "from snake.run.runner import make_backend\n"
        "from snake.run.simulate import simulate\n"
        "from snake.scenarios import get_scenario\n"
        "from controllers import composite, grouped, null_space, resolved_rate, roll_only\n"
        "sc = get_scenario('fig9').replace(duration=0.05)\n"
        "simulate(sc, make_backend('kinematic', sc), progress=False)\n"
        "print([len(k.signatures) for k in (composite.composite_u_into, resolved_rate.resolved_rate_u,\n"
        "       roll_only.roll_only_u, null_space.null_space_u, grouped.grouped_u)])\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR_BASE": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                         check=True, timeout=600)
    assert out.stdout.strip().splitlines()[-1] == "[1, 0, 0, 0, 0]"

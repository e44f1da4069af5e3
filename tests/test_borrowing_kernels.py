"""The kernels compiled without reference counting (snake.core.jit.njit_borrowing) keep their rule: no array
returned, and the loops built from them free every array they allocate."""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import os
import subprocess
import sys
import textwrap

import numba
import numpy as np

from snake.core.jit import KERNEL_MODULES
from snake.run.runner import make_backend
from snake.run.simulate import simulate
from snake.scenarios import get_scenario

# laws that reach the borrowing loop through each of its branches: fig9's composite law has the buffered kernel
# (command_into) and takes its closed form of three motion rows; on 12 units (fig9@12, nine motion rows) it goes
# on to the counting composite_u_into; fig12's grouped law has no buffered kernel but a discrete state
# (advance); fig8's roll-only law has neither
SCENARIOS = ("fig9", "fig9@12", "fig12", "fig8")


def _borrowing_dispatchers() -> dict[str, numba.core.registry.CPUDispatcher]:
    found = {}
    for rel in KERNEL_MODULES:
        module = importlib.import_module(rel[:-3].replace("/", "."))
        for name, value in vars(module).items():
            if isinstance(value, numba.core.registry.CPUDispatcher) and value.targetoptions.get("_nrt") is False:
                found[f"{value.py_func.__module__}.{value.py_func.__qualname__}"] = value
    return found


def _returned_parameters(func) -> list[str]:
    """The array parameters of func (the ones it indexes) or parts of them that a return statement hands back."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    fn = tree.body[0]
    names = {a.arg for a in fn.args.args}
    params = {node.value.id for node in ast.walk(fn)
              if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and node.value.id in names}
    found = []
    for node in ast.walk(fn):
        if isinstance(node, ast.Return) and node.value is not None:
            values = node.value.elts if isinstance(node.value, ast.Tuple) else [node.value]
            for value in values:
                base = value
                while isinstance(base, (ast.Subscript, ast.Attribute)):
                    base = base.value
                if isinstance(base, ast.Name) and base.id in params and not isinstance(value, ast.Attribute):
                    found.append(ast.unparse(value))
    return found


def test_borrowing_kernels_return_no_array():
    """A caller that counts references would count one for a returned array that was never taken (a premature
    free); numba itself refuses to compile a borrowing kernel that returns an array it made, so the rule left to
    check is that none hands back an array it was given: no return statement returns a parameter or a part of
    one (the resolution used to return the law's own u where it was inside its limits)."""
    kernels = _borrowing_dispatchers()
    # the loop, its stage and the limits' resolution are among them (else this test checks nothing)
    for expected in ("snake.run.ideal_rollout.rollout_loop", "snake.run.pipeline.shape_kernel_into",
                     "controllers.limits.saturate_in_null_space_into",
                     "controllers.composite.composite_command_into"):
        assert expected in kernels, sorted(kernels)
    for name, dispatcher in kernels.items():
        assert _returned_parameters(dispatcher.py_func) == [], name


def test_the_return_check_sees_a_returned_parameter():
    def returns_its_argument(u, phi, k):
        if phi[0] > u[0]:
            return u, 1.0, k
        return phi[1:], 0.0, k

    assert sorted(_returned_parameters(returns_its_argument)) == ["phi[1:]", "u"]


_LEAK_SCRIPT = """
import gc, json, sys
from numba.core.runtime import rtsys
from snake.run.runner import make_backend
from snake.run.simulate import simulate
from snake.scenarios import get_scenario
from snake.tools.bench.cases import scenario_for_units
out = {}
for name in sys.argv[1:]:
    base, _, units = name.partition("@")
    sc = scenario_for_units(base, int(units), 1.0) if units else get_scenario(name).replace(duration=1.0)
    simulate(sc, make_backend("kinematic", sc), progress=False)  # compile or load, first allocations
    gc.collect()
    before = rtsys.get_allocation_stats()
    log = simulate(sc, make_backend("kinematic", sc), progress=False)
    rows = int(log["t"].size)
    del log
    gc.collect()
    after = rtsys.get_allocation_stats()
    out[name] = [rows, after.alloc - before.alloc, after.free - before.free]
print(json.dumps(out))
"""


def test_ideal_loops_free_every_array_they_allocate():
    """numba's allocation counters (NUMBA_NRT_STATS) over a whole 1 s ideal run of each branch: as many frees as
    allocations once the log is dropped. A borrowing kernel that received a new array from a counting one
    (instead of passing it a buffer) would never free it: hundreds of allocations more than frees per run. The
    process must also end cleanly: the loop called from Python directly (arrays without numba's memory records
    reaching counting kernels) freed a Python object twice on 12 units and crashed the interpreter at exit."""
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    proc = subprocess.run([sys.executable, "-c", _LEAK_SCRIPT, *SCENARIOS], capture_output=True, text=True,
                          env=env, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    stats = json.loads(proc.stdout.strip().splitlines()[-1])
    for name, (rows, allocated, freed) in stats.items():
        assert rows == 101, (name, rows)
        assert allocated > 0, name  # the run allocates (its workspaces), so the counters are live
        assert allocated == freed, (name, allocated, freed)


def test_borrowing_and_counting_paths_agree_bit_for_bit():
    """The borrowing stage and the counting kernels around it compute the same numbers as the law's own
    Python-facing kernel (controllers.composite.composite_u, which allocates): one state of fig9, u to the bit."""
    from controllers.composite import composite_command, composite_command_into, composite_workspace
    from controllers.base import C_HALF_LENGTH
    from snake.core.kinematics import constraint_matrices_kernel
    from snake.run.pipeline import ShapedController
    from snake.run.simulate import pipeline_for

    sc = get_scenario("fig9")
    law = ShapedController(sc.make_controller(), pipeline_for(sc)).law
    omega, phi, _ = sc.initial_state()
    law.reset(0.0, omega, phi, np.zeros_like(phi))
    p = law.packed
    common = law.common()
    v = np.array([0.01, -0.02, 0.03])
    A, B = constraint_matrices_kernel(float(omega[2]), np.asarray(phi, float), float(common[C_HALF_LENGTH]))
    args = (p.tag, common, np.asarray(p.floats, float), np.asarray(p.index_a, np.int64),
            np.asarray(p.index_b, np.int64), -1, np.asarray(omega, float), np.asarray(phi, float), v, A, B)
    u_alloc, damped, sigma_min, _ = composite_command(*args)
    u = np.empty(2 * phi.size)
    work = composite_workspace(p.tag, args[2], args[3], args[4], phi.size)
    damped_b, sigma_b, _ = composite_command_into(*args, work, u)
    assert u.tobytes() == u_alloc.tobytes()
    assert (damped_b, sigma_b) == (damped, sigma_min)

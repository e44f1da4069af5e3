"""Parameter sweeps on Ray: ``python -m snake sweep SPEC.toml --out DIR [--address ADDR] [--workers N]``.

A sweep is many runs of one base scenario, each a :func:`snake.run.runner.run_scenario` call with some fields
replaced (``dataclasses.replace``), executed as Ray tasks, one row per point in ``DIR/results.csv``.

Spec (TOML)::

    base = "fig9"            # a scenario name (`python -m snake list`) or a scenario file (.toml)
    backend = "both"         # kinematic, mujoco or both (the comparison metrics need both)
    duration = 2.0           # s, simulated time of every point (scenario.duration may vary it)
    metrics = ["slip_rms_m_s", "drag_mean_percent_of_weight"]   # optional: the plotted metrics
    geometry = "clear"       # optional: a geometry preset (snake.model.params.GEOMETRIES), as `run --geometry`
    [fixed]                  # optional: the same replacements for every point
    pipeline.start_ramp = 0.2
    [grid]                   # every combination of the lists
    model.n_rollers = [6, 8, 12]
    model.contact_timeconst = [0.005, 0.02]
    # or instead of [grid]:
    [random]                 # n points, values drawn with np.random.default_rng(seed)
    n = 8
    seed = 0
    controller.eps = {low = 0.01, high = 0.2, log = true}   # a range (int fields: integers, ends included)
    model.contact_timeconst = [0.004, 0.04]                 # a number field: [low, high] is a range too
    model.n_rollers = {choices = [6, 8, 12]}                # one of the values, uniformly
    controller.configuration_rows = [[1, 3, 5], [2, 4, 5]]  # another field: a list is its choices

Keys are dotted, one namespace and one field: ``model.<ModelParams field>``, ``controller.<option of the
base scenario's control law>``, ``scenario.<Scenario field>`` (duration, control_dt, gain, phi0, omega0,
gamma0), ``pipeline.<PipelineSettings field>``, ``mujoco.<MujocoSettings field>``. ``model.n_units``,
``model.half_length`` and ``model.roll_radius`` change the scenario's geometry too (both backends see the same
robot); a new ``n_units`` also gives the paper's phi0 for that n unless ``scenario.phi0`` is set. A field that
may be None (``pipeline.motor_rate_budget``) takes the string ``"none"``; TOML arrays become tuples.

Every key and the type of every value are checked when the spec is read, before anything runs: an unknown key,
a wrong type or an empty list is one error line naming the key. Values of the right type that the model or the
scenario refuse (``model.n_rollers = 2``) are not checked here: the point becomes a row with status ``failed``
and the one-line error, and the sweep goes on; a run the backend stops (divergence, a unit tipping over) is a
row with status ``diverged``. Then the points still to run are held together to the resource bounds
(:func:`check_sweep`), before anything is written and before Ray is imported.

Results: ``DIR/sweep.json`` (the normalised spec; a rerun with another spec into the same DIR is refused),
``DIR/results.csv`` (header, then one row per finished point, appended and fsync'ed as the point finishes, so
a killed sweep keeps every finished row; a torn last line is dropped on resume), ``DIR/points/<id>/`` (each
point's run folder with its config.json; the ``out_dir`` column holds it relative to DIR), and the plots of
:mod:`snake.tools.sweep_report`. Rerunning the same command skips the points already in results.csv (it says
how many) and runs the rest. SIGTERM and Ctrl-C
cancel the pending tasks, keep the finished rows and exit with status 130.

Ray: without ``--address`` (and without ``RAY_ADDRESS``) a local instance with ``--workers`` CPUs (default: all
cores), one task per point, one CPU each. With ``--address`` an existing cluster; the local ``snake`` and
``controllers`` packages travel to it with the job (``runtime_env`` ``py_modules``), and so do the folders of a
scenario-file base and of its user law's file (:func:`shipped_folders`: a user law runs on the workers without
being installed there); their dependencies must be installed on its nodes, and ``DIR`` should be on a file
system every node shares (the driver writes results.csv; each point's folder is written by the node that ran
it).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import importlib.util
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
import tomllib
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from snake.io.atomic import atomic_path, write_json
from snake.tools.sweep_io import (
    METRICS,
    NONE_VALUE,
    SweepError,
    append_row,
    metrics_for,
    read_results,
    row_text,
)

__all__ = [
    "NAMESPACES",
    "STATUSES",
    "SweepSpec",
    "load_spec",
    "parse_spec",
    "expand_points",
    "build_point",
    "run_point",
    "point_metrics",
    "run_sweep",
    "check_sweep",
    "csv_columns",
    "add_arguments",
    "run",
]

NAMESPACES = ("model", "controller", "scenario", "pipeline", "mujoco")
STATUSES = ("ok", "failed", "diverged")
BACKEND_CHOICES = ("kinematic", "mujoco", "both")
#: Scenario fields a sweep may replace (the others are the scenario's identity or set through other keys).
SCENARIO_FIELDS = ("duration", "control_dt", "gain", "phi0", "omega0", "gamma0")
#: model.* fields that are also the scenario's geometry (controllers.base.Geometry).
GEOMETRY_FIELDS = ("n_units", "half_length", "roll_radius")

# ------------------------------------------------------------------------------------------- the spec
@dataclass(frozen=True, kw_only=True)
class SweepSpec:
    """A validated sweep: base scenario, backends, duration, fixed replacements and the varied parameters.

    fixed: {dotted key: value}; grid: {dotted key: (values...)} (every combination); random: {dotted key:
    ("range", low, high, log) or ("choice", values)} with n_random points from default_rng(seed).
    """

    base: str
    backend: str
    duration: float
    fixed: tuple[tuple[str, Any], ...] = ()
    grid: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    random: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    n_random: int = 0
    seed: int = 0
    metrics: tuple[str, ...] = ()
    geometry: str | None = None  # a preset of snake.model.params.GEOMETRIES applied before the replacements
    source: str = ""  # directory of the spec file, for a relative scenario-file base

    def __post_init__(self) -> None:
        if self.backend not in BACKEND_CHOICES:
            raise SweepError(f"backend = {self.backend!r}: need one of {', '.join(BACKEND_CHOICES)}")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise SweepError(f"duration = {self.duration!r} s: need a finite number > 0")
        if bool(self.grid) == bool(self.random):
            raise SweepError("the spec needs exactly one of [grid] or [random], with at least one parameter")
        from snake.model.params import GEOMETRIES

        if self.geometry is not None and self.geometry not in GEOMETRIES:
            raise SweepError(f"geometry = {self.geometry!r}: need one of {', '.join(GEOMETRIES)}")
        unknown = [m for m in self.metrics if m not in metrics_for(self.backend)]
        if unknown:
            raise SweepError(f"metrics: {unknown} are not measured with backend = {self.backend!r}; measured: "
                             f"{', '.join(metrics_for(self.backend))}")

    @property
    def varied(self) -> tuple[str, ...]:
        """The varied dotted keys, in spec order."""
        return tuple(k for k, _ in (self.grid or self.random))

    @property
    def backends(self) -> tuple[str, ...]:
        return ("kinematic", "mujoco") if self.backend == "both" else (self.backend,)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d.pop("source")
        return json.loads(json.dumps(d))  # tuples -> lists, as read back from sweep.json


def _field_types(cls: type) -> dict[str, Any]:
    """{field: resolved type hint} of a dataclass (string annotations resolved)."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}


def _coerce(key: str, value: Any, hint: Any) -> Any:
    """``value`` (from TOML) as the type ``hint`` wants; SweepError naming ``key`` if it cannot be."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return _tuples(value)
    if origin in (typing.Union, types.UnionType):
        if type(None) in args and value == NONE_VALUE:
            return None
        errors = []
        for option in args:
            if option is type(None):
                continue
            try:
                return _coerce(key, value, option)
            except SweepError as exc:
                errors.append(str(exc))
        allowed = " or ".join(_type_name(a) for a in args)
        raise SweepError(f"{key} = {value!r}: need {allowed}")
    if hint is bool:
        if isinstance(value, bool):
            return value
    elif hint is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif hint is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif hint is str:
        if isinstance(value, str):
            return value
    elif origin is tuple:
        if isinstance(value, (list, tuple)):
            if len(args) == 2 and args[1] is Ellipsis:
                return tuple(_coerce(key, v, args[0]) for v in value)
            if len(value) == len(args):
                return tuple(_coerce(key, v, a) for v, a in zip(value, args, strict=True))
    else:
        raise SweepError(f"{key}: a field of type {_type_name(hint)} cannot be set by a sweep")
    raise SweepError(f"{key} = {value!r}: need {_type_name(hint)}")


def _type_name(hint: Any) -> str:
    if hint is type(None):
        return f"{NONE_VALUE!r}"
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_type_name(args[0])}"
        return f"a list of {len(args)} ({', '.join(_type_name(a) for a in args)})"
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(hint))
    return {int: "an integer", float: "a number", str: "a string", bool: "true/false"}.get(hint, str(hint))


def _tuples(value: Any) -> Any:
    return tuple(_tuples(v) for v in value) if isinstance(value, (list, tuple)) else value


class _AnyKeys(dict):
    """The keys of a user law's options: any name, any type (its constructor checks them)."""

    def __contains__(self, key: object) -> bool:
        return True

    def __getitem__(self, key: str) -> Any:
        return Any


def key_types(base_law: str) -> dict[str, dict[str, Any]]:
    """{namespace: {field: type hint}} of every key a sweep of a scenario with control law ``base_law`` may set."""
    from controllers import law_spec
    from snake.backends.mujoco_backend import MujocoSettings
    from snake.model.params import ModelParams
    from snake.run.pipeline import PipelineSettings
    from snake.scenarios import Scenario

    options = law_spec(base_law).options
    # a user law's class is not a dataclass: its constructor takes whatever the spec gives (Any)
    law = _field_types(options) if dataclasses.is_dataclass(options) else _AnyKeys()
    scenario = _field_types(Scenario)
    return {
        "model": _field_types(ModelParams),
        "controller": law,
        "scenario": {k: scenario[k] for k in SCENARIO_FIELDS},
        "pipeline": _field_types(PipelineSettings),
        "mujoco": _field_types(MujocoSettings),
    }


def _flatten(section: str, table: Any, stop: Callable[[Any], bool] = lambda v: False) -> dict[str, Any]:
    """{"ns.field": value} from a TOML table written either ``ns.field = v`` or ``"ns.field" = v``."""
    if not isinstance(table, dict):
        raise SweepError(f"[{section}] must be a table of dotted keys, got {table!r}")
    flat: dict[str, Any] = {}
    for ns, inner in table.items():
        if "." in ns:
            flat[ns] = inner
        elif isinstance(inner, dict) and not stop(inner):
            for name, value in inner.items():
                flat[f"{ns}.{name}"] = value
        else:
            raise SweepError(f"[{section}] {ns}: a key needs a namespace, one of {', '.join(NAMESPACES)} "
                             "(e.g. model.n_rollers)")
    return flat


def _check_key(key: str, types_: dict[str, dict[str, Any]]) -> Any:
    ns, _, name = key.partition(".")
    if ns not in NAMESPACES:
        raise SweepError(f"{key}: unknown namespace {ns!r}; known: {', '.join(NAMESPACES)}")
    if name not in types_[ns]:
        raise SweepError(f"{key}: unknown key; {ns}.* fields are {', '.join(types_[ns])}")
    return types_[ns][name]


def _is_rule(v: Any) -> bool:
    return isinstance(v, dict) and bool({"low", "high", "choices"} & set(v))


def _random_rule(key: str, rule: Any, hint: Any) -> tuple[Any, ...]:
    """("range", low, high, log) or ("choice", values) of a [random] entry: a number field takes ``[low,
    high]`` or ``{low, high, log}``; any field takes ``{choices = [...]}``; another field also a plain list of
    its values."""
    number = _optional_inner(hint) in (int, float)
    if isinstance(rule, dict) and "choices" in rule:
        if set(rule) != {"choices"} or not isinstance(rule["choices"], list) or not rule["choices"]:
            raise SweepError(f"[random] {key} = {rule!r}: need {{choices = [a non-empty list of values]}}")
        return ("choice", tuple(_coerce(key, v, hint) for v in rule["choices"]))
    if isinstance(rule, list) and not number:
        if not rule:
            raise SweepError(f"[random] {key}: the list of values is empty")
        return ("choice", tuple(_coerce(key, v, hint) for v in rule))
    if isinstance(rule, list):
        if len(rule) != 2:
            raise SweepError(f"[random] {key} = {rule!r}: a range is [low, high] (or {{low, high, log}}); "
                             "for a set of values write {choices = [...]}")
        rule = {"low": rule[0], "high": rule[1]}
    if not isinstance(rule, dict):
        raise SweepError(f"[random] {key} = {rule!r}: need [low, high], {{low, high, log}} or {{choices = [...]}}")
    if set(rule) - {"low", "high", "log"} or not {"low", "high"} <= set(rule):
        raise SweepError(f"[random] {key} = {rule!r}: a range is {{low = ., high = ., log = false}}")
    if not number:
        raise SweepError(f"[random] {key}: a range needs a number field, this one is {_type_name(hint)}")
    base_hint = _optional_inner(hint)
    low, high = (_coerce(key, rule[k], base_hint) for k in ("low", "high"))
    log = rule.get("log", False)
    if not isinstance(log, bool):
        raise SweepError(f"[random] {key}: log = {log!r}: need true or false")
    if not low <= high or (log and low <= 0):
        raise SweepError(f"[random] {key}: need low <= high" + (" and low > 0 for log" if log else ""))
    return ("range", low, high, log)


def parse_spec(data: dict[str, Any], source: str = "") -> SweepSpec:
    """A :class:`SweepSpec` from the parsed TOML ``data``; SweepError (naming the key) for anything malformed."""
    known = {"base", "scenario", "geometry", "backend", "duration", "seed", "fixed", "grid", "random", "metrics",
             "name", "description"}
    extra = sorted(set(data) - known)
    if extra:
        raise SweepError(f"unknown top-level key(s) {extra}; known: {', '.join(sorted(known))}")
    if "base" in data and "scenario" in data:
        raise SweepError("base and scenario name the same thing (the base scenario): give one")
    base = data.get("base", data.get("scenario"))
    if not isinstance(base, str) or not base:
        raise SweepError("base: need a scenario name or a scenario file path (a string)")
    scenario = load_base(base, source)
    types_ = key_types(scenario.controller.law)
    duration = data.get("duration", scenario.duration)
    if isinstance(duration, bool) or not isinstance(duration, (int, float)):
        raise SweepError(f"duration = {duration!r}: need a number of seconds")
    backend = data.get("backend", "both")
    if not isinstance(backend, str):
        raise SweepError(f"backend = {backend!r}: need one of {', '.join(BACKEND_CHOICES)}")
    fixed = []
    for key, value in _flatten("fixed", data.get("fixed", {})).items():
        fixed.append((key, _coerce(key, value, _check_key(key, types_))))
    grid = []
    for key, values in _flatten("grid", data.get("grid", {})).items():
        hint = _check_key(key, types_)
        if not isinstance(values, list):
            raise SweepError(f"[grid] {key} = {values!r}: need a list of values")
        if not values:
            raise SweepError(f"[grid] {key}: the list of values is empty")
        grid.append((key, tuple(_coerce(key, v, hint) for v in values)))
    random_table = dict(data.get("random", {}))
    n_random = random_table.pop("n", random_table.pop("samples", 0))
    if "seed" in random_table and "seed" in data:
        raise SweepError("seed is given twice (top level and [random]): give one")
    seed = random_table.pop("seed", data.get("seed", 0))
    random = []
    if random_table or "random" in data:
        if isinstance(n_random, bool) or not isinstance(n_random, int) or n_random < 1:
            raise SweepError(f"[random] n = {n_random!r}: need an integer >= 1 (the number of points)")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SweepError(f"[random] seed = {seed!r}: need an integer >= 0")
    for key, rule in _flatten("random", random_table, stop=_is_rule).items():
        random.append((key, _random_rule(key, rule, _check_key(key, types_))))
    metrics = data.get("metrics", [])
    if not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics):
        raise SweepError(f"metrics = {metrics!r}: need a list of metric names")
    keys = [k for k, _ in grid] + [k for k, _ in random]
    clash = sorted(set(keys) & {k for k, _ in fixed})
    if clash:
        raise SweepError(f"{clash[0]}: set in [fixed] and varied as well")
    return SweepSpec(
        base=base,
        backend=backend,
        duration=float(duration),
        fixed=tuple(fixed),
        grid=tuple(grid),
        random=tuple(random),
        n_random=n_random if random else 0,
        seed=seed if random else 0,
        metrics=tuple(metrics),
        geometry=_geometry_name(data.get("geometry")),
        source=source,
    )


def _geometry_name(value: Any) -> str | None:
    if value is not None and not isinstance(value, str):
        raise SweepError(f"geometry = {value!r}: need a preset name (a string)")
    return value


def _optional_inner(hint: Any) -> Any:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        inner = [a for a in typing.get_args(hint) if a is not type(None)]
        return inner[0] if len(inner) == 1 else hint
    return hint


def load_spec(path: str | os.PathLike) -> SweepSpec:
    """Read and validate a spec file (module docstring)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise SweepError(f"spec file {str(p)!r} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"spec file {str(p)!r} is not valid TOML: {exc}") from None
    return parse_spec(data, source=str(p.resolve().parent))


def load_base(base: str, source: str = ""):
    """The base scenario: a catalogue name, or a scenario file (relative paths from the spec's folder)."""
    return load_base_with_model(base, source)[0]


def load_base_with_model(base: str, source: str = "") -> tuple[Any, dict[str, Any]]:
    """(base scenario, its ModelParams overrides besides the geometry): {} for a catalogue name, the file's
    [model] table for a scenario file (read by ``snake.scenarios.files.load_scenario_file``)."""
    from snake.scenarios import SCENARIOS, get_scenario

    if base in SCENARIOS:
        return get_scenario(base), {}
    if base.endswith(".toml"):
        path = Path(source, base) if source and not os.path.isabs(base) else Path(base)
        if not path.exists():  # a worker of a cluster: the folder came with the job (shipped_folders)
            found = importlib.util.find_spec(path.parent.name)
            if found is not None and found.submodule_search_locations:
                path = Path(list(found.submodule_search_locations)[0]) / path.name
        try:
            from snake.scenarios import files  # scenario files (TOML), when that module is present
        except ImportError:
            raise SweepError(
                f"base = {base!r}: scenario files need snake.scenarios.files, which this version lacks; "
                f"use a scenario name ({', '.join(SCENARIOS)})"
            ) from None
        loaded = files.load_scenario_file(path)
        return loaded.scenario, dict(loaded.model)
    raise SweepError(f"base = {base!r}: unknown scenario; known: {', '.join(SCENARIOS)}, or a .toml file")


# ------------------------------------------------------------------------------------------- points
def point_id(params: dict[str, Any]) -> str:
    """Stable 12-hex id of a point's varied values (the name of its folder; what resume matches)."""
    text = json.dumps(params, sort_keys=True, default=list)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def expand_points(spec: SweepSpec) -> list[dict[str, Any]]:
    """The points of a sweep: {dotted key: value} of the varied keys, grid in row-major spec order, random
    drawn key by key per point from ``np.random.default_rng(seed)``."""
    if spec.grid:
        keys = [k for k, _ in spec.grid]
        return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in spec.grid))]
    rng = np.random.default_rng(spec.seed)
    points = []
    for _ in range(spec.n_random):
        point = {}
        for key, rule in spec.random:
            if rule[0] == "choice":
                point[key] = rule[1][int(rng.integers(len(rule[1])))]
            else:
                _, low, high, log = rule
                if isinstance(low, int):
                    if log:
                        point[key] = int(round(math.exp(rng.uniform(math.log(low), math.log(high)))))
                    else:
                        point[key] = int(rng.integers(low, high, endpoint=True))
                else:
                    point[key] = (
                        float(math.exp(rng.uniform(math.log(low), math.log(high))))
                        if log
                        else float(rng.uniform(low, high))
                    )
        points.append(point)
    return points


def build_point(spec: SweepSpec, params: dict[str, Any]):
    """(scenario, model, MuJoCo settings, pipeline settings) of one point: the base with [fixed] and the
    point's values replaced. ValueError where the scenario or the model refuses a value."""
    from snake.backends.mujoco_backend import MujocoSettings
    from snake.run.pipeline import PipelineSettings
    from snake.run.runner import model_params_for, scenario_for_geometry
    from snake.scenarios import ControllerSpec, paper_initial_angles

    base, base_model = load_base_with_model(spec.base, spec.source)
    if spec.geometry is not None:  # the preset's R for the control law too, as `run --geometry` does
        base = scenario_for_geometry(base, spec.geometry)
    values = {**dict(spec.fixed), **params}
    by_ns: dict[str, dict[str, Any]] = {ns: {} for ns in NAMESPACES}
    for key, value in values.items():
        ns, _, name = key.partition(".")
        by_ns[ns][name] = value
    changes: dict[str, Any] = {"duration": spec.duration, **by_ns["scenario"]}
    if by_ns["controller"]:
        options = {**base.controller.kwargs, **by_ns["controller"]}
        changes["controller"] = ControllerSpec(law=base.controller.law, options=tuple(options.items()))
    geometry = {k: by_ns["model"].pop(k) for k in GEOMETRY_FIELDS if k in by_ns["model"]}
    if geometry:
        changes["geometry"] = dataclasses.replace(base.geometry, **geometry)
        n = changes["geometry"].n_units
        if n != base.geometry.n_units and "phi0" not in changes:
            changes["phi0"] = paper_initial_angles(n)
    scenario = base.replace(**changes)
    overrides = {**base_model, **by_ns["model"]}
    if spec.geometry is not None:
        overrides = {"roll_radius": scenario.geometry.roll_radius, **overrides}
    model = model_params_for(scenario, geometry=spec.geometry, **overrides)
    settings = dataclasses.replace(MujocoSettings(), **by_ns["mujoco"])
    shaping = dataclasses.replace(PipelineSettings(), **by_ns["pipeline"])
    return scenario, model, settings, shaping


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def point_metrics(results: dict[str, Any], model: Any = None) -> dict[str, float]:
    """The :data:`METRICS` a finished run_scenario ``results`` ({backend: log, "comparison": metrics}) has,
    and with ``model`` (ModelParams) its bend range."""
    out: dict[str, float] = {}
    if model is not None:
        from snake.model.bend_range import collision_free_range

        bend = collision_free_range(model)
        out["bend_limit_rad"] = float(bend.bend_limit)
        out["ring_touch_rad"] = float(bend.touch)
    for name in ("kinematic", "mujoco"):
        log = results.get(name)
        if log is None:
            continue
        err = np.linalg.norm(log["omega"][:, :2] - log["omega_d"][:, :2], axis=1)
        out[f"{name}_tracking_rms_m"] = _rms(err)
        out[f"{name}_final_error_m"] = float(err[-1])
        out[f"{name}_min_det_ATA_m2"] = float(np.min(log["det_ATA"]))
        out[f"{name}_final_det_ATA_m2"] = float(log["det_ATA"][-1])
        out[f"{name}_max_abs_phi_rad"] = float(np.max(np.abs(log["phi"])))
    c = results.get("comparison")
    if c:
        for key in ("head_deviation_rms_m", "head_deviation_max_m", "head_deviation_rms_percent_of_path",
                    "heading_error_rms_rad"):
            if c.get(key) is not None:
                out[key] = float(c[key])
        if "slip_rms_all_m_s" in c:
            out["slip_rms_m_s"] = float(c["slip_rms_all_m_s"])
            pct = [p for p in c["slip_per_unit"]["rms_percent_of_roll_speed"] if p is not None]
            if pct:
                out["slip_rms_percent_of_roll"] = float(np.mean(pct))
        if "axial_drag_per_unit" in c:
            drag = c["axial_drag_per_unit"]
            out["drag_mean_N"] = float(np.mean(drag["mean_N"]))
            out["drag_mean_percent_of_weight"] = float(np.mean(drag["mean_percent_of_unit_weight"]))
            out["drag_max_N"] = float(np.max(drag["max_N"]))
        if "tilt_max_deg" in c:
            out["tilt_max_deg"] = float(c["tilt_max_deg"])
    return out


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}"[:500]


def run_point(spec: SweepSpec, params: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """Run one point into ``out_dir`` (its run folder); the row {point, params..., status, error, wall_s,
    metrics..., out_dir}. Never raises for the point's own failures: they become its status and error."""
    from snake.run.runner import run_scenario
    from snake.run.simulate import RunAborted

    t0, c0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"point": point_id(params), **params, "status": "ok", "error": "", "out_dir": out_dir}
    try:
        scenario, model, settings, shaping = build_point(spec, params)
        results = run_scenario(
            scenario,
            spec.backends,
            out_dir,
            model=model,
            settings=settings,
            shaping=shaping,
            force=True,
            progress=False,
            command=f"sweep point {row['point']}: " + json.dumps(params, default=list),
        )
        metrics = point_metrics(results, model)
        bad = [k for k, v in metrics.items() if not math.isfinite(v)]
        if bad:
            row.update(status="diverged", error=f"non-finite {', '.join(bad)}")
        row.update(metrics)
    except RunAborted as exc:
        row.update(status="diverged", error=_one_line(exc))
    except Exception as exc:  # noqa: BLE001  (a point's failure is data: it is recorded, the sweep goes on)
        row.update(status="failed", error=_one_line(exc))
    # paths in messages as the table holds them (relative to DIR), so results.csv names no machine's folders
    row["error"] = row["error"].replace(str(out_dir), os.path.join(*Path(out_dir).parts[-2:]))
    row["wall_s"] = time.perf_counter() - t0
    row["cpu_s"] = time.process_time() - c0  # < wall_s when the point shared its core with other work
    if not Path(out_dir, "config.json").exists():  # refused before anything ran: no run folder
        row["out_dir"] = ""
    return row


# ------------------------------------------------------------------------------------------- results.csv
def csv_columns(spec: SweepSpec) -> list[str]:
    """The header of results.csv."""
    return ["point", *spec.varied, "status", "error", "wall_s", "cpu_s", *metrics_for(spec.backend), "out_dir"]


def _prepare(spec: SweepSpec, out: Path) -> set[str]:
    """Create DIR, write/check sweep.json and results.csv's header; the ids of the points already done."""
    out.mkdir(parents=True, exist_ok=True)
    meta = out / "sweep.json"
    wanted = {"spec": spec.to_dict(), "columns": csv_columns(spec), "metrics_doc": METRICS}
    wanted = json.loads(json.dumps(wanted))
    if meta.exists():
        held = json.loads(meta.read_text())
        if held.get("spec") != wanted["spec"]:
            raise SweepError(f"--out {str(out)!r} holds another sweep (its sweep.json differs); use another --out")
    else:
        write_json(meta, wanted)
    results = out / "results.csv"
    if not results.exists():
        with atomic_path(results) as tmp:
            tmp.write_text(row_text(csv_columns(spec), {c: c for c in csv_columns(spec)}))
        return set()
    header, rows = read_results(results, repair=True)
    if header != csv_columns(spec):
        raise SweepError(f"{results} has another header than this sweep's; use another --out")
    return {r["point"] for r in rows if r["status"] in STATUSES}


# ------------------------------------------------------------------------------------------- resource bounds
#: bytes allowed per row of results.csv (about 40 columns; a point's error is cut to 500 characters)
ROW_BYTES = 2000


def _done_points(out: Path) -> set[str]:
    """Ids of the points an earlier run of the sweep finished (DIR/results.csv, read without changing it)."""
    try:
        _, rows = read_results(out / "results.csv")
    except (OSError, UnicodeDecodeError, ValueError):
        return set()
    return {r["point"] for r in rows if r.get("status") in STATUSES}


def check_sweep(
    spec: SweepSpec,
    out_dir: str | os.PathLike,
    *,
    points: list[dict[str, Any]] | None = None,
    workers: int | None = None,
    address: str | None = None,
    plots: bool = True,
    limits: Any = None,
) -> Any:
    """Refuse (ValueError, one line with the estimate and the limit) a sweep whose runs together exceed the
    resource bounds of snake.run.budget (``limits``: a budget.Limits, default from the environment), before
    anything is written or Ray is imported; its budget.TotalEstimate otherwise.

    Each point still to run (``points``, default every point, less those already in DIR/results.csv) is built
    and estimated as run_scenario estimates it (snake.run.runner.check_inputs); a point its own checks refuse
    (a value the model refuses, units outside the backend's range) costs nothing (it becomes a ``failed`` row)
    and is left out, but one over a bound on its own is counted, so it makes the sweep over that bound too and
    the sweep is refused before it starts. All the points' steps are held against
    OMNISNAKE_MAX_STEPS; the logs of the points that run at once (``workers``, default os.cpu_count(), on this
    machine; not checked with a cluster ``address`` or RAY_ADDRESS, whose nodes check their own points)
    against OMNISNAKE_MAX_LOG_BYTES; the disk of every point, :data:`ROW_BYTES` per row and (``plots``) one
    figure per varied key and the heatmap against OMNISNAKE_MAX_DISK_BYTES, else the free space where
    ``out_dir`` is."""
    from snake.run.budget import FIGURE_BYTES, Limits, check_runs
    from snake.run.runner import check_inputs

    limits = limits or Limits.from_env()
    out = Path(out_dir)
    if points is None:
        done = _done_points(out)
        points = [p for p in expand_points(spec) if point_id(p) not in done]
    estimates = []
    for params in points:
        try:
            scenario, model, _, _ = build_point(spec, params)
            estimates.append(check_inputs(scenario, spec.backends, model, bounds=False))
        except ValueError:  # the point is refused when it runs: a failed row, no cost
            continue
    cluster = address or os.environ.get("RAY_ADDRESS")
    concurrent = 0 if cluster else (workers or os.cpu_count() or 1)
    extra = len(points) * ROW_BYTES + (FIGURE_BYTES * (len(spec.varied) + 1) if plots else 0.0)
    where = f"sweep {spec.base} ({len(points)} points on {spec.backend})"
    return check_runs(where, estimates, concurrent=concurrent, out_dir=out, extra_disk_bytes=extra,
                      fewer=f"pass --workers below {min(concurrent, len(estimates))}", limits=limits)


# ------------------------------------------------------------------------------------------- Ray driver
def shipped_folders(spec: SweepSpec) -> list[str]:
    """Folders a sweep on a cluster sends with the job besides the packages: the folder of a scenario-file base
    and of its user law's file (each arrives as a package of its folder's name, where the workers look for a file
    that is not on their own disk: controllers.registry, :func:`load_base_with_model`)."""
    from controllers import is_law_reference

    folders = []
    if spec.base.endswith(".toml"):
        path = Path(spec.source, spec.base) if spec.source and not os.path.isabs(spec.base) else Path(spec.base)
        folders.append(str(path.resolve().parent))
        law = load_base(spec.base, spec.source).controller.law
        where = law.rpartition(":")[0]
        if is_law_reference(law) and where.endswith(".py"):
            folders.append(str(Path(where).parent))
    return list(dict.fromkeys(folders))


def _ray_init(address: str | None, workers: int | None, folders: list[str] | None = None,
              quiet: bool = False) -> bool:
    """Connect to (``address``, sending the packages and ``folders`` with the job) or start (local, ``workers``
    CPUs) Ray; True if this call started it. ``quiet``: Ray's own INFO lines (the instance it started) off."""
    import logging

    import ray

    level = logging.WARNING if quiet else logging.INFO

    if ray.is_initialized():
        return False
    address = address or os.environ.get("RAY_ADDRESS") or None
    if address:
        import controllers
        import snake

        code = [os.path.dirname(m.__file__) for m in (snake, controllers)] + list(folders or [])
        ray.init(address=address, runtime_env={"py_modules": code}, log_to_driver=True, logging_level=level)
    else:
        ray.init(address="local", num_cpus=workers or os.cpu_count(), include_dashboard=False,
                 log_to_driver=True, logging_level=level)
    return True


def run_sweep(
    spec: SweepSpec,
    out_dir: str | os.PathLike,
    *,
    address: str | None = None,
    workers: int | None = None,
    say: Callable[[str], None] = print,
    plots: bool = True,
    quiet: bool = False,
) -> dict[str, Any]:
    """Run every point of ``spec`` not yet in ``DIR/results.csv`` as a Ray task, appending each row as it
    finishes; ``say`` gets the progress lines (a header, then one line per finished point). The points still to
    run are first held together to the resource bounds (:func:`check_sweep`; ``plots``: whether the plots will
    be drawn, for the disk estimate): ValueError, nothing written, Ray not imported. ``quiet``: Ray's own INFO
    lines off too (``say`` is the caller's). Returns {"points",
    "skipped", "ran", "by_status", "wall_s"}. KeyboardInterrupt (SIGTERM through the CLI) cancels the pending
    tasks and propagates after the finished rows are on disk."""
    if workers is not None and workers < 1:
        raise SweepError(f"--workers {workers}: need >= 1")
    out = Path(out_dir)
    points = expand_points(spec)
    # the resource bounds of every point still to run, together: before anything is written or Ray imported
    done = _done_points(out)
    cost = check_sweep(spec, out, points=[p for p in points if point_id(p) not in done], workers=workers,
                       address=address, plots=plots)
    from snake.run.extras import require

    require("ray", "python -m snake sweep")  # the sweep extra: one line saying what to install, exit 2
    done = _prepare(spec, out)
    todo = [p for p in points if point_id(p) not in done]
    skipped = len(points) - len(todo)
    say(f"sweep {spec.base} ({spec.backend}): {len(points)} points, {skipped} already in "
        f"{out / 'results.csv'} (skipped), {len(todo)} to run: about {cost.steps:.3g} steps, "
        f"{cost.disk_bytes / 1e6:.3g} MB of disk")
    columns = csv_columns(spec)
    by_status = {s: 0 for s in STATUSES}
    t0 = time.perf_counter()
    if todo:
        import ray

        pending: list[Any] = []
        started = False
        previous = signal.getsignal(signal.SIGTERM)
        main_thread = threading.current_thread() is threading.main_thread()
        try:
            started = _ray_init(address, workers, shipped_folders(spec), quiet=quiet)
            if main_thread:  # after ray.init, which installs its own (fatal) SIGTERM handler in the driver
                signal.signal(signal.SIGTERM, _interrupt)
            task = ray.remote(num_cpus=1, max_retries=0)(run_point)
            spec_ref = ray.put(spec)
            folders = out.resolve() / "points"
            of_ref = {task.remote(spec_ref, p, str(folders / point_id(p))): p for p in todo}
            pending = list(of_ref)
            finished = 0
            while pending:
                ready, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                for ref in ready:
                    row = _collect(ray, ref, of_ref[ref], folders)
                    if row["out_dir"]:  # relative to DIR, so the table moves with its folder
                        row["out_dir"] = os.path.relpath(row["out_dir"], out.resolve())
                    append_row(out / "results.csv", row_text(columns, row))
                    by_status[row["status"]] += 1
                    finished += 1
                    note = f" ({row['error']})" if row["error"] else ""
                    say(f"[{skipped + finished}/{len(points)}] {row['point']} {row['status']} "
                        f"{row['wall_s']:.1f} s{note}")
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref, force=True)
            say(f"interrupted: {sum(by_status.values())} new rows kept in {out / 'results.csv'}; rerun the same "
                "command to run the rest")
            raise
        finally:
            if started:
                ray.shutdown()
            if main_thread:
                signal.signal(signal.SIGTERM, previous)
    return {
        "points": len(points),
        "skipped": skipped,
        "ran": sum(by_status.values()),
        "by_status": by_status,
        "wall_s": time.perf_counter() - t0,
    }


def _interrupt(signum: int, frame: object) -> None:
    """SIGTERM during a sweep unwinds like Ctrl-C: pending tasks are cancelled, finished rows stay."""
    raise KeyboardInterrupt(f"signal {signum}")


def _collect(ray: Any, ref: Any, params: dict[str, Any], folders: Path) -> dict[str, Any]:
    """The row a finished task returned; a task Ray itself lost (its worker died) becomes a failed row."""
    try:
        return ray.get(ref)
    except Exception as exc:  # noqa: BLE001  (the worker died: the point is failed, the sweep goes on)
        pid = point_id(params)
        return {"point": pid, **params, "status": "failed", "error": _one_line(exc), "wall_s": math.nan,
                "cpu_s": math.nan, "out_dir": str(folders / pid)}


# ------------------------------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m snake sweep``."""
    parser.add_argument("spec", help="sweep spec (TOML; see docs/sweeps.md)")
    parser.add_argument("--out", required=True, help="output directory (results.csv, points/, plots)")
    parser.add_argument("--address", help="Ray cluster address (default: RAY_ADDRESS, else a local instance)")
    parser.add_argument("--workers", type=int, help="local Ray CPUs = parallel points (default: all cores)")
    parser.add_argument("--no-plots", action="store_true", help="skip the plots (sweep-report draws them)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines (the header and one per point)")


def _progress(line: str) -> None:
    """A progress line of the CLI's sweep: on stderr, as the progress of every command, so stdout holds the
    summary and the table."""
    print(line, file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """``python -m snake sweep``: run the sweep, then draw its plots and print its table."""
    from snake.tools import sweep_report

    spec = load_spec(args.spec)
    # the resource bounds, then Ray (the sweep extra: one line saying what to install), then the runs
    summary = run_sweep(spec, args.out, address=args.address, workers=args.workers,
                        say=(lambda _: None) if args.quiet else _progress, plots=not args.no_plots,
                        quiet=args.quiet)
    counts = ", ".join(f"{n} {s}" for s, n in summary["by_status"].items())
    print(f"ran {summary['ran']} points ({counts}) in {summary['wall_s']:.1f} s; skipped {summary['skipped']}")
    if not args.no_plots:
        for path in sweep_report.plot_sweep(args.out):
            print(f"wrote {path}")
    print(sweep_report.format_results(args.out))
    return 0

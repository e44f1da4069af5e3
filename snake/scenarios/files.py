"""Scenario files: a run described in a few lines of TOML (docs/scenarios.md has every key).

::

    base = "fig8"            # optional: start from a scenario of `python -m snake list`
    title = "sideways"
    duration = 30.0          # s
    [target]
    kind = "line"
    start = [0.0, 0.0, 3.141592653589793]
    velocity = [0.0, 0.05, 0.0]
    [controller]
    law = "roll_only"        # a key of controllers.LAWS (or "my_law.py:MyLaw"), then its options by name
    [model]
    kv = 5.0                 # any snake.model.params.ModelParams field

Everything is checked before anything runs: an unknown key, a wrong type or a value out of range is one
ValueError line ``FILE: KEY must be ALLOWED, got VALUE``. A file with only ``base = "fig9"`` gives exactly the
catalog's fig9 scenario. The examples shipped with the package are in ``snake/scenarios/examples/``.

``law = "my_law.py:MyLaw"`` (a path relative to the scenario file) or ``law = "package.module:MyLaw"`` names a
user law (controllers.python_law has its protocol); the table's other keys are its constructor's keyword
options. Loading such a file runs that Python code, as running any script does.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controllers import LAWS, is_law_reference, resolve_law
from controllers.head_lift import HEAD_LIFT_KEY, HeadLift
from controllers.base import Geometry
from snake.core.targets import make_target
from snake.model.params import GEOMETRIES, ModelParams
from snake.scenarios.pipeline_settings import PipelineSettings
from snake.scenarios.catalog import SCENARIOS, ControllerSpec, Scenario, paper_initial_angles

__all__ = [
    "EXAMPLES_DIR",
    "TOP_LEVEL_KEYS",
    "ScenarioFile",
    "example_files",
    "is_scenario_file",
    "load_scenario",
    "load_scenario_file",
    "parse_scenario_text",
]

EXAMPLES_DIR = Path(__file__).with_name("examples")

#: Every top-level key of a scenario file and what it holds.
TOP_LEVEL_KEYS = {
    "base": "name of a catalog scenario to start from (`python -m snake list`)",
    "title": "text shown in figures and videos",
    "duration": "simulated time, s > 0",
    "control_dt": "control step, s in (0, duration]",
    "omega0": "initial head pose [x, y, theta] [m, m, rad]",
    "phi0": "initial relative joint angles, n_units numbers in (-pi/2, pi/2) rad",
    "gamma0": "initial world rolls, n_units numbers, rad",
    "gain": "diag(K) of eq. (8), 3 numbers >= 0 [1/s]",
    "target": "table: the desired head path omega_d(t) (snake.core.targets)",
    "controller": "table: law and its options",
    "model": "table: geometry (a preset of snake.model.params.GEOMETRIES) and ModelParams fields",
    "pipeline": "table: preset (default or bare) and PipelineSettings fields (start_ramp, joint_limit_margin, "
                "motor_rate_budget, limits); \"none\" for a field that may be None",
}
PIPELINE_PRESETS = ("default", "bare")
_GEOMETRY_KEYS = ("n_units", "half_length", "roll_radius")  # ModelParams fields that are also Geometry's


@dataclass(frozen=True, kw_only=True)
class ScenarioFile:
    """A loaded scenario file. source: the path as given; text: the file's content; scenario: what it
    describes; model: ModelParams overrides besides the geometry (which lives in scenario.geometry)."""

    source: str
    text: str
    scenario: Scenario
    model: tuple[tuple[str, Any], ...] = ()
    geometry_preset: str | None = None  # [model] geometry
    roll_radius_given: bool = False  # [model] roll_radius
    pipeline: tuple[tuple[str, Any], ...] = ()  # [pipeline] keys, preset included

    def pipeline_settings(self, preset: str | None = None, **overrides: Any) -> PipelineSettings:
        """The command pipeline (snake.run.pipeline.PipelineSettings) of this file: preset ``preset`` (else the
        file's [pipeline] preset, else "default"), then the file's [pipeline] fields, then ``overrides``
        (the command line's flags)."""
        return pipeline_settings_from(dict(self.pipeline), preset, **overrides)

    def resolve(self, geometry: str | None = None, **overrides: Any) -> tuple[Scenario, ModelParams]:
        """(scenario, MuJoCo model) with geometry preset ``geometry`` (else the file's [model] geometry, else
        "paper"; snake.model.params.GEOMETRIES): the preset's fields, then the file's [model] keys, then
        ``overrides``. The scenario takes the preset's roll radius unless the file sets roll_radius."""
        preset = geometry or self.geometry_preset or "paper"
        if preset not in GEOMETRIES:
            raise ValueError(f"geometry {preset!r} is unknown; known: {', '.join(GEOMETRIES)}")
        scenario = self.scenario
        if not self.roll_radius_given:
            g = dataclasses.replace(scenario.geometry, roll_radius=GEOMETRIES[preset]["roll_radius"])
            scenario = scenario if g == scenario.geometry else scenario.replace(geometry=g)
        g = scenario.geometry
        fields = {**GEOMETRIES[preset], "n_units": g.n_units, "half_length": g.half_length,
                  "roll_radius": g.roll_radius}
        return scenario, ModelParams(**{**fields, **dict(self.model), **overrides})

    def model_params(self, **overrides: Any) -> ModelParams:
        """The MuJoCo model of :meth:`resolve` with the file's own geometry preset."""
        return self.resolve(None, **overrides)[1]

    def to_dict(self) -> dict[str, str]:
        """What config.json records: the path and the file's full content."""
        return {"path": self.source, "content": self.text}


def pipeline_settings_from(table: dict[str, Any], preset: str | None = None,
                           **overrides: Any) -> PipelineSettings:
    """PipelineSettings of a [pipeline] table's keys (preset and fields), preset ``preset`` taking precedence
    over the table's, then ``overrides`` (None values ignored)."""
    fields = {k: v for k, v in table.items() if k != "preset"}
    chosen = preset or table.get("preset", "default")
    if chosen not in PIPELINE_PRESETS:
        raise ValueError(f"pipeline preset must be one of {', '.join(PIPELINE_PRESETS)}, got {chosen!r}")
    base = PipelineSettings.bare() if chosen == "bare" else PipelineSettings()
    return dataclasses.replace(base, **{**fields, **{k: v for k, v in overrides.items() if v is not None}})


def is_scenario_file(argument: str) -> bool:
    """Whether a command-line scenario argument names a file (ends in .toml, or is an existing file) rather
    than a catalog name."""
    if argument in SCENARIOS:
        return False
    return argument.lower().endswith(".toml") or Path(argument).is_file()


def example_files() -> list[Path]:
    """The example scenario files shipped with the package, sorted by name."""
    return sorted(EXAMPLES_DIR.glob("*.toml"))


def load_scenario_file(path: str | Path) -> ScenarioFile:
    """Read and check the scenario file at ``path`` (a bare example name like ``sideways.toml`` is also
    looked up among the shipped examples). ValueError (one line, naming the file and key) on any problem."""
    p = Path(path)
    if not p.exists() and not p.parent.parts and (EXAMPLES_DIR / p.name).exists():
        p = EXAMPLES_DIR / p.name
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path}: is not UTF-8 text") from None
    return parse_scenario_text(text, source=str(path), name=p.stem, base_dir=p.resolve().parent)


def load_scenario(path: str | Path) -> Scenario:
    """The Scenario a scenario file describes, with its [model] geometry preset's roll radius applied
    (:meth:`ScenarioFile.resolve`); ValueError as :func:`load_scenario_file`. The hook snake.env uses."""
    return load_scenario_file(path).resolve()[0]


def parse_scenario_text(text: str, *, source: str, name: str, base_dir: str | Path | None = None) -> ScenarioFile:
    """Check and turn a scenario file's ``text`` into a :class:`ScenarioFile` (``source`` names it in errors;
    ``name`` becomes scenario.name unless ``base`` alone is given, which keeps the base's name; ``base_dir``: the
    folder a user law's file is relative to, default the working directory)."""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: is not valid TOML: {exc}") from None
    try:
        return _build(table, source, name, text, Path(base_dir) if base_dir is not None else Path.cwd())
    except _KeyError as exc:
        raise ValueError(f"{source}: {exc}") from None


class _KeyError(ValueError):
    """A problem with one key; the message starts with the key."""


def _build(table: dict[str, Any], source: str, name: str, text: str, base_dir: Path) -> ScenarioFile:
    unknown = [k for k in table if k not in TOP_LEVEL_KEYS]
    if unknown:
        raise _KeyError(f"{unknown[0]} is not a scenario key (unknown key); allowed: {', '.join(TOP_LEVEL_KEYS)}")
    if "base" in table:
        base_name = _string("base", table["base"])
        if base_name not in SCENARIOS:
            raise _KeyError(f"base must be one of {', '.join(SCENARIOS)}, got {base_name!r}")
        base = SCENARIOS[base_name]
    else:
        if "controller" not in table:
            raise _KeyError("controller is missing: a file without base needs a [controller] table with a law")
        base = None
    if base is not None and set(table) == {"base"}:
        return ScenarioFile(source=source, text=text, scenario=base)

    model_table = table.get("model", {})
    preset = None
    if isinstance(model_table, dict) and "geometry" in model_table:
        model_table = dict(model_table)
        preset = model_table.pop("geometry")
        if preset not in GEOMETRIES:
            raise _KeyError(f"model.geometry must be one of {', '.join(map(repr, GEOMETRIES))}, got {preset!r}")
    model = dict(_model_table(model_table))
    roll_radius_given = "roll_radius" in model
    geometry = base.geometry if base is not None else Geometry(n_units=ModelParams().n_units)
    geometry_changes = {k: model.pop(k) for k in _GEOMETRY_KEYS if k in model}
    if geometry_changes:
        geometry = dataclasses.replace(geometry, **geometry_changes)
    n = geometry.n_units
    changes: dict[str, Any] = {"name": name, "geometry": geometry}
    if "title" in table:
        changes["title"] = _string("title", table["title"])
    elif base is None:
        changes["title"] = name
    for key in ("duration", "control_dt"):
        if key in table:
            changes[key] = _number(key, table[key], "s", positive=True)
    if "omega0" in table:
        changes["omega0"] = _numbers("omega0", table["omega0"], 3, "m, m, rad")
    if "phi0" in table:
        phi0 = _numbers("phi0", table["phi0"], n, "rad")
        bad = [x for x in phi0 if not abs(x) < math.pi / 2]
        if bad:
            raise _KeyError(f"phi0 must be {n} numbers in (-pi/2, pi/2) [rad] (the yaw range), got {list(phi0)}")
        changes["phi0"] = phi0
    elif base is None or n != base.geometry.n_units:
        changes["phi0"] = paper_initial_angles(n)
    if "gamma0" in table:
        changes["gamma0"] = _numbers("gamma0", table["gamma0"], n, "rad")
    elif base is not None and base.gamma0 is not None and n != base.geometry.n_units:
        changes["gamma0"] = None
    if "gain" in table:
        gain = _numbers("gain", table["gain"], 3, "1/s")
        if min(gain) < 0:
            raise _KeyError(f"gain must be 3 finite numbers >= 0 [1/s] (diag K of eq. (8)), got {list(gain)}")
        changes["gain"] = gain
    if "target" in table:
        try:
            changes["target"] = make_target(table["target"])
        except ValueError as exc:
            raise _KeyError(f"target.{exc}") from None
    if "controller" in table:
        changes["controller"] = _controller(table["controller"], base.controller if base is not None else None,
                                            base_dir)
    duration = changes.get("duration", base.duration if base else Scenario.__dataclass_fields__["duration"].default)
    control_dt = changes.get(
        "control_dt", base.control_dt if base else Scenario.__dataclass_fields__["control_dt"].default
    )
    if control_dt > duration:
        raise _KeyError(f"control_dt must be in (0, duration = {duration:g}] [s], got {control_dt!r}")
    try:
        if base is not None:
            scenario = base.replace(**changes)
        else:
            scenario = Scenario(**changes)
    except ValueError as exc:  # the controller's own checks of its options, with the scenario's geometry
        message = str(exc)
        options = dict(changes.get("controller", base.controller if base else None).options)
        named = next((k for k in options if message.startswith(k)), None)
        raise _KeyError(f"controller.{message}" if named else f"controller: {message}") from None
    except Exception as exc:  # noqa: BLE001  (a user law's constructor: any error of its own is one line)
        law = changes.get("controller", base.controller if base else None).law
        text = " ".join(str(exc).split())
        raise _KeyError(f"controller: law {law} failed to start: {type(exc).__name__}: {text[:200]}") from None
    pipeline = _pipeline_table(table.get("pipeline", {}))
    file = ScenarioFile(source=source, text=text, scenario=scenario, model=tuple(sorted(model.items())),
                        geometry_preset=preset, roll_radius_given=roll_radius_given, pipeline=pipeline)
    try:
        file.model_params()
    except ValueError as exc:  # ModelParams' own range checks ("ModelParams.kv = ... is invalid: allowed ...")
        message = str(exc)
        named = message.startswith("ModelParams.")
        raise _KeyError("model." + message.removeprefix("ModelParams.") if named else f"model: {message}") from None
    return file


def _string(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise _KeyError(f"{key} must be a string, got {value!r}")
    return value


def _number(key: str, value: Any, unit: str, *, positive: bool = False) -> float:
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
    if not ok or (positive and value <= 0):
        raise _KeyError(f"{key} must be a finite number{' > 0' if positive else ''} [{unit}], got {value!r}")
    return float(value)


def _numbers(key: str, value: Any, size: int, unit: str) -> tuple[float, ...]:
    if (
        not isinstance(value, list)
        or len(value) != size
        or not all(not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x) for x in value)
    ):
        raise _KeyError(f"{key} must be a list of {size} finite numbers [{unit}], got {value!r}")
    return tuple(float(x) for x in value)


def _model_table(table: Any) -> list[tuple[str, Any]]:
    """[model] keys, converted to ModelParams' types (lists -> tuples); values are checked by ModelParams."""
    if not isinstance(table, dict):
        raise _KeyError(f"model must be a table of ModelParams fields, got {table!r}")
    fields = {f.name: f for f in dataclasses.fields(ModelParams)}
    hints = typing.get_type_hints(ModelParams)
    out = []
    for key, value in table.items():
        if key not in fields:
            raise _KeyError(
                f"model.{key} is not a model parameter (unknown key); allowed: geometry, {', '.join(fields)}"
            )
        out.append((key, _convert(f"model.{key}", value, hints[key])))
    return out


def _pipeline_table(table: Any) -> tuple[tuple[str, Any], ...]:
    """[pipeline] keys: preset ("default" or "bare") and PipelineSettings fields ("none" for None), checked by
    building the settings."""
    if not isinstance(table, dict):
        raise _KeyError(f"pipeline must be a table of preset and PipelineSettings fields, got {table!r}")
    fields = {f.name for f in dataclasses.fields(PipelineSettings)}
    hints = typing.get_type_hints(PipelineSettings)
    out = {}
    for key, value in table.items():
        if key == "preset":
            if value not in PIPELINE_PRESETS:
                raise _KeyError(f"pipeline.preset must be one of {', '.join(map(repr, PIPELINE_PRESETS))}, "
                                f"got {value!r}")
            out[key] = value
        elif key in fields:
            may_be_none = type(None) in typing.get_args(hints[key])
            out[key] = None if value == "none" and may_be_none else _convert(f"pipeline.{key}", value, hints[key])
        else:
            raise _KeyError(f"pipeline.{key} is not a pipeline setting (unknown key); allowed: preset, "
                            f"{', '.join(sorted(fields))}")
    try:
        pipeline_settings_from(out)
    except ValueError as exc:  # PipelineSettings' own checks ("PipelineSettings.start_ramp=... : need ...")
        raise _KeyError("pipeline." + str(exc).removeprefix("PipelineSettings.")) from None
    return tuple(sorted(out.items()))


def _controller(table: Any, base: ControllerSpec | None, base_dir: Path) -> ControllerSpec:
    """[controller]: law (default: the base's) and its options by name (merged over the base's options when
    the law is the base's). A user law ("file.py:Class", relative to base_dir) is loaded here; its options go to
    its constructor as given (lists as tuples)."""
    if not isinstance(table, dict):
        raise _KeyError(f"controller must be a table with a law, got {table!r}")
    law = table.get("law", base.law if base is not None else None)
    if isinstance(law, str) and is_law_reference(law):
        try:
            law = resolve_law(law, base_dir)[1]
        except ValueError as exc:
            raise _KeyError(f"controller.law: {exc}") from None
        options = {k: _convert(f"controller.{k}", v, HeadLift) if k == HEAD_LIFT_KEY else _tuples(v)
                   for k, v in table.items() if k != "law"}
        return ControllerSpec(law=law, options=tuple(options.items()))
    if law not in LAWS:
        raise _KeyError(f"controller.law must be one of {', '.join(LAWS)} or 'file.py:Class', got {law!r}")
    cls = LAWS[law].options
    hints = typing.get_type_hints(cls)
    allowed = [f.name for f in dataclasses.fields(cls) if f.init]
    options = dict(base.options) if base is not None and base.law == law else {}
    for key, value in table.items():
        if key == "law":
            continue
        if key == HEAD_LIFT_KEY:  # every law's: the head lifted by the pitch joints (controllers.head_lift)
            options[key] = _convert(f"controller.{key}", value, HeadLift)
            continue
        if key not in allowed:
            raise _KeyError(
                f"controller.{key} is not an option of law {law!r} (unknown key); allowed: law, {', '.join(allowed)}, "
                f"{HEAD_LIFT_KEY}"
            )
        options[key] = _convert(f"controller.{key}", value, hints[key])
    return ControllerSpec(law=law, options=tuple(options.items()))


def _tuples(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    if isinstance(value, dict):
        return {k: _tuples(v) for k, v in value.items()}
    return value


def _convert(key: str, value: Any, hint: Any) -> Any:
    """value read from TOML as the type ``hint`` (float, int, str, bool, tuple[...], X | None, a dataclass);
    _KeyError naming ``key`` and the expected type otherwise. Ranges are left to the receiving dataclass."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(members) == 1:
            return _convert(key, value, members[0])
        for member in members:
            try:
                return _convert(key, value, member)
            except _KeyError:
                continue
        raise _KeyError(f"{key} must be {' or '.join(_describe(m) for m in members)}, got {value!r}")
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list):
            raise _KeyError(f"{key} must be {_describe(hint)}, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(f"{key}[{i}]", v, args[0]) for i, v in enumerate(value))
        if len(value) != len(args):
            raise _KeyError(f"{key} must be {_describe(hint)}, got {value!r}")
        return tuple(_convert(f"{key}[{i}]", v, a) for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise _KeyError(f"{key} must be {_describe(hint)}, got {value!r}")
        sub_hints = typing.get_type_hints(hint)
        names = [f.name for f in dataclasses.fields(hint) if f.init]
        for k in value:
            if k not in names:
                raise _KeyError(f"{key}.{k} is not a key (unknown key); allowed: {', '.join(names)}")
        try:
            return hint(**{k: _convert(f"{key}.{k}", v, sub_hints[k]) for k, v in value.items()})
        except (TypeError, ValueError) as exc:
            raise _KeyError(f"{key}: {exc}") from None
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _KeyError(f"{key} must be a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _KeyError(f"{key} must be an integer, got {value!r}")
        return value
    if hint is str or hint is bool:
        if not isinstance(value, hint):
            raise _KeyError(f"{key} must be {_describe(hint)}, got {value!r}")
        return value
    return value


def _describe(hint: Any) -> str:
    origin = typing.get_origin(hint)
    if origin is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_describe(args[0])}s"
        return f"a list of {len(args)} {_describe(args[0])}s"
    if dataclasses.is_dataclass(hint):
        return f"a table of {', '.join(f.name for f in dataclasses.fields(hint) if f.init)}"
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}.get(hint, str(hint))

"""Fuzzing (hypothesis) of scenario files, sweep specs and `python -m snake run` arguments: generated values,
valid and invalid, for every key and flag. Each input either runs or exits non-zero with exactly one
``error:`` line on stderr, never a traceback, and leaves no partial output under --out (docs/robustness.md,
"Fuzzing", gives the kinds and counts). The CI tests draw few examples, derandomized; the ``slow`` ones many.

The CLI is called in-process (``snake.cli.main``), so one interpreter and one JIT cache serve every example;
OMNISNAKE_MAX_STEPS is set low, so that generated durations that would run for minutes are refused by the
resource bounds (snake.run.budget) instead, which is itself one of the outcomes under test."""

from __future__ import annotations

import dataclasses
import json
import math
import re
import shutil
import signal
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from controllers import LAWS
from snake.cli import main
from snake.core.targets import TARGET_KINDS, target_fields
from snake.model.params import ModelParams
from snake.scenarios import SCENARIOS
from snake.scenarios.files import TOP_LEVEL_KEYS, parse_scenario_text
from snake.tools.sweep import expand_points, parse_spec
from snake.tools.sweep_io import SweepError

MAX_STEPS = 400  # OMNISNAKE_MAX_STEPS in these tests: 4 s of the 0.01 s control step, 0.8 s of MuJoCo physics

# ---------------------------------------------------------------------------------------------- values
SPECIAL_FLOATS = [0.0, -0.0, -1.0, 1e-300, 5e-324, 1e300, 1.7e308, -1e300, math.nan, math.inf, -math.inf]
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(SPECIAL_FLOATS),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
)
NAMES = st.one_of(st.sampled_from(["", " ", "unknown", "fig99", "nan", "none", "é", "a.b"]), st.text(max_size=6))
SCALARS = st.one_of(NUMBERS, st.booleans(), NAMES)
ANY_VALUE = st.one_of(SCALARS, st.lists(SCALARS, max_size=4), st.dictionaries(NAMES, SCALARS, max_size=2))
FACTORS = [1.0, 1.0, 1.0, 0.5, 2.0, 0.0, -1.0, 1e-9, 1e9, math.nan, math.inf]


def perturbed(default) -> st.SearchStrategy:
    """Values near a valid default (the default itself most often, then scaled, negated, NaN, inf) or of any
    type: valid and invalid values of a field."""
    if isinstance(default, bool):
        near = st.booleans()
    elif isinstance(default, int):
        near = st.sampled_from([default, default + 1, default - 1, 0, -default, 2 * default, 10**9])
    elif isinstance(default, float):
        near = st.sampled_from(FACTORS).map(lambda f: default * f if default else f)
    elif isinstance(default, tuple) and default and all(isinstance(x, (int, float)) for x in default):
        near = st.lists(st.sampled_from(FACTORS), min_size=len(default), max_size=len(default)).map(
            lambda fs: [x * f for x, f in zip(default, fs, strict=True)])
    else:
        near = st.just(default) if isinstance(default, str) else st.nothing()
    keep = st.just(list(default) if isinstance(default, tuple) else default)
    # two in three the valid default, then near it, then anything
    return st.integers(0, 5).flatmap(lambda k: keep if k < 4 else near if k == 4 and not near.is_empty
                                     else ANY_VALUE)


# ---------------------------------------------------------------------------------------------- TOML
def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_key(k: str) -> str:
    """A bare (dotted where it has dots, as sweep keys are written) or quoted TOML key."""
    return k if re.fullmatch(r"[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*", k) else json.dumps(k)


def toml_text(table: dict) -> str:
    """TOML of a table whose values are scalars, lists, inline tables or (one level of) sub-tables; a key whose
    value is None (an option whose default is None) is left out, as TOML has no null."""
    top = [f"{toml_key(k)} = {toml_value(v)}" for k, v in table.items() if not isinstance(v, dict) and v is not None]
    subs = [f"[{json.dumps(k)}]\n" + "\n".join(f"{toml_key(a)} = {toml_value(b)}" for a, b in v.items()
                                               if b is not None)
            for k, v in table.items() if isinstance(v, dict)]
    return "\n".join(top + subs) + "\n"


# ---------------------------------------------------------------------------------------------- scenario files
_MODEL_DEFAULTS = {f.name: getattr(ModelParams(), f.name) for f in dataclasses.fields(ModelParams) if f.init}


def _plain(value):
    """An option's default as TOML can hold it (a nested dataclass as a table)."""
    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value


def _law_options(law: str) -> dict:
    cls = LAWS[law].options
    return {f.name: _plain(getattr(cls(), f.name)) for f in dataclasses.fields(cls) if f.init} if cls else {}


@st.composite
def scenario_tables(draw) -> dict:
    """A scenario file's table: every top-level key may appear, with near-valid or arbitrary values; the
    [model], [controller] and [target] tables draw their keys from the real fields plus unknown names."""
    table: dict = {}
    if draw(st.integers(0, 9)) > 0:  # most files start from a catalog scenario
        table["base"] = draw(st.one_of(st.sampled_from(list(SCENARIOS)), st.sampled_from(list(SCENARIOS)), NAMES,
                                       SCALARS))
    table["duration"] = draw(st.one_of(st.floats(0.02, 0.2), st.floats(0.02, 0.2), perturbed(0.1)))
    for key in ("control_dt", "omega0", "phi0", "gamma0", "gain", "title"):
        if draw(st.integers(0, 5)) == 0:
            default = {"control_dt": 0.01, "omega0": (0.0, 0.0, 2.0), "phi0": (0.3,) * 6, "gamma0": (0.0,) * 6,
                       "gain": (1.0, 1.0, 1.0), "title": "t"}[key]
            table[key] = draw(perturbed(default))
    if draw(st.integers(0, 9)) == 0:
        table[draw(NAMES)] = draw(ANY_VALUE)  # an unknown top-level key (or a known one, any value)
    if draw(st.booleans()):
        keys = draw(st.lists(st.sampled_from([*_MODEL_DEFAULTS, "geometry", "unknown_field"]), max_size=3,
                             unique=True))
        model = {}
        for k in keys:
            if k == "n_units":
                model[k] = draw(st.one_of(st.sampled_from([2, 3, 6, 9, 29, 30, 100, 101, 400, -1, 0]), SCALARS))
            elif k == "geometry":
                model[k] = draw(st.one_of(st.sampled_from(["paper", "clear"]), NAMES))
            else:
                model[k] = draw(perturbed(_MODEL_DEFAULTS.get(k, 1.0)))
        table["model"] = model
    if draw(st.integers(0, 3)) == 0:
        law = draw(st.one_of(st.sampled_from(list(LAWS)), NAMES, st.just("missing.py:Law")))
        controller = {"law": law}
        options = _law_options(law) if law in LAWS else {}
        for k in draw(st.lists(st.sampled_from([*options, "unknown_option"]), max_size=2, unique=True)):
            controller[k] = draw(perturbed(options.get(k, 1.0)))
        table["controller"] = controller
    if draw(st.integers(0, 3)) == 0:
        kind = draw(st.one_of(st.sampled_from(list(TARGET_KINDS)), NAMES))
        target = {"kind": kind}
        fields = target_fields(kind) if kind in TARGET_KINDS else ()
        for k in draw(st.lists(st.sampled_from([*fields, "unknown_key"]), max_size=2, unique=True)):
            target[k] = draw(ANY_VALUE)
        table["target"] = target
    return table


def one_line_value_error(call) -> bool:
    """Run ``call``; True if it returned, False if it raised a one-line ValueError (anything else fails)."""
    try:
        call()
    except ValueError as exc:
        assert "\n" not in str(exc) and str(exc).strip(), repr(exc)
        return False
    return True


def check_parse(table: dict) -> None:
    text = toml_text(table)
    ok = one_line_value_error(lambda: parse_scenario_text(text, source="fuzz.toml", name="fuzz"))
    event("file accepted" if ok else "file refused")


def check_cli(argv: list[str], out: Path, capfd) -> int:
    """``python -m snake`` in-process on argv (with --out out --quiet --no-video): exactly the outcomes of the
    module docstring. Returns the exit status."""
    shutil.rmtree(out, ignore_errors=True)  # tmp_path is shared by the examples of one test
    capfd.readouterr()
    previous = signal.getsignal(signal.SIGTERM)
    try:
        status = main([*argv, "--out", str(out), "--quiet", "--no-video"])
    except SystemExit as exc:  # argparse
        status = exc.code
    finally:
        signal.signal(signal.SIGTERM, previous)
    captured = capfd.readouterr()
    event(f"exit status {status}")
    assert "Traceback" not in captured.err and "Traceback" not in captured.out, captured.err
    assert status in (0, 2, 3), (status, captured.err)  # 1 = an error no check foresaw
    files = sorted(p.name for p in out.iterdir()) if out.exists() else []
    assert not [f for f in files if ".partial-" in f], files  # no temporary file left behind
    if status == 0:
        assert "config.json" in files and not [f for f in files if "incomplete" in f], files
        shutil.rmtree(out, ignore_errors=True)
        return status
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    if status == 2:  # refused before anything was written
        assert not out.exists(), files
    else:  # stopped while running: the config and the partial log of the backend that stopped
        incomplete = [f for f in files if f.endswith(".incomplete.npz")]
        assert len(incomplete) == 1 and "config.json" in files, files
    shutil.rmtree(out, ignore_errors=True)
    return status


@pytest.fixture
def few_steps(monkeypatch):
    monkeypatch.setenv("OMNISNAKE_MAX_STEPS", str(MAX_STEPS))


FUZZ = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
CI = dict(FUZZ, derandomize=True, database=None)


@settings(max_examples=150, **CI)
@given(table=scenario_tables())
def test_fuzz_scenario_files_parse(table):
    check_parse(table)


@pytest.mark.slow
@settings(max_examples=3000, **FUZZ)
@given(table=scenario_tables())
def test_fuzz_scenario_files_parse_long(table):
    check_parse(table)


def _run_file(table, backend, tmp_path, capfd) -> int:
    path = tmp_path / "fuzz.toml"
    path.write_text(toml_text(table), encoding="utf-8")
    return check_cli(["run", str(path), "--backend", backend], tmp_path / "out", capfd)


@settings(max_examples=12, **CI)
@given(table=scenario_tables(), backend=st.sampled_from(["kinematic", "kinematic", "mujoco", "both"]))
def test_fuzz_scenario_files_run(table, backend, tmp_path, capfd, few_steps):
    _run_file(table, backend, tmp_path, capfd)


@pytest.mark.slow
@settings(max_examples=300, **FUZZ)
@given(table=scenario_tables(), backend=st.sampled_from(["kinematic", "mujoco", "both"]))
def test_fuzz_scenario_files_run_long(table, backend, tmp_path, capfd, few_steps):
    _run_file(table, backend, tmp_path, capfd)


# ---------------------------------------------------------------------------------------------- CLI flags
FLAG_VALUES = st.one_of(
    st.sampled_from(["0", "-1", "nan", "inf", "-inf", "1e300", "1e-300", "5e-324", "", "abc", "0x10", "1_0"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**6), 10**6).map(str),
    NAMES,
)


def flag(*valid: str) -> st.SearchStrategy:
    """A flag's value: one of ``valid`` three times in four, else any of FLAG_VALUES."""
    return st.integers(0, 3).flatmap(lambda k: st.sampled_from(valid) if k < 3 and valid else FLAG_VALUES)


#: flag -> strategy of its value (valid values, then FLAG_VALUES); None: a switch
RUN_FLAGS = {
    "--backend": flag("kinematic", "mujoco", "both"),
    "--duration": flag("0.05", "0.1", "0.2"),
    "--control-dt": flag("0.01", "0.02", "0.004"),
    "--timestep": flag("0.002", "0.001", "1e-14"),
    "--robot": flag("omni", "wheeled"),
    "--geometry": flag("paper", "clear"),
    "--terrain": flag("flat", "slope:5", "rough:0.01", "steps:0.01", "pegs:0.5", "slope:nan", "rough:-1:0:0",
                      "pegs:"),
    "--pipeline": flag("default", "bare"),
    "--start-ramp": flag("0", "0.5"),
    "--motor-rate-budget": flag("0.8", "1"),
    "--joint-limit-margin": flag("0.35", "0"),
    "--limits": flag("avoid", "clip"),
    "--width": flag("320", "640"), "--height": flag("240", "480"), "--fps": flag("10", "30"),
    "--camera": flag("side", "track", "top"), "--ghost": flag("line", "solid", "none"),
    "--t-start": flag("0", "0.02"), "--t-end": flag("0.05", "0.1"),
    "--force": None, "--show-contacts": None,
}


@st.composite
def run_arguments(draw) -> list[str]:
    scenario = draw(st.one_of(st.sampled_from([*SCENARIOS, "user_law.toml", "sideways.toml"]), NAMES,
                              st.just("missing.toml")))
    argv = ["run", scenario]
    if draw(st.booleans()):  # mostly short, so that the valid ones run
        argv += ["--duration", draw(st.sampled_from(["0.05", "0.1"]))]
    for flag in draw(st.lists(st.sampled_from(list(RUN_FLAGS)), max_size=4, unique=True)):
        argv += [flag] if RUN_FLAGS[flag] is None else [flag, draw(RUN_FLAGS[flag])]
    if draw(st.integers(0, 9)) == 0:
        argv.append(draw(st.sampled_from(["--unknown-flag", "--duration", "extra"])))
    return argv


def _run_args(argv, tmp_path, capfd) -> int:
    return check_cli(argv, tmp_path / "out", capfd)


@settings(max_examples=20, **CI)
@given(argv=run_arguments())
def test_fuzz_run_arguments(argv, tmp_path, capfd, few_steps):
    _run_args(argv, tmp_path, capfd)


@pytest.mark.slow
@settings(max_examples=400, **FUZZ)
@given(argv=run_arguments())
def test_fuzz_run_arguments_long(argv, tmp_path, capfd, few_steps):
    _run_args(argv, tmp_path, capfd)


# ---------------------------------------------------------------------------------------------- sweep specs
#: sweep key -> a valid value of it (the fuzzing perturbs it); the last three are not keys
SWEEP_KEYS = {"model.n_rollers": 8, "model.contact_timeconst": 0.01, "model.n_units": 6, "model.kv": 5.0,
              "controller.eps": 0.05, "controller.xi": 1.0, "scenario.duration": 0.1, "scenario.control_dt": 0.01,
              "pipeline.start_ramp": 0.5, "pipeline.motor_rate_budget": 0.8, "mujoco.max_tilt": 0.5,
              "model.unknown": 1.0, "unknown.key": 1.0, "controller": 1.0}


@st.composite
def perturbed_sweep_specs(draw) -> dict:
    """Any spec: every top-level key near its valid value or of any type, sections with real and unknown keys."""
    base = draw(st.integers(0, 5).flatmap(
        lambda k: st.sampled_from(["fig9", "fig10", "fig8"]) if k < 5 else st.one_of(NAMES, SCALARS)))
    spec: dict = {"base": base}
    for key, value in (("backend", "kinematic"), ("duration", 0.1), ("geometry", "paper"),
                       ("metrics", ["slip_rms_m_s"]), ("seed", 0)):
        if draw(st.booleans()):
            spec[key] = draw(perturbed(value))
    section = draw(st.sampled_from(["grid", "grid", "random", "fixed", "none"]))
    keys = draw(st.lists(st.sampled_from(list(SWEEP_KEYS)), max_size=2, unique=True))
    if section == "grid":
        spec["grid"] = {k: draw(st.one_of(st.lists(perturbed(SWEEP_KEYS[k]), max_size=3), SCALARS)) for k in keys}
    elif section == "random":
        table = {"n": draw(st.one_of(st.integers(1, 3), st.integers(-1, 4), SCALARS))}
        for k in keys:
            v = SWEEP_KEYS[k]
            table[k] = draw(st.one_of(
                st.fixed_dictionaries({"low": perturbed(v), "high": perturbed(2 * v)}, optional={"log": SCALARS}),
                st.fixed_dictionaries({"choices": st.lists(perturbed(v), max_size=3)}),
                st.lists(perturbed(v), max_size=3), SCALARS))
        spec["random"] = table
    elif section == "fixed":
        spec["fixed"] = {k: draw(perturbed(SWEEP_KEYS[k])) for k in keys}
    if draw(st.integers(0, 9)) == 0:
        spec[draw(NAMES)] = draw(ANY_VALUE)
    return spec


#: sweep key -> its values of the right type, some of which the model or the bounds refuse (units beyond the
#: range, 2 rollers, a duration of 1e9 s): a spec of these keys always parses; its points build or not
VALID_SWEEP_VALUES = {
    "model.n_rollers": st.sampled_from([2, 3, 6, 8, 12]),
    "model.contact_timeconst": st.sampled_from([0.004, 0.01, 0.02, 1e-9]),
    "model.n_units": st.sampled_from([3, 6, 9, 29, 30, 100, 101, 400]),
    "model.kv": st.floats(0.1, 20.0),
    "controller.eps": st.floats(0.0, 0.3),
    "controller.xi": st.floats(0.0, 2.0),
    "scenario.duration": st.sampled_from([0.05, 0.1, 1e9]),
    "scenario.control_dt": st.sampled_from([0.01, 0.02, 0.004, 0.003]),
    "pipeline.start_ramp": st.floats(0.0, 1.0),
    "pipeline.motor_rate_budget": st.one_of(st.floats(0.1, 1.0), st.just("none")),
    "pipeline.limits": st.sampled_from(["avoid", "clip"]),
    "mujoco.max_tilt": st.floats(0.1, 1.0),
}


@st.composite
def valid_sweep_specs(draw) -> dict:
    """A spec of known keys and values of the right type (fig9 and fig10 have the composite law, whose
    options the controller keys are): [grid] lists, [random] choices or ranges, [fixed]."""
    from snake.tools.sweep_io import metrics_for

    backend = draw(st.sampled_from(["kinematic", "mujoco", "both"]))
    spec: dict = {"base": draw(st.sampled_from(["fig9", "fig10"])), "backend": backend,
                  "duration": draw(st.floats(0.02, 0.2))}
    if draw(st.booleans()):
        spec["geometry"] = draw(st.sampled_from(["paper", "clear"]))
    if draw(st.booleans()):
        spec["metrics"] = draw(st.lists(st.sampled_from(metrics_for(backend)), max_size=2, unique=True))
    keys = draw(st.lists(st.sampled_from(list(VALID_SWEEP_VALUES)), min_size=1, max_size=3, unique=True))
    varied, fixed = keys[:2], keys[2:]
    if draw(st.booleans()):
        spec["grid"] = {k: draw(st.lists(VALID_SWEEP_VALUES[k], min_size=1, max_size=3)) for k in varied}
    else:
        table: dict = {"n": draw(st.integers(1, 3)), "seed": draw(st.integers(0, 2**32))}
        for k in varied:
            a, b = draw(VALID_SWEEP_VALUES[k]), draw(VALID_SWEEP_VALUES[k])
            if isinstance(a, str) or isinstance(b, str) or draw(st.booleans()):
                table[k] = {"choices": [a, b]}
            else:
                table[k] = {"low": min(a, b), "high": max(a, b)}
        spec["random"] = table
    if fixed:
        spec["fixed"] = {k: draw(VALID_SWEEP_VALUES[k]) for k in fixed}
    return spec


def sweep_specs() -> st.SearchStrategy:
    """Half specs of valid keys and types (whose points are built), half anything (mostly refused)."""
    return st.one_of(valid_sweep_specs().map(lambda spec: (True, spec)),
                     perturbed_sweep_specs().map(lambda spec: (False, spec)))


def check_spec(drawn: tuple[bool, dict], tmp_path: Path) -> None:
    """A spec as the sweep reads it (the TOML text, then its points and each point's scenario and model, then
    the whole sweep's resource estimate): a SweepError or ValueError of one line, or points that build; a spec
    of valid keys and types always parses."""
    from snake.run.budget import Limits
    from snake.tools.sweep import build_point, check_sweep, load_spec

    valid, spec = drawn
    path = tmp_path / "spec.toml"
    text = toml_text(spec)
    path.write_text(text, encoding="utf-8")
    try:
        parsed = load_spec(path)
    except (SweepError, ValueError) as exc:
        assert "\n" not in str(exc), repr(exc)
        assert not valid, f"a spec of valid keys and types was refused: {exc}\n{text}"
        event("spec refused")
        return
    event("valid spec parsed" if valid else "perturbed spec parsed")
    points = expand_points(parsed)[:4]
    for point in points:
        event("point builds" if one_line_value_error(lambda p=point: build_point(parsed, p)) else "point refused")
    # the whole sweep's estimate (snake.tools.sweep.check_sweep) at the default limits: a total or one line
    ok = one_line_value_error(lambda: check_sweep(parsed, tmp_path / "out", points=points, limits=Limits()))
    event("sweep within the bounds" if ok else "sweep over a bound")
    assert not (tmp_path / "out").exists()


@settings(max_examples=100, **CI)
@given(spec=sweep_specs())
def test_fuzz_sweep_specs(spec, tmp_path):
    check_spec(spec, tmp_path)


@pytest.mark.slow
@settings(max_examples=2000, **FUZZ)
@given(spec=sweep_specs())
def test_fuzz_sweep_specs_long(spec, tmp_path):
    check_spec(spec, tmp_path)


def test_parse_spec_rejects_in_one_line():
    """The spec fuzzing can fail: parse_spec's own errors are SweepError lines (a known bad spec)."""
    with pytest.raises(SweepError, match="unknown top-level key"):
        parse_spec({"base": "fig9", "bogus": 1})

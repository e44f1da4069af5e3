"""The registry of control laws, built from the laws' own declarations, and user laws from files.

Every module of the ``controllers`` package that defines ``LAW`` (a controllers.law.LawSpec) is a built-in law;
:data:`LAWS` maps their names to those declarations, in their declared order. A user law is named by a
reference instead of a name (:func:`resolve_law`): ``"my_law.py:MyLaw"`` (a file, relative to ``base_dir``,
the scenario file's folder) or ``"package.module:MyLaw"`` (an importable module); its class has the protocol of
controllers.python_law.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import pkgutil
import sys
from pathlib import Path
from typing import Any

from controllers.base import Controller, Geometry, TargetPath
from controllers.head_lift import HEAD_LIFT_KEY, HeadLiftController, head_lift_options
from controllers.law import LawSpec
from controllers.python_law import PythonLawController

__all__ = ["LAWS", "law_modules", "is_law_reference", "resolve_law", "law_spec", "make_controller"]

_PACKAGE_DIR = Path(__file__).resolve().parent


def _discover() -> dict[str, LawSpec]:
    specs = []
    for info in pkgutil.iter_modules([str(_PACKAGE_DIR)]):
        module = importlib.import_module(f"controllers.{info.name}")
        spec = getattr(module, "LAW", None)
        if isinstance(spec, LawSpec):
            specs.append((spec.order, spec.name, spec, module.__name__))
    specs.sort(key=lambda item: (item[0], item[1]))
    names = [s[1] for s in specs]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise RuntimeError(f"two law modules declare the same name: {duplicates}")
    global _MODULES
    _MODULES = {s[1]: s[3] for s in specs}
    return {s[1]: s[2] for s in specs}


_MODULES: dict[str, str] = {}
#: name -> declaration of every built-in law (controllers/<module>.py with a ``LAW``), in declared order
LAWS: dict[str, LawSpec] = _discover()


def law_modules() -> dict[str, str]:
    """name -> the module (dotted) that declares each built-in law."""
    return dict(_MODULES)


def is_law_reference(law: str) -> bool:
    """Whether ``law`` names a user law ("file.py:Class" or "package.module:Class"), not a built-in."""
    return isinstance(law, str) and ":" in law


_USER_SPECS: dict[str, LawSpec] = {}


def resolve_law(reference: str, base_dir: str | Path | None = None) -> tuple[LawSpec, str]:
    """The declaration of the user law ``reference`` and its canonical reference (a file reference made
    absolute). ``"path.py:Class"``: path relative to base_dir (default the working directory);
    ``"package.module:Class"``: imported. ValueError (one line) where the file, module or class is missing or the
    class has no ``compute``. Loading a file runs its code, as any Python script does."""
    where, sep, class_name = reference.rpartition(":")
    if not sep or not where or not class_name.isidentifier():
        raise ValueError(f"law must be a built-in name or 'file.py:Class' / 'package.module:Class', got "
                         f"{reference!r}")
    if where.endswith(".py"):
        path = Path(where).expanduser()
        if not path.is_absolute():
            path = Path(base_dir or ".") / path
        path = path.resolve()
        canonical = f"{path}:{class_name}"
        if canonical in _USER_SPECS:
            return _USER_SPECS[canonical], canonical
        if not path.is_file():
            path = _shipped(path)
        if not path.is_file():
            raise ValueError(f"law file {where!r} not found (looked for {path})")
        module = _load_file(path)
    else:
        canonical = reference
        if canonical in _USER_SPECS:
            return _USER_SPECS[canonical], canonical
        try:
            module = importlib.import_module(where)
        except ImportError as exc:
            raise ValueError(f"law module {where!r} cannot be imported: {exc}") from None
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type):
        raise ValueError(f"law {reference!r}: {where} has no class {class_name!r}")
    if not callable(getattr(cls, "compute", None)):
        raise ValueError(f"law {reference!r}: class {class_name} has no compute(s) method (controllers.python_law)")
    spec = LawSpec(name=reference, paper="a user law", options=cls, python=cls)
    _USER_SPECS[canonical] = spec
    return spec, canonical


def _shipped(path: Path) -> Path:
    """Where a law file that is absent at ``path`` was shipped to, on a Ray worker: a sweep on a cluster sends
    the law file's folder with the job as a package of the folder's name (Ray's runtime_env ``py_modules``);
    ``path`` itself where no such package is importable."""
    try:
        found = importlib.util.find_spec(path.parent.name)
    except (ImportError, ValueError):
        return path
    if found is None or not found.submodule_search_locations:
        return path
    return Path(list(found.submodule_search_locations)[0]) / path.name


def _load_file(path: Path) -> Any:
    """Import the Python file ``path`` as a module of its own (a name unique to the path)."""
    name = f"omnisnake_user_law_{path.stem}_{hashlib.sha256(str(path).encode()).hexdigest()[:10]}"
    if name in sys.modules:
        return sys.modules[name]
    module_spec = importlib.util.spec_from_file_location(name, path)
    if module_spec is None or module_spec.loader is None:
        raise ValueError(f"law file {path} cannot be loaded as Python")
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[name] = module
    try:
        module_spec.loader.exec_module(module)
    except Exception as exc:  # the user's file: any error is theirs, reported in one line
        del sys.modules[name]
        raise ValueError(f"law file {path.name} failed to load: {type(exc).__name__}: {exc}") from None
    return module


def law_spec(law: str, base_dir: str | Path | None = None) -> LawSpec:
    """The declaration of a built-in law (a key of LAWS) or a user law (a reference, :func:`resolve_law`)."""
    if is_law_reference(law):
        return resolve_law(law, base_dir)[0]
    if law not in LAWS:
        raise ValueError(f"unknown control law {law!r}; known: {', '.join(LAWS)} or 'file.py:Class'")
    return LAWS[law]


def make_controller(law: str, *, geometry: Geometry, target: TargetPath | None = None,
                    gain: Any = (1.0, 1.0, 1.0), base_dir: str | Path | None = None,
                    **options: Any) -> Controller | PythonLawController | HeadLiftController:
    """A controller of law ``law`` (a key of LAWS or a user-law reference) with its keyword ``options`` on a
    snake of ``geometry`` following ``target`` with gain diag K ``gain`` [1/s]. ValueError naming the option
    for an unknown option or a bad value. The option ``head_lift`` (a controllers.head_lift.HeadLift or a table
    of its fields), which every law takes, wraps the law's controller in the head lift."""
    if HEAD_LIFT_KEY in options:
        head = head_lift_options(options.pop(HEAD_LIFT_KEY))
        inner = make_controller(law, geometry=geometry, target=target, gain=gain, base_dir=base_dir, **options)
        return HeadLiftController(inner, head)
    spec = law_spec(law, base_dir)
    if spec.compiled:
        return Controller(spec, spec.make_options(**options), geometry, target, gain)
    try:
        instance = spec.python(**options)
    except (TypeError, ValueError) as exc:
        if spec.name in LAWS:  # a built-in Python law: its own message names the option
            if isinstance(exc, ValueError):
                raise
            raise ValueError(f"bad options for control law {spec.name!r}: {exc}") from None
        raise ValueError(f"law {law}: {spec.python.__name__}(**options) failed: {type(exc).__name__}: "
                         f"{exc}") from None
    source = law if is_law_reference(law) else repr(spec.name)
    return PythonLawController(spec, instance, geometry, target, gain, source=source)

"""Every third-party package the code imports is declared in pyproject.toml; each lock of ``requirements/`` pins
exactly what its purpose needs (its header names the extras it was resolved with: ``.ci/lock`` writes them), at
the versions the full lock pins; and the README's two commands install from the lock of their purpose."""

from __future__ import annotations

import ast
import importlib.metadata
import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUR_PACKAGES = {"snake", "controllers", "tests", "conftest"}
LOCKS = ROOT / "requirements"
FULL_LOCK = LOCKS / "test.lock"
#: the installer's own lock (uv, from requirements/tools.in): pip installs it first, then uv installs a purpose's lock
TOOLS_LOCK = LOCKS / "tools.lock"
#: the README command -> the lock it installs (the main job needs the runtime only)
README_LOCKS = {"snake run": "requirements/run.lock", "pytest": "requirements/test.lock"}


def _requirement_name(requirement: str) -> str:
    """'numpy>=2.0' -> 'numpy' (PEP 503 normalised)."""
    name = re.match(r"[A-Za-z0-9._-]+", requirement.strip()).group(0)
    return re.sub(r"[-_.]+", "-", name).lower()


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _declared(extras: set[str] | None = None) -> set[str]:
    """The runtime dependencies and those of ``extras`` (None: every extra)."""
    project = _project()
    names = {_requirement_name(r) for r in project["dependencies"]}
    for extra, reqs in project.get("optional-dependencies", {}).items():
        if extras is None or extra in extras:
            names |= {_requirement_name(r) for r in reqs}
    return names


def _purpose_locks() -> list[Path]:
    """The locks resolved from pyproject.toml (every lock but the installer's)."""
    return sorted(p for p in LOCKS.glob("*.lock") if p != TOOLS_LOCK)


def _pins(lock: Path) -> dict[str, set[str]]:
    """name -> the versions ``lock`` pins (a universal lock may pin two, each under its environment marker)."""
    pins: dict[str, set[str]] = {}
    for name, version in re.findall(r"^([A-Za-z0-9._-]+)==([^ ;\\\n]+)", lock.read_text(), flags=re.M):
        pins.setdefault(_requirement_name(name), set()).add(version)
    return pins


def _lock_extras(lock: Path) -> set[str] | None:
    """The extras named in the uv command of ``lock``'s header (None for --all-extras)."""
    header = next(line for line in lock.read_text().splitlines() if "uv pip compile" in line)
    if "--all-extras" in header:
        return None
    return set(re.findall(r"--extra (\S+)", header))


def _imported_top_level_modules() -> dict[str, Path]:
    """Top-level module name -> first file that imports it, over the package and its tests."""
    found: dict[str, Path] = {}
    for folder in ("snake", "controllers", "tests"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    found.setdefault(name.split(".")[0], path)
    return found


def test_every_imported_third_party_package_is_declared() -> None:
    distributions = importlib.metadata.packages_distributions()
    declared = _declared()
    missing = []
    for module, path in sorted(_imported_top_level_modules().items()):
        if module in sys.stdlib_module_names or module in OUR_PACKAGES:
            continue
        dists = {_requirement_name(d) for d in distributions.get(module, [module])}
        if not dists & declared:
            missing.append(f"{module} (imported in {path.relative_to(ROOT)}; distribution {sorted(dists)})")
    assert not missing, "imported but not declared in pyproject.toml: " + "; ".join(missing)


def test_each_lock_pins_what_its_extras_declare_and_no_other_extra() -> None:
    """A lock pins every dependency of its extras, and no package that only an extra it lacks declares
    (the runtime lock holds no pytest and no Ray)."""
    locks = _purpose_locks()
    assert {p.name for p in locks} >= {"run.lock", "test.lock", "sweep.lock"}, locks
    all_extras = set(_project()["optional-dependencies"])
    for lock in locks:
        extras = _lock_extras(lock)
        pinned = set(_pins(lock))
        wanted = _declared(extras)
        assert wanted <= pinned, f"{lock.name}: declared but not pinned: {sorted(wanted - pinned)}"
        left_out = _declared(all_extras - (extras if extras is not None else all_extras)) - _declared(extras)
        assert not left_out & pinned, f"{lock.name} pins packages of extras it lacks: {sorted(left_out & pinned)}"


def test_every_lock_pins_the_full_locks_versions() -> None:
    """A package pinned by two locks has the same versions in both (the main job runs what the tests test)."""
    full = _pins(FULL_LOCK)
    for lock in _purpose_locks():
        for name, versions in _pins(lock).items():
            assert name in full and versions == full[name], f"{lock.name}: {name} {versions} vs test.lock {full.get(name)}"


def test_readme_commands_install_their_lock_and_ci_runs_the_test_command_verbatim() -> None:
    """The README's test command is the last line of .ci/run, unchanged; each README command installs the pinned
    installer (tools.lock, with pip) and then its lock (with that uv, into the new venv)."""
    readme = (ROOT / "README.md").read_text()
    commands = re.findall(r"```bash\n(.+?)\n```", readme)
    for marker, lock in README_LOCKS.items():
        matching = [c for c in commands if marker in c]
        assert len(matching) == 1, (marker, matching)
        assert f"-r {lock} " in matching[0], (lock, matching[0])
        tools = "python -m pip install -q -r requirements/tools.lock && "
        assert tools in matching[0], matching[0]
        assert matching[0].index(tools) < matching[0].index(f"-r {lock} "), matching[0]
        assert f".venv/bin/uv pip install -q --python .venv/bin/python --compile-bytecode -r {lock} " in matching[0]
        assert (ROOT / lock).exists(), lock
    ci_lines = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert ci_lines[-1] == next(c for c in commands if "pytest" in c)


def test_the_installer_lock_pins_uv_alone_at_the_version_of_tools_in() -> None:
    """tools.lock pins exactly uv, with hashes, at the one version requirements/tools.in names (which .ci/lock
    also resolves the other locks with)."""
    wanted = re.search(r"^uv==(\S+)$", (LOCKS / "tools.in").read_text(), flags=re.M).group(1)
    assert _pins(TOOLS_LOCK) == {"uv": {wanted}}
    assert "--hash=sha256:" in TOOLS_LOCK.read_text()

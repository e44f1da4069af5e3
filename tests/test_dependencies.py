"""Every third-party package the code imports is declared in pyproject.toml, and every declared one is pinned in
requirements.lock (the file both README commands and CI install from)."""

from __future__ import annotations

import ast
import importlib.metadata
import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUR_PACKAGES = {"snake", "controllers", "tests", "conftest"}


def _requirement_name(requirement: str) -> str:
    """'numpy>=2.0' -> 'numpy' (PEP 503 normalised)."""
    name = re.match(r"[A-Za-z0-9._-]+", requirement.strip()).group(0)
    return re.sub(r"[-_.]+", "-", name).lower()


def _declared() -> set[str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {_requirement_name(r) for r in project["dependencies"]}
    for extra in project.get("optional-dependencies", {}).values():
        names |= {_requirement_name(r) for r in extra}
    return names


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


def test_every_declared_package_is_pinned_in_the_lock() -> None:
    lock = (ROOT / "requirements.lock").read_text()
    pinned = {_requirement_name(m) for m in re.findall(r"^([A-Za-z0-9._-]+)==", lock, flags=re.M)}
    assert _declared() <= pinned, f"declared but not pinned in requirements.lock: {sorted(_declared() - pinned)}"


def test_ci_runs_the_readme_test_command_verbatim() -> None:
    """The README's test command is the last line of .ci/run, unchanged, and it installs from the lock."""
    readme = (ROOT / "README.md").read_text()
    commands = re.findall(r"```bash\n(.+?)\n```", readme)
    test_commands = [c for c in commands if "pytest" in c]
    assert len(test_commands) == 1, test_commands
    ci_lines = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert ci_lines[-1] == test_commands[0]
    assert all("-r requirements.lock" in c for c in commands if "pip install" in c), commands

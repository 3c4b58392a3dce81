"""The package's layers import only downward, and the old flat module names still import.

Read with :mod:`ast`, so every import counts: at module level, inside functions and under
`if TYPE_CHECKING:`. The layers and what each may import are written down in
docs/development.md ("Layout") and in each subpackage's docstring.
"""

from __future__ import annotations

import ast
import importlib
import runpy
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path
from typing import Optional

import pytest

import mlagents_modelreg

PACKAGE = "mlagents_modelreg"
PACKAGE_DIR = Path(mlagents_modelreg.__file__).parent

#: What each layer may import besides itself. `base` is mlagents_modelreg.paths, which all may use.
ALLOWED: dict[str, frozenset[str]] = {
    "package": frozenset(),
    "base": frozenset(),
    "method": frozenset({"base"}),
    "trainers": frozenset({"base", "method"}),
    "host": frozenset({"base"}),
    "launchers": frozenset({"base", "host", "envs"}),
    "envs": frozenset({"base", "host", "launchers"}),
    "runtime": frozenset({"base", "method", "trainers", "host"}),
    "research": frozenset({"base", "method", "trainers", "host", "launchers", "envs", "runtime"}),
    # Loaded by mlagents-learn in every run: the trainers and the patches, no research tool.
    "plugin": frozenset({"base", "method", "trainers", "runtime"}),
    "cli": frozenset(
        {"base", "method", "trainers", "host", "launchers", "envs", "runtime", "research"}
    ),
}
#: The modules that stay at the package root, and their layer.
ROOT_MODULES = {"__init__": "package", "paths": "base", "plugin": "plugin", "cli": "cli"}


def layer_of(module: str) -> Optional[str]:
    """The layer of a module of this package, or None for a module outside it.

    Args:
        module: A full module name, e.g. ``mlagents_modelreg.trainers.sac.optimizer``.

    Returns:
        Its layer, a key of ALLOWED; ``unknown`` for a root module that has none.
    """
    parts = module.split(".")
    if parts[0] != PACKAGE:
        return None
    if len(parts) == 1:
        return "package"
    if parts[1] in ALLOWED and parts[1] not in ROOT_MODULES.values():
        return parts[1]
    return ROOT_MODULES.get(parts[1], "unknown")


def _module_name(path: Path, package_dir: Path) -> str:
    parts = list(path.relative_to(package_dir.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imported_modules(tree: ast.AST, module: str, is_package: bool) -> list[tuple[int, str]]:
    """(line, module name) of every import of this package in a module's tree."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_package else module.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                name = ".".join([*base, node.module] if node.module else base)
            else:
                name = node.module or ""
            # `from mlagents_modelreg import runs` imports mlagents_modelreg.runs.
            if name == PACKAGE:
                found += [(node.lineno, f"{name}.{alias.name}") for alias in node.names]
            else:
                found.append((node.lineno, name))
    return [(line, name) for line, name in found if layer_of(name) is not None]


def layer_violations(package_dir: Path) -> list[str]:
    """Every import in the package that runs upward or sideways, one line each.

    Args:
        package_dir: The folder of the package `mlagents_modelreg` (a copy, in the tests).

    Returns:
        ``path:line: module (layer) imports module (layer)`` per wrong import, and one line per
        root module that belongs to no layer.
    """
    violations = []
    for path in sorted(package_dir.rglob("*.py")):
        module = _module_name(path, package_dir)
        layer = layer_of(module)
        where = path.relative_to(package_dir.parent)
        if layer == "unknown":
            violations.append(f"{where}: {module} is at the package root but in no layer")
            continue
        assert layer is not None
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for line, imported in _imported_modules(tree, module, path.name == "__init__.py"):
            imported_layer = layer_of(imported)
            assert imported_layer is not None
            if imported_layer in (layer, "package") or imported_layer in ALLOWED[layer]:
                continue
            violations.append(
                f"{where}:{line}: {module} ({layer}) imports {imported} ({imported_layer})"
            )
    return violations


def test_every_import_in_the_package_runs_downward() -> None:
    assert layer_violations(PACKAGE_DIR) == []


def _fake_package(root: Path, modules: dict[str, str]) -> Path:
    package_dir = root / PACKAGE
    for relative, source in modules.items():
        path = package_dir / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        for folder in [path.parent, *path.parent.parents]:
            if folder == root:
                break
            (folder / "__init__.py").touch()
        path.write_text(textwrap.dedent(source), encoding="utf-8")
    return package_dir


@pytest.mark.parametrize(
    ("relative", "source", "expected"),
    [
        (
            "method/regularizer.py",
            "from mlagents_modelreg.trainers.settings import ModelRegFields\n",
            "mlagents_modelreg.method.regularizer (method) imports "
            "mlagents_modelreg.trainers.settings (trainers)",
        ),
        (
            "trainers/settings.py",
            "def f():\n    from mlagents_modelreg.runtime import children\n",
            "trainers/settings.py:2: mlagents_modelreg.trainers.settings (trainers) imports "
            "mlagents_modelreg.runtime (runtime)",
        ),
        (
            "runtime/signals.py",
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
            "    import mlagents_modelreg.research.runs\n",
            "(runtime) imports mlagents_modelreg.research.runs (research)",
        ),
        (
            "trainers/sac/optimizer.py",
            "from ...research import report\n",
            "(trainers) imports mlagents_modelreg.research (research)",
        ),
        (
            "plugin.py",
            "from mlagents_modelreg.research.experiment import Grid\n",
            "mlagents_modelreg.plugin (plugin) imports mlagents_modelreg.research.experiment",
        ),
        (
            "host/serve.py",
            "from mlagents_modelreg import runtime\n",
            "(host) imports mlagents_modelreg.runtime (runtime)",
        ),
        ("helpers.py", "", "mlagents_modelreg.helpers is at the package root but in no layer"),
    ],
)
def test_a_wrong_import_is_found(tmp_path: Path, relative: str, source: str, expected: str) -> None:
    package_dir = _fake_package(
        tmp_path,
        {relative: source, "method/modes.py": "from mlagents_modelreg.paths import REPO_ROOT\n"},
    )
    violations = layer_violations(package_dir)
    assert len(violations) == 1, violations
    assert expected in violations[0]


def test_downward_and_same_layer_imports_pass(tmp_path: Path) -> None:
    package_dir = _fake_package(
        tmp_path,
        {
            "research/report.py": "from mlagents_modelreg.runtime import children\n"
            "from mlagents_modelreg.trainers.episode_log import EpisodeLog\n"
            "from . import curves\n",
            "trainers/sac/trainer.py": "from ..settings import SACModelRegSettings\n"
            "from mlagents_modelreg.method.networks import ModelRegActor\n",
            "cli.py": "from mlagents_modelreg.research import report\n",
        },
    )
    assert layer_violations(package_dir) == []


def test_only_the_entry_points_and_paths_stay_at_the_root() -> None:
    root_modules = {path.stem for path in PACKAGE_DIR.glob("*.py")}
    assert root_modules == set(ROOT_MODULES)
    folders = {path.parent.name for path in PACKAGE_DIR.glob("*/__init__.py")}
    assert folders == {"method", "trainers", "runtime", "research", "host", "launchers", "envs"}


@pytest.mark.parametrize("old", sorted(mlagents_modelreg.MOVED_MODULES))
def test_an_old_module_name_gives_the_moved_module_and_names_its_place(old: str) -> None:
    new = mlagents_modelreg.MOVED_MODULES[old]
    module = importlib.import_module(new)
    sys.modules.pop(f"{PACKAGE}.{old}", None)
    with pytest.warns(DeprecationWarning, match=f"{PACKAGE}.{old} moved to {new}"):
        aliased = importlib.import_module(f"{PACKAGE}.{old}")
    assert aliased is module
    assert module.__name__ == new
    assert module.__spec__ is not None and module.__spec__.name == new


def test_old_from_imports_and_submodules_give_the_same_objects() -> None:
    for name in (f"{PACKAGE}.sac", f"{PACKAGE}.sac.optimizer", f"{PACKAGE}.settings"):
        sys.modules.pop(name, None)
    from mlagents_modelreg.trainers.sac.optimizer import SACModelRegOptimizer
    from mlagents_modelreg.trainers.settings import ModelRegFields

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import mlagents_modelreg.sac.optimizer as old_optimizer
        from mlagents_modelreg.settings import ModelRegFields as OldFields

    assert old_optimizer.SACModelRegOptimizer is SACModelRegOptimizer
    assert OldFields is ModelRegFields
    assert mlagents_modelreg.moved_to(f"{PACKAGE}.sac.optimizer") == (
        f"{PACKAGE}.trainers.sac.optimizer"
    )
    assert mlagents_modelreg.moved_to(f"{PACKAGE}.host.serve") is None
    assert mlagents_modelreg.moved_to("settings") is None


def test_an_old_name_runs_with_python_dash_m() -> None:
    sys.modules.pop(f"{PACKAGE}.scenarios", None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        namespace = runpy.run_module(f"{PACKAGE}.scenarios", run_name="__main__")
    assert "SCENARIOS" in namespace


@pytest.mark.parametrize("name", [f"{PACKAGE}.research.demo", f"{PACKAGE}.demo"])
def test_the_demo_module_runs_under_its_new_and_its_old_name(name: str) -> None:
    completed = subprocess.run(
        [sys.executable, "-m", name, "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert completed.returncode == 0, completed.stderr
    assert "--source-steps" in completed.stdout


def test_a_script_that_imports_an_old_name_is_told_the_new_one() -> None:
    completed = subprocess.run(
        [sys.executable, "-c", "import mlagents_modelreg.settings"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert completed.returncode == 0, completed.stderr
    assert (
        "<string>:1: DeprecationWarning: mlagents_modelreg.settings moved to "
        "mlagents_modelreg.trainers.settings; import it from there"
    ) in completed.stderr

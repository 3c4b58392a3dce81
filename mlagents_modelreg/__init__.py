"""Transfer RL across observation spaces via model-based regularization, for ML-Agents.

The package is layered; a module imports only from its own layer or from the layers below it
(tests/test_layout.py checks it):

- :mod:`mlagents_modelreg.method`: the paper's math and what each mode does;
- :mod:`mlagents_modelreg.trainers`: the trainer types mlagents-learn runs, their settings and
  what they read and write;
- :mod:`mlagents_modelreg.host`, :mod:`mlagents_modelreg.launchers`,
  :mod:`mlagents_modelreg.envs`: the environment side of the connection;
- :mod:`mlagents_modelreg.runtime`: what the plugin changes in mlagents-learn for every trainer
  in the process;
- :mod:`mlagents_modelreg.research`: the tools behind `mlagents-modelreg` (grids, reports,
  inspection, evaluation, the demo).

At the root: the two entry points pyproject.toml names, :mod:`mlagents_modelreg.plugin`
(`mlagents.trainer_type`) and :mod:`mlagents_modelreg.cli` (`mlagents-modelreg`), and
:mod:`mlagents_modelreg.paths` (where the repository's files are), which every layer may use.

The modules used to sit side by side at the root. Their old names still import, as the same
module objects, with a DeprecationWarning naming the new place: ``import
mlagents_modelreg.settings`` gives :mod:`mlagents_modelreg.trainers.settings`, and ``python -m
mlagents_modelreg.demo`` runs :mod:`mlagents_modelreg.research.demo`.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from collections.abc import Sequence
from types import CodeType, ModuleType
from typing import Optional

__version__ = "0.1.0"

_LAYERS = {
    "method": "kickstart modes networks regularizer",
    "trainers": (
        "atomic_write checkpoint counts dqn dynamics episode_log export multistep replay "
        "replay_storage resume sac settings system_memory time_aligned torch_threads "
        "trainer_mixin"
    ),
    "host": "fast_transport",
    "runtime": (
        "allocator children env_manager error_report folder_lock grpc_bind message_parsing "
        "results_writes run_guard signals torch_device"
    ),
    "research": (
        "alignment_rollouts curves demo evaluate experiment grid_status inspect_source "
        "jump_start kept_runs ray_runs report rollouts run_folder runs scenarios seed_stats"
    ),
}
#: The modules (and the packages sac, dqn) that sat at the package root, and where each went.
MOVED_MODULES: dict[str, str] = {
    old: f"{__name__}.{layer}.{old}" for layer, olds in _LAYERS.items() for old in olds.split()
}


def moved_to(name: str) -> Optional[str]:
    """Where a module of the old flat layout is now.

    Args:
        name: A full module name, e.g. ``mlagents_modelreg.sac.optimizer``.

    Returns:
        Its name in the layered package (``mlagents_modelreg.trainers.sac.optimizer``), or None
        where `name` did not move.
    """
    root, _, rest = name.partition(".")
    if root != __name__:
        return None
    first, _, below = rest.partition(".")
    new = MOVED_MODULES.get(first)
    if new is None:
        return None
    return f"{new}.{below}" if below else new


class _MovedModuleLoader(importlib.abc.Loader):
    """Gives an old module name the module object of its new place (no second copy)."""

    def __init__(self, new_name: str) -> None:
        self.new_name = new_name
        self._own_spec: Optional[importlib.machinery.ModuleSpec] = None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        module = importlib.import_module(self.new_name)
        self._own_spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        # The import system gave the module the old name's spec; it keeps its own.
        module.__spec__ = self._own_spec

    def get_code(self, fullname: str) -> Optional[CodeType]:
        """The new module's code, for ``python -m OLD_NAME`` (runpy asks for it)."""
        spec = importlib.util.find_spec(self.new_name)
        loader = spec.loader if spec is not None else None
        if not isinstance(loader, importlib.abc.InspectLoader):
            return None
        return loader.get_code(self.new_name)


class _MovedModuleFinder(importlib.abc.MetaPathFinder):
    """Finds the old flat module names, first on sys.meta_path, and warns where each went."""

    def find_spec(
        self,
        fullname: str,
        path: Optional[Sequence[str]] = None,
        target: Optional[ModuleType] = None,
    ) -> Optional[importlib.machinery.ModuleSpec]:
        new_name = moved_to(fullname)
        if new_name is None:
            return None
        warnings.warn(
            f"{fullname} moved to {new_name}; import it from there",
            DeprecationWarning,
            stacklevel=2,  # the importing line (warnings skips importlib's own frames)
        )
        new_spec = importlib.util.find_spec(new_name)
        # The origin is the new module's file: `python -m OLD_NAME` runs it as sys.argv[0].
        origin = new_spec.origin if new_spec is not None else None
        return importlib.machinery.ModuleSpec(fullname, _MovedModuleLoader(new_name), origin=origin)


if not any(isinstance(finder, _MovedModuleFinder) for finder in sys.meta_path):
    sys.meta_path.insert(0, _MovedModuleFinder())

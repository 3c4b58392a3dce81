"""rollouts: finding a launcher's behaviour, with errors that name it."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from mlagents_modelreg.research.rollouts import behavior_named, launcher_behavior


class _LauncherError(Exception):
    pass


def _env(*names: str) -> SimpleNamespace:
    return SimpleNamespace(behavior_specs={name: object() for name in names})


def test_a_behaviour_is_found_by_its_name_without_the_team_id() -> None:
    env = _env("3DBall?team=0", "3DBallHard?team=0")
    assert behavior_named(env, "3DBallHard") == "3DBallHard?team=0"
    assert behavior_named(_env("Only?team=0"), None) == "Only?team=0"


def test_a_missing_or_unstated_behaviour_is_said_with_the_launcher(tmp_path: Path) -> None:
    launcher = tmp_path / "envs" / "3DBall"
    env = _env("3DBall?team=0", "3DBallHard?team=0")
    with pytest.raises(_LauncherError, match=r"envs.3DBall: behaviour 'Walker': expected one of"):
        launcher_behavior(env, "Walker", launcher, _LauncherError)
    with pytest.raises(_LauncherError, match=r"expected an environment with one behaviour, got"):
        launcher_behavior(env, None, launcher, _LauncherError)
    assert launcher_behavior(env, "3DBall", launcher, _LauncherError) == "3DBall?team=0"

"""The old factory path of launchers written by an older version: it still serves their spec."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import pytest

from mlagents_modelreg.envs import gym_factory
from mlagents_modelreg.launchers.spec import SPEC_ENV_VAR
from mlagents_modelreg.launchers.via_host import started_via_host

REPO = Path(__file__).resolve().parents[2]
TESTS = Path(__file__).resolve().parents[1]
OLD_FACTORY = "mlagents_modelreg.envs.gym_factory:make_from_spec"


def _old_spec(tmp_path: Path) -> Path:
    path = tmp_path / "Tiny.env.yaml"
    path.write_text("id: fixtures.tiny_envs:Tiny-v0\ncopies: 2\n")
    return path


def test_the_old_path_builds_the_env_and_warns_once_to_rewrite_the_launcher(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(SPEC_ENV_VAR, str(_old_spec(tmp_path)))
    monkeypatch.setattr(gym_factory, "_warned", False)
    with pytest.warns(FutureWarning) as record:
        env = gym_factory.make_from_spec("Tiny", num_areas=3, seed=0)
    assert env.num_envs == 6
    env.close()
    assert [str(w.message) for w in record] == [
        "behaviour 'Tiny': the launcher runs the factory "
        "mlagents_modelreg.envs.gym_factory:make_from_spec, which moved to "
        "mlagents_modelreg.launchers.factory:make_from_spec; rewrite the launcher with "
        "`python -m mlagents_modelreg.launchers.make_launcher --rewrite Tiny --dir FOLDER`"
    ]
    with warnings.catch_warnings(record=True) as again:
        warnings.simplefilter("always")
        gym_factory.make_from_spec("Tiny", num_areas=1, seed=0).close()
    assert not [w for w in again if issubclass(w.category, FutureWarning)]


def test_the_shim_keeps_only_the_old_entry_point() -> None:
    assert gym_factory.__all__ == ["make_from_spec"]
    for gone in ("EnvSpec", "load_spec", "make_vector_env", "served_behaviors", "make_env"):
        assert not hasattr(gym_factory, gone)


def test_a_launcher_of_the_old_version_still_serves_its_spec(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The launcher text an older make_launcher wrote, factory path included."""
    spec = _old_spec(tmp_path)
    launcher = tmp_path / "Tiny"
    launcher.write_text(
        "#!/bin/sh\n"
        f'PYTHONPATH="{REPO}:{TESTS}"\n'
        f'MLAGENTS_MODELREG_ENV_SPEC="{spec}"\n'
        "export PYTHONPATH MLAGENTS_MODELREG_ENV_SPEC\n"
        f'exec "{sys.executable}" -m mlagents_modelreg.host Tiny --factory {OLD_FACTORY} "$@"\n'
    )
    launcher.chmod(0o755)
    with started_via_host(launcher, str(tmp_path), timeout_wait=10) as env:
        env.reset()
        decisions, _ = env.get_steps("Tiny?team=0")
    assert len(decisions) == 2
    assert "rewrite the launcher with" in (tmp_path / "Player-0.log").read_text()

"""Launchers in envs/, the launcher writer and the describe command, through the host.

The host is driven by ML-Agents' UnityEnvironment, as mlagents-learn drives it. Tiny
environments come from tests/fixtures/tiny_envs.py (``id: "fixtures.tiny_envs:Tiny-v0"``
imports it).
"""

from __future__ import annotations

import os
import re
import stat
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from mlagents_modelreg.launchers import describe, make_launcher
from mlagents_modelreg.launchers.factory import make_vector_env
from mlagents_modelreg.launchers.spec import (
    SPEC_SUFFIX,
    EnvSpec,
    WrapperSpec,
    load_spec,
    spec_path_for,
)
from mlagents_modelreg.launchers.via_host import started_via_host

REPO = Path(__file__).resolve().parents[2]
TESTS = Path(__file__).resolve().parents[1]
ENVS = REPO / "envs"
SPEC_LAUNCHERS = sorted(p.name for p in ENVS.glob(f"*{SPEC_SUFFIX}"))
#: Launchers of environment variants (envs/variants/<variant>/NAME), for experiments.
VARIANT_LAUNCHERS = sorted(
    str(p.relative_to(ENVS)) for p in (ENVS / "variants").rglob(f"*{SPEC_SUFFIX}")
)
EXPECTED = {
    "HalfCheetah": "[(17,)]; actions 6 continuous",
    "Hopper": "[(11,)]; actions 3 continuous",
    "Walker2d": "[(17,)]; actions 6 continuous",
    "HalfCheetahMoreSensor": "[(145,)]; actions 6 continuous",
    "HopperMoreSensor": "[(91,)]; actions 3 continuous",
    "Walker2dMoreSensor": "[(145,)]; actions 6 continuous",
    "CheetahRun": "[(17,)]; actions 6 continuous",
    "CartPole": "[(4,)]; actions discrete branches (2,)",
    "Acrobot": "[(6,)]; actions discrete branches (3,)",
    "3DBall": "[(8,)]; actions 2 continuous; 12 agent(s)",
    "3DBallHard": "[(27,), (18,)]; actions 2 continuous; 12 agent(s)",
}


@pytest.fixture(autouse=True)
def _in_tmp_path_with_this_python(run_in_tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MLAGENTS_MODELREG_PYTHON", sys.executable)
    monkeypatch.setenv("PYTHONPATH", str(TESTS))


def _write(directory: Path, name: str, spec: EnvSpec) -> Path:
    launcher, _ = make_launcher.write_launcher(name, spec, directory)
    return launcher


@pytest.mark.parametrize("spec_file", SPEC_LAUNCHERS + VARIANT_LAUNCHERS)
def test_shipped_launchers_are_written_from_their_spec(spec_file: str) -> None:
    launcher = ENVS / spec_file.removesuffix(SPEC_SUFFIX)
    name = launcher.name
    spec = load_spec(ENVS / spec_file)  # the spec is valid
    assert launcher.stat().st_mode & stat.S_IXUSR
    assert launcher.read_text() == make_launcher.launcher_text(name, launcher.parent)
    spec_text = (ENVS / spec_file).read_text()
    comment = make_launcher.spec_comment(spec_text)
    assert comment, f"{spec_file} has no comment saying what the environment is for"
    assert spec_text == make_launcher.spec_text(name, spec, comment)  # the current template
    for text in (launcher.read_text(), spec_text):
        assert not re.search(r"(?<![\w$.])/(work|home|root|tmp|opt|usr)/", text)


def test_every_launcher_in_envs_serves_a_spec() -> None:
    names = [p.name for p in describe.launchers(ENVS)]
    assert {"3DBall", "3DBallHard", "HalfCheetah", "Pursuit"} <= set(names)
    assert sorted(names) == sorted(f.removesuffix(SPEC_SUFFIX) for f in SPEC_LAUNCHERS)


@pytest.mark.parametrize("name", ["3DBall", "3DBallHard"])
def test_the_ball3d_launchers_are_factory_specs_of_twelve_areas(name: str) -> None:
    spec = load_spec(spec_path_for(ENVS / name))
    assert spec == EnvSpec(
        kind="factory", factory="mlagents_modelreg.envs.ball3d:make_ball3d", areas_per_build=12
    )
    assert f"--factory {make_launcher.FACTORY} " in (ENVS / name).read_text()


def _served_by(behavior: str) -> Path:
    """The launcher of a behaviour: envs/NAME, or envs/PREFIX serving NAME among several."""
    if (ENVS / behavior).exists():
        return ENVS / behavior
    prefix = behavior.rpartition("_")[0]
    spec_file = ENVS / f"{prefix}{SPEC_SUFFIX}"
    assert prefix and spec_file.exists(), f"no launcher envs/{behavior} or envs/{prefix}"
    spec = load_spec(spec_file)
    env = make_vector_env(spec, copies=1, behavior=prefix)
    names = [b.name for b in env.behaviors]
    env.close()
    assert behavior in names, f"envs/{prefix} serves {names}, not {behavior}"
    return ENVS / prefix


def test_every_config_behaviour_has_a_launcher() -> None:
    for config in (REPO / "trainer_configs").glob("*.yaml"):
        for behavior in yaml.safe_load(config.read_text())["behaviors"]:
            assert _served_by(behavior).exists(), config.name


def test_describe_prints_each_behaviour_of_a_multi_behaviour_launcher(
    capsys: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("pygame", reason="pettingzoo.butterfly imports pygame")
    assert describe.main(["--dir", str(ENVS), "KnightsArchersZombies"]) == 0
    lines = capsys.readouterr().out.splitlines()
    shapes = "observations [(135,)]; actions discrete branches (6,); 2 agent(s) per build"
    assert lines[0].split(None, 1) == [
        "KnightsArchersZombies",
        f"behaviour KnightsArchersZombies_archer: {shapes} "
        "(pettingzoo pettingzoo.butterfly.knights_archers_zombies_v11)",
    ]
    assert lines[1].strip() == f"behaviour KnightsArchersZombies_knight: {shapes}"


def test_describe_prints_the_shapes_the_trainer_sees(capsys: pytest.CaptureFixture[str]) -> None:
    assert describe.main(["--dir", str(ENVS), *EXPECTED]) == 0
    lines = dict(line.split(None, 1) for line in capsys.readouterr().out.splitlines())
    for name, shapes in EXPECTED.items():
        assert f"observations {shapes}" in lines[name]
    assert lines["3DBall"].endswith("(factory mlagents_modelreg.envs.ball3d:make_ball3d)")


def test_half_cheetah_launcher_serves_copies_per_num_areas(tmp_path: Path) -> None:
    from mlagents_envs.base_env import ActionTuple

    with started_via_host(
        ENVS / "HalfCheetah", str(tmp_path), num_areas=2, seed=1, timeout_wait=10
    ) as env:
        env.reset()
        spec = env.behavior_specs["HalfCheetah?team=0"]
        env.set_actions("HalfCheetah?team=0", ActionTuple(continuous=np.zeros((2, 6), np.float32)))
        env.step()
        decisions, _ = env.get_steps("HalfCheetah?team=0")
    assert [o.shape for o in spec.observation_specs] == [(17,)]
    assert spec.action_spec.continuous_size == 6 and len(decisions) == 2
    assert not np.array_equal(decisions.obs[0][0], decisions.obs[0][1])  # seeds 1 and 2


def test_truncation_reaches_the_trainer_as_an_interruption(tmp_path: Path) -> None:
    spec = EnvSpec("fixtures.tiny_envs:TinyDiscrete-v0", kwargs={"max_episode_steps": 2}, copies=2)
    launcher = _write(tmp_path, "Tiny", spec)
    with started_via_host(launcher, str(tmp_path), timeout_wait=10) as env:
        env.reset()
        assert env.behavior_specs["Tiny?team=0"].action_spec.discrete_branches == (3,)
        env.step()
        env.step()
        decisions, terminals = env.get_steps("Tiny?team=0")
    assert len(decisions) == 0 and len(terminals) == 2 and terminals.interrupted.all()


def test_a_launcher_serves_its_own_package_and_the_working_directory_s_modules(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The working directory holds a broken copy of the package and the user's own env module:
    # the launcher must import the package it belongs to and still find the module.
    project = tmp_path / "project"
    decoy = project / "mlagents_modelreg"
    decoy.mkdir(parents=True)
    (decoy / "__init__.py").write_text("raise ImportError('the decoy copy was imported')\n")
    (project / "own_env.py").write_text("from fixtures.tiny_envs import tiny_vector as make\n")
    monkeypatch.chdir(project)
    spec = EnvSpec("", kind="factory", factory="own_env:make", areas_per_build=3)
    launcher = _write(tmp_path / "envs", "Own", spec)
    with started_via_host(launcher, str(tmp_path), timeout_wait=10) as env:
        env.reset()
        decisions, _ = env.get_steps("Own?team=0")
    assert len(decisions) == 3


@pytest.mark.parametrize(
    ("env_id", "message"),
    [
        (
            "fixtures.tiny_envs:HalfCheeta-v5",
            "behaviour 'Broken' (gymnasium fixtures.tiny_envs:HalfCheeta-v5): id: expected a "
            "registered gymnasium id, got 'fixtures.tiny_envs:HalfCheeta-v5' (close matches: "
            "HalfCheetah-v5, ",
        ),
        (
            "fixtures.tiny_envs:TinyMissingDependency-v0",
            "needs the Python package 'not_installed_physics_xyz', which is not installed",
        ),
        (
            "fixtures.tiny_envs:TinyDict-v0",
            "behaviour 'Broken': observation space: expected a Box or a Tuple of Boxes, got Dict",
        ),
    ],
)
def test_launch_errors_are_reported_by_the_host(tmp_path: Path, env_id: str, message: str) -> None:
    from mlagents_envs.exception import UnityEnvironmentException

    launcher = _write(tmp_path, "Broken", EnvSpec(env_id))
    with (
        started_via_host(launcher, str(tmp_path), timeout_wait=10) as env,
        pytest.raises(UnityEnvironmentException, match="return code 1"),
    ):
        env.reset()
    assert message in (tmp_path / "Player-0.log").read_text()


def test_make_launcher_checks_then_writes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["Stack", "--gym-id", "fixtures.tiny_envs:Tiny-v0", "--dir", str(tmp_path)]
    args += ["--wrapper", 'broken_sensor:{"drop": [0], "num_stack": 3}', "--copies", "2"]
    assert make_launcher.main(args) == 0
    assert "Stack: observations [(6,)]; actions 2 continuous" in capsys.readouterr().out
    spec = load_spec(tmp_path / f"Stack{SPEC_SUFFIX}")
    assert spec == EnvSpec(
        "fixtures.tiny_envs:Tiny-v0",
        wrappers=(WrapperSpec("broken_sensor", {"drop": [0], "num_stack": 3}),),
        copies=2,
    )
    assert os.access(tmp_path / "Stack", os.X_OK)
    assert make_launcher.main(args) == 2  # exists: needs --force
    assert "exists; pass --force" in capsys.readouterr().err
    assert make_launcher.main([*args, "--force"]) == 0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["Bad", "--gym-id", "NoSuchEnv-v0"],
            "id: expected a registered gymnasium id, got 'NoSuchEnv-v0'",
        ),
        (
            ["Bad", "--gym-id", "CartPole-v1", "--kwargs", "[1]"],
            "--kwargs: expected a JSON object, got [1]",
        ),
        (
            ["Bad", "--gym-id", "CartPole-v1", "--wrapper", "x:{oops"],
            "--wrapper 'x:{oops': expected a JSON object, got invalid JSON (",
        ),
        (
            ["Bad", "--gym-id", "CartPole-v1", "--copies", "0"],
            "command line: copies: expected an integer >= 1, got 0",
        ),
        (
            ["Bad?x", "--gym-id", "CartPole-v1"],
            "launcher name: expected letters, digits, '_' and '-', got 'Bad?x'",
        ),
    ],
)
def test_make_launcher_refuses_before_writing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    assert make_launcher.main([*args, "--dir", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("option", ["--behaviors", "--behaviours"])
def test_make_launcher_writes_the_behaviors_key(tmp_path: Path, option: str) -> None:
    mapping = '{"Pack": ["hunter_0", "hunter_1"], "Prey": ["prey_0"]}'
    args = ["Hunt", "--pettingzoo", "fixtures.parallel_envs", option, mapping, "--no-check"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert make_launcher.main([*args, "--dir", str(tmp_path)]) == 0
    deprecated = [w for w in caught if issubclass(w.category, FutureWarning)]
    assert len(deprecated) == (option == "--behaviours")
    written = yaml.safe_load((tmp_path / f"Hunt{SPEC_SUFFIX}").read_text())
    assert written["behaviors"] == {"Pack": ["hunter_0", "hunter_1"], "Prey": ["prey_0"]}
    assert "behaviours" not in written


def test_make_launcher_writes_a_factory_spec(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["3DBall", "--factory", "mlagents_modelreg.envs.ball3d:make_ball3d"]
    args += ["--areas-per-build", "12", "--comment", "Balls.", "--dir", str(tmp_path)]
    assert make_launcher.main(args) == 0
    assert "3DBall: observations [(8,)]; actions 2 continuous; 12 agent(s) per build" in (
        capsys.readouterr().out
    )
    shipped = load_spec(ENVS / f"3DBall{SPEC_SUFFIX}")
    written = (tmp_path / f"3DBall{SPEC_SUFFIX}").read_text()
    assert written == make_launcher.spec_text("3DBall", shipped, "Balls.")
    assert load_spec(tmp_path / f"3DBall{SPEC_SUFFIX}") == shipped


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["Ball", "--factory", "mlagents_modelreg.envs.ball3d:make_ball3d", "--copies", "2"],
            "command line: copies: expected only with kind gymnasium or pettingzoo, got kind "
            "'factory'",
        ),
        (
            ["Ball", "--gym-id", "CartPole-v1", "--areas-per-build", "2"],
            "command line: areas_per_build: expected only with kind factory, got kind 'gymnasium'",
        ),
        (
            ["Ball", "--factory", "mlagents_modelreg.envs.ball3d:make_ball3d"],
            "factory 'mlagents_modelreg.envs.ball3d:make_ball3d' raised ValueError: unknown "
            "behavior 'Ball'",
        ),
    ],
)
def test_make_launcher_refuses_options_of_another_kind(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    assert make_launcher.main([*args, "--dir", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


_OLD_HEADER = """\
# A tiny env, for the tests.
#
# It has two lines of comment.
#
# Env spec of the launcher {name} beside this file (behaviour name '{name}').
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies; an older template's
# header, which names modules that have moved since.
kind: gymnasium
id: fixtures.tiny_envs:Tiny-v0
copies: 2
"""


def test_rewrite_writes_every_launcher_again_keeping_each_spec_s_comment(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in ("One", "Two"):
        (tmp_path / f"{name}{SPEC_SUFFIX}").write_text(_OLD_HEADER.format(name=name))
        (tmp_path / name).write_text("#!/bin/sh\nexec an old launcher\n")
        (tmp_path / name).chmod(0o755)
    (tmp_path / "Handmade").write_text("#!/bin/sh\n")
    (tmp_path / "Handmade").chmod(0o755)
    assert make_launcher.main(["--rewrite", "--dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "One: observations [(3,)]; actions 2 continuous; 2 agent(s) per build" in out
    assert f"left alone: {tmp_path / 'Handmade'} (no Handmade{SPEC_SUFFIX} beside it)" in out
    for name in ("One", "Two"):
        text = (tmp_path / f"{name}{SPEC_SUFFIX}").read_text()
        spec = EnvSpec("fixtures.tiny_envs:Tiny-v0", copies=2)
        comment = "A tiny env, for the tests.\n\nIt has two lines of comment."
        assert text == make_launcher.spec_text(name, spec, comment)
        assert make_launcher.spec_comment(text) == comment
        assert (tmp_path / name).read_text() == make_launcher.launcher_text(name, tmp_path)
    assert (tmp_path / "Handmade").read_text() == "#!/bin/sh\n"
    assert (
        make_launcher.main(["One", "--rewrite", "--comment", "New.", "--dir", str(tmp_path)]) == 0
    )
    assert make_launcher.spec_comment((tmp_path / f"One{SPEC_SUFFIX}").read_text()) == "New."
    assert make_launcher.main(["--rewrite", "--comment", "x", "--dir", str(tmp_path)]) == 2


def test_wrapper_option_takes_an_import_path_and_json() -> None:
    parsed = make_launcher.parse_wrapper('gymnasium.wrappers:TimeLimit:{"max_episode_steps": 5}')
    assert parsed == WrapperSpec("gymnasium.wrappers:TimeLimit", {"max_episode_steps": 5})
    assert make_launcher.parse_wrapper("more_sensor") == WrapperSpec("more_sensor")


@pytest.mark.e2e
def test_sac_modelreg_trains_on_half_cheetah_through_mlagents_learn(tmp_path: Path) -> None:
    from mlagents_learn_helpers import mlagents_learn, tiny_config

    config = tiny_config(
        "HalfCheetah.yaml",
        tmp_path / "cheetah.yaml",
        max_steps=600,
        buffer_init_steps=100,
        latent_size=8,
    )
    completed = mlagents_learn(config, ENVS / "HalfCheetah", "cheetah", tmp_path, timeout=240)
    output = completed.stdout + completed.stderr
    assert completed.returncode == 0, output[-3000:]
    assert (tmp_path / "cheetah" / "HalfCheetah.onnx").exists()


def test_a_deprecated_spec_key_is_reported_in_the_hosts_log(tmp_path: Path) -> None:
    """Under mlagents-learn the host's stderr goes nowhere: its warnings go to its log."""
    mapping = '{"Pack": ["hunter_0", "hunter_1"], "Prey": ["prey_0"]}'
    args = ["Hunt", "--pettingzoo", "fixtures.parallel_envs", "--behaviors", mapping]
    assert make_launcher.main([*args, "--no-check", "--dir", str(tmp_path)]) == 0
    spec_path = tmp_path / f"Hunt{SPEC_SUFFIX}"
    spec_path.write_text(spec_path.read_text().replace("behaviors:", "behaviours:"))
    with started_via_host(tmp_path / "Hunt", str(tmp_path), timeout_wait=10) as env:
        env.reset()
        assert sorted(env.behavior_specs) == ["Pack?team=0", "Prey?team=0"]
    log = (tmp_path / "Player-0.log").read_text()
    assert "the key 'behaviours:' is deprecated; rename it to 'behaviors:'" in log

"""Building the env a spec describes: copies, seeds, flags, factories and launch errors.

The tiny gymnasium envs come from tests/fixtures/tiny_envs.py (importing it registers them).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from fixtures import tiny_envs

from mlagents_modelreg.envs.ball3d import make_ball3d
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.mapping import serve_as_behaviors
from mlagents_modelreg.launchers.factory import (
    make_for_launcher,
    make_from_spec,
    make_vector_env,
)
from mlagents_modelreg.launchers.spec import SPEC_ENV_VAR, EnvSpec

SEED = 13
REPO = Path(__file__).resolve().parents[2]
BALL = "mlagents_modelreg.envs.ball3d:make_ball3d"


pytestmark = pytest.mark.usefixtures("run_in_tmp_path")


def _spec(env_id: str, **fields: Any) -> EnvSpec:
    return EnvSpec.from_dict({"id": env_id, **fields})


def _factory_spec(factory: str, **fields: Any) -> EnvSpec:
    return EnvSpec.from_dict({"kind": "factory", "factory": factory, **fields})


@pytest.mark.parametrize(
    ("env_id", "continuous", "branches"),
    [("Tiny-v0", 2, ()), ("TinyDiscrete-v0", 0, (3,)), ("TinyMultiDiscrete-v0", 0, (2, 4))],
)
def test_action_spaces_map_to_the_trainer_s_actions(
    env_id: str, continuous: int, branches: tuple[int, ...]
) -> None:
    env = make_vector_env(_spec(env_id), copies=2, behavior="Tiny")
    (adapter,) = serve_as_behaviors("Tiny", env).adapters
    assert (adapter.actions.continuous_size, adapter.actions.discrete_branches) == (
        continuous,
        branches,
    )
    assert [o.header.shape for o in adapter.observations] == [(3,)]
    assert (
        env.num_envs == 2 and env.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    )


def test_same_seed_same_rollout_and_copy_i_is_seeded_with_seed_plus_i() -> None:
    def first_obs(copies: int, seed: int) -> np.ndarray:
        env = make_vector_env(_spec("Tiny-v0"), copies=copies, behavior="Tiny")
        obs, _ = env.reset(seed=seed)
        env.close()
        return obs

    three = first_obs(3, SEED)
    np.testing.assert_array_equal(three, first_obs(3, SEED))
    for i in range(3):
        np.testing.assert_array_equal(three[i], first_obs(1, SEED + i)[0])
    assert len(set(three[:, 0])) == 3


def test_time_limit_is_truncation_and_the_copy_resets_next_step() -> None:
    env = make_vector_env(_spec("Tiny-v0", kwargs={"max_episode_steps": 2}), copies=1, behavior="T")
    env.reset(seed=SEED)
    action = np.zeros((1, 2), np.float32)
    assert not env.step(action)[3][0]
    _, _, terminated, truncated, _ = env.step(action)
    assert truncated[0] and not terminated[0]
    obs, reward, *_ = env.step(action)
    assert obs[0, 1] == 0 and reward[0] == 0  # NEXT_STEP: the reset observation


def test_termination_stays_termination() -> None:
    env = make_vector_env(_spec("Tiny-v0"), copies=1, behavior="T")
    env.reset(seed=SEED)
    _, _, terminated, truncated, _ = env.step(np.full((1, 2), 60.0, np.float32))
    assert terminated[0] and not truncated[0]


def test_wrappers_apply_in_order_by_name_or_import_path() -> None:
    spec = _spec(
        "TinyDict-v0",
        wrappers=[
            "gymnasium.wrappers:FlattenObservation",
            {"name": "broken_sensor", "kwargs": {"drop": [0], "num_stack": 2}},
        ],
    )
    env = make_vector_env(spec, copies=1, behavior="T")
    assert env.single_observation_space.shape == (4,)


def test_make_from_spec_multiplies_copies_by_num_areas(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "Tiny.env.yaml"
    path.write_text(
        "id: TinyDiscrete-v0\nwrappers: [{name: stack_frames, kwargs: {num_stack: 2}}]\ncopies: 3\n"
    )
    monkeypatch.setenv(SPEC_ENV_VAR, str(path))
    env = make_from_spec("Tiny", num_areas=2, seed=SEED)
    assert env.num_envs == 6 and env.single_observation_space.shape == (6,)


def test_make_from_spec_needs_its_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(SPEC_ENV_VAR, raising=False)
    with pytest.raises(HostError, match=f"behaviour 'Tiny': {SPEC_ENV_VAR} is not set"):
        make_from_spec("Tiny", num_areas=1, seed=0)


@pytest.mark.parametrize(("num_areas", "areas"), [(0, 3), (1, 3), (4, 12)])
def test_a_factory_gets_areas_per_build_times_num_areas_the_name_seed_and_kwargs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, num_areas: int, areas: int
) -> None:
    path = tmp_path / "Tiny.env.yaml"
    path.write_text(
        "kind: factory\nfactory: fixtures.tiny_envs:tiny_vector\nkwargs: {size: 5}\n"
        "areas_per_build: 3\n"
    )
    monkeypatch.setenv(SPEC_ENV_VAR, str(path))
    monkeypatch.setattr(tiny_envs, "factory_calls", [])
    env = make_from_spec("Tiny", num_areas=num_areas, seed=SEED)
    assert env.num_envs == areas
    assert tiny_envs.factory_calls == [
        {"name": "Tiny", "num_areas": areas, "seed": SEED, "size": 5}
    ]


@pytest.mark.parametrize("launcher", ["3DBall", "3DBallHard"])
def test_the_ball3d_launchers_serve_twelve_areas_per_num_areas_as_before(launcher: str) -> None:
    """The same env as the host's old hard-coded 3DBall: 12 areas x num_areas, same seeds."""
    env = make_for_launcher(REPO / "envs" / launcher, num_areas=2, seed=SEED)
    before = make_ball3d(launcher, num_areas=24, seed=SEED)
    assert env.num_envs == 24 and env.hard == (launcher == "3DBallHard")
    actions = np.random.default_rng(0).uniform(-1, 1, (5, 24, 2)).astype(np.float32)
    for a, b in zip(_rollout(env, actions), _rollout(before, actions), strict=True):
        np.testing.assert_array_equal(a, b)


def _rollout(env: Any, actions: np.ndarray) -> list[np.ndarray]:
    obs, _ = env.reset(seed=SEED)
    arrays = _arrays(obs)
    for action in actions:
        obs, reward, terminated, truncated, _ = env.step(action)
        arrays += [*_arrays(obs), reward, terminated, truncated]
    env.close()
    return arrays


def _arrays(obs: Any) -> list[np.ndarray]:
    return list(obs) if isinstance(obs, tuple) else [obs]


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        (
            _factory_spec("no_such_package_xyz.envs:make"),
            r"behaviour 'B' \(factory no_such_package_xyz\.envs:make\): needs the Python package "
            r"'no_such_package_xyz', which is not installed \(pip install no_such_package_xyz\)",
        ),
        (
            _factory_spec("fixtures.tiny_envs:no_such_factory"),
            r"behaviour 'B' \(factory fixtures\.tiny_envs:no_such_factory\): factory "
            r"'fixtures\.tiny_envs:no_such_factory' cannot be imported",
        ),
        (
            _factory_spec("fixtures.tiny_envs:factory_calls"),
            r"factory 'fixtures\.tiny_envs:factory_calls': expected a callable, got a list",
        ),
        (
            _factory_spec("fixtures.tiny_envs:not_an_env"),
            r"behaviour 'B': factory: expected a gymnasium\.vector\.VectorEnv or a "
            r"MultiBehaviorEnv, got a list \(factory fixtures\.tiny_envs:not_an_env\)",
        ),
        (
            _factory_spec("fixtures.tiny_envs:picky", kwargs={"size": 0}),
            r"factory 'fixtures\.tiny_envs:picky' raised ValueError: size: expected an integer "
            r">= 1, got 0",
        ),
        (
            _factory_spec(BALL),
            r"factory '.*make_ball3d' raised ValueError: unknown behavior 'B': expected one of "
            r"3DBall, 3DBallHard",
        ),
    ],
)
def test_factory_errors_name_the_behaviour_and_the_factory(spec: EnvSpec, message: str) -> None:
    with pytest.raises(HostError, match=message):
        make_vector_env(spec, copies=1, behavior="B")


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        (
            _spec("HalfCheeta-v5"),
            r"behaviour 'B' .*: id: expected a registered gymnasium id, got 'HalfCheeta-v5' "
            r"\(close matches: HalfCheetah-v5, ",
        ),
        (
            _spec("TinyMissingDependency-v0"),
            "needs the Python package 'not_installed_physics_xyz', which is not installed",
        ),
        (
            _spec("TinyDict-v0"),
            "behaviour 'B': observation space: expected a Box or a Tuple of Boxes, got Dict.*"
            "FlattenObservation",
        ),
        (
            _spec("TinyNoRenderer-v0", wrappers=["vec_to_pixel"]),
            "behaviour 'B' .*: a dependency is not installed: pygame is not installed",
        ),
        (
            _spec("Tiny-v0", wrappers=["more_sensr"]),
            r"wrappers: expected one of \['broken_sensor', .*\] or an import path "
            r"'package\.module:Class', got 'more_sensr'",
        ),
        (
            _spec("Tiny-v0", wrappers=["more_sensor"]),
            r"wrapper 'more_sensor': MoreSensor: expected a MuJoCo env \(unwrapped\.data with "
            r"cinert and cvel\), got .*TinyEnv",
        ),
        (_spec("Tiny-v0", wrappers=["pkg_xyz.mod:Wrap"]), "needs the Python package 'pkg_xyz'"),
    ],
)
def test_launch_errors_name_the_behaviour_and_the_problem(spec: EnvSpec, message: str) -> None:
    with pytest.raises(HostError, match=message):
        make_vector_env(spec, copies=1, behavior="B")


def test_mujoco_frames_without_a_headless_opengl_library_are_refused(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import ctypes.util

    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    spec = _spec("HalfCheetah-v5", wrappers=["vec_to_pixel"])
    with pytest.raises(HostError, match="renders with MuJoCo, which needs a headless OpenGL"):
        make_vector_env(spec, copies=1, behavior="B")

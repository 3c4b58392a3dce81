"""The gym factory: env specs, copies, seeds, flags, space mapping and launch errors.

This module also registers the tiny gymnasium envs that the launcher tests serve through the
host (``id: "test_gym_factory:Tiny-v0"`` imports it, which registers them).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from mlagents_modelreg.envs.gym_factory import (
    SPEC_ENV_VAR,
    EnvSpec,
    EnvSpecError,
    WrapperSpec,
    load_spec,
    make_from_spec,
    make_vector_env,
)
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.spaces import BehaviorAdapter

SEED = 13


pytestmark = pytest.mark.usefixtures("run_in_tmp_path")


class TinyEnv(gym.Env[np.ndarray, Any]):
    """Observes [seeded draw, steps, sum of the last action]; any action space."""

    def __init__(self, action_space: spaces.Space | None = None, dict_obs: bool = False) -> None:
        self.action_space = action_space or spaces.Box(-1.0, 1.0, (2,), np.float32)
        box = spaces.Box(-np.inf, np.inf, (3,), np.float32)
        self.observation_space = spaces.Dict({"v": box}) if dict_obs else box
        self._dict = dict_obs

    def _obs(self) -> Any:
        obs = np.array([self._draw, self._t, self._last], np.float32)
        return {"v": obs} if self._dict else obs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        self._draw, self._t, self._last = float(self.np_random.uniform()), 0, 0.0
        return self._obs(), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        self._t += 1
        self._last = float(np.sum(action))
        return self._obs(), 1.0, self._last > 100, False, {}


class NoRendererEnv(TinyEnv):
    """Renders like a classic-control env whose drawing package is missing."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"]}

    def __init__(self, render_mode: str | None = None) -> None:
        super().__init__()
        self.render_mode = render_mode

    def render(self) -> None:
        raise gym.error.DependencyNotInstalled("pygame is not installed, run `pip install pygame`")


def _register() -> None:
    entry = f"{__name__}:TinyEnv"
    gym.register("Tiny-v0", entry_point=entry)
    gym.register("TinyDiscrete-v0", entry_point=entry, kwargs={"action_space": spaces.Discrete(3)})
    multi = spaces.MultiDiscrete([2, 4])
    gym.register("TinyMultiDiscrete-v0", entry_point=entry, kwargs={"action_space": multi})
    gym.register("TinyDict-v0", entry_point=entry, kwargs={"dict_obs": True})
    gym.register("TinyMissingDependency-v0", entry_point="not_installed_physics_xyz:Env")
    gym.register("TinyNoRenderer-v0", entry_point=f"{__name__}:NoRendererEnv")


_register()


def _spec(env_id: str, **fields: Any) -> EnvSpec:
    return EnvSpec.from_dict({"id": env_id, **fields})


@pytest.mark.parametrize(
    ("env_id", "continuous", "branches"),
    [("Tiny-v0", 2, ()), ("TinyDiscrete-v0", 0, (3,)), ("TinyMultiDiscrete-v0", 0, (2, 4))],
)
def test_action_spaces_map_to_the_trainer_s_actions(
    env_id: str, continuous: int, branches: tuple[int, ...]
) -> None:
    env = make_vector_env(_spec(env_id), copies=2, behavior="Tiny")
    adapter = BehaviorAdapter.from_env("Tiny", env)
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


def test_spec_file_round_trip_and_make_from_spec_multiplies_copies(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "Tiny.env.yaml"
    path.write_text(
        "id: TinyDiscrete-v0\nwrappers: [{name: stack_frames, kwargs: {num_stack: 2}}]\ncopies: 3\n"
    )
    spec = load_spec(path)
    assert spec == EnvSpec(
        "TinyDiscrete-v0", wrappers=(WrapperSpec("stack_frames", {"num_stack": 2}),), copies=3
    )
    assert EnvSpec.from_dict(spec.to_dict()) == spec
    monkeypatch.setenv(SPEC_ENV_VAR, str(path))
    env = make_from_spec("Tiny", num_areas=2, seed=SEED)
    assert env.num_envs == 6 and env.single_observation_space.shape == (6,)


def test_make_from_spec_needs_its_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(SPEC_ENV_VAR, raising=False)
    with pytest.raises(HostError, match=f"behaviour 'Tiny': {SPEC_ENV_VAR} is not set"):
        make_from_spec("Tiny", num_areas=1, seed=0)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"id": "Tiny-v0", "copies": 0}, "copies: expected an integer >= 1, got 0$"),
        ({"id": ""}, "id: expected a non-empty string, got ''$"),
        (
            {"id": "Tiny-v0", "kind": "unity"},
            r"kind: expected one of \['gymnasium', 'pettingzoo'\], got 'unity'$",
        ),
        (
            {"id": "Tiny-v0", "seed": 1},
            r"expected the keys \['kind', 'id', 'kwargs', 'wrappers', 'copies', 'behaviors', "
            r"'teams'\], got unknown keys \['seed'\]$",
        ),
        (
            {"id": "Tiny-v0", "kwargs": [1]},
            r"kwargs: expected a mapping with string keys, got \[1\]$",
        ),
        (
            {"id": "Tiny-v0", "wrappers": "more_sensor"},
            "wrappers: expected a list, got 'more_sensor'$",
        ),
        (
            {"id": "Tiny-v0", "wrappers": [{"kwargs": {}}]},
            r"wrappers\[0\]: expected a wrapper name or \{name: \.\.\., kwargs: \{\.\.\.\}\}, "
            r"got \{'kwargs': \{\}\}$",
        ),
        (
            {"id": "m", "kind": "pettingzoo", "wrappers": ["x"]},
            "wrappers: expected only with kind gymnasium, got kind 'pettingzoo'$",
        ),
    ],
)
def test_malformed_specs_are_refused_quoting_the_value(data: dict, message: str) -> None:
    with pytest.raises(EnvSpecError, match=r"^my\.env\.yaml: " + message):
        EnvSpec.from_dict(data, source="my.env.yaml")


_AGENTS = "{Pack: [hunter_0, hunter_1], Prey: [prey_0]}"


def test_the_old_behaviours_key_loads_the_same_with_a_deprecation_warning(
    tmp_path: Path,
) -> None:
    new = tmp_path / "New.env.yaml"
    new.write_text(f"kind: pettingzoo\nid: fixtures.parallel_envs\nbehaviors: {_AGENTS}\n")
    old = tmp_path / "Old.env.yaml"
    old.write_text(f"kind: pettingzoo\nid: fixtures.parallel_envs\nbehaviours: {_AGENTS}\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        spec = load_spec(new)
    assert not [w for w in caught if issubclass(w.category, FutureWarning)]
    assert spec.behaviours == {"Pack": ("hunter_0", "hunter_1"), "Prey": ("prey_0",)}
    with pytest.warns(FutureWarning) as record:
        assert load_spec(old) == spec
    assert [str(w.message) for w in record] == [
        f"{old}: the key 'behaviours:' is deprecated; rename it to 'behaviors:' "
        "(as ML-Agents spells it)"
    ]
    assert "behaviors" in spec.to_dict() and "behaviours" not in spec.to_dict()


def test_a_spec_with_both_spellings_of_behaviors_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "Both.env.yaml"
    path.write_text(
        f"kind: pettingzoo\nid: fixtures.parallel_envs\nbehaviors: {_AGENTS}\n"
        f"behaviours: {_AGENTS}\n"
    )
    with pytest.raises(EnvSpecError) as raised:
        load_spec(path)
    assert str(raised.value) == (
        f"{path}: behaviors: expected either 'behaviors:' or its old spelling 'behaviours:', "
        "got both keys"
    )


def test_unreadable_or_invalid_spec_files_are_refused(tmp_path: Path) -> None:
    with pytest.raises(EnvSpecError, match="cannot be read"):
        load_spec(tmp_path / "missing.env.yaml")
    bad = tmp_path / "bad.env.yaml"
    bad.write_text("id: [unclosed\n")
    with pytest.raises(
        EnvSpecError, match=r"bad\.env\.yaml: expected valid YAML, got a parse error"
    ):
        load_spec(bad)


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

"""The dm_control suite adapter: spaces, flags, seeding, action repeat, pixels."""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
import pytest

pytest.importorskip("dm_control")

import dm_env
import gymnasium as gym

from mlagents_modelreg.envs import dm_control_env
from mlagents_modelreg.envs.dm_control_env import DMControlEnv
from mlagents_modelreg.launchers.factory import make_env
from mlagents_modelreg.launchers.spec import EnvSpec, WrapperSpec

SEED = 11
SHORT = {"time_limit": 0.05}  # task_kwargs: cheetah steps 0.01 s, so 5 steps


def test_cheetah_run_spaces_and_flattened_observation_in_task_order() -> None:
    env = DMControlEnv("cheetah", "run")
    assert env.observation_space.shape == (17,) and env.observation_space.dtype == np.float64
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (6,), np.float32)
    obs, info = env.reset(seed=SEED)
    physics = env.physics
    np.testing.assert_array_equal(obs[:8], physics.data.qpos[1:])  # position: all but rootx
    np.testing.assert_array_equal(obs[8:], physics.data.qvel)
    assert info == {}
    env.close()


def test_time_limit_truncates() -> None:
    env = DMControlEnv("cheetah", "run", task_kwargs=SHORT)
    env.reset(seed=SEED)
    flags = [env.step(np.zeros(6, np.float32))[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]
    env.close()


def test_action_repeat_sums_rewards_and_shortens_episodes() -> None:
    single = DMControlEnv("cheetah", "run", task_kwargs=SHORT)
    double = DMControlEnv("cheetah", "run", action_repeat=2, task_kwargs=SHORT)
    action = np.full(6, 0.5, np.float32)
    single.reset(seed=SEED)
    double.reset(seed=SEED)
    rewards = [single.step(action)[1] for _ in range(4)]
    first, second = double.step(action), double.step(action)
    assert first[1] == pytest.approx(rewards[0] + rewards[1])
    assert second[1] == pytest.approx(rewards[2] + rewards[3])
    assert double.step(action)[3]  # the fifth control step ends the episode
    assert double.metadata["render_fps"] == 50


def test_discount_zero_terminates(monkeypatch: pytest.MonkeyPatch) -> None:
    env = DMControlEnv("cheetah", "run")
    env.reset(seed=SEED)
    observation = OrderedDict(position=np.zeros(8), velocity=np.zeros(9))
    last = dm_env.TimeStep(dm_env.StepType.LAST, 1.0, 0.0, observation)
    monkeypatch.setattr(env._env, "step", lambda action: last)
    _, reward, terminated, truncated, info = env.step(np.zeros(6, np.float32))
    assert (reward, terminated, truncated, info) == (1.0, True, False, {"discount": 0.0})


def test_same_seed_same_start_other_seed_other_start() -> None:
    env = DMControlEnv("cheetah", "run")
    first = env.reset(seed=SEED)[0]
    np.testing.assert_array_equal(first, env.reset(seed=SEED)[0])
    assert not np.array_equal(first, env.reset(seed=SEED + 1)[0])


def test_every_suite_task_is_a_gymnasium_id() -> None:
    assert dm_control_env.gym_id("cheetah", "run") == "dm_control/cheetah-run-v0"
    env = gym.make("dm_control/walker-walk-v0")
    assert env.observation_space.shape == (24,) and env.action_space.shape == (6,)
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"domain": "cheetah", "task": "fly"},
            "domain-task: expected a task of dm_control.suite.ALL_TASKS, got cheetah-fly",
        ),
        (
            {"render_mode": "human"},
            "render_mode: expected None or 'rgb_array', got 'human'",
        ),
        ({"action_repeat": 0}, "action_repeat: expected an integer >= 1, got 0"),
    ],
)
def test_bad_arguments_are_refused_quoting_them(kwargs: dict, message: str) -> None:
    arguments = {"domain": "cheetah", "task": "run", **kwargs}
    with pytest.raises(ValueError, match=message):
        DMControlEnv(**arguments)


def test_pixels_render_headless_without_shadows() -> None:
    spec = EnvSpec(
        "dm_control/cheetah-run-v0",
        kwargs={"width": 84, "height": 84},
        wrappers=(WrapperSpec("vec_to_pixel"), WrapperSpec("stack_frames", {"num_stack": 3})),
    )
    env = make_env(spec)
    obs, _ = env.reset(seed=SEED)
    assert obs.shape == (84, 84, 9) and obs.dtype == np.uint8
    np.testing.assert_array_equal(obs[..., :6], 0)  # older frames of the stack: zeros
    assert obs[..., 6:].std() > 5
    obs, *_ = env.step(np.zeros(6, np.float32))
    assert obs[..., 3:6].std() > 5
    assert env.unwrapped.model.vis.quality.shadowsize == 0
    env.close()

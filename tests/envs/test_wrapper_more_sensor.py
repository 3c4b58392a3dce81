"""MoreSensor: MuJoCo's cinert and cvel appended to a vector observation."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium import spaces

from mlagents_modelreg.envs.wrappers import MoreSensor
from mlagents_modelreg.launchers.factory import make_env
from mlagents_modelreg.launchers.spec import EnvSpec, WrapperSpec

SEED = 7
_XML = """
<mujoco>
  <worldbody>
    <body name="arm" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.05" mass="1"/>
      <body name="hand" pos="0.5 0 0">
        <joint name="wrist" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="0.1" mass="0.5"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="hinge"/><motor joint="wrist"/></actuator>
</mujoco>
"""


pytestmark = pytest.mark.usefixtures("run_in_tmp_path")


class TinyMujocoEnv(gym.Env[np.ndarray, np.ndarray]):
    """Two bodies on hinges (three with the world); observes joint angles and velocities."""

    def __init__(self) -> None:
        self.model = mujoco.MjModel.from_xml_string(_XML)
        self.data = mujoco.MjData(self.model)
        self.observation_space = spaces.Box(-np.inf, np.inf, (4,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def _obs(self) -> np.ndarray:
        return np.concatenate([self.data.qpos, self.data.qvel])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.np_random.uniform(-0.5, 0.5, 2)
        mujoco.mj_forward(self.model, self.data)
        return self._obs(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.data.ctrl[:] = action
        for _ in range(5):
            mujoco.mj_step(self.model, self.data)
        return self._obs(), 0.0, False, False, {}


class NotMujocoEnv(gym.Env[np.ndarray, int]):
    observation_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
    action_space = spaces.Discrete(2)


def test_appends_cinert_and_cvel_of_every_body_world_included() -> None:
    env = MoreSensor(TinyMujocoEnv())
    assert env.observation_space.shape == (4 + 3 * 16,)
    obs, _ = env.reset(seed=SEED)
    obs, *_ = env.step(np.array([0.5, -0.5], np.float32))
    data = env.unwrapped.data
    np.testing.assert_array_equal(obs[:4], np.concatenate([data.qpos, data.qvel]))
    np.testing.assert_array_equal(obs[4:34], data.cinert.ravel())
    np.testing.assert_array_equal(obs[34:], data.cvel.ravel())
    assert np.abs(obs[34 + 6 :]).max() > 0  # the moving bodies have a velocity
    assert env.observation_space.contains(obs)


def test_without_the_world_body() -> None:
    env = MoreSensor(TinyMujocoEnv(), include_world_body=False)
    obs, _ = env.reset(seed=SEED)
    assert obs.shape == env.observation_space.shape == (4 + 2 * 16,)
    np.testing.assert_array_equal(obs[4:24], env.unwrapped.data.cinert[1:].ravel())


def test_same_seed_same_observations() -> None:
    first, second = MoreSensor(TinyMujocoEnv()), MoreSensor(TinyMujocoEnv())
    np.testing.assert_array_equal(first.reset(seed=SEED)[0], second.reset(seed=SEED)[0])


@pytest.mark.parametrize(
    ("env_id", "size"), [("HalfCheetah-v5", 145), ("Hopper-v5", 91), ("Walker2d-v5", 145)]
)
def test_paper_dimensions_of_the_mujoco_tasks(env_id: str, size: int) -> None:
    env = make_env(EnvSpec(env_id, wrappers=(WrapperSpec("more_sensor"),)))
    obs, _ = env.reset(seed=SEED)
    assert env.observation_space.shape == obs.shape == (size,)
    env.close()


def test_refuses_an_env_without_mujoco_data() -> None:
    with pytest.raises(
        TypeError, match=r"MoreSensor: expected a MuJoCo env .*, got .*NotMujocoEnv"
    ):
        MoreSensor(NotMujocoEnv())


def test_refuses_a_non_bool_option_quoting_it() -> None:
    with pytest.raises(TypeError, match=r"^include_world_body: expected true or false, got 'yes'$"):
        MoreSensor(TinyMujocoEnv(), include_world_body="yes")

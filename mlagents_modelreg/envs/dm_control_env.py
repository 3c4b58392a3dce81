"""dm_control suite tasks as gymnasium environments, ids ``dm_control/<domain>-<task>-v0``.

:class:`DMControlEnv` adapts a ``dm_env`` environment: the observation dict is flattened into
one float64 vector, entries in the task's order (cheetah-run: 8 positions, then 9 velocities);
the action spec becomes a float32 Box; a last time step with discount 0 terminates the
episode, any other last step (the suite's time limit) truncates it. ``render()`` returns
``physics.render(height, width, camera_id)`` frames, so :class:`VecToPixel` can observe them.

Importing this module sets ``MUJOCO_GL`` to a headless backend if it is unset (dm_control
reads it when first imported) and registers every suite task with gymnasium.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mlagents_modelreg.envs.rendering import choose_mujoco_gl

choose_mujoco_gl()

from dm_control import suite  # noqa: E402 - MUJOCO_GL must be set first

NAMESPACE = "dm_control"
VERSION = "v0"


def gym_id(domain: str, task: str) -> str:
    """The gymnasium id of a suite task, e.g. ``dm_control/cheetah-run-v0``."""
    return f"{NAMESPACE}/{domain}-{task}-{VERSION}"


class DMControlEnv(gym.Env[np.ndarray, np.ndarray]):
    """A dm_control suite task behind gymnasium's Env interface.

    Example:
        >>> env = gym.make("dm_control/cheetah-run-v0")  # doctest: +SKIP
        >>> env.observation_space.shape, env.action_space.shape  # doctest: +SKIP
        ((17,), (6,))
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
        domain: str,
        task: str,
        *,
        render_mode: str | None = None,
        width: int = 84,
        height: int = 84,
        camera_id: int = 0,
        action_repeat: int = 1,
        task_kwargs: Mapping[str, Any] | None = None,
        environment_kwargs: Mapping[str, Any] | None = None,
    ) -> None:
        """Loads the task.

        Args:
            domain: Suite domain, e.g. "cheetah".
            task: Task of the domain, e.g. "run".
            render_mode: None or "rgb_array".
            width: Width of rendered frames.
            height: Height of rendered frames.
            camera_id: Camera of rendered frames (0: the task's tracking camera).
            action_repeat: Physics control steps per action; rewards are summed over them
                (pytorch_sac_ae, which the paper follows for cheetah-run, repeats 4 times).
            task_kwargs: Passed to the suite task, e.g. ``time_limit`` in seconds (``random``
                is better set through ``reset(seed=...)``).
            environment_kwargs: Passed to ``control.Environment`` (e.g. ``n_sub_steps``).

        Raises:
            ValueError: The task is unknown or an argument is out of range.
        """
        if (domain, task) not in suite.ALL_TASKS:
            raise ValueError(
                f"domain-task: expected a task of dm_control.suite.ALL_TASKS, got {domain}-{task}"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        if not isinstance(action_repeat, int) or action_repeat < 1:
            raise ValueError(f"action_repeat: expected an integer >= 1, got {action_repeat!r}")
        self._env = suite.load(
            domain,
            task,
            task_kwargs=dict(task_kwargs or {}),
            environment_kwargs=dict(environment_kwargs or {}),
        )
        self.render_mode = render_mode
        self._width = width
        self._height = height
        self._camera_id = camera_id
        self._action_repeat = action_repeat
        self._keys = list(self._env.observation_spec())
        size = sum(int(np.prod(s.shape)) for s in self._env.observation_spec().values())
        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float64)
        action_spec = self._env.action_spec()
        self.action_space = spaces.Box(
            action_spec.minimum.astype(np.float32),
            action_spec.maximum.astype(np.float32),
            action_spec.shape,
            np.float32,
        )
        control_s = self._env.control_timestep() * action_repeat
        self.metadata = {**self.metadata, "render_fps": round(1.0 / control_s)}

    @property
    def physics(self) -> Any:
        """The task's ``dm_control.mujoco.Physics``."""
        return self._env.physics

    @property
    def model(self) -> Any:
        """The physics' MuJoCo model (dm_control's wrapper), e.g. to turn shadows off."""
        return self._env.physics.model

    def _flatten(self, observation: Mapping[str, Any]) -> np.ndarray:
        return np.concatenate(
            [np.asarray(observation[k], dtype=np.float64).ravel() for k in self._keys]
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode; a seed re-seeds the task's random state.

        Args:
            seed: Seed of this and the following episodes' initial states.
            options: Unused.

        Returns:
            The first observation and an empty info dict.
        """
        super().reset(seed=seed)
        if seed is not None:
            self._env.task.random.seed(seed)
        time_step = self._env.reset()
        return self._flatten(time_step.observation), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Applies the action ``action_repeat`` times.

        Args:
            action: Within the action space.

        Returns:
            Observation, summed reward, terminated (discount 0), truncated (time limit),
            and an info dict with the last ``discount``.
        """
        action = np.asarray(action, dtype=np.float64)
        reward = 0.0
        for _ in range(self._action_repeat):
            time_step = self._env.step(action)
            reward += float(time_step.reward or 0.0)
            if time_step.last():
                break
        discount = 1.0 if time_step.discount is None else float(time_step.discount)
        terminated = time_step.last() and discount == 0.0
        truncated = time_step.last() and not terminated
        info = {"discount": discount}
        return self._flatten(time_step.observation), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """An (height, width, 3) uint8 frame when render_mode is "rgb_array", else None."""
        if self.render_mode != "rgb_array":
            return None
        return self._env.physics.render(self._height, self._width, camera_id=self._camera_id)

    def close(self) -> None:
        """Closes the dm_control environment."""
        self._env.close()


def _register_suite() -> None:
    for domain, task in suite.ALL_TASKS:
        env_id = gym_id(domain, task)
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"{__name__}:DMControlEnv",
                kwargs={"domain": domain, "task": task},
            )


_register_suite()

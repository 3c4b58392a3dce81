"""The host loop: plays the Unity side of mlagents-learn's protocol for one vector env.

Sequence (the client calls Exchange, the trainer answers):

1. initialization output (versions, capabilities) -> rl_initialization_input (seed, num_areas);
2. empty status-200 message -> the first command, normally RESET with side-channel data;
3. agent infos of every slot (brain parameters on the first) -> actions or a command, repeated
   until the trainer answers with status 400 or QUIT.

Every slot is reported at every step, in slot order: ML-Agents routes the actions of its
deciding (not done) agents back in that order. A slot whose episode ended is reported done;
on the next step the NEXT_STEP vector env ignores its (placeholder) action and returns its reset
observation, which the host reports under a new agent id, as Unity starts a new episode id.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from gymnasium.vector import VectorEnv
from mlagents_envs.communicator_objects.command_pb2 import QUIT, RESET

from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.protocol import (
    EMPTY_OK_MESSAGE,
    STATUS_ERROR,
    STATUS_OK,
    AgentActions,
    StepEncoder,
    behavior_key,
    brain_parameters,
    decode_initialization_input,
    decode_trainer_input,
    initialization_message,
    status_message,
)
from mlagents_modelreg.host.side_channels import EnvironmentParameters
from mlagents_modelreg.host.spaces import BehaviorAdapter
from mlagents_modelreg.host.transport import Exchanger, TrainerConnection, TrainerGoneError

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_TRAINER_LOST = 3

EnvMaker = Callable[[int, int], VectorEnv]
"""Builds the env from the trainer's (num_areas, seed)."""

logger = logging.getLogger(__name__)


class _Output(NamedTuple):
    """One step's report, in the argument order of StepEncoder.encode."""

    rewards: np.ndarray
    done: np.ndarray
    max_step_reached: np.ndarray
    agent_ids: list[int]
    observations: list[bytes]


@dataclass
class _Timings:
    """Where the time of the step loop goes."""

    steps: int = 0
    env_s: float = 0.0
    wait_s: float = 0.0
    total_s: float = 0.0

    def summary(self) -> str:
        if not self.steps:
            return "served no steps"
        per_step = 1e6 / self.steps
        host_s = self.total_s - self.env_s - self.wait_s
        return (
            f"served {self.steps} steps: per step, host {host_s * per_step:.0f} us, "
            f"env {self.env_s * per_step:.0f} us, waiting for the trainer "
            f"{self.wait_s * per_step:.0f} us"
        )


class Host:
    """Serves one vector env as one behaviour over one trainer connection."""

    def __init__(
        self,
        behavior: str,
        make_env: EnvMaker,
        connection: Exchanger,
        *,
        log_path: str = "",
    ) -> None:
        """Prepares the host; nothing is sent before :meth:`run`.

        Args:
            behavior: Behaviour name (the trainer sees "<behavior>?team=0").
            make_env: Builds the env from the trainer's num_areas and seed.
            connection: The trainer connection.
            log_path: Log file, reported to the trainer in the handshake.
        """
        self._behavior = behavior
        self._key = behavior_key(behavior)
        self._make_env = make_env
        self._connection = connection
        self._log_path = log_path
        self._params = EnvironmentParameters()
        self._env: VectorEnv | None = None
        self._adapter: BehaviorAdapter | None = None
        self._seed: int | None = None
        self._started = False
        self._next_id = 0
        self._ids = np.zeros(0, dtype=np.int64)
        self._done = np.zeros(0, dtype=bool)
        self._deciding = np.zeros(0, dtype=np.int64)
        self._warned_parameters = False
        self._timings = _Timings()

    def run(self) -> int:
        """Runs the protocol until the trainer closes.

        Returns:
            EXIT_OK when the trainer closed; EXIT_ERROR when the env or the protocol failed;
            EXIT_TRAINER_LOST when the trainer stopped answering.
        """
        try:
            return self._run()
        except TrainerGoneError as gone:
            if gone.timed_out:
                logger.error(
                    "behaviour %r: the trainer stopped answering (%s)", self._behavior, gone
                )
                return EXIT_TRAINER_LOST
            logger.info("the trainer closed the connection (%s)", gone)
            return EXIT_OK
        except HostError as error:
            logger.error("%s", error, exc_info=error.__cause__ is not None)
            return EXIT_ERROR
        finally:
            logger.info("%s", self._timings.summary())
            self._close_env()

    def _run(self) -> int:
        reply = self._connection.exchange(
            initialization_message("mlagents_modelreg", self._log_path)
        )
        init = decode_initialization_input(reply)
        if init.status != STATUS_OK:
            logger.info("the trainer declined the connection (status %d)", init.status)
            return EXIT_OK
        logger.info(
            "connected to mlagents_envs %s (communication %s): seed %d, num_areas %d",
            init.package_version,
            init.communication_version,
            init.seed,
            init.num_areas,
        )
        self._seed = init.seed
        try:
            encoder = self._build(init.num_areas, init.seed)
        except Exception as error:
            # The trainer reads the next message without a deadline: send one before exiting.
            self._send_quietly(status_message(STATUS_ERROR, str(error)))
            if isinstance(error, HostError):
                raise
            raise HostError(
                f"behaviour {self._behavior!r}: {type(error).__name__}: {error}"
            ) from error

        reply = self._connection.exchange(EMPTY_OK_MESSAGE)  # answered with the first command
        loop_start = time.perf_counter()
        while True:
            message = decode_trainer_input(reply, self._key)
            if message.status != STATUS_OK:
                logger.info("the trainer closed the environment (status %d)", message.status)
                return EXIT_OK
            if message.side_channel:
                self._params.receive(message.side_channel)
            if message.command == QUIT:
                logger.info("the trainer sent QUIT")
                return EXIT_OK
            if message.command == RESET or not self._started:
                output = self._reset()
            else:
                output = self._step(message.actions)
            payload = encoder.encode(*output)
            sent = time.perf_counter()
            reply = self._connection.exchange(payload)
            self._timings.wait_s += time.perf_counter() - sent
            self._timings.steps += 1
            self._timings.total_s = time.perf_counter() - loop_start

    def _build(self, num_areas: int, seed: int) -> StepEncoder:
        try:
            self._env = self._make_env(num_areas, seed)
        except HostError:
            raise
        except Exception as error:  # any failure of user code is reported, not crashed on
            raise HostError(
                f"behaviour {self._behavior!r}: the env factory raised "
                f"{type(error).__name__}: {error}"
            ) from error
        adapter = BehaviorAdapter.from_env(self._behavior, self._env)
        self._adapter = adapter
        actions = adapter.actions
        logger.info(
            "serving %r: %d slots, observations %s, %s",
            self._behavior,
            adapter.num_envs,
            [o.header.shape for o in adapter.observations],
            f"{actions.continuous_size} continuous actions"
            if actions.continuous_size
            else f"discrete branches {actions.discrete_branches}",
        )
        brain = brain_parameters(self._key, actions.continuous_size, actions.discrete_branches)
        return StepEncoder(self._key, [o.header for o in adapter.observations], brain)

    def _reset(self) -> _Output:
        env, adapter = self._env, self._adapter
        assert env is not None and adapter is not None
        parameters = self._take_parameter_updates()
        parameters.update(self._params.draw())
        self._set_parameters(parameters)
        seed = None if self._started else self._seed
        env_start = time.perf_counter()
        result = self._call_env("reset", lambda: env.reset(seed=seed))
        self._timings.env_s += time.perf_counter() - env_start
        if not isinstance(result, tuple) or len(result) != 2:
            raise HostError(f"behaviour {self._behavior!r}: env.reset must return (obs, info)")
        rows = adapter.observation_rows(result[0])
        n = adapter.num_envs
        self._started = True
        self._ids = np.arange(self._next_id, self._next_id + n, dtype=np.int64)
        self._next_id += n
        self._done = np.zeros(n, dtype=bool)
        self._deciding = np.arange(n)
        no_flags = np.zeros(n, dtype=bool)
        return _Output(np.zeros(n, dtype=np.float32), no_flags, no_flags, self._ids.tolist(), rows)

    def _step(self, actions: AgentActions | None) -> _Output:
        env, adapter = self._env, self._adapter
        assert env is not None and adapter is not None
        n = adapter.num_envs
        action = adapter.actions.batch(self._behavior, actions, self._deciding, n)
        restarting = self._done
        parameters = self._take_parameter_updates()
        if self._params.has_samplers and restarting.any():
            parameters.update(self._params.draw())
        self._set_parameters(parameters)

        env_start = time.perf_counter()
        result = self._call_env("step", lambda: env.step(action))
        self._timings.env_s += time.perf_counter() - env_start
        if not isinstance(result, tuple) or len(result) != 5:
            raise HostError(
                f"behaviour {self._behavior!r}: env.step must return "
                "(obs, reward, terminated, truncated, info)"
            )
        obs, reward, terminated, truncated, _info = result
        rows = adapter.observation_rows(obs)
        reward = self._per_slot("reward", reward, np.float32, n)
        if not np.isfinite(reward).all():
            raise HostError(
                f"behaviour {self._behavior!r}: expected finite rewards, got "
                f"{reward[~np.isfinite(reward)][:5].tolist()} for agent slot(s) "
                f"{np.flatnonzero(~np.isfinite(reward))[:10].tolist()}"
            )
        terminated = self._per_slot("terminated", terminated, bool, n)
        truncated = self._per_slot("truncated", truncated, bool, n)

        restarted = np.flatnonzero(restarting)
        if len(restarted):
            self._ids[restarted] = np.arange(self._next_id, self._next_id + len(restarted))
            self._next_id += len(restarted)
        done = terminated | truncated
        self._done = done
        self._deciding = np.flatnonzero(~done)
        return _Output(reward, done, truncated & ~terminated, self._ids.tolist(), rows)

    def _per_slot(self, what: str, values: object, dtype: type, n: int) -> np.ndarray:
        try:
            array = np.asarray(values, dtype=dtype)
        except (TypeError, ValueError) as error:
            raise HostError(
                f"behaviour {self._behavior!r}: env.step returned a non-numeric {what}"
            ) from error
        if array.shape != (n,):
            raise HostError(
                f"behaviour {self._behavior!r}: env.step returned {what} of the wrong shape. "
                f"Expected: ({n},), actual: {array.shape}"
            )
        return array

    def _take_parameter_updates(self) -> dict[str, float]:
        updates = self._params.take_updates()
        if updates:
            logger.info("behaviour %r: environment parameters %s", self._behavior, updates)
        return updates

    def _set_parameters(self, parameters: dict[str, float]) -> None:
        if not parameters:
            return
        env = self._env
        setter = getattr(env, "set_environment_parameters", None)
        if setter is None:
            if not self._warned_parameters:
                logger.warning(
                    "behaviour %r: the env has no set_environment_parameters(); ignoring %s",
                    self._behavior,
                    sorted(parameters),
                )
                self._warned_parameters = True
            return
        self._call_env("set_environment_parameters", lambda: setter(parameters))

    def _call_env(self, method: str, call: Callable[[], object]) -> object:
        try:
            return call()
        except Exception as error:
            raise HostError(
                f"behaviour {self._behavior!r}: env.{method} raised {type(error).__name__}: {error}"
            ) from error

    def _send_quietly(self, payload: bytes) -> None:
        try:
            self._connection.exchange(payload, timeout_s=2.0)
        except (TrainerGoneError, HostError):
            pass

    def _close_env(self) -> None:
        if self._env is None:
            return
        try:
            self._env.close()
        except Exception:
            logger.warning("behaviour %r: env.close raised", self._behavior, exc_info=True)
        self._env = None


def serve(
    behavior: str,
    make_env: EnvMaker,
    *,
    port: int,
    timeout_s: float = 300.0,
    log_path: str = "",
) -> int:
    """Connects to mlagents' server on localhost and serves one vector env until it closes.

    Args:
        behavior: Behaviour name.
        make_env: Builds the env from the trainer's (num_areas, seed).
        port: The trainer's port (``--mlagents-port``).
        timeout_s: Longest wait for any reply from the trainer.
        log_path: Log file, reported in the handshake.

    Returns:
        The process exit code (EXIT_OK, EXIT_ERROR or EXIT_TRAINER_LOST).
    """
    connection = TrainerConnection(port, timeout_s)
    try:
        return Host(behavior, make_env, connection, log_path=log_path).run()
    finally:
        connection.close()

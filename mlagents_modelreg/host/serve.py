"""The host loop: plays the Unity side of mlagents-learn's protocol for one environment.

Sequence (the client calls Exchange, the trainer answers):

1. initialization output (versions, capabilities) -> rl_initialization_input (seed, num_areas);
2. empty status-200 message -> the first command, normally RESET with side-channel data;
3. agent infos of every behaviour (each behaviour's brain parameters on its first report) ->
   actions or a command, repeated until the trainer answers with status 400 or QUIT.

The environment is a :class:`~mlagents_modelreg.host.behaviors.MultiBehaviorEnv` (a gymnasium
VectorEnv is served as one behaviour). Each output holds one agentInfos entry per behaviour
that reports agents; ML-Agents answers with the actions of every behaviour's deciding (not
done) agents, in the order they were reported, in one message, and the env is stepped once
with all of them.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from mlagents_envs.communicator_objects.command_pb2 import QUIT, RESET

from mlagents_modelreg.host.behaviors import BehaviorStep, MultiBehaviorEnv, per_agent
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.fast_transport import fast_transport_enabled
from mlagents_modelreg.host.mapping import serve_as_behaviors
from mlagents_modelreg.host.protocol import (
    EMPTY_OK_MESSAGE,
    STATUS_ERROR,
    STATUS_OK,
    StepEncoder,
    TrainerInput,
    action_keys,
    behavior_key,
    brain_parameters,
    decode_initialization_input,
    decode_trainer_input,
    initialization_message,
    output_message,
    status_message,
)
from mlagents_modelreg.host.side_channels import EnvironmentParameters
from mlagents_modelreg.host.spaces import BehaviorAdapter
from mlagents_modelreg.host.transport import Exchanger, TrainerConnection, TrainerGoneError

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_TRAINER_LOST = 3

EnvMaker = Callable[[int, int], object]
"""Builds the env (a VectorEnv or a MultiBehaviorEnv) from the trainer's (num_areas, seed)."""

logger = logging.getLogger(__name__)

_Result = TypeVar("_Result")


@dataclass
class _Served:
    """One behaviour as the host serves it.

    Attributes:
        name: Behaviour name.
        adapter: Its space conversions.
        encoder: Its agentInfos encoder.
        deciding: Agents of its last report that were neither terminated nor truncated.
    """

    name: str
    adapter: BehaviorAdapter
    encoder: StepEncoder
    deciding: int = 0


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
    """Serves one environment (one or several behaviours) over one trainer connection."""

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
            behavior: Launcher name: the behaviour name of a VectorEnv (the trainer sees
                "<behavior>?team=0"); a MultiBehaviorEnv names its own behaviours.
            make_env: Builds the env from the trainer's num_areas and seed.
            connection: The trainer connection.
            log_path: Log file, reported to the trainer in the handshake.
        """
        self._behavior = behavior
        self._make_env = make_env
        self._connection = connection
        self._log_path = log_path
        self._params = EnvironmentParameters()
        self._env: MultiBehaviorEnv | None = None
        self._served: list[_Served] = []
        self._keys: dict[bytes, str] = {}
        self._seed: int | None = None
        self._started = False
        self._restarting = False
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
            self._build(init.num_areas, init.seed, png_images=init.png_observations)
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
            message = decode_trainer_input(reply, self._keys)
            if message.status != STATUS_OK:
                logger.info("the trainer closed the environment (status %d)", message.status)
                return EXIT_OK
            if message.side_channel:
                self._params.receive(message.side_channel)
            if message.command == QUIT:
                logger.info("the trainer sent QUIT")
                return EXIT_OK
            if message.command == RESET or not self._started:
                reports = self._reset()
            else:
                reports = self._step(message)
            payload = self._encode(reports)
            sent = time.perf_counter()
            reply = self._connection.exchange(payload)
            self._timings.wait_s += time.perf_counter() - sent
            self._timings.steps += 1
            self._timings.total_s = time.perf_counter() - loop_start

    def _build(self, num_areas: int, seed: int, *, png_images: bool) -> None:
        try:
            env = self._make_env(num_areas, seed)
        except HostError:
            raise
        except Exception as error:  # any failure of user code is reported, not crashed on
            raise HostError(
                f"behaviour {self._behavior!r}: the env factory raised "
                f"{type(error).__name__}: {error}"
            ) from error
        png_images = png_images and fast_transport_enabled()
        mapped = serve_as_behaviors(self._behavior, env, png_images=png_images)
        self._env = mapped.env
        for adapter in mapped.adapters:
            actions = adapter.actions
            logger.info(
                "serving %r: observations %s, %s",
                adapter.behavior,
                [o.header.shape for o in adapter.observations],
                f"{actions.continuous_size} continuous actions"
                if actions.continuous_size
                else f"discrete branches {actions.discrete_branches}",
            )
            key = behavior_key(adapter.behavior)
            brain = brain_parameters(key, actions.continuous_size, actions.discrete_branches)
            headers = [o.header for o in adapter.observations]
            self._served.append(
                _Served(adapter.behavior, adapter, StepEncoder(key, headers, brain))
            )
        self._keys = action_keys([served.name for served in self._served])

    def _encode(self, reports: dict[str, BehaviorStep]) -> bytes:
        entries: list[bytes] = []
        init: list[bytes] = []
        restarting = False
        for served in self._served:
            report = reports.get(served.name)
            n = 0 if report is None else len(report.agent_ids)
            if not n:
                served.deciding = 0
                continue
            assert report is not None
            name = served.name
            rows = served.adapter.observation_rows(report.observations, n)
            reward = per_agent(name, "reward", report.rewards, np.float32, n)
            if not np.isfinite(reward).all():
                raise HostError(
                    f"behaviour {name!r}: expected finite rewards, got "
                    f"{reward[~np.isfinite(reward)][:5].tolist()} for agent(s) "
                    f"{np.flatnonzero(~np.isfinite(reward))[:10].tolist()}"
                )
            terminated = per_agent(name, "terminated", report.terminated, bool, n)
            truncated = per_agent(name, "truncated", report.truncated, bool, n)
            done = terminated | truncated
            ended = int(np.count_nonzero(done))
            served.deciding = n - ended
            restarting = restarting or ended > 0
            groups = report.group_ids
            entries.append(
                served.encoder.entry(
                    reward,
                    done,
                    truncated & ~terminated,
                    report.agent_ids.tolist(),
                    rows,
                    None if groups is None else groups.tolist(),
                )
            )
            init.append(served.encoder.take_brain_parameters())
        self._restarting = restarting
        return output_message(entries, b"", b"".join(init))

    def _reset(self) -> dict[str, BehaviorStep]:
        env = self._env
        assert env is not None
        parameters = self._take_parameter_updates()
        parameters.update(self._params.draw())
        self._set_parameters(parameters)
        seed = None if self._started else self._seed
        env_start = time.perf_counter()
        reports = self._call_env("reset", lambda: env.reset(seed=seed))
        self._timings.env_s += time.perf_counter() - env_start
        self._started = True
        return reports

    def _step(self, message: TrainerInput) -> dict[str, BehaviorStep]:
        env = self._env
        assert env is not None
        actions = {
            served.name: served.adapter.actions.decode(
                served.name, message.actions.get(served.name), served.deciding
            )
            for served in self._served
            if served.deciding
        }
        parameters = self._take_parameter_updates()
        if self._params.has_samplers and self._restarting:
            parameters.update(self._params.draw())
        self._set_parameters(parameters)
        env_start = time.perf_counter()
        reports = self._call_env("step", lambda: env.step(actions))
        self._timings.env_s += time.perf_counter() - env_start
        return reports

    def _take_parameter_updates(self) -> dict[str, float]:
        updates = self._params.take_updates()
        if updates:
            logger.info("behaviour %r: environment parameters %s", self._behavior, updates)
        return updates

    def _set_parameters(self, parameters: dict[str, float]) -> None:
        if not parameters:
            return
        env = self._env
        assert env is not None
        taken = self._call_env(
            "set_environment_parameters", lambda: env.set_environment_parameters(parameters)
        )
        if not taken and not self._warned_parameters:
            logger.warning(
                "behaviour %r: the env has no set_environment_parameters(); ignoring %s",
                self._behavior,
                sorted(parameters),
            )
            self._warned_parameters = True

    def _call_env(self, method: str, call: Callable[[], _Result]) -> _Result:
        try:
            result = call()
        except HostError:
            raise
        except Exception as error:
            raise HostError(
                f"behaviour {self._behavior!r}: env.{method} raised {type(error).__name__}: {error}"
            ) from error
        if method in ("reset", "step") and not isinstance(result, dict):
            raise HostError(
                f"behaviour {self._behavior!r}: env.{method} must return a dict of "
                f"BehaviorStep by behaviour name, got {type(result).__name__}"
            )
        return result

    def _send_quietly(self, payload: bytes) -> None:
        with contextlib.suppress(TrainerGoneError, HostError):
            self._connection.exchange(payload, timeout_s=2.0)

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
    """Connects to mlagents' server on localhost and serves one environment until it closes.

    Args:
        behavior: Launcher name (the behaviour name of a VectorEnv).
        make_env: Builds the env from the trainer's (num_areas, seed).
        port: The trainer's port (``--mlagents-port``).
        timeout_s: Longest wait for the trainer's first reply (later ones have no limit).
        log_path: Log file, reported in the handshake.

    Returns:
        The process exit code (EXIT_OK, EXIT_ERROR or EXIT_TRAINER_LOST).
    """
    connection = TrainerConnection(port, timeout_s)
    try:
        return Host(behavior, make_env, connection, log_path=log_path).run()
    finally:
        connection.close()

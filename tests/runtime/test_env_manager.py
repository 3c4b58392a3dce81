"""SubprocessEnvManager._step blocks for its workers instead of spinning, same steps returned."""

from __future__ import annotations

import threading
import time
from queue import Empty, Queue
from types import SimpleNamespace
from unittest.mock import Mock

import pytest
from mlagents.trainers.subprocess_env_manager import (
    EnvironmentCommand,
    EnvironmentResponse,
    SubprocessEnvManager,
)

from mlagents_modelreg.host.fast_transport import FAST_TRANSPORT_VARIABLE
from mlagents_modelreg.runtime import env_manager


class FakeManager:
    """What _step touches of a SubprocessEnvManager.

    Its step queue is a thread queue: the same get(timeout) and get_nowait as ML-Agents'
    multiprocessing queue, without a feeder thread that would make the tests racy.
    """

    def __init__(self, workers: int) -> None:
        self.step_queue: Queue = Queue()
        self.env_workers = [SimpleNamespace(waiting=True) for _ in range(workers)]
        self.queued = 0
        self.restarted: list[EnvironmentResponse] = []

    def _queue_steps(self) -> None:
        self.queued += 1

    def _restart_failed_workers(self, step: EnvironmentResponse) -> None:
        self.restarted.append(step)

    def _postprocess_steps(self, steps: list[EnvironmentResponse]) -> list[EnvironmentResponse]:
        return steps


def _response(worker: int, payload: str) -> EnvironmentResponse:
    return EnvironmentResponse(EnvironmentCommand.STEP, worker, payload)


def test_returns_every_waiting_worker_step_once() -> None:
    manager = FakeManager(workers=3)
    for item in (_response(0, "a"), _response(2, "b"), _response(0, "late")):
        manager.step_queue.put(item)
    steps = env_manager._step(manager)
    assert [(s.worker_id, s.payload) for s in steps] == [(0, "a"), (2, "b")]
    assert [w.waiting for w in manager.env_workers] == [False, True, False]
    assert manager.queued == 1


def test_waits_for_a_step_without_using_the_cpu() -> None:
    manager = FakeManager(workers=1)
    threading.Timer(0.5, manager.step_queue.put, args=(_response(0, "x"),)).start()
    cpu_start, wall_start = time.process_time(), time.monotonic()
    steps = env_manager._step(manager)
    cpu, wall = time.process_time() - cpu_start, time.monotonic() - wall_start
    assert [s.payload for s in steps] == ["x"]
    assert wall >= 0.45
    assert cpu < 0.25 * wall, f"used {cpu:.3f} s of CPU in {wall:.3f} s of waiting"


def test_an_exited_worker_is_restarted_and_its_stale_steps_dropped() -> None:
    manager = FakeManager(workers=2)
    exited = EnvironmentResponse(EnvironmentCommand.ENV_EXITED, 1, RuntimeError("gone"))
    for item in (_response(0, "stale"), exited):
        manager.step_queue.put(item)
    threading.Timer(0.3, manager.step_queue.put, args=(_response(1, "fresh"),)).start()
    steps = env_manager._step(manager)
    assert [(r.cmd, r.worker_id) for r in manager.restarted] == [(exited.cmd, 1)]
    assert [s.payload for s in steps] == ["fresh"]
    assert manager.queued == 2


@pytest.mark.parametrize("switch", ["1", "0"])
def test_install_follows_the_fast_transport_switch(
    switch: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = SubprocessEnvManager._step
    monkeypatch.setattr(SubprocessEnvManager, "_step", original)
    monkeypatch.setenv(FAST_TRANSPORT_VARIABLE, switch)
    env_manager.install()
    expected = env_manager._step if switch == "1" else original
    assert SubprocessEnvManager._step is expected


def _fed_through_get_nowait(manager: FakeManager, responses: list[object]) -> Mock:
    """A step queue as ML-Agents' own tests make it: a Mock whose get_nowait gives `responses`."""
    fed = Mock()
    fed.get_nowait.side_effect = responses
    fed.get.side_effect = AssertionError("blocked on a queue that had steps")
    manager.step_queue = fed  # type: ignore[assignment]
    return fed


@pytest.mark.parametrize("implementation", ["mlagents", "ours"])
def test_steps_fed_through_get_nowait_as_mlagents_tests_do_are_taken_alike(
    implementation: str,
) -> None:
    """ML-Agents' test_step_takes_steps_for_all_non_waiting_envs, on both _step methods."""
    step = env_manager.MLAGENTS_STEP if implementation == "mlagents" else env_manager._step
    manager = FakeManager(workers=3)
    fed = _fed_through_get_nowait(manager, [_response(0, "a"), _response(1, "b"), Empty()])
    steps = step(manager)
    assert [(s.worker_id, s.payload) for s in steps] == [(0, "a"), (1, "b")]
    assert fed.get_nowait.call_count == 3
    fed.get.assert_not_called()


@pytest.mark.parametrize("implementation", ["mlagents", "ours"])
def test_a_crashed_env_fed_through_get_nowait_is_restarted_alike(implementation: str) -> None:
    """ML-Agents' test_crashed_env_restarts pattern: exit, empty, then fresh steps."""
    step = env_manager.MLAGENTS_STEP if implementation == "mlagents" else env_manager._step
    manager = FakeManager(workers=2)
    exited = EnvironmentResponse(EnvironmentCommand.ENV_EXITED, 0, RuntimeError("gone"))
    fed = _fed_through_get_nowait(
        manager, [exited, Empty(), _response(0, "fresh"), _response(1, "too"), Empty()]
    )
    steps = step(manager)
    assert [r.worker_id for r in manager.restarted] == [0]
    assert [s.payload for s in steps] == ["fresh", "too"]
    assert fed.get_nowait.call_count == 5

"""mlagents-learn waits for its environment workers without spinning.

ML-Agents 1.1.0's SubprocessEnvManager._step polls the workers' step queue with get_nowait in
a loop until a step arrives: the trainer's main process runs a core at 100% while it waits.
With the environment worker and the build (here: the host) on the same machine, that core is
taken from them; on a 2-core machine a CartPolePixels step waited 22 ms for the trainer, of
which the environment itself took 6 ms. The replacement below reads the queue as ML-Agents
does (get_nowait until it is empty, so that code and tests that feed the queue through
get_nowait, as ML-Agents' own do, see the same calls) and only when it is empty and no step
has come blocks on it (get with a time-out) instead of asking again at once: the same steps
in the same order, without the spin. MLAGENTS_MODELREG_FAST_TRANSPORT=0 keeps ML-Agents' own.
"""

from __future__ import annotations

from queue import Empty

from mlagents.trainers.env_manager import EnvironmentStep
from mlagents.trainers.subprocess_env_manager import (
    EnvironmentCommand,
    EnvironmentResponse,
    SubprocessEnvManager,
)

from mlagents_modelreg.host.fast_transport import fast_transport_enabled

_WAKE_UP_S = 1.0  # block at most this long at a time (a Ctrl-C is noticed at least this often)


def _step(self: SubprocessEnvManager) -> list[EnvironmentStep]:
    """SubprocessEnvManager._step of ML-Agents 1.1.0, blocking instead of polling."""
    self._queue_steps()
    worker_steps: list[EnvironmentResponse] = []
    step_workers: set[int] = set()
    while not worker_steps:
        try:
            step: EnvironmentResponse = self.step_queue.get_nowait()
        except Empty:
            try:  # nothing there yet: wait for it instead of asking again at once
                step = self.step_queue.get(timeout=_WAKE_UP_S)
            except Empty:
                continue
        while True:
            if step.cmd == EnvironmentCommand.ENV_EXITED:
                # If even one env exits, restart all envs that failed, and start over.
                self._restart_failed_workers(step)
                worker_steps.clear()
                step_workers.clear()
                self._queue_steps()
            elif step.worker_id not in step_workers:
                self.env_workers[step.worker_id].waiting = False
                worker_steps.append(step)
                step_workers.add(step.worker_id)
            try:
                step = self.step_queue.get_nowait()
            except Empty:
                break
    return self._postprocess_steps(worker_steps)


#: ML-Agents' own SubprocessEnvManager._step, as this module found it.
MLAGENTS_STEP = SubprocessEnvManager._step


def install() -> None:
    """Replaces SubprocessEnvManager._step in this process, unless the switch says not to."""
    if fast_transport_enabled():
        SubprocessEnvManager._step = _step  # type: ignore[method-assign]

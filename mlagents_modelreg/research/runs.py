"""Launching mlagents-learn runs from the shipped configs (for the demo and experiments)."""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from traceback import format_exc
from typing import Any, Optional

import yaml

from mlagents_modelreg.paths import CONFIG_DIR, ENV_DIR
from mlagents_modelreg.runtime import children
from mlagents_modelreg.runtime.children import RunsStoppedError, StopRequestedError
from mlagents_modelreg.runtime.folder_lock import RUN_LOCK, live_holder, names_open_file
from mlagents_modelreg.trainers.episode_log import read_episode_returns


@dataclass(frozen=True)
class RunSpec:
    """One mlagents-learn run.

    Attributes:
        config: The trainer config to start from (a file in trainer_configs/).
        env: Launcher name in envs/ (e.g. "3DBall").
        run_id: The run id (results/<run_id>/).
        max_steps: Overrides the config's max_steps of every behaviour.
        seed: `--seed`.
        transfer_from: Overrides `hyperparameters.transfer_from` where the config has one.
        summary_freq: Overrides `summary_freq` (steps between curve points).
        overrides: Further hyperparameter overrides, e.g. {"regularizer_weight": 5.0}.
        stop_after_episodes: Interrupt the run (SIGTERM, saved as Ctrl-C: checkpoint and .onnx are
            written) once the behaviour named like `env` has logged this many episodes in
            its episodes.csv; max_steps still bounds it.
        resume: Continue the run from its checkpoint (`--resume`) instead of starting it
            afresh (`--force`).
        after: The run id of a run that must succeed before this one starts, when both are
            given to the same :func:`run_parallel` (a target after its source).
        launcher: The launcher to start instead of ``envs/<env>``, as a path under envs/
            (e.g. "variants/bicubic/CartPolePixelsV0"): a variant of the environment serving
            the same behaviour `env`.
    """

    config: str
    env: str
    run_id: str
    max_steps: int
    seed: int = 0
    transfer_from: Optional[str] = None
    summary_freq: Optional[int] = None
    overrides: Optional[dict[str, Any]] = None
    stop_after_episodes: Optional[int] = None
    resume: bool = False
    after: Optional[str] = None
    launcher: Optional[str] = None


NOT_STARTED = -2
"""RunResult.returncode of a run that did not start because the run it waits for failed."""

HELD = -3
"""RunResult.returncode of a run not started because another live process holds its folder."""

STOPPED_BEFORE_START = -4
"""RunResult.returncode of a run not started because the runs were stopped (a signal)."""

#: How long a run asked to stop (SIGTERM) may take to save before it is killed.
SAVE_TIMEOUT_S = 900.0


@dataclass(frozen=True)
class RunResult:
    """What a finished run left.

    Attributes:
        spec: The run.
        returncode: mlagents-learn's exit status; :data:`NOT_STARTED` for a run that did not
            start because the run it waits for failed, :data:`HELD` for one whose folder
            another live process holds, :data:`STOPPED_BEFORE_START` for one a stop came
            before.
        wall_seconds: Wall time of the run.
        run_dir: results/<run_id>.
        log_path: mlagents-learn's console output.
        note: Why a run did not start (None for a run that started).
    """

    spec: RunSpec
    returncode: int
    wall_seconds: float
    run_dir: Path
    log_path: Path
    note: Optional[str] = None


def write_config(spec: RunSpec, destination: Path) -> Path:
    """Writes the config of `spec`: the shipped file with the run's overrides applied."""
    config = yaml.safe_load((CONFIG_DIR / spec.config).read_text())
    for behavior in config["behaviors"].values():
        behavior["max_steps"] = spec.max_steps
        if spec.summary_freq is not None:
            behavior["summary_freq"] = spec.summary_freq
        hyperparameters = behavior.setdefault("hyperparameters", {})
        if spec.transfer_from is not None and "transfer_from" in hyperparameters:
            hyperparameters["transfer_from"] = spec.transfer_from
        hyperparameters.update(spec.overrides or {})
    destination.parent.mkdir(parents=True, exist_ok=True)
    destination.write_text(yaml.safe_dump(config, sort_keys=False))
    return destination


def mlagents_learn_command() -> list[str]:
    """mlagents-learn of the running interpreter's environment."""
    return [sys.executable, "-m", "mlagents.trainers.learn"]


#: mlagents-learn's summary line: "<behaviour>. Step: N. Time Elapsed: T s. Mean Reward: R."
_SUMMARY_LINE = re.compile(
    r"\. Step: (\d+)\. Time Elapsed: [0-9.]+ s\. Mean Reward: (-?[0-9]+(?:\.[0-9]+)?)"
)

#: Called with (step, mean return) for each summary line a run prints.
ProgressCallback = Callable[[int, float], None]


def _new_summaries(log_path: Path, offset: int) -> tuple[list[tuple[int, float]], int]:
    """The (step, mean return) summary lines written to the log since `offset`."""
    try:
        with open(log_path, "rb") as log:
            log.seek(offset)
            text = log.read()
    except OSError:
        return [], offset
    complete = text[: text.rfind(b"\n") + 1]
    found = [
        (int(step), float(value))
        for step, value in _SUMMARY_LINE.findall(complete.decode("utf-8", "replace"))
    ]
    return found, offset + len(complete)


def _wait(
    process: subprocess.Popen,
    spec: RunSpec,
    behavior_dir: Path,
    log_path: Path,
    on_progress: Optional[ProgressCallback],
) -> int:
    if spec.stop_after_episodes is None and on_progress is None:
        return process.wait()
    interrupted = False
    offset = log_path.stat().st_size if spec.resume and log_path.exists() else 0
    while True:
        finished = process.poll() is not None
        if on_progress is not None:
            summaries, offset = _new_summaries(log_path, offset)
            for step, value in summaries:
                on_progress(step, value)
        if finished:
            return process.returncode
        if (
            spec.stop_after_episodes is not None
            and not interrupted
            and len(read_episode_returns(str(behavior_dir))) >= spec.stop_after_episodes
        ):
            # Not SIGINT: a process started from a background shell (nohup, `&` in a
            # script) inherits SIGINT ignored, and Python then never raises
            # KeyboardInterrupt for it. This package's plugin turns SIGTERM into the same
            # save-and-exit (mlagents_modelreg.runtime.signals).
            process.send_signal(signal.SIGTERM)
            interrupted = True
        time.sleep(1.0)


def first_free_port(preferred: int, *, tries: int = 10) -> int:
    """The first of `preferred`, `preferred + 1`, ... that nothing on this machine listens on.

    Tested as ML-Agents' own check does (RpcCommunicator.check_port: a bind on localhost with
    SO_REUSEADDR), so that a run started beside another experiment, or beside an
    mlagents-learn on the same ports, moves over instead of failing with
    UnityWorkerInUseException. A port taken between this check and mlagents-learn's bind
    still fails the run (the grid retries it).

    Args:
        preferred: The port to try first.
        tries: How many ports to try: 10 keeps a grid's run inside its own ports
            (:func:`run_parallel` gives runs ports 10 apart).

    Returns:
        A free port.

    Raises:
        RuntimeError: None of the `tries` ports is free.
    """
    for port in range(preferred, min(preferred + tries, 65536)):
        if port_in_use(port):
            continue
        return port
    raise _no_free_port(preferred, tries)


def port_in_use(port: int) -> bool:
    """Whether something on this machine holds `port` (ML-Agents' own bind test)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("localhost", port))
        except OSError:
            return True
        return False


def _no_free_port(preferred: int, tries: int) -> RuntimeError:
    return RuntimeError(
        f"base port: expected a free port in {preferred}-{preferred + tries - 1}, got none "
        "(choose another --base-port)"
    )


#: Where runs of this package, in any process of this machine's user, hold their ports' locks.
PORT_LOCK_DIR = Path(tempfile.gettempdir()) / f"mlagents-modelreg-ports-{os.getuid()}"


def _own_folder(folder: Path) -> Path:
    """`folder`, made private to this user if new; refused if a link or another user's."""
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    status = folder.lstat()
    if stat.S_ISLNK(status.st_mode) or status.st_uid != os.getuid():
        raise RuntimeError(
            f"port locks: expected a folder of this user at {folder}, got "
            + ("a link" if stat.S_ISLNK(status.st_mode) else f"one of user {status.st_uid}")
        )
    return folder


def _lock_file(path: Path) -> Optional[int]:
    """A descriptor holding an exclusive flock on `path`, or None if another holds it.

    A holder removes its file when it lets go, so a lock taken on a file that is no longer at
    `path` (or on one that has since been replaced) guards nothing: it is dropped and taken
    again on what `path` names now.
    """
    flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC
    while True:
        lock = os.open(path, flags, 0o600)
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            if names_open_file(path, lock):
                return lock
        except BlockingIOError:
            os.close(lock)
            return None
        except BaseException:
            os.close(lock)
            raise
        os.close(lock)


def _let_go(path: Path, lock: int) -> None:
    """Removes `path` if it is still the locked file, while locked, then lets go of it.

    A run that opened the file meanwhile sees, once it has the lock, that `path` no longer
    names its file and starts again (:func:`_lock_file`). A file that is no longer this
    lock's (the folder was cleaned out from under a run) is another run's and stays.
    """
    try:
        if names_open_file(path, lock):
            path.unlink()
    except OSError:
        pass  # a file left behind is reused by the next run; the lock must still go
    finally:
        os.close(lock)


@contextlib.contextmanager
def port_reserved(
    preferred: int, *, tries: int = 10, lock_dir: Optional[Path] = None
) -> Iterator[int]:
    """A free port as :func:`first_free_port` finds it, held for this package's other runs.

    The bind probe alone cannot see a port that another run has chosen and its mlagents-learn
    has not bound yet: two grids started in the same second took the same port, and the
    second failed. Each port chosen here is locked (flock on a file in :data:`PORT_LOCK_DIR`)
    until the block exits; runs in other processes and threads skip locked ports. The lock
    goes with the process that holds it, so a killed grid leaves nothing held; a run that lets
    go removes its file (a killed one leaves a small file that the next run reuses). Only
    the base port is locked (a run with `--num-envs` N binds N ports from it; the grid's runs
    are 10 apart).

    Args:
        preferred: The port to try first.
        tries: How many ports to try.
        lock_dir: Where the lock files are (default :data:`PORT_LOCK_DIR`).

    Yields:
        The port, reserved until the block exits.

    Raises:
        RuntimeError: None of the `tries` ports is both unlocked and free, or the lock folder
            is not this user's.
    """
    folder = _own_folder(PORT_LOCK_DIR if lock_dir is None else lock_dir)
    for port in range(preferred, min(preferred + tries, 65536)):
        lock_path = folder / f"{port}.lock"
        lock = _lock_file(lock_path)
        if lock is None:
            continue
        try:
            if port_in_use(port):
                continue
            yield port
            return
        finally:
            _let_go(lock_path, lock)
    raise RuntimeError(
        f"base port: expected a free port in {preferred}-{preferred + tries - 1} that no other"
        " run of this package holds, got none (choose another --base-port)"
    )


def run(
    spec: RunSpec,
    *,
    results_dir: Path,
    base_port: int,
    quiet: bool = True,
    on_progress: Optional[ProgressCallback] = None,
) -> RunResult:
    """Runs mlagents-learn for `spec` and waits for it.

    Args:
        spec: The run.
        results_dir: `--results-dir`.
        base_port: `--base-port`, or the first free port after it that no other run of this
            package holds (:func:`port_reserved`); give parallel runs ports at least 10 apart.
        quiet: Send the console output to a log file only.
        on_progress: Called with (step, mean return) of each summary mlagents-learn prints
            (needs `quiet`: the summaries are read from the log).

    Returns:
        The run's result; a failed run is reported, not raised. A run whose folder another
        live process holds (mlagents_modelreg.runtime.folder_lock) is not started, and nothing of it
        (config, log) is written.
    """
    log_path = results_dir / "logs" / f"{spec.run_id}.log"
    run_dir = results_dir / spec.run_id
    holder = live_holder(run_dir, RUN_LOCK)
    if holder is not None:
        note = f"not started: {holder.describe()} trains it ({run_dir / RUN_LOCK})"
        return RunResult(spec, HELD, 0.0, run_dir, log_path, note)
    if children.stopped_by() is not None:
        return _stopped_before_start(spec, results_dir)
    config_path = write_config(spec, results_dir / "configs" / f"{spec.run_id}.yaml")
    log_path.parent.mkdir(parents=True, exist_ok=True)
    if on_progress is not None and not quiet:
        raise ValueError("on_progress: expected quiet=True (progress is read from the log)")
    with port_reserved(base_port) as port:
        try:
            return _run_on_port(spec, results_dir, port, config_path, log_path, quiet, on_progress)
        except StopRequestedError:
            return _stopped_before_start(spec, results_dir)


def _stopped_before_start(spec: RunSpec, results_dir: Path) -> RunResult:
    log_path = results_dir / "logs" / f"{spec.run_id}.log"
    note = f"not started: stopped by {children.stopped_by()}"
    return RunResult(spec, STOPPED_BEFORE_START, 0.0, results_dir / spec.run_id, log_path, note)


def _stop_and_wait(process: subprocess.Popen) -> None:
    """Asks a run to save and end (SIGTERM), waits for it, kills it if it takes too long."""
    try:
        process.send_signal(signal.SIGTERM)
        process.wait(timeout=SAVE_TIMEOUT_S)
    except (subprocess.TimeoutExpired, KeyboardInterrupt):
        process.kill()
        process.wait(timeout=30)


def _run_on_port(
    spec: RunSpec,
    results_dir: Path,
    base_port: int,
    config_path: Path,
    log_path: Path,
    quiet: bool,
    on_progress: Optional[ProgressCallback],
) -> RunResult:
    command = [
        *mlagents_learn_command(),
        str(config_path),
        f"--env={ENV_DIR / (spec.launcher or spec.env)}",
        f"--run-id={spec.run_id}",
        f"--results-dir={results_dir}",
        f"--seed={spec.seed}",
        f"--base-port={base_port}",
        "--no-graphics",
        "--resume" if spec.resume else "--force",
    ]
    environment = dict(os.environ, MLAGENTS_MODELREG_PYTHON=sys.executable)
    start = time.monotonic()
    with open(log_path, "a" if spec.resume else "w") as log:
        # Its own process group, dying with this process (mlagents_modelreg.runtime.children).
        process = children.start(
            command,
            stdout=log if quiet else None,
            stderr=subprocess.STDOUT if quiet else None,
            env=environment,
        )
        try:
            returncode = _wait(
                process, spec, results_dir / spec.run_id / spec.env, log_path, on_progress
            )
        finally:
            if process.poll() is None:  # an error or Ctrl-C here: the run saves first
                _stop_and_wait(process)  # its port is free before the lock is let go
            children.forget(process)
    return RunResult(
        spec=spec,
        returncode=returncode,
        wall_seconds=time.monotonic() - start,
        run_dir=results_dir / spec.run_id,
        log_path=log_path,
    )


class Schedule:
    """When runs start: in list order, each once the run it waits for (its `after`) succeeded.

    A run waits only for a run of the same list; a run whose `after` failed, or did not start,
    does not start either.
    """

    def __init__(self, specs: Sequence[RunSpec]) -> None:
        """Plans `specs`."""
        index_of = {spec.run_id: index for index, spec in enumerate(specs)}
        self._waits_for = {
            index: index_of[spec.after]
            for index, spec in enumerate(specs)
            if spec.after is not None and spec.after in index_of
        }
        for start in self._waits_for:
            seen, index = {start}, start
            while index in self._waits_for:
                index = self._waits_for[index]
                if index in seen:
                    raise ValueError(
                        f"after: expected a run that does not wait for {specs[start].run_id!r}"
                        f" in turn, got {specs[start].after!r}"
                    )
                seen.add(index)
        self._waiting = list(range(len(specs)))
        self._succeeded: set[int] = set()

    def __bool__(self) -> bool:
        """Whether some run has not started yet."""
        return bool(self._waiting)

    def pop_ready(self) -> Optional[int]:
        """The index of the first run that may start now, taken off the list; None if none."""
        for position, index in enumerate(self._waiting):
            waits_for = self._waits_for.get(index)
            if waits_for is None or waits_for in self._succeeded:
                return self._waiting.pop(position)
        return None

    def end(self, index: int, succeeded: bool) -> list[int]:
        """Records that run `index` ended; returns the waiting runs that now cannot start.

        Those are taken off the list, with the runs that wait for them in turn.
        """
        if succeeded:
            self._succeeded.add(index)
            return []
        blocked: list[int] = []
        failed = [index]
        while failed:
            ended = failed.pop()
            for waiting in [i for i in self._waiting if self._waits_for.get(i) == ended]:
                self._waiting.remove(waiting)
                blocked.append(waiting)
                failed.append(waiting)
        return blocked


#: How the log of a run that did not start because the run it waits for failed ends.
NOT_STARTED_NOTE = "not started: it waits for "


def not_started(spec: RunSpec, failed: RunSpec, results_dir: Path) -> RunResult:
    """The result of `spec`, which did not start because `failed` (the run it waits for) failed."""
    return _noted(
        spec, NOT_STARTED, f"{NOT_STARTED_NOTE}{failed.run_id}, which failed", results_dir
    )


def never_started(spec: RunSpec, results_dir: Path) -> bool:
    """Whether `spec` has no run folder and its log says it did not start (see not_started)."""
    if (results_dir / spec.run_id).exists():
        return False
    log_path = results_dir / "logs" / f"{spec.run_id}.log"
    lines = log_path.read_text().splitlines() if log_path.is_file() else []
    return bool(lines) and lines[-1].startswith(NOT_STARTED_NOTE)


def _noted(spec: RunSpec, returncode: int, note: str, results_dir: Path) -> RunResult:
    """A result of a run that did not run to its end, with `note` appended to its log."""
    log_path = results_dir / "logs" / f"{spec.run_id}.log"
    log_path.parent.mkdir(parents=True, exist_ok=True)
    with log_path.open("a") as log:
        log.write(note + "\n")
    return RunResult(spec, returncode, 0.0, results_dir / spec.run_id, log_path)


def run_parallel(
    specs: list[RunSpec],
    *,
    results_dir: Path,
    base_port: int,
    workers: int = 2,
    on_done: Optional[Callable[[RunResult], None]] = None,
    on_progress: Optional[Callable[[RunSpec, int, float], None]] = None,
    before_start: Optional[Callable[[RunSpec], None]] = None,
) -> list[RunResult]:
    """Runs `specs`, `workers` at a time, each on its own ports (10 apart).

    A run whose `after` names another of `specs` starts once that one succeeded (see
    :class:`Schedule`), so a target starts as soon as its own source is done.

    Args:
        specs: The runs.
        results_dir: `--results-dir` of every run.
        base_port: `--base-port` of the first run.
        workers: How many run at once.
        on_done: Called with each result as its run ends.
        on_progress: Called with (spec, step, mean return) of each summary a run prints.
        before_start: Called with each spec just before it starts.

    Returns:
        The results, in the order of `specs`.

    Raises:
        RunsStoppedError: A stop came (mlagents_modelreg.runtime.children.stop, on SIGTERM or
            Ctrl-C): no run started after it, the running ones were asked to save, and all ended; it
            carries their results (on_done is not called for them).
    """

    def one(index: int, spec: RunSpec) -> RunResult:
        progress = None
        if on_progress is not None:

            def progress(step: int, value: float) -> None:
                on_progress(spec, step, value)

        return run(
            spec, results_dir=results_dir, base_port=base_port + 10 * index, on_progress=progress
        )

    schedule = Schedule(specs)
    results: dict[int, RunResult] = {}

    def ended(index: int, result: RunResult) -> None:
        results[index] = result
        if on_done is not None:
            on_done(result)

    stopped: dict[int, RunResult] = {}
    with ThreadPoolExecutor(max_workers=workers) as pool:
        pending: dict[Future[RunResult], int] = {}
        while schedule or pending:
            while (
                children.stopped_by() is None
                and len(pending) < workers
                and (index := schedule.pop_ready()) is not None
            ):
                if before_start is not None:
                    before_start(specs[index])
                pending[pool.submit(one, index, specs[index])] = index
            if not pending:
                if children.stopped_by() is not None:
                    break
                # unreachable: Schedule refuses runs that wait in a cycle
                raise RuntimeError("run_parallel: runs wait, none can start")
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                index = pending.pop(future)
                try:
                    result = future.result()
                except Exception:  # one run's error must not hide the others' results
                    note = f"the run could not be started or waited for:\n{format_exc()}"
                    result = _noted(specs[index], 1, note, results_dir)
                if children.stopped_by() is not None:
                    if result.returncode != STOPPED_BEFORE_START:
                        stopped[index] = result
                    continue
                ended(index, result)
                for blocked in schedule.end(index, result.returncode == 0):
                    ended(blocked, not_started(specs[blocked], specs[index], results_dir))
    reason = children.stopped_by()
    if reason is not None:
        raise RunsStoppedError(reason, [stopped[i] for i in sorted(stopped)])
    return [results[i] for i in range(len(specs))]

"""Runs of a grid as Ray tasks (`mlagents-modelreg experiment --ray ADDRESS|local`).

:func:`run_parallel_on_ray` has run_parallel's interface (mlagents_modelreg.research.runs), so the
grid runner swaps one for the other. Each run becomes one task (1 CPU) that runs mlagents-learn
with runs.run in a results folder of its own on whichever node Ray picks, and sends the
run's folder, log and config back as a tar archive, unpacked into the grid's results folder
when the task ends. What a run needs goes with it the same way: its own folder when it is
resumed, and for a target the files of its source run that it reads (configuration.yaml, the
behaviour's checkpoint.pt, the time-aligned pairs).

Every node needs this package installed as on the driver (the same checkout, `make install`
and `pip install mlagents-modelreg[ray]`): the tasks start mlagents-learn and the envs/
launchers of the node's own checkout. Ray is optional; only this module imports it.
"""

from __future__ import annotations

import dataclasses
import io
import shutil
import signal
import tarfile
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, Optional

from mlagents_modelreg.research import runs
from mlagents_modelreg.research.runs import RunResult, RunSpec

#: A grid runner's wish for "this machine": a Ray instance started here and stopped after.
LOCAL = "local"
_ALIGNMENT_KEY = "alignment_data"


class RayUnavailableError(Exception):
    """--ray was asked for, and Ray is not installed."""


def _require_ray() -> Any:
    try:
        import ray
    except ImportError as error:
        raise RayUnavailableError(
            "--ray: expected Ray to be installed (pip install 'mlagents-modelreg[ray]'), "
            "got no module named 'ray'"
        ) from error
    return ray


def _pack(root: Path, members: list[Path]) -> bytes:
    """A gzipped tar of `members` (files or folders under root), with paths relative to root."""
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz") as archive:
        for member in members:
            if member.exists():
                archive.add(member, arcname=str(member.relative_to(root)))
    return buffer.getvalue()


def _unpack(archive: bytes, root: Path) -> None:
    with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as opened:
        opened.extractall(root, filter="data")


def _alignment_path(spec: RunSpec) -> Optional[Path]:
    pairs = (spec.overrides or {}).get(_ALIGNMENT_KEY)
    return Path(pairs) if pairs else None


def _inputs(spec: RunSpec, root: Path) -> list[Path]:
    """The files a run reads from the grid's results folder `root` (resolved)."""
    inputs: list[Path] = []
    if spec.resume:
        inputs.append(root / spec.run_id)
    if spec.transfer_from:
        source = root / spec.transfer_from
        inputs.append(source / "configuration.yaml")
        inputs += sorted(source.glob("*/checkpoint.pt"))
    pairs = _alignment_path(spec)
    if pairs is not None and pairs.is_relative_to(root) and not spec.resume:
        inputs.append(pairs)  # a resumed run pre-trained already
    return inputs


def _relocated(spec: RunSpec, root: Path, task_dir: Path) -> RunSpec:
    """The spec with an alignment file of the grid's folder pointed at the task's copy."""
    pairs = _alignment_path(spec)
    if pairs is None or not pairs.is_relative_to(root):
        return spec
    moved = str(task_dir / pairs.relative_to(root))
    return dataclasses.replace(spec, overrides={**(spec.overrides or {}), _ALIGNMENT_KEY: moved})


def connect(address: str) -> Callable[[], None]:
    """Starts (address "local") or joins a Ray cluster; returns what disconnects again.

    Raises:
        RayUnavailableError: Ray is not installed.
    """
    ray = _require_ray()
    if ray.is_initialized():
        return lambda: None
    # ray.init installs its own SIGTERM (and SIGINT) handlers in the driver and leaves them
    # after shutdown; the caller's come back with the disconnect.
    handlers = {number: signal.getsignal(number) for number in (signal.SIGTERM, signal.SIGINT)}
    if address == LOCAL:
        ray.init(include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address=address, log_to_driver=False)

    def disconnect() -> None:
        ray.shutdown()
        if threading.current_thread() is threading.main_thread():
            for number, handler in handlers.items():
                signal.signal(number, handler)

    return disconnect


def run_task(
    spec: RunSpec, inputs: bytes, results_dir: str, base_port: int
) -> tuple[int, float, bytes]:
    """The body of one Ray task: the run in a folder of its own; returns what it left.

    Args:
        spec: The run, as the driver planned it.
        inputs: _pack of the files it reads, relative to the grid's results folder.
        results_dir: The grid's results folder on the driver, resolved (paths under it are
            relocated to the task's folder).
        base_port: mlagents-learn's --base-port.

    Returns:
        (exit status, wall seconds, _pack of the run's folder, log and config).
    """
    task_dir = Path(tempfile.mkdtemp(prefix=f"{spec.run_id}-"))
    try:
        _unpack(inputs, task_dir)
        result = runs.run(
            _relocated(spec, Path(results_dir), task_dir),
            results_dir=task_dir,
            base_port=base_port,
        )
        outputs = [
            task_dir / spec.run_id,
            task_dir / "logs" / f"{spec.run_id}.log",
            task_dir / "configs" / f"{spec.run_id}.yaml",
        ]
        return result.returncode, result.wall_seconds, _pack(task_dir, outputs)
    finally:
        shutil.rmtree(task_dir, ignore_errors=True)


def run_parallel_on_ray(
    specs: list[RunSpec],
    *,
    results_dir: Path,
    base_port: int,
    workers: int = 2,
    on_done: Optional[Callable[[RunResult], None]] = None,
    address: str = LOCAL,
    before_start: Optional[Callable[[RunSpec], None]] = None,
) -> list[RunResult]:
    """Runs `specs` as Ray tasks, at most `workers` at once, and brings their folders back.

    Runs start in the order of :class:`mlagents_modelreg.research.runs.Schedule`, as with
    :func:`mlagents_modelreg.research.runs.run_parallel`: a run waits for the run its `after` names.

    Args:
        specs: The runs.
        results_dir: The grid's results folder: inputs come from it, outputs go to it.
        base_port: --base-port of the first run (each run gets its own, 10 apart, so that
            runs sharing a node do not collide).
        workers: Runs in flight at once.
        on_done: Called with each result as its run ends (and its folder is back).
        address: A Ray cluster's address, or "local" for a Ray instance on this machine;
            an instance already connected (see :func:`connect`) is used as it is.
        before_start: Called with each spec just before its task is submitted.

    Returns:
        The results, in the order of `specs`.
    """
    ray = _require_ray()
    disconnect = connect(address)
    root = results_dir.resolve()
    task = ray.remote(num_cpus=1, max_retries=0)(run_task)
    results: dict[int, RunResult] = {}
    pending: dict[Any, int] = {}
    schedule = runs.Schedule(specs)

    def ended(index: int, result: RunResult) -> None:
        results[index] = result
        if on_done is not None:
            on_done(result)

    try:
        while schedule or pending:
            while len(pending) < workers and (index := schedule.pop_ready()) is not None:
                spec = specs[index]
                if before_start is not None:
                    before_start(spec)
                inputs = _pack(root, _inputs(spec, root))
                reference = task.remote(spec, inputs, str(root), base_port + 10 * index)
                pending[reference] = index
            if not pending:  # unreachable: Schedule refuses runs that wait in a cycle
                raise RuntimeError("run_parallel_on_ray: runs wait, none can start")
            ready, _ = ray.wait(list(pending), num_returns=1)
            index = pending.pop(ready[0])
            spec = specs[index]
            try:
                returncode, seconds, outputs = ray.get(ready[0])
            except ray.exceptions.RayError as error:
                log_path = results_dir / "logs" / f"{spec.run_id}.log"
                log_path.parent.mkdir(parents=True, exist_ok=True)
                log_path.write_text(f"the Ray task of {spec.run_id} failed:\n{error}\n")
                returncode, seconds, outputs = 1, 0.0, b""
            else:
                shutil.rmtree(results_dir / spec.run_id, ignore_errors=True)
                _unpack(outputs, results_dir)
            result = RunResult(
                spec,
                returncode,
                seconds,
                results_dir / spec.run_id,
                results_dir / "logs" / f"{spec.run_id}.log",
            )
            ended(index, result)
            for blocked in schedule.end(index, returncode == 0):
                ended(blocked, runs.not_started(specs[blocked], spec, results_dir))
    finally:
        disconnect()
    return [results[i] for i in range(len(specs))]

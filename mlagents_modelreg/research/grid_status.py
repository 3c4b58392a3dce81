"""Where each run of a grid stands, read from its results folder without starting anything.

`mlagents-modelreg experiment GRID --status` prints one line per run: finished, kept (taken
from ``--keep-runs`` by the next invocation), started and not finished (running now, or
stopped: its last logged step, when its files were last written, and the step of the
checkpoint it would resume from, and the pid and host of the process that trains it now, by
its ``run.lock``), failed (listed in ``failed.txt``) or not started, with the mean return of
its last episodes; and which process runs the grid now (its ``grid.lock``). A grid that
runs for days across machines is checked this way before choosing which runs the next
invocation takes (``--only``).
"""

from __future__ import annotations

import enum
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from mlagents_modelreg.research.experiment import (
    Grid,
    check_folder_holds,
    finished,
    plan_runs,
    read_failed,
)
from mlagents_modelreg.research.kept_runs import is_kept
from mlagents_modelreg.research.run_folder import checkpoint_step, final_step
from mlagents_modelreg.research.runs import RunSpec, never_started
from mlagents_modelreg.runtime.folder_lock import GRID_LOCK, RUN_LOCK, Holder, live_holder
from mlagents_modelreg.trainers.episode_log import read_episode_rows

#: How many of the last episodes the mean return is taken over.
LAST_EPISODES = 10


class RunState(enum.Enum):
    """What an invocation of the grid would do with a run."""

    FINISHED = "finished"
    KEPT = "kept, not in this folder (the next invocation takes it)"
    STARTED = "started, not finished (running, or stopped)"
    FAILED = "failed (in failed.txt)"
    NOT_STARTED = "not started"


@dataclass(frozen=True)
class RunStatus:
    """One run of the grid as its results folder (or its kept copy) holds it.

    Attributes:
        scenario: The scenario's name (its results subfolder).
        spec: The planned run.
        state: Its state.
        steps: The step it ended at (finished or kept), else of its last logged episode
            (None when it logged none).
        episodes: How many episodes it logged.
        last_mean: Mean return of its last LAST_EPISODES episodes (None when none).
        has_checkpoint: A started or failed run has a `checkpoint.pt` to resume from.
        checkpoint_step: The step of its newest saved checkpoint, where one is named.
        idle_seconds: Seconds since a started or failed run last wrote a file.
        kept: A whole copy of the finished run is in the keep folder.
        holder: The live process that trains a started or failed run now (None: none).
    """

    scenario: str
    spec: RunSpec
    state: RunState
    steps: Optional[int]
    episodes: int
    last_mean: Optional[float]
    has_checkpoint: bool
    checkpoint_step: Optional[int]
    idle_seconds: Optional[float]
    kept: bool
    holder: Optional[Holder] = None


def _last_written(folder: Path) -> Optional[float]:
    times = [p.stat().st_mtime for p in folder.rglob("*") if p.is_file()]
    return max(times, default=None)


def _status(
    scenario: str,
    folder: Path,
    spec: RunSpec,
    keep_dir: Optional[Path],
    failed_ids: set[str],
    now: float,
) -> RunStatus:
    run_dir = folder / spec.run_id
    kept_dir = (
        keep_dir
        if keep_dir is not None and is_kept(keep_dir, spec.run_id) and finished(keep_dir, spec)
        else None
    )
    kept = kept_dir is not None
    if finished(folder, spec):
        state = RunState.FINISHED
    elif kept_dir is not None and not run_dir.exists():  # a kept copy only fills a missing one
        state, run_dir = RunState.KEPT, kept_dir / spec.run_id
    elif spec.run_id in failed_ids and not never_started(spec, folder):
        # failed.txt also lists a target that never started because its source failed.
        state = RunState.FAILED
    elif run_dir.exists():
        state = RunState.STARTED
    else:
        state = RunState.NOT_STARTED
    rows = read_episode_rows(str(run_dir / spec.env))
    last = [value for _, value in rows[-LAST_EPISODES:]]
    steps = rows[-1][0] if rows else None
    if state in (RunState.FINISHED, RunState.KEPT):
        steps = final_step(run_dir, spec.env) or steps
    going = state in (RunState.STARTED, RunState.FAILED)
    written = _last_written(run_dir) if going and run_dir.exists() else None
    return RunStatus(
        scenario=scenario,
        spec=spec,
        state=state,
        steps=steps,
        episodes=len(rows),
        last_mean=sum(last) / len(last) if last else None,
        has_checkpoint=going and (run_dir / spec.env / "checkpoint.pt").is_file(),
        checkpoint_step=checkpoint_step(run_dir, spec.env) if going else None,
        idle_seconds=None if written is None else max(0.0, now - written),
        kept=kept,
        holder=live_holder(run_dir, RUN_LOCK) if going and run_dir.is_dir() else None,
    )


def grid_status(
    grid: Grid,
    results_dir: Path,
    keep_runs: Optional[Path] = None,
    *,
    now: Optional[float] = None,
) -> list[RunStatus]:
    """The status of every run the grid plans, sources before targets, per scenario.

    Args:
        grid: The parsed grid.
        results_dir: Its results folder (it need not exist yet).
        keep_runs: The folder given to ``--keep-runs``, if any.
        now: The time the idle seconds count to (default: now).

    Returns:
        One status per planned run.

    Raises:
        GridError: The folder holds the runs of another grid.
    """
    check_folder_holds(results_dir, grid)
    failed_ids = {run_id for run_id, _ in read_failed(results_dir)}
    now = time.time() if now is None else now
    statuses = []
    for plan in grid.scenarios:
        sources, targets = plan_runs(plan)
        keep_dir = keep_runs / plan.name if keep_runs is not None else None
        for spec in sources + targets:
            statuses.append(
                _status(plan.name, results_dir / plan.name, spec, keep_dir, failed_ids, now)
            )
    return statuses


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _line(status: RunStatus, done: set[str], failed: set[str]) -> str:
    spec = status.spec
    if spec.stop_after_episodes is not None:
        progress = f"{status.episodes} of {spec.stop_after_episodes} episodes"
    else:
        progress = f"{status.steps or 0} of {spec.max_steps} steps"
    words = [status.state.value]
    if status.state is RunState.FINISHED and status.kept:
        words.append("kept")
    if status.state is not RunState.NOT_STARTED:
        words.append(progress)
    if status.holder is not None:
        words.append(f"training now: {status.holder.describe()}")
    if status.idle_seconds is not None:
        words.append(f"last written {_duration(status.idle_seconds)} ago")
    if status.has_checkpoint:
        at = "" if status.checkpoint_step is None else f" at step {status.checkpoint_step}"
        words.append(f"resumes from its checkpoint{at}")
    elif status.state in (RunState.STARTED, RunState.FAILED):
        words.append("no checkpoint yet: starts again from zero")
    if status.state in (RunState.STARTED, RunState.FAILED) and status.kept:
        words.append("a kept copy exists, but the run here goes on")
    if status.last_mean is not None:
        shown = min(status.episodes, LAST_EPISODES)
        words.append(f"mean return of the last {shown} episodes {status.last_mean:.1f}")
    if spec.after is not None and spec.after not in done and status.state is RunState.NOT_STARTED:
        words.append(f"waits for {spec.after}" + (", which failed" if spec.after in failed else ""))
    return f"{spec.run_id}: " + "; ".join(words)


def format_status(
    statuses: Sequence[RunStatus], results_dir: Path, keep_runs: Optional[Path] = None
) -> str:
    """The lines `--status` prints.

    Args:
        statuses: What :func:`grid_status` returned (or some of it).
        results_dir: The results folder they were read from.
        keep_runs: The keep folder they were read with, if any.

    Returns:
        Notes on missing folders, one line per run under its scenario, and a count per state.
    """
    lines: list[str] = []
    if not results_dir.is_dir():
        lines.append(f"(no results folder {results_dir}: nothing has run there)")
    if keep_runs is not None and not keep_runs.is_dir():
        lines.append(f"(no kept runs folder {keep_runs}: nothing is kept there)")
    grid_holder = live_holder(results_dir, GRID_LOCK) if results_dir.is_dir() else None
    if grid_holder is not None:
        lines.append(f"(running now: the grid is run by {grid_holder.describe()})")
    done = {s.spec.run_id for s in statuses if s.state in (RunState.FINISHED, RunState.KEPT)}
    failed = {s.spec.run_id for s in statuses if s.state is RunState.FAILED}
    for scenario in dict.fromkeys(s.scenario for s in statuses):
        lines.append(f"{scenario} ({results_dir / scenario}):")
        lines += [f"  {_line(s, done, failed)}" for s in statuses if s.scenario == scenario]
    counts = {state: sum(s.state is state for s in statuses) for state in RunState}
    lines.append(
        f"{counts[RunState.FINISHED] + counts[RunState.KEPT]} of {len(statuses)} runs finished"
        f" ({counts[RunState.KEPT]} of them only kept), {counts[RunState.STARTED]} started and"
        f" not finished, {counts[RunState.FAILED]} failed, {counts[RunState.NOT_STARTED]} not"
        " started"
    )
    return "\n".join(lines)

"""Where each run of a grid stands, read from its results folder without starting anything.

`mlagents-modelreg experiment GRID --status` prints one line per run: finished, kept (taken
from ``--keep-runs`` by the next invocation), started and not finished (running now, or
stopped: its last logged step and the step of the checkpoint it would resume from), failed
(listed in ``failed.txt``) or not started, with the mean return of its last episodes. A grid
that runs for days across machines is checked this way before choosing which runs the next
invocation takes (``--only``).
"""

from __future__ import annotations

import enum
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from mlagents_modelreg.episode_log import read_episode_rows
from mlagents_modelreg.experiment import (
    GRID_COPY,
    Grid,
    GridError,
    finished,
    grid_name_in,
    plan_runs,
)
from mlagents_modelreg.kept_runs import is_kept
from mlagents_modelreg.runs import RunSpec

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
    """One run of the grid as its results folder holds it.

    Attributes:
        scenario: The scenario's name (its results subfolder).
        spec: The planned run.
        state: Its state.
        last_step: The step of its last logged episode (None when none is logged).
        episodes: How many episodes it logged.
        last_mean: Mean return of its last LAST_EPISODES episodes (None when none).
        checkpoint_step: The step of the checkpoint a started or failed run would resume
            from (-1: a checkpoint whose step is not recorded; None: no checkpoint).
        kept: A whole copy of it is in the keep folder.
    """

    scenario: str
    spec: RunSpec
    state: RunState
    last_step: Optional[int]
    episodes: int
    last_mean: Optional[float]
    checkpoint_step: Optional[int]
    kept: bool


def _failed_ids(results_dir: Path) -> set[str]:
    path = results_dir / "failed.txt"
    if not path.is_file():
        return set()
    return {line.split("\t", 1)[0] for line in path.read_text().splitlines() if line}


def _checkpoint_step(run_dir: Path, behavior: str) -> Optional[int]:
    """The step of a run's checkpoint.pt, from ML-Agents' training_status.json where it is."""
    if not (run_dir / behavior / "checkpoint.pt").is_file():
        return None
    try:
        status = json.loads((run_dir / "run_logs" / "training_status.json").read_text())
        return int(status[behavior]["checkpoints"][-1]["steps"])
    except (OSError, ValueError, KeyError, IndexError, TypeError):
        return -1  # written before a kill that left no status, or by another version


def _status(
    scenario: str,
    folder: Path,
    spec: RunSpec,
    keep_dir: Optional[Path],
    failed_ids: set[str],
) -> RunStatus:
    rows = read_episode_rows(str(folder / spec.run_id / spec.env))
    last = [value for _, value in rows[-LAST_EPISODES:]]
    kept = keep_dir is not None and is_kept(keep_dir, spec.run_id)
    checkpoint = _checkpoint_step(folder / spec.run_id, spec.env)
    if finished(folder, spec):
        state = RunState.FINISHED
    elif kept:
        state = RunState.KEPT
        # Its numbers come from the kept copy, which the next invocation restores.
        assert keep_dir is not None
        rows = read_episode_rows(str(keep_dir / spec.run_id / spec.env))
        last = [value for _, value in rows[-LAST_EPISODES:]]
    elif spec.run_id in failed_ids:
        state = RunState.FAILED
    elif rows or checkpoint is not None:
        state = RunState.STARTED
    else:
        state = RunState.NOT_STARTED
    return RunStatus(
        scenario=scenario,
        spec=spec,
        state=state,
        last_step=rows[-1][0] if rows else None,
        episodes=len(rows),
        last_mean=sum(last) / len(last) if last else None,
        checkpoint_step=checkpoint if state in (RunState.STARTED, RunState.FAILED) else None,
        kept=kept,
    )


def grid_status(grid: Grid, results_dir: Path, keep_runs: Optional[Path] = None) -> list[RunStatus]:
    """The status of every run the grid plans, sources before targets, per scenario.

    Args:
        grid: The parsed grid.
        results_dir: Its results folder (it need not exist yet).
        keep_runs: The folder given to ``--keep-runs``, if any.

    Raises:
        GridError: The folder holds the runs of another grid.
    """
    other = grid_name_in(results_dir)
    if other is not None and other != grid.name:
        raise GridError(
            f"{results_dir}: holds the runs of grid {other!r}, not {grid.name!r}"
            f" ({results_dir / GRID_COPY})"
        )
    failed_ids = _failed_ids(results_dir)
    statuses = []
    for plan in grid.scenarios:
        sources, targets = plan_runs(plan)
        keep_dir = keep_runs / plan.name if keep_runs is not None else None
        for spec in sources + targets:
            statuses.append(_status(plan.name, results_dir / plan.name, spec, keep_dir, failed_ids))
    return statuses


def _line(status: RunStatus) -> str:
    spec = status.spec
    if spec.stop_after_episodes is not None:
        progress = f"{status.episodes} of {spec.stop_after_episodes} episodes"
    elif status.last_step is None:
        progress = f"0 of {spec.max_steps} steps"
    else:
        progress = f"{status.last_step} of {spec.max_steps} steps"
    words = [status.state.value]
    if status.state is RunState.FINISHED and status.kept:
        words.append("kept")
    if status.state is not RunState.NOT_STARTED or status.last_step is not None:
        words.append(progress)
    if status.checkpoint_step is not None:
        at = "" if status.checkpoint_step < 0 else f" at step {status.checkpoint_step}"
        words.append(f"resumes from its checkpoint{at}")
    elif status.state in (RunState.STARTED, RunState.FAILED):
        words.append("no checkpoint yet (a stop by SIGTERM or Ctrl-C writes one)")
    if status.last_mean is not None:
        words.append(
            f"mean return of the last {min(status.episodes, LAST_EPISODES)} episodes"
            f" {status.last_mean:.1f}"
        )
    if spec.after is not None and status.state is RunState.NOT_STARTED:
        words.append(f"after {spec.after}")
    return f"{spec.run_id}: " + "; ".join(words)


def format_status(statuses: Sequence[RunStatus], results_dir: Path) -> str:
    """The lines `--status` prints: one per run, per scenario, and a count of each state."""
    lines: list[str] = []
    for scenario in dict.fromkeys(s.scenario for s in statuses):
        lines.append(f"{scenario} ({results_dir / scenario}):")
        lines += [f"  {_line(s)}" for s in statuses if s.scenario == scenario]
    counts = {state: sum(s.state is state for s in statuses) for state in RunState}
    lines.append(
        f"{counts[RunState.FINISHED] + counts[RunState.KEPT]} of {len(statuses)} runs finished"
        f" ({counts[RunState.KEPT]} of them only kept), {counts[RunState.STARTED]} started and"
        f" not finished, {counts[RunState.FAILED]} failed, {counts[RunState.NOT_STARTED]} not"
        " started"
    )
    return "\n".join(lines)

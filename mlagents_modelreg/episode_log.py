"""The per-episode returns of a run, `<behaviour folder>/episodes.csv` (no ML-Agents import)."""

from __future__ import annotations

import os
from typing import TextIO

from mlagents_modelreg.atomic_write import replaced_atomically

#: The file's name in the behaviour's folder.
EPISODES_FILE = "episodes.csv"


class EpisodeLog:
    """Appends one row per finished episode to `<behaviour folder>/episodes.csv`.

    TensorBoard's 'Environment/Cumulative Reward' averages the episodes of each summary
    period; comparing methods "after N episodes", as the paper does for CartPole, needs the
    episodes themselves. Rows are `step,return`.

    Args:
        artifact_path: The trainer's `results/<run-id>/<behaviour>` folder.
        resume: Append to the file of the run being resumed; otherwise (a new run, also
            with --force over an old one) start a new file.
    """

    def __init__(self, artifact_path: str, *, resume: bool) -> None:
        self.path = os.path.join(artifact_path, EPISODES_FILE)
        self._file: TextIO | None = None
        if not resume and os.path.exists(self.path):
            os.remove(self.path)

    def record(self, step: int, episode_return: float) -> None:
        """Writes one episode."""
        if self._file is None:
            os.makedirs(os.path.dirname(self.path), exist_ok=True)
            is_new = not os.path.exists(self.path)
            self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - kept open
            if is_new:
                self._file.write("step,return\n")
        self._file.write(f"{step},{episode_return:.6g}\n")
        self._file.flush()

    def forget_after(self, step: int) -> int:
        """Drops the episodes logged after `step`, the step a resumed run goes on from.

        A run stopped without a save (SIGKILL, a machine that went away) logged episodes
        after its last checkpoint; resumed from that checkpoint it plays those steps again,
        and the file would hold two histories, the second starting below the first's end.
        Call before the first `record` of a resumed run.

        Returns:
            How many episodes were dropped (0 after a stop that saved).
        """
        if not os.path.exists(self.path):
            return 0
        with open(self.path, encoding="utf-8") as file:
            lines = file.readlines()
        kept = [line for line in lines if not (_step_of(line) > step)]
        if len(kept) < len(lines):
            with replaced_atomically(self.path) as file:
                file.write("".join(kept).encode("utf-8"))
        return len(lines) - len(kept)


def _step_of(line: str) -> int:
    """The step of a row of episodes.csv; -1 for the header or a line that is no row."""
    step = line.partition(",")[0].strip()
    return int(step) if step.isdigit() else -1


def read_episode_returns(behavior_dir: str) -> list[float]:
    """The returns of a run's episodes in the order they ended (empty if none logged).

    Steps only grow within a run and its resumptions (a resumed run first forgets the
    episodes after its checkpoint, EpisodeLog.forget_after); if the file still holds an older
    run (written before new runs started new files), only the rows after the last drop in
    step are returned.
    """
    path = os.path.join(behavior_dir, EPISODES_FILE)
    if not os.path.exists(path):
        return []
    rows: list[tuple[int, float]] = []
    with open(path, encoding="utf-8") as file:
        for line in file:
            step = _step_of(line)
            if step >= 0:
                if rows and step < rows[-1][0]:
                    rows = []
                rows.append((step, float(line.partition(",")[2])))
    return [value for _, value in rows]

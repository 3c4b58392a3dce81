"""The per-episode returns of a run, `<behaviour folder>/episodes.csv` (no ML-Agents import)."""

from __future__ import annotations

import os
from typing import TextIO

from mlagents_modelreg.trainers.atomic_write import replaced_atomically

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
            if os.path.islink(self.path):  # planted: replaced by our file, never written through
                os.unlink(self.path)
            is_new = not os.path.exists(self.path)
            flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC
            self._file = os.fdopen(os.open(self.path, flags, 0o644), "a", encoding="utf-8")
            if is_new:
                self._file.write("step,return\n")
        self._file.write(f"{step},{episode_return:.6g}\n")
        self._file.flush()

    def forget_after(self, step: int) -> int:
        """Drops the episodes logged after `step`, the step a resumed run goes on from.

        A run stopped without a save (SIGKILL, a machine that went away) logged episodes
        after its last checkpoint; resumed from that checkpoint it plays those steps again,
        and the file would hold two histories, the second starting below the first's end.
        A last line cut off by the kill is dropped too. Only before this log's first
        `record` (later the file is open for appending and is left alone).

        Returns:
            How many rows were dropped (0 after a stop that saved).
        """
        if self._file is not None or not os.path.exists(self.path):
            return 0
        with open(self.path, encoding="utf-8") as file:
            lines = file.readlines()
        kept = [line for line in lines if line.endswith("\n") and not _logged_after(line, step)]
        if len(kept) < len(lines):
            with replaced_atomically(self.path) as file:
                file.write("".join(kept).encode("utf-8"))
        return len(lines) - len(kept)


def _row(line: str) -> tuple[int, float] | None:
    """(step, return) of a line of episodes.csv; None for the header or a line cut off."""
    step, _, value = line.strip().partition(",")
    if not step.isdigit():
        return None
    try:
        return int(step), float(value)
    except ValueError:
        return None


def _logged_after(line: str, step: int) -> bool:
    row = _row(line)
    return row is not None and row[0] > step


def read_episode_returns(behavior_dir: str) -> list[float]:
    """The returns of a run's episodes in the order they ended (empty if none logged).

    The returns of :func:`read_episode_rows`.
    """
    return [value for _, value in read_episode_rows(behavior_dir)]


def read_episode_rows(behavior_dir: str) -> list[tuple[int, float]]:
    """(step, return) of a run's episodes in the order they ended (empty if none logged).

    Steps only grow within a run and its resumptions (a resumed run first forgets the
    episodes after its checkpoint, EpisodeLog.forget_after); if the file still holds an older
    run (written before new runs started new files), only the rows after the last drop in
    step are returned. A last line without its newline (cut off, or being written) is left
    out.
    """
    path = os.path.join(behavior_dir, EPISODES_FILE)
    if not os.path.exists(path):
        return []
    rows: list[tuple[int, float]] = []
    with open(path, encoding="utf-8") as file:
        for line in file:
            row = _row(line) if line.endswith("\n") else None
            if row is not None:
                if rows and row[0] < rows[-1][0]:
                    rows = []
                rows.append(row)
    return rows


def episode_file_problems(behavior_dir: str) -> list[str]:
    """What in a run's episodes.csv cannot be read: one line per bad line, where and why.

    The header, a last line without its newline (cut off, or being written) and a missing
    file are not problems; :func:`read_episode_rows` leaves a bad line out without a word.
    """
    path = os.path.join(behavior_dir, EPISODES_FILE)
    try:
        with open(path, "rb") as file:
            raw = file.read()
    except FileNotFoundError:
        return []
    except OSError as error:
        return [f"{path}: cannot be read ({error.strerror or error})"]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        return [f"{path}: expected UTF-8 text, got byte {raw[error.start]:#x} at {error.start}"]
    problems = []
    lines = text.splitlines(keepends=True)
    for number, line in enumerate(lines, start=1):
        if number == 1 and line.strip() == "step,return":
            continue
        if line.endswith("\n") and _row(line) is None:
            problems.append(
                f"{path}:{number}: expected 'step,return' (an integer and a number), got"
                f" {line.rstrip()[:60]!r}"
            )
    return problems

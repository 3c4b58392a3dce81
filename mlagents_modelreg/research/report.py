"""`mlagents-modelreg report`: the learning curves of a results folder, compared over seeds.

Reads every run under a results folder (mlagents-learn's ``--results-dir``): the TensorBoard
return ("Environment/Cumulative Reward" at each summary), or with ``by_episode`` each
episode's return from episodes.csv. Runs are grouped by their run id without its seed suffix
(``3DBallHard-transfer-s0`` and ``-s1`` form the group ``3DBallHard-transfer``). Writes:

- ``curves.csv``: every run's curve (group, seed, run id, x, return);
- ``summary.md``: per group, the return at fixed budgets, the mean return over training (the
  area under the curve divided by its length), the steps to a threshold, each as the mean and
  95% Student-t interval over seeds (a group of one seed gets no interval), a one-sided
  Mann-Whitney test of each group against the baseline group (``...-single`` unless told),
  and the ratio of each group's mean to the baseline's (a ratio is free of the return's
  scale, not of an offset: where the paper measures returns otherwise, e.g. on test
  episodes, its ratios are a rough comparison, its absolute values none);
- ``curves.png``: mean and shaded 95% interval per group, sources dashed, as the paper's
  figures.

A file that cannot be read (a corrupt TensorBoard event file, a bad line of episodes.csv or
of a curve file, a folder that cannot be listed) is named with why, per run, through `warn`,
and the summary says how many runs each group holds of those found; with `strict` the
report is refused instead (nothing written).
"""

from __future__ import annotations

import collections
import csv
import fnmatch
import functools
import math
import re
import statistics
import sys
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

from mlagents_modelreg.research.curves import event_file_problem, read_curve
from mlagents_modelreg.research.seed_stats import (
    mean_interval,
    rank_test_greater,
    rank_test_two_sided,
    smallest_rank_test_p,
)
from mlagents_modelreg.trainers.episode_log import (
    EPISODES_FILE,
    episode_file_problems,
    read_episode_returns,
)

_SEED_SUFFIX = re.compile(r"^(?P<group>.+?)[-_](?:s|seed)(?P<seed>\d+)$")
EPISODE_WINDOW = 10  # per-episode returns are read as the mean of the last 10 episodes


@dataclass(frozen=True)
class RunCurve:
    """One run's learning curve.

    Attributes:
        run_id: The run id (with the behaviour's name where a run has several).
        group: The run id without its seed suffix.
        seed: The seed from the suffix, or None.
        xs: Steps, or episode numbers from 1.
        ys: Returns.
    """

    run_id: str
    group: str
    seed: Optional[int]
    xs: tuple[int, ...]
    ys: tuple[float, ...]


@dataclass(frozen=True)
class Unreadable:
    """A file of a run that could not be read (whole).

    Attributes:
        run_id: The run (with the behaviour's name where a run has several).
        group: The run's group.
        reason: The file and what is wrong with it (with its line or byte).
        counts: Whether data was lost: False for an event file whose last record only is cut
            off (a run killed while writing it; the summaries before it are read), which
            `strict` lets pass.
    """

    run_id: str
    group: str
    reason: str
    counts: bool = True

    def line(self) -> str:
        """`warning: RUN: FILE: what is wrong`."""
        return f"warning: {self.run_id}: {self.reason}"


class ReportOptionError(ValueError):
    """An option of :func:`report` that cannot be used, named in the message."""


class UnreadableDataError(Exception):
    """With `strict`: files of the results folder could not be read; nothing was written."""


class UnknownGroupsError(ReportOptionError):
    """Groups asked for that a results folder does not hold."""


def split_run_id(run_id: str) -> tuple[str, Optional[int]]:
    """(group, seed) of a run id: ``Env-method-s3`` -> (``Env-method``, 3)."""
    match = _SEED_SUFFIX.match(run_id)
    if match is None:
        return run_id, None
    return match["group"], int(match["seed"])


def _behavior_dirs(run_dir: Path) -> list[Path]:
    return sorted(
        d
        for d in run_dir.iterdir()
        if d.is_dir() and (any(d.glob("events.out.tfevents.*")) or (d / EPISODES_FILE).is_file())
    )


def _read_problems(behavior: Path, by_episode: bool) -> list[tuple[str, bool]]:
    """(what is wrong, whether data was lost) for each bad file of a behaviour folder."""
    if by_episode:
        return [(problem, True) for problem in episode_file_problems(str(behavior))]
    found = []
    for path in sorted(behavior.glob("events.out.tfevents.*")):
        problem = event_file_problem(str(path))
        if problem is not None:
            found.append((f"{path}: {problem.reason}", not problem.cut_off))
    return found


#: The header of a curve file (`<run id>.csv`), by_episode first.
CURVE_FILE_HEADERS = {True: ["episodes", "return"], False: ["steps", "return"]}


class CurveConflictError(Exception):
    """A curve file already holds something other than the start of the curve to write."""


def _written_points(path: Path, by_episode: bool) -> Optional[list[tuple[int, float]]]:
    """The (x, return) rows of a curve file, None if it is not one of this unit."""
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
        if not rows or rows[0] != CURVE_FILE_HEADERS[by_episode]:
            return None
        return [(int(row[0]), float(row[1])) for row in rows[1:]]
    except (OSError, UnicodeDecodeError, csv.Error, ValueError, IndexError):
        return None


def write_curve_file(
    path: Path, curve: RunCurve, *, by_episode: bool, replace_other: bool = False
) -> None:
    """Writes one run's curve as `<unit>,return` rows (small enough to commit).

    A file that already holds the start of this curve is extended; any other file there (a
    run of the same id trained again, e.g. a committed result beside a rerun, or a file that
    is not a curve of this unit) is left as it is unless `replace_other`.

    Raises:
        CurveConflictError: `path` holds something else, naming the first point that differs.
    """
    if not replace_other and path.exists():
        written = _written_points(path, by_episode)
        new = list(zip(curve.xs, curve.ys, strict=True))
        expected = f"{path}: expected no file or the start of run {curve.run_id}'s curve, got"
        if written is None:
            unit = CURVE_FILE_HEADERS[by_episode][0]
            raise CurveConflictError(
                f"{expected} a file that is not a curve by {unit}: left as it is; give another "
                "curves folder, or move the file away"
            )
        if new[: len(written)] != written:
            differs = next(
                (i for i, pair in enumerate(zip(written, new, strict=False)) if pair[0] != pair[1]),
                min(len(written), len(new)),
            )
            shown = written[differs] if differs < len(written) else "nothing"
            raise CurveConflictError(
                f"{expected} another curve ({len(written)} points; point {differs + 1} is "
                f"{shown}, this run has {new[differs] if differs < len(new) else 'nothing'}): "
                "left as it is; give another curves folder, or move the file away to replace it"
            )
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(CURVE_FILE_HEADERS[by_episode])
        writer.writerows(zip(curve.xs, curve.ys, strict=True))


def _curve_files(
    folder: Path, *, by_episode: bool, problems: Optional[list[Unreadable]] = None
) -> list[RunCurve]:
    """The curves of `<run id>.csv` files with the unit asked for (others are left alone).

    A file with the header asked for but a bad row is left out and added to `problems`,
    naming its line.
    """
    curves = []
    for path in sorted(folder.glob("*.csv")):
        group, seed = split_run_id(path.stem)
        try:
            with path.open(newline="", encoding="utf-8") as handle:
                rows = list(csv.reader(handle))
        except (OSError, UnicodeDecodeError, csv.Error) as error:
            if problems is not None:
                problems.append(Unreadable(path.stem, group, f"{path}: cannot be read ({error})"))
            continue
        if not rows or rows[0] != CURVE_FILE_HEADERS[by_episode] or len(rows) < 2:
            continue
        try:
            xs = tuple(int(row[0]) for row in rows[1:])
            ys = tuple(float(row[1]) for row in rows[1:])
        except (ValueError, IndexError):
            number, row = next(
                (n, row) for n, row in enumerate(rows[1:], start=2) if not _curve_row(row)
            )
            if problems is not None:
                unit = CURVE_FILE_HEADERS[by_episode][0]
                problems.append(
                    Unreadable(
                        path.stem,
                        group,
                        f"{path}:{number}: expected '{unit},return' (an integer and a number),"
                        f" got {','.join(row)[:60]!r}",
                    )
                )
            continue
        curves.append(RunCurve(path.stem, group, seed, xs, ys))
    return curves


def _curve_row(row: list[str]) -> bool:
    """Whether a curve file's row is `integer,number`."""
    try:
        int(row[0])
        float(row[1])
    except (ValueError, IndexError):
        return False
    return len(row) == 2


def read_run(
    run_dir: Path, *, by_episode: bool = False, problems: Optional[list[Unreadable]] = None
) -> list[RunCurve]:
    """The curves of one run folder, one per behaviour with data (none yet: empty).

    Args:
        run_dir: The run folder.
        by_episode: Read episodes.csv instead of the TensorBoard event files.
        problems: Where each file that could not be read (whole) is added; a behaviour with
            such a file is left out when data was lost, since its curve would be cut short.
    """
    curves = []
    group, seed = split_run_id(run_dir.name)
    try:
        behaviors = _behavior_dirs(run_dir)
    except OSError as error:
        if problems is not None:
            problems.append(
                Unreadable(run_dir.name, group, f"{run_dir}: cannot be listed ({error})")
            )
        return []
    for behavior in behaviors:
        run_id = run_dir.name if len(behaviors) == 1 else f"{run_dir.name}/{behavior.name}"
        behavior_group = f"{group}/{behavior.name}" if len(behaviors) > 1 else group
        found = _read_problems(behavior, by_episode)
        if problems is not None:
            problems += [Unreadable(run_id, behavior_group, why, lost) for why, lost in found]
        if any(lost for _, lost in found):
            continue
        try:
            if by_episode:
                ys = read_episode_returns(str(behavior))
                xs = list(range(1, len(ys) + 1))
            else:
                curve = read_curve(str(behavior))
                xs, ys = list(curve.steps), list(curve.values)
        except (OSError, ValueError) as error:  # UnicodeDecodeError is a ValueError
            if problems is not None:
                problems.append(
                    Unreadable(run_id, behavior_group, f"{behavior}: cannot be read ({error})")
                )
            continue
        if ys:
            curves.append(RunCurve(run_id, behavior_group, seed, tuple(xs), tuple(ys)))
    return curves


def discover(
    results_dir: Path, *, by_episode: bool = False, problems: Optional[list[Unreadable]] = None
) -> list[RunCurve]:
    """Every run's curve under a results folder (runs with no data yet are left out).

    Besides run folders, `<run id>.csv` curve files in the folder itself are read (as
    write_curve_file writes them, e.g. the committed curves under docs/results/); a run found
    both ways is read from its folder. Files that cannot be read are added to `problems`
    (see :func:`read_run`).
    """
    curves = [
        curve
        for run_dir in sorted(p for p in results_dir.iterdir() if p.is_dir())
        for curve in read_run(run_dir, by_episode=by_episode, problems=problems)
    ]
    found = {curve.run_id for curve in curves}
    curves += [
        c
        for c in _curve_files(results_dir, by_episode=by_episode, problems=problems)
        if c.run_id not in found
    ]
    return sorted(curves, key=lambda c: (c.group, c.seed if c.seed is not None else -1))


def value_at(curve: RunCurve, x: int, by_episode: bool) -> float:
    """The return at x: the last summary at or before x, or the mean of the 10 episodes to x.

    NaN where the curve has no value yet, and past its end by more than its last summary
    interval: a run still going (or stopped) has no return at budgets it has not reached.
    """
    if by_episode:
        window = [
            y for xi, y in zip(curve.xs, curve.ys, strict=True) if x - EPISODE_WINDOW < xi <= x
        ]
        return statistics.mean(window) if len(window) == EPISODE_WINDOW else math.nan
    earlier = [y for xi, y in zip(curve.xs, curve.ys, strict=True) if xi <= x]
    if not earlier or x > curve.xs[-1] + _last_interval(curve):
        return math.nan
    return earlier[-1]


def _last_interval(curve: RunCurve) -> int:
    return curve.xs[-1] - curve.xs[-2] if len(curve.xs) > 1 else 0


def _ended_short(curve: RunCurve, horizon: int) -> bool:
    """Whether a curve ends more than its last summary interval before `horizon`."""
    return curve.xs[-1] + _last_interval(curve) < horizon


def mean_over_training(curve: RunCurve) -> float:
    """The mean of the curve's returns (the area under it over its length)."""
    return statistics.mean(curve.ys)


def steps_to(curve: RunCurve, threshold: float, by_episode: bool) -> float:
    """The first x at which the return reaches threshold (nan if it never does)."""
    for x in curve.xs:
        value = value_at(curve, x, by_episode)
        if not math.isnan(value) and value >= threshold:
            return float(x)
    return math.nan


def mean_over_first(curve: RunCurve, last_x: float) -> float:
    """The mean return of the curve's points up to `last_x` (the jump start; nan if none)."""
    early = [y for x, y in zip(curve.xs, curve.ys, strict=True) if x <= last_x]
    return statistics.mean(early) if early else math.nan


def _groups(curves: Sequence[RunCurve]) -> dict[str, list[RunCurve]]:
    groups: dict[str, list[RunCurve]] = {}
    for curve in curves:
        groups.setdefault(curve.group, []).append(curve)
    return groups


def default_baseline(groups: Sequence[str]) -> Optional[str]:
    """The group whose method is ``single`` (the paper's from-scratch baseline), if one."""
    singles = [g for g in groups if g.rsplit("-", 1)[-1] == "single" or g == "single"]
    return singles[0] if len(singles) == 1 else None


def summarize(
    curves: Sequence[RunCurve],
    at: Sequence[int],
    *,
    by_episode: bool = False,
    threshold: Optional[float] = None,
    baseline: Optional[str] = None,
    left_out: Optional[Mapping[str, Sequence[str]]] = None,
    early: Optional[float] = None,
    two_sided: bool = False,
) -> str:
    """The markdown summary (see the module docstring).

    `left_out` gives, per group, the runs found but not read (their files could not be
    read): the seeds column then says how many of the runs found the group holds
    (``2 of 3``), and a group with none read gets a row of n/a. `early` (a fraction of the
    longest target run) adds the mean return over that first part of training, the jump
    start. `two_sided` adds a two-sided rank test against the baseline.
    """
    left_out = {group: list(runs) for group, runs in (left_out or {}).items() if runs}
    groups = _groups(curves)
    for group in sorted(set(left_out) - set(groups)):
        groups[group] = []
    baseline = baseline or default_baseline(list(groups))
    unit = "episodes" if by_episode else "steps"
    metrics: dict[str, dict[str, list[float]]] = {}
    # The area under a shorter curve is not comparable: a target run still going (or
    # stopped) gets no mean over training while another target has gone further.
    horizon = max((c.xs[-1] for c in curves if "source" not in c.group), default=0)
    for group, runs in groups.items():
        metrics[group] = {f"@{x} {unit}": [value_at(r, x, by_episode) for r in runs] for x in at}
        metrics[group]["mean over training"] = [
            math.nan
            if "source" not in group and _ended_short(r, horizon)
            else mean_over_training(r)
            for r in runs
        ]
        if early is not None:
            metrics[group][f"mean over the first {early:.0%}"] = [
                mean_over_first(r, early * horizon) for r in runs
            ]
        if threshold is not None:
            metrics[group][f"{unit} to {threshold:g}"] = [
                steps_to(r, threshold, by_episode) for r in runs
            ]
    columns = list(next(iter(metrics.values()))) if metrics else []
    how = (
        f"mean of the {EPISODE_WINDOW} episodes up to the episode (episodes.csv)"
        if by_episode
        else "TensorBoard 'Environment/Cumulative Reward', last summary at or before the step"
    )
    lines = [
        f"Return: {how}. Mean [95% interval] over seeds; n = seeds with a value (none past"
        " a run's end; no mean over training for a target run shorter than the longest).",
        "",
        "| group | seeds | " + " | ".join(columns) + " |",
        "|---|---|" + "---|" * len(columns),
    ]
    for group, values in metrics.items():
        cells = [str(mean_interval(values[c])) for c in columns]
        held = len(groups[group])
        count = f"{held} of {held + len(left_out[group])}" if group in left_out else str(held)
        lines.append(f"| {group} | {count} | " + " | ".join(cells) + " |")
    if left_out:
        lines += [
            "",
            "Left out, their files could not be read (see the report's warnings): "
            + "; ".join(f"{group}: {', '.join(runs)}" for group, runs in sorted(left_out.items()))
            + ".",
        ]
    if baseline in metrics:
        compared = [c for c in columns if " to " not in c]
        lines += _against_baseline(
            f"One-sided Mann-Whitney U test, group > {baseline} (p-value; (>= x): the smallest"
            " p-value these seeds' values allow, shown where it is 0.05 or more, so that the"
            " test cannot go below 0.05):",
            metrics,
            baseline,
            compared,
            _rank_test_cell,
        )
        if two_sided:
            lines += _against_baseline(
                f"Two-sided Mann-Whitney U test, group differs from {baseline} (p-value):",
                metrics,
                baseline,
                compared,
                lambda treated, reference: f"{rank_test_two_sided(treated, reference):.3f}",
            )
        reaching = [c for c in columns if " to " in c]
        if reaching:
            lines += _against_baseline(
                f"One-sided Mann-Whitney U test, group reaches {threshold:g} in fewer {unit} "
                f"than {baseline} (p-value; a run that never reaches it counts as slower than "
                "every run that does):",
                metrics,
                baseline,
                reaching,
                functools.partial(_fewer_cell, never=float(horizon) + 1.0),
            )
        lines += _against_baseline(
            f"Ratio of the group's mean to {baseline}'s mean (n/a where {baseline}'s mean is"
            " not positive or either has no value):",
            metrics,
            baseline,
            compared,
            _ratio_cell,
        )
    lines += ["", "Per seed:", "", "| group | seed | " + " | ".join(columns) + " |"]
    lines.append("|---|---|" + "---|" * len(columns))
    for group, runs in groups.items():
        for index, run in enumerate(runs):
            cells = [_value_cell(metrics[group][c][index]) for c in columns]
            lines.append(f"| {group} | {run.seed} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _value_cell(value: float) -> str:
    """One seed's value; n/a past its run's end (or where it has none), as in the other tables."""
    return "n/a" if math.isnan(value) else f"{value:.1f}"


def _rank_test_cell(treated: list[float], baseline: list[float]) -> str:
    cell = f"{rank_test_greater(treated, baseline):.3f}"
    smallest = smallest_rank_test_p(treated, baseline)
    return f"{cell} (>= {smallest:.3f})" if smallest >= 0.05 else cell


def _fewer_cell(treated: list[float], baseline: list[float], *, never: float) -> str:
    """The rank test that `treated` reaches the threshold sooner; nan (never) is `never`."""

    def reached(values: list[float]) -> list[float]:
        return [-(never if math.isnan(v) else v) for v in values]

    return _rank_test_cell(reached(treated), reached(baseline))


def _against_baseline(
    title: str,
    metrics: dict[str, dict[str, list[float]]],
    baseline: str,
    columns: Sequence[str],
    cell: Callable[[list[float], list[float]], str],
) -> list[str]:
    """A table with a row per target group: `cell(group's values, baseline's)` per column."""
    lines = ["", title, "", "| group | " + " | ".join(columns) + " |"]
    lines.append("|---|" + "---|" * len(columns))
    for group, values in metrics.items():
        if group != baseline and "source" not in group:
            cells = [cell(values[c], metrics[baseline][c]) for c in columns]
            lines.append(f"| {group} | " + " | ".join(cells) + " |")
    return lines


def _ratio_cell(treated: Sequence[float], baseline: Sequence[float]) -> str:
    """The ratio of the two means (free of the return's scale, not of an offset)."""
    treated_mean, baseline_mean = mean_interval(treated).mean, mean_interval(baseline).mean
    if math.isnan(treated_mean) or math.isnan(baseline_mean) or baseline_mean <= 0:
        return "n/a"
    return f"{treated_mean / baseline_mean:.2f}"


def write_csv(curves: Sequence[RunCurve], path: Path, *, by_episode: bool = False) -> None:
    """Every run's curve, one row per point."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["group", "seed", "run_id", "episode" if by_episode else "step", "return"])
        for curve in curves:
            for x, y in zip(curve.xs, curve.ys, strict=True):
                writer.writerow([curve.group, curve.seed, curve.run_id, x, y])


#: Weight of the exponential smoothing in the second panel of per-episode plots; the paper
#: smooths its CartPole figure but gives no weight, so this one is ours.
SMOOTHING_WEIGHT = 0.6


def smoothed(values: Sequence[float], weight: float = SMOOTHING_WEIGHT) -> list[float]:
    """Exponential smoothing as TensorBoard's: s_0 = v_0, s_t = w s_(t-1) + (1 - w) v_t."""
    out: list[float] = []
    for value in values:
        out.append(value if not out else weight * out[-1] + (1 - weight) * value)
    return out


def episode_bins(curve: RunCurve, last: Optional[int] = None) -> tuple[list[int], list[float]]:
    """Means of consecutive 10-episode bins, at each bin's last episode, up to `last`."""
    end = max(curve.xs) if last is None else min(max(curve.xs), last)
    ends = list(range(EPISODE_WINDOW, end + 1, EPISODE_WINDOW))
    return ends, [value_at(curve, x, True) for x in ends]


def _band(axes: Any, label: str, points: list[tuple[int, list[float]]], style: str) -> None:
    """Mean and 95% interval over the values at each x."""
    kept = [(x, mean_interval(values)) for x, values in points]
    kept = [(x, i) for x, i in kept if i.count > 0]
    xs = [x for x, _ in kept]
    axes.plot(xs, [i.mean for _, i in kept], style, label=label)
    axes.fill_between(xs, [i.low for _, i in kept], [i.high for _, i in kept], alpha=0.2)


def plot(
    curves: Sequence[RunCurve],
    path: Path,
    *,
    by_episode: bool = False,
    last: Optional[int] = None,
) -> None:
    """Mean and 95% interval per group, sources dashed, as the paper's figures.

    Against steps; or, per episode, in 10-episode bins (left) and the same bins smoothed
    exponentially (right, weight SMOOTHING_WEIGHT), cut at episode `last` so that runs
    stopped a little late leave no bins with fewer seeds.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = 2 if by_episode else 1
    figure, axes_list = plt.subplots(1, panels, figsize=(7 * panels, 4.5), squeeze=False)
    for group, runs in _groups(curves).items():
        style = "--" if "source" in group else "-"
        label = f"{group} ({len(runs)} seeds)"
        if by_episode:
            bins = [episode_bins(run, last) for run in runs]
            for axes, smooth in zip(axes_list[0], (False, True), strict=True):
                series = [(ends, smoothed(means) if smooth else means) for ends, means in bins]
                grid = sorted({x for ends, _ in series for x in ends})
                points = [
                    (x, [means[ends.index(x)] for ends, means in series if x in ends]) for x in grid
                ]
                _band(axes, label, points, style)
        else:
            grid = sorted({x for r in runs for x in r.xs})
            _band(
                axes_list[0][0],
                label,
                [(x, [value_at(r, x, False) for r in runs]) for x in grid],
                style,
            )
    titles = (
        ["10-episode bins", f"bins smoothed exponentially (weight {SMOOTHING_WEIGHT})"]
        if by_episode
        else [""]
    )
    for axes, title in zip(axes_list[0], titles, strict=True):
        axes.set_title(title)
        axes.set_xlabel("episodes" if by_episode else "steps")
        axes.set_ylabel("return")
        axes.grid(alpha=0.3)
        axes.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


#: What :func:`report` writes, in its order: the curves, the summary, the plot.
_OUTPUTS = (("curves", "csv"), ("summary", "md"), ("curves", "png"))


def report(
    results_dir: Path,
    out_dir: Path,
    at: Sequence[int],
    *,
    by_episode: bool = False,
    threshold: Optional[float] = None,
    baseline: Optional[str] = None,
    run_ids: Optional[Collection[str]] = None,
    title: Optional[str] = None,
    groups: Optional[Collection[str]] = None,
    name: Optional[str] = None,
    warn: Optional[Callable[[str], None]] = None,
    strict: bool = False,
    early: Optional[float] = None,
    also: Sequence[Path] = (),
    two_sided: bool = False,
    exclude: Sequence[str] = (),
) -> list[Path]:
    """Writes curves.csv, summary.md and curves.png for a results folder.

    `run_ids` keeps only those runs and `groups` only the runs of those groups (run ids
    without their ``-s<seed>``; the others in the folder are left out); `title` heads
    summary.md (default: the folder's name); `name` is added to each file's stem
    (``summary-<name>.md``), so that several reports can share a folder. Each file that
    cannot be read is given to `warn` (default: standard error), one line naming the run,
    the file and why; a run whose data it cuts short is left out, and counted in the summary.
    `early` adds the mean return over that fraction of the longest target run (the jump
    start). The runs of the folders in `also` join those of `results_dir` (e.g. a variant's
    curves beside the committed curves it is compared with). `two_sided` adds a two-sided
    rank test against the baseline (is there any difference, in either direction).
    `exclude` leaves out the runs whose ids match one of its shell-style patterns (e.g. a
    screen's seeds beside a grid's of the same group).

    Raises:
        FileNotFoundError: The folder does not exist or holds no run with a curve.
        UnknownGroupsError: A group in `groups` has no run in the folder.
        ReportOptionError: `name` is empty or not a part of a file name, or `early` is not
            a fraction in (0, 1].
        UnreadableDataError: With `strict`, a file could not be read (data was lost);
            nothing is written.
    """
    if early is not None and not 0 < early <= 1:
        raise ReportOptionError(f"early: expected a fraction in (0, 1], got {early!r}")
    if name is not None and (
        not name or "/" in name or name != name.strip() or name in {".", ".."}
    ):
        raise ReportOptionError(f"name: expected a part of a file name (no '/'), got {name!r}")
    problems: list[Unreadable] = []
    curves: list[RunCurve] = []
    for folder in (results_dir, *also):
        if not folder.is_dir():
            raise FileNotFoundError(f"{folder}: no such results folder")
        curves += discover(folder, by_episode=by_episode, problems=problems)
    if run_ids is not None:
        curves = [c for c in curves if c.run_id.split("/")[0] in run_ids]
        problems = [p for p in problems if p.run_id.split("/")[0] in run_ids]
    if exclude:

        def excluded(run_id: str) -> bool:
            return any(fnmatch.fnmatchcase(run_id.split("/")[0], p) for p in exclude)

        curves = [c for c in curves if not excluded(c.run_id)]
        problems = [p for p in problems if not excluded(p.run_id)]
    if groups is not None:
        problems = [p for p in problems if p.group in groups]
    for problem in problems:
        (warn or _to_stderr)(problem.line())
    lost = [p for p in problems if p.counts]
    if strict and lost:
        raise UnreadableDataError(
            f"{results_dir}: {len(lost)} file(s) of {len({p.run_id for p in lost})} run(s) could"
            " not be read (the warnings above name them); --strict: no report written"
        )
    read = {c.run_id for c in curves}
    left_out: dict[str, list[str]] = {}
    for problem in lost:
        if problem.run_id not in read and problem.run_id not in left_out.get(problem.group, []):
            left_out.setdefault(problem.group, []).append(problem.run_id)
    if groups is not None:
        found = sorted({c.group for c in curves} | set(left_out))
        missing = [g for g in groups if g not in found]
        if missing:
            raise UnknownGroupsError(
                f"groups: expected groups of {results_dir} (it has {', '.join(found)}), "
                f"got {', '.join(map(repr, missing))}"
            )
        curves = [c for c in curves if c.group in groups]
    counts = collections.Counter(c.run_id for c in curves)
    duplicated = sorted(run_id for run_id, count in counts.items() if count > 1)
    if duplicated:
        raise ReportOptionError(
            f"also: expected folders whose runs differ, got {', '.join(duplicated)} in more "
            "than one (leave one out with --groups)"
        )
    if not curves:
        raise FileNotFoundError(
            f"{results_dir}: no run with a curve (expected <run-id>/<behaviour>/ folders with "
            "TensorBoard event files"
            + (" or episodes.csv" if by_episode else "")
            + f", or <run-id>.csv files headed {','.join(CURVE_FILE_HEADERS[by_episode])})"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    if not at:
        last = min(max(c.xs) for c in curves)
        at = [last // 4, last // 2, last]
    suffix = f"-{name}" if name else ""
    paths = [out_dir / f"{stem}{suffix}.{ext}" for stem, ext in _OUTPUTS]
    write_csv(curves, paths[0], by_episode=by_episode)
    summary = summarize(
        curves,
        at,
        by_episode=by_episode,
        threshold=threshold,
        baseline=baseline,
        left_out=left_out,
        early=early,
        two_sided=two_sided,
    )
    paths[1].write_text(f"# {title or results_dir.name}\n\n" + summary)
    plot(curves, paths[2], by_episode=by_episode, last=max(at) if by_episode else None)
    return paths

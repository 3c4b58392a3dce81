"""Reproduces one of the paper's transfer experiments through mlagents-learn, several seeds.

For each seed: a source run (mode learn), then one target run per method, each transferring
from that seed's source where the method needs one. Runs go `--workers` at a time. At the end
it writes, under the results folder:

- summary.md: per-seed target returns at chosen points (steps, or episodes for the DQN
  scenarios, as in the paper), their mean with a 95% Student-t interval over seeds, and a
  one-sided Mann-Whitney U test of each method against single;
- curves.png: mean return per method with its 95% interval band; for the per-episode (DQN)
  scenarios in 10-episode bins, and the same bins smoothed exponentially in a third panel.

With `--resume` a run that finished (its final .onnx, or its curve in `--curves-dir`) is
skipped and one that was interrupted continues from its checkpoint (`mlagents-learn
--resume`), so an experiment longer than a session is run in parts. `--curves-dir` keeps a
CSV of each finished target run's curve (small enough to commit); the summary reads runs
from there when the results folder lacks them.

    .venv/bin/python scripts/reproduce.py 3dball --seeds 0 1 2 --methods transfer single
    .venv/bin/python scripts/reproduce.py cartpole --seeds 0 1 2 3 4 --methods transfer single
    .venv/bin/python scripts/reproduce.py halfcheetah --seeds 0 --source-steps 2000 \
        --target-steps 2000 --methods transfer --summary-freq 1000   # a smoke run
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import statistics
from pathlib import Path

import matplotlib
import yaml

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from mlagents_modelreg.curves import read_curve  # noqa: E402
from mlagents_modelreg.runs import RunResult, RunSpec, run_parallel  # noqa: E402
from mlagents_modelreg.scenarios import (  # noqa: E402
    METHOD_MODES,
    METHODS_WITH_SOURCE,
    SCENARIOS,
)
from mlagents_modelreg.seed_stats import mean_interval, rank_test_greater  # noqa: E402
from mlagents_modelreg.trainer_support import read_episode_returns  # noqa: E402


def _finished(results_dir: Path, spec: RunSpec) -> bool:
    # The behaviour's .onnx beside its folder is written when a run ends, not at checkpoints.
    return (results_dir / spec.run_id / f"{spec.env}.onnx").is_file()


def _curve_path(curves_dir: Path | None, spec: RunSpec) -> Path | None:
    return None if curves_dir is None else curves_dir / f"{spec.run_id}.csv"


def _recorded(results_dir: Path, curves_dir: Path | None, spec: RunSpec) -> bool:
    path = _curve_path(curves_dir, spec)
    return _finished(results_dir, spec) or (path is not None and path.is_file())


def _run_all(
    specs: list[RunSpec],
    results_dir: Path,
    workers: int,
    port: int,
    *,
    skip: set[str],
    resume: bool,
    on_finished: object = None,
) -> list[RunResult]:
    """Runs the specs whose run id is not in `skip`; with `resume`, from their checkpoints.

    Returns a result for every spec (a skipped one as if it had ended with status 0).
    """
    to_run = []
    for spec in specs:
        if spec.run_id in skip:
            continue
        checkpoint = results_dir / spec.run_id / spec.env / "checkpoint.pt"
        to_run.append(dataclasses.replace(spec, resume=resume and checkpoint.is_file()))
    if skip:
        print(
            f"  skipped (finished, or no target to run needs it): {', '.join(sorted(skip))}",
            flush=True,
        )

    def report(result: RunResult) -> None:
        status = "ok" if result.returncode == 0 else f"FAILED ({result.log_path})"
        how = "resumed, " if result.spec.resume else ""
        print(f"  {result.spec.run_id}: {how}{status}, {result.wall_seconds:.0f} s", flush=True)
        if callable(on_finished) and result.returncode == 0:
            on_finished(result)

    results = run_parallel(
        to_run, results_dir=results_dir, base_port=port, workers=workers, on_done=report
    )
    ran = {result.spec.run_id: result for result in results}
    return [
        ran.get(spec.run_id)
        or RunResult(spec, 0, 0.0, results_dir / spec.run_id, results_dir / "logs")
        for spec in specs
    ]


def _write_curve(path: Path, xs: list[int], ys: list[float], unit: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([unit, "return"])
        writer.writerows(zip(xs, ys, strict=True))


def _read_curve_file(path: Path) -> tuple[list[int], list[float]]:
    with path.open() as handle:
        rows = list(csv.reader(handle))[1:]
    return [int(row[0]) for row in rows], [float(row[1]) for row in rows]


def _series(
    result: RunResult, behavior: str, by_episode: bool, curves_dir: Path | None = None
) -> tuple[list[int], list[float]]:
    folder = str(result.run_dir / behavior)
    saved = _curve_path(curves_dir, result.spec)
    if saved is not None and saved.is_file() and not _finished(result.run_dir.parent, result.spec):
        return _read_curve_file(saved)
    if by_episode:
        returns = read_episode_returns(folder)
        return list(range(1, len(returns) + 1)), returns
    curve = read_curve(folder)
    return list(curve.steps), list(curve.values)


def _value_at(xs: list[int], ys: list[float], x: int, by_episode: bool) -> float:
    if by_episode:
        # Mean of the 10 episodes up to episode x (single episodes are very noisy).
        window = [y for xi, y in zip(xs, ys, strict=True) if x - 10 < xi <= x]
        return statistics.mean(window) if len(window) == 10 else float("nan")
    earlier = [y for xi, y in zip(xs, ys, strict=True) if xi <= x]
    return earlier[-1] if earlier else float("nan")


EPISODE_BIN = 10  # episodes per point of the per-episode plots, as the paper's figures
SMOOTHING_WEIGHT = 0.6  # the paper smooths its CartPole figure but gives no weight; ours


def _binned(
    xs: list[int], ys: list[float], width: int = EPISODE_BIN
) -> tuple[list[int], list[float]]:
    """Means of consecutive bins of `width` episodes, at each bin's last episode."""
    ends = list(range(width, (max(xs) if xs else 0) + 1, width))
    return ends, [_value_at(xs, ys, end, True) for end in ends]


def _smoothed(values: list[float], weight: float = SMOOTHING_WEIGHT) -> list[float]:
    """Exponential smoothing as TensorBoard's: s_0 = v_0, s_t = w s_(t-1) + (1 - w) v_t."""
    out: list[float] = []
    for value in values:
        out.append(value if not out else weight * out[-1] + (1 - weight) * value)
    return out


def _plot_episode_bins(
    axes: plt.Axes,
    series: dict[str, list[tuple[list[int], list[float]]]],
    smooth: bool,
    last: int | None = None,
) -> None:
    """Mean and 95% interval over seeds of 10-episode bins, up to episode `last`.

    Runs that went on past `last` (stopped a little late) would leave bins with fewer seeds
    than the rest; they are cut there.
    """
    for method, runs in series.items():
        clipped = [
            (
                [x for x in xs if last is None or x <= last],
                ys[: len([x for x in xs if last is None or x <= last])],
            )
            for xs, ys in runs
        ]
        binned = [_binned(xs, ys) for xs, ys in clipped]
        if smooth:
            binned = [(ends, _smoothed(means)) for ends, means in binned]
        grid = sorted({x for ends, _ in binned for x in ends})
        kept = []
        for x in grid:
            values = [means[ends.index(x)] for ends, means in binned if x in ends]
            interval = mean_interval(values)
            if interval.count > 0:
                kept.append((x, interval))
        xs = [x for x, _ in kept]
        axes.plot(xs, [i.mean for _, i in kept], label=f"{method} ({len(runs)} seeds)")
        axes.fill_between(xs, [i.low for _, i in kept], [i.high for _, i in kept], alpha=0.2)


def _plot(
    axes: plt.Axes, series: dict[str, list[tuple[list[int], list[float]]]], by_episode: bool
) -> None:
    for method, runs in series.items():
        grid = sorted({x for xs, _ in runs for x in xs})
        intervals = [
            mean_interval([_value_at(xs, ys, x, by_episode) for xs, ys in runs]) for x in grid
        ]
        kept = [(x, i) for x, i in zip(grid, intervals, strict=True) if i.count > 0]
        xs = [x for x, _ in kept]
        axes.plot(xs, [i.mean for _, i in kept], label=f"{method} ({len(runs)} seeds)")
        axes.fill_between(xs, [i.low for _, i in kept], [i.high for _, i in kept], alpha=0.2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", choices=sorted(SCENARIOS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument(
        "--methods", nargs="+", default=["transfer", "single"], choices=METHOD_MODES
    )
    parser.add_argument("--source-steps", type=int)
    parser.add_argument("--target-steps", type=int)
    parser.add_argument("--report-at", type=int, nargs="+")
    parser.add_argument("--summary-freq", type=int, default=6000)
    parser.add_argument(
        "--stop-after-episodes",
        type=int,
        help="interrupt each run (sources too) once it has this many episodes (default for the DQN "
        "scenarios: the last --report-at point; 0 never stops early)",
    )
    parser.add_argument("--results-dir", type=Path)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--base-port", type=int, default=5600)
    parser.add_argument(
        "--summarize-only", action="store_true", help="only summarise runs already in the folder"
    )
    parser.add_argument(
        "--override",
        action="append",
        default=[],
        metavar="KEY=YAML",
        help="a hyperparameter of every target run, e.g. detach_next_latent=true (with --tag)",
    )
    parser.add_argument(
        "--tag",
        default="",
        help="appended to the method in the run ids, to tell a variant's runs apart "
        "(letters and digits only, e.g. 'detached')",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="skip the runs that finished, continue the interrupted ones from their checkpoints",
    )
    parser.add_argument(
        "--curves-dir",
        type=Path,
        help="keep a CSV of each finished target run's curve here (and read runs from it)",
    )
    args = parser.parse_args()
    if not args.tag.isalnum() and args.tag:
        parser.error(f"--tag: expected letters and digits only, got {args.tag!r}")
    overrides = {}
    for item in args.override:
        key, separator, value = item.partition("=")
        if not separator or not key:
            parser.error(f"--override: expected KEY=VALUE, got {item!r}")
        overrides[key] = yaml.safe_load(value)
    scenario = SCENARIOS[args.scenario]
    source_steps = args.source_steps or scenario.source_steps
    target_steps = args.target_steps or scenario.target_steps
    report_at = tuple(args.report_at or scenario.report_at)
    stop_after = args.stop_after_episodes
    if stop_after is None and scenario.by_episode:
        stop_after = max(report_at)
    results_dir = (args.results_dir or Path("results") / f"reproduce-{args.scenario}").resolve()

    sources = [
        RunSpec(
            f"{scenario.source_config or scenario.source}.yaml",
            scenario.source,
            f"{scenario.source}-source-s{seed}",
            source_steps,
            seed,
            summary_freq=args.summary_freq,
            # The authors' sources also run a fixed number of episodes (pixel_cart.sh: 200).
            stop_after_episodes=stop_after or None,
        )
        for seed in args.seeds
    ]
    targets = [
        RunSpec(
            f"{scenario.target_config or scenario.target}_{method}.yaml",
            scenario.target,
            f"{scenario.target}-{method}{args.tag}-s{seed}",
            target_steps,
            seed,
            transfer_from=f"{scenario.source}-source-s{seed}",
            summary_freq=args.summary_freq,
            stop_after_episodes=stop_after or None,
            overrides=overrides or None,
        )
        for seed in args.seeds
        for method in args.methods
    ]
    curves_dir = args.curves_dir.resolve() if args.curves_dir else None
    unit = "episodes" if scenario.by_episode else "steps"
    keep_finished = args.resume or args.summarize_only
    done_targets = {
        t.run_id for t in targets if keep_finished and _recorded(results_dir, curves_dir, t)
    }
    # A source is needed while a target that loads it is still to run.
    needed = {
        t.transfer_from
        for t in targets
        if t.run_id not in done_targets and t.run_id.split("-")[1].startswith(METHODS_WITH_SOURCE)
    }
    done_sources = {
        spec.run_id
        for spec in sources
        if args.summarize_only
        or spec.run_id not in needed
        or (args.resume and _finished(results_dir, spec))
    }

    def keep_curve(result: RunResult) -> None:
        path = _curve_path(curves_dir, result.spec)
        if path is not None and _finished(results_dir, result.spec):
            _write_curve(path, *_series(result, result.spec.env, scenario.by_episode), unit)

    print(f"sources: {len(sources)} runs of {source_steps} steps", flush=True)
    source_results = _run_all(
        sources,
        results_dir,
        args.workers,
        args.base_port,
        skip=done_sources,
        resume=args.resume,
        on_finished=keep_curve,
    )
    stop_note = f", stopped after {stop_after} episodes" if stop_after else ""
    print(f"targets: {len(targets)} runs of at most {target_steps} steps{stop_note}", flush=True)
    target_results = _run_all(
        targets,
        results_dir,
        args.workers,
        args.base_port,
        skip=done_targets,
        resume=args.resume,
        on_finished=keep_curve,
    )

    lines = [f"# {scenario.source} -> {scenario.target}", ""]
    lines.append(
        f"seeds {args.seeds}; source {source_steps} steps, target {target_steps} steps"
        + (f" (stopped after {stop_after} episodes). " if stop_after else ". ")
        + (
            "Return = mean of the 10 episodes up to the given episode (episodes.csv)."
            if scenario.by_episode
            else "Return = TensorBoard 'Environment/Cumulative Reward' at the given step."
        )
    )
    last_label = "mean of last 10 episodes" if scenario.by_episode else "last return"
    lines += ["", f"## Source ({scenario.source})", "", f"| seed | {last_label} | mean return |"]
    lines.append("|---|---|---|")
    for result in source_results:
        xs, ys = _series(result, scenario.source, scenario.by_episode, curves_dir)
        if not ys:
            last = float("nan")
        else:
            last = statistics.mean(ys[-10:]) if scenario.by_episode else ys[-1]
        mean = statistics.mean(ys) if ys else float("nan")
        lines.append(f"| {result.spec.seed} | {last:.1f} | {mean:.1f} |")
    series: dict[str, list[tuple[list[int], list[float]]]] = {}
    seeds: dict[str, list[int]] = {}
    for result in target_results:
        method = result.spec.run_id.split("-")[1]
        xs, ys = _series(result, scenario.target, scenario.by_episode, curves_dir)
        if not ys:
            continue  # not run yet (a partial experiment)
        series.setdefault(method, []).append((xs, ys))
        seeds.setdefault(method, []).append(result.spec.seed)
    at = {
        method: {
            x: [_value_at(xs, ys, x, scenario.by_episode) for xs, ys in runs] for x in report_at
        }
        for method, runs in series.items()
    }
    header = " | ".join(f"@{x} {unit}" for x in report_at)
    lines += [
        "",
        f"## Target ({scenario.target}): mean [95% interval] over seeds",
        "",
        f"| method | seeds | {header} | mean over training |",
        "|---|---|" + "---|" * (len(report_at) + 1),
    ]
    overall = {method: [statistics.mean(ys) for _, ys in runs] for method, runs in series.items()}
    for method in series:
        cells = [str(mean_interval(at[method][x])) for x in report_at]
        cells.append(str(mean_interval(overall[method])))
        lines.append(f"| {method} | {len(series[method])} | " + " | ".join(cells) + " |")
    if "single" in series:
        lines += [
            "",
            "One-sided Mann-Whitney U test, method > single (p-value):",
            "",
            f"| method | {header} | mean over training |",
            "|---|" + "---|" * (len(report_at) + 1),
        ]
        for method in series:
            if method != "single":
                cells = [
                    f"{rank_test_greater(at[method][x], at['single'][x]):.3f}" for x in report_at
                ]
                cells.append(f"{rank_test_greater(overall[method], overall['single']):.3f}")
                lines.append(f"| {method} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Per seed:",
        "",
        f"| method | seed | {header} |",
        "|---|---|" + "---|" * len(report_at),
    ]
    for method in series:
        for index, seed in enumerate(seeds[method]):
            cells = [f"{at[method][x][index]:.1f}" for x in report_at]
            lines.append(f"| {method} | {seed} | " + " | ".join(cells) + " |")
    results_dir.mkdir(parents=True, exist_ok=True)
    (results_dir / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    source_series = [
        _series(r, scenario.source, scenario.by_episode, curves_dir) for r in source_results
    ]
    source_series = [(xs, ys) for xs, ys in source_series if ys]
    if scenario.by_episode:
        figure, (source_axes, target_axes, smooth_axes) = plt.subplots(1, 3, figsize=(18, 4.5))
        last = max(report_at)
        if source_series:
            _plot_episode_bins(
                source_axes, {"source (learn)": source_series}, smooth=False, last=last
            )
        else:
            source_axes.text(
                0.5, 0.5, "no source runs", ha="center", transform=source_axes.transAxes
            )
        _plot_episode_bins(target_axes, series, smooth=False, last=last)
        _plot_episode_bins(smooth_axes, series, smooth=True, last=last)
        target_axes.set_title(f"{scenario.target} (target): {EPISODE_BIN}-episode bins")
        smooth_axes.set_title(
            f"{scenario.target}: bins smoothed exponentially (weight {SMOOTHING_WEIGHT})"
        )
        panels = (source_axes, target_axes, smooth_axes)
    else:
        figure, (source_axes, target_axes) = plt.subplots(1, 2, figsize=(12, 4.5))
        _plot(source_axes, {"source (learn)": source_series}, scenario.by_episode)
        _plot(target_axes, series, scenario.by_episode)
        target_axes.set_title(f"{scenario.target} (target)")
        panels = (source_axes, target_axes)
    source_axes.set_title(f"{scenario.source} (source)")
    for axes in panels:
        axes.set_xlabel(unit)
        axes.set_ylabel("return")
        if axes.get_legend_handles_labels()[0]:
            axes.legend()
    figure.tight_layout()
    figure.savefig(results_dir / "curves.png", dpi=120)
    print(f"\nwrote {results_dir / 'summary.md'} and {results_dir / 'curves.png'}")


if __name__ == "__main__":
    main()

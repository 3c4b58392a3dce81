"""`make demo`: a short, real transfer run on the 3DBall stand-ins.

Trains the 3DBall source with sac_modelreg, records pairs of its observations and 3DBallHard's
at the same steps (`mlagents-modelreg align`), then trains 3DBallHard twice at the same time:
reusing the source's policy on an encoder fitted to the pairs ("time_aligned_reuse", the mode
to take when a game can emit both observations) and from scratch ("single"), all through
mlagents-learn. It prints each run's progress, ends with each method's return at fixed steps
and the steps it needed to reach a return threshold (90: 90% of the source's 100), and writes
a PNG of both curves.

One seed shows one draw: on this task the runs of one method differ a lot from seed to seed
(see docs/results/3dball/ for the 5-seed figures), so the demo shows what a run looks like,
not whether the method wins.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from mlagents_modelreg.paths import RESULTS_DIR
from mlagents_modelreg.research.curves import Curve, read_curve
from mlagents_modelreg.research.runs import RunResult, RunSpec, run, run_parallel

SOURCE_ID = "demo-3DBall-source"
TARGET_METHODS = ("time_aligned_reuse", "single")
#: The pairs that time_aligned_reuse is fitted to, in the source's run folder.
ALIGNMENT_FILE = "alignment-3DBallHard.npz"


class Progress:
    """Prints one line per summary of a run: step, return, and an estimate of the time left.

    Args:
        total_steps: The run's max_steps, by run id.
    """

    def __init__(self, total_steps: dict[str, int]) -> None:
        self.total_steps = total_steps
        self.started = {run_id: time.monotonic() for run_id in total_steps}

    def __call__(self, spec: RunSpec, step: int, value: float) -> None:
        """Reports a summary of `spec`'s run."""
        total = self.total_steps[spec.run_id]
        elapsed = time.monotonic() - self.started[spec.run_id]
        # A good policy's trajectories arrive whole: the last summaries can pass max_steps.
        left = elapsed / step * max(0, total - step) if step > 0 else math.nan
        print(
            f"[demo]   {spec.run_id:<26} step {step:>7}/{total}  return {value:6.1f}  "
            f"~{left / 60:4.1f} min left",
            flush=True,
        )


def _target_spec(method: str, steps: int, seed: int, alignment: Path) -> RunSpec:
    return RunSpec(
        f"3DBallHard_{method}.yaml",
        "3DBallHard",
        f"demo-3DBallHard-{method}",
        steps,
        seed,
        transfer_from=SOURCE_ID,
        summary_freq=6000,
        overrides={"alignment_data": str(alignment.resolve())}
        if method.startswith("time_aligned")
        else None,
    )


def steps_to_reach(curve: Curve, threshold: float) -> int | None:
    """The first summary step at which the return reached `threshold`, or None."""
    for step, value in zip(curve.steps, curve.values, strict=True):
        if value >= threshold:
            return step
    return None


def comparison_table(curves: dict[str, Curve], at_steps: list[int], threshold: float) -> str:
    """Return of each method at `at_steps` and the steps it needed to reach `threshold`."""
    header = ["method"] + [f"@{step // 1000}k" for step in at_steps] + [f"steps to {threshold:g}"]
    rows = [header]
    for method, curve in curves.items():
        reached = steps_to_reach(curve, threshold)
        rows.append(
            [method]
            + [f"{curve.value_at(step):.1f}" for step in at_steps]
            + [f"{reached}" if reached is not None else "not reached"]
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    return "\n".join(
        "  ".join(
            cell.rjust(width) if i else cell.ljust(width)
            for i, (cell, width) in enumerate(zip(row, widths, strict=True))
        )
        for row in rows
    )


def plot_curves(source: Curve, curves: dict[str, Curve], destination: Path) -> Path:
    """Writes a PNG of the target curves, with the source's dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(7, 4.5))
    for method, curve in curves.items():
        axes.plot(curve.steps, curve.values, label=f"3DBallHard, {method}")
    axes.plot(source.steps, source.values, "k--", label="3DBall source (8 observations)")
    axes.set_xlabel("steps")
    axes.set_ylabel("mean return (TensorBoard Environment/Cumulative Reward)")
    axes.set_title("make demo: one seed")
    axes.legend()
    figure.tight_layout()
    destination.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(destination, dpi=110)
    plt.close(figure)
    return destination


def _align(source: RunResult, out: Path, seed: int) -> str:
    """Writes the pairs of the source's and 3DBallHard's observations; returns align's report."""
    from mlagents_modelreg.paths import ENV_DIR
    from mlagents_modelreg.research.alignment_rollouts import write_alignment

    return write_alignment(
        str(source.run_dir),
        source_env=str(ENV_DIR / "3DBall"),
        target_env=str(ENV_DIR / "3DBallHard"),
        out=out,
        seed=seed,
    )


def main(argv: list[str] | None = None) -> int:
    """Runs the demo; returns the process exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source-steps", type=int, default=80000)
    parser.add_argument("--target-steps", type=int, default=120000)
    parser.add_argument("--threshold", type=float, default=90.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results-dir", type=Path, default=RESULTS_DIR)
    parser.add_argument("--base-port", type=int, default=5105)
    args = parser.parse_args(argv)
    if args.source_steps < 1 or args.target_steps < 1:
        parser.error("--source-steps and --target-steps: expected integers >= 1")

    start = time.monotonic()
    source = RunSpec(
        "3DBall.yaml", "3DBall", SOURCE_ID, args.source_steps, args.seed, summary_freq=6000
    )
    alignment = args.results_dir / SOURCE_ID / ALIGNMENT_FILE
    targets = [
        _target_spec(method, args.target_steps, args.seed, alignment) for method in TARGET_METHODS
    ]
    progress = Progress({spec.run_id: spec.max_steps for spec in [source, *targets]})

    print(f"[demo] 1/3 source: {source.max_steps} steps of 3DBall (8 observations)", flush=True)
    source_result = run(
        source,
        results_dir=args.results_dir,
        base_port=args.base_port,
        on_progress=lambda step, value: progress(source, step, value),
    )
    if source_result.returncode != 0:
        print(
            f"[demo] {SOURCE_ID} failed (exit {source_result.returncode}); see "
            f"{source_result.log_path}"
        )
        return 1
    print(f"[demo]   done in {source_result.wall_seconds:.0f} s", flush=True)
    print("[demo] 2/3 pairs: the source plays 3DBall, 3DBallHard replays its actions", flush=True)
    print(_align(source_result, alignment, args.seed), flush=True)
    print(
        f"[demo] 3/3 targets, side by side: {args.target_steps} steps each of 3DBallHard "
        "(no velocity, 9 stacked frames), time_aligned_reuse and single",
        flush=True,
    )
    for spec in targets:
        progress.started[spec.run_id] = time.monotonic()
    results: list[RunResult] = run_parallel(
        targets,
        results_dir=args.results_dir,
        base_port=args.base_port + 20,
        workers=len(targets),
        on_progress=progress,
    )
    failed = [result for result in results if result.returncode != 0]
    for result in failed:
        print(
            f"[demo] {result.spec.run_id} failed (exit {result.returncode}); see {result.log_path}"
        )
    if failed:
        return 1

    curves = {
        method: read_curve(str(result.run_dir / "3DBallHard"))
        for method, result in zip(TARGET_METHODS, results, strict=True)
    }
    source_curve = read_curve(str(source_result.run_dir / "3DBall"))
    at_steps = [args.target_steps * k // 4 for k in (1, 2, 3, 4)]
    print("\n3DBallHard return (TensorBoard 'Environment/Cumulative Reward'), one seed:\n")
    print(comparison_table(curves, at_steps, args.threshold))
    print(
        f"\nSource 3DBall: last return {source_curve.last():.1f} after "
        f"{source_curve.steps[-1] if source_curve.steps else 0} steps."
    )
    plot = plot_curves(source_curve, curves, args.results_dir / "demo-curves.png")
    print(f"Total wall time: {time.monotonic() - start:.0f} s")
    print("One seed is one draw; docs/results/3dball/reuse/summary.md has the 5-seed figures.")
    print(f"Curves:       {plot}")
    print(f"Results:      {args.results_dir}/<run-id>/ (run_logs/timers.json, configuration.yaml)")
    print(f"TensorBoard:  tensorboard --logdir {args.results_dir}")
    for result in [source_result, *results]:
        print(f"ONNX policy:  {result.run_dir / result.spec.env}.onnx")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Reproduces the paper's broken-sensor experiment: 3DBall -> 3DBallHard, several seeds.

For each seed: a 3DBall source run (sac_modelreg, mode learn), then one 3DBallHard run per
method, each transferring from that seed's source where the method needs one. Runs go two at
a time (one per core). At the end it writes, under the results folder:

- summary.md: mean +- std of the return at chosen steps, and mean return over training;
- curves.png: mean return curve per method with a band of one standard deviation.

    .venv/bin/python scripts/reproduce_3dball.py --seeds 0 1 2 --methods transfer single \
        --source-steps 100000 --target-steps 150000 --results-dir results/reproduce
"""

from __future__ import annotations

import argparse
import statistics
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from mlagents_modelreg.curves import Curve, read_curve  # noqa: E402
from mlagents_modelreg.runs import RunResult, RunSpec, run  # noqa: E402

METHOD_CONFIGS = {
    "transfer": "3DBallHard_transfer.yaml",
    "single": "3DBallHard_single.yaml",
    "auxiliary": "3DBallHard_auxiliary.yaml",
    "finetune": "3DBallHard_finetune.yaml",
    "transfer_p": "3DBallHard_transfer_p.yaml",
    "transfer_r": "3DBallHard_transfer_r.yaml",
}


def _run_all(specs: list[RunSpec], results_dir: Path, workers: int, port: int) -> list[RunResult]:
    def one(indexed: tuple[int, RunSpec]) -> RunResult:
        index, spec = indexed
        result = run(spec, results_dir=results_dir, base_port=port + 10 * index)
        status = "ok" if result.returncode == 0 else f"FAILED ({result.log_path})"
        print(f"  {spec.run_id}: {status}, {result.wall_seconds:.0f} s", flush=True)
        return result

    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(one, enumerate(specs)))


def _stats(values: list[float]) -> str:
    values = [v for v in values if v == v]
    if not values:
        return "n/a"
    spread = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{statistics.mean(values):.1f} +- {spread:.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--methods", nargs="+", default=["transfer", "single"])
    parser.add_argument("--source-steps", type=int, default=100000)
    parser.add_argument("--target-steps", type=int, default=150000)
    parser.add_argument("--summary-freq", type=int, default=6000)
    parser.add_argument("--report-steps", type=int, nargs="+", default=[60000, 120000, 150000])
    parser.add_argument("--results-dir", type=Path, default=Path("results/reproduce"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--base-port", type=int, default=5600)
    args = parser.parse_args()
    unknown = sorted(set(args.methods) - set(METHOD_CONFIGS))
    if unknown:
        parser.error(f"--methods: expected names from {sorted(METHOD_CONFIGS)}, got {unknown}")
    results_dir = args.results_dir.resolve()

    sources = [
        RunSpec(
            "3DBall.yaml",
            "3DBall",
            f"3DBall-source-s{seed}",
            args.source_steps,
            seed,
            summary_freq=args.summary_freq,
        )
        for seed in args.seeds
    ]
    print(f"sources: {len(sources)} runs of {args.source_steps} steps", flush=True)
    source_results = _run_all(sources, results_dir, args.workers, args.base_port)

    targets = [
        RunSpec(
            METHOD_CONFIGS[method],
            "3DBallHard",
            f"3DBallHard-{method}-s{seed}",
            args.target_steps,
            seed,
            transfer_from=f"3DBall-source-s{seed}",
            summary_freq=args.summary_freq,
        )
        for seed in args.seeds
        for method in args.methods
    ]
    print(f"targets: {len(targets)} runs of {args.target_steps} steps", flush=True)
    target_results = _run_all(targets, results_dir, args.workers, args.base_port)

    lines = ["# 3DBall -> 3DBallHard", ""]
    lines.append(
        f"seeds {args.seeds}; source {args.source_steps} steps, target {args.target_steps} "
        "steps; 'Environment/Cumulative Reward' from TensorBoard (mean +- std over seeds)."
    )
    lines += ["", "## Source (3DBall)", "", "| seed | return at end | mean over training |"]
    lines.append("|---|---|---|")
    for result in source_results:
        curve = read_curve(str(result.run_dir / "3DBall"))
        lines.append(f"| {result.spec.seed} | {curve.last():.1f} | {curve.mean():.1f} |")
    header = " | ".join(f"@{step // 1000}k" for step in args.report_steps)
    lines += ["", "## Target (3DBallHard)", "", f"| method | {header} | mean over training |"]
    lines.append("|---|" + "---|" * (len(args.report_steps) + 1))
    curves: dict[str, list[Curve]] = {}
    for result in target_results:
        method = result.spec.run_id.split("-")[1]
        curves.setdefault(method, []).append(read_curve(str(result.run_dir / "3DBallHard")))
    for method, method_curves in curves.items():
        cells = [_stats([c.value_at(step) for c in method_curves]) for step in args.report_steps]
        cells.append(_stats([c.mean() for c in method_curves]))
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    summary = results_dir / "summary.md"
    summary.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    figure, axes = plt.subplots(figsize=(7, 4.5))
    for method, method_curves in curves.items():
        steps = sorted({s for c in method_curves for s in c.steps})
        values = [[c.value_at(s) for c in method_curves] for s in steps]
        means = [statistics.mean(v) for v in values]
        spreads = [statistics.stdev(v) if len(v) > 1 else 0.0 for v in values]
        axes.plot(steps, means, label=f"{method} ({len(method_curves)} seeds)")
        axes.fill_between(
            steps,
            [m - s for m, s in zip(means, spreads, strict=True)],
            [m + s for m, s in zip(means, spreads, strict=True)],
            alpha=0.2,
        )
    axes.set_xlabel("steps")
    axes.set_ylabel("mean return")
    axes.set_title("3DBallHard (target), sac_modelreg")
    axes.legend()
    figure.tight_layout()
    figure.savefig(results_dir / "curves.png", dpi=120)
    print(f"\nwrote {summary} and {results_dir / 'curves.png'}")


if __name__ == "__main__":
    main()

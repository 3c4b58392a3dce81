"""`make demo`: a short, real transfer run on the 3DBall stand-ins.

Trains the 3DBall source with sac_modelreg, then 3DBallHard with the transferred dynamics
model and, as the baseline, from scratch ("single"), all through mlagents-learn. Ends with a
table of mean return over training and where the results, TensorBoard logs and .onnx files
are.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from mlagents_modelreg.curves import read_curve
from mlagents_modelreg.runs import REPO_ROOT, RunResult, RunSpec, run


def _specs(source_steps: int, target_steps: int, seed: int) -> list[RunSpec]:
    source_id = "demo-3DBall-source"
    return [
        RunSpec("3DBall.yaml", "3DBall", source_id, source_steps, seed, summary_freq=6000),
        RunSpec(
            "3DBallHard_transfer.yaml",
            "3DBallHard",
            "demo-3DBallHard-transfer",
            target_steps,
            seed,
            transfer_from=source_id,
            summary_freq=6000,
        ),
        RunSpec(
            "3DBallHard_single.yaml",
            "3DBallHard",
            "demo-3DBallHard-single",
            target_steps,
            seed,
            summary_freq=6000,
        ),
    ]


def _table(results: list[RunResult]) -> str:
    rows = [("run", "behaviour", "steps", "mean return", "last return", "wall s")]
    for result in results:
        behavior = result.spec.env
        curve = read_curve(str(result.run_dir / behavior))
        rows.append(
            (
                result.spec.run_id,
                behavior,
                str(curve.steps[-1] if curve.steps else 0),
                f"{curve.mean():.1f}",
                f"{curve.last():.1f}",
                f"{result.wall_seconds:.0f}",
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return "\n".join(
        "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in rows
    )


def main(argv: list[str] | None = None) -> int:
    """Runs the demo; returns the process exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source-steps", type=int, default=80000)
    parser.add_argument("--target-steps", type=int, default=70000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results-dir", type=Path, default=REPO_ROOT / "results")
    parser.add_argument("--base-port", type=int, default=5105)
    args = parser.parse_args(argv)

    results: list[RunResult] = []
    start = time.monotonic()
    for spec in _specs(args.source_steps, args.target_steps, args.seed):
        print(f"[demo] {spec.run_id}: {spec.max_steps} steps of {spec.env} ...", flush=True)
        result = run(spec, results_dir=args.results_dir, base_port=args.base_port)
        results.append(result)
        if result.returncode != 0:
            print(f"[demo] {spec.run_id} failed (exit {result.returncode}); see {result.log_path}")
            return 1
        print(f"[demo]   done in {result.wall_seconds:.0f} s", flush=True)

    print("\nMean return over training (TensorBoard 'Environment/Cumulative Reward'):\n")
    print(_table(results))
    print(f"\nTotal wall time: {time.monotonic() - start:.0f} s")
    print(f"Results:      {args.results_dir}/<run-id>/ (run_logs/timers.json, configuration.yaml)")
    print(f"TensorBoard:  tensorboard --logdir {args.results_dir}")
    for result in results:
        print(f"ONNX policy:  {result.run_dir / result.spec.env}.onnx")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Reproduces one of the paper's transfer experiments: `experiment` and `report` from flags.

A front end to `mlagents-modelreg experiment` (mlagents_modelreg.research.experiment) for one
scenario given on the command line instead of in a grid file: the flags become a one-scenario grid,
which runs as any grid does (a source per seed, each target once its own source is done; finished
runs skipped and interrupted ones resumed; failures retried; `--ray`), into
``RESULTS/<scenario>/``. Then `mlagents-modelreg report` (mlagents_modelreg.research.report) writes
``RESULTS/summary.md`` and ``RESULTS/curves.png`` for the runs asked for: the return at the
report points (steps, or episodes for the DQN scenarios, as the paper), the mean over
training, 95% intervals over seeds and a one-sided rank test against single.

``--curves-dir`` keeps each finished run's curve as ``<run id>.csv`` (small enough to commit)
and reads the summary from there, so a summary can be remade from committed curves alone
(``--summarize-only``).

    .venv/bin/python scripts/reproduce.py 3dball --seeds 0 1 2 --methods transfer single
    .venv/bin/python scripts/reproduce.py cartpole --seeds 0 1 2 3 4 --methods transfer single
    .venv/bin/python scripts/reproduce.py halfcheetah --seeds 0 --source-steps 2000 \\
        --target-steps 2000 --methods transfer --summary-freq 1000   # a smoke run
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Any

import yaml

from mlagents_modelreg.research.experiment import (
    GridError,
    export_curves,
    load_grid,
    plan_runs,
    run_grid,
)
from mlagents_modelreg.research.ray_runs import RayUnavailableError
from mlagents_modelreg.research.report import report
from mlagents_modelreg.research.scenarios import METHOD_MODES, SCENARIOS
from mlagents_modelreg.trainers.update_backend import UPDATE_BACKENDS


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", choices=sorted(SCENARIOS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument(
        "--methods", nargs="+", default=["transfer", "single"], choices=METHOD_MODES
    )
    parser.add_argument("--source-steps", type=int)
    parser.add_argument("--target-steps", type=int)
    parser.add_argument("--report-at", type=int, nargs="+")
    parser.add_argument(
        "--summary-freq", type=int, help="steps between curve points (default: the configs')"
    )
    parser.add_argument(
        "--alignment-pairs",
        type=int,
        help="pairs each time_aligned target's source records (default: 10%% of the source's "
        "training steps, the paper's N); kept in a file of their own",
    )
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
        "--summarize-only", action="store_true", help="only summarise runs already there"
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
        help="continue in a results folder that already holds runs (finished ones are "
        "skipped, interrupted ones continue from their checkpoints)",
    )
    parser.add_argument(
        "--curves-dir",
        type=Path,
        help="keep a CSV of each finished run's curve here, and summarise from it",
    )
    parser.add_argument("--ray", metavar="ADDRESS", help="run on Ray (see experiment --ray)")
    parser.add_argument(
        "--update-backend",
        choices=UPDATE_BACKENDS,
        default="mlagents",
        help="the update path of every run: mlagents (default: as the results in docs/results "
        "were trained) or fast",
    )
    return parser


def grid_text(args: argparse.Namespace, overrides: dict[str, Any]) -> str:
    """The one-scenario grid that the flags describe."""
    scenario: dict[str, Any] = {"methods": list(args.methods), "seeds": list(args.seeds)}
    optional = {
        "source_steps": args.source_steps,
        "target_steps": args.target_steps,
        "report_at": list(args.report_at) if args.report_at else None,
        "summary_freq": args.summary_freq,
        "stop_after_episodes": args.stop_after_episodes,
        "alignment_pairs": args.alignment_pairs,
        "tag": args.tag or None,
        "overrides": overrides or None,
    }
    scenario.update({key: value for key, value in optional.items() if value is not None})
    grid = {
        # One name per scenario, so that variants (--tag) share a folder and its sources.
        "name": f"reproduce-{args.scenario}",
        "workers": args.workers,
        "retries": 1,
        "update_backend": args.update_backend,
        "scenarios": {args.scenario: scenario},
    }
    return yaml.safe_dump(grid, sort_keys=False)


def main(argv: list[str] | None = None) -> int:
    """Runs the experiment (unless --summarize-only) and writes its summary; the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    overrides = {}
    for item in args.override:
        key, separator, value = item.partition("=")
        if not separator or not key:
            parser.error(f"--override: expected KEY=VALUE, got {item!r}")
        overrides[key] = yaml.safe_load(value)
    results_dir = (args.results_dir or Path("results") / f"reproduce-{args.scenario}").resolve()
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / f"reproduce-{args.scenario}.yaml"
        path.write_text(grid_text(args, overrides))
        try:
            grid = load_grid(path)
        except GridError as error:
            parser.error(str(error).replace(str(path), "the flags"))
    (plan,) = grid.scenarios
    folder = results_dir / plan.name
    sources, targets = plan_runs(plan)
    curves_dir = args.curves_dir.resolve() if args.curves_dir else None
    failures = []
    if not args.summarize_only:
        if not args.resume and folder.is_dir() and any(p.is_dir() for p in folder.iterdir()):
            parser.error(
                f"--results-dir: {folder} already holds runs; add --resume to continue them, "
                "or give another folder"
            )
        try:
            failures = run_grid(
                grid,
                results_dir,
                base_port=args.base_port,
                print_line=lambda line: print(line, flush=True),
                run_reports=False,
                ray_address=args.ray,
                curves_dir=curves_dir,
            )
        except (GridError, RayUnavailableError) as error:
            print(f"reproduce: {error}", file=sys.stderr)
            return 1
    elif curves_dir is not None and folder.is_dir():
        export_curves(folder, sources + targets, curves_dir, plan.scenario.by_episode)
    scenario = plan.scenario
    try:
        paths = report(
            curves_dir or folder,
            results_dir,
            plan.report_at,
            by_episode=scenario.by_episode,
            run_ids={spec.run_id for spec in sources + targets},
            title=f"{scenario.source} -> {scenario.target}",
        )
    except FileNotFoundError as error:
        print(f"reproduce: nothing to summarise yet ({error})", file=sys.stderr)
        return 1
    print(paths[1].read_text())
    print("wrote " + ", ".join(str(p) for p in paths))
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())

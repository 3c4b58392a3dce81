"""The `mlagents-modelreg` command: tools around mlagents-learn runs of this package.

    mlagents-modelreg inspect RUN [--env envs/3DBall] [--steps 2000] [--results-dir results]
        [--model SOURCE]
    mlagents-modelreg align SOURCE --source-env envs/3DBall --target-env envs/3DBallHard --out F
    mlagents-modelreg report RESULTS_DIR [--out DIR] [--at 120000 240000] [--threshold 50]
        [--strict]
    mlagents-modelreg evaluate RUN/BEHAVIOUR.onnx --env envs/NAME [--episodes 10] [--seed 0]
        [--behavior NAME] [--stochastic]
    mlagents-modelreg experiment GRID.yaml [--results-dir DIR] [--curves-dir DIR]
        [--keep-runs DIR] [--only PATTERN ...] [--workers N] [--base-port 5600] [--ray ADDR]
        [--status]

`inspect` says what a source run is and, given its environment, how well its dynamics model
predicts fresh rollouts of its own policy; given a transfer target instead, how far the target's
new encoder agrees with the frozen model (see mlagents_modelreg.research.inspect_source). `align`
writes the time-aligned baseline's pairs: the source's episodes replayed with the same actions
and seeds in the target environment (see mlagents_modelreg.research.alignment_rollouts). `report`
compares the learning curves of a results folder over seeds (see mlagents_modelreg.research.report).
`evaluate` runs test episodes of an exported policy (see mlagents_modelreg.research.evaluate).
`experiment` runs a grid of scenarios x methods x seeds, resumably, and reports it (see
mlagents_modelreg.research.experiment).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import errno
import fnmatch
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Optional

from mlagents_modelreg.research.inspect_source import InspectError, inspect

if TYPE_CHECKING:
    from mlagents_modelreg.research.experiment import Grid


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mlagents-modelreg", description="Tools around mlagents-modelreg runs."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    check = commands.add_parser(
        "inspect",
        help="what a source run is, and whether its dynamics model is worth transferring "
        "(or, for a target run, how far its encoder agrees with the frozen model)",
        description=__doc__.split("\n\n")[2].strip() if __doc__ else None,
    )
    check.add_argument("source", help="run id, run or behaviour folder, or checkpoint.pt")
    check.add_argument("--env", help="the run's launcher (envs/NAME) or Unity build")
    check.add_argument("--steps", type=int, default=2000, help="environment steps to roll out")
    check.add_argument("--results-dir", default="results", help="where run ids are looked up")
    check.add_argument(
        "--model",
        help="measure this source run's model on the run's encoder instead of its own (e.g. on "
        "a single run: the control for a transfer target)",
    )
    check.add_argument(
        "--jump-start",
        type=int,
        default=0,
        metavar="EPISODES",
        help="also play this many deterministic test episodes with the source's policy head "
        "(--model, else the run's transfer_from) on the run's encoder, and with its own head",
    )
    pair = commands.add_parser(
        "align",
        help="pairs of target observations and source latents for mode time_aligned",
    )
    pair.add_argument("source", help="run id, run or behaviour folder, or checkpoint.pt")
    pair.add_argument("--source-env", required=True, help="the source's launcher or build")
    pair.add_argument("--target-env", required=True, help="the target's launcher or build")
    pair.add_argument("--out", type=Path, required=True, help="the .npz file to write")
    pair.add_argument(
        "--pairs", type=int, help="source decisions to record (default: 10%% of its steps)"
    )
    pair.add_argument("--seed", type=int, default=0, help="seed of both environments")
    pair.add_argument(
        "--target-seed", type=int, help="start the target from another seed (unaligned)"
    )
    pair.add_argument("--results-dir", default="results", help="where run ids are looked up")
    compare = commands.add_parser(
        "report",
        help="curves, a table with intervals and rank tests, and a plot of a results folder",
    )
    compare.add_argument("results_dir", type=Path, help="mlagents-learn's --results-dir")
    compare.add_argument("--out", type=Path, help="where to write (default RESULTS_DIR/report)")
    compare.add_argument("--at", type=int, nargs="*", default=[], help="budgets to report")
    compare.add_argument("--threshold", type=float, help="report the steps to this return")
    compare.add_argument(
        "--early",
        type=float,
        metavar="FRACTION",
        help="report the mean return over this first fraction of the budget (the jump start)",
    )
    compare.add_argument("--episodes", action="store_true", help="per-episode returns")
    compare.add_argument("--baseline", help="group to test against (default: the -single one)")
    compare.add_argument(
        "--also",
        type=Path,
        nargs="+",
        default=[],
        metavar="DIR",
        help="more results or curves folders whose runs join the report",
    )
    compare.add_argument(
        "--two-sided",
        action="store_true",
        help="also a two-sided rank test against the baseline (any difference)",
    )
    compare.add_argument(
        "--groups",
        nargs="+",
        metavar="GROUP",
        help="only these groups (run ids without -s<seed>, e.g. CartPolePixelsV0-transfer); "
        "the rank tests need the baseline among them",
    )
    compare.add_argument(
        "--exclude",
        nargs="+",
        default=[],
        metavar="PATTERN",
        help="leave out the runs whose ids match one of these shell-style patterns, e.g. "
        "'CartPolePixelsV0-transfer-s[01]' (a screen's seeds beside a grid's)",
    )
    compare.add_argument("--title", help="the summary's heading (default: the folder's name)")
    compare.add_argument(
        "--strict",
        action="store_true",
        help="write nothing and exit 1 if a file of a run cannot be read (without it: a "
        "warning per file, and the run left out and counted in the summary)",
    )
    compare.add_argument(
        "--name",
        help="added to each output's name (summary-NAME.md, curves-NAME.png, curves-NAME.csv)",
    )
    evaluation = commands.add_parser(
        "evaluate",
        help="test episodes of an exported .onnx policy, deterministic as the paper's",
    )
    evaluation.add_argument(
        "policy",
        type=Path,
        nargs="+",
        help="the .onnx a run exported (RUN/BEHAVIOUR.onnx); several (e.g. its checkpoints, "
        "RUN/BEHAVIOUR/BEHAVIOUR-*.onnx) play the same episodes and are ranked",
    )
    evaluation.add_argument(
        "--copy-best",
        type=Path,
        metavar="PATH",
        help="copy the policy of highest mean return to PATH (a .onnx file)",
    )
    evaluation.add_argument("--env", required=True, type=Path, help="envs/NAME or a Unity build")
    evaluation.add_argument("--episodes", type=_positive_int, default=10, help="episodes to run")
    evaluation.add_argument(
        "--seed", type=int, default=0, help="the environment's seed (and the sampling's)"
    )
    evaluation.add_argument(
        "--behavior", help="the behaviour to act for (default: the file's name, or the only one)"
    )
    evaluation.add_argument(
        "--stochastic", action="store_true", help="sample actions as in training"
    )
    grid = commands.add_parser(
        "experiment", help="run a grid of scenarios x methods x seeds, resumably, and report it"
    )
    grid.add_argument(
        "grid", type=Path, nargs="?", help="a grid file, e.g. trainer_configs/grids/*.yaml"
    )
    grid.add_argument("--results-dir", type=Path, help="default: results/grids/<grid name>")
    grid.add_argument("--base-port", type=int, default=5600)
    grid.add_argument(
        "--curves-dir",
        type=Path,
        help="also write each finished run's curve here as <run id>.csv (to commit)",
    )
    grid.add_argument(
        "--keep-runs",
        "--keep-sources",  # its name until 2026-12-18, when only sources were kept
        dest="keep_runs",
        type=Path,
        metavar="DIR",
        help="keep each finished run here, small enough to commit (a source's model for its "
        "targets, every run's final .onnx and curve), and take the finished runs the results "
        "folder lacks from here (a grid moved to another machine)",
    )
    grid.add_argument(
        "--only",
        nargs="+",
        metavar="PATTERN",
        help="run only the runs whose ids match one of these shell-style patterns, e.g. "
        "'HalfCheetahMoreSensor-*-s0' (the runs a machine's remaining hours can finish); "
        "give it after GRID (it takes every word after it)",
    )
    grid.add_argument(
        "--workers",
        type=_positive_int,
        metavar="N",
        help="runs at once (default: the grid file's workers)",
    )
    grid.add_argument(
        "--status",
        action="store_true",
        help="start nothing: print where each run of the grid stands in the results folder "
        "(finished, kept, started and at which step, failed, not started); with --only, "
        "those runs",
    )
    grid.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run each run as a Ray task on this cluster, or 'local' for a Ray instance here "
        "(needs pip install 'mlagents-modelreg[ray]')",
    )
    return parser


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _print_status(
    grid: Grid, results_dir: Path, keep_runs: Optional[Path], only: Optional[Sequence[str]]
) -> int:
    """Prints where each (selected) run of the grid stands; returns the exit status."""
    from mlagents_modelreg.research.grid_status import format_status, grid_status

    statuses = grid_status(grid, results_dir, keep_runs)
    if only is not None:
        statuses = [s for s in statuses if any(fnmatch.fnmatchcase(s.spec.run_id, p) for p in only)]
        if not statuses:
            print(
                f"mlagents-modelreg experiment: --only: expected patterns matching run ids of"
                f" this grid, got {' '.join(only)!r}",
                file=sys.stderr,
            )
            return 1
    print(format_status(statuses, results_dir, keep_runs))
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    """`mlagents-modelreg evaluate`: each policy's test episodes, ranked when several."""
    import shutil

    from mlagents_modelreg.research.evaluate import (
        EvaluateError,
        OnnxPolicy,
        best_evaluation,
        evaluate,
        ranking,
    )

    if args.copy_best is not None and args.copy_best.suffix != ".onnx":
        print(
            f"mlagents-modelreg evaluate: --copy-best: expected a path ending in .onnx, "
            f"got {str(args.copy_best)!r}",
            file=sys.stderr,
        )
        return 1
    try:  # every file read before the first episode of any
        for policy in args.policy:
            if not policy.is_file():
                raise EvaluateError(f"{policy}: expected an .onnx file, got none")
            OnnxPolicy(policy, deterministic=not args.stochastic)
    except EvaluateError as error:
        print(f"mlagents-modelreg evaluate: {error}", file=sys.stderr)
        return 1
    results = []
    for policy in args.policy:
        try:
            result = evaluate(
                policy,
                args.env,
                episodes=args.episodes,
                seed=args.seed,
                deterministic=not args.stochastic,
                behavior=args.behavior,
            )
        except EvaluateError as error:
            print(f"mlagents-modelreg evaluate: {error}", file=sys.stderr)
            return 1
        print(result.summary(), flush=True)
        results.append(result)
    if len(results) > 1:
        print(ranking(results))
    if args.copy_best is not None:
        best = best_evaluation(results)
        if args.copy_best.exists() and args.copy_best.samefile(best.policy):
            print(f"{best.policy} is the best already; nothing copied")
        else:
            args.copy_best.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(best.policy, args.copy_best)
            print(f"copied {best.policy} to {args.copy_best}")
    return 0


def _experiment(args: argparse.Namespace) -> int:
    from mlagents.trainers.exception import TrainerConfigError

    from mlagents_modelreg.research.experiment import (
        GridError,
        default_results_dir,
        describe,
        load_grid,
        run_grid,
        stopped_line,
    )
    from mlagents_modelreg.research.ray_runs import RayUnavailableError
    from mlagents_modelreg.runtime import children
    from mlagents_modelreg.trainers.torch_threads import torch_threads

    if args.grid is None:
        swallowed = [word for word in args.only or () if word.endswith((".yaml", ".yml"))]
        where = (
            f" (--only takes every word after it, and took {swallowed[0]!r}: give GRID first)"
            if swallowed
            else ""
        )
        print(
            f"mlagents-modelreg experiment: GRID: expected a grid file, got none{where}",
            file=sys.stderr,
        )
        return 2
    try:
        grid = load_grid(args.grid)
        if args.workers is not None:
            grid = dataclasses.replace(grid, workers=args.workers)
        results_dir = args.results_dir or default_results_dir(grid)
        if args.status:
            return _print_status(grid, results_dir, args.keep_runs, args.only)
        torch_threads()  # a bad value would fail every run after its retries: refuse it once
        print(describe(grid), flush=True)
        # Ray runs its tasks on its own nodes: a signal there stops this process as before.
        stopping = (
            children.stop_handlers(lambda line: print(line, flush=True))
            if args.ray is None
            else contextlib.nullcontext()
        )
        with stopping:
            failures = run_grid(
                grid,
                results_dir,
                base_port=args.base_port,
                print_line=lambda line: print(line, flush=True),
                ray_address=args.ray,
                curves_dir=args.curves_dir,
                keep_runs=args.keep_runs,
                only=args.only,
            )
    except (GridError, RayUnavailableError, TrainerConfigError) as error:
        print(f"mlagents-modelreg experiment: {error}", file=sys.stderr)
        return 1
    except children.RunsStoppedError as stopped:
        print(f"mlagents-modelreg experiment: {stopped_line(stopped)}", file=sys.stderr)
        return 130 if stopped.reason.startswith("SIGINT") else 143
    except OSError as error:
        if error.errno not in (errno.ENOSPC, errno.EDQUOT):
            raise
        where = f" while writing {error.filename}" if error.filename else ""
        print(
            f"mlagents-modelreg experiment: {error.strerror}{where}: the grid stopped; the runs"
            " keep what they saved (written whole); free some space and run the same command"
            " again to go on",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:  # with --ray, where the stop is not passed on to the tasks
        print(
            "mlagents-modelreg experiment: interrupted (Ctrl-C); a run that did not save"
            " resumes from its last checkpoint: run the same command again to go on",
            file=sys.stderr,
        )
        return 130
    if failures:
        print(
            f"{len(failures)} run(s) failed; their logs are listed in failed.txt", file=sys.stderr
        )
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command; returns the exit status (1 with a message on bad input)."""
    args = _parser().parse_args(argv)
    if args.command == "inspect":
        if args.steps < 1:
            print(
                f"mlagents-modelreg inspect: --steps: expected >= 1, got {args.steps}",
                file=sys.stderr,
            )
            return 1
        if args.jump_start < 0:
            print(
                "mlagents-modelreg inspect: --jump-start: expected a number of episodes >= 0, "
                f"got {args.jump_start}",
                file=sys.stderr,
            )
            return 1
        try:
            print(
                inspect(
                    args.source,
                    env=args.env,
                    steps=args.steps,
                    results_dir=args.results_dir,
                    model=args.model,
                    jump_start_episodes=args.jump_start,
                )
            )
        except InspectError as error:
            print(f"mlagents-modelreg inspect: {error}", file=sys.stderr)
            return 1
    elif args.command == "align":
        from mlagents_modelreg.research.alignment_rollouts import write_alignment

        if args.pairs is not None and args.pairs < 1:
            print(
                f"mlagents-modelreg align: --pairs: expected >= 1, got {args.pairs}",
                file=sys.stderr,
            )
            return 1
        try:
            print(
                write_alignment(
                    args.source,
                    source_env=args.source_env,
                    target_env=args.target_env,
                    out=args.out,
                    pairs=args.pairs,
                    seed=args.seed,
                    target_seed=args.target_seed,
                    results_dir=args.results_dir,
                )
            )
        except InspectError as error:
            print(f"mlagents-modelreg align: {error}", file=sys.stderr)
            return 1
    elif args.command == "experiment":
        return _experiment(args)
    elif args.command == "evaluate":
        return _evaluate(args)
    elif args.command == "report":
        from mlagents_modelreg.research.report import ReportOptionError, UnreadableDataError, report

        try:
            paths = report(
                args.results_dir,
                args.out or args.results_dir / "report",
                args.at,
                by_episode=args.episodes,
                threshold=args.threshold,
                baseline=args.baseline,
                groups=args.groups,
                title=args.title,
                name=args.name,
                strict=args.strict,
                early=args.early,
                also=args.also,
                two_sided=args.two_sided,
                exclude=args.exclude,
            )
        except (FileNotFoundError, ReportOptionError, UnreadableDataError) as error:
            print(f"mlagents-modelreg report: {error}", file=sys.stderr)
            return 1
        print(paths[1].read_text())
        print("wrote " + ", ".join(str(p) for p in paths))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The `mlagents-modelreg` command: tools around mlagents-learn runs of this package.

    mlagents-modelreg inspect SOURCE [--env envs/3DBall] [--steps 2000] [--results-dir results]

`inspect` says what a source run is and, given its environment, how well its dynamics model
predicts fresh rollouts of its own policy (see mlagents_modelreg.inspect_source).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from mlagents_modelreg.inspect_source import InspectError, inspect


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mlagents-modelreg", description="Tools around mlagents-modelreg runs."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    check = commands.add_parser(
        "inspect",
        help="what a source run is, and whether its dynamics model is worth transferring",
        description=__doc__.split("\n\n")[2].strip() if __doc__ else None,
    )
    check.add_argument("source", help="run id, run or behaviour folder, or checkpoint.pt")
    check.add_argument("--env", help="the source's launcher (envs/NAME) or Unity build")
    check.add_argument("--steps", type=int, default=2000, help="environment steps to roll out")
    check.add_argument("--results-dir", default="results", help="where run ids are looked up")
    return parser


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
        try:
            print(
                inspect(args.source, env=args.env, steps=args.steps, results_dir=args.results_dir)
            )
        except InspectError as error:
            print(f"mlagents-modelreg inspect: {error}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

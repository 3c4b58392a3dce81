"""Wall time per 10k steps of dqn_modelreg on CartPolePixelsV0: both update paths, transports.

ML-Agents ships no DQN, so the baseline is dqn_modelreg single itself on the `mlagents`
update path (ML-Agents' thread count, this package's transport; with
``--ml-agents-transport`` also with MLAGENTS_MODELREG_FAST_TRANSPORT=0: ML-Agents' request
parser, Pipe and busy wait, float observations); then single and transfer on each
``--backends`` path and ``--threads`` count. In one invocation on one machine: a short
CartPole source run (state observations, `CartPole.yaml`), then the target runs on
`envs/CartPolePixelsV0` with the shipped `CartPolePixels_*.yaml`. Figures from each run's
timers.json, as benchmarks/sac_speed.py.

    python benchmarks/dqn_speed.py --steps 3000 --threads 1 2
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import SpeedVariant, backend_variants, compare_speed, print_speed_tables, with_backend

from mlagents_modelreg.host.fast_transport import FAST_TRANSPORT_VARIABLE
from mlagents_modelreg.trainers.update_backend import UPDATE_BACKENDS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="agent steps per target run")
    parser.add_argument("--base-port", type=int, default=7900)
    parser.add_argument(
        "--backends", nargs="+", choices=UPDATE_BACKENDS, default=list(UPDATE_BACKENDS)
    )
    parser.add_argument("--threads", nargs="+", type=int, default=[1], help="torch threads")
    parser.add_argument(
        "--ml-agents-transport",
        action="store_true",
        help="also the baseline with ML-Agents' own transport",
    )
    args = parser.parse_args(argv)
    if any(threads < 1 for threads in args.threads):
        parser.error(f"--threads: expected positive integers, got {args.threads}")
    baseline = with_backend("mlagents")
    variants = [
        SpeedVariant("dqn_modelreg single, mlagents path", "CartPolePixels_single.yaml", baseline)
    ]
    if args.ml_agents_transport:
        variants.append(
            SpeedVariant(
                "dqn_modelreg single, mlagents path, ML-Agents' transport",
                "CartPolePixels_single.yaml",
                baseline,
                {FAST_TRANSPORT_VARIABLE: "0"},
            )
        )
    variants += backend_variants(
        "dqn_modelreg", lambda method: f"CartPolePixels_{method}.yaml", args.threads, args.backends
    )
    rows = compare_speed(
        ("CartPole.yaml", "CartPoleV0"), "CartPolePixelsV0", variants, args.steps, args.base_port
    )
    print_speed_tables("CartPolePixelsV0", rows, "baseline / this")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

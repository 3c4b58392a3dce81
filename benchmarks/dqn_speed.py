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

from common import (
    SpeedVariant,
    add_speed_arguments,
    compare_speed,
    print_speed_tables,
    speed_variants,
    with_backend,
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="agent steps per target run")
    parser.add_argument("--base-port", type=int, default=7900)
    add_speed_arguments(parser)
    args = parser.parse_args(argv)
    baseline = SpeedVariant(
        "dqn_modelreg single, mlagents path",
        "CartPolePixels_single.yaml",
        with_backend("mlagents"),
    )
    variants = speed_variants(
        parser, args, baseline, "dqn_modelreg", lambda method: f"CartPolePixels_{method}.yaml"
    )
    rows = compare_speed(
        ("CartPole.yaml", "CartPoleV0"), "CartPolePixelsV0", variants, args.steps, args.base_port
    )
    print_speed_tables("CartPolePixelsV0", rows, "baseline / this")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

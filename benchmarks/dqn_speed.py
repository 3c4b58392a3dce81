"""Wall time per 10k steps of dqn_modelreg on CartPolePixelsV0, ML-Agents transport vs ours.

ML-Agents ships no DQN, so the baseline is dqn_modelreg single itself with
MLAGENTS_MODELREG_FAST_TRANSPORT=0 (ML-Agents' request parser, Pipe and busy wait, float
observations); then single and transfer with this package's transport. In one invocation on
one machine: a short CartPole source run (state observations, `CartPole.yaml`), then the
three target runs on `envs/CartPolePixelsV0` with the shipped `CartPolePixels_*.yaml`.
Figures from each run's timers.json, as benchmarks/sac_speed.py.

    python benchmarks/dqn_speed.py --steps 3000
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import SpeedVariant, compare_speed, print_speed_tables

from mlagents_modelreg.host.fast_transport import FAST_TRANSPORT_VARIABLE


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="agent steps per target run")
    parser.add_argument("--base-port", type=int, default=7900)
    args = parser.parse_args(argv)
    variants = [
        SpeedVariant(
            "dqn_modelreg single, ML-Agents' transport",
            "CartPolePixels_single.yaml",
            environment={FAST_TRANSPORT_VARIABLE: "0"},
        ),
        SpeedVariant("dqn_modelreg single", "CartPolePixels_single.yaml"),
        SpeedVariant("dqn_modelreg transfer", "CartPolePixels_transfer.yaml", transfer=True),
    ]
    rows = compare_speed(
        ("CartPole.yaml", "CartPoleV0"), "CartPolePixelsV0", variants, args.steps, args.base_port
    )
    print_speed_tables("CartPolePixelsV0", rows, "ML-Agents' transport / this")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Wall time per 10k steps: ML-Agents' sac as shipped against sac_modelreg single and transfer.

For each scenario, in one invocation on one machine: a short source run (its quality does not
change the cost of a step), then, on the target launcher and the target's shipped config,
- ``stock sac``: trainer_type sac with the same SAC settings, MLAGENTS_MODELREG_FAST_TRANSPORT=0
  (ML-Agents' request parser, Pipe and busy wait), ML-Agents' replay buffer;
- ``sac_modelreg single`` and ``sac_modelreg transfer`` with this package's transport.
Figures from each run's timers.json (``TrainerController.advance``, so start-up is left out),
the optimizer's update count, the trainer process's peak RSS, and where advance's time went
(stepping the environment, processing trajectories, sampling, the update).

    python benchmarks/sac_speed.py 3dball --steps 12000
    python benchmarks/sac_speed.py halfcheetah --steps 3000
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import SpeedVariant, as_stock_sac, compare_speed, print_speed_tables

from mlagents_modelreg.host.fast_transport import FAST_TRANSPORT_VARIABLE

# scenario: (source config, source launcher, target config prefix, target launcher)
SCENARIOS = {
    "3dball": ("3DBall.yaml", "3DBall", "3DBallHard", "3DBallHard"),
    "halfcheetah": (
        "HalfCheetah.yaml",
        "HalfCheetah",
        "HalfCheetahMoreSensor",
        "HalfCheetahMoreSensor",
    ),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", choices=sorted(SCENARIOS))
    parser.add_argument("--steps", type=int, default=12000, help="agent steps per target run")
    parser.add_argument("--base-port", type=int, default=6900)
    args = parser.parse_args(argv)
    source_config, source_env, prefix, target_env = SCENARIOS[args.scenario]
    variants = [
        SpeedVariant(
            "stock sac", f"{prefix}_single.yaml", as_stock_sac, {FAST_TRANSPORT_VARIABLE: "0"}
        ),
        SpeedVariant("sac_modelreg single", f"{prefix}_single.yaml"),
        SpeedVariant("sac_modelreg transfer", f"{prefix}_transfer.yaml", transfer=True),
    ]
    rows = compare_speed(
        (source_config, source_env), target_env, variants, args.steps, args.base_port
    )
    print_speed_tables(target_env, rows, "stock / this")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

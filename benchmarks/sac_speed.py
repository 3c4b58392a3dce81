"""Wall time per 10k steps: ML-Agents' sac against sac_modelreg single and transfer, both paths.

For each scenario, in one invocation on one machine: a short source run (its quality does not
change the cost of a step), then, on the target launcher and the target's shipped config,
- ``stock sac``: trainer_type sac with the same SAC settings as a user runs it with this
  package installed: ML-Agents' update and replay buffer, ML-Agents' thread count (one on
  two cores), this package's transport;
- ``stock sac, ML-Agents' transport`` (``--ml-agents-transport``): the same with
  MLAGENTS_MODELREG_FAST_TRANSPORT=0 (ML-Agents' request parser, Pipe and busy wait);
- ``sac_modelreg single`` and ``sac_modelreg transfer`` on each ``--backends`` path
  (`update_backend`) and each ``--threads`` count (MLAGENTS_MODELREG_TORCH_THREADS).
Figures from each run's timers.json (``TrainerController.advance``, so start-up is left out),
the optimizer's update count, the trainer process's peak RSS, and where advance's time went
(stepping the environment, processing trajectories, sampling, the update).

    python benchmarks/sac_speed.py 3dball --steps 12000
    python benchmarks/sac_speed.py halfcheetah --steps 3000 --threads 1 2
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import (
    SpeedVariant,
    add_speed_arguments,
    as_stock_sac,
    compare_speed,
    print_speed_tables,
    speed_variants,
)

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
    add_speed_arguments(parser)
    args = parser.parse_args(argv)
    source_config, source_env, prefix, target_env = SCENARIOS[args.scenario]
    baseline = SpeedVariant("stock sac", f"{prefix}_single.yaml", as_stock_sac)
    variants = speed_variants(
        parser, args, baseline, "sac_modelreg", lambda method: f"{prefix}_{method}.yaml"
    )
    rows = compare_speed(
        (source_config, source_env), target_env, variants, args.steps, args.base_port
    )
    print_speed_tables(target_env, rows, "stock / this")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

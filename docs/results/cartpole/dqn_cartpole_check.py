"""DQN alone (dqn_modelreg, mode single) on CartPole-v0 from state: does it reach 195+?

Runs trainer_configs/CartPole.yaml (200-step episodes, envs/CartPoleV0) with `mode: single`
(no regulariser) for each seed, two at a time, and prints per seed the best and last mean of
10 (and 100) consecutive episodes from episodes.csv. `--schedule linear` decays the learning
rate to 0 at max_steps, which keeps the final policy from unlearning (DQN on CartPole
oscillates at a constant rate).

    .venv/bin/python docs/results/cartpole/dqn_cartpole_check.py --seeds 0 1 --schedule linear
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from mlagents_modelreg.research.runs import RunSpec, run_parallel
from mlagents_modelreg.trainers.episode_log import read_episode_returns


def _windows(returns: list[float], size: int) -> list[float]:
    return [statistics.mean(returns[i - size : i]) for i in range(size, len(returns) + 1)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--steps", type=int, default=30000)
    parser.add_argument("--schedule", choices=["constant", "linear"], default="linear")
    parser.add_argument("--results-dir", type=Path, default=Path("results/dqn-check"))
    parser.add_argument("--base-port", type=int, default=6400)
    args = parser.parse_args()
    specs = [
        RunSpec(
            "CartPole.yaml",
            "CartPoleV0",
            f"CartPole-dqn-{args.schedule}-s{seed}",
            args.steps,
            seed,
            summary_freq=1000,
            overrides={"mode": "single", "learning_rate_schedule": args.schedule},
        )
        for seed in args.seeds
    ]

    results = run_parallel(specs, results_dir=args.results_dir.resolve(), base_port=args.base_port)
    for result in results:
        returns = read_episode_returns(str(result.run_dir / "CartPoleV0"))
        if len(returns) < 10:
            print(f"{result.spec.run_id}: exit {result.returncode}, {len(returns)} episodes")
            continue
        tens, hundreds = _windows(returns, 10), _windows(returns, 100)
        best_hundred = f"{max(hundreds):.1f}" if hundreds else "n/a"
        print(
            f"{result.spec.run_id}: exit {result.returncode}, {len(returns)} episodes; "
            f"10-episode mean best {max(tens):.1f}, last {tens[-1]:.1f}; "
            f"100-episode mean best {best_hundred}"
        )


if __name__ == "__main__":
    main()

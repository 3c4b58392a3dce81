"""Sanity numbers for the MuJoCo 3DBall stand-ins: random play, a hand-written PD controller, speed.

Run with ``python docs/results/3dball/ball3d_sanity.py``. Unity's 3DBall with random actions
ends episodes after a few dozen decisions; a decent controller keeps the ball up for all 1000
decisions (return about 100).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from mlagents_modelreg.envs.ball3d import MAX_DECISIONS, Ball3DVectorEnv, make_ball3d

Policy = Callable[[Any, np.random.Generator], np.ndarray]


def pd_controller(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Tilts the cube so that the ball rolls back to its centre (3DBall observations).

    A positive action 0 raises the cube's +x side (ball rolls to -x); a positive action 1 lowers
    its +z side (ball rolls to +z).
    """
    rot_z, rot_x, dx, dz, vx, vz = (obs[:, i] for i in (0, 1, 2, 4, 5, 7))
    a0 = 20.0 * (0.05 * dx + 0.1 * vx - rot_z)
    a1 = 20.0 * (-(0.05 * dz + 0.1 * vz) - rot_x)
    return np.clip(np.stack((a0, a1), axis=1), -1.0, 1.0)


def random_policy(num_areas: int) -> Policy:
    """A policy drawing uniform random actions in [-1, 1] for ``num_areas`` areas."""

    def act(obs: object, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(-1.0, 1.0, (num_areas, 2))

    return act


def episodes(env: Ball3DVectorEnv, policy: Policy, decisions: int, seed: int) -> dict[str, float]:
    """Runs ``decisions`` vector steps and summarises the episodes that ended.

    Returns:
        Number of episodes, mean length in decisions, mean return, share truncated at 1000.
    """
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    ret = np.zeros(env.num_envs)
    length = np.zeros(env.num_envs, dtype=np.int64)
    running = np.ones(env.num_envs, dtype=bool)
    lengths, returns, truncs = [], [], []
    for _ in range(decisions):
        obs, reward, term, trunc, _ = env.step(policy(obs, rng))
        ret += reward
        length += running
        for i in np.flatnonzero(term | trunc):
            lengths.append(length[i])
            returns.append(ret[i])
            truncs.append(bool(trunc[i]))
        running = ~(term | trunc)
        ret[~running] = 0.0
        length[~running] = 0
    return {
        "episodes": len(lengths),
        "mean_length": float(np.mean(lengths)),
        "mean_return": float(np.mean(returns)),
        "truncated_share": float(np.mean(truncs)),
    }


def throughput(name: str, num_areas: int, decisions: int) -> float:
    """Vector steps per second with random actions (actions drawn beforehand)."""
    env = make_ball3d(name, num_areas=num_areas, seed=0)
    env.reset()
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (decisions, num_areas, 2))
    env.step(actions[0])
    start = time.perf_counter()
    for act in actions:
        env.step(act)
    return decisions / (time.perf_counter() - start)


def main() -> None:
    """Prints the three sanity checks."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--areas", type=int, default=12)
    parser.add_argument("--random-decisions", type=int, default=3000)
    parser.add_argument("--pd-decisions", type=int, default=5000)
    parser.add_argument("--speed-decisions", type=int, default=5000)
    args = parser.parse_args()

    for name in ("3DBall", "3DBallHard"):
        env = make_ball3d(name, num_areas=args.areas)
        stats = episodes(env, random_policy(args.areas), args.random_decisions, seed=0)
        print(
            f"(a) {name} random actions: {stats['episodes']} episodes, mean length "
            f"{stats['mean_length']:.1f} decisions, mean return {stats['mean_return']:.2f}"
        )
    stats = episodes(Ball3DVectorEnv(num_areas=args.areas), pd_controller, args.pd_decisions, 1)
    print(
        f"(b) 3DBall PD controller: {stats['episodes']} episodes, mean length "
        f"{stats['mean_length']:.1f} decisions, mean return {stats['mean_return']:.2f}, "
        f"{100 * stats['truncated_share']:.0f}% reached {MAX_DECISIONS} decisions"
    )
    for name in ("3DBall", "3DBallHard"):
        rate = throughput(name, args.areas, args.speed_decisions)
        print(
            f"(c) {name}, {args.areas} areas: {rate:.0f} vector steps/s "
            f"= {rate * args.areas:.0f} agent decisions/s = {rate * args.areas * 5:.0f} "
            "area physics steps/s"
        )


if __name__ == "__main__":
    main()

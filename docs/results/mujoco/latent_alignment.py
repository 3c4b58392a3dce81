"""How well each target run's latent determines the source's latent on the same states.

The paper's argument for transfer is that a target encoder trained with the frozen source
model lands in (a linear image of) the source's latent space. This measures it where the
target's observation extends the source's (the more-sensor scenarios: the source's
observation is the first `--source-obs` entries of the target's): the first target's policy
is rolled out in the target environment (seeded), every target's encoder and the source's
encoder encode the same states, and a ridge regression from each target latent to the source
latent is fitted on half of the states and scored (R^2 over all latent dimensions) on the
other half. A single run is the control: a latent space that carries the same state
information without being pulled towards the source's.

    .venv/bin/python docs/results/mujoco/latent_alignment.py \
        SOURCE_RUN TARGET_RUN [TARGET_RUN ...] \
        --source-env envs/HalfCheetah --env envs/HalfCheetahMoreSensor --source-obs 17
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from mlagents_modelreg.launchers.via_host import started_via_host
from mlagents_modelreg.research.rollouts import behavior_named, rebuild_policy, step_through


def held_out_r2(
    inputs: np.ndarray, targets: np.ndarray, *, seed: int = 0, ridge: float = 1e-3
) -> float:
    """R^2 on held-out rows of a ridge regression of `targets` on `inputs` (with a bias).

    Args:
        inputs: (n, a) predictors.
        targets: (n, b) values to predict.
        seed: Seed of the random half split.
        ridge: L2 penalty, relative to the mean diagonal of the inputs' Gram matrix.

    Returns:
        1 - (squared error on the held-out half) / (its squared deviation from the
        training half's mean), summed over the target dimensions.
    """
    order = np.random.default_rng(seed).permutation(len(inputs))
    train, test = order[: len(order) // 2], order[len(order) // 2 :]
    x = np.hstack([inputs, np.ones((len(inputs), 1))])
    gram = x[train].T @ x[train]
    penalty = ridge * np.trace(gram) / len(gram) * np.eye(len(gram))
    weights = np.linalg.solve(gram + penalty, x[train].T @ targets[train])
    error = ((x[test] @ weights - targets[test]) ** 2).sum()
    spread = ((targets[test] - targets[train].mean(axis=0)) ** 2).sum()
    return float(1.0 - error / spread)


def _run(run_dir: Path) -> tuple[dict[str, Any], str, Path]:
    """(configuration, behaviour, checkpoint) of a run folder (a kept run counts)."""
    configuration = run_dir / "configuration.yaml"
    if not configuration.is_file():
        raise SystemExit(f"{configuration}: expected the run's configuration, got none")
    config = yaml.safe_load(configuration.read_text())
    (behavior,) = list(config.get("behaviors") or {})
    checkpoint = run_dir / behavior / "checkpoint.pt"
    if not checkpoint.is_file():
        raise SystemExit(f"{checkpoint}: expected the run's checkpoint, got none")
    return config, behavior, checkpoint


def _spec_of(launcher: Path) -> Any:
    with tempfile.TemporaryDirectory() as logs, started_via_host(launcher, logs) as env:
        env.reset()
        return env.behavior_specs[behavior_named(env, None)]


def main() -> int:
    """Prints each target's held-out R^2; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("source", type=Path, help="the source run folder (kept copies count)")
    parser.add_argument("targets", type=Path, nargs="+", help="target run folders")
    parser.add_argument("--source-env", type=Path, required=True, help="the source's launcher")
    parser.add_argument("--env", type=Path, required=True, help="the targets' launcher")
    parser.add_argument("--source-obs", type=int, required=True, help="source observation size")
    parser.add_argument("--steps", type=int, default=4000, help="environment steps to roll out")
    parser.add_argument("--seed", type=int, default=0, help="environment and split seed")
    args = parser.parse_args()
    source_config, source_behavior, source_checkpoint = _run(args.source)
    source = rebuild_policy(
        str(source_checkpoint), source_config, source_behavior, _spec_of(args.source_env)
    )
    observations: list[np.ndarray] = []
    with (
        torch.random.fork_rng(),
        tempfile.TemporaryDirectory() as logs,
        started_via_host(args.env, logs, seed=args.seed) as env,
    ):
        torch.manual_seed(args.seed)
        env.reset()
        name = behavior_named(env, None)
        spec = env.behavior_specs[name]
        targets = []
        for run_dir in args.targets:
            config, behavior, checkpoint = _run(run_dir)
            targets.append(rebuild_policy(str(checkpoint), config, behavior, spec))

        def act(_index: int, decisions: Any) -> Any:
            observations.append(decisions.obs[0].copy())
            return targets[0].get_action(decisions).env_action

        for _ in step_through(env, name, args.steps, act):
            pass
    states = torch.as_tensor(np.concatenate(observations))
    if states.shape[1] < args.source_obs:
        print(f"--source-obs: expected at most {states.shape[1]}, got {args.source_obs}")
        return 1
    with torch.no_grad():
        source_latent = source.actor.network_body.encode([states[:, : args.source_obs]])
        print(f"{len(states)} states from {args.steps} steps of {args.targets[0].name}'s policy")
        for run_dir, target in zip(args.targets, targets, strict=True):
            target_latent = target.actor.network_body.encode([states])
            score = held_out_r2(target_latent.numpy(), source_latent.numpy(), seed=args.seed)
            print(f"{run_dir.name}: source latent from this latent, held-out R^2 {score:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

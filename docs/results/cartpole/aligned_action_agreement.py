"""Does a time-aligned encoder carry the source's greedy actions? (CartPolePixelsV0, DQN)

For a time_aligned_reuse target stopped before its first update (its encoder fitted to the
pairs, its Q head the source's), reads the pairs file the run was fitted on and prints, in
eval mode (running statistics, as the policy acts) and in train mode (batch statistics, as
it was fitted): the squared error between the run's latents and the source's, summed over
the latent's dimensions and averaged over pairs, against the source latents' spread (the
error of giving every pair the mean source latent); and how often the Q head's greedy
action on the run's latent is the one it takes on the source's latent (0.5: chance).

    .venv/bin/python docs/results/cartpole/aligned_action_agreement.py \
        --run <run folder> --pairs <source run>/alignment-CartPolePixelsV0.npz
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
import yaml
from mlagents.plugins.trainer_type import register_trainer_plugins
from mlagents.trainers.settings import RunOptions
from mlagents_envs.base_env import ActionSpec, DimensionProperty, ObservationSpec, ObservationType

from mlagents_modelreg.method.networks import ModelRegQNetwork

BATCH = 256


def load_q_network(run: Path, frame_shape: tuple[int, ...]) -> tuple[ModelRegQNetwork, dict, Path]:
    """A CartPolePixelsV0 DQN run's Q-network, rebuilt from its config and checkpoint.

    Returns:
        The network (its "Policy" state loaded), the whole checkpoint, and its path.
    """
    register_trainer_plugins()
    options = RunOptions.from_dict(yaml.safe_load((run / "configuration.yaml").read_text()))
    ((behavior, settings),) = options.behaviors.items()
    spec = ObservationSpec(
        frame_shape,
        (DimensionProperty.NONE,) + (DimensionProperty.TRANSLATIONAL_EQUIVARIANCE,) * 2,
        ObservationType.DEFAULT,
        "CameraSensor",
    )
    network = ModelRegQNetwork(
        [spec],
        settings.network_settings,
        ActionSpec.create_discrete((2,)),
        **settings.hyperparameters.network_kwargs(),
    )
    path = run / behavior / "checkpoint.pt"
    state = torch.load(path, map_location="cpu", weights_only=False)
    network.load_state_dict(state["Policy"])
    return network, state, path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True, help="the target's run folder")
    parser.add_argument("--pairs", type=Path, required=True, help="the alignment .npz")
    parser.add_argument("--count", type=int, default=1024, help="pairs to use")
    args = parser.parse_args()
    pairs = np.load(args.pairs)
    observations = torch.as_tensor(pairs["observation_0"][: args.count], dtype=torch.float32)
    source = torch.as_tensor(pairs["source_latent"][: args.count], dtype=torch.float32)
    network, _, _ = load_q_network(args.run, tuple(observations.shape[1:]))
    spread = ((source - source.mean(0)) ** 2).sum(1).mean().item()
    with torch.no_grad():
        source_actions = network.q_values_of_latent(source).argmax(1)
        for mode in ("eval", "train"):
            network.train(mode == "train")
            latents = torch.cat(
                [
                    network.network_body.encode([observations[i : i + BATCH]])
                    for i in range(0, len(observations), BATCH)
                ]
            )
            error = ((latents - source) ** 2).sum(1).mean().item()
            actions = network.q_values_of_latent(latents).argmax(1)
            agreement = (actions == source_actions).float().mean().item()
            print(
                f"{args.run.name} {mode}: squared error {error:.5f} against the source latents' "
                f"spread {spread:.5f} ({100 * (1 - error / spread):.0f}% explained); greedy "
                f"action agreement {agreement:.3f}"
            )


if __name__ == "__main__":
    main()

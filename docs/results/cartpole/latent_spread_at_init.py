"""Latent spread at initialisation of the `pixel_encoder: paper` Q-network on CartPole frames.

Collects random-policy observations of the CartPolePixelsV0 env spec (gymnasium CartPole with
the vec_to_pixel wrapper: 40x90 crop around the cart, frame differences) and prints, for a
few network seeds, the mean pairwise cosine and the mean squared distance to the mean of the
L2-normalised latents of those frames (regularizer.latent_spread), in train mode (batch
statistics, as the online network trains) and eval mode (running statistics, as the target
network and the exported model act), at initialisation and after the running statistics
have seen 50 batches. Run it on a checkout before issue 8 to measure the old
encoder (no BatchNorm; train and eval modes agree there). With ``--checkpoints``, the same
for trained Q-networks: each run's checkpoint.pt (dqn_modelreg on CartPolePixelsV0).

    .venv/bin/python docs/results/cartpole/latent_spread_at_init.py --frames 400 --seeds 0 1 2
    .venv/bin/python docs/results/cartpole/latent_spread_at_init.py --checkpoints \
        results/CartPolePixelsV0-single-s*/CartPolePixelsV0/checkpoint.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from mlagents.trainers.settings import NetworkSettings
from mlagents_envs.base_env import ActionSpec, DimensionProperty, ObservationSpec, ObservationType

from mlagents_modelreg.envs.wrappers import WRAPPERS
from mlagents_modelreg.launchers.spec import load_spec
from mlagents_modelreg.method.networks import ModelRegQNetwork
from mlagents_modelreg.method.regularizer import latent_spread
from mlagents_modelreg.paths import ENV_DIR

SPEC = ENV_DIR / "CartPolePixelsV0.env.yaml"


def frames(count: int, seed: int) -> np.ndarray:
    """`count` observations (channels first) of random-policy CartPolePixels episodes."""
    spec = load_spec(SPEC)
    env = gym.make(spec.id, render_mode="rgb_array", **spec.kwargs)
    for wrapper in spec.wrappers:
        env = WRAPPERS[wrapper.name](env, **wrapper.kwargs)
    rng = np.random.default_rng(seed)
    observations = []
    observation, _ = env.reset(seed=seed)
    while len(observations) < count:
        observations.append(observation)
        observation, _, terminated, truncated, _ = env.step(int(rng.integers(2)))
        if terminated or truncated:
            observation, _ = env.reset()
    env.close()
    images = np.asarray(observations, dtype=np.float32)
    return images if images.shape[1] in (1, 3) else images.transpose(0, 3, 1, 2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=400)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--latent-size", type=int, default=16)
    parser.add_argument("--checkpoints", type=Path, nargs="*", default=[])
    args = parser.parse_args()
    images = torch.as_tensor(frames(args.frames, seed=0))
    nonzero = (images != 0).float().mean().item()
    print(f"{len(images)} frames {tuple(images.shape[1:])}, {100 * nonzero:.1f}% non-zero pixels")
    observation = ObservationSpec(
        shape=tuple(images.shape[1:]),
        dimension_property=(DimensionProperty.NONE,)
        + (DimensionProperty.TRANSLATIONAL_EQUIVARIANCE,) * 2,
        observation_type=ObservationType.DEFAULT,
        name="CameraSensor",
    )
    settings = NetworkSettings(hidden_units=32, num_layers=1, normalize=False)

    def network() -> ModelRegQNetwork:
        return ModelRegQNetwork(
            [observation],
            settings,
            ActionSpec.create_discrete((2,)),
            latent_size=args.latent_size,
            policy_head_layers=1,
            pixel_encoder="paper",
        )

    for path in args.checkpoints:
        trained = network()
        state = torch.load(path, map_location="cpu", weights_only=True)
        trained.load_state_dict(state["Policy"])
        for mode in ("train", "eval"):
            trained.network_body.train(mode == "train")
            with torch.no_grad():
                spread = latent_spread(trained.network_body.encode([images]))
            print(
                f"{path} {mode}: mean pairwise cosine {spread.mean_pairwise_cosine:.3f}, "
                f"mean squared distance to mean {spread.mean_squared_distance:.3f}"
            )
    if args.checkpoints:
        return
    for seed in args.seeds:
        torch.manual_seed(seed)
        body = network().network_body
        generator = torch.Generator().manual_seed(seed)
        for mode in ("train", "eval at init", "eval after 50 batches"):
            if mode == "eval after 50 batches":
                # Running statistics of 50 train-mode passes on batches of 128 frames (about
                # what the online network has after 50 updates, or 25 with o and o').
                body.train(True)
                with torch.no_grad():
                    for _ in range(50):
                        body.encode(
                            [images[torch.randint(len(images), (128,), generator=generator)]]
                        )
            body.train(mode == "train")
            with torch.no_grad():
                spread = latent_spread(body.encode([images]))
            print(
                f"seed {seed} {mode}: mean pairwise cosine {spread.mean_pairwise_cosine:.3f}, "
                f"mean squared distance to mean {spread.mean_squared_distance:.3f}"
            )


if __name__ == "__main__":
    main()

"""How much the new inputs add to an inherited actor's first layer, checkpoint by checkpoint.

In mode inherit the first-layer weights of the new inputs start at 0 (trainers/inherit.py).
For each checkpoint of a run, the actor's first layer is split into the columns of the old
inputs (the first `--old-columns` of observation 0) and the rest, and each part's contribution
to the layer's output (before its bias) is measured on the observations of the run's saved
replay buffer (the newest `--rows`), normalised as the checkpoint's normaliser does (clipped at
+-5): root mean square over rows and units. Needs a results folder saved with
`save_replay_buffer: true` (a kept run holds no buffer).

    .venv/bin/python docs/results/hopper/new_input_share.py \
        RESULTS/hopper/HopperMoreSensor-inheritholdactor-s0/HopperMoreSensor --old-columns 11
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import h5py
import numpy as np
import torch

FIRST_LAYER = "network_body._body_endoder.seq_layers.0.weight"
NORMALIZER = "network_body.observation_encoder.processors.0.normalizer."


def contributions(
    checkpoint: Path, observations: np.ndarray, old_columns: int
) -> tuple[float, float]:
    """(old inputs', new inputs') root mean square contribution to the first layer's output."""
    policy = torch.load(checkpoint, weights_only=False, map_location="cpu")["Policy"]
    weight = policy[FIRST_LAYER].numpy()
    mean = policy[NORMALIZER + "running_mean"].numpy()
    variance = policy[NORMALIZER + "running_variance"].numpy()
    steps = float(policy[NORMALIZER + "normalization_steps"])
    normalised = np.clip((observations - mean) / np.sqrt(variance / steps), -5, 5)
    width = observations.shape[1]
    old = normalised[:, :old_columns] @ weight[:, :old_columns].T
    new = normalised[:, old_columns:] @ weight[:, old_columns:width].T
    return float(np.sqrt((old**2).mean())), float(np.sqrt((new**2).mean()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("behavior_dir", type=Path, help="RUN/BEHAVIOUR of a results folder")
    parser.add_argument("--old-columns", type=int, required=True)
    parser.add_argument("--rows", type=int, default=10000)
    args = parser.parse_args()
    with h5py.File(args.behavior_dir / "last_replay_buffer.hdf5", "r") as buffer:
        observations = np.asarray(buffer["obs:0"])[-args.rows :]
    checkpoints = sorted(
        args.behavior_dir.glob("*-*.pt"), key=lambda p: int(re.findall(r"-(\d+)\.pt$", p.name)[0])
    )
    print(f"{len(observations)} observations (the buffer's newest); root mean square:")
    print("checkpoint | old inputs | new inputs")
    for checkpoint in checkpoints:
        old, new = contributions(checkpoint, observations, args.old_columns)
        print(f"{checkpoint.name} | {old:.3f} | {new:.3f}")


if __name__ == "__main__":
    main()

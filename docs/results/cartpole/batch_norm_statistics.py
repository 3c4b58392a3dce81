"""Copy a CartPolePixelsV0 DQN run with its BatchNorm running statistics recomputed on pairs.

The fifth CartPole screen's question (README.md, "Fifth screen"): does the policy that the
source's Q head and a time-aligned encoder make depend on BatchNorm's running statistics? This
copies a run stopped before its first update, resets every BatchNorm layer's running
statistics, recomputes them as a plain average over the pairs' frames fed in train mode in
batches of `--batch` (1: each frame's own statistics, as a policy acting with batch
statistics sees them; 256: the fit's batches), and writes them into the copy's checkpoint;
the weights are left as they are. Then measure the copy, e.g.:

    .venv/bin/python docs/results/cartpole/batch_norm_statistics.py --run <run folder> \
        --pairs <source run>/alignment-CartPolePixelsV0.npz --out <copy> --batch 1
    .venv/bin/mlagents-modelreg inspect <copy> --env envs/CartPolePixelsV0 --jump-start 10
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np
import torch
from aligned_action_agreement import load_q_network  # the script beside this one


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True, help="the target's run folder")
    parser.add_argument("--pairs", type=Path, required=True, help="the alignment .npz")
    parser.add_argument("--out", type=Path, required=True, help="where to write the copy")
    parser.add_argument("--batch", type=int, default=1, help="frames per train-mode pass")
    args = parser.parse_args()
    frames = torch.as_tensor(np.load(args.pairs)["observation_0"], dtype=torch.float32)
    shutil.copytree(args.run, args.out)
    network, state, checkpoint = load_q_network(args.out, tuple(frames.shape[1:]))
    norms = [m for m in network.modules() if isinstance(m, torch.nn.modules.batchnorm._BatchNorm)]
    before = [m.running_var.mean().item() for m in norms]
    for norm in norms:
        norm.reset_running_stats()
        norm.momentum = None  # a plain average over every pass
    network.train()
    with torch.no_grad():
        for start in range(0, len(frames), args.batch):
            network.network_body.encode([frames[start : start + args.batch]])
    after = [m.running_var.mean().item() for m in norms]
    recomputed = network.state_dict()
    state["Policy"] = {key: recomputed[key] for key in state["Policy"]}
    torch.save(state, checkpoint)
    print(
        f"{args.out}: BatchNorm mean running variance per layer "
        f"{[round(v, 4) for v in before]} -> {[round(v, 4) for v in after]}"
    )


if __name__ == "__main__":
    main()

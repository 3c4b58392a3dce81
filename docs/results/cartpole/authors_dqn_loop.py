"""The authors' pixel DQN training loop, outside ML-Agents, on this package's CartPole frames.

Issue 8 asks why our from-scratch pixel learner (dqn_modelreg, mode single, through
mlagents-learn) stays at 30-40 after 200 episodes where the paper's single is at 63.1. This
script runs the loop of the authors' ``transfer_dqn/pixel_dqn.py -no-reg`` as they wrote it
(one update after every environment step, acting on the current network, epsilon counted per
action, the network run only on greedy actions, the target network copied after episodes 0,
10, 20, ..., Huber loss, gradients clamped element-wise to [-1, 1]) on the observations of one
of this package's launchers (``envs/CartPolePixelsV0`` by default: the same crop, resize and
frame difference that mlagents-learn trains on). Its networks are the package's paper encoder
and head (what ``pixel_encoder: paper`` and ``policy_head: paper`` build) with torch's default
initialisation. So:

- if this loop reaches the paper's level on our frames, what holds dqn_modelreg back is in
  the trainer (ML-Agents' update schedule, its head, its replay), not in the environment;
- if it stays where dqn_modelreg is, the difference is in the frames (rendering, resizing) or
  in the paper's own runs.

Differences from the authors' script, on purpose: gymnasium's CartPole-v0 with its 200-step
limit (theirs: gym's unwrapped env cut at ``t > 200``, up to 202 steps) so returns compare
with ours; each run seeds torch, Python's ``random`` and the env's first reset with its seed
(pixel_cart.sh passes no ``--seed``: all their runs start from torch seed 0, the same network
and env seed, with ``random`` unseeded); no dynamics model (with ``-no-reg`` theirs trains one
that nothing reads). Differences of the observations, which are the package's: the default
launcher shrinks the crop by area averaging where theirs resizes with PIL's bicubic (run
``--launcher variants/bicubic/CartPolePixelsV0`` for theirs); gymnasium draws with pygame
(antialiased, colours a few levels apart) where their gym drew with pyglet; the crop window's
left edge is rounded where theirs truncates (a quarter of an output pixel at most).

With ``--source PATTERN`` the loop is the authors' transfer run instead (``pixel_dqn.py
-transfer -detach-next``): the frozen latent model of a dqn_modelreg source checkpoint
(``checkpoint.pt`` of a ``CartPole.yaml`` run; ``{seed}`` in the pattern is the run's seed)
regularises the new encoder, lambda 18, Huber L_P + L_R on the transitions that do not end
the episode, phi(o') a fixed target, each in its own train-mode pass as theirs.

Each seed's returns go to ``<out-dir>/<launcher name>-authorsloop<tag>-s<seed>.csv``
(``episodes,return``, as the curves ``mlagents-modelreg report --episodes`` reads); a seed
whose CSV is there is skipped, so a stopped invocation resumes by running it again.

    python docs/results/cartpole/authors_dqn_loop.py --seeds 0 1 2 3 4 \
        --out-dir docs/results/cartpole/runs
    python docs/results/cartpole/authors_dqn_loop.py --seeds 0 1 2 \
        --launcher variants/bicubic/CartPolePixelsV0 --tag bicubic \
        --out-dir docs/results/cartpole/runs
"""

from __future__ import annotations

import argparse
import csv
import math
import random
import sys
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple, Optional

import numpy as np
import torch
from torch import nn

from mlagents_modelreg.launchers.factory import make_env
from mlagents_modelreg.launchers.spec import load_spec, spec_path_for
from mlagents_modelreg.method.networks import PaperPixelEncoder, paper_head
from mlagents_modelreg.method.regularizer import (
    LatentDynamicsModel,
    latent_dynamics_losses,
    normalize_latent,
)
from mlagents_modelreg.paths import ENV_DIR
from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE


class Settings(NamedTuple):
    """The constants of the authors' pixel_dqn.py and pixel_cart.sh."""

    batch_size: int = 128
    gamma: float = 0.999
    epsilon_start: float = 0.9
    epsilon_end: float = 0.05
    epsilon_decay: float = 200.0
    target_copy_episodes: int = 10
    replay_size: int = 10_000
    learning_rate: float = 1e-3
    latent_size: int = 16
    hidden_size: int = 32
    head_layers: int = 1
    gradient_clamp: float = 1.0
    regularizer_weight: float = 18.0


class Transition(NamedTuple):
    """One stored step; ``next_state`` is None after a terminal step."""

    state: torch.Tensor
    action: int
    next_state: Optional[torch.Tensor]
    reward: float


class PixelQNetwork(nn.Module):
    """Paper encoder -> Linear -> unit latent -> ReLU head -> Q-values (the authors' DQN)."""

    def __init__(self, shape: Sequence[int], num_actions: int, settings: Settings) -> None:
        super().__init__()
        channels, height, width = shape
        self.convolutions = PaperPixelEncoder(height, width, channels)
        self.to_latent = nn.Linear(self.convolutions.output_size, settings.latent_size)
        self.head = paper_head(settings.latent_size, settings.head_layers, settings.hidden_size)
        self.q_values = nn.Linear(settings.hidden_size, num_actions)

    def encode(self, images: torch.Tensor) -> torch.Tensor:
        """Unit latents (batch, latent_size) of images (batch, channels, height, width)."""
        return normalize_latent(self.to_latent(self.convolutions(images)))

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """Q-values (batch, actions) of images (batch, channels, height, width)."""
        return self.q_values(self.head(self.encode(images)))


def as_state(observation: np.ndarray) -> torch.Tensor:
    """A (1, channels, height, width) tensor of a (height, width, channels) frame difference."""
    return torch.from_numpy(np.ascontiguousarray(observation.transpose(2, 0, 1))).unsqueeze(0)


def optimize(
    online: nn.Module,
    target: nn.Module,
    optimizer: torch.optim.Optimizer,
    memory: deque[Transition],
    rng: random.Random,
    settings: Settings,
    source_model: Optional[LatentDynamicsModel] = None,
) -> float:
    """One DQN update on a uniform batch, as the authors' optimize_model.

    Without ``source_model`` as with ``-no-reg``; with it as with ``-transfer -detach-next``.

    Returns:
        The batch's loss before the step (Huber TD loss, plus lambda (L_P + L_R) in transfer).
    """
    batch = rng.sample(memory, settings.batch_size)
    states = torch.cat([t.state for t in batch])
    actions = torch.tensor([[t.action] for t in batch])
    rewards = torch.tensor([t.reward for t in batch], dtype=torch.float32)
    non_final = torch.tensor([t.next_state is not None for t in batch])
    next_values = torch.zeros(settings.batch_size)
    if non_final.any():
        next_states = torch.cat([t.next_state for t in batch if t.next_state is not None])
        with torch.no_grad():
            next_values[non_final] = target(next_states).max(1).values
    chosen = online(states).gather(1, actions)
    expected = rewards + settings.gamma * next_values
    loss = nn.functional.smooth_l1_loss(chosen, expected.unsqueeze(1))
    if source_model is not None and non_final.any():
        latent = online.encode(states[non_final])
        next_latent = online.encode(next_states)  # a pass of its own, as theirs; detached
        losses = latent_dynamics_losses(
            source_model,
            latent,
            actions[non_final].flatten(),
            next_latent,
            rewards[non_final],
            loss="huber",
            detach_next_latent=True,
        )
        loss = loss + settings.regularizer_weight * (losses.transition + losses.reward)
    optimizer.zero_grad()
    loss.backward()
    for parameter in online.parameters():
        if parameter.grad is not None:
            parameter.grad.clamp_(-settings.gradient_clamp, settings.gradient_clamp)
    optimizer.step()
    return loss.item()


def load_source_model(path: Path, latent_size: int, num_actions: int) -> LatentDynamicsModel:
    """The frozen latent model of a dqn_modelreg checkpoint (all of its keys, no others).

    Raises:
        SystemExit: The file does not hold a latent model of this shape.
    """
    saved = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(saved, dict) or DYNAMICS_MODULE not in saved:
        raise SystemExit(f"--source: expected a checkpoint with {DYNAMICS_MODULE!r}, got {path}")
    model = LatentDynamicsModel(latent_size, num_discrete_actions=num_actions)
    try:
        model.load_state_dict(saved[DYNAMICS_MODULE])
    except RuntimeError as error:
        raise SystemExit(f"--source: {path}: {error}") from None
    return model.requires_grad_(False)


def run_seed(
    launcher: str,
    seed: int,
    episodes: int,
    settings: Settings,
    *,
    report_every: int = 0,
    source: Optional[Path] = None,
) -> list[float]:
    """Trains one seed for ``episodes`` episodes; returns each episode's return.

    With ``report_every``, prints the mean return of the last that many episodes as it goes;
    with ``source``, regularises the encoder with that checkpoint's frozen latent model (the
    authors' transfer).
    """
    torch.manual_seed(seed)
    rng = random.Random(seed)
    env = make_env(load_spec(spec_path_for(ENV_DIR / launcher)))
    observation, _ = env.reset(seed=seed)
    shape = as_state(observation).shape[1:]
    num_actions = int(env.action_space.n)  # type: ignore[attr-defined]
    online = PixelQNetwork(shape, num_actions, settings)
    target = PixelQNetwork(shape, num_actions, settings)
    target.load_state_dict(online.state_dict())
    target.eval()
    # after the networks, as theirs: the same seed starts single and transfer from one network
    source_model = load_source_model(source, settings.latent_size, num_actions) if source else None
    optimizer = torch.optim.Adam(online.parameters(), lr=settings.learning_rate)
    memory: deque[Transition] = deque(maxlen=settings.replay_size)
    steps_done = 0
    returns: list[float] = []
    for episode in range(episodes):
        if episode > 0:
            observation, _ = env.reset()
        state: Optional[torch.Tensor] = as_state(observation)
        episode_return = 0.0
        while state is not None:
            epsilon = settings.epsilon_end + (
                settings.epsilon_start - settings.epsilon_end
            ) * math.exp(-steps_done / settings.epsilon_decay)
            steps_done += 1
            if rng.random() > epsilon:
                with torch.no_grad():  # train mode: BatchNorm uses this frame's statistics
                    action = int(online(state).argmax(1).item())
            else:
                action = rng.randrange(num_actions)
            observation, reward, terminated, truncated, _ = env.step(action)
            next_state = None if terminated else as_state(observation)
            memory.append(Transition(state, action, next_state, float(reward)))
            episode_return += float(reward)
            state = None if truncated else next_state
            if len(memory) >= settings.batch_size:
                optimize(online, target, optimizer, memory, rng, settings, source_model)
        returns.append(episode_return)
        if report_every and len(returns) % report_every == 0:
            recent = np.mean(returns[-report_every:])
            print(f"seed {seed}: episode {len(returns)}, mean return {recent:.1f}", flush=True)
        if episode % settings.target_copy_episodes == 0:
            target.load_state_dict(online.state_dict())
    env.close()
    return returns


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--launcher", default="CartPolePixelsV0", help="a launcher under envs/")
    parser.add_argument("--tag", default="", help="appended to 'authorsloop' in the file names")
    parser.add_argument("--out-dir", type=Path, required=True)
    parser.add_argument(
        "--source",
        help="transfer from the latent model of this dqn_modelreg checkpoint.pt ('{seed}' is "
        "replaced by the run's seed); needs --tag",
    )
    args = parser.parse_args(argv)
    if not (ENV_DIR / args.launcher).is_file():
        parser.error(f"--launcher: expected a launcher under envs/, got {args.launcher!r}")
    if Path(args.launcher).name != args.launcher and not args.tag:
        parser.error(
            f"--tag: expected a tag for the variant launcher {args.launcher!r} (its curves "
            f"would otherwise take the names of {Path(args.launcher).name!r}'s), got none"
        )
    if args.source and not args.tag:
        parser.error("--tag: expected a tag for the transfer runs of --source, got none")
    torch.set_num_threads(1)  # as ML-Agents' trainer on this 2-core machine
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for seed in args.seeds:
        path = args.out_dir / f"{Path(args.launcher).name}-authorsloop{args.tag}-s{seed}.csv"
        if path.exists():
            print(f"seed {seed}: {path} is there, skipped")
            continue
        start = time.monotonic()
        source = Path(args.source.format(seed=seed)) if args.source else None
        if source is not None and not source.is_file():
            parser.error(f"--source: expected a checkpoint file for seed {seed}, got {source}")
        returns = run_seed(
            args.launcher, seed, args.episodes, Settings(), report_every=20, source=source
        )
        partial = path.with_suffix(".part")
        with partial.open("w", newline="") as file:
            writer = csv.writer(file)
            writer.writerow(["episodes", "return"])
            writer.writerows([episode + 1, value] for episode, value in enumerate(returns))
        partial.replace(path)
        last = np.mean(returns[-10:])
        print(
            f"seed {seed}: {len(returns)} episodes, {sum(returns):.0f} steps, mean of the last "
            f"10 returns {last:.1f}, {time.monotonic() - start:.0f} s -> {path}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

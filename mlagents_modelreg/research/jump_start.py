"""Jump start: the source's own policy head acting on a target encoder's latents, untrained.

A target encoder that is bound to the source's latent space makes the source's head work on
the new observations as it worked on the old ones: the return of that composite policy,
measured without training the head, says how much of the source's policy a target run can
take over as it is. `mlagents-modelreg inspect TARGET --env ENV --jump-start N` prints it next
to the return of the target's own head on the same episodes (same seed, deterministic
actions: tanh of the mean for SAC, the greedy action for DQN).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from mlagents_envs.base_env import ActionTuple, DecisionSteps

from mlagents_modelreg.method.networks import ModelRegQNetwork, has_batch_norm
from mlagents_modelreg.research.evaluate import episode_returns
from mlagents_modelreg.research.rollouts import launcher_behavior, rebuild_policy, step_through
from mlagents_modelreg.research.seed_stats import mean_interval
from mlagents_modelreg.trainers.checkpoint import (
    POLICY_HEAD_PREFIXES,
    SourceCheckpoint,
    SourceCheckpointError,
    matching_head_state,
)


class JumpStartError(Exception):
    """The jump start cannot be measured; the message names the run, file or environment."""


@dataclass(frozen=True)
class JumpStart:
    """Returns of deterministic test episodes of a target run's encoder.

    Attributes:
        source_head: With the source's policy head (untrained on the target).
        own_head: With the run's own, trained head.
        batch_norm: Whether the encoder holds BatchNorm layers: the episodes then act on the
            running statistics saved in the checkpoint.
    """

    source_head: tuple[float, ...]
    own_head: tuple[float, ...]
    batch_norm: bool = False

    def lines(self) -> list[str]:
        """The report's lines: the mean and 95% interval of each."""
        lines = [
            f"jump start (the source's policy head on this run's encoder, "
            f"{len(self.source_head)} episodes): {_summary(self.source_head)}",
            f"this run's own head on the same episodes: {_summary(self.own_head)}",
        ]
        if self.batch_norm:
            lines.append(
                "note: this encoder holds BatchNorm, and these episodes act on the running "
                "statistics saved in the checkpoint, which a run acting in train mode "
                "(act_with_batch_statistics) moves at every step: the same weights played "
                "19 to 124 on CartPole pixels with different statistics "
                "(docs/results/cartpole/README.md, fifth screen)"
            )
        return lines


def _summary(returns: tuple[float, ...]) -> str:
    interval = mean_interval(list(returns))
    return f"{interval.mean:.2f} [{interval.low:.2f}, {interval.high:.2f}]"


def deterministic_actions(actor: Any, decisions: DecisionSteps) -> ActionTuple:
    """The most probable action of each agent: tanh(mean) for SAC, argmax Q for DQN."""
    observations = [torch.as_tensor(np.asarray(obs)) for obs in decisions.obs]
    with torch.no_grad():
        if isinstance(actor, ModelRegQNetwork):
            greedy = actor.greedy(actor.q_values(observations), None)
            return ActionTuple(discrete=greedy.numpy().astype(np.int32))
        encoding, _ = actor.network_body(observations)
        distribution = actor.action_model._continuous_distribution(encoding)
        return ActionTuple(continuous=distribution.deterministic_sample().numpy())


def _returns(policy: Any, launcher: Path, behavior: str, episodes: int, seed: int) -> list[float]:
    from mlagents_modelreg.launchers.via_host import started_via_host

    with tempfile.TemporaryDirectory() as logs, started_via_host(launcher, logs, seed=seed) as env:
        env.reset()
        name = launcher_behavior(env, behavior, launcher, JumpStartError)
        steps = (
            (decisions, terminals)
            for _, decisions, terminals in step_through(
                env, name, 1_000_000, lambda _i, d: deterministic_actions(policy.actor, d)
            )
        )
        returns, _ = episode_returns(steps, episodes)
    if len(returns) < episodes:
        raise JumpStartError(f"{launcher}: expected {episodes} episodes, got {len(returns)}")
    return returns


def _spec_of(launcher: Path, behavior: str, seed: int) -> Any:
    from mlagents_modelreg.launchers.via_host import started_via_host

    with tempfile.TemporaryDirectory() as logs, started_via_host(launcher, logs, seed=seed) as env:
        env.reset()
        return env.behavior_specs[launcher_behavior(env, behavior, launcher, JumpStartError)]


def measure_jump_start(
    checkpoint_path: str,
    config: dict[str, Any],
    behavior: str,
    source: SourceCheckpoint,
    launcher: Path,
    *,
    episodes: int,
    seed: int = 0,
) -> JumpStart:
    """Test episodes of a run's encoder with the source's head and with its own.

    Args:
        checkpoint_path: The target run's checkpoint.pt.
        config: Its configuration.yaml, read.
        behavior: Its behaviour.
        source: The source checkpoint whose policy head is put on the run's encoder.
        launcher: The target environment.
        episodes: Episodes of each.
        seed: The environment's seed (the same episodes for both heads).

    Returns:
        Both sets of returns.

    Raises:
        JumpStartError: The heads do not fit (other head layers, widths or actions), or the
            environment gave too few episodes.
    """
    if episodes < 1:
        raise JumpStartError(
            f"--jump-start: expected a positive number of episodes, got {episodes}"
        )
    spec = _spec_of(launcher, behavior, seed)
    own = rebuild_policy(checkpoint_path, config, behavior, spec)
    composite = rebuild_policy(checkpoint_path, config, behavior, spec)
    try:
        head = matching_head_state(
            source.path,
            source.policy_state,
            composite.actor.state_dict(),
            POLICY_HEAD_PREFIXES,
            "a policy head",
        )
    except SourceCheckpointError as error:
        raise JumpStartError(str(error)) from error
    composite.actor.load_state_dict(head, strict=False)
    return JumpStart(
        source_head=tuple(_returns(composite, launcher, behavior, episodes, seed)),
        own_head=tuple(_returns(own, launcher, behavior, episodes, seed)),
        batch_norm=has_batch_norm(own.actor),
    )

"""Playing a trained source policy in an environment, outside mlagents-learn.

Used by `mlagents-modelreg inspect` (fresh transitions for the model's held-out errors) and
`mlagents-modelreg align` (the time-aligned baseline's episodes).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import torch
from mlagents_envs.base_env import ActionTuple, DecisionSteps, TerminalSteps

from mlagents_modelreg.trainers.checkpoint import (
    POLICY_MODULE,
    Q_NETWORK_MODULE,
    VALUE_NETWORK_MODULE,
)

#: Chooses the actions of one environment step: (step index, decision steps) -> actions.
ActionChooser = Callable[[int, DecisionSteps], ActionTuple]


def _rebuilt_trainer_and_policy(
    checkpoint_path: str, config: dict[str, Any], behavior: str, spec: Any
) -> tuple[Any, Any, dict[str, Any]]:
    """The run's trainer (not training), its policy with the saved actor, and the checkpoint."""
    from mlagents.plugins.trainer_type import register_trainer_plugins
    from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers
    from mlagents.trainers.settings import RunOptions

    trainers, _ = register_trainer_plugins()
    options = RunOptions.from_dict(config)
    settings = options.behaviors[behavior]
    trainer = trainers[settings.trainer_type](
        behavior, 0, settings, False, False, 0, tempfile.mkdtemp(prefix="rollout-")
    )
    policy = trainer.create_policy(
        BehaviorIdentifiers.from_name_behavior_id(f"{behavior}?team=0"), spec
    )
    saved = torch.load(checkpoint_path, map_location="cpu", weights_only=True)
    policy.actor.load_state_dict(saved[POLICY_MODULE])
    policy.actor.eval()
    return trainer, policy, saved


def rebuild_policy(checkpoint_path: str, config: dict[str, Any], behavior: str, spec: Any) -> Any:
    """A run's TorchPolicy, rebuilt from its configuration and checkpoint, in eval mode.

    Args:
        checkpoint_path: The run's checkpoint.pt.
        config: The run's configuration.yaml, read.
        behavior: The behaviour name in `config`.
        spec: The behaviour's BehaviorSpec in the environment it will act in.

    Returns:
        The policy (its `actor` holds the trained encoder, `get_action` chooses actions).
    """
    return _rebuilt_trainer_and_policy(checkpoint_path, config, behavior, spec)[1]


def rebuild_with_critic_encoders(
    checkpoint_path: str, config: dict[str, Any], behavior: str, spec: Any
) -> tuple[Any, dict[str, Any]]:
    """A run's policy (as :func:`rebuild_policy`) and its critics' encoders that have a latent.

    For a sac_modelreg run with `latent_q_networks`: Q1's, Q2's and, with regularize_critic,
    V's, by the names an alignment file keeps their latents under (``q1``, ``q2``,
    ``value``), loaded from the checkpoint and in eval mode. Any other run: no encoders.
    """
    trainer, policy, saved = _rebuilt_trainer_and_policy(checkpoint_path, config, behavior, spec)
    if not getattr(trainer.hyperparameters, "latent_q_networks", False):
        return policy, {}
    trainer.policy = policy
    optimizer = trainer.create_optimizer()
    optimizer.q_network.load_state_dict(saved[Q_NETWORK_MODULE])
    optimizer._critic.load_state_dict(saved[VALUE_NETWORK_MODULE])
    encoders = optimizer.latent_critic_encoders()
    for encoder in encoders.values():
        encoder.eval()
    return policy, encoders


def launcher_problem(launcher: Path) -> str | None:
    """What is wrong with `launcher` (envs/NAME or a Unity build) as a thing to start, or None."""
    if not launcher.exists():
        return f"{launcher}: expected a launcher or build, got none"
    if launcher.is_file() and not os.access(launcher, os.X_OK):
        return f"{launcher}: expected an executable launcher or build, got a file it cannot run"
    return None


def behavior_named(env: Any, behavior: str | None) -> str:
    """The environment's behaviour id for `behavior`, or its only behaviour when None.

    Raises:
        ValueError: No such behaviour, or several when None was given.
    """
    names = list(env.behavior_specs)
    if behavior is None:
        if len(names) != 1:
            raise ValueError(f"expected an environment with one behaviour, got {names}")
        return names[0]
    found = [n for n in names if n.split("?")[0] == behavior]
    if not found:
        raise ValueError(f"behaviour {behavior!r}: expected one of {names}, got none")
    return found[0]


def launcher_behavior(
    env: Any, behavior: str | None, launcher: Path, error: type[Exception]
) -> str:
    """:func:`behavior_named`, its ValueError raised as `error` and naming the launcher.

    Raises:
        error: No such behaviour, or several when None was given; the message starts with
            the launcher.
    """
    try:
        return behavior_named(env, behavior)
    except ValueError as problem:
        raise error(f"{launcher}: {problem}") from problem


def step_through(
    env: Any, behavior_id: str, steps: int, choose: ActionChooser
) -> Iterator[tuple[int, DecisionSteps, TerminalSteps]]:
    """Steps an environment, yielding each step's decisions before acting on them.

    Args:
        env: A reset UnityEnvironment (or anything with its get_steps/set_actions/step).
        behavior_id: The behaviour to act for.
        steps: Environment steps at most (the caller may stop earlier).
        choose: Gives the actions of the agents that request a decision.

    Yields:
        (step index, decision steps, terminal steps) of each step.
    """
    for index in range(steps):
        decisions, terminals = env.get_steps(behavior_id)
        yield index, decisions, terminals
        if len(decisions) > 0:
            env.set_actions(behavior_id, choose(index, decisions))
        env.step()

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

from mlagents_modelreg.trainers.checkpoint import POLICY_MODULE
from mlagents_modelreg.trainers.sac.optimizer import (
    LATENT_CRITICS,
    latent_critic_names,
    new_latent_critic,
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
    ``value``), rebuilt as the optimizer builds them, loaded from the checkpoint and in eval
    mode (nothing else of the optimizer is built). Any other run: no encoders.

    Raises:
        ValueError: The checkpoint lacks a critic's module (a kept source from before commit
            c07fa02 kept only the model and the policy).
    """
    trainer, policy, saved = _rebuilt_trainer_and_policy(checkpoint_path, config, behavior, spec)
    hyperparameters = trainer.hyperparameters
    if not getattr(hyperparameters, "latent_q_networks", False):
        return policy, {}
    settings = trainer.trainer_settings
    streams = [signal.value for signal in settings.reward_signals]
    encoders: dict[str, Any] = {}
    for name in latent_critic_names(hyperparameters):
        module, prefix, _ = LATENT_CRITICS[name]
        if module not in saved:
            raise ValueError(
                f"{checkpoint_path}: expected module {module!r} (the critics of a source "
                f"trained with latent_q_networks: true), got only {sorted(saved)}"
            )
        network = new_latent_critic(name, hyperparameters, streams, spec, settings.network_settings)
        state = {k[len(prefix) :]: v for k, v in saved[module].items() if k.startswith(prefix)}
        network.load_state_dict(state)
        encoders[name] = network.network_body.eval()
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

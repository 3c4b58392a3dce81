"""Finding and reading the source run's checkpoint for transfer.

A source checkpoint is ML-Agents' own `checkpoint.pt` of a model-regularised run: a dict of
state dicts keyed by module name. It is read with `torch.load(weights_only=True)`, so a
stranger's file is treated as data and never runs code.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import torch
from mlagents.trainers.exception import TrainerConfigError

CHECKPOINT_NAME = "checkpoint.pt"
#: Module names under which the trainers store their parts in ML-Agents' checkpoint.
DYNAMICS_MODULE = "Optimizer:latent_dynamics"
POLICY_MODULE = "Policy"
#: SAC's tuned entropy coefficient, which ML-Agents does not checkpoint (its resumed runs
#: start again at init_entcoef). Checkpoints written before 2026-12-18 do not hold it.
ENTROPY_COEFFICIENT_MODULE = "Optimizer:log_entropy_coefficient"
#: The optimizers' update count and DQN's episode count (mlagents_modelreg.trainers.counts), saved
#: from 2026-12-18 on (the reward-signal update count from commit 47ea6ed on).
UPDATE_COUNT_MODULE = "Optimizer:update_count"
EPISODE_COUNT_MODULE = "Optimizer:episode_count"
REWARD_SIGNAL_UPDATE_COUNT_MODULE = "Optimizer:reward_signal_update_count"
#: The running statistics of the latents a learn-mode model was fitted on (regularizer.
#: LatentStatistics), saved from 2026-12-24 on; what `latent_moment_weight` matches.
LATENT_STATISTICS_MODULE = "Optimizer:latent_statistics"
#: Kickstarting's teacher (the actor when full training began), with kickstart_weight > 0.
KICKSTART_TEACHER_MODULE = "Optimizer:kickstart_teacher"
#: SAC's value network and its target (ML-Agents' names), whose heads the reuse modes load.
VALUE_NETWORK_MODULE = "Optimizer:value_network"
TARGET_VALUE_NETWORK_MODULE = "Optimizer:target_network"
#: SAC's Q1 and Q2 (ML-Agents' name), loaded by the reuse modes with latent_q_networks.
Q_NETWORK_MODULE = "Optimizer:q_network"
#: Keys of the policy's state dict that make up the policy head (kept by fine-tuning).
POLICY_HEAD_PREFIXES = ("network_body.policy_head.", "action_model.", "q_head.")
#: Keys of a value network's state dict (with a latent) that make up its head.
VALUE_HEAD_PREFIXES = ("network_body.policy_head.", "value_heads.")


class SourceCheckpointError(TrainerConfigError):
    """The transfer source is missing, unreadable or does not fit this run."""


@dataclass(frozen=True)
class SourceCheckpoint:
    """What a target run takes from a source run.

    Attributes:
        path: The checkpoint file that was read.
        dynamics_state: State dict of the LatentDynamicsModel.
        policy_state: State dict of the source actor.
        latent_size: Size of the source latent.
        continuous_action_size: Continuous action size of the source (0 if discrete).
        num_discrete_actions: Number of discrete actions of the source (0 if continuous).
        modules: Every module's saved state, by ML-Agents' module name (the value network,
            the entropy coefficient, the latent statistics, ...).
    """

    path: str
    dynamics_state: dict[str, torch.Tensor]
    policy_state: dict[str, torch.Tensor]
    latent_size: int
    continuous_action_size: int
    num_discrete_actions: int
    modules: dict[str, Any] = field(default_factory=dict)

    def module_state(self, name: str) -> dict[str, torch.Tensor]:
        """The saved state of module `name`.

        Raises:
            SourceCheckpointError: The source holds no such module.
        """
        state = self.modules.get(name)
        if not isinstance(state, dict):
            raise SourceCheckpointError(
                f"transfer source {self.path!r}: expected module {name!r}, got only "
                f"{sorted(self.modules)}"
            )
        return state

    def describe_actions(self) -> str:
        """A human-readable action space, e.g. '2 continuous actions'."""
        return describe_actions(self.continuous_action_size, self.num_discrete_actions)


def refusal_reason(error: BaseException) -> str:
    """Why `torch.load(weights_only=True)` refused a file, reported whole and framed.

    torch's own message ends in advice to re-run with `weights_only=False`, which would run
    whatever code the file holds; cut short, it reads like a recommendation.
    """
    return (
        "It is not a checkpoint this package can load safely, and nothing in it was "
        "executed (it is only ever read as data). torch's reason, in full: "
        f"{type(error).__name__}: {error}"
    )


def describe_actions(continuous_action_size: int, num_discrete_actions: int) -> str:
    """Formats an action space for error messages."""
    if continuous_action_size > 0:
        return f"{continuous_action_size} continuous actions"
    return f"{num_discrete_actions} discrete actions"


def _checkpoint_in_folder(folder: str) -> str | None:
    direct = os.path.join(folder, CHECKPOINT_NAME)
    if os.path.isfile(direct):
        return direct
    candidates = sorted(
        os.path.join(folder, entry, CHECKPOINT_NAME)
        for entry in os.listdir(folder)
        if os.path.isfile(os.path.join(folder, entry, CHECKPOINT_NAME))
    )
    if len(candidates) > 1:
        behaviors = ", ".join(os.path.basename(os.path.dirname(c)) for c in candidates)
        raise SourceCheckpointError(
            f"hyperparameters.transfer_from: expected one behaviour in {folder!r}, got "
            f"{len(candidates)} ({behaviors}); name one as <run-id>/<behaviour>"
        )
    return candidates[0] if candidates else None


def resolve_source(transfer_from: str, results_dir: str = "results") -> str | None:
    """Finds the checkpoint file that `transfer_from` names.

    Accepted forms, tried in order: a checkpoint file; a run or behaviour folder holding
    `checkpoint.pt`; a run id (or `<run-id>/<behaviour>`) inside `results_dir`.

    Args:
        transfer_from: The value of the `transfer_from` hyperparameter.
        results_dir: ML-Agents' results folder (`--results-dir`, default "results").

    Returns:
        The checkpoint path, or None when nothing matches.
    """
    if os.path.isfile(transfer_from):
        return transfer_from
    for folder in (transfer_from, os.path.join(results_dir, transfer_from)):
        if os.path.isdir(folder):
            found = _checkpoint_in_folder(folder)
            if found is not None:
                return found
    return None


def _shape(state: dict[str, torch.Tensor], key: str, path: str) -> tuple[int, ...]:
    if key not in state or not isinstance(state[key], torch.Tensor):
        raise SourceCheckpointError(
            f"transfer source {path!r}: expected a latent dynamics model with {key!r}, "
            f"got keys {sorted(state)}"
        )
    return tuple(state[key].shape)


def load_source(path: str) -> SourceCheckpoint:
    """Reads a model-regularised checkpoint without running code from it.

    Args:
        path: A `checkpoint.pt` written by sac_modelreg or dqn_modelreg.

    Returns:
        The parts a target run needs.

    Raises:
        SourceCheckpointError: If the file cannot be read safely or holds no dynamics model.
    """
    try:
        saved = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError as error:
        raise SourceCheckpointError(f"transfer source {path!r}: file not found") from error
    except Exception as error:  # torch raises several types for foreign or unsafe files
        raise SourceCheckpointError(
            f"transfer source {path!r}: expected a torch checkpoint of tensors, got a file "
            f"that cannot be read safely. {refusal_reason(error)}"
        ) from error
    if not isinstance(saved, dict) or DYNAMICS_MODULE not in saved:
        found = sorted(saved) if isinstance(saved, dict) else type(saved).__name__
        raise SourceCheckpointError(
            f"transfer source {path!r}: expected a sac_modelreg or dqn_modelreg checkpoint "
            f"with module {DYNAMICS_MODULE!r}, got {found}"
        )
    dynamics_state = saved[DYNAMICS_MODULE]
    policy_state = saved.get(POLICY_MODULE, {})
    transition_shape = _shape(dynamics_state, "transition.weight", path)
    if "action_encoder.weight" in dynamics_state:
        latent_size = transition_shape[0]
        continuous_action_size = _shape(dynamics_state, "action_encoder.weight", path)[1]
        num_discrete_actions = 0
    else:
        num_discrete_actions, latent_size = transition_shape[0], transition_shape[1]
        continuous_action_size = 0
    return SourceCheckpoint(
        path=path,
        dynamics_state=dynamics_state,
        policy_state=policy_state,
        latent_size=latent_size,
        continuous_action_size=continuous_action_size,
        num_discrete_actions=num_discrete_actions,
        modules=saved,
    )


def find_and_load_source(transfer_from: str, results_dir: str = "results") -> SourceCheckpoint:
    """Resolves `transfer_from` and reads the checkpoint.

    Raises:
        SourceCheckpointError: If nothing matches or the file is not a valid source.
    """
    path = resolve_source(transfer_from, results_dir)
    if path is None:
        raise SourceCheckpointError(
            f"hyperparameters.transfer_from: expected a checkpoint file, a run folder or a run "
            f"id under {results_dir!r} holding {CHECKPOINT_NAME}, got {transfer_from!r} "
            "(not found; train the source first)"
        )
    return load_source(path)


def check_compatible(
    source: SourceCheckpoint,
    *,
    behavior_name: str,
    latent_size: int,
    continuous_action_size: int,
    num_discrete_actions: int,
) -> None:
    """Checks that the source model fits this run.

    Raises:
        SourceCheckpointError: Naming both sides when latent size or action space differ.
    """
    if source.latent_size != latent_size:
        raise SourceCheckpointError(
            f"transfer source {source.path!r} has latent_size {source.latent_size}, but "
            f"behaviour {behavior_name!r} is configured with latent_size {latent_size}: "
            "expected them to match"
        )
    if (source.continuous_action_size, source.num_discrete_actions) != (
        continuous_action_size,
        num_discrete_actions,
    ):
        raise SourceCheckpointError(
            f"transfer source {source.path!r} has {source.describe_actions()}, but behaviour "
            f"{behavior_name!r} has "
            f"{describe_actions(continuous_action_size, num_discrete_actions)}: "
            "expected the same action space"
        )


def matching_head_state(
    source_path: str,
    saved: dict[str, torch.Tensor],
    own: dict[str, torch.Tensor],
    prefixes: tuple[str, ...],
    what: str,
) -> dict[str, torch.Tensor]:
    """The entries of a saved state dict under `prefixes`, checked against this run's own.

    Args:
        source_path: The source checkpoint, for the message.
        saved: The source module's state dict.
        own: This run's module's state dict.
        prefixes: The keys that make up the head.
        what: The head in words ("a policy head", "a value head").

    Returns:
        The saved head entries, to load with `strict=False`.

    Raises:
        SourceCheckpointError: An entry is missing on either side or has another shape.
    """
    saved_head = {key: value for key, value in saved.items() if key.startswith(prefixes)}
    own_head = {key: value for key, value in own.items() if key.startswith(prefixes)}
    mismatched = sorted(
        key
        for key in own_head.keys() | saved_head.keys()
        if key not in own_head
        or key not in saved_head
        or tuple(own_head[key].shape) != tuple(saved_head[key].shape)
    )
    if mismatched or not own_head:
        raise SourceCheckpointError(
            f"transfer source {source_path!r}: expected {what} with the same "
            "policy_head_layers, hidden_units and action space as this run, but these "
            f"entries differ: {mismatched[:6] or 'this run has no such head'}"
        )
    return saved_head

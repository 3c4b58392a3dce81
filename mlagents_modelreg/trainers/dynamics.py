"""The latent dynamics model of one trainer: built, loaded from a source, frozen and fitted.

Shared by sac_modelreg and dqn_modelreg. The math is in :mod:`mlagents_modelreg.method.regularizer`;
this module wires it to ML-Agents' buffers, checkpoints and the mode chosen in YAML.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import torch
from mlagents.trainers.buffer import AgentBuffer, BufferKey
from mlagents.trainers.torch_entities.agent_action import AgentAction
from mlagents.trainers.torch_entities.utils import ModelUtils
from mlagents.trainers.trajectory import ObsUtil

from mlagents_modelreg.method.modes import Mode
from mlagents_modelreg.method.networks import PolicyNetwork
from mlagents_modelreg.method.regularizer import (
    DynamicsLosses,
    LatentDynamicsModel,
    LatentStatistics,
    explained_latent_change,
    latent_dynamics_losses,
    latent_spread,
    moment_matching_loss,
)
from mlagents_modelreg.trainers.checkpoint import (
    DYNAMICS_MODULE,
    LATENT_STATISTICS_MODULE,
    POLICY_HEAD_PREFIXES,
    SourceCheckpoint,
    SourceCheckpointError,
    check_compatible,
    find_and_load_source,
    matching_head_state,
)
from mlagents_modelreg.trainers.inherit import InheritanceError, InputMap, inherited_state
from mlagents_modelreg.trainers.settings import ModelRegFields


@dataclass(frozen=True)
class TransitionBatch:
    """The (o, a, r, o', done) tensors of a mini-batch.

    Attributes:
        observations: One tensor per observation.
        next_observations: One tensor per observation, one step later.
        actions: Continuous actions (batch, size) or discrete actions of branch 0 (batch,).
        rewards: Environment rewards (batch,).
        dones: 1.0 where the episode terminated at this step (batch,).
    """

    observations: list[torch.Tensor]
    next_observations: list[torch.Tensor]
    actions: torch.Tensor
    rewards: torch.Tensor
    dones: torch.Tensor

    @staticmethod
    def from_buffer(
        batch: AgentBuffer, num_observations: int, *, discrete: bool
    ) -> TransitionBatch:
        """Reads the tensors from an ML-Agents mini-batch."""
        action = AgentAction.from_buffer(batch)
        return TransitionBatch(
            observations=[
                ModelUtils.list_to_tensor(obs)
                for obs in ObsUtil.from_buffer(batch, num_observations)
            ],
            next_observations=[
                ModelUtils.list_to_tensor(obs)
                for obs in ObsUtil.from_buffer_next(batch, num_observations)
            ],
            actions=action.discrete_list[0] if discrete else action.continuous_tensor,
            rewards=ModelUtils.list_to_tensor(batch[BufferKey.ENVIRONMENT_REWARDS]),
            dones=ModelUtils.list_to_tensor(batch[BufferKey.DONE]),
        )


def _check_same_head(source: SourceCheckpoint, actor: PolicyNetwork) -> dict[str, torch.Tensor]:
    return matching_head_state(
        source.path, source.policy_state, actor.state_dict(), POLICY_HEAD_PREFIXES, "a policy head"
    )


def load_inherited(
    network: torch.nn.Module,
    source: SourceCheckpoint,
    source_state: dict[str, torch.Tensor],
    maps: tuple[InputMap, ...],
    *,
    what: str,
) -> None:
    """Mode inherit: loads the source's state of `network`, widened by `inherited_inputs`.

    Raises:
        SourceCheckpointError: Naming the source file and what does not fit.
    """
    try:
        network.load_state_dict(inherited_state(source_state, network, maps, what=what))
    except InheritanceError as error:
        raise SourceCheckpointError(f"transfer source {source.path!r}: {error}") from error


def _source_moments(
    source: SourceCheckpoint, latent_size: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """The mean and covariance of the source's latents, as its learn-mode run saved them.

    Raises:
        SourceCheckpointError: The source saved none (trained before they were saved, or in
            a mode that fits no model), or too few.
    """
    state = source.modules.get(LATENT_STATISTICS_MODULE)
    if not isinstance(state, dict):
        raise SourceCheckpointError(
            f"transfer source {source.path!r}: hyperparameters.latent_moment_weight expects "
            f"the source's latent statistics (module {LATENT_STATISTICS_MODULE!r}), which "
            "sources trained in mode learn save from 2026-12-24 on; got a checkpoint without "
            "them. Train the source again, or set latent_moment_weight: 0"
        )
    statistics = LatentStatistics(latent_size)
    try:
        statistics.load_state_dict(state)
        return statistics.moments()
    except (RuntimeError, ValueError) as error:
        raise SourceCheckpointError(
            f"transfer source {source.path!r}: module {LATENT_STATISTICS_MODULE!r}: expected "
            f"the statistics of latents of size {latent_size}, got {error}"
        ) from error


class DynamicsRegularizer:
    """P, R (and psi) of one trainer, set up for its mode.

    Args:
        hyperparameters: The trainer's hyperparameters (mode, latent_size, ...).
        actor: The trainer's actor or Q-network; it must offer `head_parameters()`.
        behavior_name: The behaviour, for error messages.
        results_dir: Where run ids in `transfer_from` are looked up.
        max_steps: The run's max_steps, where a linear lambda schedule reaches 0.
        continuous_action_size: Continuous action size (SAC).
        num_discrete_actions: Number of discrete actions of the single branch (DQN).
    """

    def __init__(
        self,
        hyperparameters: ModelRegFields,
        actor: PolicyNetwork,
        *,
        behavior_name: str,
        results_dir: str,
        max_steps: int,
        continuous_action_size: int = 0,
        num_discrete_actions: int = 0,
    ) -> None:
        self.mode: Mode = hyperparameters.parsed_mode
        self.hyperparameters = hyperparameters
        self.max_steps = max_steps
        self.model_loss = hyperparameters.model_loss
        self.model = LatentDynamicsModel(
            hyperparameters.latent_size,
            continuous_action_size=continuous_action_size,
            num_discrete_actions=num_discrete_actions,
        )
        #: The source run's checkpoint, in the modes that load one.
        self.source: Optional[SourceCheckpoint] = None
        if self.mode.needs_source:
            source = find_and_load_source(hyperparameters.transfer_from or "", results_dir)
            check_compatible(
                source,
                behavior_name=behavior_name,
                latent_size=hyperparameters.latent_size,
                continuous_action_size=continuous_action_size,
                num_discrete_actions=num_discrete_actions,
            )
            self._load(source, actor)
            self.source = source
        self.model.freeze(self.mode.frozen_components)
        trainable = self.model.trainable_parameters()
        self.optimizer: Optional[torch.optim.Optimizer] = None
        if self.mode.uses_regularizer and trainable:
            self.optimizer = torch.optim.Adam(
                trainable, lr=hyperparameters.effective_model_learning_rate
            )
        #: What a learned model's latents look like, saved for the targets' moment matching.
        self.statistics: Optional[LatentStatistics] = None
        if self.optimizer is not None:
            self.statistics = LatentStatistics(hyperparameters.latent_size)
        self.moment_weight = hyperparameters.latent_moment_weight
        self.source_moments: Optional[tuple[torch.Tensor, torch.Tensor]] = None
        if self.moment_weight > 0 and self.source is not None:
            self.source_moments = _source_moments(self.source, hyperparameters.latent_size)

    def _load(self, source: SourceCheckpoint, actor: PolicyNetwork) -> None:
        if self.mode.spec.loads_policy_head:
            actor.load_state_dict(_check_same_head(source, actor), strict=False)
            for parameter in actor.head_parameters():
                parameter.requires_grad_(False)
            return
        if self.mode.spec.reuses_heads:
            actor.load_state_dict(_check_same_head(source, actor), strict=False)
        if self.mode.spec.inherits:
            load_inherited(
                actor,
                source,
                source.policy_state,
                self.hyperparameters.input_maps,
                what="the policy (module 'Policy')",
            )
        self.model.load_state_dict(self._source_state(source), strict=False)

    def _source_state(self, source: SourceCheckpoint) -> dict[str, torch.Tensor]:
        """The entries of the source's dynamics state that this mode loads, checked.

        The source must hold every entry the mode loads (with this run's shapes) and no entry
        that a LatentDynamicsModel does not have: a renamed or missing key is an error, never
        a partial load that would leave part of the model at its random initialisation.

        Raises:
            SourceCheckpointError: Naming the file and the missing, unexpected or reshaped
                keys.
        """
        own = self.model.state_dict()
        loaded = sorted(key for key in own if key.split(".", 1)[0] in self.mode.loaded_components)
        state = source.dynamics_state
        missing = [key for key in loaded if key not in state]
        unexpected = sorted(key for key in state if key not in own)
        reshaped = [
            f"{key} {tuple(state[key].shape)} (expected {tuple(own[key].shape)})"
            for key in loaded
            if key in state and tuple(state[key].shape) != tuple(own[key].shape)
        ]
        problems = []
        if missing:
            problems.append(f"missing keys {missing}")
        if unexpected:
            problems.append(f"unexpected keys {unexpected}")
        if reshaped:
            problems.append(f"other shapes: {reshaped}")
        if problems:
            raise SourceCheckpointError(
                f"transfer source {source.path!r}: mode '{self.mode.value}' loads the latent "
                f"dynamics entries {loaded}; expected module {DYNAMICS_MODULE!r} to hold them "
                f"and nothing else, got {'; '.join(problems)}"
            )
        return {key: state[key] for key in loaded}

    def weight_at(self, step: int) -> float:
        """lambda at a training step (constant, or the linear schedule to 0 at max_steps)."""
        return self.hyperparameters.regularizer_weight_at(step, self.max_steps)

    @property
    def learns_model(self) -> bool:
        """Whether some part of the model is fitted during training (needs a stable encoder)."""
        return self.optimizer is not None

    def fit(
        self,
        latent: torch.Tensor,
        action: torch.Tensor,
        next_latent: torch.Tensor,
        reward: torch.Tensor,
        *,
        mask: Optional[torch.Tensor] = None,
        gradient_clip_value: float = 0.0,
    ) -> Optional[DynamicsLosses]:
        """One Adam step of the unfrozen parts on stable-encoder latents (Alg. 1, line 5).

        `latent`, `action`, `next_latent` and `reward` may hold several stacked batches (SAC
        fits on the actor's and the critic's stable latents at once); `mask` (batch,) leaves
        rows out of the losses; a positive `gradient_clip_value` clamps each gradient
        element to [-v, v] before the step.
        """
        if self.optimizer is None:
            return None
        if self.statistics is not None:
            self.statistics.add(latent)
        losses = latent_dynamics_losses(
            self.model,
            latent.detach(),
            action,
            next_latent.detach(),
            reward,
            loss=self.model_loss,
            mask=mask,
        )
        self.optimizer.zero_grad()
        losses.total.backward()
        if gradient_clip_value > 0:
            torch.nn.utils.clip_grad_value_(self.model.trainable_parameters(), gradient_clip_value)
        self.optimizer.step()
        return losses

    def encoder_losses(
        self,
        latent: torch.Tensor,
        action: torch.Tensor,
        next_latent: torch.Tensor,
        reward: torch.Tensor,
        *,
        detach_next_latent: bool = True,
        mask: Optional[torch.Tensor] = None,
    ) -> DynamicsLosses:
        """L_P and L_R for the encoder that produced `latent`; the model gets no gradient.

        With `detach_next_latent` False the gradient of L_P also reaches the encoder through
        `next_latent`; `mask` (batch,) leaves rows out of the losses.
        """
        return latent_dynamics_losses(
            self.model,
            latent,
            action,
            next_latent,
            reward,
            detach_model=True,
            loss=self.model_loss,
            detach_next_latent=detach_next_latent,
            mask=mask,
            transition_normalization=self.hyperparameters.transition_loss_normalization,
        )

    def moment_loss(self, latent: torch.Tensor) -> Optional[torch.Tensor]:
        """The moment-matching loss of a batch of the encoder's latents, or None when off."""
        if self.source_moments is None or latent.shape[0] < 2:
            return None
        return moment_matching_loss(latent, *self.source_moments)

    def explained_change(
        self,
        latent: torch.Tensor,
        action: torch.Tensor,
        next_latent: torch.Tensor,
        mask: Optional[torch.Tensor] = None,
    ) -> float:
        """The share of the latent change (phi(o) -> phi(o')) that the model explains."""
        return explained_latent_change(self.model, latent, action, next_latent, mask)

    def modules(self) -> dict[str, object]:
        """What goes into ML-Agents' checkpoint."""
        modules: dict[str, object] = {DYNAMICS_MODULE: self.model}
        if self.optimizer is not None:
            modules["Optimizer:model_optimizer"] = self.optimizer
        if self.statistics is not None:
            modules[LATENT_STATISTICS_MODULE] = self.statistics
        return modules

    def stats(
        self,
        encoder: Optional[DynamicsLosses],
        fit: Optional[DynamicsLosses],
        *,
        weight: float,
        latent: Optional[torch.Tensor] = None,
        explained_change: Optional[float] = None,
        moment_loss: Optional[torch.Tensor] = None,
    ) -> dict[str, float]:
        """TensorBoard scalars of one update.

        Args:
            encoder: The regulariser's losses on the trained encoder.
            fit: The model's own fitting losses (learn mode).
            weight: The lambda the update used.
            latent: The batch's latents phi(o), for the spread diagnostics.
            explained_change: The share of the batch's latent change that the model explains.
            moment_loss: The moment-matching loss of the batch (latent_moment_weight).
        """
        stats: dict[str, float] = {}
        if explained_change is not None and math.isfinite(explained_change):
            stats["Binding/Explained Latent Change"] = explained_change
        if moment_loss is not None:
            stats["Losses/Latent Moment Loss"] = moment_loss.item()
        if latent is not None and latent.shape[0] >= 2:
            spread = latent_spread(latent)
            stats["Latent/Mean Squared Distance To Mean"] = spread.mean_squared_distance
            stats["Latent/Mean Pairwise Cosine"] = spread.mean_pairwise_cosine
        if encoder is not None:
            stats["Losses/Transition Loss"] = encoder.transition.item()
            stats["Losses/Reward Model Loss"] = encoder.reward.item()
            stats["Policy/Regularizer Weight"] = weight
        if fit is not None:
            stats["Losses/Model Fit Transition Loss"] = fit.transition.item()
            stats["Losses/Model Fit Reward Loss"] = fit.reward.item()
        return stats

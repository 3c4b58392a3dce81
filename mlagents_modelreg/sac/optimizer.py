"""ML-Agents' SAC optimizer with the latent dynamics regulariser on the actor's encoder."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Optional, cast

import torch
from mlagents.trainers.buffer import AgentBuffer, BufferKey
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.sac.optimizer_torch import TorchSACOptimizer
from mlagents.trainers.settings import TrainerSettings
from mlagents.trainers.torch_entities.action_log_probs import ActionLogProbs
from mlagents.trainers.torch_entities.agent_action import AgentAction
from mlagents.trainers.torch_entities.utils import ModelUtils
from mlagents.trainers.trajectory import ObsUtil
from mlagents_envs.timers import timed

from mlagents_modelreg.checkpoint import (
    DYNAMICS_MODULE,
    POLICY_HEAD_PREFIXES,
    SourceCheckpoint,
    check_compatible,
    find_and_load_source,
)
from mlagents_modelreg.networks import ModelRegActor
from mlagents_modelreg.regularizer import (
    DynamicsLosses,
    LatentDynamicsModel,
    latent_dynamics_losses,
    regularized_loss,
)
from mlagents_modelreg.settings import Mode, SACModelRegSettings


@dataclass(frozen=True)
class TransitionBatch:
    """The (o, a, r, o') tensors of a mini-batch that the regulariser reads."""

    observations: list[torch.Tensor]
    next_observations: list[torch.Tensor]
    actions: torch.Tensor
    rewards: torch.Tensor

    @staticmethod
    def from_buffer(batch: AgentBuffer, num_observations: int) -> TransitionBatch:
        """Reads the tensors from an ML-Agents mini-batch."""
        return TransitionBatch(
            observations=[
                ModelUtils.list_to_tensor(obs)
                for obs in ObsUtil.from_buffer(batch, num_observations)
            ],
            next_observations=[
                ModelUtils.list_to_tensor(obs)
                for obs in ObsUtil.from_buffer_next(batch, num_observations)
            ],
            actions=AgentAction.from_buffer(batch).continuous_tensor,
            rewards=ModelUtils.list_to_tensor(batch[BufferKey.ENVIRONMENT_REWARDS]),
        )


class SACModelRegOptimizer(TorchSACOptimizer):
    """TorchSACOptimizer whose policy loss is L_SAC + lambda * (L_P + L_R).

    In learn mode P and R get one Adam step per update on a stable copy of the encoder before
    the actor's step (Algorithm 1); in the transfer modes the loaded parts stay frozen
    (Algorithm 2). Nothing else of SAC changes.

    Args:
        policy: The TorchPolicy, whose actor is a ModelRegActor.
        trainer_settings: Trainer settings with SACModelRegSettings hyperparameters.
        behavior_name: The behaviour, for error messages.
        results_dir: ML-Agents' results folder, where run ids in `transfer_from` are found.
    """

    def __init__(
        self,
        policy: TorchPolicy,
        trainer_settings: TrainerSettings,
        *,
        behavior_name: str,
        results_dir: str,
    ) -> None:
        super().__init__(policy, trainer_settings)
        hyperparameters = cast(SACModelRegSettings, trainer_settings.hyperparameters)
        action_spec = policy.behavior_spec.action_spec
        if action_spec.discrete_size > 0:
            raise UnityTrainerException(
                f"sac_modelreg: behaviour {behavior_name!r} has discrete action branches "
                f"{action_spec.discrete_branches}; expected continuous actions only "
                "(use dqn_modelreg for discrete actions)"
            )
        self.actor = cast(ModelRegActor, policy.actor)
        self.mode = hyperparameters.parsed_mode
        self.regularizer_weight = hyperparameters.regularizer_weight
        self.stable_encoder_interval = hyperparameters.stable_encoder_interval
        self.latent_dynamics = LatentDynamicsModel(
            hyperparameters.latent_size, continuous_action_size=action_spec.continuous_size
        )
        if self.mode.needs_source:
            source = find_and_load_source(hyperparameters.transfer_from or "", results_dir)
            check_compatible(
                source,
                behavior_name=behavior_name,
                latent_size=hyperparameters.latent_size,
                continuous_action_size=action_spec.continuous_size,
                num_discrete_actions=0,
            )
            self._load_from_source(source)
        self.latent_dynamics.freeze(self.mode.frozen_components)
        trainable = self.latent_dynamics.trainable_parameters()
        self.model_optimizer: Optional[torch.optim.Optimizer] = None
        self.stable_encoder: Optional[torch.nn.Module] = None
        if self.mode.uses_regularizer and trainable:
            self.model_optimizer = torch.optim.Adam(
                trainable, lr=hyperparameters.effective_model_learning_rate
            )
            self.stable_encoder = copy.deepcopy(self.actor.network_body).requires_grad_(False)
        self._transitions: Optional[TransitionBatch] = None
        self._regularizer_losses: Optional[DynamicsLosses] = None
        self._base_policy_loss = 0.0
        self._num_updates = 0

    def _load_from_source(self, source: SourceCheckpoint) -> None:
        if self.mode is Mode.FINETUNE:
            head_state = source.policy_head_state()
            own_head = {
                key: value
                for key, value in self.actor.state_dict().items()
                if key.startswith(POLICY_HEAD_PREFIXES)
            }
            mismatched = sorted(
                key
                for key in own_head.keys() | head_state.keys()
                if key not in own_head
                or key not in head_state
                or own_head[key].shape != head_state[key].shape
            )
            if mismatched:
                raise UnityTrainerException(
                    f"transfer source {source.path!r}: expected a policy head with the same "
                    "policy_head_layers, hidden_units and action space as this run, but these "
                    f"entries differ: {mismatched[:6]}"
                )
            self.actor.load_state_dict(head_state, strict=False)
            for parameter in self.actor.head_parameters():
                parameter.requires_grad_(False)
            return
        wanted = ("action_encoder.",) + tuple(
            f"{name}." for name in self.mode.frozen_components if name != "action_encoder"
        )
        state = {k: v for k, v in source.dynamics_state.items() if k.startswith(wanted)}
        self.latent_dynamics.load_state_dict(state, strict=False)

    def _fit_dynamics_model(self, transitions: TransitionBatch) -> Optional[DynamicsLosses]:
        """One Adam step of the unfrozen model parts on the stable encoder (Alg. 1, line 5)."""
        if self.model_optimizer is None or self.stable_encoder is None:
            return None
        with torch.no_grad():
            latent, next_latent = self.stable_encoder.encode_pair(
                transitions.observations, transitions.next_observations
            )
        losses = latent_dynamics_losses(
            self.latent_dynamics, latent, transitions.actions, next_latent, transitions.rewards
        )
        self.model_optimizer.zero_grad()
        losses.total.backward()
        self.model_optimizer.step()
        return losses

    def _encoder_regularizer_losses(self, transitions: TransitionBatch) -> DynamicsLosses:
        """L_P and L_R of the actor's encoder against the (fixed in this step) model."""
        latent, next_latent = self.actor.network_body.encode_pair(
            transitions.observations, transitions.next_observations
        )
        return latent_dynamics_losses(
            self.latent_dynamics,
            latent,
            transitions.actions,
            next_latent,
            transitions.rewards,
            detach_model=True,
        )

    def sac_policy_loss(
        self,
        log_probs: ActionLogProbs,
        q1p_outs: dict[str, torch.Tensor],
        loss_masks: torch.Tensor,
    ) -> torch.Tensor:
        """SAC's policy loss plus lambda * (L_P + L_R) on the actor's encoder."""
        policy_loss = super().sac_policy_loss(log_probs, q1p_outs, loss_masks)
        self._base_policy_loss = policy_loss.item()
        if self._transitions is None or not self.mode.uses_regularizer:
            return policy_loss
        self._regularizer_losses = self._encoder_regularizer_losses(self._transitions)
        return regularized_loss(policy_loss, self._regularizer_losses, self.regularizer_weight)

    @timed
    def update(self, batch: AgentBuffer, num_sequences: int) -> dict[str, float]:
        """One SAC update with the regulariser; returns SAC's stats and the model's."""
        if self.mode.uses_regularizer:
            self._transitions = TransitionBatch.from_buffer(
                batch, len(self.policy.behavior_spec.observation_specs)
            )
        fit_losses = self._fit_dynamics_model(self._transitions) if self._transitions else None
        try:
            stats = super().update(batch, num_sequences)
        finally:
            self._transitions = None
        self._num_updates += 1
        if (
            self.stable_encoder is not None
            and self._num_updates % self.stable_encoder_interval == 0
        ):
            self.stable_encoder.load_state_dict(self.actor.network_body.state_dict())
        stats["Losses/Policy Loss"] = self._base_policy_loss
        if self._regularizer_losses is not None:
            stats["Losses/Transition Loss"] = self._regularizer_losses.transition.item()
            stats["Losses/Reward Model Loss"] = self._regularizer_losses.reward.item()
            stats["Policy/Regularizer Weight"] = self.regularizer_weight
        if fit_losses is not None:
            stats["Losses/Model Fit Transition Loss"] = fit_losses.transition.item()
            stats["Losses/Model Fit Reward Loss"] = fit_losses.reward.item()
        return stats

    def get_modules(self) -> dict[str, object]:
        """SAC's checkpointed modules plus the dynamics model (and its optimizer)."""
        modules = super().get_modules()
        modules[DYNAMICS_MODULE] = self.latent_dynamics
        if self.model_optimizer is not None and self.stable_encoder is not None:
            modules["Optimizer:model_optimizer"] = self.model_optimizer
            modules["Optimizer:stable_encoder"] = self.stable_encoder
        return modules

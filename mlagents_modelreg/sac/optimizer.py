"""ML-Agents' SAC optimizer with the latent dynamics regulariser on the actor's encoder."""

from __future__ import annotations

import copy
from typing import Optional, cast

import torch
from mlagents.trainers.buffer import AgentBuffer
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.sac.optimizer_torch import TorchSACOptimizer
from mlagents.trainers.settings import TrainerSettings
from mlagents.trainers.torch_entities.action_log_probs import ActionLogProbs
from mlagents_envs.timers import timed

from mlagents_modelreg.dynamics import DynamicsRegularizer, TransitionBatch
from mlagents_modelreg.networks import LatentNetworkBody, ModelRegActor
from mlagents_modelreg.regularizer import DynamicsLosses, regularized_loss
from mlagents_modelreg.settings import SACModelRegSettings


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
        self.dynamics = DynamicsRegularizer(
            hyperparameters,
            self.actor,
            behavior_name=behavior_name,
            results_dir=results_dir,
            continuous_action_size=action_spec.continuous_size,
        )
        self.stable_encoder_interval = hyperparameters.stable_encoder_interval
        self.stable_encoder: Optional[LatentNetworkBody] = None
        if self.dynamics.learns_model:
            self.stable_encoder = copy.deepcopy(self.actor.network_body).requires_grad_(False)
        self._transitions: Optional[TransitionBatch] = None
        self._encoder_losses: Optional[DynamicsLosses] = None
        self._base_policy_loss = 0.0
        self._num_updates = 0

    @property
    def latent_dynamics(self) -> torch.nn.Module:
        """The LatentDynamicsModel (P, R and the action encoder)."""
        return self.dynamics.model

    @property
    def model_optimizer(self) -> Optional[torch.optim.Optimizer]:
        """Adam of the model parts that are learned; None when all are frozen."""
        return self.dynamics.optimizer

    def _fit_dynamics_model(self, transitions: TransitionBatch) -> Optional[DynamicsLosses]:
        if self.stable_encoder is None:
            return None
        with torch.no_grad():
            latent, next_latent = self.stable_encoder.encode_pair(
                transitions.observations, transitions.next_observations
            )
        return self.dynamics.fit(latent, transitions.actions, next_latent, transitions.rewards)

    def sac_policy_loss(
        self,
        log_probs: ActionLogProbs,
        q1p_outs: dict[str, torch.Tensor],
        loss_masks: torch.Tensor,
    ) -> torch.Tensor:
        """SAC's policy loss plus lambda * (L_P + L_R) on the actor's encoder."""
        policy_loss = super().sac_policy_loss(log_probs, q1p_outs, loss_masks)
        self._base_policy_loss = policy_loss.item()
        if self._transitions is None:
            return policy_loss
        transitions = self._transitions
        body = self.actor.network_body
        # TorchSACOptimizer.update has just run the actor on this batch's observations: its
        # latent (with gradients) is phi(o). The next latent is a target (no gradient).
        latent = body.last_latent
        batch_size = transitions.observations[0].shape[0]
        if latent is None or not latent.requires_grad or latent.shape[0] != batch_size:
            latent = body.encode(transitions.observations)
        with torch.no_grad():
            next_latent = body.encode(transitions.next_observations)
        self._encoder_losses = self.dynamics.encoder_losses(
            latent, transitions.actions, next_latent, transitions.rewards
        )
        return regularized_loss(policy_loss, self._encoder_losses, self.dynamics.weight)

    @timed
    def update(self, batch: AgentBuffer, num_sequences: int) -> dict[str, float]:
        """One SAC update with the regulariser; returns SAC's stats and the model's."""
        fit_losses = None
        if self.dynamics.mode.uses_regularizer:
            self._transitions = TransitionBatch.from_buffer(
                batch, len(self.policy.behavior_spec.observation_specs), discrete=False
            )
            fit_losses = self._fit_dynamics_model(self._transitions)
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
        stats.update(self.dynamics.stats(self._encoder_losses, fit_losses))
        return stats

    def get_modules(self) -> dict[str, object]:
        """SAC's checkpointed modules plus the dynamics model (and what fits it)."""
        modules = super().get_modules()
        modules.update(self.dynamics.modules())
        if self.stable_encoder is not None:
            modules["Optimizer:stable_encoder"] = self.stable_encoder
        return modules

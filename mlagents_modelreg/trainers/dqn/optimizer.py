"""DQN on ML-Agents' optimizer interface, with the latent dynamics regulariser."""

from __future__ import annotations

import contextlib
import copy
from typing import Optional, cast

import torch
from mlagents.trainers.buffer import AgentBuffer, RewardSignalUtil
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.optimizer.torch_optimizer import TorchOptimizer
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.settings import RewardSignalType, TrainerSettings
from mlagents.trainers.torch_entities.utils import ModelUtils
from mlagents_envs.timers import timed
from torch.nn import functional

from mlagents_modelreg.method.kickstart import softened_q_kl
from mlagents_modelreg.method.networks import (
    LatentNetworkBody,
    ModelRegQNetwork,
    batch_statistics_mode,
    eval_mode,
)
from mlagents_modelreg.method.regularizer import regularized_loss
from mlagents_modelreg.trainers import multistep
from mlagents_modelreg.trainers.checkpoint import (
    EPISODE_COUNT_MODULE,
    KICKSTART_TEACHER_MODULE,
    REWARD_SIGNAL_UPDATE_COUNT_MODULE,
    UPDATE_COUNT_MODULE,
)
from mlagents_modelreg.trainers.counts import SavedCount
from mlagents_modelreg.trainers.dynamics import DynamicsRegularizer, TransitionBatch
from mlagents_modelreg.trainers.new_input_rate import NewInputRate
from mlagents_modelreg.trainers.replay import PrioritizedMiniBatch
from mlagents_modelreg.trainers.settings import BINDING_PHASE, FULL_PHASE, DQNModelRegSettings
from mlagents_modelreg.trainers.time_aligned import ACTOR_LATENTS
from mlagents_modelreg.trainers.update_backend import UpdateBackend


def _forward_groups(
    network: ModelRegQNetwork, groups: list[list[torch.Tensor]], *, split_images: bool = False
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """(latent, Q-values) of each group of observations, from one batched forward pass.

    A group given twice (the same list object) is computed once. A network with BatchNorm in
    train mode (the online network with `pixel_encoder: paper`) gets one pass per group, so
    that the batch statistics of one group do not normalise another. With `split_images`
    (the fast update path) image groups get one pass each too: on the CPU a batch of 256
    3x40x90 images through the convolutions takes 2.5x the time of two batches of 128, and
    the concatenation is saved (the same numbers: each image's result does not depend on
    the others' in eval mode; tests/trainers/test_fast_update.py).
    """
    distinct: list[list[torch.Tensor]] = []
    for group in groups:
        if not any(group is seen for seen in distinct):
            distinct.append(group)
    outputs: list[tuple[torch.Tensor, torch.Tensor]]
    has_images = any(observation.dim() >= 4 for observation in distinct[0])
    if (network.training and network.network_body.uses_batch_norm) or (split_images and has_images):
        outputs = [network.latent_and_q(group) for group in distinct]
    else:
        latent, q_values = network.latent_and_q(
            [torch.cat(parts) for parts in zip(*distinct, strict=True)]
        )
        sizes = [group[0].shape[0] for group in distinct]
        outputs = list(zip(latent.split(sizes), q_values.split(sizes), strict=True))
    return [
        outputs[next(i for i, seen in enumerate(distinct) if seen is group)] for group in groups
    ]


class DQNModelRegOptimizer(TorchOptimizer):
    """Double DQN with a target network; TD loss + lambda * (L_P + L_R) on the encoder.

    Each update, in the paper's order: fit the unfrozen parts of P and R on the target
    network's latents (the stable encoder), then one Adam step of the Q-network on
    Huber(Q(o, a), r + gamma * (1 - done) * Q_target(o', argmax_a' Q(o', a'))) plus the
    regulariser (and, in the reuse modes with `kickstart_weight`, the kickstarting KL),
    then, every `target_update_interval` updates, copy the Q-network into the target
    network (or every `target_update_interval` episodes, see `end_episode`).

    The Q-network is updated in train mode, the target network is kept in eval mode: with
    BatchNorm (`pixel_encoder: paper`) the online network normalises with batch statistics,
    one pass per group of observations, and the target network with the running statistics
    it was copied with, as in the authors' code. With `model_loss_skip_terminal` the
    transitions into terminal states are left out of L_P and L_R.

    Args:
        policy: The TorchPolicy, whose actor is a ModelRegQNetwork.
        trainer_settings: Trainer settings with DQNModelRegSettings hyperparameters.
        behavior_name: The behaviour, for error messages.
        results_dir: Where run ids in `transfer_from` are looked up.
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
        self.hyperparameters = cast(DQNModelRegSettings, trainer_settings.hyperparameters)
        gammas = {settings.gamma for settings in trainer_settings.reward_signals.values()}
        if len(gammas) != 1:
            raise UnityTrainerException(
                f"dqn_modelreg: behaviour {behavior_name!r} has reward signals with gammas "
                f"{sorted(gammas)}; expected one gamma shared by all reward signals"
            )
        self.gamma = gammas.pop()
        others = [
            signal.value
            for signal in trainer_settings.reward_signals
            if signal is not RewardSignalType.EXTRINSIC
        ]
        if self.hyperparameters.n_step > 1 and others:
            raise UnityTrainerException(
                f"dqn_modelreg: behaviour {behavior_name!r} has n_step "
                f"{self.hyperparameters.n_step} and reward signals {others}; expected only "
                "the extrinsic reward signal with n_step > 1 (n-step returns are summed when "
                "a trajectory arrives, and learned rewards would go stale)"
            )
        self.q_network = cast(ModelRegQNetwork, policy.actor)
        self.target_network = copy.deepcopy(self.q_network).requires_grad_(False).eval()
        self.dynamics = DynamicsRegularizer(
            self.hyperparameters,
            self.q_network,
            behavior_name=behavior_name,
            results_dir=results_dir,
            max_steps=trainer_settings.max_steps,
            num_discrete_actions=self.q_network.num_actions,
        )
        if self.dynamics.mode.spec.loads_policy:
            self.copy_to_target()  # the target network bootstraps with the loaded Q head too
        self.new_input_rate: Optional[NewInputRate] = None
        if (
            self.dynamics.mode.spec.inherits
            and self.hyperparameters.new_input_learning_rate_scale < 1
        ):
            self.new_input_rate = NewInputRate(
                [self.q_network],
                self.hyperparameters.input_maps,
                self.hyperparameters.new_input_learning_rate_scale,
            )
        #: Kickstarting's teacher: the Q-network as it was when full training began (a frozen
        #: copy, taken again at that update; checkpointed so that a resumed run keeps it).
        self.kickstart_teacher: Optional[ModelRegQNetwork] = None
        if self.hyperparameters.kickstart_weight > 0:
            self.kickstart_teacher = copy.deepcopy(self.q_network).requires_grad_(False).eval()
        self.q_optimizer = torch.optim.Adam(
            [p for p in self.q_network.parameters() if p.requires_grad],
            lr=self.hyperparameters.learning_rate,
        )
        self.decay_learning_rate = ModelUtils.DecayedValue(
            self.hyperparameters.learning_rate_schedule,
            self.hyperparameters.learning_rate,
            1e-10,
            trainer_settings.max_steps,
        )
        self.update_count = SavedCount()
        self.reward_signal_update_count = SavedCount()
        self.episode_count = SavedCount()
        # DQN's update is this package's own, so the fast path changes only its kernels and Adam.
        self.backend = UpdateBackend.for_trainer(
            self.hyperparameters, policy.network_settings.hidden_units
        )
        self.backend.route(
            [self.q_network, self.target_network, self.dynamics.model]
            + ([self.kickstart_teacher] if self.kickstart_teacher is not None else [])
        )

    @property
    def critic(self) -> ModelRegQNetwork:
        """The Q-network (DQN has no separate critic)."""
        return self.q_network

    def _rewards(self, batch: AgentBuffer) -> torch.Tensor:
        return sum(
            ModelUtils.list_to_tensor(batch[RewardSignalUtil.rewards_key(name)])
            for name in self.reward_signals
        )

    def _bootstrap(
        self, batch: AgentBuffer, transitions: TransitionBatch
    ) -> tuple[torch.Tensor, list[torch.Tensor], torch.Tensor]:
        """Returns, the observations to bootstrap from and their discounts (0 if terminal).

        One-step: r, o' and gamma * (1 - done). With n-step fields in the batch (see
        `multistep`): G_t, the observation after the lookahead and d_t.
        """
        if multistep.RETURN_KEY not in batch:
            return (
                self._rewards(batch),
                transitions.next_observations,
                self.gamma * (1.0 - transitions.dones),
            )
        count = len(transitions.observations)
        keys = [multistep.next_observation_key(index) for index in range(count)]
        if any(key not in batch for key in keys):
            raise UnityTrainerException(
                "n_step: expected the mini-batch to hold the lookahead observations "
                "(sampled by MirroredAgentBuffer), got a batch without them"
            )
        return (
            ModelUtils.list_to_tensor(batch[multistep.RETURN_KEY]),
            [ModelUtils.list_to_tensor(batch[key]) for key in keys],
            ModelUtils.list_to_tensor(batch[multistep.DISCOUNT_KEY]),
        )

    @timed
    def update(self, batch: AgentBuffer, num_sequences: int) -> dict[str, float]:
        """One DQN update on a mini-batch; returns the stats to report."""
        transitions = TransitionBatch.from_buffer(
            batch, len(self.policy.behavior_spec.observation_specs), discrete=True
        )
        actions = transitions.actions.long()
        phase = self.hyperparameters.phase_of_update(self.update_count.value)
        self._take_kickstart_teacher(phase)  # before this update's passes move BatchNorm
        observations, next_observations = transitions.observations, transitions.next_observations
        returns, bootstrap_observations, discounts = self._bootstrap(batch, transitions)
        self.target_network.network_body.copy_normalization(self.q_network.network_body)
        model_optimizer = self.dynamics.optimizer
        self.backend.prepare(
            [self.q_optimizer] + ([model_optimizer] if model_optimizer is not None else [])
        )
        fit_losses = None
        model_mask = (
            1.0 - transitions.dones if self.hyperparameters.model_loss_skip_terminal else None
        )
        with torch.no_grad():
            stable = [observations, next_observations] if self.dynamics.learns_model else []
            split_images = self.backend.fast
            target_outputs = _forward_groups(
                self.target_network, [*stable, bootstrap_observations], split_images=split_images
            )
            next_target_q = target_outputs[-1][1]
            # The online network sees o' only where it is used: in train mode every pass also
            # moves BatchNorm's running statistics (the authors' single run never shows it o').
            uses_regularizer = self.dynamics.mode.uses_regularizer
            double_dqn = self.hyperparameters.double_dqn
            online_groups = [next_observations] if uses_regularizer else []
            online_groups += [bootstrap_observations] if double_dqn else []
            online_outputs = (
                _forward_groups(self.q_network, online_groups, split_images=split_images)
                if online_groups
                else []
            )
            next_latent = online_outputs[0][0] if uses_regularizer else None
            next_online_q = online_outputs[-1][1] if double_dqn else None
        if self.dynamics.learns_model:
            (stable_latent, _), (stable_next_latent, _) = target_outputs[:2]
            fit_losses = self.dynamics.fit(
                stable_latent,
                actions,
                stable_next_latent,
                transitions.rewards,
                mask=model_mask,
                gradient_clip_value=self.hyperparameters.gradient_clip_value,
            )

        latent, q_current = self.q_network.latent_and_q(observations)
        q_taken = q_current.gather(1, actions.unsqueeze(1)).squeeze(1)
        with torch.no_grad():
            chooser = next_online_q if next_online_q is not None else next_target_q
            next_actions = chooser.argmax(dim=1, keepdim=True)
            next_q = next_target_q.gather(1, next_actions).squeeze(1)
            td_target = returns + discounts * next_q
        td_loss = self._td_loss(batch, q_taken, td_target)
        encoder_losses = None
        explained_change = None
        if next_latent is not None:
            encoder_losses = self.dynamics.encoder_losses(
                latent, actions, next_latent, transitions.rewards, mask=model_mask
            )
            explained_change = self.dynamics.explained_change(
                latent, actions, next_latent, model_mask
            )
        step = self.policy.get_current_step()
        weight = self.dynamics.weight_at(step)
        moment_loss = self.dynamics.moment_loss(latent)
        binding = phase == BINDING_PHASE
        kickstart_weight, kickstart_loss = self._kickstart(phase, observations, q_current)
        # While binding, the regulariser alone trains the encoder: the TD loss is left out.
        loss = regularized_loss(
            td_loss * 0.0 if binding else td_loss,
            encoder_losses,
            weight,
            moment_loss=moment_loss,
            moment_weight=self.dynamics.moment_weight,
        )
        if kickstart_loss is not None:
            loss = loss + kickstart_weight * kickstart_loss

        learning_rate = self.decay_learning_rate.get_value(self.policy.get_current_step())
        ModelUtils.update_learning_rate(self.q_optimizer, learning_rate)
        self.q_optimizer.zero_grad()
        loss.backward()
        if self.hyperparameters.gradient_clip_value > 0:
            torch.nn.utils.clip_grad_value_(
                self.q_network.parameters(), self.hyperparameters.gradient_clip_value
            )
        if self.hyperparameters.gradient_clip_norm > 0:
            torch.nn.utils.clip_grad_norm_(
                self.q_network.parameters(), self.hyperparameters.gradient_clip_norm
            )
        with self.new_input_rate.scaled() if self.new_input_rate else contextlib.nullcontext():
            self.q_optimizer.step()
        self.update_count.value += 1
        if (
            self.hyperparameters.target_update_unit == "updates"
            and self.update_count.value % self.hyperparameters.target_update_interval == 0
        ):
            self.copy_to_target()

        stats = {
            "Losses/Q Loss": td_loss.item(),
            "Policy/Q Value": q_taken.mean().item(),
            "Policy/Learning Rate": learning_rate,
        }
        stats.update(
            self.dynamics.stats(
                encoder_losses,
                fit_losses,
                weight=weight,
                latent=latent if self.dynamics.mode.uses_regularizer else None,
                explained_change=explained_change,
                moment_loss=moment_loss,
            )
        )
        if self.hyperparameters.binding_warmup_steps > 0:
            stats["Policy/Binding Phase"] = float(binding)
        if kickstart_loss is not None:
            stats["Losses/Kickstart KL"] = kickstart_loss.item()
            stats["Policy/Kickstart Weight"] = kickstart_weight
        return stats

    def _take_kickstart_teacher(self, phase: str) -> None:
        """At the first update of full training (after the binding warm-up), the teacher
        becomes a copy of the Q-network as it is then."""
        first_full = self.hyperparameters.starts_full_training(self.update_count.value)
        if self.kickstart_teacher is not None and first_full:
            self.kickstart_teacher.load_state_dict(self.q_network.state_dict())

    def _kickstart(
        self, phase: str, observations: list[torch.Tensor], q_values: torch.Tensor
    ) -> tuple[float, Optional[torch.Tensor]]:
        """Kickstarting's weight and KL(teacher || Q-network) of this update (None: none).

        The KL of the softened Q-values (`kickstart_temperature`) on the batch's
        observations; the teacher normalises as the Q-network does in the update (with
        BatchNorm: the batch's statistics, its own running ones left as taken), so that the
        two agree where the weights do.
        """
        teacher = self.kickstart_teacher
        if teacher is None or phase != FULL_PHASE:
            return 0.0, None
        weight = self.hyperparameters.kickstart_weight_after(self.update_count.value)
        if weight <= 0:
            return 0.0, None
        same_mode = batch_statistics_mode if self.q_network.training else eval_mode
        with torch.no_grad(), same_mode(teacher):
            _, teacher_q = teacher.latent_and_q(observations)
        divergence = softened_q_kl(teacher_q, q_values, self.hyperparameters.kickstart_temperature)
        return weight, divergence

    def time_aligned_encoders(self) -> list[tuple[LatentNetworkBody, str]]:
        """The encoders that mode time_aligned pre-trains, each with the latents it is fitted
        to: the Q-network's, to the source's."""
        return [(self.q_network.network_body, ACTOR_LATENTS)]

    def alignment_head_divergence(
        self, latent: torch.Tensor, source_latent: torch.Tensor
    ) -> torch.Tensor:
        """How differently the Q head ranks its actions on `latent` than on `source_latent`.

        KL of the softened Q-values (`alignment_head_temperature`), the source latents' a
        fixed target: the time-aligned fit's policy distillation (`alignment_head_weight`).
        """
        with torch.no_grad():
            teacher = self.q_network.q_values_of_latent(source_latent)
        student = self.q_network.q_values_of_latent(latent)
        return softened_q_kl(teacher, student, self.hyperparameters.alignment_head_temperature)

    def after_encoder_pretraining(self) -> None:
        """The target network starts from the pre-trained Q-network."""
        self.copy_to_target()

    def copy_to_target(self) -> None:
        """Copies the Q-network's weights and BatchNorm statistics into the target network."""
        self.target_network.load_state_dict(self.q_network.state_dict())

    def update_reward_signals(self, batch: AgentBuffer) -> dict[str, float]:
        """ML-Agents' reward-signal update, counted so that a resumed run goes on with it."""
        stats = super().update_reward_signals(batch)
        self.reward_signal_update_count.value += 1
        return stats

    def end_episode(self) -> None:
        """Counts a finished episode; copies the target network every N with unit episodes.

        With `target_update_unit: episodes` the copy follows the 1st, (N+1)-th, (2N+1)-th ...
        episode, as the authors' code (`i_episode % N == 0` counted from 0). The trainer calls
        this once per episode that ends (terminal or interrupted), of any agent. The count
        is checkpointed, so a resumed run copies where an uninterrupted one would.
        """
        self.episode_count.value += 1
        if (
            self.hyperparameters.target_update_unit == "episodes"
            and (self.episode_count.value - 1) % self.hyperparameters.target_update_interval == 0
        ):
            self.copy_to_target()

    @staticmethod
    def _td_loss(
        batch: AgentBuffer, q_taken: torch.Tensor, td_target: torch.Tensor
    ) -> torch.Tensor:
        """Huber TD loss; importance-weighted, with priorities updated, for prioritized replay.

        Only the TD loss is weighted: the latent model's losses are not estimates of the
        value update that the sampling skews.
        """
        if not isinstance(batch, PrioritizedMiniBatch):
            return functional.smooth_l1_loss(q_taken, td_target)
        batch.update_priorities((q_taken - td_target).detach().numpy())
        per_sample = functional.smooth_l1_loss(q_taken, td_target, reduction="none")
        return (torch.as_tensor(batch.importance_weights) * per_sample).mean()

    def get_modules(self) -> dict[str, object]:
        """Checkpointed modules: networks, optimizer, counts, dynamics model, reward signals."""
        modules: dict[str, object] = {
            "Optimizer:target_network": self.target_network,
            "Optimizer:q_optimizer": self.q_optimizer,
            UPDATE_COUNT_MODULE: self.update_count,
            EPISODE_COUNT_MODULE: self.episode_count,
            REWARD_SIGNAL_UPDATE_COUNT_MODULE: self.reward_signal_update_count,
        }
        if self.kickstart_teacher is not None:
            modules[KICKSTART_TEACHER_MODULE] = self.kickstart_teacher
        modules.update(self.dynamics.modules())
        for reward_provider in self.reward_signals.values():
            modules.update(reward_provider.get_modules())
        return modules

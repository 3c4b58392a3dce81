"""ML-Agents' SAC optimizer with the latent dynamics regulariser on the actor's encoder.

Optionally (`regularize_critic`) the value network V gets a latent of its own and its encoder
is regularised too, as in the authors' ML-Agents fork (`encode_critic`).
"""

from __future__ import annotations

import contextlib
import copy
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Optional, cast

import torch
from mlagents.torch_utils import default_device
from mlagents.trainers.buffer import AgentBuffer
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.sac.optimizer_torch import TorchSACOptimizer
from mlagents.trainers.settings import NetworkSettings, TrainerSettings
from mlagents.trainers.torch_entities.action_log_probs import ActionLogProbs
from mlagents.trainers.torch_entities.networks import ValueNetwork
from mlagents.trainers.torch_entities.utils import ModelUtils
from mlagents_envs.base_env import BehaviorSpec
from mlagents_envs.logging_util import get_logger
from mlagents_envs.timers import timed

from mlagents_modelreg.method.kickstart import gaussian_kl
from mlagents_modelreg.method.networks import (
    LatentNetworkBody,
    ModelRegActor,
    batch_statistics_mode,
    eval_mode,
    latent_value_network,
)
from mlagents_modelreg.method.regularizer import DynamicsLosses, regularized_loss
from mlagents_modelreg.trainers.checkpoint import (
    ENTROPY_COEFFICIENT_MODULE,
    KICKSTART_TEACHER_MODULE,
    Q_NETWORK_MODULE,
    REWARD_SIGNAL_UPDATE_COUNT_MODULE,
    TARGET_VALUE_NETWORK_MODULE,
    UPDATE_COUNT_MODULE,
    VALUE_HEAD_PREFIXES,
    VALUE_NETWORK_MODULE,
    SourceCheckpoint,
    SourceCheckpointError,
    matching_head_state,
)
from mlagents_modelreg.trainers.counts import SavedCount
from mlagents_modelreg.trainers.dynamics import (
    DynamicsRegularizer,
    TransitionBatch,
    load_inherited,
)
from mlagents_modelreg.trainers.new_input_rate import NewInputRate
from mlagents_modelreg.trainers.sac.fast_update import fast_sac_update
from mlagents_modelreg.trainers.settings import (
    BINDING_PHASE,
    CRITIC_WARMUP_PHASE,
    FULL_PHASE,
    SACModelRegSettings,
)
from mlagents_modelreg.trainers.time_aligned import ACTOR_LATENTS
from mlagents_modelreg.trainers.update_backend import UpdateBackend

logger = get_logger(__name__)

#: The critics that can have a latent of their own, by the name their latents go under: the
#: checkpoint module and key prefix of each, and whether it reads the action after the latent.
LATENT_CRITICS: dict[str, tuple[str, str, bool]] = {
    "value": (VALUE_NETWORK_MODULE, "", False),
    "q1": (Q_NETWORK_MODULE, "q1_network.", True),
    "q2": (Q_NETWORK_MODULE, "q2_network.", True),
}


def latent_critic_names(hyperparameters: SACModelRegSettings) -> list[str]:
    """The critics a run gives a latent: ``value`` (regularize_critic), ``q1``, ``q2``
    (latent_q_networks)."""
    names = ["value"] if hyperparameters.regularize_critic else []
    return names + (["q1", "q2"] if hyperparameters.latent_q_networks else [])


def new_latent_critic(
    name: str,
    hyperparameters: SACModelRegSettings,
    stream_names: list[str],
    behavior_spec: BehaviorSpec,
    network_settings: NetworkSettings,
) -> ValueNetwork:
    """A new critic `name` (of LATENT_CRITICS) with a latent, as a run of these settings has.

    The optimizer builds its critics with it, and `align` rebuilds a source's to read their
    latents (research.rollouts), so that both build the same networks.
    """
    _, _, reads_action = LATENT_CRITICS[name]
    return latent_value_network(
        stream_names,
        behavior_spec.observation_specs,
        network_settings,
        action_size=behavior_spec.action_spec.continuous_size if reads_action else 0,
        **hyperparameters.network_kwargs(),
    )


@dataclass
class _UpdateState:
    """What one update hands from `update` to the loss hooks SAC's update calls.

    Attributes:
        transitions: The mini-batch's (o, a, r, o') tensors; None where nothing regularises.
        weight: lambda for this update.
        phase: BINDING_PHASE (the regulariser alone trains), CRITIC_WARMUP_PHASE (the critics
            and the regulariser) or FULL_PHASE (everything, as SAC).
        forward_latents: Per encoder (by id), the latents of the forward passes SAC's update
            ran through it, as `LatentNetworkBody.keeping_latents` collects them.
        actor_losses: L_P, L_R of the actor's encoder, once computed.
        critic_losses: L_P, L_R of V's encoder, once computed (regularize_critic).
        actor_latent: The actor's phi(o), for the spread diagnostics.
        actor_next_latent: The actor's phi(o'), for the binding diagnostic.
        moment_loss: The moment-matching loss of the actor's latents (latent_moment_weight).
        kickstart_weight: The kickstarting weight of this update (0: none).
        kickstart_loss: KL(teacher || policy) on the batch, once computed.
        base_policy_loss: SAC's policy loss without the regulariser.
        base_value_loss: SAC's value loss without the regulariser.
        binding_q_losses: SAC's Q1 and Q2 losses in the binding phase, which leaves them out
            of the update (logged as measured, not as the zero that trains).
    """

    transitions: Optional[TransitionBatch]
    weight: float
    phase: str = FULL_PHASE
    forward_latents: dict[int, list[torch.Tensor]] = field(default_factory=dict)
    actor_losses: Optional[DynamicsLosses] = None
    critic_losses: Optional[DynamicsLosses] = None
    actor_latent: Optional[torch.Tensor] = None
    actor_next_latent: Optional[torch.Tensor] = None
    moment_loss: Optional[torch.Tensor] = None
    kickstart_weight: float = 0.0
    kickstart_loss: Optional[torch.Tensor] = None
    base_policy_loss: float = 0.0
    base_value_loss: float = 0.0
    binding_q_losses: Optional[tuple[float, float]] = None


#: The phases as TensorBoard shows them ("Policy/Warm-up Phase").
_PHASE_NUMBERS = {BINDING_PHASE: 0, CRITIC_WARMUP_PHASE: 1, FULL_PHASE: 2}


class SACModelRegOptimizer(TorchSACOptimizer):
    """TorchSACOptimizer whose policy loss is L_SAC + lambda * (L_P + L_R).

    In learn mode P and R get one Adam step per update on a stable copy of the encoder before
    the actor's step (Algorithm 1); in the transfer modes the loaded parts stay frozen
    (Algorithm 2). With `regularize_critic` V's loss gets the same term on V's own latent,
    and in learn mode P and R are also fitted on the target V network's latents. Nothing else
    of SAC changes.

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
        self.hyperparameters = hyperparameters
        action_spec = policy.behavior_spec.action_spec
        if action_spec.discrete_size > 0:
            raise UnityTrainerException(
                f"sac_modelreg: behaviour {behavior_name!r} has discrete action branches "
                f"{action_spec.discrete_branches}; expected continuous actions only "
                "(use dqn_modelreg for discrete actions)"
            )
        self.actor = cast(ModelRegActor, policy.actor)
        if hyperparameters.regularize_critic or hyperparameters.latent_q_networks:
            self._use_latent_critics(hyperparameters)
        self.dynamics = DynamicsRegularizer(
            hyperparameters,
            self.actor,
            behavior_name=behavior_name,
            results_dir=results_dir,
            max_steps=trainer_settings.max_steps,
            continuous_action_size=action_spec.continuous_size,
        )
        if self.dynamics.source is not None and self.dynamics.mode.spec.reuses_heads:
            self._reuse_source_critic(self.dynamics.source)
        if self.dynamics.source is not None and self.dynamics.mode.spec.inherits:
            self._inherit_source_critics(self.dynamics.source)
        self.new_input_rate: Optional[NewInputRate] = None
        if self.dynamics.mode.spec.inherits and hyperparameters.new_input_learning_rate_scale < 1:
            inherited: list[torch.nn.Module] = [self.actor]
            if hyperparameters.inherit_critics:
                inherited += [self.q_network, self._critic]  # the target V follows V
            self.new_input_rate = NewInputRate(
                inherited, hyperparameters.input_maps, hyperparameters.new_input_learning_rate_scale
            )
        self.stable_encoder_interval = hyperparameters.stable_encoder_interval
        self.stable_encoder: Optional[LatentNetworkBody] = None
        if self.dynamics.learns_model:
            # Eval mode: a BatchNorm pixel encoder normalises with the running statistics that
            # each refresh copies from the actor, not with the batch it encodes.
            self.stable_encoder = (
                copy.deepcopy(self.actor.network_body).requires_grad_(False).eval()
            )
        #: Kickstarting's teacher: the actor as it was when full training began (a frozen
        #: copy, taken again at that update; checkpointed so that a resumed run keeps it).
        self.kickstart_teacher: Optional[ModelRegActor] = None
        if hyperparameters.kickstart_weight > 0:
            self.kickstart_teacher = copy.deepcopy(self.actor).requires_grad_(False).eval()
        self._state: Optional[_UpdateState] = None
        self.update_count = SavedCount()
        self.reward_signal_update_count = SavedCount()
        self.backend = UpdateBackend.for_trainer(
            hyperparameters, policy.network_settings.hidden_units
        )
        self.backend.route(
            module
            for module in (
                self.actor,
                self.q_network,
                self._critic,
                self.target_network,
                self.dynamics.model,
                self.stable_encoder,
                self.kickstart_teacher,
            )
            if module is not None
        )

    def _use_latent_critics(self, hyperparameters: SACModelRegSettings) -> None:
        """Gives V and target V (regularize_critic) and Q1, Q2 (latent_q_networks) a latent.

        Done before anything uses the networks; SAC's value optimizer is made again over them.
        """

        def build(name: str) -> ValueNetwork:
            return new_latent_critic(
                name,
                hyperparameters,
                list(self.reward_signals.keys()),
                self.policy.behavior_spec,
                self.policy.network_settings,
            )

        if hyperparameters.regularize_critic:
            self._critic = build("value")
            self.target_network = build("value")
            ModelUtils.soft_update(self._critic, self.target_network, 1.0)
        if hyperparameters.latent_q_networks:
            self.q_network.q1_network = build("q1")
            self.q_network.q2_network = build("q2")
        self.value_optimizer = torch.optim.Adam(
            list(self.q_network.parameters()) + list(self._critic.parameters()),
            lr=hyperparameters.learning_rate,
        )
        self._move_to_device(default_device())

    def latent_critic_encoders(self) -> dict[str, LatentNetworkBody]:
        """The critics' encoders that have a latent, by the name their latents go under.

        ``q1`` and ``q2`` with latent_q_networks, ``value`` (V) with regularize_critic.
        """
        encoders = {
            "q1": self.q_network.q1_network.network_body,
            "q2": self.q_network.q2_network.network_body,
            "value": self._critic.network_body,
        }
        return {
            name: body for name, body in encoders.items() if isinstance(body, LatentNetworkBody)
        }

    def _inherit_source_critics(self, source: SourceCheckpoint) -> None:
        """Mode inherit: the source's alpha (`reuse_entropy_coefficient`), Q1, Q2, V, target V.

        The actor is loaded with the dynamics model (DynamicsRegularizer). The source must
        have the same critic architecture (`regularize_critic`, `latent_q_networks`), which
        the keys of each state dict show. With `inherit_critics: false` the critics learn
        anew.
        """
        if self.hyperparameters.reuse_entropy_coefficient:
            self._load_entropy_coefficient(source)
        if not self.hyperparameters.inherit_critics:
            return  # learned anew (a source that did not keep them)
        maps = self.hyperparameters.input_maps
        for name, network in (
            (Q_NETWORK_MODULE, self.q_network),
            (VALUE_NETWORK_MODULE, self._critic),
            (TARGET_VALUE_NETWORK_MODULE, self.target_network),
        ):
            load_inherited(
                network, source, source.module_state(name), maps, what=f"module {name!r}"
            )

    def _load_entropy_coefficient(self, source: SourceCheckpoint) -> None:
        """The source's tuned entropy coefficient, or init_entcoef (said) where it has none."""
        if ENTROPY_COEFFICIENT_MODULE in source.modules:
            self._log_ent_coef.load_state_dict(source.module_state(ENTROPY_COEFFICIENT_MODULE))
        else:
            # A checkpoint from before 2026-12-18, or a kept source from before commit
            # c07fa02 (which kept only the model and the policy).
            logger.warning(
                f"transfer source {source.path!r} holds no entropy coefficient "
                f"({ENTROPY_COEFFICIENT_MODULE!r}): starting from init_entcoef "
                f"{self.hyperparameters.init_entcoef!r}"
            )

    def _reuse_source_critic(self, source: SourceCheckpoint) -> None:
        """Loads the source's tuned entropy coefficient and the critic heads that fit.

        V's where both runs give V a latent, Q1's and Q2's where both give them one; each as
        the reuse keys say (`reuse_entropy_coefficient`, `reuse_value_head`, `reuse_q_heads`).

        The policy head is loaded with the dynamics model (DynamicsRegularizer). Q1 and Q2
        read the raw observations through their own encoders, so nothing of them fits a run
        with other observations and they learn anew (see `critic_warmup_steps`), unless both
        runs set `latent_q_networks`: then their heads, which read phi(o) and the action, are
        loaded too (`reuse_q_heads`).
        """
        hyperparameters = self.hyperparameters
        if hyperparameters.reuse_entropy_coefficient:
            self._load_entropy_coefficient(source)
        # (module, network, keys of its head, the head in words, the source's latent layer
        # and the key that gives it one): shapes alone could match a head that had no latent
        # before it (e.g. an identity policy head), so the latent layer must be there too.
        heads: list[tuple[str, torch.nn.Module, tuple[str, ...], str, str, str]] = []
        if hyperparameters.latent_q_networks and hyperparameters.reuse_q_heads:
            q_prefixes = tuple(
                f"{q}.{part}" for q in ("q1_network", "q2_network") for part in VALUE_HEAD_PREFIXES
            )
            heads.append(
                (
                    Q_NETWORK_MODULE,
                    self.q_network,
                    q_prefixes,
                    "Q1 and Q2 heads on a latent",
                    "q1_network.network_body.latent_layer.weight",
                    "latent_q_networks",
                )
            )
        if hyperparameters.reuse_value_head and self._critic_body is not None:
            for name, network in (
                (VALUE_NETWORK_MODULE, self._critic),
                (TARGET_VALUE_NETWORK_MODULE, self.target_network),
            ):
                heads.append(
                    (
                        name,
                        network,
                        VALUE_HEAD_PREFIXES,
                        "a value head",
                        "network_body.latent_layer.weight",
                        "regularize_critic",
                    )
                )
        for name, _, _, _, latent_key, flag in heads:
            if latent_key not in source.module_state(name):
                raise SourceCheckpointError(
                    f"transfer source {source.path!r}: expected a network with a latent in "
                    f"{name!r} (a source trained with {flag}: true), got none "
                    f"({latent_key!r} missing)"
                )
        for name, network, prefixes, what, _, flag in heads:
            head = matching_head_state(
                source.path,
                source.module_state(name),
                network.state_dict(),
                prefixes,
                f"{what} in {name!r} (a source trained with {flag}: true)",
            )
            network.load_state_dict(head, strict=False)

    @property
    def latent_dynamics(self) -> torch.nn.Module:
        """The LatentDynamicsModel (P, R and the action encoder)."""
        return self.dynamics.model

    @property
    def model_optimizer(self) -> Optional[torch.optim.Optimizer]:
        """Adam of the model parts that are learned; None when all are frozen."""
        return self.dynamics.optimizer

    @property
    def _critic_body(self) -> Optional[LatentNetworkBody]:
        body = self._critic.network_body
        return body if isinstance(body, LatentNetworkBody) else None

    def time_aligned_encoders(self) -> list[tuple[LatentNetworkBody, str]]:
        """The encoders that mode time_aligned pre-trains, each with the latents it is fitted to.

        The actor's, to the source actor's latents. With `latent_q_networks` every critic
        encoder with a latent (Q1, Q2, V), each to the source critic's own latents (the
        alignment file must hold them). Else V's with a latent, to the actor's latents (the
        encoders the regulariser shapes in the other modes), except where V's head is the
        source's: that head reads the source's V latents, not the actor's ones, and V's
        encoder is bound by the regulariser instead.
        """
        encoders = [(self.actor.network_body, ACTOR_LATENTS)]
        if self.hyperparameters.latent_q_networks:
            return encoders + [(body, name) for name, body in self.latent_critic_encoders().items()]
        critic = self._critic_body
        if critic is not None and not self.dynamics.mode.spec.reuses_heads:
            encoders.append((critic, ACTOR_LATENTS))
        return encoders

    def alignment_head_divergence(
        self, latent: torch.Tensor, source_latent: torch.Tensor
    ) -> torch.Tensor:
        """KL(policy on `source_latent` || policy on `latent`) of the pre-tanh Gaussians.

        The time-aligned fit's policy distillation (`alignment_head_weight`): the actor's
        head, the source's in the reuse modes, is the teacher on the source latents.
        """
        head, action_model = self.actor.network_body.policy_head, self.actor.action_model
        with torch.no_grad():
            taught = action_model._continuous_distribution(head(source_latent))
        student = action_model._continuous_distribution(head(latent))
        return gaussian_kl(taught.mean, taught.std, student.mean, student.std)

    def after_encoder_pretraining(self) -> None:
        """The target V network starts from the pre-trained V."""
        ModelUtils.soft_update(self._critic, self.target_network, 1.0)

    def _fit_dynamics_model(self, transitions: TransitionBatch) -> Optional[DynamicsLosses]:
        """Algorithm 1, line 5: one step of P and R on the stable encoders' latents."""
        if self.stable_encoder is None:
            return None
        stable_bodies: list[LatentNetworkBody] = [self.stable_encoder]
        target_body = self.target_network.network_body
        if isinstance(target_body, LatentNetworkBody):
            # V's stable encoder is SAC's own target V network (soft-updated copy of V).
            target_body.copy_normalization(self.actor.network_body)
            stable_bodies.append(target_body)
        latents, next_latents = [], []
        with torch.no_grad():
            for body in stable_bodies:
                latent, next_latent = body.encode_pair(
                    transitions.observations, transitions.next_observations
                )
                latents.append(latent)
                next_latents.append(next_latent)
        copies = len(stable_bodies)
        return self.dynamics.fit(
            torch.cat(latents),
            transitions.actions.repeat(copies, 1),
            torch.cat(next_latents),
            transitions.rewards.repeat(copies),
        )

    def _encoder_losses(
        self, body: LatentNetworkBody, state: _UpdateState
    ) -> tuple[DynamicsLosses, torch.Tensor, torch.Tensor]:
        """L_P, L_R of one encoder; phi(o) comes from the forward pass SAC has just run."""
        transitions = cast(TransitionBatch, state.transitions)
        batch_size = transitions.observations[0].shape[0]
        latent = next(
            (
                kept
                for kept in state.forward_latents.get(id(body), [])
                if kept.requires_grad and kept.shape[0] == batch_size
            ),
            None,
        )
        if latent is None:
            latent = body.encode(transitions.observations)
        detach_next = self.hyperparameters.detach_next_latent
        with torch.set_grad_enabled(not detach_next):
            next_latent = body.encode(transitions.next_observations)
        losses = self.dynamics.encoder_losses(
            latent,
            transitions.actions,
            next_latent,
            transitions.rewards,
            detach_next_latent=detach_next,
        )
        return losses, latent, next_latent

    def _regularized(
        self,
        base_loss: torch.Tensor,
        losses: DynamicsLosses,
        latent: torch.Tensor,
        state: _UpdateState,
        *,
        base_applies: bool,
    ) -> tuple[torch.Tensor, Optional[torch.Tensor]]:
        """An encoder's loss: the base loss (unless left out in this phase) + its regularisers."""
        moment_loss = self.dynamics.moment_loss(latent)
        loss = regularized_loss(
            base_loss if base_applies else base_loss * 0.0,
            losses,
            state.weight,
            moment_loss=moment_loss,
            moment_weight=self.dynamics.moment_weight,
        )
        return loss, moment_loss

    def sac_q_loss(
        self,
        q1_out: dict[str, torch.Tensor],
        q2_out: dict[str, torch.Tensor],
        target_values: dict[str, torch.Tensor],
        dones: torch.Tensor,
        rewards: dict[str, torch.Tensor],
        loss_masks: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """SAC's Q losses; zero while the regulariser alone binds the encoders."""
        q1_loss, q2_loss = super().sac_q_loss(
            q1_out, q2_out, target_values, dones, rewards, loss_masks
        )
        state = self._state
        if state is not None and state.phase == BINDING_PHASE:
            state.binding_q_losses = (q1_loss.item(), q2_loss.item())
            return q1_loss * 0.0, q2_loss * 0.0
        return q1_loss, q2_loss

    def sac_value_loss(
        self,
        log_probs: ActionLogProbs,
        values: dict[str, torch.Tensor],
        q1p_out: dict[str, torch.Tensor],
        q2p_out: dict[str, torch.Tensor],
        loss_masks: torch.Tensor,
    ) -> torch.Tensor:
        """SAC's value loss, plus lambda * (L_P + L_R) on V's encoder with regularize_critic."""
        value_loss = super().sac_value_loss(log_probs, values, q1p_out, q2p_out, loss_masks)
        state, body = self._state, self._critic_body
        if state is None or state.transitions is None or body is None:
            return value_loss
        state.base_value_loss = value_loss.item()
        state.critic_losses, latent, _ = self._encoder_losses(body, state)
        loss, _ = self._regularized(
            value_loss,
            state.critic_losses,
            latent,
            state,
            base_applies=state.phase != BINDING_PHASE,
        )
        return loss

    def sac_policy_loss(
        self,
        log_probs: ActionLogProbs,
        q1p_outs: dict[str, torch.Tensor],
        loss_masks: torch.Tensor,
    ) -> torch.Tensor:
        """SAC's policy loss plus lambda * (L_P + L_R) on the actor's encoder."""
        policy_loss = super().sac_policy_loss(log_probs, q1p_outs, loss_masks)
        state = self._state
        if state is None:
            return policy_loss
        state.base_policy_loss = policy_loss.item()
        if state.transitions is None:
            return policy_loss
        state.actor_losses, state.actor_latent, state.actor_next_latent = self._encoder_losses(
            self.actor.network_body, state
        )
        # Before the full phase the loaded policy acts as loaded: only its encoder is trained,
        # by the regulariser.
        loss, state.moment_loss = self._regularized(
            policy_loss,
            state.actor_losses,
            state.actor_latent,
            state,
            base_applies=state.phase == FULL_PHASE,
        )
        if state.kickstart_weight > 0:
            state.kickstart_loss = self._kickstart_loss(state)
            loss = loss + state.kickstart_weight * state.kickstart_loss
        if state.phase == CRITIC_WARMUP_PHASE and self.hyperparameters.critic_warmup_holds_actor:
            # No path to any actor weight: their gradients stay None, so Adam leaves them and
            # its own moments alone (a zero loss would still count Adam's steps). The losses
            # are logged as measured.
            return torch.zeros((), requires_grad=True)
        return loss

    def _kickstart_loss(self, state: _UpdateState) -> torch.Tensor:
        """KL(teacher || policy) on the batch's observations (pre-tanh Gaussians).

        The teacher normalises as the actor does in the update (with BatchNorm, `pixel_encoder:
        paper`: the batch's statistics, its own running ones left as taken).
        """
        teacher = cast(ModelRegActor, self.kickstart_teacher)
        observations = cast(TransitionBatch, state.transitions).observations
        same_mode = batch_statistics_mode if self.actor.training else eval_mode
        with torch.no_grad(), same_mode(teacher):
            teacher_encoding, _ = teacher.network_body(observations)
            taught = teacher.action_model._continuous_distribution(teacher_encoding)
        encoding = self.actor.network_body.policy_head(state.actor_latent)
        student = self.actor.action_model._continuous_distribution(encoding)
        return gaussian_kl(taught.mean, taught.std, student.mean, student.std)

    def sac_entropy_loss(self, log_probs: ActionLogProbs, loss_masks: torch.Tensor) -> torch.Tensor:
        """SAC's loss of the entropy coefficient; zero when it is kept fixed.

        With `learn_entropy_coefficient: false` the loss is 0 times the coefficient's log, so
        ML-Agents' entropy optimizer (Adam, no weight decay) gets zero gradients and leaves
        the coefficient at `init_entcoef`. It is kept, too, before the full phase of a run
        that warms up (a loaded coefficient goes with the loaded policy).
        """
        state = self._state
        warming_up = state is not None and state.phase != FULL_PHASE
        if self.hyperparameters.learn_entropy_coefficient and not warming_up:
            return super().sac_entropy_loss(log_probs, loss_masks)
        coefficients = self._log_ent_coef
        return 0.0 * (coefficients.continuous.sum() + coefficients.discrete.sum())

    @timed
    def update(self, batch: AgentBuffer, num_sequences: int) -> dict[str, float]:
        """One SAC update with the regulariser, in Algorithm 1's order.

        1. Fit P and R on the stable encoder's latents (learn mode only; line 5).
        2. SAC's update, whose policy (and, with regularize_critic, value) loss carries
           lambda * (L_P + L_R) of the encoder being trained (line 6).
        3. Refresh the stable encoder every `stable_encoder_interval` updates (line 7).
        """
        transitions = None
        if self.dynamics.mode.uses_regularizer:
            transitions = TransitionBatch.from_buffer(
                batch, len(self.policy.behavior_spec.observation_specs), discrete=False
            )
        if self.model_optimizer is not None:
            self.backend.prepare([self.model_optimizer])
        fit_losses = self._fit_dynamics_model(transitions) if transitions is not None else None
        step = self.policy.get_current_step()
        updates = self.update_count.value
        state = _UpdateState(
            transitions=transitions,
            weight=self.dynamics.weight_at(step),
            phase=self.hyperparameters.phase_of_update(updates),
        )
        if self.kickstart_teacher is not None and state.phase == FULL_PHASE:
            if self.hyperparameters.starts_full_training(updates):
                self.kickstart_teacher.load_state_dict(self.actor.state_dict())
            state.kickstart_weight = self.hyperparameters.kickstart_weight_after(updates)
        rate = self.new_input_rate
        with self._handing_to_losses(state), rate.scaled() if rate else contextlib.nullcontext():
            if self.backend.fast:
                stats = fast_sac_update(self, batch, self.backend)
            else:
                self.backend.prepare(
                    [self.policy_optimizer, self.value_optimizer, self.entropy_optimizer]
                )
                stats = super().update(batch, num_sequences)
        self.update_count.value += 1
        if self.stable_encoder is not None and (
            self.update_count.value % self.stable_encoder_interval == 0
        ):
            self.stable_encoder.load_state_dict(self.actor.network_body.state_dict())
        return self._with_regularizer_stats(stats, state, fit_losses)

    def update_reward_signals(self, batch: AgentBuffer) -> dict[str, float]:
        """ML-Agents' reward-signal update, counted so that a resumed run goes on with it."""
        stats = super().update_reward_signals(batch)
        self.reward_signal_update_count.value += 1
        return stats

    @contextlib.contextmanager
    def _handing_to_losses(self, state: _UpdateState) -> Iterator[None]:
        """Gives `state` to sac_policy_loss and sac_value_loss for one SAC update.

        SAC's update calls those hooks itself, so the state cannot travel as an argument; it
        is readable only inside this block, together with the latents of the forward passes
        that the update runs through the regularised encoders.
        """
        bodies = [self.actor.network_body]
        if self._critic_body is not None:
            bodies.append(self._critic_body)
        with contextlib.ExitStack() as stack:
            for body in bodies:
                state.forward_latents[id(body)] = stack.enter_context(body.keeping_latents())
            self._state = state
            try:
                yield
            finally:
                self._state = None

    def _with_regularizer_stats(
        self,
        stats: dict[str, float],
        state: _UpdateState,
        fit_losses: Optional[DynamicsLosses],
    ) -> dict[str, float]:
        """SAC's stats with its losses before the regulariser, and the regulariser's own."""
        stats["Losses/Policy Loss"] = state.base_policy_loss
        if state.binding_q_losses is not None:
            stats["Losses/Q1 Loss"], stats["Losses/Q2 Loss"] = state.binding_q_losses
        if state.critic_losses is not None:
            stats["Losses/Value Loss"] = state.base_value_loss
            stats["Losses/Critic Transition Loss"] = state.critic_losses.transition.item()
            stats["Losses/Critic Reward Model Loss"] = state.critic_losses.reward.item()
        explained_change = None
        if state.transitions is not None and state.actor_next_latent is not None:
            explained_change = self.dynamics.explained_change(
                cast(torch.Tensor, state.actor_latent),
                state.transitions.actions,
                state.actor_next_latent,
                1.0 - state.transitions.dones,
            )
        stats.update(
            self.dynamics.stats(
                state.actor_losses,
                fit_losses,
                weight=state.weight,
                latent=state.actor_latent,
                explained_change=explained_change,
                moment_loss=state.moment_loss,
            )
        )
        if state.kickstart_loss is not None:
            stats["Losses/Kickstart KL"] = state.kickstart_loss.item()
            stats["Policy/Kickstart Weight"] = state.kickstart_weight
        hyperparameters = self.hyperparameters
        if hyperparameters.binding_warmup_steps + hyperparameters.critic_warmup_steps > 0:
            stats["Policy/Warm-up Phase"] = float(_PHASE_NUMBERS[state.phase])
        return stats

    def get_modules(self) -> dict[str, object]:
        """SAC's checkpointed modules plus the dynamics model (and what fits it).

        Also the tuned entropy coefficient, which ML-Agents leaves out (only its optimizer's
        state is saved), so that a resumed run goes on with the coefficient it had instead
        of init_entcoef.
        """
        modules = super().get_modules()
        modules[ENTROPY_COEFFICIENT_MODULE] = self._log_ent_coef
        modules[UPDATE_COUNT_MODULE] = self.update_count
        modules[REWARD_SIGNAL_UPDATE_COUNT_MODULE] = self.reward_signal_update_count
        modules.update(self.dynamics.modules())
        if self.stable_encoder is not None:
            modules["Optimizer:stable_encoder"] = self.stable_encoder
        if self.kickstart_teacher is not None:
            modules[KICKSTART_TEACHER_MODULE] = self.kickstart_teacher
        return modules

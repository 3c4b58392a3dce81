"""The networks of the model-regularised trainers: encoder -> L2-normalised latent -> head.

`LatentNetworkBody` replaces ML-Agents' NetworkBody inside SimpleActor, so SimpleActor's own
action sampling, log-probabilities and ONNX forward stay untouched: they see the policy head's
output where they used to see the encoder's.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any, Optional, Union

import attr
import torch
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.settings import EncoderType, NetworkSettings
from mlagents.trainers.torch_entities.action_model import ActionModel
from mlagents.trainers.torch_entities.agent_action import AgentAction
from mlagents.trainers.torch_entities.decoders import ValueHeads
from mlagents.trainers.torch_entities.distributions import (
    GaussianDistribution,
    TanhGaussianDistInstance,
)
from mlagents.trainers.torch_entities.layers import LinearEncoder, linear_layer
from mlagents.trainers.torch_entities.networks import NetworkBody, SimpleActor, ValueNetwork
from mlagents_envs.base_env import ActionSpec, ObservationSpec
from torch import nn

from mlagents_modelreg.method.regularizer import normalize_latent

#: The paper's encoder needs this many pixels per side (three 5x5 convolutions of stride 2).
PAPER_ENCODER_MIN_SIZE = 29


class PaperPixelEncoder(nn.Module):
    """The authors' pixel encoder: three times conv(5x5, stride 2) -> BatchNorm2d -> ReLU.

    16, 32 and 32 channels, as in the authors' released CartPole code (itself the PyTorch DQN
    tutorial's network). Without `output_size` the flattened convolution features are the
    output (LatentNetworkBody then maps them straight to the latent with one Linear, as the
    authors do); with it a Linear + ReLU to `output_size` follows (for images mixed with
    vector observations, whose encodings ML-Agents' MLP combines).

    BatchNorm2d makes the encoder depend on the module's mode: in train mode it normalises
    with the batch's statistics and updates its running statistics (buffers, so they are
    checkpointed), in eval mode it uses the running statistics.

    Args:
        height: Image height.
        width: Image width.
        channels: Image channels (ML-Agents passes images channels-first).
        output_size: Size of the output features, or None for the convolution features.
    """

    def __init__(
        self, height: int, width: int, channels: int, output_size: Optional[int] = None
    ) -> None:
        super().__init__()
        if min(height, width) < PAPER_ENCODER_MIN_SIZE:
            raise UnityTrainerException(
                f"pixel_encoder 'paper': visual observation of {height}x{width} is too small; "
                f"expected at least {PAPER_ENCODER_MIN_SIZE}x{PAPER_ENCODER_MIN_SIZE}"
            )
        layers: list[nn.Module] = []
        in_channels = channels
        for out_channels in (16, 32, 32):
            layers += [
                nn.Conv2d(in_channels, out_channels, kernel_size=5, stride=2),
                nn.BatchNorm2d(out_channels),
                nn.ReLU(),
            ]
            in_channels = out_channels
        # channels-last convolutions: the same results (up to float rounding) about a quarter
        # faster on the CPU (measured: one update's passes, batch 128 of 3x40x90).
        self.convolutions = nn.Sequential(*layers, nn.Flatten()).to(
            memory_format=torch.channels_last  # type: ignore[call-overload]  # torch's stubs lack it
        )
        self.flat_size = 32 * _conv_out(height) * _conv_out(width)
        self.dense: nn.Module = nn.Identity()
        self.output_size = self.flat_size
        if output_size is not None:
            self.dense = nn.Sequential(nn.Linear(self.flat_size, output_size), nn.ReLU())
            self.output_size = output_size

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """Features (batch, output_size) of images (batch, channels, height, width)."""
        return self.dense(self.convolutions(images.contiguous(memory_format=torch.channels_last)))


def paper_head(input_size: int, num_layers: int, hidden_size: int) -> nn.Sequential:
    """The authors' build_mlp hidden layers: Linear (torch's default init) then ReLU, repeated."""
    layers: list[nn.Module] = []
    for index in range(num_layers):
        layers += [nn.Linear(input_size if index == 0 else hidden_size, hidden_size), nn.ReLU()]
    return nn.Sequential(*layers)


def _conv_out(size: int) -> int:
    """Side length after three 5x5 convolutions of stride 2 without padding."""
    for _ in range(3):
        size = (size - 5) // 2 + 1
    return size


def has_batch_norm(module: nn.Module) -> bool:
    """Whether a module holds BatchNorm layers (its output then depends on train/eval mode)."""
    return any(isinstance(m, _BATCH_NORMS) for m in module.modules())


_BATCH_NORMS = (nn.BatchNorm1d, nn.BatchNorm2d, nn.BatchNorm3d)


@contextlib.contextmanager
def eval_mode(module: nn.Module) -> Iterator[nn.Module]:
    """Puts a module in eval mode for the block and restores its previous mode after it."""
    was_training = module.training
    module.train(False)
    try:
        yield module
    finally:
        module.train(was_training)


@contextlib.contextmanager
def batch_statistics_mode(module: nn.Module) -> Iterator[nn.Module]:
    """Train mode for the block, BatchNorm's running statistics left as they are.

    BatchNorm normalises with the statistics of the batch it is given, as in a network being
    trained, and a frozen copy (kickstarting's teacher) stays as it was taken. Restores the
    module's mode after the block.
    """
    norms = [m for m in module.modules() if isinstance(m, _BATCH_NORMS)]
    saved = [(m.momentum, _batches_tracked(m).clone()) for m in norms]
    was_training = module.training
    for norm in norms:
        norm.momentum = 0.0  # the running statistics move by momentum * (batch - running)
    module.train(True)
    try:
        yield module
    finally:
        module.train(was_training)
        for norm, (momentum, tracked) in zip(norms, saved, strict=True):
            norm.momentum = momentum
            _batches_tracked(norm).copy_(tracked)


def _batches_tracked(norm: nn.modules.batchnorm._BatchNorm) -> torch.Tensor:
    tracked = norm.num_batches_tracked
    if tracked is None:  # track_running_stats=False, which no encoder here builds
        raise ValueError(f"{norm}: expected running statistics, got none")
    return tracked


def _use_paper_pixel_encoder(
    body: NetworkBody, observation_specs: list[ObservationSpec], output_size: Optional[int]
) -> int:
    """Puts PaperPixelEncoders in place of the visual processors; returns the encoding size."""
    processors = body.observation_encoder.processors
    sizes = list(body.observation_encoder.embedding_sizes)
    for index, spec in enumerate(observation_specs):
        if len(spec.shape) == 3:
            channels, height, width = spec.shape
            encoder = PaperPixelEncoder(height, width, channels, output_size)
            processors[index] = encoder
            sizes[index] = encoder.output_size
    return sum(sizes)


class LatentNetworkBody(NetworkBody):
    """ML-Agents' observation encoder and MLP, then a latent layer and a policy head.

    With `pixel_encoder: paper` and visual observations only, the network is the authors':
    each image goes through PaperPixelEncoder's convolutions, and one Linear maps the
    (concatenated) convolution features straight to the latent; ML-Agents' MLP
    (`num_layers`) is left out. When vector observations are mixed in, each image's
    convolution features go through a Linear + ReLU to `hidden_units`, and ML-Agents' MLP of
    `num_layers` combines them with the vector encodings before the latent layer, as for
    `pixel_encoder: mlagents`.

    Args:
        observation_specs: The behaviour's observations.
        network_settings: ML-Agents' network settings (hidden_units, num_layers, normalize,
            vis_encode_type) for the encoder and the head.
        latent_size: Size d of the L2-normalised latent.
        policy_head_layers: Hidden layers of the head; 0 makes the head the identity.
        pixel_encoder: "mlagents" (network_settings.vis_encode_type) or "paper"
            (PaperPixelEncoder) for visual observations.
        policy_head: "mlagents" (LinearEncoder) or "paper" (paper_head).
        head_action_size: Continuous actions the head reads beside the latent (a Q
            network's: phi(o) is the encoder's, the action joins after it); 0 for a policy
            or V.
    """

    def __init__(
        self,
        observation_specs: list[ObservationSpec],
        network_settings: NetworkSettings,
        latent_size: int,
        policy_head_layers: int,
        pixel_encoder: str = "mlagents",
        policy_head: str = "mlagents",
        head_action_size: int = 0,
    ) -> None:
        if pixel_encoder == "paper":
            # Build ML-Agents' cheapest visual encoder (any resolution), replaced below.
            network_settings = attr.evolve(
                network_settings, vis_encode_type=EncoderType.FULLY_CONNECTED
            )
        super().__init__(observation_specs, network_settings)
        #: conv features -> one Linear -> latent, without ML-Agents' MLP (the authors' net).
        self.direct_pixel_latent = pixel_encoder == "paper" and all(
            len(spec.shape) == 3 for spec in observation_specs
        )
        self.latent_layer: nn.Module
        if self.direct_pixel_latent:
            features = _use_paper_pixel_encoder(self, observation_specs, None)
            self._body_endoder = nn.Identity()
            # torch's default Linear initialisation, as the authors' encoder.
            self.latent_layer = nn.Linear(features, latent_size)
        else:
            if pixel_encoder == "paper":
                _use_paper_pixel_encoder(self, observation_specs, network_settings.hidden_units)
            self.latent_layer = linear_layer(self.h_size, latent_size)
        self.latent_size = latent_size
        self.head_action_size = head_action_size
        self._kept_latents: Optional[list[torch.Tensor]] = None
        self.policy_head: nn.Module
        head_input = latent_size + head_action_size
        if policy_head_layers > 0 and policy_head == "paper":
            self.policy_head = paper_head(head_input, policy_head_layers, self.h_size)
            self.output_size = self.h_size
        elif policy_head_layers > 0:
            self.policy_head = LinearEncoder(head_input, policy_head_layers, self.h_size)
            self.output_size = self.h_size
        else:
            self.policy_head = nn.Identity()
            self.output_size = head_input
        #: Whether the encoder holds BatchNorm layers (its output depends on train/eval mode).
        self.uses_batch_norm = has_batch_norm(self)

    def encode(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        """Encodes observations into unit-norm latents phi(o).

        Args:
            inputs: One tensor per observation, batch first.

        Returns:
            Latents of shape (batch, latent_size).
        """
        encoding, _ = super().forward(inputs)
        return normalize_latent(self.latent_layer(encoding))

    def encode_pair(
        self, inputs: list[torch.Tensor], next_inputs: list[torch.Tensor]
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Encodes observations and next observations, in one batched pass where that is exact.

        A network with BatchNorm in train mode encodes o and o' in two passes, so that the
        batch statistics of one do not normalise the other.

        Returns:
            phi(o) and phi(o'); the caller decides which of the two carries gradients.
        """
        if self.training and self.uses_batch_norm:
            return self.encode(inputs), self.encode(next_inputs)
        batch_size = inputs[0].shape[0]
        both = [
            torch.cat([obs, next_obs]) for obs, next_obs in zip(inputs, next_inputs, strict=True)
        ]
        latent = self.encode(both)
        return latent[:batch_size], latent[batch_size:]

    def forward(
        self,
        inputs: list[torch.Tensor],
        actions: Optional[torch.Tensor] = None,
        memories: Optional[torch.Tensor] = None,
        sequence_length: int = 1,
    ) -> tuple[torch.Tensor, Optional[torch.Tensor]]:
        """The head's features, as NetworkBody.forward returns its encoding.

        The head reads phi(o), and the actions after it when `head_action_size` is set.
        Inside `keeping_latents`, the latent is also appended to that block's list.
        """
        latent = self.encode(inputs)
        if self._kept_latents is not None:
            self._kept_latents.append(latent)
        if self.head_action_size == 0:
            return self.policy_head(latent), memories
        if actions is None or actions.shape[-1] != self.head_action_size:
            raise ValueError(
                f"expected actions of size {self.head_action_size} beside the latent, got "
                f"{None if actions is None else tuple(actions.shape)}"
            )
        return self.policy_head(torch.cat([latent, actions], dim=-1)), memories

    @contextlib.contextmanager
    def keeping_latents(self) -> Iterator[list[torch.Tensor]]:
        """Collects the latent of every forward pass inside the block (with its graph).

        SAC's update runs the actor once on the mini-batch; the regulariser reuses that
        encoding of o instead of encoding o again. Outside the block nothing is kept.
        """
        kept: list[torch.Tensor] = []
        outer, self._kept_latents = self._kept_latents, kept
        try:
            yield kept
        finally:
            self._kept_latents = outer

    def encoder_parameters(self) -> list[nn.Parameter]:
        """Parameters of phi: everything up to and including the latent layer."""
        head = set(map(id, self.policy_head.parameters()))
        return [p for p in self.parameters() if id(p) not in head]


def _throwaway_body_settings(network_settings: NetworkSettings) -> NetworkSettings:
    """Settings for the NetworkBody that SimpleActor builds and the subclasses replace."""
    return attr.evolve(network_settings, vis_encode_type=EncoderType.FULLY_CONNECTED)


def latent_value_network(
    stream_names: list[str],
    observation_specs: list[ObservationSpec],
    network_settings: NetworkSettings,
    *,
    latent_size: int,
    policy_head_layers: int,
    pixel_encoder: str = "mlagents",
    policy_head: str = "mlagents",
    action_size: int = 0,
) -> ValueNetwork:
    """ML-Agents' ValueNetwork whose body is a LatentNetworkBody (encoder -> latent -> head).

    SAC's value network V with a latent of its own, so that its encoder can be regularised as
    the actor's is (the authors' ML-Agents fork, `encode_critic`); with `action_size`, SAC's
    Q network of the same form (`latent_q_networks`, beyond the paper): the action joins
    after the latent, so that the head, not the encoder, is what depends on the action.

    Args:
        stream_names: Reward signal names (one value head each).
        observation_specs: The behaviour's observations.
        network_settings: ML-Agents' network settings; memory is not supported.
        latent_size: Size d of the latent.
        policy_head_layers: Hidden layers between latent and value heads.
        pixel_encoder: "mlagents" or "paper", see LatentNetworkBody.
        policy_head: "mlagents" or "paper", see LatentNetworkBody.
        action_size: Continuous actions a Q network reads (after the latent); 0 for V.

    Returns:
        The value network.
    """
    network = ValueNetwork(
        stream_names,
        observation_specs,
        _throwaway_body_settings(network_settings),
        encoded_act_size=action_size,
    )
    network.network_body = LatentNetworkBody(
        observation_specs,
        network_settings,
        latent_size,
        policy_head_layers,
        pixel_encoder,
        policy_head,
        head_action_size=action_size,
    )
    network.value_heads = ValueHeads(stream_names, network.network_body.output_size, 1)
    return network


class SquashedGaussianDistInstance(TanhGaussianDistInstance):
    """TanhGaussianDistInstance whose deterministic action is squashed as its samples are.

    ML-Agents 1.1.0's TanhGaussianDistInstance inherits GaussianDistInstance's
    deterministic_sample, the unsquashed mean: SAC's exported `deterministic_continuous_actions`
    (what Unity runs with "deterministic inference") and `mlagents-learn --inference` act with
    values outside [-1, 1] that training never produced. On HalfCheetahMoreSensor (transfer,
    seed 0, 200k steps) that cost 7284 against 7845 for the stochastic training episodes,
    through a control cost paid on the raw values. Training samples (with ML-Agents' default
    `network_settings.deterministic: false`), so it is unchanged: the same actions and
    log-probabilities bit for bit.
    """

    def deterministic_sample(self) -> torch.Tensor:
        """tanh(mean): the squashed distribution's most probable action, as SB3 and CleanRL."""
        return torch.tanh(self.mean)


class SquashedGaussianDistribution(GaussianDistribution):
    """GaussianDistribution giving SquashedGaussianDistInstance where it gave the tanh one."""

    def forward(self, inputs: torch.Tensor) -> Any:
        """As GaussianDistribution.forward, with the deterministic action squashed."""
        dist = super().forward(inputs)
        if isinstance(dist, TanhGaussianDistInstance):
            return SquashedGaussianDistInstance(dist.mean, dist.std)
        return dist


def squash_deterministic_actions(action_model: ActionModel) -> None:
    """Makes a tanh-squashed action model's deterministic action tanh(mean) (see above).

    The distribution module's class is swapped in place, so no parameter is made again: the
    weights, their initialisation (and the random draws it took) and checkpoints stay as
    they are.
    """
    distribution = action_model._continuous_distribution
    if isinstance(distribution, GaussianDistribution) and distribution.tanh_squash:
        distribution.__class__ = SquashedGaussianDistribution


class ModelRegActor(SimpleActor):
    """SimpleActor whose body is a LatentNetworkBody.

    Args:
        observation_specs: The behaviour's observations.
        network_settings: ML-Agents' network settings; memory is not supported.
        action_spec: The behaviour's actions.
        conditional_sigma: As SimpleActor (SAC uses True).
        tanh_squash: As SimpleActor (SAC uses True).
        latent_size: Size d of the latent.
        policy_head_layers: Hidden layers between latent and action distribution.
        pixel_encoder: "mlagents" or "paper", see LatentNetworkBody.
        policy_head: "mlagents" or "paper", see LatentNetworkBody.
    """

    def __init__(
        self,
        observation_specs: list[ObservationSpec],
        network_settings: NetworkSettings,
        action_spec: ActionSpec,
        conditional_sigma: bool = False,
        tanh_squash: bool = False,
        *,
        latent_size: int,
        policy_head_layers: int,
        pixel_encoder: str = "mlagents",
        policy_head: str = "mlagents",
    ) -> None:
        super().__init__(
            observation_specs,
            _throwaway_body_settings(network_settings),
            action_spec,
            conditional_sigma=conditional_sigma,
            tanh_squash=tanh_squash,
        )
        self.network_body = LatentNetworkBody(
            observation_specs,
            network_settings,
            latent_size,
            policy_head_layers,
            pixel_encoder,
            policy_head,
        )
        self.encoding_size = self.network_body.output_size
        if self.encoding_size != network_settings.hidden_units:
            self.action_model = ActionModel(
                self.encoding_size,
                action_spec,
                conditional_sigma=conditional_sigma,
                tanh_squash=tanh_squash,
                deterministic=network_settings.deterministic,
            )
        squash_deterministic_actions(self.action_model)

    def encode(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        """phi(o): unit-norm latents of a batch of observations."""
        return self.network_body.encode(inputs)

    def head_parameters(self) -> list[nn.Parameter]:
        """Parameters of the policy head and the action distribution (pi in the paper)."""
        return list(self.network_body.policy_head.parameters()) + list(
            self.action_model.parameters()
        )


class ModelRegQNetwork(SimpleActor):
    """Q-network of dqn_modelreg: encoder -> unit-norm latent -> head -> one Q per action.

    It plays the actor's part in ML-Agents (TorchPolicy samples actions from it, the ONNX
    exporter traces its forward): actions are epsilon-greedy during training and greedy in
    the exported model. One discrete branch only.

    Args:
        observation_specs: The behaviour's observations.
        network_settings: ML-Agents' network settings; memory is not supported.
        action_spec: One discrete branch.
        latent_size: Size d of the latent.
        policy_head_layers: Hidden layers between latent and Q-values.
        pixel_encoder: "mlagents" or "paper", see LatentNetworkBody.
        policy_head: "mlagents" (ML-Agents' layers and Q layer) or "paper" (paper_head and
            a Q layer with torch's default initialisation, the authors' build_mlp).
        act_with_batch_statistics: With BatchNorm, choose actions in the network's own mode
            (train mode while training, the authors' code) instead of eval mode.
    """

    def __init__(
        self,
        observation_specs: list[ObservationSpec],
        network_settings: NetworkSettings,
        action_spec: ActionSpec,
        *,
        latent_size: int,
        policy_head_layers: int,
        pixel_encoder: str = "mlagents",
        policy_head: str = "mlagents",
        act_with_batch_statistics: bool = False,
    ) -> None:
        super().__init__(observation_specs, _throwaway_body_settings(network_settings), action_spec)
        self.network_body = LatentNetworkBody(
            observation_specs,
            network_settings,
            latent_size,
            policy_head_layers,
            pixel_encoder,
            policy_head,
        )
        self.encoding_size = self.network_body.output_size
        del self.action_model
        self.num_actions = action_spec.discrete_branches[0]
        self.q_head = (
            nn.Linear(self.encoding_size, self.num_actions)
            if policy_head == "paper"
            else linear_layer(self.encoding_size, self.num_actions)
        )
        self.exploration_epsilon = 0.0
        #: With BatchNorm: act with the statistics of the frames acted on (train mode, the
        #: authors' code) instead of the running statistics (eval mode, as the export).
        self.act_with_batch_statistics = act_with_batch_statistics

    def latent_and_q(self, inputs: list[torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """The latents phi(o) and the Q-values of a batch.

        Returns:
            Latents (batch, latent_size) and Q-values (batch, num_actions).
        """
        latent = self.network_body.encode(inputs)
        return latent, self.q_values_of_latent(latent)

    def q_values_of_latent(self, latent: torch.Tensor) -> torch.Tensor:
        """The head's Q-values (batch, num_actions) of latents (batch, latent_size)."""
        return self.q_head(self.network_body.policy_head(latent))

    def q_values(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        """Q-values (batch, num_actions)."""
        return self.latent_and_q(inputs)[1]

    @staticmethod
    def greedy(q_values: torch.Tensor, masks: Optional[torch.Tensor]) -> torch.Tensor:
        """argmax over the allowed actions (masks: 1 allowed, 0 masked)."""
        if masks is not None:
            q_values = q_values - (1.0 - masks) * 1e9
        return torch.argmax(q_values, dim=1, keepdim=True)

    def get_action_and_stats(
        self,
        inputs: list[torch.Tensor],
        masks: Optional[torch.Tensor] = None,
        memories: Optional[torch.Tensor] = None,
        sequence_length: int = 1,
    ) -> tuple[AgentAction, dict[str, Any], Optional[torch.Tensor]]:
        """Epsilon-greedy actions, as TorchPolicy expects them from an actor.

        BatchNorm layers act with their running statistics (eval mode, as the exported
        model does) unless `act_with_batch_statistics` is set: then, as in the authors' code,
        the network stays in its mode (train mode while training) and normalises with the
        statistics of the observations acted on, updating its running statistics.
        """
        if self.act_with_batch_statistics or not self.network_body.uses_batch_norm:
            q_values = self.q_values(inputs)
        else:
            with eval_mode(self):
                q_values = self.q_values(inputs)
        chosen = self.greedy(q_values, masks)
        if self.exploration_epsilon > 0.0:
            allowed = masks if masks is not None else torch.ones(len(chosen), self.num_actions)
            random = torch.multinomial(allowed.float(), 1)
            explore = torch.rand(len(chosen), 1) < self.exploration_epsilon
            chosen = torch.where(explore, random, chosen)
        action = AgentAction(None, [chosen])
        return action, {"env_action": action.to_action_tuple()}, memories

    def head_parameters(self) -> list[nn.Parameter]:
        """Parameters of the Q head (pi in the paper): head layers and the Q layer."""
        return list(self.network_body.policy_head.parameters()) + list(self.q_head.parameters())

    def forward(
        self,
        inputs: list[torch.Tensor],
        masks: Optional[torch.Tensor] = None,
        memories: Optional[torch.Tensor] = None,
    ) -> tuple[Union[int, torch.Tensor], ...]:
        """ONNX forward in ML-Agents' discrete format; both action outputs are greedy."""
        greedy = self.greedy(self.q_values(inputs), masks)
        return (
            self.version_number,
            self.memory_size_vector,
            greedy,
            self.discrete_act_size_vector,
            greedy,
        )


#: The networks the regulariser works on: the SAC actor and the DQN Q-network.
PolicyNetwork = Union[ModelRegActor, ModelRegQNetwork]

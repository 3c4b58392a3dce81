"""The actor of the model-regularised trainers: encoder -> L2-normalised latent -> head.

`LatentNetworkBody` replaces ML-Agents' NetworkBody inside SimpleActor, so SimpleActor's own
action sampling, log-probabilities and ONNX forward stay untouched: they see the policy head's
output where they used to see the encoder's.
"""

from __future__ import annotations

from typing import Optional

import torch
from mlagents.trainers.settings import NetworkSettings
from mlagents.trainers.torch_entities.action_model import ActionModel
from mlagents.trainers.torch_entities.layers import LinearEncoder, linear_layer
from mlagents.trainers.torch_entities.networks import NetworkBody, SimpleActor
from mlagents_envs.base_env import ActionSpec, ObservationSpec
from torch import nn

from mlagents_modelreg.regularizer import normalize_latent


class LatentNetworkBody(NetworkBody):
    """ML-Agents' observation encoder and MLP, then a latent layer and a policy head.

    Args:
        observation_specs: The behaviour's observations.
        network_settings: ML-Agents' network settings (hidden_units, num_layers, normalize,
            vis_encode_type) for the encoder and the head.
        latent_size: Size d of the L2-normalised latent.
        policy_head_layers: Hidden layers of the head; 0 makes the head the identity.
    """

    def __init__(
        self,
        observation_specs: list[ObservationSpec],
        network_settings: NetworkSettings,
        latent_size: int,
        policy_head_layers: int,
    ) -> None:
        super().__init__(observation_specs, network_settings)
        self.latent_size = latent_size
        self.latent_layer = linear_layer(self.h_size, latent_size)
        self.policy_head: nn.Module
        if policy_head_layers > 0:
            self.policy_head = LinearEncoder(latent_size, policy_head_layers, self.h_size)
            self.output_size = self.h_size
        else:
            self.policy_head = nn.Identity()
            self.output_size = latent_size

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
        """Encodes observations and next observations in one batched pass.

        Returns:
            phi(o) and phi(o'); the caller decides which of the two carries gradients.
        """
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
        """The policy head's features, as NetworkBody.forward returns its encoding."""
        return self.policy_head(self.encode(inputs)), memories

    def encoder_parameters(self) -> list[nn.Parameter]:
        """Parameters of phi: everything up to and including the latent layer."""
        head = set(map(id, self.policy_head.parameters()))
        return [p for p in self.parameters() if id(p) not in head]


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
    ) -> None:
        super().__init__(
            observation_specs,
            network_settings,
            action_spec,
            conditional_sigma=conditional_sigma,
            tanh_squash=tanh_squash,
        )
        self.network_body = LatentNetworkBody(
            observation_specs, network_settings, latent_size, policy_head_layers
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

    def encode(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        """phi(o): unit-norm latents of a batch of observations."""
        return self.network_body.encode(inputs)

    def head_parameters(self) -> list[nn.Parameter]:
        """Parameters of the policy head and the action distribution (pi in the paper)."""
        return list(self.network_body.policy_head.parameters()) + list(
            self.action_model.parameters()
        )

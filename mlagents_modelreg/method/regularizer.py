"""Latent dynamics regulariser of "Transfer RL across Observation Feature Spaces via
Model-Based Regularization" (Sun et al., ICLR 2022), in pure torch.

The encoder phi maps an observation to an L2-normalised latent z. Two deliberately simple
models act on that latent:

- transition P: predicts the next latent, trained with L_P = mean_{i,k} l(P(z_i, a_i)_k,
  stopgrad(z'_i)_k), the element-wise loss l averaged over the batch and the latent dims;
- reward R: predicts the reward, trained with L_R = mean_i l(R(z_i, a_i), r_i).

l is the squared error (`mse`) or the Huber loss (`huber`, torch's SmoothL1 with beta 1). Both
losses are averaged over every element, as in the authors' released code (torch's MSELoss and
SmoothL1Loss with mean reduction), so lambda means what the paper's lambda means. A sum over
the d latent dims instead would make lambda d times stronger.

For continuous actions an action encoder psi maps a to R^d and both models are linear maps of
z * psi(a) (element-wise product). For discrete actions there is one linear P_a and one linear
R_a per action. In the source task P and R are fitted on a stable copy of the encoder and then
regularise the encoder; in the target task they are loaded, frozen, and regularise a fresh
encoder.

This module has no ML-Agents import: both trainers and the tests use it as is.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import cast

import torch
from torch import nn
from torch.nn import functional

from mlagents_modelreg.method.modes import COMPONENTS

#: Element-wise losses of L_P and L_R.
MODEL_LOSSES = ("mse", "huber")
#: How L_P is scaled: as the paper ("none"), or divided by the error of predicting no change
#: ("no_change"), so that an encoder whose latents stand still or collapse cannot make it small.
TRANSITION_NORMALIZATIONS = ("none", "no_change")


def normalize_latent(features: torch.Tensor) -> torch.Tensor:
    """Projects features onto the unit sphere (L2 norm 1 along the last axis).

    Args:
        features: Tensor of shape (batch, latent_size).

    Returns:
        The features divided by their L2 norm.
    """
    return functional.normalize(features, p=2.0, dim=-1, eps=1e-8)


class PerActionLinear(nn.Module):
    """One affine map per discrete action: y = W[a] x + b[a].

    Args:
        num_actions: Number of discrete actions.
        in_features: Size of each input.
        out_features: Size of each output.
    """

    def __init__(self, num_actions: int, in_features: int, out_features: int) -> None:
        super().__init__()
        bound = 1.0 / in_features**0.5
        self.weight = nn.Parameter(
            torch.empty(num_actions, out_features, in_features).uniform_(-bound, bound)
        )
        self.bias = nn.Parameter(torch.empty(num_actions, out_features).uniform_(-bound, bound))

    def forward(
        self, inputs: torch.Tensor, actions: torch.Tensor, *, detach_parameters: bool = False
    ) -> torch.Tensor:
        """Applies the map of each sample's action.

        Args:
            inputs: Tensor of shape (batch, in_features).
            actions: Integer tensor of shape (batch,).
            detach_parameters: Use the weights without recording gradients for them.

        Returns:
            Tensor of shape (batch, out_features).
        """
        weight: torch.Tensor = self.weight
        bias: torch.Tensor = self.bias
        if detach_parameters:
            weight, bias = weight.detach(), bias.detach()
        actions = actions.long()
        return torch.einsum("boi,bi->bo", weight[actions], inputs) + bias[actions]


def _linear(layer: nn.Linear, inputs: torch.Tensor, *, detach_parameters: bool) -> torch.Tensor:
    if not detach_parameters:
        return layer(inputs)
    return functional.linear(inputs, layer.weight.detach(), layer.bias.detach())


class LatentDynamicsModel(nn.Module):
    """Linear transition and reward models on the latent space.

    Exactly one of `continuous_action_size` and `num_discrete_actions` must be positive.

    Args:
        latent_size: Size d of the latent z.
        continuous_action_size: Size of a continuous action; enables the action encoder.
        num_discrete_actions: Number of discrete actions; one linear model per action.
    """

    def __init__(
        self, latent_size: int, *, continuous_action_size: int = 0, num_discrete_actions: int = 0
    ) -> None:
        super().__init__()
        if latent_size < 1:
            raise ValueError(f"latent_size: expected an integer >= 1, got {latent_size}")
        if (continuous_action_size > 0) == (num_discrete_actions > 0):
            raise ValueError(
                "expected exactly one of continuous_action_size and num_discrete_actions to be "
                f"positive, got {continuous_action_size} and {num_discrete_actions}"
            )
        self.latent_size = latent_size
        self.continuous_action_size = continuous_action_size
        self.num_discrete_actions = num_discrete_actions
        self.action_encoder: nn.Linear | None
        self.transition: nn.Module
        self.reward: nn.Module
        if continuous_action_size > 0:
            self.action_encoder = nn.Linear(continuous_action_size, latent_size)
            self.transition = nn.Linear(latent_size, latent_size)
            self.reward = nn.Linear(latent_size, 1)
        else:
            self.action_encoder = None
            self.transition = PerActionLinear(num_discrete_actions, latent_size, latent_size)
            self.reward = PerActionLinear(num_discrete_actions, latent_size, 1)

    @property
    def is_continuous(self) -> bool:
        """Whether the model takes continuous actions (through the action encoder)."""
        return self.action_encoder is not None

    def forward(
        self, latent: torch.Tensor, action: torch.Tensor, *, detach_parameters: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Predicts the next latent and the reward.

        Args:
            latent: Latents z of shape (batch, latent_size).
            action: Continuous actions (batch, action_size) or discrete actions (batch,).
            detach_parameters: Compute without recording gradients for the model's own
                parameters, so that only the latent receives gradients.

        Returns:
            Predicted next latents (batch, latent_size) and rewards (batch,).
        """
        if self.action_encoder is not None:
            features = latent * _linear(
                self.action_encoder, action, detach_parameters=detach_parameters
            )
            transition, reward_model = (
                cast(nn.Linear, self.transition),
                cast(nn.Linear, self.reward),
            )
            next_latent = _linear(transition, features, detach_parameters=detach_parameters)
            reward = _linear(reward_model, features, detach_parameters=detach_parameters)
        else:
            action = action.reshape(-1)
            next_latent = self.transition(latent, action, detach_parameters=detach_parameters)
            reward = self.reward(latent, action, detach_parameters=detach_parameters)
        return next_latent, reward.squeeze(-1)

    def component_parameters(self, components: Iterable[str]) -> list[nn.Parameter]:
        """Returns the parameters of the named components.

        Args:
            components: Names from COMPONENTS; "action_encoder" is skipped for discrete models.

        Returns:
            The parameters, in a stable order.
        """
        parameters: list[nn.Parameter] = []
        for name in components:
            if name not in COMPONENTS:
                raise ValueError(f"component: expected one of {COMPONENTS}, got {name!r}")
            module = getattr(self, name)
            if module is not None:
                parameters.extend(module.parameters())
        return parameters

    def freeze(self, components: Iterable[str]) -> None:
        """Stops gradients for the named components (for a transferred, fixed model).

        Args:
            components: Names from COMPONENTS.
        """
        for parameter in self.component_parameters(components):
            parameter.requires_grad_(False)

    def trainable_parameters(self) -> list[nn.Parameter]:
        """Returns the parameters that are not frozen."""
        return [parameter for parameter in self.parameters() if parameter.requires_grad]


@dataclass(frozen=True)
class DynamicsLosses:
    """The two model losses of one batch.

    Attributes:
        transition: L_P, the element-wise loss between predicted and next latent, averaged
            over the batch and the latent dims.
        reward: L_R, the element-wise loss of the predicted reward, averaged over the batch.
    """

    transition: torch.Tensor
    reward: torch.Tensor

    @property
    def total(self) -> torch.Tensor:
        """L_P + L_R."""
        return self.transition + self.reward


def _elementwise_loss(prediction: torch.Tensor, target: torch.Tensor, loss: str) -> torch.Tensor:
    if loss == "mse":
        return functional.mse_loss(prediction, target, reduction="none")
    if loss == "huber":
        return functional.smooth_l1_loss(prediction, target, reduction="none", beta=1.0)
    raise ValueError(f"loss: expected one of {MODEL_LOSSES}, got {loss!r}")


#: Added to the no-change error that normalises L_P, so that latents that do not move give a
#: large, finite loss instead of a division by zero.
NO_CHANGE_FLOOR = 1e-6


def _masked_mean(values: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """Mean over every element of `values` (batch, ...) in the rows where `mask` is 1."""
    if mask is None:
        return values.mean()
    row_weights = mask.reshape(-1).to(values.dtype)
    row_weights = row_weights.reshape(-1, *([1] * (values.dim() - 1)))
    elements_per_row = values[0].numel()
    # An all-masked batch gives 0 (and zero gradients), not NaN.
    count = (row_weights.sum() * elements_per_row).clamp(min=1.0)
    return (values * row_weights).sum() / count


def latent_dynamics_losses(
    model: LatentDynamicsModel,
    latent: torch.Tensor,
    action: torch.Tensor,
    next_latent: torch.Tensor,
    reward: torch.Tensor,
    *,
    detach_model: bool = False,
    loss: str = "mse",
    detach_next_latent: bool = True,
    mask: torch.Tensor | None = None,
    transition_normalization: str = "none",
) -> DynamicsLosses:
    """Computes L_P and L_R (Equation 1 of the paper), averaged over every element.

    By default the next latent is a target: no gradient flows into it. Gradients reach
    `latent` (hence the encoder that produced it) and, unless `detach_model` is set or the
    model is frozen, the model's parameters.

    Args:
        model: The latent dynamics model.
        latent: Encoded observations z = phi(o), shape (batch, latent_size).
        action: Actions taken, (batch, action_size) continuous or (batch,) discrete.
        next_latent: Encoded next observations, shape (batch, latent_size).
        reward: Rewards received, shape (batch,).
        detach_model: Give the model's parameters no gradient (the encoder-regularisation
            step of the source task, where the model has its own update).
        loss: Element-wise loss, one of MODEL_LOSSES.
        detach_next_latent: Treat the next latent as a fixed target. False lets the
            gradient of L_P flow into phi(o') too (the authors' ML-Agents fork,
            `detach_next: false`).
        mask: Optional (batch,) weights, 1 for the rows that count (e.g. transitions that
            do not end in a terminal state) and 0 for the others.
        transition_normalization: "none" (the paper's L_P) or "no_change": L_P divided by
            the same loss of predicting no change, l(phi(o), phi(o')), with the gradient
            through both (beyond the paper; see TRANSITION_NORMALIZATIONS).

    Returns:
        The transition and reward losses.
    """
    if transition_normalization not in TRANSITION_NORMALIZATIONS:
        raise ValueError(
            f"transition_normalization: expected one of {TRANSITION_NORMALIZATIONS}, "
            f"got {transition_normalization!r}"
        )
    target_next_latent = next_latent.detach() if detach_next_latent else next_latent
    predicted_next_latent, predicted_reward = model(latent, action, detach_parameters=detach_model)
    transition_loss = _masked_mean(
        _elementwise_loss(predicted_next_latent, target_next_latent, loss), mask
    )
    if transition_normalization == "no_change":
        no_change_loss = _masked_mean(_elementwise_loss(latent, target_next_latent, loss), mask)
        transition_loss = transition_loss / (no_change_loss + NO_CHANGE_FLOOR)
    reward_loss = _masked_mean(
        _elementwise_loss(predicted_reward, reward.reshape(-1).to(predicted_reward.dtype), loss),
        mask,
    )
    return DynamicsLosses(transition=transition_loss, reward=reward_loss)


@dataclass(frozen=True)
class LatentSpread:
    """How spread out a batch of unit-norm latents is (a collapsed encoder gives ~0 and ~1).

    Attributes:
        mean_squared_distance: Mean over the batch of ||z_i - mean_j z_j||^2 (0 when every
            latent is the same; at most 1 for unit vectors).
        mean_pairwise_cosine: Mean of z_i . z_j over the pairs i != j (1 when collapsed).
    """

    mean_squared_distance: float
    mean_pairwise_cosine: float


def latent_spread(latent: torch.Tensor) -> LatentSpread:
    """Measures the spread of a batch of unit-norm latents (batch, latent_size).

    Args:
        latent: At least two latents of unit norm.

    Returns:
        Their mean squared distance to the batch mean and their mean pairwise cosine.
    """
    latent = latent.detach()
    count = latent.shape[0]
    if count < 2:
        raise ValueError(f"latent: expected a batch of at least 2 latents, got {count}")
    centred = latent - latent.mean(dim=0, keepdim=True)
    distance = centred.pow(2).sum(dim=-1).mean()
    # sum_{i,j} z_i . z_j = ||sum_i z_i||^2; the diagonal holds the squared norms.
    total = latent.sum(dim=0).pow(2).sum()
    diagonal = latent.pow(2).sum()
    cosine = (total - diagonal) / (count * (count - 1))
    return LatentSpread(mean_squared_distance=distance.item(), mean_pairwise_cosine=cosine.item())


def regularized_loss(
    base_loss: torch.Tensor,
    dynamics_losses: DynamicsLosses | None,
    weight: float,
    *,
    moment_loss: torch.Tensor | None = None,
    moment_weight: float = 0.0,
) -> torch.Tensor:
    """L_base + lambda * (L_P + L_R) [+ kappa * L_moments]; the base loss alone without them.

    Args:
        base_loss: The base learner's loss (SAC policy loss, DQN TD loss).
        dynamics_losses: The model losses on the same batch, or None.
        weight: lambda, the regularisation weight.
        moment_loss: The moment-matching loss of the same batch's latents, or None.
        moment_weight: kappa, its weight (not scaled by lambda or its schedule).

    Returns:
        The loss to minimise.
    """
    loss = base_loss
    if dynamics_losses is not None and weight != 0.0:
        loss = loss + weight * dynamics_losses.total
    if moment_loss is not None and moment_weight != 0.0:
        loss = loss + moment_weight * moment_loss
    return loss


def alignment_loss(latent: torch.Tensor, source_latent: torch.Tensor) -> torch.Tensor:
    """L_align = mean((phi_target(o_t) - phi_source(s_t))^2) of the time-aligned baseline.

    The paper's appendix (after Gupta et al. 2017): the target encoder is pre-trained to map
    each target observation to the source latent of the same time step of the same episode.
    Averaged over every element (pairs x latent dims), as the model losses.

    Args:
        latent: The target encoder's latents of the target observations (pairs, d).
        source_latent: The source encoder's latents at the same steps (pairs, d); a fixed
            target (no gradient reaches it).

    Returns:
        The scalar loss.
    """
    if latent.shape != source_latent.shape:
        raise ValueError(
            f"source_latent: expected the shape of latent {tuple(latent.shape)}, "
            f"got {tuple(source_latent.shape)}"
        )
    return (latent - source_latent.detach()).pow(2).mean()


def explained_latent_change(
    model: LatentDynamicsModel,
    latent: torch.Tensor,
    action: torch.Tensor,
    next_latent: torch.Tensor,
    mask: torch.Tensor | None = None,
) -> float:
    """The share of the latent change that the model's transition explains.

    1 - mean((P(z, a) - z')^2) / mean((z - z')^2): 1 for a perfect model, 0 for one no better
    than predicting no change, negative for a worse one. Measured without gradients.

    Args:
        model: The latent dynamics model.
        latent: Latents z (batch, latent_size).
        action: Actions taken.
        next_latent: Latents z' one step later.
        mask: Optional (batch,) weights leaving rows out (e.g. transitions into terminal
            states).

    Returns:
        The explained share; NaN when the latents do not change at all.
    """
    with torch.no_grad():
        predicted, _ = model(latent, action)
        error = _masked_mean((predicted - next_latent).pow(2), mask)
        no_change = _masked_mean((latent - next_latent).pow(2), mask)
        if no_change.item() == 0.0:
            return float("nan")
        return 1.0 - (error / no_change).item()


def latent_moments(latent: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean (d,) and covariance (d, d) of a batch of latents (batch, d), with gradients."""
    mean = latent.mean(dim=0)
    centred = latent - mean
    covariance = centred.T @ centred / max(latent.shape[0] - 1, 1)
    return mean, covariance


def moment_matching_loss(
    latent: torch.Tensor, source_mean: torch.Tensor, source_covariance: torch.Tensor
) -> torch.Tensor:
    """How far a batch's latent mean and covariance are from the source's (beyond the paper).

    ||mean(z) - mu_s||^2 / d + ||cov(z) - Sigma_s||_F^2 / d^2: both averaged over their
    elements, as L_P is. Zero when the batch has the source's first two moments; a collapsed
    encoder (covariance 0) pays the source covariance's full size. The source statistics are
    fixed targets.

    Args:
        latent: The target encoder's latents (batch, d).
        source_mean: The source latents' mean (d,).
        source_covariance: The source latents' covariance (d, d).

    Returns:
        The scalar loss.
    """
    size = latent.shape[-1]
    if tuple(source_mean.shape) != (size,) or tuple(source_covariance.shape) != (size, size):
        raise ValueError(
            f"source statistics: expected shapes ({size},) and ({size}, {size}), got "
            f"{tuple(source_mean.shape)} and {tuple(source_covariance.shape)}"
        )
    mean, covariance = latent_moments(latent)
    mean_gap = (mean - source_mean.detach()).pow(2).mean()
    covariance_gap = (covariance - source_covariance.detach()).pow(2).mean()
    return mean_gap + covariance_gap


class LatentStatistics(nn.Module):
    """Mean and second moment of the latents a source's model is fitted on, recent ones weighted.

    Saved with the source's checkpoint so that a target can match its latents' first two
    moments to the source's (`latent_moment_weight`). The source's encoder changes while it
    trains, so old latents are forgotten: each batch's moments enter with weight
    max(1 - decay, 1 / batches so far), a plain running mean at first and an exponential
    average over about 1 / (1 - decay) batches after that.

    Args:
        latent_size: Size d of the latents.
        decay: How much of the statistics each batch keeps.
    """

    batches: torch.Tensor
    mean: torch.Tensor
    second_moment: torch.Tensor

    def __init__(self, latent_size: int, *, decay: float = 0.999) -> None:
        super().__init__()
        if not 0.0 <= decay < 1.0:
            raise ValueError(f"decay: expected a number in [0, 1), got {decay}")
        self.decay = decay
        self.register_buffer("batches", torch.zeros((), dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(latent_size, dtype=torch.float64))
        self.register_buffer(
            "second_moment", torch.zeros(latent_size, latent_size, dtype=torch.float64)
        )

    def add(self, latent: torch.Tensor) -> None:
        """Adds a batch of latents (batch, d) to the statistics."""
        values = latent.detach().to(torch.float64)
        self.batches += 1
        weight = max(1.0 - self.decay, 1.0 / self.batches.item())
        self.mean.lerp_(values.mean(dim=0), weight)
        self.second_moment.lerp_(values.T @ values / values.shape[0], weight)

    def moments(self) -> tuple[torch.Tensor, torch.Tensor]:
        """The mean (d,) and covariance (d, d) of the recent latents (float32).

        Raises:
            ValueError: No latents were added.
        """
        if self.batches.item() < 1:
            raise ValueError("latent statistics: expected at least one batch of latents, got none")
        covariance = self.second_moment - torch.outer(self.mean, self.mean)
        return self.mean.float(), covariance.float()

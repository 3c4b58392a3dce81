"""The regulariser math alone: no ML-Agents involved."""

import pytest
import torch
from torch import nn

from mlagents_modelreg.method.regularizer import (
    LatentDynamicsModel,
    LatentStatistics,
    explained_latent_change,
    latent_dynamics_losses,
    latent_moments,
    latent_spread,
    moment_matching_loss,
    normalize_latent,
    regularized_loss,
)

LATENT = 8


@pytest.fixture(autouse=True)
def _seed() -> None:
    torch.manual_seed(0)


def _batch(batch_size: int = 32, action_size: int = 2) -> dict[str, torch.Tensor]:
    return {
        "latent": normalize_latent(torch.randn(batch_size, LATENT)),
        "action": torch.rand(batch_size, action_size) * 2 - 1,
        "reward": torch.randn(batch_size),
    }


def test_normalized_latent_has_unit_norm() -> None:
    latent = normalize_latent(torch.randn(16, LATENT) * 100)
    assert torch.allclose(latent.norm(dim=-1), torch.ones(16), atol=1e-6)


def test_perfect_model_gives_zero_loss_continuous() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    with torch.no_grad():
        next_latent, reward = model(batch["latent"], batch["action"])
    losses = latent_dynamics_losses(model, batch["latent"], batch["action"], next_latent, reward)
    assert losses.transition.item() == pytest.approx(0.0, abs=1e-10)
    assert losses.reward.item() == pytest.approx(0.0, abs=1e-10)


def test_perfect_model_gives_zero_loss_discrete() -> None:
    model = LatentDynamicsModel(LATENT, num_discrete_actions=3)
    latent = normalize_latent(torch.randn(20, LATENT))
    action = torch.randint(0, 3, (20,))
    with torch.no_grad():
        next_latent, reward = model(latent, action)
    losses = latent_dynamics_losses(model, latent, action, next_latent, reward)
    assert losses.total.item() == pytest.approx(0.0, abs=1e-10)


@pytest.mark.parametrize(
    ("loss", "torch_loss"), [("mse", nn.MSELoss()), ("huber", nn.SmoothL1Loss())]
)
def test_losses_are_the_authors_mean_over_every_element(loss: str, torch_loss: nn.Module) -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    next_latent = normalize_latent(torch.randn(32, LATENT)) * 3  # beyond Huber's beta
    losses = latent_dynamics_losses(
        model, batch["latent"], batch["action"], next_latent, batch["reward"], loss=loss
    )
    features = batch["latent"] * model.action_encoder(batch["action"])
    # The authors' code: torch's MSELoss / SmoothL1Loss with mean reduction, i.e. averaged
    # over batch x latent dims (a sum over the dims would be LATENT times larger).
    expected_p = torch_loss(model.transition(features), next_latent)
    expected_r = torch_loss(model.reward(features).squeeze(1), batch["reward"])
    assert losses.transition.item() == pytest.approx(expected_p.item(), rel=1e-6)
    assert losses.reward.item() == pytest.approx(expected_r.item(), rel=1e-6)
    summed_over_dims = ((model.transition(features) - next_latent) ** 2).sum(dim=1).mean()
    if loss == "mse":
        assert summed_over_dims.item() == pytest.approx(LATENT * losses.transition.item(), rel=1e-5)


def test_unknown_loss_is_refused() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    with pytest.raises(ValueError, match="loss: expected one of"):
        latent_dynamics_losses(
            model, batch["latent"], batch["action"], batch["latent"], batch["reward"], loss="l1"
        )


def test_mask_leaves_rows_out_of_both_losses() -> None:
    model = LatentDynamicsModel(LATENT, num_discrete_actions=2)
    latent = normalize_latent(torch.randn(6, LATENT))
    action = torch.tensor([0, 1, 0, 1, 0, 1])
    next_latent = normalize_latent(torch.randn(6, LATENT))
    reward = torch.randn(6)
    mask = torch.tensor([1.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    kept = mask.bool()
    masked = latent_dynamics_losses(model, latent, action, next_latent, reward, mask=mask)
    subset = latent_dynamics_losses(
        model, latent[kept], action[kept], next_latent[kept], reward[kept]
    )
    assert masked.transition.item() == pytest.approx(subset.transition.item(), rel=1e-6)
    assert masked.reward.item() == pytest.approx(subset.reward.item(), rel=1e-6)
    nothing = latent_dynamics_losses(
        model, latent, action, next_latent, reward, mask=torch.zeros(6)
    )
    assert nothing.total.item() == 0.0


def test_next_latent_gets_gradient_only_when_not_detached() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    for detach, expect_gradient in [(True, False), (False, True)]:
        next_features = torch.randn(32, LATENT, requires_grad=True)
        losses = latent_dynamics_losses(
            model,
            batch["latent"],
            batch["action"],
            normalize_latent(next_features),
            batch["reward"],
            detach_next_latent=detach,
        )
        losses.total.backward()
        assert (next_features.grad is not None) == expect_gradient


def test_latent_spread_of_collapsed_and_spread_batches() -> None:
    collapsed = normalize_latent(torch.ones(10, LATENT))
    spread = latent_spread(collapsed)
    assert spread.mean_squared_distance == pytest.approx(0.0, abs=1e-6)
    assert spread.mean_pairwise_cosine == pytest.approx(1.0, abs=1e-6)
    opposite = torch.tensor([[1.0, 0.0], [-1.0, 0.0]])
    spread = latent_spread(opposite)
    assert spread.mean_squared_distance == pytest.approx(1.0)
    assert spread.mean_pairwise_cosine == pytest.approx(-1.0)
    orthogonal = torch.eye(4)
    spread = latent_spread(orthogonal)
    assert spread.mean_pairwise_cosine == pytest.approx(0.0, abs=1e-7)
    assert spread.mean_squared_distance == pytest.approx(1 - 1 / 4)
    with pytest.raises(ValueError, match="at least 2"):
        latent_spread(orthogonal[:1])


def test_discrete_model_uses_the_taken_action() -> None:
    model = LatentDynamicsModel(LATENT, num_discrete_actions=2)
    latent = normalize_latent(torch.randn(4, LATENT))
    action = torch.tensor([0, 1, 1, 0])
    predicted, _ = model(latent, action)
    for i, a in enumerate(action.tolist()):
        expected = model.transition.weight[a] @ latent[i] + model.transition.bias[a]
        assert torch.allclose(predicted[i], expected, atol=1e-6)


def test_no_gradient_into_next_latent_target() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    next_features = torch.randn(32, LATENT, requires_grad=True)
    losses = latent_dynamics_losses(
        model, batch["latent"], batch["action"], normalize_latent(next_features), batch["reward"]
    )
    losses.total.backward()
    assert next_features.grad is None


def test_frozen_model_gets_no_gradient_but_encoder_does() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    model.freeze(["action_encoder", "transition", "reward"])
    features = torch.randn(32, LATENT, requires_grad=True)
    batch = _batch()
    losses = latent_dynamics_losses(
        model, normalize_latent(features), batch["action"], batch["latent"], batch["reward"]
    )
    losses.total.backward()
    assert all(p.grad is None for p in model.parameters())
    assert model.trainable_parameters() == []
    assert features.grad is not None and features.grad.abs().sum() > 0


def test_partial_freeze_keeps_other_component_trainable() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    model.freeze(["action_encoder", "transition"])
    batch = _batch()
    losses = latent_dynamics_losses(
        model, batch["latent"], batch["action"], batch["latent"], batch["reward"]
    )
    losses.total.backward()
    assert model.transition.weight.grad is None
    assert model.action_encoder.weight.grad is None
    assert model.reward.weight.grad is not None
    assert set(map(id, model.trainable_parameters())) == set(map(id, model.reward.parameters()))


def test_detach_model_gives_gradient_only_to_latent() -> None:
    model = LatentDynamicsModel(LATENT, num_discrete_actions=3)
    features = torch.randn(10, LATENT, requires_grad=True)
    action = torch.randint(0, 3, (10,))
    losses = latent_dynamics_losses(
        model,
        normalize_latent(features),
        action,
        normalize_latent(torch.randn(10, LATENT)),
        torch.randn(10),
        detach_model=True,
    )
    losses.total.backward()
    assert all(p.grad is None for p in model.parameters())
    assert features.grad is not None


def test_zero_weight_gives_the_base_loss_unchanged() -> None:
    base = torch.tensor(1.5, requires_grad=True)
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    losses = latent_dynamics_losses(
        model, batch["latent"], batch["action"], batch["latent"], batch["reward"]
    )
    assert regularized_loss(base, losses, 0.0) is base
    assert regularized_loss(base, None, 10.0) is base
    combined = regularized_loss(base, losses, 10.0)
    assert combined.item() == pytest.approx(1.5 + 10.0 * losses.total.item(), rel=1e-6)


def test_fitting_recovers_linear_dynamics() -> None:
    true_model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-2)
    for _ in range(600):
        batch = _batch(128)
        with torch.no_grad():
            next_latent, reward = true_model(batch["latent"], batch["action"])
        losses = latent_dynamics_losses(
            model, batch["latent"], batch["action"], next_latent, reward
        )
        optimizer.zero_grad()
        losses.total.backward()
        optimizer.step()
    assert losses.total.item() < 1e-3


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"latent_size": 0, "continuous_action_size": 2}, "latent_size: expected"),
        ({"latent_size": 4}, "expected exactly one"),
        ({"latent_size": 4, "continuous_action_size": 2, "num_discrete_actions": 2}, "exactly"),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        LatentDynamicsModel(**kwargs)


def test_unknown_component_is_refused() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    with pytest.raises(ValueError, match="expected one of"):
        model.freeze(["policy"])


def test_no_change_normalisation_divides_by_the_error_of_standing_still() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    next_latent = normalize_latent(batch["latent"] + 0.3 * torch.randn(32, LATENT))
    plain = latent_dynamics_losses(
        model, batch["latent"], batch["action"], next_latent, batch["reward"]
    )
    normalised = latent_dynamics_losses(
        model,
        batch["latent"],
        batch["action"],
        next_latent,
        batch["reward"],
        transition_normalization="no_change",
    )
    no_change = (batch["latent"] - next_latent).pow(2).mean()
    assert normalised.transition.item() == pytest.approx(
        plain.transition.item() / (no_change.item() + 1e-6), rel=1e-5
    )
    assert normalised.reward.item() == pytest.approx(plain.reward.item())


def test_no_change_normalisation_cannot_be_satisfied_by_latents_that_stand_still() -> None:
    """Latents that do not move make the paper's L_P small for a near-identity model, and the
    normalised one large."""
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    with torch.no_grad():
        model.action_encoder.weight.zero_()
        model.action_encoder.bias.fill_(1.0)
        model.transition.weight.copy_(torch.eye(LATENT) * 0.99)
        model.transition.bias.zero_()
    batch = _batch()
    still = batch["latent"] + 1e-4 * torch.randn(32, LATENT)
    plain = latent_dynamics_losses(model, batch["latent"], batch["action"], still, batch["reward"])
    normalised = latent_dynamics_losses(
        model,
        batch["latent"],
        batch["action"],
        still,
        batch["reward"],
        transition_normalization="no_change",
    )
    assert plain.transition.item() < 1e-3
    assert normalised.transition.item() > 10.0


def test_no_change_normalisation_gives_gradient_through_both_latents() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2).requires_grad_(False)
    batch = _batch()
    latent = batch["latent"].clone().requires_grad_(True)
    next_latent = normalize_latent(torch.randn(32, LATENT))
    losses = latent_dynamics_losses(
        model,
        latent,
        batch["action"],
        next_latent,
        batch["reward"],
        transition_normalization="no_change",
    )
    losses.transition.backward()
    assert latent.grad is not None and latent.grad.abs().sum() > 0


def test_unknown_transition_normalisation_is_refused() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    with pytest.raises(ValueError, match="transition_normalization: expected one of"):
        latent_dynamics_losses(
            model,
            batch["latent"],
            batch["action"],
            batch["latent"],
            batch["reward"],
            transition_normalization="delta",
        )


def test_explained_change_is_one_for_a_perfect_model_and_zero_for_standing_still() -> None:
    model = LatentDynamicsModel(LATENT, continuous_action_size=2)
    batch = _batch()
    with torch.no_grad():
        predicted, _ = model(batch["latent"], batch["action"])
    assert explained_latent_change(
        model, batch["latent"], batch["action"], predicted
    ) == pytest.approx(1.0)
    with torch.no_grad():
        model.action_encoder.weight.zero_()
        model.action_encoder.bias.fill_(1.0)
        model.transition.weight.copy_(torch.eye(LATENT))
        model.transition.bias.zero_()
    moved = normalize_latent(torch.randn(32, LATENT))
    assert explained_latent_change(model, batch["latent"], batch["action"], moved) == pytest.approx(
        0.0, abs=1e-6
    )


def test_moment_matching_is_zero_at_the_source_moments_and_penalises_collapse() -> None:
    latent = normalize_latent(torch.randn(64, LATENT))
    mean, covariance = latent_moments(latent)
    assert moment_matching_loss(latent, mean, covariance).item() == pytest.approx(0.0, abs=1e-12)
    collapsed = latent[:1].repeat(64, 1)
    assert moment_matching_loss(collapsed, mean, covariance).item() > 1e-3
    with pytest.raises(ValueError, match="expected shapes"):
        moment_matching_loss(latent, mean[:4], covariance)


def test_moment_matching_gives_no_gradient_into_the_source_statistics() -> None:
    latent = normalize_latent(torch.randn(16, LATENT)).requires_grad_(True)
    mean = torch.zeros(LATENT, requires_grad=True)
    covariance = torch.eye(LATENT, requires_grad=True)
    moment_matching_loss(latent, mean, covariance).backward()
    assert latent.grad is not None and mean.grad is None and covariance.grad is None


def test_latent_statistics_follow_the_recent_latents() -> None:
    statistics = LatentStatistics(LATENT, decay=0.9)
    with pytest.raises(ValueError, match="at least one batch"):
        statistics.moments()
    first = normalize_latent(torch.randn(256, LATENT))
    statistics.add(first)
    mean, covariance = statistics.moments()
    expected_mean, _ = latent_moments(first)
    assert torch.allclose(mean, expected_mean, atol=1e-6)
    assert covariance.shape == (LATENT, LATENT)
    shifted = normalize_latent(torch.randn(256, LATENT) + 3.0)
    for _ in range(200):
        statistics.add(shifted)
    assert torch.allclose(statistics.moments()[0], shifted.mean(dim=0), atol=1e-4)


def test_moment_term_is_added_with_its_own_weight() -> None:
    base = torch.tensor(2.0)
    moment = torch.tensor(0.5)
    assert regularized_loss(base, None, 10.0, moment_loss=moment, moment_weight=4.0).item() == 4.0
    assert regularized_loss(base, None, 10.0, moment_loss=moment, moment_weight=0.0).item() == 2.0

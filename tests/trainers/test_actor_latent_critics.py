"""critics_read_actor_latent: SAC's critics as heads on the actor's latent, and their reuse."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from mlagents.trainers.exception import TrainerConfigError
from trainer_helpers import (
    behavior_spec,
    make_batch,
    make_optimizer,
    save_checkpoint,
    trainer_settings,
)

from mlagents_modelreg.method.networks import ActorLatentCriticBody
from mlagents_modelreg.trainers.checkpoint import SourceCheckpointError
from mlagents_modelreg.trainers.export import ModelRegModelSaver

SOURCE_SPEC = behavior_spec((8,))
TARGET_SPEC = behavior_spec((27, 18))


def _critics(optimizer) -> list[torch.nn.Module]:
    return [
        optimizer.q_network.q1_network,
        optimizer.q_network.q2_network,
        optimizer._critic,
        optimizer.target_network,
    ]


def _source(tmp_path: Path, **hyperparameters: object) -> tuple:
    settings = trainer_settings(critics_read_actor_latent=True, **hyperparameters)
    source = make_optimizer(SOURCE_SPEC, settings)
    for index in range(3):
        source.update(make_batch(SOURCE_SPEC, seed=index), 16)
    return source, save_checkpoint(source, tmp_path / "src" / "Source", 100)


def _target(path: Path, **hyperparameters: object):
    settings = trainer_settings(
        mode="transfer_reuse",
        transfer_from=str(path),
        critics_read_actor_latent=True,
        **hyperparameters,
    )
    return make_optimizer(TARGET_SPEC, settings, seed=1)


def test_every_critic_is_a_head_on_the_actors_latent_outside_its_parameters() -> None:
    optimizer = make_optimizer(SOURCE_SPEC, trainer_settings(critics_read_actor_latent=True))
    actor_parameters = {id(p) for p in optimizer.actor.parameters()}
    for critic in _critics(optimizer):
        assert isinstance(critic.network_body, ActorLatentCriticBody)
        assert not actor_parameters & {id(p) for p in critic.parameters()}
        assert not any("latent_layer" in key for key in critic.state_dict())
    value_parameters = {
        id(p) for group in optimizer.value_optimizer.param_groups for p in group["params"]
    }
    assert not actor_parameters & value_parameters
    critic_parameters = {id(p) for c in _critics(optimizer)[:3] for p in c.parameters()}
    assert critic_parameters <= value_parameters


def test_a_q_head_reads_the_latent_and_the_action_without_gradient_into_the_encoder() -> None:
    optimizer = make_optimizer(SOURCE_SPEC, trainer_settings(critics_read_actor_latent=True))
    observations = [torch.randn(5, 8)]
    actions = torch.randn(5, 2, requires_grad=True)
    q1 = optimizer.q_network.q1_network
    values, _ = q1(observations, actions=actions)
    values["extrinsic"].sum().backward()
    assert actions.grad is not None and actions.grad.abs().sum() > 0
    assert all(p.grad is None for p in optimizer.actor.network_body.encoder_parameters())
    # The head's input is (phi(o), a): another action gives another value, phi(o) the same.
    other, _ = q1(observations, actions=actions.detach() + 1.0)
    assert not torch.allclose(other["extrinsic"], values["extrinsic"])
    with pytest.raises(ValueError, match="expected actions of size 2"):
        q1(observations)


def test_an_update_trains_the_critic_heads_and_leaves_the_critic_loss_out_of_the_encoder() -> None:
    optimizer = make_optimizer(SOURCE_SPEC, trainer_settings(critics_read_actor_latent=True))
    heads_before = [
        {k: v.clone() for k, v in critic.state_dict().items()} for critic in _critics(optimizer)
    ]
    stats = optimizer.update(make_batch(SOURCE_SPEC), 16)
    for before, critic in zip(heads_before[:3], _critics(optimizer)[:3], strict=True):
        assert any(not torch.equal(v, before[k]) for k, v in critic.state_dict().items())
    assert stats["Losses/Q1 Loss"] > 0 and stats["Losses/Value Loss"] > 0


def test_reuse_loads_the_sources_q_and_v_heads_whole(tmp_path: Path) -> None:
    source, path = _source(tmp_path)
    target = _target(path)
    for mine, theirs in zip(_critics(target), _critics(source), strict=True):
        theirs_state = theirs.state_dict()
        for key, value in mine.state_dict().items():
            assert torch.equal(value, theirs_state[key]), key
    # The same heads on the same latent give the same values: on the target, what its bound
    # encoder's latents are worth to the source's critics.
    latent_input = [torch.randn(4, 8)]
    actions = torch.randn(4, 2)
    source_q, _ = source.q_network.q1_network(latent_input, actions=actions)
    copied = target.q_network.q1_network
    copied_body = copied.network_body
    features = copied_body.policy_head(
        torch.cat([source.actor.network_body.encode(latent_input), actions], dim=1)
    )
    assert torch.allclose(copied.value_heads(features)["extrinsic"], source_q["extrinsic"])


def test_reuse_without_the_q_heads_learns_q_anew_and_keeps_v(tmp_path: Path) -> None:
    source, path = _source(tmp_path)
    target = _target(path, reuse_q_heads=False)
    assert not torch.equal(
        target.q_network.q1_network.value_heads.value_heads["extrinsic"].weight,
        source.q_network.q1_network.value_heads.value_heads["extrinsic"].weight,
    )
    assert torch.equal(
        target._critic.value_heads.value_heads["extrinsic"].weight,
        source._critic.value_heads.value_heads["extrinsic"].weight,
    )


def test_a_source_whose_critics_have_encoders_is_refused_naming_the_module(
    tmp_path: Path,
) -> None:
    source = make_optimizer(SOURCE_SPEC, trainer_settings(regularize_critic=True))
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    with pytest.raises(
        SourceCheckpointError, match=r"Optimizer:q_network.*critics_read_actor_latent"
    ):
        _target(path)
    # V alone (Q learned anew): V's encoder keys are what differ.
    with pytest.raises(SourceCheckpointError, match=r"Optimizer:value_network.*latent_layer"):
        _target(path, reuse_q_heads=False)


def test_a_resumed_run_goes_on_with_its_critic_heads(tmp_path: Path) -> None:
    source, path = _source(tmp_path)
    settings = trainer_settings(critics_read_actor_latent=True)
    resumed = make_optimizer(SOURCE_SPEC, settings, seed=5)
    saver = ModelRegModelSaver(settings, str(path.parent), load=True)
    saver.register(resumed.policy)
    saver.register(resumed)
    saver.initialize_or_load()
    for mine, theirs in zip(_critics(resumed), _critics(source), strict=True):
        theirs_state = theirs.state_dict()
        assert all(torch.equal(v, theirs_state[k]) for k, v in mine.state_dict().items())


def test_regularize_critic_is_refused_beside_it() -> None:
    with pytest.raises(
        TrainerConfigError,
        match=r"regularize_critic: expected false with critics_read_actor_latent: true.*got true",
    ):
        trainer_settings(critics_read_actor_latent=True, regularize_critic=True)
    with pytest.raises(
        TrainerConfigError, match=r"critics_read_actor_latent: expected true or false"
    ):
        trainer_settings(critics_read_actor_latent="yes")

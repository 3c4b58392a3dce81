"""The reuse modes (beyond the paper): the source's heads loaded, binding and critic warm-ups."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import torch
from mlagents.trainers.trajectory import ObsUtil
from trainer_helpers import (
    behavior_spec,
    dqn_settings,
    make_batch,
    make_dqn_optimizer,
    make_optimizer,
    save_checkpoint,
    trainer_settings,
)

from mlagents_modelreg.trainers.checkpoint import (
    KICKSTART_TEACHER_MODULE,
    LATENT_STATISTICS_MODULE,
    SourceCheckpointError,
)

SOURCE_SPEC = behavior_spec((8,))
TARGET_SPEC = behavior_spec((27, 18))


def _source(tmp_path: Path, *, updates: int = 3, **hyperparameters: object) -> tuple:
    """A learn-mode SAC source with a latent V, trained a few updates and saved."""
    settings = trainer_settings(regularize_critic=True, **hyperparameters)
    source = make_optimizer(SOURCE_SPEC, settings)
    for index in range(updates):
        source.update(make_batch(SOURCE_SPEC, seed=index), 16)
    return source, save_checkpoint(source, tmp_path / "src" / "Source", 100)


def _target(path: Path, **hyperparameters: object):
    settings = trainer_settings(
        mode="transfer_reuse",
        transfer_from=str(path),
        regularize_critic=True,
        regularizer_weight=10.0,
        **hyperparameters,
    )
    return make_optimizer(TARGET_SPEC, settings, seed=1)


def _snapshot(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {key: value.clone() for key, value in module.state_dict().items()}


def _changed(before: dict[str, torch.Tensor], module: torch.nn.Module) -> set[str]:
    return {
        key for key, value in module.state_dict().items() if not torch.equal(value, before[key])
    }


def test_transfer_reuse_loads_the_policy_value_heads_and_entropy_coefficient(
    tmp_path: Path,
) -> None:
    source, path = _source(tmp_path)
    target = _target(path)
    source_actor = source.actor.state_dict()
    for key, value in target.actor.state_dict().items():
        if key.startswith(("network_body.policy_head.", "action_model.")):
            assert torch.equal(value, source_actor[key]), key
    for mine, theirs in (
        (target._critic, source._critic),
        (target.target_network, source.target_network),
    ):
        theirs_state = theirs.state_dict()
        for key, value in mine.state_dict().items():
            if key.startswith(("network_body.policy_head.", "value_heads.")):
                assert torch.equal(value, theirs_state[key]), key
    assert torch.equal(target._log_ent_coef.continuous, source._log_ent_coef.continuous)
    # Heads are trained on, unlike finetune's frozen head; the model stays frozen.
    assert all(p.requires_grad for p in target.actor.head_parameters())
    assert not any(p.requires_grad for p in target.latent_dynamics.parameters())


def test_reuse_without_the_value_head_leaves_v_new(tmp_path: Path) -> None:
    source, path = _source(tmp_path)
    target = _target(path, reuse_value_head=False)
    fresh = make_optimizer(
        TARGET_SPEC,
        trainer_settings(mode="transfer_reuse", transfer_from=str(path), regularize_critic=True),
        seed=1,
    )
    assert not torch.equal(
        target._critic.value_heads.value_heads["extrinsic"].weight,
        source._critic.value_heads.value_heads["extrinsic"].weight,
    )
    assert torch.equal(
        target.actor.network_body.policy_head.seq_layers[0].weight,
        fresh.actor.network_body.policy_head.seq_layers[0].weight,
    )


def test_reuse_without_the_entropy_coefficient_starts_at_init_entcoef(tmp_path: Path) -> None:
    source, path = _source(tmp_path, updates=30)
    target = _target(path, reuse_entropy_coefficient=False, init_entcoef=0.7)
    assert not torch.equal(target._log_ent_coef.continuous, source._log_ent_coef.continuous)
    assert torch.exp(target._log_ent_coef.continuous).item() == pytest.approx(0.7)


def test_a_source_without_a_latent_value_network_is_refused_naming_the_module(
    tmp_path: Path,
) -> None:
    source = make_optimizer(SOURCE_SPEC, trainer_settings())
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    with pytest.raises(SourceCheckpointError, match="Optimizer:value_network"):
        _target(path)


def test_binding_phase_trains_only_the_encoders(tmp_path: Path) -> None:
    _, path = _source(tmp_path)
    target = _target(path, binding_warmup_steps=100, critic_warmup_steps=100)
    heads = [
        target.actor.network_body.policy_head,
        target.actor.action_model,
        target._critic.network_body.policy_head,
        target._critic.value_heads,
        target.q_network,
    ]
    before = [_snapshot(module) for module in heads]
    entropy_before = target._log_ent_coef.continuous.clone()
    encoder_before = target.actor.network_body.latent_layer.weight.clone()
    critic_encoder_before = target._critic.network_body.latent_layer.weight.clone()
    stats = {}
    for index in range(3):
        stats = target.update(make_batch(TARGET_SPEC, seed=index), 16)
    for snapshot, module in zip(before, heads, strict=True):
        assert not _changed(snapshot, module)
    assert torch.equal(target._log_ent_coef.continuous, entropy_before)
    assert not torch.equal(encoder_before, target.actor.network_body.latent_layer.weight)
    assert not torch.equal(critic_encoder_before, target._critic.network_body.latent_layer.weight)
    assert stats["Policy/Warm-up Phase"] == 0.0
    assert "Binding/Explained Latent Change" in stats
    # The Q losses are left out of the update, yet logged as measured (not the zero trained).
    assert stats["Losses/Q1 Loss"] > 0.0 and stats["Losses/Q2 Loss"] > 0.0


def test_binding_phase_logs_the_q_losses_as_measured_on_mlagents_update_path_too(
    tmp_path: Path,
) -> None:
    _, path = _source(tmp_path)
    target = _target(path, binding_warmup_steps=100, update_backend="mlagents")
    stats = target.update(make_batch(TARGET_SPEC), 16)
    assert stats["Policy/Warm-up Phase"] == 0.0
    assert stats["Losses/Q1 Loss"] > 0.0 and stats["Losses/Q2 Loss"] > 0.0


def test_critic_warmup_trains_the_critics_but_not_the_policy_head(tmp_path: Path) -> None:
    _, path = _source(tmp_path)
    target = _target(path, binding_warmup_steps=10, critic_warmup_steps=100)
    target.update_count.value = 20  # the updates of 20 steps (steps_per_update 1) made
    policy_head = [target.actor.network_body.policy_head, target.actor.action_model]
    before = [_snapshot(module) for module in policy_head]
    q_before = _snapshot(target.q_network)
    entropy_before = target._log_ent_coef.continuous.clone()
    stats = {}
    for index in range(3):
        stats = target.update(make_batch(TARGET_SPEC, seed=index), 16)
    for snapshot, module in zip(before, policy_head, strict=True):
        assert not _changed(snapshot, module)
    assert _changed(q_before, target.q_network)
    assert torch.equal(target._log_ent_coef.continuous, entropy_before)
    assert stats["Policy/Warm-up Phase"] == 1.0


def test_the_phases_count_updates_not_the_step_a_burst_of_updates_starts_at(
    tmp_path: Path,
) -> None:
    """ML-Agents makes a whole trajectory's updates at once, with the step already past it."""
    _, path = _source(tmp_path)
    target = _target(path, binding_warmup_steps=0, critic_warmup_steps=30, steps_per_update=10.0)
    target.policy.set_step(12000)
    phases = [
        target.update(make_batch(TARGET_SPEC, seed=i), 16)["Policy/Warm-up Phase"] for i in range(4)
    ]
    assert phases == [1.0, 1.0, 1.0, 2.0]


def test_after_the_warmups_everything_trains(tmp_path: Path) -> None:
    _, path = _source(tmp_path)
    target = _target(path, binding_warmup_steps=10, critic_warmup_steps=10)
    target.update_count.value = 20  # the updates of 20 steps (steps_per_update 1) made
    head_before = _snapshot(target.actor.network_body.policy_head)
    entropy_before = target._log_ent_coef.continuous.clone()
    stats = target.update(make_batch(TARGET_SPEC), 16)
    assert _changed(head_before, target.actor.network_body.policy_head)
    assert not torch.equal(target._log_ent_coef.continuous, entropy_before)
    assert stats["Policy/Warm-up Phase"] == 2.0


def test_transfer_reuse_without_warmups_is_sac_from_the_loaded_weights(tmp_path: Path) -> None:
    """No warm-up: the same update as a transfer run whose heads were set to the source's."""
    _, path = _source(tmp_path)
    reuse = _target(path)
    transfer = make_optimizer(
        TARGET_SPEC,
        trainer_settings(
            mode="transfer",
            transfer_from=str(path),
            regularize_critic=True,
            regularizer_weight=10.0,
        ),
        seed=1,
    )
    transfer.actor.load_state_dict(reuse.actor.state_dict())
    transfer._critic.load_state_dict(reuse._critic.state_dict())
    transfer.target_network.load_state_dict(reuse.target_network.state_dict())
    transfer.q_network.load_state_dict(reuse.q_network.state_dict())
    transfer._log_ent_coef.load_state_dict(reuse._log_ent_coef.state_dict())
    batch = make_batch(TARGET_SPEC)
    torch.manual_seed(5)  # the same action samples in both updates
    reuse.update(batch, 16)
    torch.manual_seed(5)
    transfer.update(batch, 16)
    for (key, mine), theirs in zip(
        reuse.actor.state_dict().items(), transfer.actor.state_dict().values(), strict=True
    ):
        assert torch.equal(mine, theirs), key


def test_learn_mode_saves_the_latent_statistics_that_moment_matching_reads(
    tmp_path: Path,
) -> None:
    _, path = _source(tmp_path)
    saved = torch.load(path, weights_only=True)
    assert saved[LATENT_STATISTICS_MODULE]["batches"].item() == 3
    target = _target(path, latent_moment_weight=1.0)
    mean, covariance = target.dynamics.source_moments
    assert mean.shape == (8,) and covariance.shape == (8, 8)
    stats = target.update(make_batch(TARGET_SPEC), 16)
    assert stats["Losses/Latent Moment Loss"] > 0


def test_moment_matching_needs_a_source_that_saved_its_statistics(tmp_path: Path) -> None:
    _, path = _source(tmp_path)
    saved = torch.load(path, weights_only=True)
    del saved[LATENT_STATISTICS_MODULE]
    torch.save(saved, path)
    with pytest.raises(SourceCheckpointError, match="latent statistics"):
        _target(path, latent_moment_weight=1.0)
    _target(path)  # without moment matching the old source is fine


def test_dqn_transfer_reuse_loads_the_q_head_into_both_networks(tmp_path: Path) -> None:
    spec = behavior_spec((4,), discrete_branches=(2,))
    source = make_dqn_optimizer(spec, dqn_settings())
    for index in range(3):
        source.update(make_batch(spec, seed=index), 16)
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    target_spec = behavior_spec((12,), discrete_branches=(2,))
    target = make_dqn_optimizer(
        target_spec,
        dqn_settings(mode="transfer_reuse", transfer_from=str(path), binding_warmup_steps=50),
        seed=1,
    )
    for network in (target.q_network, target.target_network):
        assert torch.equal(network.q_head.weight, source.q_network.q_head.weight)
    head_before = copy.deepcopy(target.q_network.q_head.state_dict())
    encoder_before = target.q_network.network_body.latent_layer.weight.clone()
    stats = target.update(make_batch(target_spec), 16)
    assert torch.equal(target.q_network.q_head.weight, head_before["weight"])
    assert not torch.equal(encoder_before, target.q_network.network_body.latent_layer.weight)
    assert stats["Policy/Binding Phase"] == 1.0
    target.update_count.value = 60
    target.update(make_batch(target_spec, seed=1), 16)
    assert not torch.equal(target.q_network.q_head.weight, head_before["weight"])


def test_kickstarting_keeps_the_policy_near_the_one_full_training_began_with(
    tmp_path: Path,
) -> None:
    _, path = _source(tmp_path)
    target = _target(path, critic_warmup_steps=2, kickstart_weight=1.0, kickstart_steps=100)
    for index in range(2):  # the critic warm-up: the teacher is not taken yet
        stats = target.update(make_batch(TARGET_SPEC, seed=index), 16)
        assert "Losses/Kickstart KL" not in stats
    actor_at_start = _snapshot(target.actor)
    stats = target.update(make_batch(TARGET_SPEC, seed=2), 16)
    teacher = target.kickstart_teacher.state_dict()
    assert all(torch.equal(teacher[key], value) for key, value in actor_at_start.items())
    assert stats["Losses/Kickstart KL"] == pytest.approx(0.0, abs=1e-6)
    assert stats["Policy/Kickstart Weight"] == pytest.approx(1.0)
    stats = target.update(make_batch(TARGET_SPEC, seed=3), 16)
    assert stats["Losses/Kickstart KL"] > 0  # the policy moved, the teacher did not
    assert all(torch.equal(target.kickstart_teacher.state_dict()[k], v) for k, v in teacher.items())
    assert KICKSTART_TEACHER_MODULE in target.get_modules()


def _dqn_source(tmp_path: Path) -> Path:
    spec = behavior_spec((4,), discrete_branches=(3,))
    source = make_dqn_optimizer(spec, dqn_settings())
    for index in range(3):
        source.update(make_batch(spec, seed=index), 16)
    return save_checkpoint(source, tmp_path / "src" / "Source", 100)


DQN_TARGET_SPEC = behavior_spec((12,), discrete_branches=(3,))


def _dqn_target(path: Path, **hyperparameters: object):
    settings = dqn_settings(mode="transfer_reuse", transfer_from=str(path), **hyperparameters)
    return make_dqn_optimizer(DQN_TARGET_SPEC, settings, seed=1)


def test_dqn_kickstarting_keeps_the_q_network_near_the_one_full_training_began_with(
    tmp_path: Path,
) -> None:
    target = _dqn_target(
        _dqn_source(tmp_path), binding_warmup_steps=2, kickstart_weight=1.0, kickstart_steps=100
    )
    for index in range(2):  # the binding warm-up: the teacher is not taken yet
        stats = target.update(make_batch(DQN_TARGET_SPEC, seed=index), 16)
        assert "Losses/Kickstart KL" not in stats
    q_network_at_start = _snapshot(target.q_network)
    stats = target.update(make_batch(DQN_TARGET_SPEC, seed=2), 16)
    teacher = _snapshot(target.kickstart_teacher)
    assert all(torch.equal(teacher[key], value) for key, value in q_network_at_start.items())
    assert stats["Losses/Kickstart KL"] == pytest.approx(0.0, abs=1e-6)
    assert stats["Policy/Kickstart Weight"] == pytest.approx(1.0)
    stats = target.update(make_batch(DQN_TARGET_SPEC, seed=3), 16)
    assert stats["Losses/Kickstart KL"] > 0  # the Q-network moved, the teacher did not
    assert _changed(teacher, target.kickstart_teacher) == set()
    assert not any(p.requires_grad for p in target.kickstart_teacher.parameters())
    assert target.get_modules()[KICKSTART_TEACHER_MODULE] is target.kickstart_teacher


def test_dqn_kickstarting_teacher_normalises_as_the_q_network_and_keeps_its_statistics(
    tmp_path: Path,
) -> None:
    # With BatchNorm (the authors' pixel encoder) the Q-network is updated in train mode:
    # the teacher must normalise with the batch's statistics too, or the KL is not 0 at the
    # update it is taken, and its own running statistics must stay as taken.
    from mlagents.trainers.settings import NetworkSettings
    from mlagents_envs.base_env import ActionSpec, BehaviorSpec
    from trainer_helpers import image_spec

    pixels = BehaviorSpec([image_spec(40, 40, 3)], ActionSpec.create_discrete((3,)))
    settings = dqn_settings(
        mode="transfer_reuse",
        transfer_from=str(_dqn_source(tmp_path)),
        pixel_encoder="paper",
        kickstart_weight=1.0,
        kickstart_steps=100,
    )
    settings.network_settings = NetworkSettings(hidden_units=16, num_layers=1, normalize=False)
    target = make_dqn_optimizer(pixels, settings, seed=1)
    assert target.q_network.network_body.uses_batch_norm
    stats = target.update(make_batch(pixels, seed=0), 16)
    assert stats["Losses/Kickstart KL"] == pytest.approx(0.0, abs=1e-6)
    teacher = _snapshot(target.kickstart_teacher)  # running means and counts included
    for index in range(1, 3):
        stats = target.update(make_batch(pixels, seed=index), 16)
    assert stats["Losses/Kickstart KL"] > 0
    assert _changed(teacher, target.kickstart_teacher) == set()
    assert not target.kickstart_teacher.training


def test_dqn_kickstarting_holds_the_action_ranking_that_td_learning_moves_away_from(
    tmp_path: Path,
) -> None:
    from mlagents_modelreg.method.kickstart import softened_q_kl

    path = _dqn_source(tmp_path)
    batches = [make_batch(DQN_TARGET_SPEC, seed=index) for index in range(30)]
    divergences = {}
    for weight in (0.0, 50.0):
        target = _dqn_target(path, kickstart_weight=weight, kickstart_steps=1000)
        start = copy.deepcopy(target.q_network).eval()
        for batch in batches:
            target.update(batch, 16)
        observations = [torch.as_tensor(np.stack(batches[0][ObsUtil.get_name_at(0)]))]
        with torch.no_grad():
            divergences[weight] = softened_q_kl(
                start.latent_and_q(observations)[1],
                target.q_network.latent_and_q(observations)[1],
                0.01,
            ).item()
    assert divergences[50.0] < 0.5 * divergences[0.0], divergences


def test_sac_kickstarting_teacher_normalises_as_the_actor_with_batch_norm(tmp_path: Path) -> None:
    from mlagents_envs.base_env import ActionSpec, BehaviorSpec
    from trainer_helpers import image_spec

    _, path = _source(tmp_path)
    pixels = BehaviorSpec([image_spec(40, 40, 3)], ActionSpec.create_continuous(2))
    settings = trainer_settings(
        mode="transfer_reuse",
        transfer_from=str(path),
        pixel_encoder="paper",
        kickstart_weight=1.0,
        kickstart_steps=100,
    )
    target = make_optimizer(pixels, settings, seed=1)
    assert target.actor.network_body.uses_batch_norm
    stats = target.update(make_batch(pixels, seed=0), 16)
    assert stats["Losses/Kickstart KL"] == pytest.approx(0.0, abs=1e-6)
    teacher = _snapshot(target.kickstart_teacher)
    stats = target.update(make_batch(pixels, seed=1), 16)
    assert _changed(teacher, target.kickstart_teacher) == set()


def test_kickstarting_is_refused_without_a_reused_policy_or_a_schedule() -> None:
    from mlagents.trainers.exception import TrainerConfigError

    with pytest.raises(TrainerConfigError, match="kickstart_weight: expected 0 in mode 'single'"):
        trainer_settings(mode="single", kickstart_weight=1.0, kickstart_steps=10)
    with pytest.raises(TrainerConfigError, match="kickstart_weight: expected 0 in mode 'transfer'"):
        dqn_settings(mode="transfer", transfer_from="src", kickstart_weight=1.0, kickstart_steps=9)
    with pytest.raises(TrainerConfigError, match="kickstart_temperature: expected a finite number"):
        dqn_settings(kickstart_temperature=0.0)
    with pytest.raises(TrainerConfigError, match="kickstart_steps: expected an integer >= 1"):
        trainer_settings(mode="transfer_reuse", transfer_from="src", kickstart_weight=1.0)


def _divergence_moves_only_the_new_latent(divergence, latent_size: int) -> None:
    """Zero on equal latents; gradients into the new latent, none into the source's."""
    source_latent = torch.nn.functional.normalize(torch.randn(16, latent_size), dim=1)
    assert divergence(source_latent.clone(), source_latent).item() == pytest.approx(0, abs=1e-6)
    latent = torch.nn.functional.normalize(torch.randn(16, latent_size), dim=1)
    latent.requires_grad_(True)
    source_latent.requires_grad_(True)
    value = divergence(latent, source_latent)
    assert value.item() > 0
    value.backward()
    assert latent.grad is not None and latent.grad.abs().sum() > 0
    assert source_latent.grad is None


def test_sac_distillation_compares_the_loaded_policy_on_both_latents(tmp_path: Path) -> None:
    _, path = _source(tmp_path)
    settings = trainer_settings(
        mode="time_aligned_reuse",
        transfer_from=str(path),
        alignment_data="pairs.npz",
        alignment_head_weight=1.0,
        regularize_critic=True,
    )
    target = make_optimizer(TARGET_SPEC, settings, seed=1)
    _divergence_moves_only_the_new_latent(
        target.alignment_head_divergence, target.hyperparameters.latent_size
    )


def test_dqn_distillation_compares_the_loaded_q_head_on_both_latents(tmp_path: Path) -> None:
    spec = behavior_spec((4,), discrete_branches=(3,))
    source = make_dqn_optimizer(spec, dqn_settings())
    source.update(make_batch(spec, seed=0), 16)
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    settings = dqn_settings(
        mode="time_aligned_reuse",
        transfer_from=str(path),
        alignment_data="pairs.npz",
        alignment_head_weight=1.0,
        alignment_head_temperature=0.5,
    )
    target = make_dqn_optimizer(behavior_spec((12,), discrete_branches=(3,)), settings, seed=1)
    assert torch.equal(target.q_network.q_head.weight, source.q_network.q_head.weight)
    _divergence_moves_only_the_new_latent(
        target.alignment_head_divergence, target.hyperparameters.latent_size
    )
    size = target.hyperparameters.latent_size
    latent = torch.nn.functional.normalize(torch.randn(8, size))
    source_latent = torch.nn.functional.normalize(torch.randn(8, size))
    # The temperature is the one configured: a hotter softmax gives a smaller divergence.
    at_half = target.alignment_head_divergence(latent, source_latent).item()
    target.hyperparameters.alignment_head_temperature = 5.0
    assert target.alignment_head_divergence(latent, source_latent).item() < at_half


def test_a_source_v_without_a_latent_is_refused_even_where_the_head_shapes_match(
    tmp_path: Path,
) -> None:
    """An identity head leaves only V's value heads, whose input (latent 16) matches the
    hidden size (16) of a V without a latent: the shapes alone would load it."""
    settings = trainer_settings(latent_size=16, policy_head_layers=0)
    source = make_optimizer(SOURCE_SPEC, settings, seed=0)
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    with pytest.raises(
        SourceCheckpointError, match=r"'Optimizer:value_network'.*regularize_critic"
    ):
        _target(path, latent_size=16, policy_head_layers=0)


def _batch_observations(batch, count: int) -> list[torch.Tensor]:
    return [torch.as_tensor(np.stack(batch[ObsUtil.get_name_at(i)])) for i in range(count)]


def _move_away(module: torch.nn.Module) -> None:
    """Moves every weight a little, as many updates would, so the two KLs differ clearly."""
    generator = torch.Generator().manual_seed(7)
    with torch.no_grad():
        for parameter in module.parameters():
            parameter.add_(0.2 * torch.randn(parameter.shape, generator=generator))


def test_sac_kickstarting_takes_the_kl_from_the_teacher_to_the_policy_not_back(
    tmp_path: Path,
) -> None:
    # KL(teacher || policy) penalises the policy for leaving out what the teacher does; the
    # reverse would let it settle on one of the teacher's modes. Logged before the step.
    _, path = _source(tmp_path)
    target = _target(path, kickstart_weight=1.0, kickstart_steps=100)
    target.update(make_batch(TARGET_SPEC, seed=0), 16)  # takes the teacher
    _move_away(target.actor)
    batch = make_batch(TARGET_SPEC, seed=3)
    observations = _batch_observations(batch, len(TARGET_SPEC.observation_specs))
    with torch.no_grad():
        distributions = []
        for actor in (target.kickstart_teacher, target.actor):
            encoding, _ = actor.network_body(observations)
            gaussian = actor.action_model._continuous_distribution(encoding)
            distributions.append(torch.distributions.Normal(gaussian.mean, gaussian.std))
    kl = torch.distributions.kl_divergence
    forward = kl(*distributions).sum(-1).mean().item()
    backward = kl(*reversed(distributions)).sum(-1).mean().item()
    assert abs(forward - backward) > 0.05 * forward  # the test can tell the two apart
    stats = target.update(batch, 16)
    assert stats["Losses/Kickstart KL"] == pytest.approx(forward, rel=1e-4)


def test_dqn_kickstarting_takes_the_kl_from_the_teacher_to_the_q_network_not_back(
    tmp_path: Path,
) -> None:
    target = _dqn_target(
        _dqn_source(tmp_path), kickstart_weight=1.0, kickstart_steps=100, kickstart_temperature=0.5
    )
    target.update(make_batch(DQN_TARGET_SPEC, seed=0), 16)  # takes the teacher
    _move_away(target.q_network)
    batch = make_batch(DQN_TARGET_SPEC, seed=3)
    observations = _batch_observations(batch, 1)
    with torch.no_grad():
        teacher_q, student_q = (
            network.latent_and_q(observations)[1]
            for network in (target.kickstart_teacher, target.q_network)
        )
    softened = [torch.distributions.Categorical(logits=q / 0.5) for q in (teacher_q, student_q)]
    kl = torch.distributions.kl_divergence
    forward, backward = kl(*softened).mean().item(), kl(*reversed(softened)).mean().item()
    assert abs(forward - backward) > 0.05 * forward
    stats = target.update(batch, 16)
    assert stats["Losses/Kickstart KL"] == pytest.approx(forward, rel=1e-4)

"""Mode inherit: the source's whole agent widened to an observation that holds the old inputs."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import numpy as np
import pytest
import torch
from mlagents.trainers.exception import TrainerConfigError
from mlagents.trainers.settings import NetworkSettings
from mlagents.trainers.torch_entities.action_log_probs import LogProbsTuple
from mlagents.trainers.trajectory import AgentExperience, ObsUtil, Trajectory
from mlagents_envs.base_env import ActionTuple
from trainer_helpers import (
    behavior_spec,
    dqn_settings,
    make_batch,
    make_dqn_optimizer,
    make_optimizer,
    save_checkpoint,
    trainer_settings,
)

from mlagents_modelreg.trainers.checkpoint import SourceCheckpointError
from mlagents_modelreg.trainers.inherit import InputMap, new_first_layer_columns, parse_input_maps
from mlagents_modelreg.trainers.new_input_rate import NewInputRate
from mlagents_modelreg.trainers.new_input_statistics import (
    ObservedNewInputs,
    _RunningMoments,
    new_columns,
    vector_normalizers,
)

SOURCE_SPEC = behavior_spec((8,))
# The source's 8 inputs sit at columns 3-10 of the first observation; a new sensor beside.
TARGET_SPEC = behavior_spec((12, 5))
MAPS = [{"observation": 0, "start": 3, "size": 8}]


def _normalizing(settings, normalize: bool = True):
    settings.network_settings = NetworkSettings(hidden_units=16, num_layers=2, normalize=normalize)
    return settings


def _sac_source(tmp_path: Path, *, normalize: bool = True, **hyperparameters: object) -> Path:
    settings = _normalizing(trainer_settings(regularize_critic=True, **hyperparameters), normalize)
    source = make_optimizer(SOURCE_SPEC, settings)
    for index in range(3):
        batch = make_batch(SOURCE_SPEC, seed=index)
        source.policy.actor.update_normalization(batch)
        source.update(batch, 16)
    with torch.no_grad():
        source._log_ent_coef.continuous.fill_(-1.5)  # a tuned alpha, not init_entcoef's
    return save_checkpoint(source, tmp_path / "src" / "Source", 100), source


def _sac_target(
    path: Path, *, normalize: bool = True, maps=None, spec=TARGET_SPEC, **hyperparameters: object
):
    settings = trainer_settings(
        mode="inherit",
        transfer_from=str(path),
        regularize_critic=True,
        inherited_inputs=MAPS if maps is None else maps,
        **hyperparameters,
    )
    return make_optimizer(spec, _normalizing(settings, normalize), seed=1)


def _paired_observations(count: int = 32) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """Source observations and target observations that hold them at columns 3-10."""
    generator = torch.Generator().manual_seed(3)
    old = torch.randn(count, 8, generator=generator) * 2 + 1
    new = torch.randn(count, 12, generator=generator) * 5
    new[:, 3:11] = old
    return [old], [new, torch.randn(count, 5, generator=generator) * 5]


def test_the_entries_are_read_with_defaults_and_bad_ones_are_named() -> None:
    assert parse_input_maps([{"size": 17}]) == (InputMap(0, 0, 0, 17),)
    assert parse_input_maps([{"observation": 1, "start": 2, "source_start": 4, "size": 3}]) == (
        InputMap(1, 2, 4, 3),
    )
    for value, message in [
        ([], "expected a non-empty list"),
        ({"size": 3}, "expected a non-empty list"),
        ([{"start": 1}], "entry 0: expected a mapping with a size"),
        ([{"size": 3, "colums": 2}], r"entry 0: expected keys among .*, got \['colums'\]"),
        ([{"size": 0}], "entry 0: size: expected an integer >= 1, got 0"),
        ([{"size": 2}, {"size": 2, "start": -1}], "entry 1: start: expected an integer >= 0"),
        ([{"size": 2, "start": True}], "start: expected an integer >= 0, got True"),
        ([{"size": 4}, {"size": 4, "start": 2, "source_start": 8}], "each column once"),
        ([{"size": 4}, {"size": 4, "observation": 1, "source_start": 3}], "each column once"),
    ]:
        with pytest.raises(ValueError, match=message):
            parse_input_maps(value)


def test_the_settings_want_the_entries_in_mode_inherit_and_only_there() -> None:
    with pytest.raises(TrainerConfigError, match="inherited_inputs: expected where this run's"):
        trainer_settings(mode="inherit", transfer_from="src")
    with pytest.raises(TrainerConfigError, match="inherited_inputs: expected none in mode 'tra"):
        trainer_settings(mode="transfer", transfer_from="src", inherited_inputs=[{"size": 2}])
    with pytest.raises(TrainerConfigError, match="inherited_inputs: entry 0: size: expected an"):
        dqn_settings(mode="inherit", transfer_from="src", inherited_inputs=[{"size": "8"}])
    with pytest.raises(TrainerConfigError, match="transfer_from: expected a source checkpoint"):
        trainer_settings(mode="inherit", inherited_inputs=[{"size": 2}])
    settings = dqn_settings(mode="inherit", transfer_from="src", inherited_inputs=[{"size": 2}])
    assert settings.hyperparameters.input_maps == (InputMap(0, 0, 0, 2),)


def test_sac_starts_with_the_sources_policy_critics_and_alpha_on_the_old_inputs(
    tmp_path: Path,
) -> None:
    path, source = _sac_source(tmp_path)
    target = _sac_target(path)
    old, new = _paired_observations()
    actions = torch.rand(len(old[0]), 2) * 2 - 1
    source.policy.actor.eval(), target.policy.actor.eval()
    with torch.no_grad():
        for network, observations in ((source, old), (target, new)):
            encoding, _ = network.policy.actor.network_body(observations)
            gaussian = network.policy.actor.action_model._continuous_distribution(encoding)
            network.outputs = [gaussian.mean, gaussian.std]
            for critic in (network.q_network.q1_network, network.q_network.q2_network):
                network.outputs.append(critic(observations, actions=actions)[0]["extrinsic"])
            for critic in (network._critic, network.target_network):
                network.outputs.append(critic(observations)[0]["extrinsic"])
    for expected, got in zip(source.outputs, target.outputs, strict=True):
        torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-5)
    assert target._log_ent_coef.continuous.item() == pytest.approx(-1.5)
    with torch.no_grad():  # the frozen model regularises the source's own latents
        torch.testing.assert_close(
            target.policy.actor.encode(new), source.policy.actor.encode(old), rtol=1e-5, atol=1e-5
        )


def test_the_new_inputs_start_at_weight_zero_and_learn(tmp_path: Path) -> None:
    path, _ = _sac_source(tmp_path)
    target = _sac_target(path)
    first = target.policy.actor.network_body._body_endoder.seq_layers[0].weight
    new_columns = [*range(0, 3), *range(11, 17)]  # observation 0's others, then observation 1
    assert torch.count_nonzero(first[:, new_columns]) == 0
    assert torch.count_nonzero(first[:, 3:11]) > 0
    target.update(make_batch(TARGET_SPEC, seed=5), 16)
    assert torch.count_nonzero(first[:, new_columns]) > 0


def test_the_old_inputs_keep_the_sources_statistics_and_the_new_start_at_unit_variance(
    tmp_path: Path,
) -> None:
    path, source = _sac_source(tmp_path)
    target = _sac_target(path)
    own = target.policy.actor.network_body.observation_encoder.processors[0].normalizer
    theirs = source.policy.actor.network_body.observation_encoder.processors[0].normalizer
    steps = theirs.normalization_steps.item()
    assert own.normalization_steps.item() == steps
    torch.testing.assert_close(own.running_mean[3:11], theirs.running_mean)
    torch.testing.assert_close(own.running_variance[3:11], theirs.running_variance)
    assert torch.equal(own.running_mean[:3], torch.zeros(3))
    torch.testing.assert_close(own.running_variance[:3], torch.full((3,), float(steps)))
    second = target.policy.actor.network_body.observation_encoder.processors[1].normalizer
    assert second.normalization_steps.item() == 1  # a sensor the source never had: its own


def test_dqn_starts_with_the_sources_q_values_on_the_old_inputs(tmp_path: Path) -> None:
    spec = behavior_spec((8,), discrete_branches=(3,))
    source = make_dqn_optimizer(spec, dqn_settings())
    for index in range(3):
        source.update(make_batch(spec, seed=index), 16)
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    target_spec = behavior_spec((12, 5), discrete_branches=(3,))
    target = make_dqn_optimizer(
        target_spec,
        dqn_settings(mode="inherit", transfer_from=str(path), inherited_inputs=MAPS),
        seed=1,
    )
    old, new = _paired_observations()
    with torch.no_grad():
        expected = source.q_network.q_values(old)
        torch.testing.assert_close(target.q_network.q_values(new), expected, rtol=1e-5, atol=1e-5)
        torch.testing.assert_close(
            target.target_network.q_values(new), expected, rtol=1e-5, atol=1e-5
        )
    batch = make_batch(target_spec, seed=4)
    target.update(batch, 16)
    observations = [torch.as_tensor(np.stack(batch[ObsUtil.get_name_at(i)])) for i in range(2)]
    assert target.q_network.q_values(observations).shape == (16, 3)


def test_what_does_not_fit_is_refused_naming_the_source_and_the_entry(tmp_path: Path) -> None:
    path, _ = _sac_source(tmp_path)
    with pytest.raises(SourceCheckpointError, match=r"within the source's 8, got up to 9"):
        _sac_target(path, maps=[{"start": 3, "source_start": 1, "size": 8}])
    with pytest.raises(SourceCheckpointError, match=r"within the observation's 12, got up to 13"):
        _sac_target(path, maps=[{"start": 5, "size": 8}])
    with pytest.raises(SourceCheckpointError, match=r"an observation below 2, this run's count"):
        _sac_target(path, maps=[{"observation": 2, "size": 8}])
    with pytest.raises(
        SourceCheckpointError, match=r"network_settings\.normalize alike, got it off here"
    ):
        _sac_target(path, normalize=False)
    with pytest.raises(SourceCheckpointError, match=re.escape(str(path))) as refused:
        _sac_target(path, latent_q_networks=True)  # the source's Q networks have no latent
    assert "q1_network.network_body.latent_layer.weight missing in the source" in str(refused.value)


def test_a_source_without_its_critics_is_refused_unless_they_are_learned_anew(
    tmp_path: Path,
) -> None:
    path, source = _sac_source(tmp_path)
    saved = torch.load(path, weights_only=True)
    slim = tmp_path / "slim" / "checkpoint.pt"  # as sources kept before their critics were
    slim.parent.mkdir()
    torch.save({k: saved[k] for k in ("Optimizer:latent_dynamics", "Policy")}, slim)
    with pytest.raises(SourceCheckpointError, match="expected module 'Optimizer:q_network'"):
        _sac_target(slim)
    target = _sac_target(
        slim, inherit_critics=False, critic_warmup_steps=2, kickstart_weight=1.0, kickstart_steps=9
    )
    old, new = _paired_observations()
    actions = torch.zeros(len(old[0]), 2)
    with torch.no_grad():
        torch.testing.assert_close(
            target.policy.actor.encode(new), source.policy.actor.encode(old), rtol=1e-5, atol=1e-5
        )
        theirs = source.q_network.q1_network(old, actions=actions)[0]["extrinsic"]
        ours = target.q_network.q1_network(new, actions=actions)[0]["extrinsic"]
    assert not torch.allclose(ours, theirs)  # new critics
    assert target.kickstart_teacher is not None


def test_inherit_critics_is_a_key_of_mode_inherit_only() -> None:
    with pytest.raises(
        TrainerConfigError, match=r"inherit_critics: expected true in mode 'transfer', .*got false"
    ):
        trainer_settings(mode="transfer", transfer_from="src", inherit_critics=False)
    settings = trainer_settings(
        mode="inherit",
        transfer_from="src",
        inherited_inputs=[{"size": 2}],
        kickstart_weight=1.0,
        kickstart_steps=10,
        critic_warmup_steps=5,
    )
    assert settings.hyperparameters.inherit_critics


def _actor_snapshot(target) -> dict[str, torch.Tensor]:
    return {key: value.clone() for key, value in target.policy.actor.state_dict().items()}


def _actor_changes(target, before: dict[str, torch.Tensor]) -> set[str]:
    return {
        key
        for key, value in target.policy.actor.state_dict().items()
        if not torch.equal(value, before[key])
    }


@pytest.mark.parametrize("backend", ["fast", "mlagents"])
def test_a_warmup_that_holds_the_actor_moves_no_actor_weight_but_the_critics(
    tmp_path: Path, backend: str
) -> None:
    path, _ = _sac_source(tmp_path)
    target = _sac_target(
        path, critic_warmup_steps=100, critic_warmup_holds_actor=True, update_backend=backend
    )
    actor_before = _actor_snapshot(target)
    q_before = {k: v.clone() for k, v in target.q_network.state_dict().items()}
    stats = {}
    for index in range(3):
        stats = target.update(make_batch(TARGET_SPEC, seed=index), 16)
    assert stats["Policy/Warm-up Phase"] == 1.0
    assert not _actor_changes(target, actor_before)
    assert target.policy_optimizer.state_dict()["state"] == {}  # Adam took no step either
    assert any(not torch.equal(v, q_before[k]) for k, v in target.q_network.state_dict().items())
    # Logged as measured, not as the nothing trained.
    assert stats["Losses/Policy Loss"] != 0.0
    # Once the warm-up is over the actor learns, from a fresh Adam.
    target.update_count.value = 100
    target.update(make_batch(TARGET_SPEC, seed=9), 16)
    assert any(key.startswith("network_body.") for key in _actor_changes(target, actor_before))


def test_without_holding_the_actor_the_warmup_moves_its_encoder_only(tmp_path: Path) -> None:
    path, _ = _sac_source(tmp_path)
    target = _sac_target(path, critic_warmup_steps=100)
    actor_before = _actor_snapshot(target)
    for index in range(3):
        target.update(make_batch(TARGET_SPEC, seed=index), 16)
    changed = _actor_changes(target, actor_before)
    assert changed and all(not key.startswith("action_model.") for key in changed)
    assert not any(".policy_head." in key for key in changed)


def test_holding_the_actor_needs_a_critic_warmup() -> None:
    with pytest.raises(
        TrainerConfigError,
        match=r"critic_warmup_holds_actor: expected false where critic_warmup_steps is 0 .*true",
    ):
        trainer_settings(
            mode="inherit",
            transfer_from="src",
            inherited_inputs=[{"size": 2}],
            critic_warmup_holds_actor=True,
        )
    with pytest.raises(TrainerConfigError, match=r"critic_warmup_holds_actor: expected true or"):
        trainer_settings(critic_warmup_holds_actor="yes")


def test_the_new_first_layer_columns_are_those_no_entry_fills(tmp_path: Path) -> None:
    path, _ = _sac_source(tmp_path)
    target = _sac_target(path)
    new = [*range(0, 3), *range(11, 17)]  # observation 0's others, then all of observation 1
    actor = new_first_layer_columns(target.policy.actor, parse_input_maps(MAPS))
    assert list(actor) == ["network_body._body_endoder.seq_layers.0.weight"]
    (mask,) = actor.values()
    assert torch.nonzero(mask).flatten().tolist() == new
    critics = new_first_layer_columns(target.q_network, parse_input_maps(MAPS))
    assert len(critics) == 2  # Q1 and Q2; their action's 2 columns after are the source's
    for mask in critics.values():
        assert len(mask) == 19 and torch.nonzero(mask).flatten().tolist() == new


def _first_layers(network: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {
        name: value.detach().clone()
        for name, value in network.named_parameters()
        if name.endswith("_body_endoder.seq_layers.0.weight")
    }


@pytest.mark.parametrize("backend", ["fast", "mlagents"])
def test_a_learning_rate_scale_scales_each_update_of_the_new_columns_only(
    tmp_path: Path, backend: str
) -> None:
    path, _ = _sac_source(tmp_path)
    changes = []
    for scale in (1.0, 0.1):
        target = _sac_target(path, new_input_learning_rate_scale=scale, update_backend=backend)
        networks = (target.policy.actor, target.q_network, target._critic)
        before = [_first_layers(network) for network in networks]
        torch.manual_seed(0)
        target.update(make_batch(TARGET_SPEC, seed=5), 16)
        changes.append(
            [
                {name: value - start[name] for name, value in _first_layers(network).items()}
                for network, start in zip(networks, before, strict=True)
            ]
        )
    new = [*range(0, 3), *range(11, 17)]
    old = list(range(3, 11))
    for full, scaled in zip(*changes, strict=True):
        for name, change in full.items():
            assert torch.count_nonzero(change[:, new]) > 0, name
            torch.testing.assert_close(scaled[name][:, new], 0.1 * change[:, new])
            torch.testing.assert_close(scaled[name][:, old], change[:, old])


def test_dqn_scales_the_updates_of_its_new_columns(tmp_path: Path) -> None:
    spec = behavior_spec((8,), discrete_branches=(3,))
    source = make_dqn_optimizer(spec, dqn_settings())
    source.update(make_batch(spec, seed=0), 16)
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    target_spec = behavior_spec((12, 5), discrete_branches=(3,))
    changes = []
    for scale in (1.0, 0.25):
        target = make_dqn_optimizer(
            target_spec,
            dqn_settings(
                mode="inherit",
                transfer_from=str(path),
                inherited_inputs=MAPS,
                new_input_learning_rate_scale=scale,
            ),
            seed=1,
        )
        before = _first_layers(target.q_network)
        target.update(make_batch(target_spec, seed=4), 16)
        changes.append({k: v - before[k] for k, v in _first_layers(target.q_network).items()})
    (name,) = changes[0]
    new, old = [*range(0, 3), *range(11, 17)], list(range(3, 11))
    assert torch.count_nonzero(changes[0][name][:, new]) > 0
    torch.testing.assert_close(changes[1][name][:, new], 0.25 * changes[0][name][:, new])
    torch.testing.assert_close(changes[1][name][:, old], changes[0][name][:, old])


def test_the_learning_rate_scale_is_a_key_of_inherit_in_0_to_1() -> None:
    with pytest.raises(
        TrainerConfigError,
        match=r"new_input_learning_rate_scale: expected 1.0 in mode 'transfer', .*got 0.5",
    ):
        trainer_settings(mode="transfer", transfer_from="src", new_input_learning_rate_scale=0.5)
    for bad in (0, 1.5, float("nan")):
        with pytest.raises(
            TrainerConfigError,
            match=r"new_input_learning_rate_scale: expected a number in \(0, 1\], got",
        ):
            trainer_settings(
                mode="inherit",
                transfer_from="src",
                inherited_inputs=[{"size": 2}],
                new_input_learning_rate_scale=bad,
            )
    with pytest.raises(ValueError, match=r"scale: expected a number in \(0, 1\], got 0"):
        NewInputRate([], [], 0)


def test_a_camera_added_beside_the_old_inputs_starts_silent(tmp_path: Path) -> None:
    from mlagents_envs.base_env import ActionSpec, BehaviorSpec
    from trainer_helpers import image_spec

    path, source = _sac_source(tmp_path)
    vector = behavior_spec((8,)).observation_specs[0]
    spec = BehaviorSpec([vector, image_spec(20, 20, 1)], ActionSpec.create_continuous(2))
    target = _sac_target(path, maps=[{"size": 8}], spec=spec)
    old, _ = _paired_observations()
    camera = torch.rand(len(old[0]), 1, 20, 20)
    with torch.no_grad():
        torch.testing.assert_close(
            target.policy.actor.encode([old[0], camera]),
            source.policy.actor.encode(old),
            rtol=1e-5,
            atol=1e-5,
        )


def _outputs(optimizer, observations: list[torch.Tensor], actions: torch.Tensor) -> list:
    actor = optimizer.policy.actor.eval()
    with torch.no_grad():
        encoding, _ = actor.network_body(observations)
        gaussian = actor.action_model._continuous_distribution(encoding)
        outputs = [gaussian.mean, gaussian.std]
        for critic in (optimizer.q_network.q1_network, optimizer.q_network.q2_network):
            outputs.append(critic(observations, actions=actions)[0]["extrinsic"])
        for critic in (optimizer._critic, optimizer.target_network):
            outputs.append(critic(observations)[0]["extrinsic"])
    return outputs


def test_entries_on_two_observations_that_drop_source_inputs_compute_the_sources_outputs(
    tmp_path: Path,
) -> None:
    # 3DBallHard's mapping: the newest frame's position delta (observation 0, columns 24-26)
    # and rotation (observation 1, columns 16-17) are the source's columns 2-4 and 0-1; the
    # velocity (5-7) has no column, so the source is compared with it at its running mean.
    path, source = _sac_source(tmp_path)
    maps = [
        {"observation": 0, "start": 24, "source_start": 2, "size": 3},
        {"observation": 1, "start": 16, "source_start": 0, "size": 2},
    ]
    target = _sac_target(path, maps=maps, spec=behavior_spec((27, 18)))
    generator = torch.Generator().manual_seed(5)
    old = torch.randn(32, 8, generator=generator) * 2
    normalizer = source.policy.actor.network_body.observation_encoder.processors[0].normalizer
    old[:, 5:8] = normalizer.running_mean[5:8]
    positions, rotations = (
        torch.randn(32, 27, generator=generator),
        torch.randn(32, 18, generator=generator),
    )
    positions[:, 24:27], rotations[:, 16:18] = old[:, 2:5], old[:, 0:2]
    actions = torch.rand(32, 2, generator=generator) * 2 - 1
    expected = _outputs(source, [old], actions)
    got = _outputs(target, [positions, rotations], actions)
    for theirs, ours in zip(expected, got, strict=True):
        torch.testing.assert_close(ours, theirs, rtol=1e-5, atol=1e-5)


def test_observations_that_are_not_vectors_are_refused(tmp_path: Path) -> None:
    from mlagents_envs.base_env import ActionSpec, BehaviorSpec
    from trainer_helpers import image_spec

    vector = behavior_spec((8,)).observation_specs[0]
    with_camera = BehaviorSpec([vector, image_spec(20, 20, 1)], ActionSpec.create_continuous(2))
    path, _ = _sac_source(tmp_path)
    settings = trainer_settings(
        mode="inherit",
        transfer_from=str(path),
        regularize_critic=True,
        inherited_inputs=[{"observation": 1, "size": 8}],
    )
    with pytest.raises(
        SourceCheckpointError, match=r"observation 1 .*expected a vector observation"
    ):
        make_optimizer(with_camera, _normalizing(settings), seed=1)
    camera_source = make_optimizer(
        with_camera, _normalizing(trainer_settings(regularize_critic=True))
    )
    camera_path = save_checkpoint(camera_source, tmp_path / "camera" / "Source", 10)
    with pytest.raises(SourceCheckpointError, match="expected a source whose observations are all"):
        _sac_target(camera_path, maps=[{"start": 3, "size": 8}])


def test_the_new_columns_are_those_of_inherited_observations_that_no_entry_gives() -> None:
    masks = new_columns([12, 5], parse_input_maps(MAPS))
    assert list(masks) == [0]  # observation 1 has no entry: ML-Agents' own count, not here
    assert masks[0].tolist() == [True] * 3 + [False] * 8 + [True]
    assert new_columns([8], parse_input_maps([{"size": 8}])) == {}


def test_the_running_moments_of_batches_are_those_of_all_their_rows() -> None:
    rows = np.random.default_rng(0).normal(3.0, [0.01, 2.0], size=(50, 2))
    moments = _RunningMoments(2)
    for batch in (rows[:1], rows[1:20], rows[20:20], rows[20:]):
        moments.add(batch)
    assert moments.count == 50
    np.testing.assert_allclose(moments.mean, rows.mean(axis=0))
    np.testing.assert_allclose(moments.variance, rows.var(axis=0))


def _normalizers_of(optimizer, observation: int) -> list:
    modules = [optimizer.policy.actor, *optimizer.get_modules().values()]
    networks = [module for module in modules if isinstance(module, torch.nn.Module)]
    return [n for index, n in vector_normalizers(networks) if index == observation]


def test_observed_statistics_go_into_every_normaliser_and_change_no_output(
    tmp_path: Path,
) -> None:
    path, _ = _sac_source(tmp_path)
    target = _sac_target(path)
    first, second = _normalizers_of(target, 0), _normalizers_of(target, 1)
    assert len(first) == 5  # the actor, Q1, Q2, V, target V
    before = [(n.running_mean.clone(), n.running_variance.clone()) for n in first + second]
    _, observations = _paired_observations()
    actions = torch.rand(len(observations[0]), 2) * 2 - 1
    target.policy.actor.eval()
    outputs = _outputs(target, observations, actions)
    generator = np.random.default_rng(1)
    seen = generator.normal(5.0, 0.01, size=(40, 12))  # far from the prior's mean 0, sd 1
    observed = ObservedNewInputs(
        [target.policy.actor, target.q_network, target._critic, target.target_network],
        new_columns([12, 5], parse_input_maps(MAPS)),
        steps=100,
    )
    observed.observe([seen[:10], generator.normal(size=(10, 5))])
    observed.observe([seen[10:], generator.normal(size=(30, 5))])
    new = [*range(3), 11]
    for normalizer, (mean, variance) in zip(first, before[: len(first)], strict=True):
        count = float(normalizer.normalization_steps)
        assert count == 49  # the source's (three batches of 16 and ML-Agents' 1), not 40
        np.testing.assert_allclose(normalizer.running_mean[new], seen[:, new].mean(axis=0), 1e-5)
        np.testing.assert_allclose(
            normalizer.running_variance[new] / count, seen[:, new].var(axis=0), 1e-4
        )
        torch.testing.assert_close(normalizer.running_mean[3:11], mean[3:11])
        torch.testing.assert_close(normalizer.running_variance[3:11], variance[3:11])
    for normalizer, (mean, variance) in zip(second, before[len(first) :], strict=True):
        torch.testing.assert_close(normalizer.running_mean, mean)
        torch.testing.assert_close(normalizer.running_variance, variance)
    for expected, got in zip(outputs, _outputs(target, observations, actions), strict=True):
        torch.testing.assert_close(got, expected)  # the new columns' weights are 0


def test_a_column_the_first_steps_hold_constant_keeps_the_priors_variance(
    tmp_path: Path,
) -> None:
    path, _ = _sac_source(tmp_path)
    target = _sac_target(path)
    seen = np.random.default_rng(4).normal(size=(20, 12))
    seen[:, 0] = 0.25  # a contact force that the first steps never see, say
    observed = ObservedNewInputs(
        [target.policy.actor], new_columns([12, 5], parse_input_maps(MAPS)), steps=100
    )
    observed.observe([seen, np.zeros((20, 5))])
    normalizer = target.policy.actor.network_body.observation_encoder.processors[0].normalizer
    count = float(normalizer.normalization_steps)
    assert float(normalizer.running_mean[0]) == pytest.approx(0.25)
    assert float(normalizer.running_variance[0]) / count == pytest.approx(1.0)
    assert float(normalizer.running_variance[1]) / count == pytest.approx(seen[:, 1].var())


def test_the_key_is_one_of_mode_inherit_and_counts_steps() -> None:
    with pytest.raises(TrainerConfigError, match="new_input_statistics_steps: expected 0 in mode"):
        trainer_settings(mode="transfer", transfer_from="src", new_input_statistics_steps=10)
    with pytest.raises(
        TrainerConfigError, match="new_input_statistics_steps: expected an integer >= 0, got -1"
    ):
        dqn_settings(
            mode="inherit",
            transfer_from="src",
            inherited_inputs=MAPS,
            new_input_statistics_steps=-1,
        )


def _trajectory(observations: list[np.ndarray], action_size: int = 2) -> Trajectory:
    steps = [
        AgentExperience(
            obs=[observation[row].astype(np.float32) for observation in observations],
            reward=0.0,
            done=False,
            action=ActionTuple(continuous=np.zeros(action_size, dtype=np.float32)),
            action_probs=LogProbsTuple(continuous=np.zeros(action_size, dtype=np.float32)),
            action_mask=None,
            prev_action=np.zeros(action_size, dtype=np.float32),
            interrupted=False,
            memory=None,
            group_status=[],
            group_reward=0.0,
        )
        for row in range(len(observations[0]))
    ]
    return Trajectory(
        steps=steps,
        next_obs=[observation[-1].astype(np.float32) for observation in observations],
        next_group_obs=[],
        agent_id="agent",
        behavior_id="B",
    )


def _inherit_trainer(
    folder: Path,
    path: Path,
    *,
    load: bool = False,
    dqn: bool = False,
    normalize: bool = True,
    **hyperparameters,
):
    from mlagents.plugins.trainer_type import register_trainer_plugins
    from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers

    from mlagents_modelreg.trainers.dqn.trainer import DQNModelRegTrainer
    from mlagents_modelreg.trainers.sac.trainer import SACModelRegTrainer

    register_trainer_plugins()
    common = {"mode": "inherit", "transfer_from": str(path), "inherited_inputs": MAPS}
    common.update(buffer_init_steps=50, batch_size=8, **hyperparameters)
    if dqn:
        settings = _normalizing(dqn_settings(**common), normalize)
        trainer_class, spec = DQNModelRegTrainer, behavior_spec((12, 5), discrete_branches=(3,))
    else:
        settings = _normalizing(trainer_settings(regularize_critic=True, **common), normalize)
        trainer_class, spec = SACModelRegTrainer, TARGET_SPEC
    behavior_id = BehaviorIdentifiers.from_name_behavior_id("B")
    trainer = trainer_class("B", 10, settings, True, load, 0, str(folder))
    trainer.add_policy(behavior_id, trainer.create_policy(behavior_id, spec))
    return trainer


def test_dqn_observes_its_first_steps_too_after_its_own_normaliser_update(
    tmp_path: Path,
) -> None:
    spec = behavior_spec((8,), discrete_branches=(3,))
    source = make_dqn_optimizer(spec, _normalizing(dqn_settings()))
    source.policy.actor.update_normalization(make_batch(spec, seed=0))
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    trainer = _inherit_trainer(tmp_path / "run", path, dqn=True, new_input_statistics_steps=60)
    generator = np.random.default_rng(3)
    seen = np.concatenate(
        [generator.normal(5.0, 0.01, size=(30, 12)), generator.normal(6.0, 0.01, size=(30, 12))]
    )
    for rows in (seen[:30], seen[30:]):  # two trajectories: their rows' moments, not the last's
        trajectory = _trajectory([rows, np.zeros((30, 5))])
        steps = [
            step._replace(action=ActionTuple(discrete=np.zeros(1, dtype=np.int32)))
            for step in trajectory.steps
        ]
        trainer._process_trajectory(trajectory._replace(steps=steps))
    for network in (trainer.policy.actor, trainer.optimizer.target_network):
        normalizer = network.network_body.observation_encoder.processors[0].normalizer
        count = float(normalizer.normalization_steps)
        np.testing.assert_allclose(normalizer.running_mean[:3], seen[:, :3].mean(axis=0), 1e-5)
        np.testing.assert_allclose(
            normalizer.running_variance[:3] / count, seen[:, :3].var(axis=0), 1e-4
        )


def test_the_key_is_refused_where_there_is_nothing_to_observe(tmp_path: Path) -> None:
    path, _ = _sac_source(tmp_path, normalize=False)
    with pytest.raises(TrainerConfigError, match="new_input_statistics_steps: expected 0 where"):
        _inherit_trainer(tmp_path / "run", path, normalize=False, new_input_statistics_steps=30)


def test_the_trainer_observes_its_first_steps_then_normalises_as_ml_agents_does(
    tmp_path: Path,
) -> None:
    path, _ = _sac_source(tmp_path)
    trainer = _inherit_trainer(tmp_path / "run", path, new_input_statistics_steps=30)
    actor = trainer.policy.actor.network_body.observation_encoder.processors[0].normalizer
    generator = np.random.default_rng(2)
    first = [generator.normal(5.0, 0.01, size=(30, 12)), generator.normal(size=(30, 5))]
    trainer._process_trajectory(_trajectory(first))  # steps 0-29: observed
    np.testing.assert_allclose(actor.running_mean[:3], first[0][:, :3].mean(axis=0), 1e-5)
    critic = trainer.optimizer._critic.network_body.observation_encoder.processors[0]
    torch.testing.assert_close(critic.normalizer.running_mean, actor.running_mean)
    later = [generator.normal(-5.0, 1.0, size=(20, 12)), generator.normal(size=(20, 5))]
    stock = copy.deepcopy(actor)
    stock.update(torch.as_tensor(later[0], dtype=torch.float32))
    trainer._process_trajectory(_trajectory(later))  # from step 30: ML-Agents' update only
    torch.testing.assert_close(actor.running_mean, stock.running_mean)
    torch.testing.assert_close(actor.running_variance, stock.running_variance)
    assert trainer._observed_new_inputs is None


def test_without_the_key_or_in_a_resumed_run_nothing_is_observed(tmp_path: Path) -> None:
    path, _ = _sac_source(tmp_path)
    plain = _inherit_trainer(tmp_path / "plain", path)
    assert plain._observed_new_inputs is None
    trainer = _inherit_trainer(tmp_path / "run", path, new_input_statistics_steps=30)
    assert trainer._observed_new_inputs is not None
    trainer.policy.set_step(10)
    trainer.model_saver.save_checkpoint("B", 10)
    resumed = _inherit_trainer(tmp_path / "run", path, load=True, new_input_statistics_steps=30)
    assert resumed._observed_new_inputs is None  # its checkpoint holds the estimate so far

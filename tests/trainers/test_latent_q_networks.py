"""latent_q_networks: SAC's Q1 and Q2 as an encoder with a latent and a head, and their reuse."""

from __future__ import annotations

from pathlib import Path

import numpy as np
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

from mlagents_modelreg.method.networks import LatentNetworkBody
from mlagents_modelreg.trainers.checkpoint import SourceCheckpointError
from mlagents_modelreg.trainers.export import ModelRegModelSaver
from mlagents_modelreg.trainers.time_aligned import (
    ACTOR_LATENTS,
    AlignmentData,
    AlignmentDataError,
    pretrain_encoders,
)

SOURCE_SPEC = behavior_spec((8,))
TARGET_SPEC = behavior_spec((27, 18))
LATENT_CRITICS = {"latent_q_networks": True, "regularize_critic": True}


def _q_networks(optimizer) -> list[torch.nn.Module]:
    return [optimizer.q_network.q1_network, optimizer.q_network.q2_network]


def _source(tmp_path: Path, **hyperparameters: object) -> tuple:
    source = make_optimizer(SOURCE_SPEC, trainer_settings(**LATENT_CRITICS, **hyperparameters))
    for index in range(3):
        source.update(make_batch(SOURCE_SPEC, seed=index), 16)
    return source, save_checkpoint(source, tmp_path / "src" / "Source", 100)


def _target(path: Path, **hyperparameters: object):
    """A time_aligned_reuse target (its pre-training on pairs is not run here)."""
    settings = trainer_settings(
        mode="time_aligned_reuse",
        transfer_from=str(path),
        alignment_data="pairs.npz",
        **{**LATENT_CRITICS, **hyperparameters},
    )
    return make_optimizer(TARGET_SPEC, settings, seed=1)


def _head_state(network: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {
        key: value
        for key, value in network.state_dict().items()
        if key.startswith(("network_body.policy_head.", "value_heads."))
    }


def test_each_q_network_encodes_o_to_a_latent_and_reads_the_action_in_its_head() -> None:
    optimizer = make_optimizer(SOURCE_SPEC, trainer_settings(latent_q_networks=True))
    value_parameters = {
        id(p) for group in optimizer.value_optimizer.param_groups for p in group["params"]
    }
    for q in _q_networks(optimizer):
        body = q.network_body
        assert isinstance(body, LatentNetworkBody) and body.head_action_size == 2
        assert {id(p) for p in q.parameters()} <= value_parameters
        observations = [torch.randn(5, 8)]
        latent = body.encode(observations)
        assert torch.allclose(latent.norm(dim=1), torch.ones(5))
        actions = torch.randn(5, 2)
        values, _ = q(observations, actions=actions)
        other, _ = q(observations, actions=actions + 1.0)
        assert not torch.allclose(values["extrinsic"], other["extrinsic"])
        with pytest.raises(ValueError, match=r"expected actions of size 2 beside the latent"):
            q(observations)
    assert not {id(p) for p in optimizer.actor.parameters()} & value_parameters
    # V keeps ML-Agents' network without regularize_critic.
    assert not isinstance(optimizer._critic.network_body, LatentNetworkBody)
    assert set(optimizer.latent_critic_encoders()) == {"q1", "q2"}


def test_an_update_trains_the_q_encoders_by_their_own_loss() -> None:
    optimizer = make_optimizer(SOURCE_SPEC, trainer_settings(**LATENT_CRITICS))
    before = [q.network_body.latent_layer.weight.clone() for q in _q_networks(optimizer)]
    stats = optimizer.update(make_batch(SOURCE_SPEC), 16)
    for weight, q in zip(before, _q_networks(optimizer), strict=True):
        assert not torch.equal(weight, q.network_body.latent_layer.weight)
    assert stats["Losses/Q1 Loss"] > 0


def test_reuse_loads_the_sources_q_heads_but_not_their_encoders(tmp_path: Path) -> None:
    source, path = _source(tmp_path)
    target = _target(path)
    for mine, theirs in zip(_q_networks(target), _q_networks(source), strict=True):
        theirs_head = _head_state(theirs)
        assert theirs_head and _head_state(mine).keys() == theirs_head.keys()
        for key, value in _head_state(mine).items():
            assert torch.equal(value, theirs_head[key]), key
        # The encoder is the target's own: it reads other observations (45 against 8 here).
        assert not torch.equal(
            mine.network_body.latent_layer.weight, theirs.network_body.latent_layer.weight
        )
    # V's head comes with regularize_critic, as before.
    assert torch.equal(
        target._critic.value_heads.value_heads["extrinsic"].weight,
        source._critic.value_heads.value_heads["extrinsic"].weight,
    )


def test_reuse_without_the_q_heads_learns_them_anew(tmp_path: Path) -> None:
    source, path = _source(tmp_path)
    target = _target(path, reuse_q_heads=False)
    assert not torch.equal(
        target.q_network.q1_network.value_heads.value_heads["extrinsic"].weight,
        source.q_network.q1_network.value_heads.value_heads["extrinsic"].weight,
    )


def test_a_source_whose_q_networks_have_no_latent_is_refused_naming_the_module(
    tmp_path: Path,
) -> None:
    source = make_optimizer(SOURCE_SPEC, trainer_settings(regularize_critic=True))
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    with pytest.raises(SourceCheckpointError, match=r"Optimizer:q_network.*latent_q_networks"):
        _target(path)
    assert _target(path, reuse_q_heads=False) is not None


def test_time_aligned_fits_each_critic_encoder_to_its_own_source_latents() -> None:
    optimizer = make_optimizer(
        TARGET_SPEC, trainer_settings(mode="time_aligned", alignment_data="x.npz", **LATENT_CRITICS)
    )
    encoders = optimizer.time_aligned_encoders()
    assert [name for _, name in encoders] == [ACTOR_LATENTS, "q1", "q2", "value"]
    assert encoders[1][0] is optimizer.q_network.q1_network.network_body
    plain = make_optimizer(
        TARGET_SPEC,
        trainer_settings(mode="time_aligned", alignment_data="x.npz", regularize_critic=True),
    )
    assert [name for _, name in plain.time_aligned_encoders()] == [ACTOR_LATENTS, ACTOR_LATENTS]


def _alignment(pairs: int = 64, critics: tuple[str, ...] = ("q1", "q2", "value")) -> AlignmentData:
    generator = np.random.default_rng(0)

    def unit(rows: int) -> np.ndarray:
        latents = generator.normal(size=(rows, 8)).astype(np.float32)
        return latents / np.linalg.norm(latents, axis=1, keepdims=True)

    observations = [generator.normal(size=(pairs, 27)).astype(np.float32)]
    observations.append(generator.normal(size=(pairs, 18)).astype(np.float32))
    return AlignmentData(observations, unit(pairs), {}, {name: unit(pairs) for name in critics})


def test_critic_latents_are_saved_and_read_back_and_named_when_missing(tmp_path: Path) -> None:
    data = _alignment()
    data.save(tmp_path / "pairs.npz")
    loaded = AlignmentData.load(tmp_path / "pairs.npz")
    assert sorted(loaded.critic_latents) == ["q1", "q2", "value"]
    np.testing.assert_array_equal(loaded.latents_named("q2"), data.critic_latents["q2"])
    loaded.check_holds("pairs.npz", [ACTOR_LATENTS, "q1", "q2", "value"])
    with pytest.raises(AlignmentDataError, match=r"source_latent_q1.*latent_q_networks"):
        _alignment(critics=()).check_holds("pairs.npz", [ACTOR_LATENTS, "q1"])
    with pytest.raises(ValueError, match=r"critic_latents\['q1'\]: expected shape \(64, 8\)"):
        AlignmentData(data.observations, data.source_latents, {}, {"q1": data.source_latents[:3]})


def test_pretraining_moves_each_encoder_towards_its_own_targets() -> None:
    optimizer = make_optimizer(
        TARGET_SPEC, trainer_settings(mode="time_aligned", alignment_data="x.npz", **LATENT_CRITICS)
    )
    encoders, targets = zip(*optimizer.time_aligned_encoders(), strict=True)
    data = _alignment()
    observations = [torch.as_tensor(o) for o in data.observations]

    def errors() -> list[float]:
        with torch.no_grad():
            return [
                float(
                    ((e.encode(observations) - torch.as_tensor(data.latents_named(n))) ** 2).sum()
                )
                for e, n in zip(encoders, targets, strict=True)
            ]

    before = errors()
    pretrain_encoders(
        encoders, data, epochs=200, batch_size=64, learning_rate=3e-3, targets=targets
    )
    after = errors()
    assert all(a < 0.5 * b for a, b in zip(after, before, strict=True)), (before, after)
    with pytest.raises(ValueError, match=r"targets: expected one per encoder"):
        pretrain_encoders(
            encoders, data, epochs=1, batch_size=4, learning_rate=1e-3, targets=["q1"]
        )


def test_a_resumed_run_goes_on_with_its_q_networks(tmp_path: Path) -> None:
    source, path = _source(tmp_path)
    settings = trainer_settings(**LATENT_CRITICS)
    resumed = make_optimizer(SOURCE_SPEC, settings, seed=5)
    saver = ModelRegModelSaver(settings, str(path.parent), load=True)
    saver.register(resumed.policy)
    saver.register(resumed)
    saver.initialize_or_load()
    for mine, theirs in zip(_q_networks(resumed), _q_networks(source), strict=True):
        theirs_state = theirs.state_dict()
        assert all(torch.equal(v, theirs_state[k]) for k, v in mine.state_dict().items())


def test_a_source_without_its_entropy_coefficient_says_so_and_starts_at_init_entcoef(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    _, path = _source(tmp_path)
    slim = {k: v for k, v in torch.load(path, weights_only=True).items() if "entropy" not in k}
    torch.save(slim, path)
    with caplog.at_level("WARNING"):
        target = _target(path, init_entcoef=0.4)
    assert "holds no entropy coefficient" in caplog.text and "0.4" in caplog.text
    assert torch.exp(target._log_ent_coef.continuous).item() == pytest.approx(0.4)


def test_loaded_q_heads_are_refused_where_nothing_fits_their_encoders() -> None:
    with pytest.raises(
        TrainerConfigError,
        match=r"reuse_q_heads: expected false in mode 'transfer_reuse'.*got true",
    ):
        trainer_settings(mode="transfer_reuse", transfer_from="src", **LATENT_CRITICS)
    assert trainer_settings(
        mode="transfer_reuse", transfer_from="src", reuse_q_heads=False, **LATENT_CRITICS
    )


def test_an_identity_head_is_refused_as_it_makes_q_linear_in_the_action() -> None:
    with pytest.raises(
        TrainerConfigError,
        match=r"policy_head_layers: expected >= 1 with latent_q_networks: true.*got 0",
    ):
        trainer_settings(latent_q_networks=True, policy_head_layers=0)


def test_a_file_without_vs_latents_names_regularize_critic() -> None:
    with pytest.raises(AlignmentDataError, match=r"regularize_critic: true \(for 'value'\)"):
        _alignment(critics=("q1", "q2")).check_holds("pairs.npz", ["q1", "q2", "value"])

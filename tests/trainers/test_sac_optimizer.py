"""sac_modelreg's optimizer: the regulariser inside SAC, transfer, freezing and checkpoints."""

from __future__ import annotations

import contextlib
import copy
import pickle
from pathlib import Path

import pytest
import torch
from mlagents.trainers.sac.optimizer_torch import TorchSACOptimizer
from trainer_helpers import (
    RunsCodeWhenUnpickled,
    behavior_spec,
    make_batch,
    make_optimizer,
    make_policy,
    save_checkpoint,
    trainer_settings,
)

from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE, SourceCheckpointError
from mlagents_modelreg.trainers.export import ModelRegModelSaver


def _trained_source(tmp_path: Path, updates: int = 3, **hyperparameters) -> tuple:
    spec = behavior_spec((8,))
    source = make_optimizer(spec, trainer_settings(regularizer_weight=10.0, **hyperparameters))
    for i in range(updates):
        source.update(make_batch(spec, seed=i), 16)
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    return source, path


def test_actor_latent_is_unit_norm() -> None:
    spec = behavior_spec((8,))
    policy = make_policy(spec, trainer_settings())
    latent = policy.actor.encode([torch.randn(5, 8)])
    assert latent.shape == (5, 8)
    assert torch.allclose(latent.norm(dim=1), torch.ones(5), atol=1e-5)


@pytest.mark.parametrize("backend", ["mlagents", "fast"])
def test_zero_weight_gives_the_stock_sac_update(backend: str) -> None:
    """Bit for bit on ML-Agents' update path; up to rounding on the fast one."""
    spec = behavior_spec((8,))
    settings = trainer_settings(regularizer_weight=0.0, update_backend=backend)
    ours = make_optimizer(spec, settings, seed=3)
    stock_policy = copy.deepcopy(ours.policy)
    torch.manual_seed(3)
    stock = TorchSACOptimizer(stock_policy, settings)
    stock.q_network.load_state_dict(ours.q_network.state_dict())
    stock._critic.load_state_dict(ours._critic.state_dict())
    stock.target_network.load_state_dict(ours.target_network.state_dict())
    batch = make_batch(spec)
    torch.manual_seed(7)
    ours_stats = ours.update(batch, 16)
    torch.manual_seed(7)
    stock_stats = stock.update(batch, 16)
    assert ours_stats["Losses/Policy Loss"] == pytest.approx(stock_stats["Losses/Policy Loss"])
    for mine, theirs in zip(
        ours.policy.actor.parameters(), stock_policy.actor.parameters(), strict=True
    ):
        if backend == "mlagents":
            assert torch.equal(mine, theirs)
        else:
            torch.testing.assert_close(mine, theirs, rtol=1e-4, atol=1e-6)


def test_regularizer_changes_the_encoder_update() -> None:
    spec = behavior_spec((8,))
    plain = make_optimizer(spec, trainer_settings(regularizer_weight=0.0), seed=1)
    regularized = make_optimizer(spec, trainer_settings(regularizer_weight=10.0), seed=1)
    batch = make_batch(spec)
    for optimizer in (plain, regularized):
        torch.manual_seed(0)
        stats = optimizer.update(batch, 16)
    assert stats["Policy/Regularizer Weight"] == 10.0
    assert stats["Losses/Transition Loss"] > 0
    encoder_plain = plain.actor.network_body.latent_layer.weight
    encoder_reg = regularized.actor.network_body.latent_layer.weight
    assert not torch.allclose(encoder_plain, encoder_reg)


@pytest.mark.parametrize("mode", ["learn", "transfer_reward"])
def test_reusing_the_actors_latent_gives_the_same_update(mode: str, tmp_path: Path) -> None:
    spec = behavior_spec((8,))
    extra = {}
    if mode != "learn":
        extra = {"transfer_from": str(_trained_source(tmp_path)[1])}
    settings = trainer_settings(regularizer_weight=10.0, mode=mode, **extra)
    reusing = make_optimizer(spec, settings, seed=4)
    encoding_again = make_optimizer(spec, settings, seed=4)

    @contextlib.contextmanager
    def keeping_nothing():
        yield []  # forces the regulariser to encode o itself

    encoding_again.actor.network_body.keeping_latents = keeping_nothing
    passes = {}
    for name, optimizer in (("reusing", reusing), ("encoding_again", encoding_again)):
        body = optimizer.actor.network_body
        encode = body.encode

        def counted(inputs, _encode=encode, _name=name):
            passes[_name] = passes.get(_name, 0) + 1
            return _encode(inputs)

        body.encode = counted
    batch = make_batch(spec)
    stats = []
    for optimizer in (reusing, encoding_again):
        torch.manual_seed(0)
        stats.append(optimizer.update(batch, 16))
    assert passes["reusing"] == passes["encoding_again"] - 1  # phi(o) computed once, not twice
    assert stats[0]["Losses/Transition Loss"] == pytest.approx(stats[1]["Losses/Transition Loss"])
    for mine, theirs in zip(
        reusing.actor.parameters(), encoding_again.actor.parameters(), strict=True
    ):
        torch.testing.assert_close(mine, theirs)


def test_learn_mode_fits_model_on_stable_encoder() -> None:
    spec = behavior_spec((8,))
    optimizer = make_optimizer(spec, trainer_settings(stable_encoder_interval=2))
    before = copy.deepcopy(optimizer.latent_dynamics.state_dict())
    stable_before = copy.deepcopy(optimizer.stable_encoder.state_dict())
    optimizer.update(make_batch(spec), 16)
    after = optimizer.latent_dynamics.state_dict()
    assert all(not torch.equal(before[k], after[k]) for k in before if k.endswith("weight"))
    assert all(
        torch.equal(stable_before[k], v) for k, v in optimizer.stable_encoder.state_dict().items()
    )
    optimizer.update(make_batch(spec, seed=1), 16)
    actor_state = optimizer.actor.network_body.state_dict()
    assert all(
        torch.equal(actor_state[k], v) for k, v in optimizer.stable_encoder.state_dict().items()
    )


def test_transfer_loads_and_freezes_the_source_model(tmp_path: Path) -> None:
    source, path = _trained_source(tmp_path)
    spec = behavior_spec((27, 18))
    target = make_optimizer(spec, trainer_settings(mode="transfer", transfer_from=str(path)))
    source_state = source.latent_dynamics.state_dict()
    for key, value in target.latent_dynamics.state_dict().items():
        assert torch.equal(value, source_state[key])
    assert target.model_optimizer is None and target.stable_encoder is None
    encoder_before = target.actor.network_body.latent_layer.weight.clone()
    for i in range(3):
        stats = target.update(make_batch(spec, seed=10 + i), 16)
    for key, value in target.latent_dynamics.state_dict().items():
        assert torch.equal(value, source_state[key])
    assert not torch.equal(encoder_before, target.actor.network_body.latent_layer.weight)
    assert "Losses/Transition Loss" in stats and "Losses/Model Fit Transition Loss" not in stats


@pytest.mark.parametrize(
    ("mode", "frozen", "learned"),
    [
        ("transfer_transition", ("action_encoder", "transition"), ("reward",)),
        ("transfer_reward", ("action_encoder", "reward"), ("transition",)),
    ],
)
def test_partial_transfer_freezes_only_its_component(
    tmp_path: Path, mode: str, frozen: tuple, learned: tuple
) -> None:
    source, path = _trained_source(tmp_path)
    spec = behavior_spec((45,))
    target = make_optimizer(spec, trainer_settings(mode=mode, transfer_from=str(path)))
    model = target.latent_dynamics
    for name in frozen:
        source_part = getattr(source.latent_dynamics, name)
        for mine, theirs in zip(
            getattr(model, name).parameters(), source_part.parameters(), strict=True
        ):
            assert torch.equal(mine, theirs) and not mine.requires_grad
    for name in learned:
        assert all(p.requires_grad for p in getattr(model, name).parameters())
    target.update(make_batch(spec), 16)
    for name in learned:
        assert not torch.equal(
            getattr(model, name).weight, getattr(source.latent_dynamics, name).weight
        )


def test_finetune_loads_and_freezes_the_policy_head(tmp_path: Path) -> None:
    source, path = _trained_source(tmp_path)
    spec = behavior_spec((45,))
    target = make_optimizer(spec, trainer_settings(mode="finetune", transfer_from=str(path)))
    head = target.actor.network_body.policy_head
    source_head = source.actor.network_body.policy_head
    for mine, theirs in zip(head.parameters(), source_head.parameters(), strict=True):
        assert torch.equal(mine, theirs) and not mine.requires_grad
    frozen_copy = copy.deepcopy(target.actor.head_parameters())
    target.update(make_batch(spec), 16)
    for mine, before in zip(target.actor.head_parameters(), frozen_copy, strict=True):
        assert torch.equal(mine, before)


def test_single_mode_has_no_regularizer() -> None:
    spec = behavior_spec((8,))
    optimizer = make_optimizer(spec, trainer_settings(mode="single", regularizer_weight=10.0))
    stats = optimizer.update(make_batch(spec), 16)
    assert "Losses/Transition Loss" not in stats
    assert optimizer.model_optimizer is None


def test_random_mode_freezes_an_untrained_model() -> None:
    spec = behavior_spec((8,))
    optimizer = make_optimizer(spec, trainer_settings(mode="random"))
    assert optimizer.latent_dynamics.trainable_parameters() == []
    assert "Losses/Transition Loss" in optimizer.update(make_batch(spec), 16)


def test_dynamics_model_is_checkpointed_and_stays_frozen_on_resume(tmp_path: Path) -> None:
    _, path = _trained_source(tmp_path)
    spec = behavior_spec((45,))
    settings = trainer_settings(mode="transfer", transfer_from=str(path))
    target = make_optimizer(spec, settings)
    target.update(make_batch(spec), 16)
    run_folder = tmp_path / "target" / "Target"
    saved = torch.load(save_checkpoint(target, run_folder, 100), weights_only=True)
    assert DYNAMICS_MODULE in saved
    resumed = make_optimizer(spec, settings, seed=5)
    saver = ModelRegModelSaver(settings, str(run_folder), load=True)
    saver.register(resumed.policy)
    saver.register(resumed)
    saver.initialize_or_load()
    for key, value in resumed.latent_dynamics.state_dict().items():
        assert torch.equal(value, saved[DYNAMICS_MODULE][key])
    assert all(not p.requires_grad for p in resumed.latent_dynamics.parameters())
    assert torch.equal(
        resumed.actor.network_body.latent_layer.weight,
        saved["Policy"]["network_body.latent_layer.weight"],
    )


def test_transfer_from_run_id_is_found_in_results_dir(tmp_path: Path) -> None:
    _trained_source(tmp_path)
    spec = behavior_spec((45,))
    target = make_optimizer(
        spec, trainer_settings(mode="transfer", transfer_from="src"), results_dir=str(tmp_path)
    )
    assert target.latent_dynamics.trainable_parameters() == []


def test_missing_source_is_refused(tmp_path: Path) -> None:
    spec = behavior_spec((45,))
    settings = trainer_settings(mode="transfer", transfer_from="no-such-run")
    with pytest.raises(SourceCheckpointError, match=r"no-such-run.*not found"):
        make_optimizer(spec, settings, results_dir=str(tmp_path))


def test_file_that_is_not_a_checkpoint_is_refused(tmp_path: Path) -> None:
    bogus = tmp_path / "bogus.pt"
    torch.save({"Policy": {"w": torch.zeros(1)}}, bogus)
    settings = trainer_settings(mode="transfer", transfer_from=str(bogus))
    with pytest.raises(SourceCheckpointError, match=f"{DYNAMICS_MODULE}"):
        make_optimizer(behavior_spec((45,)), settings)
    text = tmp_path / "notes.txt"
    text.write_text("not a checkpoint")
    settings = trainer_settings(mode="transfer", transfer_from=str(text))
    with pytest.raises(SourceCheckpointError, match="cannot be read safely"):
        make_optimizer(behavior_spec((45,)), settings)


def test_loading_a_source_never_runs_code_from_it(tmp_path: Path) -> None:
    marker = tmp_path / "code-ran"
    evil = tmp_path / "evil.pt"
    with open(evil, "wb") as file:
        pickle.dump({DYNAMICS_MODULE: RunsCodeWhenUnpickled(str(marker))}, file)
    settings = trainer_settings(mode="transfer", transfer_from=str(evil))
    with pytest.raises(SourceCheckpointError, match="cannot be read safely"):
        make_optimizer(behavior_spec((45,)), settings)
    assert not marker.exists()


def test_latent_size_mismatch_names_both_sides(tmp_path: Path) -> None:
    _, path = _trained_source(tmp_path)
    settings = trainer_settings(mode="transfer", transfer_from=str(path), latent_size=16)
    with pytest.raises(SourceCheckpointError, match=r"latent_size 8.*latent_size 16"):
        make_optimizer(behavior_spec((45,)), settings)


def test_action_space_mismatch_names_both_sides(tmp_path: Path) -> None:
    _, path = _trained_source(tmp_path)
    settings = trainer_settings(mode="transfer", transfer_from=str(path))
    with pytest.raises(SourceCheckpointError, match=r"2 continuous actions.*3 continuous actions"):
        make_optimizer(behavior_spec((45,), action_size=3), settings)


def test_finetune_with_other_head_shape_is_refused(tmp_path: Path) -> None:
    _, path = _trained_source(tmp_path)
    settings = trainer_settings(mode="finetune", transfer_from=str(path), policy_head_layers=1)
    with pytest.raises(SourceCheckpointError, match="policy head"):
        make_optimizer(behavior_spec((45,)), settings)


def test_linear_head_ablation_builds_and_updates() -> None:
    spec = behavior_spec((8,))
    optimizer = make_optimizer(spec, trainer_settings(policy_head_layers=0))
    assert optimizer.actor.encoding_size == 8
    optimizer.update(make_batch(spec), 16)


def test_the_policy_acts_from_unit_norm_latents() -> None:
    spec = behavior_spec((8,))
    policy = make_policy(spec, trainer_settings(latent_size=6))
    observations = [torch.randn(5, 8)]
    latent = policy.actor.network_body.encode(observations)
    assert latent.shape == (5, 6)
    torch.testing.assert_close(latent.norm(dim=1), torch.ones(5))


def test_linear_weight_schedule_reaches_zero_at_max_steps() -> None:
    spec = behavior_spec((8,))
    settings = trainer_settings(regularizer_weight=10.0, regularizer_weight_schedule="linear")
    settings.max_steps = 1000
    optimizer = make_optimizer(spec, settings)
    weights = []
    for step in (0, 250, 1000, 2000):
        optimizer.policy.set_step(step)
        weights.append(optimizer.update(make_batch(spec), 16)["Policy/Regularizer Weight"])
    assert weights == pytest.approx([10.0, 7.5, 0.0, 0.0])


def test_constant_weight_schedule_ignores_steps() -> None:
    spec = behavior_spec((8,))
    optimizer = make_optimizer(spec, trainer_settings(regularizer_weight=3.0))
    optimizer.policy.set_step(10**6)
    assert optimizer.update(make_batch(spec), 16)["Policy/Regularizer Weight"] == 3.0


def test_next_latent_gradient_changes_the_encoder_update_only_when_not_detached() -> None:
    spec = behavior_spec((8,))
    encoders = []
    for detach in (True, False):
        optimizer = make_optimizer(
            spec, trainer_settings(regularizer_weight=10.0, detach_next_latent=detach), seed=2
        )
        torch.manual_seed(0)
        optimizer.update(make_batch(spec), 16)
        encoders.append(optimizer.actor.network_body.latent_layer.weight.detach().clone())
    assert not torch.allclose(encoders[0], encoders[1])


def _updated(optimizer, spec, seed: int = 0):
    torch.manual_seed(seed)
    return optimizer.update(make_batch(spec), 16)


def test_regularize_critic_gives_v_a_latent_and_regularises_only_its_encoder() -> None:
    spec = behavior_spec((8,))
    plain = make_optimizer(
        spec, trainer_settings(regularizer_weight=0.0, regularize_critic=True), seed=5
    )
    regularized = make_optimizer(
        spec, trainer_settings(regularizer_weight=10.0, regularize_critic=True), seed=5
    )
    body = regularized._critic.network_body
    latent = body.encode([torch.randn(4, 8)])
    assert latent.shape == (4, 8)
    assert torch.allclose(latent.norm(dim=1), torch.ones(4), atol=1e-5)
    # The target V has V's architecture and weights, and the value optimizer trains V.
    for mine, target in zip(
        regularized._critic.parameters(), regularized.target_network.parameters(), strict=True
    ):
        assert torch.equal(mine, target)
    optimized = {
        id(p) for group in regularized.value_optimizer.param_groups for p in group["params"]
    }
    assert all(id(p) in optimized for p in regularized._critic.parameters())
    plain_stats = _updated(plain, spec)
    stats = _updated(regularized, spec)
    assert stats["Losses/Critic Transition Loss"] > 0
    # With lambda 0 the loss is still measured, but it does not change the update.
    assert plain_stats["Losses/Critic Transition Loss"] > 0
    assert not torch.allclose(
        plain._critic.network_body.latent_layer.weight,
        regularized._critic.network_body.latent_layer.weight,
    )
    # Q1 and Q2 are not regularised (the fork regularises V only).
    for mine, theirs in zip(
        plain.q_network.parameters(), regularized.q_network.parameters(), strict=True
    ):
        torch.testing.assert_close(mine, theirs)


def test_regularize_critic_in_learn_mode_fits_on_the_target_v_latents_too() -> None:
    spec = behavior_spec((8,))
    with_critic = make_optimizer(spec, trainer_settings(regularize_critic=True), seed=6)
    actor_only = make_optimizer(spec, trainer_settings(), seed=6)
    actor_only.latent_dynamics.load_state_dict(with_critic.latent_dynamics.state_dict())
    fitted = [
        _updated(o, spec)["Losses/Model Fit Transition Loss"] for o in (with_critic, actor_only)
    ]
    assert fitted[0] != pytest.approx(fitted[1])


def test_transfer_with_regularized_critic_keeps_the_source_model_frozen(tmp_path: Path) -> None:
    source, path = _trained_source(tmp_path, regularize_critic=True)
    spec = behavior_spec((27, 18))
    target = make_optimizer(
        spec,
        trainer_settings(
            mode="transfer",
            transfer_from=str(path),
            regularize_critic=True,
            detach_next_latent=False,
        ),
    )
    for i in range(2):
        stats = _updated(target, spec, seed=i)
    for key, value in target.latent_dynamics.state_dict().items():
        assert torch.equal(value, source.latent_dynamics.state_dict()[key])
    assert stats["Losses/Critic Reward Model Loss"] >= 0
    assert "Latent/Mean Pairwise Cosine" in stats


def test_unsafe_source_is_reported_whole_and_as_not_executed(tmp_path: Path) -> None:
    evil = tmp_path / "evil.pt"
    torch.save({DYNAMICS_MODULE: RunsCodeWhenUnpickled(str(tmp_path / "code-ran"))}, evil)
    settings = trainer_settings(mode="transfer", transfer_from=str(evil))
    with pytest.raises(SourceCheckpointError) as error:
        make_optimizer(behavior_spec((45,)), settings)
    message = str(error.value)
    assert "not a checkpoint this package can load safely" in message
    assert "nothing in it was executed" in message
    # torch's whole refusal, not a sentence cut off before its warning.
    assert "arbitrary code execution" in message
    assert not (tmp_path / "code-ran").exists()


def test_the_critics_latent_is_reused_too() -> None:
    spec = behavior_spec((8,))
    optimizer = make_optimizer(
        spec, trainer_settings(regularizer_weight=1.0, regularize_critic=True)
    )
    body = optimizer._critic_body
    assert body is not None
    passes = []
    encode = body.encode
    body.encode = lambda inputs: passes.append(1) or encode(inputs)
    stats = optimizer.update(make_batch(spec), 16)
    assert "Losses/Critic Transition Loss" in stats
    assert len(passes) == 2  # SAC's V pass on o (reused) and phi(o') for the regulariser


def test_nothing_is_kept_after_an_update_even_a_failed_one() -> None:
    spec = behavior_spec((8,))
    optimizer = make_optimizer(
        spec, trainer_settings(regularizer_weight=1.0, regularize_critic=True)
    )
    optimizer.update(make_batch(spec), 16)
    bodies = [optimizer.actor.network_body, optimizer._critic_body]
    assert optimizer._state is None and all(b._kept_latents is None for b in bodies)

    def failing_loss(*args, **kwargs):
        raise RuntimeError("boom")

    optimizer.dynamics.encoder_losses = failing_loss
    with pytest.raises(RuntimeError, match="boom"):
        optimizer.update(make_batch(spec), 16)
    assert optimizer._state is None and all(b._kept_latents is None for b in bodies)


@pytest.mark.parametrize("learn", [True, False])
def test_the_entropy_coefficient_is_tuned_or_kept_at_its_initial_value(learn: bool) -> None:
    spec = behavior_spec((8,))
    settings = trainer_settings(init_entcoef=0.2, learn_entropy_coefficient=learn)
    optimizer = make_optimizer(spec, settings)
    initial = optimizer._log_ent_coef.continuous.detach().clone()
    for seed in range(3):
        stats = optimizer.update(make_batch(spec, seed=seed), 16)
    after = optimizer._log_ent_coef.continuous.detach()
    assert torch.allclose(initial.exp(), torch.full_like(initial, 0.2))
    assert torch.equal(after, initial) is not learn
    assert stats["Policy/Continuous Entropy Coeff"] == pytest.approx(
        0.2 if not learn else after.exp().mean().item(), rel=1e-5
    )

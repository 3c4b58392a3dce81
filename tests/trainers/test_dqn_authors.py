"""dqn_modelreg as the authors' CartPole code: BatchNorm pixel encoder, DQN options, loading."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import onnxruntime
import pytest
import torch
from mlagents.trainers.buffer import BufferKey
from mlagents.trainers.exception import TrainerConfigError
from mlagents.trainers.trajectory import ObsUtil
from mlagents_envs.base_env import (
    ActionSpec,
    BehaviorSpec,
)
from trainer_helpers import (
    behavior_spec,
    dqn_settings,
    image_spec,
    make_batch,
    make_dqn_optimizer,
    save_checkpoint,
)

from mlagents_modelreg.method.networks import PaperPixelEncoder
from mlagents_modelreg.method.regularizer import latent_spread
from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE, SourceCheckpointError
from mlagents_modelreg.trainers.dqn.optimizer import _forward_groups
from mlagents_modelreg.trainers.export import LegacyOnnxSerializer
from mlagents_modelreg.trainers.settings import DQNModelRegSettings

CARTPOLE = behavior_spec((4,), discrete_branches=(2,))
OLD_SOURCE = Path(__file__).resolve().parents[1] / "data" / "dqn_source_5641084" / "checkpoint.pt"


PIXELS = BehaviorSpec([image_spec()], ActionSpec.create_discrete((2,)))


def _pixel_optimizer(**hyperparameters):
    return make_dqn_optimizer(PIXELS, dqn_settings(pixel_encoder="paper", **hyperparameters))


def _frame_differences(count: int, seed: int = 1) -> torch.Tensor:
    """Sparse images like CartPole frame differences: +1 and -1 bars at varied places."""
    rng = np.random.default_rng(seed)
    images = torch.zeros(count, 1, 40, 90)
    for i in range(count):
        x, y = int(rng.integers(0, 80)), int(rng.integers(10, 30))
        images[i, 0, y : y + 8, x : x + 4] = 1.0
        images[i, 0, y : y + 8, x + 4 : x + 8] = -1.0
    return images


def _batch_norms(module: torch.nn.Module) -> list[torch.nn.BatchNorm2d]:
    return [m for m in module.modules() if isinstance(m, torch.nn.BatchNorm2d)]


# --- The encoder -------------------------------------------------------------------------


def test_paper_encoder_is_conv_batchnorm_relu_then_one_linear_to_the_latent() -> None:
    body = _pixel_optimizer(latent_size=16).q_network.network_body
    encoder = body.observation_encoder.processors[0]
    assert isinstance(encoder, PaperPixelEncoder)
    kinds = [type(m).__name__ for m in encoder.convolutions]
    assert kinds == ["Conv2d", "BatchNorm2d", "ReLU"] * 3 + ["Flatten"]
    assert isinstance(encoder.dense, torch.nn.Identity)
    # No ML-Agents MLP between the convolutions and the latent layer.
    assert isinstance(body._body_endoder, torch.nn.Identity)
    assert body.latent_layer.in_features == encoder.flat_size == 32 * 2 * 8
    assert body.latent_layer.out_features == 16
    latent = body.encode([_frame_differences(4)])
    torch.testing.assert_close(latent.norm(dim=1), torch.ones(4))


def test_mixed_vector_and_images_keep_the_mlp() -> None:
    spec = BehaviorSpec(
        [image_spec(), behavior_spec((3,)).observation_specs[0]],
        ActionSpec.create_discrete((2,)),
    )
    body = make_dqn_optimizer(spec, dqn_settings(pixel_encoder="paper")).q_network.network_body
    encoder = body.observation_encoder.processors[0]
    assert encoder.output_size == 16  # hidden_units of dqn_settings
    assert not isinstance(body._body_endoder, torch.nn.Identity)
    assert body.encode([_frame_differences(3), torch.randn(3, 3)]).shape == (3, 8)


def test_batchnorm_encoder_spreads_frame_differences_at_initialisation() -> None:
    body = _pixel_optimizer(latent_size=16).q_network.network_body
    # Without BatchNorm (the encoder before issue 8) this is about 0.99.
    cosine = latent_spread(body.encode([_frame_differences(64)])).mean_pairwise_cosine
    assert cosine < 0.9


def test_online_network_updates_in_train_mode_and_target_network_in_eval_mode() -> None:
    optimizer = _pixel_optimizer()
    modes: dict[str, set[bool]] = {"online": set(), "target": set()}
    for name, network in (("online", optimizer.q_network), ("target", optimizer.target_network)):
        for layer in _batch_norms(network):
            layer.register_forward_pre_hook(
                lambda module, _, name=name: modes[name].add(module.training)
            )
    optimizer.update(make_batch(PIXELS), 16)
    assert modes == {"online": {True}, "target": {False}}
    assert optimizer.q_network.training and not optimizer.target_network.training


@pytest.mark.parametrize(
    ("mode", "double_dqn", "online_passes"),
    [("single", False, 1), ("single", True, 2), ("learn", False, 2)],
)
def test_the_online_network_sees_next_observations_only_where_they_are_used(
    mode: str, double_dqn: bool, online_passes: int
) -> None:
    """Each train-mode pass moves BatchNorm's running statistics: none that nothing reads."""
    optimizer = _pixel_optimizer(mode=mode, double_dqn=double_dqn)
    passes: list[int] = []
    first_norm = _batch_norms(optimizer.q_network)[0]
    first_norm.register_forward_pre_hook(lambda module, inputs: passes.append(len(inputs[0])))
    optimizer.update(make_batch(PIXELS), 16)
    assert len(passes) == online_passes
    assert first_norm.num_batches_tracked.item() == online_passes


def test_paper_head_is_the_authors_build_mlp() -> None:
    """Linear + ReLU hidden layers and a Q layer, all with torch's default initialisation."""
    torch.manual_seed(7)
    network = _pixel_optimizer(policy_head="paper", policy_head_layers=1).q_network
    head = network.network_body.policy_head
    assert [type(m) for m in head] == [torch.nn.Linear, torch.nn.ReLU]
    assert type(network.q_head) is torch.nn.Linear
    assert network.q_head.bias.abs().sum() > 0  # torch's default, not ML-Agents' zero bias
    reference = torch.nn.Linear(head[0].in_features, head[0].out_features)
    bound = 1 / math.sqrt(head[0].in_features)  # kaiming_uniform(a=sqrt(5)) of nn.Linear
    assert head[0].weight.abs().max() <= bound and reference.weight.abs().max() <= bound
    stats = _pixel_optimizer(policy_head="paper").update(make_batch(PIXELS), 16)
    assert math.isfinite(stats["Losses/Q Loss"])


def test_mlagents_head_keeps_mlagents_layers() -> None:
    network = _pixel_optimizer().q_network
    assert not isinstance(network.network_body.policy_head, torch.nn.Sequential)
    assert network.q_head.bias.abs().sum() == 0


def test_batchnorm_groups_are_encoded_in_separate_passes() -> None:
    network = _pixel_optimizer().q_network
    first, second = [_frame_differences(8, seed=1)], [_frame_differences(8, seed=2) * 3.0]
    (latent, q_values), _ = _forward_groups(network, [first, second])
    alone_latent, alone_q = network.latent_and_q(first)
    torch.testing.assert_close(latent, alone_latent)
    torch.testing.assert_close(q_values, alone_q)
    phi, next_phi = network.network_body.encode_pair(first, second)
    torch.testing.assert_close(phi, network.network_body.encode(first))
    torch.testing.assert_close(next_phi, network.network_body.encode(second))


def test_actions_use_running_statistics_unless_asked_for_batch_statistics() -> None:
    for flag, changes in ((False, False), (True, True)):
        network = _pixel_optimizer(act_with_batch_statistics=flag).q_network
        before = copy.deepcopy(_batch_norms(network)[0].running_mean)
        network.get_action_and_stats([_frame_differences(4)])
        changed = not torch.equal(before, _batch_norms(network)[0].running_mean)
        assert changed is changes
        assert network.training


def test_onnx_export_acts_with_the_running_statistics(tmp_path: Path) -> None:
    optimizer = _pixel_optimizer()
    for seed in range(3):
        optimizer.update(make_batch(PIXELS, seed=seed), 16)
    LegacyOnnxSerializer(optimizer.policy).export_policy_model(str(tmp_path / "q"))
    assert optimizer.q_network.training
    session = onnxruntime.InferenceSession(str(tmp_path / "q.onnx"))
    obs = (_frame_differences(32) + 0.1 * torch.randn(32, 1, 40, 90)).numpy()
    (onnx_actions,) = session.run(
        ["discrete_actions"], {"obs_0": obs, "action_masks": np.ones((32, 2), np.float32)}
    )
    network = optimizer.q_network
    with torch.no_grad():
        network.eval()
        eval_q = network.q_values([torch.as_tensor(obs)])
        network.train()
    np.testing.assert_array_equal(onnx_actions[:, 0], eval_q.argmax(dim=1).numpy())


def test_batchnorm_statistics_are_checkpointed_but_not_transferred(tmp_path: Path) -> None:
    source = _pixel_optimizer()
    for seed in range(2):
        source.update(make_batch(PIXELS, seed=seed), 16)
    path = save_checkpoint(source, tmp_path / "src" / "Pixels")
    saved = torch.load(path, weights_only=True)
    statistics = [
        key
        for key in saved["Policy"]
        if key.endswith("running_mean") and "observation_encoder" in key
    ]
    assert len(statistics) == 3
    for key in statistics:
        assert torch.equal(saved["Policy"][key], source.q_network.state_dict()[key])
        assert saved["Policy"][key].abs().sum() > 0
    assert any(key.endswith("running_var") for key in saved["Optimizer:target_network"])

    target = _pixel_optimizer(mode="transfer", transfer_from=str(path))
    for layer in _batch_norms(target.q_network):
        assert torch.equal(layer.running_mean, torch.zeros_like(layer.running_mean))
        assert torch.equal(layer.running_var, torch.ones_like(layer.running_var))


# --- The DQN options ---------------------------------------------------------------------


def test_exponential_epsilon_follows_the_authors_formula() -> None:
    settings = DQNModelRegSettings(
        exploration_schedule="exponential",
        exploration_initial_eps=0.9,
        exploration_final_eps=0.05,
        exploration_decay=200,
    )
    assert settings.epsilon_at(0) == pytest.approx(0.9)
    assert settings.epsilon_at(200) == pytest.approx(0.05 + 0.85 / math.e)
    assert settings.epsilon_at(600) == pytest.approx(0.05 + 0.85 * math.exp(-3))
    assert settings.epsilon_at(10**6) == pytest.approx(0.05)


def test_target_network_is_copied_after_episodes_not_updates() -> None:
    optimizer = make_dqn_optimizer(
        CARTPOLE,
        dqn_settings(mode="single", target_update_unit="episodes", target_update_interval=3),
    )

    def target_is_online() -> bool:
        online = optimizer.q_network.state_dict()
        return all(
            torch.equal(v, online[k]) for k, v in optimizer.target_network.state_dict().items()
        )

    for seed in range(4):
        optimizer.update(make_batch(CARTPOLE, seed=seed), 16)
    assert not target_is_online()
    optimizer.end_episode()  # the 1st episode, as the authors' i_episode % 10 == 0
    assert target_is_online()
    optimizer.update(make_batch(CARTPOLE, seed=9), 16)
    optimizer.end_episode()
    optimizer.end_episode()
    assert not target_is_online()
    optimizer.end_episode()  # the 4th = 1 + 3
    assert target_is_online()


def test_updates_unit_ignores_episodes() -> None:
    optimizer = make_dqn_optimizer(
        CARTPOLE, dqn_settings(mode="single", target_update_interval=100)
    )
    initial = copy.deepcopy(optimizer.target_network.state_dict())
    optimizer.update(make_batch(CARTPOLE), 16)
    optimizer.end_episode()
    assert all(torch.equal(v, initial[k]) for k, v in optimizer.target_network.state_dict().items())


def _large_reward_batch():
    batch = make_batch(CARTPOLE)
    batch[BufferKey.ENVIRONMENT_REWARDS].set([100.0] * 16)
    batch["extrinsic_rewards"].set([100.0] * 16)
    return batch


@pytest.mark.parametrize("clip", [0.0, 2.0**-10])  # exact in float32
def test_gradient_clip_value_bounds_every_gradient_element(clip: float) -> None:
    optimizer = make_dqn_optimizer(
        CARTPOLE, dqn_settings(gradient_clip_value=clip, gradient_clip_norm=0.0)
    )
    optimizer.update(_large_reward_batch(), 16)

    def largest_element(module: torch.nn.Module) -> float:
        return max(p.grad.abs().max().item() for p in module.parameters() if p.grad is not None)

    largest = largest_element(optimizer.q_network)
    model_largest = largest_element(optimizer.dynamics.model)
    if clip > 0:
        assert largest <= clip and model_largest <= clip
    else:
        assert largest > 2.0**-10 and model_largest > 2.0**-10


@pytest.mark.parametrize("skip", [True, False])
def test_transitions_into_terminal_states_are_left_out_of_the_model_losses(skip: bool) -> None:
    batch = make_batch(CARTPOLE)
    dones = np.array(batch[BufferKey.DONE])
    dones[:4] = 1.0
    batch[BufferKey.DONE].set(list(dones))
    changed = copy.deepcopy(batch)
    next_obs = np.array(changed[ObsUtil.get_name_at_next(0)])
    next_obs[:4] += 50.0
    changed[ObsUtil.get_name_at_next(0)].set(list(next_obs))
    stats = [
        make_dqn_optimizer(CARTPOLE, dqn_settings(model_loss_skip_terminal=skip)).update(b, 16)
        for b in (batch, changed)
    ]
    for key in ("Losses/Transition Loss", "Losses/Model Fit Transition Loss"):
        assert (stats[0][key] == pytest.approx(stats[1][key], rel=1e-6)) is skip


@pytest.mark.parametrize(
    ("hyperparameters", "message"),
    [
        ({"exploration_schedule": "cosine"}, r"exploration_schedule: expected one of"),
        ({"exploration_decay": 0}, r"exploration_decay: expected a number > 0, got 0"),
        ({"target_update_unit": "steps"}, r"target_update_unit: expected one of"),
        ({"gradient_clip_value": -1.0}, r"gradient_clip_value: expected a number >= 0"),
        ({"model_loss_skip_terminal": "yes"}, r"model_loss_skip_terminal: expected true or"),
        ({"act_with_batch_statistics": 1}, r"act_with_batch_statistics: expected true or"),
        (
            {"exploration_initial_eps": 0.1, "exploration_final_eps": 0.2},
            r"exploration_final_eps: expected a number <= exploration_initial_eps \(0.1\), "
            r"got 0.2",
        ),
    ],
)
def test_bad_dqn_options_are_refused(hyperparameters: dict, message: str) -> None:
    with pytest.raises(TrainerConfigError, match=r"hyperparameters\." + message):
        DQNModelRegSettings(**hyperparameters)


# --- Loading a source --------------------------------------------------------------------


def _edited_source(tmp_path: Path, edit) -> Path:
    path = save_checkpoint(make_dqn_optimizer(CARTPOLE, dqn_settings()), tmp_path / "src" / "C")
    saved = torch.load(path, weights_only=True)
    edit(saved[DYNAMICS_MODULE])
    torch.save(saved, path)
    return path


def test_source_without_a_key_the_mode_loads_is_refused(tmp_path: Path) -> None:
    path = _edited_source(tmp_path, lambda state: state.pop("reward.bias"))
    with pytest.raises(
        SourceCheckpointError, match=r"C/checkpoint.pt.*missing keys \['reward.bias'\]"
    ):
        make_dqn_optimizer(CARTPOLE, dqn_settings(mode="transfer", transfer_from=str(path)))
    # transfer_transition does not load R: the same file is fine for it.
    make_dqn_optimizer(CARTPOLE, dqn_settings(mode="transfer_transition", transfer_from=str(path)))


def test_source_with_a_renamed_key_is_refused(tmp_path: Path) -> None:
    def rename(state: dict) -> None:
        state["transitions.weight"] = state.pop("transition.weight")

    path = _edited_source(tmp_path, rename)
    # load_source reads the shape from transition.weight: put one back under the old name
    # to reach the key check, as a checkpoint with an extra key would.
    saved = torch.load(path, weights_only=True)
    saved[DYNAMICS_MODULE]["transition.weight"] = saved[DYNAMICS_MODULE]["transitions.weight"]
    torch.save(saved, path)
    with pytest.raises(SourceCheckpointError, match=r"unexpected keys \['transitions.weight'\]"):
        make_dqn_optimizer(CARTPOLE, dqn_settings(mode="transfer", transfer_from=str(path)))


def test_source_from_before_the_mean_loss_change_still_loads() -> None:
    # Written by the code of commit 5641084 (model losses summed over the latent dims).
    target = make_dqn_optimizer(
        behavior_spec((6,), discrete_branches=(2,)),
        dqn_settings(mode="transfer", transfer_from=str(OLD_SOURCE)),
    )
    saved = torch.load(OLD_SOURCE, weights_only=True)[DYNAMICS_MODULE]
    own = target.dynamics.model.state_dict()
    assert sorted(own) == sorted(saved)
    assert all(torch.equal(own[key], saved[key]) for key in own)

"""dqn_modelreg: the DQN update, the regulariser, transfer, export and bad input."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import onnx
import onnxruntime
import pytest
import torch
from mlagents.trainers.exception import UnityTrainerException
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
    reference_one_step_double_dqn,
    save_checkpoint,
)

from mlagents_modelreg.method.networks import ModelRegQNetwork, PaperPixelEncoder
from mlagents_modelreg.trainers.checkpoint import SourceCheckpointError
from mlagents_modelreg.trainers.dqn.trainer import check_action_spec
from mlagents_modelreg.trainers.export import LegacyOnnxSerializer
from mlagents_modelreg.trainers.settings import DQNModelRegSettings

CARTPOLE = behavior_spec((4,), discrete_branches=(2,))


def test_td_target_uses_double_dqn_on_the_next_observation() -> None:
    optimizer = make_dqn_optimizer(CARTPOLE, dqn_settings(mode="single"))
    batch = make_batch(CARTPOLE, 16)
    online_before = copy.deepcopy(optimizer.q_network)
    target = optimizer.target_network
    torch.nn.init.normal_(target.q_head.weight)
    target_before = copy.deepcopy(target)
    stats = optimizer.update(batch, 16)
    q_taken, td_target = reference_one_step_double_dqn(online_before, target_before, batch)
    expected_loss = torch.nn.functional.smooth_l1_loss(q_taken, td_target)
    assert stats["Losses/Q Loss"] == pytest.approx(expected_loss.item(), rel=1e-5)


def test_target_network_is_copied_every_interval() -> None:
    optimizer = make_dqn_optimizer(CARTPOLE, dqn_settings(mode="single", target_update_interval=3))
    initial = copy.deepcopy(optimizer.target_network.state_dict())
    for i in range(2):
        optimizer.update(make_batch(CARTPOLE, seed=i), 16)
    assert all(torch.equal(v, initial[k]) for k, v in optimizer.target_network.state_dict().items())
    optimizer.update(make_batch(CARTPOLE, seed=2), 16)
    online = optimizer.q_network.state_dict()
    assert all(torch.equal(v, online[k]) for k, v in optimizer.target_network.state_dict().items())


def test_learn_mode_fits_one_model_per_action_and_regularizes() -> None:
    optimizer = make_dqn_optimizer(CARTPOLE, dqn_settings(regularizer_weight=18.0))
    model = optimizer.dynamics.model
    assert model.transition.weight.shape == (2, 8, 8)
    before = model.transition.weight.clone()
    stats = optimizer.update(make_batch(CARTPOLE), 16)
    assert not torch.equal(before, model.transition.weight)
    assert stats["Policy/Regularizer Weight"] == 18.0
    assert stats["Losses/Model Fit Transition Loss"] > 0


def test_zero_weight_gives_the_plain_dqn_update() -> None:
    plain = make_dqn_optimizer(CARTPOLE, dqn_settings(mode="single"), seed=4)
    zero = make_dqn_optimizer(CARTPOLE, dqn_settings(regularizer_weight=0.0), seed=4)
    batch = make_batch(CARTPOLE)
    plain.update(batch, 16)
    zero.update(batch, 16)
    pairs = zip(plain.q_network.parameters(), zero.q_network.parameters(), strict=True)
    assert all(torch.equal(a, b) for a, b in pairs)


def test_pixel_target_transfers_the_frozen_state_model(tmp_path: Path) -> None:
    source = make_dqn_optimizer(CARTPOLE, dqn_settings())
    for i in range(3):
        source.update(make_batch(CARTPOLE, seed=i), 16)
    path = save_checkpoint(source, tmp_path / "src" / "CartPole")
    pixels = behavior_spec((4, 7), discrete_branches=(2,))
    target = make_dqn_optimizer(pixels, dqn_settings(mode="transfer", transfer_from=str(path)))
    source_state = source.dynamics.model.state_dict()
    target.update(make_batch(pixels), 16)
    for key, value in target.dynamics.model.state_dict().items():
        assert torch.equal(value, source_state[key])
    assert target.dynamics.model.trainable_parameters() == []


def test_transfer_from_another_number_of_actions_is_refused(tmp_path: Path) -> None:
    path = save_checkpoint(
        make_dqn_optimizer(CARTPOLE, dqn_settings()), tmp_path / "src" / "CartPole"
    )
    three = behavior_spec((4,), discrete_branches=(3,))
    with pytest.raises(SourceCheckpointError, match=r"2 discrete actions.*3 discrete actions"):
        make_dqn_optimizer(three, dqn_settings(mode="transfer", transfer_from=str(path)))


def test_finetune_freezes_the_q_head(tmp_path: Path) -> None:
    source = make_dqn_optimizer(CARTPOLE, dqn_settings())
    path = save_checkpoint(source, tmp_path / "src" / "CartPole")
    target = make_dqn_optimizer(
        behavior_spec((6,), discrete_branches=(2,)),
        dqn_settings(mode="finetune", transfer_from=str(path)),
    )
    assert torch.equal(target.q_network.q_head.weight, source.q_network.q_head.weight)
    assert not target.q_network.q_head.weight.requires_grad


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        (behavior_spec((4,), 2), "continuous actions; expected discrete"),
        (behavior_spec((4,), discrete_branches=(2, 3)), r"branches \(2, 3\); expected exactly one"),
    ],
)
def test_unsupported_action_specs_are_refused(spec, message: str) -> None:
    with pytest.raises(UnityTrainerException, match=message):
        check_action_spec("Robot", spec)


def test_epsilon_decays_linearly_to_its_final_value() -> None:
    settings = DQNModelRegSettings(exploration_steps=100, exploration_final_eps=0.1)
    assert settings.epsilon_at(0) == 1.0
    assert settings.epsilon_at(50) == pytest.approx(0.55)
    assert settings.epsilon_at(1000) == 0.1


def test_actions_are_epsilon_greedy_and_respect_masks() -> None:
    optimizer = make_dqn_optimizer(behavior_spec((4,), discrete_branches=(3,)), dqn_settings())
    network: ModelRegQNetwork = optimizer.q_network
    obs = [torch.randn(200, 4)]
    network.exploration_epsilon = 0.0
    action, _, _ = network.get_action_and_stats(obs)
    assert torch.equal(action.discrete_list[0][:, 0], network.q_values(obs).argmax(dim=1))
    network.exploration_epsilon = 1.0
    masks = torch.tensor([[1.0, 0.0, 1.0]]).repeat(200, 1)
    action, _, _ = network.get_action_and_stats(obs, masks=masks)
    assert set(action.discrete_list[0][:, 0].tolist()) == {0, 2}


def test_onnx_export_outputs_the_greedy_action(tmp_path: Path) -> None:
    optimizer = make_dqn_optimizer(CARTPOLE, dqn_settings())
    optimizer.q_network.exploration_epsilon = 1.0
    LegacyOnnxSerializer(optimizer.policy).export_policy_model(str(tmp_path / "q"))
    model = onnx.load(str(tmp_path / "q.onnx"))
    assert model.opset_import[0].version == 9
    names = [o.name for o in model.graph.output]
    assert "discrete_actions" in names and "deterministic_discrete_actions" in names
    session = onnxruntime.InferenceSession(str(tmp_path / "q.onnx"))
    obs = np.random.default_rng(0).normal(size=(64, 4)).astype(np.float32)
    greedy, deterministic = session.run(
        ["discrete_actions", "deterministic_discrete_actions"],
        {"obs_0": obs, "action_masks": np.ones((64, 2), dtype=np.float32)},
    )
    expected = optimizer.q_network.q_values([torch.as_tensor(obs)]).argmax(dim=1).numpy()
    np.testing.assert_array_equal(greedy[:, 0], expected)
    np.testing.assert_array_equal(deterministic[:, 0], expected)


def _pixel_spec(height: int, width: int) -> BehaviorSpec:
    return BehaviorSpec([image_spec(height, width)], ActionSpec.create_discrete((2,)))


def test_paper_pixel_encoder_is_used_for_images() -> None:
    spec = _pixel_spec(40, 90)
    optimizer = make_dqn_optimizer(spec, dqn_settings(pixel_encoder="paper"))
    processor = optimizer.q_network.network_body.observation_encoder.processors[0]
    assert isinstance(processor, PaperPixelEncoder)
    channels = [m.out_channels for m in processor.modules() if isinstance(m, torch.nn.Conv2d)]
    assert channels == [16, 32, 32]
    stats = optimizer.update(make_batch(spec), 16)
    assert stats["Losses/Transition Loss"] > 0


def test_image_too_small_for_the_paper_encoder_is_refused() -> None:
    with pytest.raises(UnityTrainerException, match="20x20 is too small; expected at least 29x29"):
        make_dqn_optimizer(_pixel_spec(20, 20), dqn_settings(pixel_encoder="paper"))

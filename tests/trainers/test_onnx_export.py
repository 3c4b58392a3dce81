"""The exported .onnx is the policy alone, in ML-Agents' format, and acts like the torch actor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import onnxruntime
import pytest
import torch
from trainer_helpers import (
    behavior_spec,
    dqn_settings,
    make_dqn_optimizer,
    make_policy,
    trainer_settings,
)

from mlagents_modelreg.trainers.export import LegacyOnnxSerializer

EXPECTED_OUTPUTS = [
    "version_number",
    "memory_size",
    "continuous_actions",
    "continuous_action_output_shape",
    "deterministic_continuous_actions",
]


def _export(tmp_path: Path, obs_sizes: tuple[int, ...]) -> tuple:
    policy = make_policy(behavior_spec(obs_sizes), trainer_settings())
    LegacyOnnxSerializer(policy).export_policy_model(str(tmp_path / "policy"))
    return policy, tmp_path / "policy.onnx"


def test_export_is_one_opset9_file_with_mlagents_names(tmp_path: Path) -> None:
    _, path = _export(tmp_path, (27, 18))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.onnx"]
    model = onnx.load(str(path))
    assert model.opset_import[0].version == 9
    # Unused inputs (action_masks for continuous actions) are pruned, as in ML-Agents' export.
    assert [i.name for i in model.graph.input] == ["obs_0", "obs_1"]
    assert [o.name for o in model.graph.output] == EXPECTED_OUTPUTS
    initializer_names = {i.name for i in model.graph.initializer}
    assert not any("latent_dynamics" in name or "q_network" in name for name in initializer_names)


def test_onnx_actions_match_the_torch_actor(tmp_path: Path) -> None:
    policy, path = _export(tmp_path, (8,))
    session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    obs = np.random.default_rng(0).normal(size=(32, 8)).astype(np.float32)
    outputs = session.run(
        ["deterministic_continuous_actions", "version_number"],
        {"obs_0": obs},
    )
    with torch.no_grad():
        torch_outputs = policy.actor([torch.as_tensor(obs)], None, None)
    expected = torch_outputs[EXPECTED_OUTPUTS.index("deterministic_continuous_actions")]
    np.testing.assert_allclose(outputs[0], expected.numpy(), atol=1e-5)
    assert np.abs(expected.numpy()).max() > 0
    assert outputs[1][0] == 3


def test_the_deterministic_action_is_the_squashed_mean(tmp_path: Path) -> None:
    # ML-Agents 1.1.0 exports SAC's unsquashed mean as its deterministic action; ours is
    # tanh(mean), inside the action range, as the training samples are.
    policy = make_policy(behavior_spec((8,)), trainer_settings())
    with torch.no_grad():  # means well outside [-1, 1], as a trained policy's can be
        policy.actor.action_model._continuous_distribution.mu.bias.fill_(2.0)
    LegacyOnnxSerializer(policy).export_policy_model(str(tmp_path / "policy"))
    path = tmp_path / "policy.onnx"
    obs = np.random.default_rng(1).normal(size=(64, 8)).astype(np.float32)
    session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    (deterministic,) = session.run(["deterministic_continuous_actions"], {"obs_0": obs})
    with torch.no_grad():
        encoding, _ = policy.actor.network_body([torch.as_tensor(obs)])
        dist = policy.actor.action_model._continuous_distribution(encoding)
    assert dist.mean.min() > 1.5
    np.testing.assert_allclose(deterministic, torch.tanh(dist.mean).numpy(), atol=1e-5)
    assert np.abs(deterministic).max() <= 1.0
    assert torch.allclose(dist.deterministic_sample(), torch.tanh(dist.mean))


def test_squashing_the_deterministic_action_changes_no_weight_and_draws_nothing() -> None:
    from mlagents.trainers.torch_entities.action_model import ActionModel

    from mlagents_modelreg.method.networks import squash_deterministic_actions

    model = ActionModel(16, behavior_spec((8,), 2).action_spec, tanh_squash=True)
    weights = {k: v.clone() for k, v in model.state_dict().items()}
    state = torch.random.get_rng_state()
    squash_deterministic_actions(model)
    assert torch.equal(torch.random.get_rng_state(), state)
    assert all(torch.equal(model.state_dict()[k], v) for k, v in weights.items())
    unsquashed = ActionModel(16, behavior_spec((8,), 2).action_spec, tanh_squash=False)
    squash_deterministic_actions(unsquashed)  # PPO-style clipped actions are left alone
    assert type(unsquashed._continuous_distribution).__name__ == "GaussianDistribution"


@pytest.mark.parametrize("trainer_type", ["sac_modelreg", "dqn_modelreg"])
def test_export_leaves_the_random_state_as_it_was(tmp_path: Path, trainer_type: str) -> None:
    # Tracing samples actions; without the forked state, how often a run saves (its
    # checkpoint_interval, a stop) would change every action it draws afterwards.
    if trainer_type == "sac_modelreg":
        policy = make_policy(behavior_spec((8,)), trainer_settings())
    else:
        spec = behavior_spec((8,), discrete_branches=(3,))
        policy = make_dqn_optimizer(spec, dqn_settings()).policy
    torch.manual_seed(5)
    np.random.seed(5)
    expected = torch.rand(3), np.random.rand(3)
    torch.manual_seed(5)
    np.random.seed(5)
    LegacyOnnxSerializer(policy).export_policy_model(str(tmp_path / "policy"))
    assert torch.equal(torch.rand(3), expected[0])
    assert np.array_equal(np.random.rand(3), expected[1])

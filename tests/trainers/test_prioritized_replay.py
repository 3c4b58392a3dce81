"""Prioritized replay: the buffer's sampling and weights, the DQN update and the trainer."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import torch
from mlagents.trainers.buffer import AgentBuffer, BufferKey
from mlagents.trainers.exception import TrainerConfigError, UnityTrainerException
from mlagents.trainers.trajectory import ObsUtil
from trainer_helpers import (
    behavior_spec,
    dqn_settings,
    make_batch,
    make_dqn_optimizer,
    reference_one_step_double_dqn,
)

from mlagents_modelreg.trainers.replay import PrioritizedAgentBuffer, PrioritizedMiniBatch
from mlagents_modelreg.trainers.settings import DQNModelRegSettings

CARTPOLE = behavior_spec((4,), discrete_branches=(2,))


def _buffer(rows: int, *, alpha: float = 1.0, beta: float = 1.0) -> PrioritizedAgentBuffer:
    buffer = PrioritizedAgentBuffer(alpha=alpha, beta=beta, epsilon=1e-6)
    _append(buffer, 0, rows)
    return buffer


def _append(buffer: AgentBuffer, first: int, rows: int) -> None:
    chunk = AgentBuffer()
    for row in range(first, first + rows):
        chunk[ObsUtil.get_name_at(0)].append(np.full(3, row, dtype=np.float32))
        chunk[BufferKey.ENVIRONMENT_REWARDS].append(float(row))
    chunk.resequence_and_append(buffer, training_length=1)


def _frequencies(buffer: PrioritizedAgentBuffer, draws: int = 200_000) -> np.ndarray:
    np.random.seed(0)
    batch = buffer.sample_mini_batch(draws)
    assert isinstance(batch, PrioritizedMiniBatch)
    return np.bincount(batch.indices, minlength=buffer.num_experiences) / draws


def test_sampling_is_proportional_to_priority_to_the_alpha() -> None:
    buffer = _buffer(4, alpha=0.5)
    buffer.update_priorities(np.arange(4), np.array([1.0, 4.0, 9.0, 16.0]))
    expected = np.array([1.0, 2.0, 3.0, 4.0]) / 10.0
    np.testing.assert_allclose(_frequencies(buffer), expected, atol=0.005)


def test_alpha_zero_samples_uniformly_with_unit_weights() -> None:
    buffer = _buffer(5, alpha=0.0)
    buffer.update_priorities(np.arange(5), np.array([0.1, 1.0, 5.0, 50.0, 500.0]))
    np.testing.assert_allclose(_frequencies(buffer), np.full(5, 0.2), atol=0.005)
    np.testing.assert_allclose(buffer.sample_mini_batch(64).importance_weights, 1.0, rtol=1e-6)


def test_importance_weights_follow_schaul_et_al() -> None:
    buffer = _buffer(4, alpha=1.0, beta=0.5)
    buffer.update_priorities(np.arange(4), np.array([1.0, 1.0, 2.0, 4.0]))
    batch = buffer.sample_mini_batch(256)
    probabilities = np.array([1.0, 1.0, 2.0, 4.0]) / 8.0
    raw = (4 * probabilities) ** -0.5
    np.testing.assert_allclose(batch.importance_weights, raw[batch.indices] / raw.max(), rtol=1e-5)
    assert batch.importance_weights.max() <= 1.0


def test_batch_holds_the_sampled_rows() -> None:
    buffer = _buffer(50)
    batch = buffer.sample_mini_batch(32)
    rows = np.stack(batch[ObsUtil.get_name_at(0)])[:, 0]
    np.testing.assert_array_equal(rows, batch.indices)
    np.testing.assert_array_equal(np.asarray(batch[BufferKey.ENVIRONMENT_REWARDS]), batch.indices)


def test_new_rows_get_the_largest_priority_seen() -> None:
    buffer = _buffer(3)
    buffer.update_priorities(np.array([0, 1, 2]), np.array([0.5, -7.0, 2.0]))
    _append(buffer, 3, 2)
    np.testing.assert_allclose(buffer.priorities(), [0.5, 7.0, 2.0, 7.0, 7.0], rtol=1e-5)


def test_minibatch_updates_its_rows_priorities() -> None:
    buffer = _buffer(10)
    batch = buffer.sample_mini_batch(4)
    batch.update_priorities(np.array([3.0, 3.0, 3.0, 3.0]))
    assert np.allclose(buffer.priorities()[batch.indices], 3.0 + 1e-6)


def test_truncation_keeps_the_newest_rows_priorities() -> None:
    buffer = _buffer(10)
    buffer.update_priorities(np.arange(10), np.arange(10) + 1.0)
    buffer.truncate(4)
    assert buffer.num_experiences == 4
    np.testing.assert_allclose(buffer.priorities(), [7.0, 8.0, 9.0, 10.0], rtol=1e-5)
    batch = buffer.sample_mini_batch(64)
    rows = np.stack(batch[ObsUtil.get_name_at(0)])[:, 0]
    np.testing.assert_array_equal(rows, batch.indices + 6)


def test_reset_forgets_the_priorities() -> None:
    buffer = _buffer(5)
    buffer.update_priorities(np.arange(5), np.full(5, 9.0))
    buffer.reset_agent()
    _append(buffer, 0, 2)
    np.testing.assert_allclose(buffer.priorities(), [1.0, 1.0])


def test_sequences_are_refused() -> None:
    with pytest.raises(UnityTrainerException, match="expected transitions of one step"):
        _buffer(10).sample_mini_batch(4, sequence_length=2)


def test_dqn_update_weights_the_td_loss_and_sets_priorities() -> None:
    optimizer = make_dqn_optimizer(CARTPOLE, dqn_settings(mode="single"))
    plain = make_batch(CARTPOLE, 16)
    source = PrioritizedAgentBuffer(alpha=1.0, beta=1.0, epsilon=1e-6)
    plain.resequence_and_append(source, training_length=1)
    weights = np.linspace(0.1, 1.0, 16).astype(np.float32)
    batch = PrioritizedMiniBatch(np.arange(16), weights, source)
    plain.resequence_and_append(batch, training_length=1)
    online = copy.deepcopy(optimizer.q_network)
    target = copy.deepcopy(optimizer.target_network)

    stats = optimizer.update(batch, 16)

    q_taken, td_target = reference_one_step_double_dqn(online, target, plain)
    huber = torch.nn.functional.smooth_l1_loss(q_taken, td_target, reduction="none")
    expected_loss = (torch.as_tensor(weights) * huber).mean().item()
    assert stats["Losses/Q Loss"] == pytest.approx(expected_loss, rel=1e-5)
    np.testing.assert_allclose(
        source.priorities(), (q_taken - td_target).abs().numpy() + 1e-6, rtol=1e-5
    )


def test_trainer_uses_the_prioritized_buffer_and_raises_beta(tmp_path: Path) -> None:
    from mlagents.plugins.trainer_type import register_trainer_plugins

    from mlagents_modelreg.trainers.dqn.trainer import DQNModelRegTrainer

    register_trainer_plugins()
    settings = dqn_settings(prioritized_replay=True, prioritized_replay_alpha=0.7)
    trainer = DQNModelRegTrainer("B", 10, settings, True, False, 0, str(tmp_path / "B"))
    assert isinstance(trainer.update_buffer, PrioritizedAgentBuffer)
    assert trainer.update_buffer.alpha == 0.7
    hyperparameters = settings.hyperparameters
    assert hyperparameters.importance_exponent_at(0, 1000) == pytest.approx(0.4)
    assert hyperparameters.importance_exponent_at(500, 1000) == pytest.approx(0.7)
    assert hyperparameters.importance_exponent_at(5000, 1000) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("prioritized_replay", "yes", "expected true or false, got 'yes'"),
        ("prioritized_replay_alpha", 1.5, r"expected a number in \[0, 1\], got 1.5"),
        ("prioritized_replay_beta", -0.1, r"expected a number in \[0, 1\], got -0.1"),
        ("prioritized_replay_epsilon", 0.0, "expected a number > 0, got 0.0"),
    ],
)
def test_bad_prioritized_replay_settings_are_refused(key: str, value, message: str) -> None:
    with pytest.raises(TrainerConfigError, match=f"hyperparameters.{key}: {message}"):
        DQNModelRegSettings(**{key: value})

"""n-step returns: the per-row fields, the lookahead sampling and the DQN target."""

from __future__ import annotations

import copy
import io

import attr
import numpy as np
import pytest
import torch
from mlagents.trainers.buffer import AgentBuffer, BufferKey, RewardSignalUtil
from mlagents.trainers.exception import TrainerConfigError, UnityTrainerException
from mlagents.trainers.settings import CuriositySettings, RewardSignalSettings, RewardSignalType
from mlagents.trainers.trajectory import ObsUtil
from trainer_helpers import (
    behavior_spec,
    dqn_settings,
    make_dqn_optimizer,
    reference_double_dqn,
    stacked,
)

from mlagents_modelreg.trainers import multistep
from mlagents_modelreg.trainers.replay import MirroredAgentBuffer, PrioritizedAgentBuffer
from mlagents_modelreg.trainers.settings import DQNModelRegSettings

CARTPOLE = behavior_spec((4,), discrete_branches=(2,))


def test_fields_of_a_terminal_trajectory() -> None:
    returns, discounts, offsets = multistep.multi_step_fields(
        np.array([1.0, 2.0, 3.0, 4.0]), np.array([0.0, 0.0, 0.0, 1.0]), n_step=2, gamma=0.5
    )
    np.testing.assert_allclose(returns, [1 + 0.5 * 2, 2 + 0.5 * 3, 3 + 0.5 * 4, 4])
    # Rows whose lookahead reaches the terminal row do not bootstrap.
    np.testing.assert_allclose(discounts, [0.25, 0.25, 0.0, 0.0])
    np.testing.assert_array_equal(offsets, [1, 1, 1, 0])


def test_fields_of_a_trajectory_cut_by_the_time_horizon() -> None:
    returns, discounts, offsets = multistep.multi_step_fields(
        np.ones(4), np.zeros(4), n_step=3, gamma=0.9
    )
    np.testing.assert_allclose(returns, [2.71, 2.71, 1.9, 1.0])
    np.testing.assert_allclose(discounts, [0.729, 0.729, 0.81, 0.9])
    np.testing.assert_array_equal(offsets, [2, 2, 1, 0])


def test_one_step_fields_are_the_one_step_target() -> None:
    rewards, dones = np.array([0.5, -1.0, 2.0]), np.array([0.0, 0.0, 1.0])
    returns, discounts, offsets = multistep.multi_step_fields(rewards, dones, n_step=1, gamma=0.99)
    np.testing.assert_allclose(returns, rewards)
    np.testing.assert_allclose(discounts, 0.99 * (1 - dones))
    np.testing.assert_array_equal(offsets, 0)


def _trajectory(first: int, length: int, *, done: bool, n_step: int = 3) -> AgentBuffer:
    trajectory = AgentBuffer()
    for row in range(first, first + length):
        trajectory[ObsUtil.get_name_at(0)].append(np.full(4, row, dtype=np.float32))
        trajectory[ObsUtil.get_name_at_next(0)].append(np.full(4, row + 0.5, dtype=np.float32))
        trajectory[BufferKey.DISCRETE_ACTION].append(np.array([row % 2]))
        trajectory[BufferKey.ENVIRONMENT_REWARDS].append(1.0)
        trajectory[RewardSignalUtil.rewards_key("extrinsic")].append(1.0)
        trajectory[BufferKey.DONE].append(float(done and row == first + length - 1))
        trajectory[BufferKey.GROUP_CONTINUOUS_ACTION].append([])
    multistep.add_multi_step_fields(trajectory, np.ones(length), n_step=n_step, gamma=0.9)
    return trajectory


def _filled(buffer: AgentBuffer) -> AgentBuffer:
    # Two agents' trajectories, appended one after the other as the trainer does.
    _trajectory(0, 10, done=True).resequence_and_append(buffer, training_length=1)
    _trajectory(100, 7, done=False).resequence_and_append(buffer, training_length=1)
    return buffer


@pytest.mark.parametrize(
    "buffer",
    [MirroredAgentBuffer(), PrioritizedAgentBuffer(alpha=0.6, beta=0.4, epsilon=1e-6)],
    ids=["uniform", "prioritized"],
)
def test_sampled_lookahead_is_the_next_observation_n_rows_on(buffer: AgentBuffer) -> None:
    batch = _filled(buffer).sample_mini_batch(256)
    rows = np.stack(batch[ObsUtil.get_name_at(0)])[:, 0]
    lookahead = np.stack(batch[multistep.next_observation_key(0)])[:, 0]
    ends = np.where(rows < 100, 9, 106)  # the last row of each trajectory
    np.testing.assert_array_equal(lookahead, np.minimum(rows + 2, ends) + 0.5)
    offsets = np.asarray(batch[multistep.OFFSET_KEY])
    np.testing.assert_array_equal(lookahead - rows - 0.5, offsets)


def test_replay_buffer_with_n_step_fields_saves_and_loads() -> None:
    buffer = _filled(MirroredAgentBuffer())
    file = io.BytesIO()
    buffer.save_to_file(file)
    file.seek(0)
    loaded = MirroredAgentBuffer()
    loaded.load_from_file(file)
    for key in (multistep.RETURN_KEY, multistep.DISCOUNT_KEY, multistep.OFFSET_KEY):
        np.testing.assert_allclose(np.asarray(loaded[key]), np.asarray(buffer[key]))


def test_dqn_target_bootstraps_after_the_lookahead() -> None:
    optimizer = make_dqn_optimizer(CARTPOLE, dqn_settings(mode="learn", n_step=3))
    torch.nn.init.normal_(optimizer.target_network.q_head.weight)
    np.random.seed(0)
    batch = _filled(MirroredAgentBuffer()).sample_mini_batch(32)
    online = copy.deepcopy(optimizer.q_network)
    target = copy.deepcopy(optimizer.target_network)

    stats = optimizer.update(batch, 32)

    q_taken, td_target = reference_double_dqn(
        online,
        target,
        batch,
        bootstrap=[stacked(batch, multistep.next_observation_key(0))],
        returns=stacked(batch, multistep.RETURN_KEY),
        discounts=stacked(batch, multistep.DISCOUNT_KEY),
    )
    expected = torch.nn.functional.smooth_l1_loss(q_taken, td_target)
    assert stats["Losses/Q Loss"] == pytest.approx(expected.item(), rel=1e-5)


def test_batch_without_lookahead_observations_is_refused() -> None:
    optimizer = make_dqn_optimizer(CARTPOLE, dqn_settings(n_step=3))
    batch = _filled(AgentBuffer()).sample_mini_batch(8)  # ML-Agents' sampler: no lookahead
    with pytest.raises(UnityTrainerException, match="expected the mini-batch to hold"):
        optimizer.update(batch, 8)


def test_n_step_with_a_learned_reward_signal_is_refused() -> None:
    settings = dqn_settings(n_step=3)
    settings = attr.evolve(
        settings,
        reward_signals={
            RewardSignalType.EXTRINSIC: RewardSignalSettings(),
            RewardSignalType.CURIOSITY: CuriositySettings(),
        },
    )
    with pytest.raises(UnityTrainerException, match=r"reward signals \['curiosity'\]"):
        make_dqn_optimizer(CARTPOLE, settings)


def test_n_step_below_one_is_refused() -> None:
    with pytest.raises(TrainerConfigError, match="n_step: expected an integer >= 1, got 0"):
        DQNModelRegSettings(n_step=0)

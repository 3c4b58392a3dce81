"""MirroredAgentBuffer samples exactly what ML-Agents' AgentBuffer samples."""

from __future__ import annotations

import numpy as np
import pytest
from mlagents.trainers.buffer import AgentBuffer, BufferKey
from mlagents.trainers.trajectory import ObsUtil

from mlagents_modelreg.trainers.replay import MirroredAgentBuffer


def _append(buffers: list[AgentBuffer], rng: np.random.Generator, count: int) -> None:
    chunk = AgentBuffer()
    for _ in range(count):
        chunk[ObsUtil.get_name_at(0)].append(rng.normal(size=3).astype(np.float32))
        chunk[BufferKey.CONTINUOUS_ACTION].append(rng.normal(size=2).astype(np.float32))
        chunk[BufferKey.ENVIRONMENT_REWARDS].append(float(rng.normal()))
        chunk[BufferKey.ACTION_MASK].append(np.ones(0, dtype=np.float32))
        # As Trajectory.to_agentbuffer writes them: a list of group mates' entries per step.
        chunk[BufferKey.GROUP_CONTINUOUS_ACTION].append([])
        chunk[BufferKey.GROUPMATE_REWARDS].append([float(rng.normal())])
    for buffer in buffers:
        chunk.resequence_and_append(buffer, training_length=1)


def _assert_same_batches(stock: AgentBuffer, mirrored: MirroredAgentBuffer, seed: int) -> None:
    np.random.seed(seed)
    expected = stock.sample_mini_batch(32)
    np.random.seed(seed)
    actual = mirrored.sample_mini_batch(32)
    assert set(expected.keys()) == set(actual.keys())
    for key in expected:
        np.testing.assert_array_equal(np.asarray(expected[key]), np.asarray(actual[key]))


def test_same_batches_as_agent_buffer_through_appends_and_truncation() -> None:
    rng = np.random.default_rng(0)
    stock, mirrored = AgentBuffer(), MirroredAgentBuffer()
    _append([stock, mirrored], rng, 100)
    _assert_same_batches(stock, mirrored, 1)
    _append([stock, mirrored], rng, 37)
    _assert_same_batches(stock, mirrored, 2)
    _assert_same_batches(stock, mirrored, 3)
    stock.truncate(80)
    mirrored.truncate(80)
    _assert_same_batches(stock, mirrored, 4)
    _append([stock, mirrored], rng, 500)
    _assert_same_batches(stock, mirrored, 5)
    stock.reset_agent()
    mirrored.reset_agent()
    _append([stock, mirrored], rng, 50)
    _assert_same_batches(stock, mirrored, 6)


def test_sequences_fall_back_to_agent_buffer() -> None:
    rng = np.random.default_rng(1)
    stock, mirrored = AgentBuffer(), MirroredAgentBuffer()
    _append([stock, mirrored], rng, 64)
    np.random.seed(0)
    expected = stock.sample_mini_batch(16, sequence_length=4)
    np.random.seed(0)
    actual = mirrored.sample_mini_batch(16, sequence_length=4)
    for key in expected:
        np.testing.assert_array_equal(np.asarray(expected[key]), np.asarray(actual[key]))


@pytest.mark.parametrize("size", [1, 7])
def test_small_buffers(size: int) -> None:
    rng = np.random.default_rng(2)
    stock, mirrored = AgentBuffer(), MirroredAgentBuffer()
    _append([stock, mirrored], rng, size)
    _assert_same_batches(stock, mirrored, 0)


def test_both_trainers_use_the_mirrored_buffer(tmp_path) -> None:
    from mlagents.plugins.trainer_type import register_trainer_plugins
    from trainer_helpers import dqn_settings, trainer_settings

    from mlagents_modelreg.trainers.dqn.trainer import DQNModelRegTrainer
    from mlagents_modelreg.trainers.sac.trainer import SACModelRegTrainer

    register_trainer_plugins()
    for trainer_class, settings in (
        (SACModelRegTrainer, trainer_settings()),
        (DQNModelRegTrainer, dqn_settings()),
    ):
        trainer = trainer_class("B", 10, settings, True, False, 0, str(tmp_path / "B"))
        assert isinstance(trainer.update_buffer, MirroredAgentBuffer)


def test_group_fields_of_real_trajectories_keep_the_numpy_path(monkeypatch) -> None:
    # Trajectory.to_agentbuffer always writes GROUP_* fields as lists (empty without group
    # mates); they must not send every real run back to AgentBuffer's Python loop.
    rng = np.random.default_rng(3)
    mirrored = MirroredAgentBuffer()
    _append([mirrored], rng, 40)

    def stock_sampler(*args, **kwargs):
        raise AssertionError("fell back to AgentBuffer.sample_mini_batch")

    monkeypatch.setattr(AgentBuffer, "sample_mini_batch", stock_sampler)
    batch = mirrored.sample_mini_batch(8)
    assert len(batch[BufferKey.GROUPMATE_REWARDS]) == 8


def test_a_loaded_buffer_extends_its_mirrors_in_place(tmp_path) -> None:
    # A loaded buffer holds float32 rows (the HDF5 file's dtype), while a resumed trainer
    # appends Python floats and bools, as Trajectory.to_agentbuffer writes them. The mirrors
    # must take those rows in place: rebuilding each field at every sample took two thirds
    # of a resumed HalfCheetah run's time, more as its buffer grew.
    rng = np.random.default_rng(4)

    def append(buffers: list[AgentBuffer], count: int) -> None:
        _append(buffers, rng, count)
        dones = [bool(done) for done in rng.random(count) < 0.1]
        for buffer in buffers:
            buffer[BufferKey.DONE].extend(dones)

    saved = MirroredAgentBuffer()
    append([saved], 50)
    path = tmp_path / "last_replay_buffer.hdf5"
    with open(path, "wb") as file:
        saved.save_to_file(file)
    stock, mirrored = AgentBuffer(), MirroredAgentBuffer()
    for buffer in (stock, mirrored):
        with open(path, "rb") as file:
            buffer.load_from_file(file)
    _assert_same_batches(stock, mirrored, 7)
    append([stock, mirrored], 10)
    _assert_same_batches(stock, mirrored, 8)
    storages = {key: mirror._storage for key, mirror in mirrored._mirrors.items()}
    append([stock, mirrored], 1)
    _assert_same_batches(stock, mirrored, 9)
    rebuilt = [
        key for key, storage in storages.items() if mirrored._mirrors[key]._storage is not storage
    ]
    assert rebuilt == []


def test_a_truncated_buffer_of_singleton_entries_is_sampled_anew() -> None:
    # Entries such as True and False are the same objects wherever they stand, so the
    # mirror's first/last-entry check cannot see this truncation: the buffer drops its
    # mirrors when it truncates.
    stock, mirrored = AgentBuffer(), MirroredAgentBuffer()
    for buffer in (stock, mirrored):
        buffer[BufferKey.DONE].extend([False] * 10 + [True] * 30 + [False] * 60)
    mirrored.sample_mini_batch(8)
    for buffer in (stock, mirrored):
        buffer.truncate(50)
        buffer[BufferKey.DONE].extend([False] * 60)
    _assert_same_batches(stock, mirrored, 1)

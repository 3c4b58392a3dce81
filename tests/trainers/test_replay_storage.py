"""Compact observation fields: exact rows back, each observation held once, memory checked."""

from __future__ import annotations

import io
import logging
import re

import numpy as np
import pytest
from mlagents.trainers.buffer import AgentBuffer, BufferKey
from mlagents.trainers.exception import TrainerConfigError
from mlagents.trainers.trajectory import ObsUtil

from mlagents_modelreg.trainers import replay, replay_storage
from mlagents_modelreg.trainers.replay import MirroredAgentBuffer
from mlagents_modelreg.trainers.replay_storage import CODECS, NextObservationField, ObservationField


def _frames(count: int, shape=(3, 8, 10), seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.integers(0, 256, size=(count, *shape)).astype(np.float32) / np.float32(255)


def _bits(array: np.ndarray) -> bytes:
    return np.ascontiguousarray(array, dtype=np.float32).tobytes()


@pytest.mark.parametrize(
    ("rows", "dtype"),
    [
        (_frames(4), np.uint8),
        (_frames(4) - _frames(4, seed=1), None),  # frame differences: int16 where exact
        (np.random.default_rng(0).normal(size=(4, 6)).astype(np.float32), np.float32),
        (np.array([[0.0, -0.0]], np.float32), np.float32),  # -0.0 is not 0 / 255
    ],
    ids=["frames", "differences", "floats", "negative-zero"],
)
def test_rows_come_back_bit_for_bit_in_the_narrowest_exact_dtype(rows, dtype) -> None:
    field = ObservationField(capacity=100)
    field.extend(list(rows))
    assert _bits(field.gather(np.arange(len(rows)))) == _bits(rows)
    if dtype is not None:
        assert field.codec.dtype == dtype
    else:
        assert field.codec.dtype in (np.dtype(np.int16), np.dtype(np.float32))


def test_a_row_that_does_not_fit_widens_the_field_and_keeps_the_old_rows() -> None:
    field = ObservationField(capacity=100)
    frames = _frames(3)
    field.extend(list(frames))
    assert field.codec is CODECS[0]
    odd = np.full((1, 3, 8, 10), 0.1234, np.float32)
    field.extend(list(odd))
    assert field.codec.dtype == np.float32
    assert _bits(field.gather(np.arange(4))) == _bits(np.concatenate([frames, odd]))


def test_the_ring_grows_wraps_and_drops_its_oldest_rows(monkeypatch) -> None:
    monkeypatch.setattr(replay_storage, "_CHUNK_BYTES", 64)  # chunks of 32 two-byte rows
    field = ObservationField(capacity=3000)
    rows = _frames(2500, shape=(2,))
    written = 0
    for chunk in np.array_split(rows, 25):
        field.extend(list(chunk))
        written += len(chunk)
        if len(field) > 1500:
            field.drop_oldest(len(field) - 1000)
        kept = rows[written - len(field) : written]
        assert _bits(field.gather(np.arange(len(field)))) == _bits(kept)
        ring = field._ring
        allocated_rows = len(ring.chunks) * ring.chunk_rows
        assert ring.chunk_rows == 32
        assert allocated_rows <= len(field) + 2 * ring.chunk_rows  # dropped chunks are freed


def _append_trajectory(buffer: AgentBuffer, frames: np.ndarray, terminal: bool) -> None:
    """As ML-Agents' Trajectory.to_agentbuffer writes a piece: o_t, and o_t+1 as next."""
    piece = AgentBuffer()
    for t in range(len(frames) - 1):
        piece[ObsUtil.get_name_at(0)].append(frames[t])
        piece[ObsUtil.get_name_at_next(0)].append(frames[t + 1])
        piece[BufferKey.ENVIRONMENT_REWARDS].append(np.float32(t))
        piece[BufferKey.DONE].append(terminal and t == len(frames) - 2)
    piece.resequence_and_append(buffer, training_length=1)


def test_next_observations_refer_to_the_following_row_where_equal() -> None:
    buffer = MirroredAgentBuffer(capacity=10_000)
    plain = AgentBuffer()
    episode = _frames(31)
    for start in range(0, 30, 5):  # pieces of 5 steps, each with its own next observation
        for target in (buffer, plain):
            _append_trajectory(target, episode[start : start + 6], terminal=start == 25)
    next_field = buffer[ObsUtil.get_name_at_next(0)]
    assert isinstance(next_field, NextObservationField)
    # Only the terminal observation is not the observation of a later row.
    assert next_field.own_rows == 1
    all_rows = np.arange(buffer.num_experiences)
    for key in (ObsUtil.get_name_at(0), ObsUtil.get_name_at_next(0)):
        assert _bits(buffer[key].gather(all_rows)) == _bits(np.asarray(plain[key]))


def test_one_step_pieces_link_once_the_next_piece_arrives() -> None:
    buffer = MirroredAgentBuffer(capacity=1000)
    episode = _frames(11)
    for t in range(10):  # time_horizon 1, as the CartPole configs
        _append_trajectory(buffer, episode[t : t + 2], terminal=t == 9)
    next_field = buffer[ObsUtil.get_name_at_next(0)]
    assert next_field.own_rows == 1
    assert _bits(next_field.gather(np.arange(10))) == _bits(episode[1:11])


def test_sampling_equals_ml_agents_buffer_for_the_same_random_state() -> None:
    buffer, plain = MirroredAgentBuffer(capacity=1000), AgentBuffer()
    for seed in range(4):
        for target in (buffer, plain):
            _append_trajectory(target, _frames(9, seed=seed), terminal=seed % 2 == 0)
    for target in (buffer, plain):
        target.truncate(20)
    np.random.seed(3)
    mine = buffer.sample_mini_batch(16)
    np.random.seed(3)
    theirs = plain.sample_mini_batch(16)
    for key in theirs:
        assert _bits(np.asarray(mine[key])) == _bits(np.asarray(theirs[key])), key


def test_saved_buffers_load_both_ways(tmp_path) -> None:
    buffer, plain = MirroredAgentBuffer(capacity=1000), AgentBuffer()
    for target in (buffer, plain):
        _append_trajectory(target, _frames(12), terminal=True)
    for source, destination in ((buffer, AgentBuffer()), (plain, MirroredAgentBuffer(1000))):
        file = io.BytesIO()
        source.save_to_file(file)
        file.seek(0)
        destination.load_from_file(file)
        for key in plain:
            assert _bits(np.asarray(destination[key])) == _bits(np.asarray(plain[key])), key
    loaded_next = destination[ObsUtil.get_name_at_next(0)]
    assert isinstance(loaded_next, NextObservationField) and loaded_next.own_rows == 1


def test_camera_frames_take_about_their_raw_bytes() -> None:
    shape = (9, 84, 84)
    buffer = MirroredAgentBuffer(capacity=400)
    for piece in range(8):
        _append_trajectory(buffer, _frames(51, shape=shape, seed=piece), terminal=piece % 4 == 3)
    # Rows written (what becomes resident: np.empty chunks cost nothing until written).
    stored = sum(
        len(field) * field.row_bytes
        for field in buffer.values()
        if isinstance(field, ObservationField) and not isinstance(field, NextObservationField)
    )
    stored += sum(
        row.nbytes
        for field in buffer.values()
        if isinstance(field, NextObservationField)
        for row in field._own.values()
    )
    raw_frames = buffer.num_experiences * int(np.prod(shape))  # one uint8 frame per step
    assert stored <= 1.3 * raw_frames, stored / raw_frames


def test_a_buffer_that_cannot_fit_is_refused_with_the_size_that_fits(monkeypatch) -> None:
    monkeypatch.setattr(replay, "available_memory_bytes", lambda: 50 * 2**20)
    buffer = MirroredAgentBuffer(capacity=1_000_000)
    _append_trajectory(buffer, _frames(3, shape=(9, 84, 84)), terminal=False)
    with pytest.raises(TrainerConfigError) as error:
        buffer.sample_mini_batch(2)
    message = str(error.value)
    assert message.startswith("hyperparameters.buffer_size: expected a replay buffer that fits")
    assert "got 1000000 transitions" in message and "largest buffer_size that fits" in message
    fits = int(message.rsplit(" ", 1)[1])
    assert 500 < fits < 900  # 50 MiB of 63.5 KiB frames, and a little for the rest


def test_a_buffer_that_fits_says_so_in_the_log_once(monkeypatch, caplog) -> None:
    monkeypatch.setattr(replay, "available_memory_bytes", lambda: 20 * 2**30)
    buffer = MirroredAgentBuffer(capacity=125_000)
    _append_trajectory(buffer, _frames(3, shape=(9, 84, 84)), terminal=False)
    with caplog.at_level(logging.INFO, logger=replay.__name__):
        buffer.sample_mini_batch(2)
        buffer.sample_mini_batch(2)
    (line,) = [r.getMessage() for r in caplog.records if r.getMessage().startswith("Replay")]
    assert line.startswith("Replay buffer: 125000 transitions (buffer_size, or max_steps if ")
    kib, gib = re.search(
        r"of ([0-9.]+) KiB \(([0-9.]+) GiB\) fits in the 20.0 GiB available \(this buffer alone\)",
        line,
    ).groups()
    assert 62.0 <= float(kib) < 63.5  # one 9x84x84 uint8 frame and a little for the rest
    assert float(gib) == pytest.approx(125_000 * float(kib) / 2**20, abs=0.01)

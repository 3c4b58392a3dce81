"""The fast step-message parser gives exactly what protobuf gives, or falls back to protobuf."""

from __future__ import annotations

import numpy as np
import pytest
from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto

from mlagents_modelreg.host.protocol import (
    ObservationHeader,
    StepEncoder,
    brain_parameters,
    output_message,
)
from mlagents_modelreg.host.wire import length_delimited
from mlagents_modelreg.runtime import message_parsing
from mlagents_modelreg.runtime.message_parsing import fast_parsing_available, parse_unity_message


def _host_step(seed: int = 0) -> bytes:
    """A two-behaviour step as the host writes it: vectors, images, ids, dones, a side channel."""
    rng = np.random.default_rng(seed)
    vector = ObservationHeader((5,), (1,), "Vector")
    image = ObservationHeader((3, 4, 6), (1, 2, 2), "Frame")
    first = StepEncoder("A?team=0", [vector, image], brain_parameters("A?team=0", 2, ()))
    second = StepEncoder("B?team=0", [vector], brain_parameters("B?team=0", 0, (3,)))
    entries = [
        first.entry(
            rng.normal(size=3),
            np.array([False, True, False]),
            np.array([False, True, False]),
            [0, 7, 300],
            [
                rng.normal(size=15).astype("<f4").tobytes(),
                (rng.integers(-255, 256, size=216) / 255).astype("<f4").tobytes(),
            ],
        ),
        second.entry(
            np.zeros(1), np.array([False]), np.array([False]), [2], [np.ones(5, "<f4").tobytes()]
        ),
    ]
    return output_message(entries, side_channel=b"side channel bytes", init=b"")


def _with_observation(observation: bytes) -> bytes:
    """A message whose one agent holds the given serialized ObservationProto."""
    agent = length_delimited(13, observation)
    entry = length_delimited(1, b"K?team=0") + length_delimited(2, length_delimited(1, agent))
    rl_output = length_delimited(2, entry)
    return length_delimited(2, length_delimited(1, rl_output))


def test_fast_parsing_is_available_with_the_pinned_pure_python_protobuf() -> None:
    assert fast_parsing_available()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_host_steps_parse_to_the_message_protobuf_gives(seed: int) -> None:
    data = _host_step(seed)
    parsed = parse_unity_message(data)
    expected = UnityMessageProto.FromString(data)
    assert parsed == expected
    assert parsed.SerializeToString() == expected.SerializeToString()
    infos = parsed.unity_output.rl_output.agentInfos
    frame = infos["A?team=0"].value[1].observations[1]
    assert frame.WhichOneof("observation_data") == "float_data"
    assert np.array_equal(
        np.array(frame.float_data.data, dtype=np.float32),
        np.array(
            expected.unity_output.rl_output.agentInfos["A?team=0"]
            .value[1]
            .observations[1]
            .float_data.data,
            dtype=np.float32,
        ),
    )


def test_special_float_values_survive_bit_for_bit() -> None:
    values = np.array([0.0, -0.0, np.inf, -np.inf, 1e-45, 3.4e38, np.nan], dtype="<f4")
    observation = length_delimited(1, b"\x07") + length_delimited(
        4, length_delimited(1, values.tobytes())
    )
    parsed = parse_unity_message(_with_observation(observation))
    read = np.array(
        parsed.unity_output.rl_output.agentInfos["K?team=0"]
        .value[0]
        .observations[0]
        .float_data.data,
        dtype="<f4",
    )
    assert read.tobytes() == values.tobytes()


def test_a_message_without_agents_and_an_empty_message_parse() -> None:
    for data in (b"", length_delimited(1, b"\x08\xc8\x01")):
        assert parse_unity_message(data) == UnityMessageProto.FromString(data)


def _spy_fallback(monkeypatch: pytest.MonkeyPatch) -> list[bytes]:
    calls: list[bytes] = []
    original = message_parsing.UnityMessageProto

    class Spy:
        @staticmethod
        def FromString(data: bytes) -> UnityMessageProto:  # noqa: N802 (protobuf's name)
            calls.append(data)
            return original.FromString(data)

    monkeypatch.setattr(message_parsing, "UnityMessageProto", Spy)
    return calls


@pytest.mark.parametrize(
    "observation",
    [
        # float_data twice: the second merges into the first (values appended).
        length_delimited(4, length_delimited(1, b"\x00\x00\x80?"))
        + length_delimited(4, length_delimited(1, b"\x00\x00\x00@")),
        # compressed_data after float_data: the oneof keeps the last one.
        length_delimited(4, length_delimited(1, b"\x00\x00\x80?")) + length_delimited(3, b"png"),
        # floats not packed (tag 0x0d per element), which protobuf also accepts.
        length_delimited(4, b"\x0d\x00\x00\x80?\x0d\x00\x00\x00@"),
    ],
    ids=["merged-float-data", "oneof-switch", "unpacked-floats"],
)
def test_unusual_encodings_fall_back_to_protobuf(
    observation: bytes, monkeypatch: pytest.MonkeyPatch
) -> None:
    data = _with_observation(observation)
    calls = _spy_fallback(monkeypatch)
    parsed = parse_unity_message(data)
    assert calls == [data], "expected the whole message to go to protobuf"
    assert parsed == UnityMessageProto.FromString(data)


@pytest.mark.parametrize("repeated", ["map-entry", "unity-output"])
def test_repeated_keys_and_merged_outputs_fall_back_to_protobuf(
    repeated: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    observation = length_delimited(13, length_delimited(4, length_delimited(1, b"\x00\x00\x80?")))
    entry = length_delimited(1, b"K?team=0") + length_delimited(2, length_delimited(1, observation))
    if repeated == "map-entry":  # the same key twice in one map: the last entry wins
        rl_output = length_delimited(2, entry) + length_delimited(2, entry)
        data = length_delimited(2, length_delimited(1, rl_output))
    else:  # two unity_output fields: protobuf merges them
        data = 2 * length_delimited(2, length_delimited(1, length_delimited(2, entry)))
    calls = _spy_fallback(monkeypatch)
    parsed = parse_unity_message(data)
    assert calls == [data]
    assert parsed == UnityMessageProto.FromString(data)


def test_truncated_bytes_raise_as_protobuf_does() -> None:
    data = _host_step()[:-7]
    with pytest.raises(Exception) as protobuf_error:
        UnityMessageProto.FromString(data)
    with pytest.raises(type(protobuf_error.value)):
        parse_unity_message(data)

"""uint8 images travel as PNGs and reach the trainer bit for bit as the float path sends them."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces
from mlagents_envs.base_env import (
    ActionSpec,
    BehaviorSpec,
    DimensionProperty,
    ObservationSpec,
    ObservationType,
)
from mlagents_envs.communicator_objects.observation_pb2 import PNG
from mlagents_envs.rpc_utils import steps_from_proto

from mlagents_modelreg.host.behaviors import BehaviorSpaces
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.protocol import (
    StepEncoder,
    behavior_key,
    brain_parameters,
    capabilities,
    output_message,
)
from mlagents_modelreg.host.spaces import BehaviorAdapter
from mlagents_modelreg.runtime.message_parsing import parse_unity_message

KEY = behavior_key("Camera")


def _adapter(observation_space: spaces.Space, png_images: bool) -> BehaviorAdapter:
    behavior = BehaviorSpaces("Camera", observation_space, spaces.Discrete(2), ())
    return BehaviorAdapter.from_spaces(behavior, png_images=png_images)


def _trainer_view(adapter: BehaviorAdapter, observation: object, count: int) -> list[np.ndarray]:
    """What ML-Agents' UnityEnvironment makes of one step: the decision steps' observations."""
    headers = [o.header for o in adapter.observations]
    encoder = StepEncoder(KEY, headers, brain_parameters(KEY, 0, (2,)))
    rows = adapter.observation_rows(observation, count)
    entry = encoder.entry(
        np.zeros(count), np.zeros(count, bool), np.zeros(count, bool), list(range(count)), rows
    )
    message = parse_unity_message(output_message([entry]))
    agents = message.unity_output.rl_output.agentInfos[KEY].value
    spec = BehaviorSpec(
        [
            ObservationSpec(
                h.shape,
                tuple(DimensionProperty(d) for d in h.dimension_properties),
                ObservationType.DEFAULT,
                h.name,
            )
            for h in headers
        ],
        ActionSpec.create_discrete((2,)),
    )
    decisions, _ = steps_from_proto(agents, spec)
    for agent in agents:
        for proto, header in zip(agent.observations, headers, strict=True):
            assert (proto.compression_type == PNG) == header.png
    return decisions.obs


@pytest.mark.parametrize("channels", [1, 3, 4, 9])
def test_png_images_reach_the_trainer_as_the_float_path_sends_them(channels: int) -> None:
    space = spaces.Box(0, 255, (12, 17, channels), np.uint8)
    rng = np.random.default_rng(channels)
    frames = rng.integers(0, 256, size=(3, 12, 17, channels), dtype=np.uint8)
    size = 12 * 17 * channels
    every_value = np.resize(np.arange(256, dtype=np.uint8), size)  # 0..255, then again
    frames[0] = every_value.reshape(12, 17, channels)
    png_obs = _trainer_view(_adapter(space, png_images=True), frames, 3)
    float_obs = _trainer_view(_adapter(space, png_images=False), frames, 3)
    assert png_obs[0].dtype == float_obs[0].dtype == np.float32
    assert png_obs[0].shape == (3, channels, 12, 17)
    assert png_obs[0].tobytes() == float_obs[0].tobytes()
    expected = (frames.transpose(0, 3, 1, 2).astype(np.float32) / np.float32(255)).tobytes()
    assert png_obs[0].tobytes() == expected


def test_float_images_and_vectors_beside_a_png_image_stay_floats() -> None:
    space = spaces.Tuple(
        (
            spaces.Box(0, 255, (8, 8, 3), np.uint8),
            spaces.Box(-1.0, 1.0, (8, 8, 3), np.float32),
            spaces.Box(-5.0, 5.0, (4,), np.float32),
        )
    )
    adapter = _adapter(space, png_images=True)
    assert [o.header.png for o in adapter.observations] == [True, False, False]
    sample = tuple(np.stack([s.sample() for _ in range(2)]) for s in space.spaces)
    obs = _trainer_view(adapter, sample, 2)
    assert obs[0].tobytes() == (sample[0].transpose(0, 3, 1, 2) / np.float32(255)).tobytes()
    assert obs[1].tobytes() == sample[1].transpose(0, 3, 1, 2).astype(np.float32).tobytes()
    assert obs[2].tobytes() == sample[2].astype(np.float32).tobytes()


def test_integers_of_another_dtype_go_as_png_and_other_values_are_refused() -> None:
    adapter = _adapter(spaces.Box(0, 255, (5, 6, 3), np.uint8), png_images=True)
    as_int = np.full((1, 5, 6, 3), 200, dtype=np.int64)
    assert _trainer_view(adapter, as_int, 1)[0].max() == np.float32(200) / np.float32(255)
    for bad in (np.full((1, 5, 6, 3), 256.0), np.full((1, 5, 6, 3), 0.5), -as_int):
        with pytest.raises(HostError, match="expected integers from 0 to 255"):
            adapter.observation_rows(bad, 1)


def test_the_host_says_it_sends_png_and_checks_the_trainer_reads_them() -> None:
    from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto

    from mlagents_modelreg.host.protocol import decode_initialization_input

    offered = capabilities()
    assert offered.concatenatedPngObservations and offered.compressedChannelMapping
    for png, mapping, expected in [(True, True, True), (True, False, False), (False, True, False)]:
        reply = UnityMessageProto()
        reply.header.status = 200
        trainer = reply.unity_input.rl_initialization_input.capabilities
        trainer.concatenatedPngObservations = png
        trainer.compressedChannelMapping = mapping
        decoded = decode_initialization_input(reply.SerializeToString())
        assert decoded.png_observations is expected

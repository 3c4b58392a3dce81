"""The environment host against ML-Agents' own Python side (UnityEnvironment).

Each test launches the host as mlagents-learn would launch a Unity build, through a small
launcher script that serves one of the fake vector envs of ``fixtures.echo_envs`` (the host
imports them with ``--factory fixtures.echo_envs:<factory>``).
"""

from __future__ import annotations

import os
import re
import stat
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fixtures.echo_envs import ACTION_SIZE, OBS_SIZE
from mlagents_learn_helpers import free_port, launcher

REPO = Path(__file__).resolve().parents[2]
TESTS = Path(__file__).resolve().parents[1]


def _launcher(directory: Path, name: str, factory: str, areas_per_build: int = 4) -> Path:
    """Writes an executable launcher serving one of fixtures.echo_envs' factories as `name`."""
    return launcher(directory / name, name, f"fixtures.echo_envs:{factory}", areas=areas_per_build)


@contextmanager
def _unity_env(launcher: Path, tmp_path: Path, **kwargs: Any) -> Iterator[Any]:
    from mlagents_envs.environment import UnityEnvironment

    kwargs.setdefault("timeout_wait", 10)
    env = UnityEnvironment(
        file_name=str(launcher), base_port=free_port(), log_folder=str(tmp_path), **kwargs
    )
    try:
        yield env
    finally:
        env.close()


def _step(env: Any, name: str, continuous: np.ndarray | None = None) -> None:
    from mlagents_envs.base_env import ActionTuple

    if continuous is not None:
        env.set_actions(name, ActionTuple(continuous=continuous.astype(np.float32)))
    env.step()


def _log(tmp_path: Path) -> str:
    return (tmp_path / "Player-0.log").read_text()


@pytest.fixture
def echo(tmp_path: Path) -> Path:
    return _launcher(tmp_path, "Echo", "make_echo_env")


def test_echo_env_has_vector_spec_and_one_agent_per_slot(echo: Path, tmp_path: Path) -> None:
    from mlagents_envs.base_env import DimensionProperty

    with _unity_env(echo, tmp_path, num_areas=2) as env:
        env.reset()
        spec = env.behavior_specs["Echo?team=0"]
        decisions, terminals = env.get_steps("Echo?team=0")
    (obs_spec,) = spec.observation_specs
    assert obs_spec.shape == (OBS_SIZE,)
    assert obs_spec.dimension_property == (DimensionProperty.NONE,)
    assert spec.action_spec.continuous_size == ACTION_SIZE
    assert spec.action_spec.discrete_branches == ()
    assert len(decisions) == 8 and len(terminals) == 0  # 4 areas per build x num_areas 2
    np.testing.assert_array_equal(decisions.obs[0][:, 0], np.arange(8))
    assert len(set(decisions.agent_id)) == 8


def test_rewards_dones_and_new_ids_follow_the_episodes(echo: Path, tmp_path: Path) -> None:
    name = "Echo?team=0"
    with _unity_env(echo, tmp_path) as env:
        env.reset()
        decisions, _ = env.get_steps(name)
        first_ids = dict(zip(decisions.obs[0][:, 0].astype(int), decisions.agent_id, strict=True))
        _step(env, name)
        _step(env, name)  # slot 0 ends after 2 decisions (terminated), slot 1 after 3
        decisions, terminals = env.get_steps(name)
        np.testing.assert_allclose(decisions.reward, 1.0 + 0.01 * decisions.obs[0][:, 0])
        assert list(terminals.obs[0][:, 0]) == [0.0]
        assert terminals.agent_id[0] == first_ids[0]
        assert not terminals.interrupted[0]
        assert terminals.reward[0] == pytest.approx(1.0)
        assert first_ids[0] not in decisions.agent_id

        _step(env, name)  # slot 0 restarts under a new id; slot 1 is truncated
        decisions, terminals = env.get_steps(name)
        slot0 = decisions.obs[0][:, 0] == 0
        assert decisions.agent_id[slot0][0] not in first_ids.values()
        assert decisions.obs[0][slot0, 1][0] == 0.0  # reset observation...
        assert decisions.reward[slot0][0] == 0.0  # ...with reward 0
        assert list(terminals.obs[0][:, 0]) == [1.0]
        assert terminals.interrupted[0]
        assert terminals.agent_id[0] == first_ids[1]


def test_reset_starts_new_episodes_under_new_ids(echo: Path, tmp_path: Path) -> None:
    name = "Echo?team=0"
    with _unity_env(echo, tmp_path) as env:
        env.reset()
        _step(env, name)
        before = set(env.get_steps(name)[0].agent_id)
        env.reset()
        decisions, terminals = env.get_steps(name)
    assert len(decisions) == 4 and len(terminals) == 0
    assert not before & set(decisions.agent_id)
    np.testing.assert_array_equal(decisions.obs[0][:, 1], 0.0)


def test_each_action_reaches_the_slot_of_its_agent(echo: Path, tmp_path: Path) -> None:
    name = "Echo?team=0"
    with _unity_env(echo, tmp_path) as env:
        env.reset()
        for _ in range(6):
            decisions, _ = env.get_steps(name)
            ids = decisions.agent_id
            sent = {int(i): np.array([i * 0.001, -(i % 7) * 0.1], np.float32) for i in ids}
            _step(env, name, np.stack([sent[int(i)] for i in ids]))
            after, terminals = env.get_steps(name)
            for steps in (after, terminals):
                for k, agent_id in enumerate(steps.agent_id):
                    if int(agent_id) in sent:
                        np.testing.assert_allclose(steps.obs[0][k, 5:], sent[int(agent_id)])


def test_same_seed_same_stream_other_seed_other_stream(echo: Path, tmp_path: Path) -> None:
    def rollout(seed: int) -> np.ndarray:
        with _unity_env(echo, tmp_path, seed=seed) as env:
            env.reset()
            draws = [env.get_steps("Echo?team=0")[0].obs[0][:, 2]]
            for _ in range(4):
                _step(env, "Echo?team=0")
                draws.append(env.get_steps("Echo?team=0")[0].obs[0][:, 2])
        return np.concatenate(draws)

    first = rollout(7)
    np.testing.assert_array_equal(first, rollout(7))
    assert not np.array_equal(first, rollout(8))


def test_environment_parameters_reach_the_env_at_the_next_reset(echo: Path, tmp_path: Path) -> None:
    from mlagents_envs.side_channel.environment_parameters_channel import (
        EnvironmentParametersChannel,
    )

    name = "Echo?team=0"
    channel = EnvironmentParametersChannel()
    channel.set_float_parameter("mass", 2.5)
    with _unity_env(echo, tmp_path, side_channels=[channel]) as env:
        env.reset()
        np.testing.assert_allclose(env.get_steps(name)[0].obs[0][:, 3], 2.5)
        channel.set_uniform_sampler_parameters("mass", 10.0, 20.0, seed=3)
        masses = []
        for _ in range(12):
            _step(env, name)
            decisions, _ = env.get_steps(name)
            restarted = decisions.obs[0][:, 1] == 0
            masses.extend(decisions.obs[0][restarted, 3])
    assert masses and all(10.0 <= m <= 20.0 for m in masses)
    assert len(set(masses)) > 1


def test_discrete_actions_reach_the_env_with_their_branches(tmp_path: Path) -> None:
    from mlagents_envs.base_env import ActionTuple

    name = "Discrete?team=0"
    launcher = _launcher(tmp_path, "Discrete", "make_multidiscrete_env", areas_per_build=3)
    with _unity_env(launcher, tmp_path) as env:
        env.reset()
        assert env.behavior_specs[name].action_spec.discrete_branches == (3, 4)
        decisions, _ = env.get_steps(name)
        chosen = np.array([[2, 3], [1, 0], [0, 2]], dtype=np.int32)
        env.set_actions(name, ActionTuple(discrete=chosen))
        env.step()
        decisions, _ = env.get_steps(name)
    np.testing.assert_array_equal(decisions.obs[0][:, 5:7], chosen)


def test_tuple_observations_and_channel_first_images(tmp_path: Path) -> None:
    from mlagents_envs.base_env import ActionTuple

    name = "Image?team=0"
    launcher = _launcher(tmp_path, "Image", "make_image_env", areas_per_build=2)
    with _unity_env(launcher, tmp_path) as env:
        env.reset()
        spec = env.behavior_specs[name]
        env.set_actions(name, ActionTuple(discrete=np.array([[0], [2]], dtype=np.int32)))
        env.step()
        decisions, _ = env.get_steps(name)
    assert [o.shape for o in spec.observation_specs] == [(3,), (3, 4, 5)]
    assert spec.action_spec.discrete_branches == (3,)
    np.testing.assert_array_equal(decisions.obs[0][:, 0], [1, 3])  # Discrete(3, start=1)
    np.testing.assert_array_equal(decisions.obs[1][:, 0], 1.0)  # uint8 255 -> 1.0
    np.testing.assert_array_equal(decisions.obs[1][:, 1], 0.0)


def test_close_ends_the_host_with_exit_code_zero(echo: Path, tmp_path: Path) -> None:
    with _unity_env(echo, tmp_path, additional_args=["-screen-width", "84", "--odd"]) as env:
        env.reset()
        _step(env, "Echo?team=0")
        process = env._process  # the only handle UnityEnvironment keeps
    assert process.returncode == 0
    log = _log(tmp_path)
    # UnityEnvironment.close() queues status 400 and stops its gRPC server at once, without
    # grace: on a loaded machine the stop can cancel the host's pending call before the 400
    # reaches it. Both are the trainer closing; neither is a failure.
    assert re.search(r"the trainer closed the (environment \(status 400\)|connection)", log), log
    assert "ignoring arguments ['-screen-width', '84', '--odd']" in log


@pytest.mark.parametrize(
    ("factory", "message"),
    [
        ("make_failing_env", "behaviour 'Broken': env.step raised RuntimeError: boom"),
        ("make_bad_obs_env", "observation 0: expected shape (4, 7), got (4, 6)"),
    ],
)
def test_env_failure_stops_unity_environment_and_is_logged(
    tmp_path: Path, factory: str, message: str
) -> None:
    from mlagents_envs.exception import UnityEnvironmentException

    launcher = _launcher(tmp_path, "Broken", factory)
    with _unity_env(launcher, tmp_path) as env:
        env.reset()
        start = time.monotonic()
        with pytest.raises(UnityEnvironmentException, match="return code 1"):
            for _ in range(5):
                _step(env, "Broken?team=0")
        assert time.monotonic() - start < 5.0
    assert message in _log(tmp_path)


def test_unsupported_space_is_reported_at_launch(tmp_path: Path) -> None:
    from mlagents_envs.exception import UnityEnvironmentException

    launcher = _launcher(tmp_path, "Odd", "make_unsupported_env")
    with (
        _unity_env(launcher, tmp_path) as env,
        pytest.raises(UnityEnvironmentException, match="return code 1"),
    ):
        env.reset()
    assert "behaviour 'Odd': action space: expected a rank-1 Box, a Discrete or a rank-1 " in (
        _log(tmp_path)
    )
    assert "MultiDiscrete, got Dict" in _log(tmp_path)


def test_a_launcher_without_a_factory_is_refused(tmp_path: Path) -> None:
    from mlagents_envs.exception import UnityEnvironmentException

    path = tmp_path / "Nameless"
    path.write_text(
        "#!/bin/sh\n"
        f'PYTHONPATH="{REPO}" exec "{sys.executable}" -m mlagents_modelreg.host 3DBall "$@"\n'
    )
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    with (
        _unity_env(path, tmp_path) as env,
        pytest.raises(UnityEnvironmentException, match="return code 1"),
    ):
        env.reset()
    assert "behaviour '3DBall': --factory: expected the 'package.module:function' that builds " in (
        _log(tmp_path)
    )


def test_host_gives_up_when_no_trainer_answers(tmp_path: Path) -> None:
    log_file = tmp_path / "nested" / "host.log"
    env = dict(os.environ, PYTHONPATH=f"{REPO}:{TESTS}")
    args = [sys.executable, "-m", "mlagents_modelreg.host", "Echo", "--factory"]
    args += ["fixtures.echo_envs:make_echo_env", "--mlagents-port", str(free_port())]
    args += ["--timeout", "1", "-logFile", str(log_file)]
    result = subprocess.run(args, env=env, capture_output=True, text=True, timeout=30)
    assert result.returncode == 3
    assert "the trainer stopped answering" in result.stderr
    assert "the trainer stopped answering" in log_file.read_text()


def test_a_connected_host_waits_for_a_busy_trainer_past_its_timeout(
    echo: Path, tmp_path: Path
) -> None:
    # As a Unity build does: a trainer can be busy for minutes between two steps (a burst of
    # updates, saving a large replay buffer). A HalfCheetah source's host once gave up after
    # 300 s, and ML-Agents restarted it in mid-episode.
    with _unity_env(echo, tmp_path, additional_args=["--timeout", "1"]) as env:
        env.reset()
        name = next(iter(env.behavior_specs))
        time.sleep(2.5)
        _step(env, name)
        decision_steps, terminal_steps = env.get_steps(name)
        assert len(decision_steps) + len(terminal_steps) > 0
    assert "stopped answering" not in _log(tmp_path)


def test_a_connected_host_exits_when_the_trainer_stops_in_the_middle_of_a_call(
    echo: Path, tmp_path: Path
) -> None:
    # Without a deadline after the first reply, a trainer that goes away without a word
    # (its gRPC server stopped, as when its process dies) must still end the host at once.
    with _unity_env(echo, tmp_path, additional_args=["--timeout", "1"]) as env:
        env.reset()
        env._communicator.server.stop(None)  # no shutdown message, unlike env.close()
        assert env._process.wait(timeout=20) == 0
    assert "the trainer closed the connection" in _log(tmp_path)


def test_host_exits_when_its_parent_dies(tmp_path: Path) -> None:
    log_file = tmp_path / "host.log"
    env = dict(os.environ, PYTHONPATH=f"{REPO}:{TESTS}")
    host = [sys.executable, "-m", "mlagents_modelreg.host", "Echo", "--factory"]
    host += ["fixtures.echo_envs:make_echo_env", "--mlagents-port", str(free_port())]
    host += ["--timeout", "60", "-logFile", str(log_file)]
    # The parent starts the host and exits once the host runs (it has opened its log),
    # orphaning it. Waiting for the log keeps this right on a loaded machine.
    parent = (
        "import os, subprocess, time; subprocess.Popen(" + repr(host) + ")\n"
        "deadline = time.monotonic() + 60\n"
        "while time.monotonic() < deadline and not os.path.exists(" + repr(str(log_file)) + "):\n"
        "    time.sleep(0.05)\n"
        "time.sleep(0.5)\n"
    )
    subprocess.run([sys.executable, "-c", parent], env=env, check=True, timeout=90)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        if log_file.exists() and "is gone; exiting" in log_file.read_text():
            break
        time.sleep(0.1)
    assert "is gone; exiting" in log_file.read_text()


@pytest.mark.parametrize(
    ("launcher", "shapes"), [("3DBall", [(8,)]), ("3DBallHard", [(27,), (18,)])]
)
def test_ball3d_launchers_serve_twelve_areas(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, launcher: str, shapes: list
) -> None:
    pytest.importorskip("mlagents_modelreg.envs.ball3d")
    monkeypatch.setenv("MLAGENTS_MODELREG_PYTHON", sys.executable)
    path = REPO / "envs" / launcher
    assert path.stat().st_mode & stat.S_IXUSR
    with _unity_env(path, tmp_path, seed=1) as env:
        env.reset()
        spec = env.behavior_specs[f"{launcher}?team=0"]
        _step(env, f"{launcher}?team=0", np.zeros((12, 2)))
        decisions, terminals = env.get_steps(f"{launcher}?team=0")
    assert [o.shape for o in spec.observation_specs] == shapes
    assert spec.action_spec.continuous_size == 2
    assert len(decisions) + len(terminals) == 12


def test_step_encoder_matches_the_protobuf_classes() -> None:
    from mlagents_envs.communicator_objects.agent_info_pb2 import AgentInfoProto
    from mlagents_envs.communicator_objects.observation_pb2 import ObservationProto
    from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto

    from mlagents_modelreg.host.protocol import ObservationHeader, StepEncoder, brain_parameters

    headers = [ObservationHeader((3,), (1,), "V"), ObservationHeader((2, 1, 2), (1, 2, 2), "C")]
    encoder = StepEncoder("B?team=0", headers, brain_parameters("B?team=0", 2, ()))
    rows = [np.arange(6, dtype=np.float32).reshape(2, 3), np.ones((2, 4), np.float32)]
    rewards = np.array([0.5, -1.0], np.float32)
    done, max_step = np.array([False, True]), np.array([False, True])
    row_bytes = [r.tobytes() for r in rows]
    encoded = encoder.encode(rewards, done, max_step, [0, 300], row_bytes, b"sc", [0, 7])

    expected = UnityMessageProto()
    expected.header.status = 200
    brain = expected.unity_output.rl_initialization_output.brain_parameters.add()
    brain.brain_name = "B?team=0"
    brain.is_training = True
    brain.action_spec.num_continuous_actions = 2
    output = expected.unity_output.rl_output
    output.side_channel = b"sc"
    for i in range(2):
        info = AgentInfoProto(
            reward=rewards[i],
            done=done[i],
            max_step_reached=max_step[i],
            id=[0, 300][i],
            group_id=[0, 7][i],
        )
        for header, row in zip(headers, rows, strict=True):
            info.observations.append(
                ObservationProto(
                    shape=header.shape,
                    dimension_properties=header.dimension_properties,
                    name=header.name,
                    float_data=ObservationProto.FloatData(data=row[i].tolist()),
                )
            )
        output.agentInfos["B?team=0"].value.append(info)
    assert UnityMessageProto.FromString(encoded) == expected
    # The brain parameters ride on the first output only.
    again = UnityMessageProto.FromString(encoder.encode(rewards, done, max_step, [1, 2], row_bytes))
    assert not again.unity_output.HasField("rl_initialization_output")


def test_output_message_holds_one_entry_and_one_brain_per_behaviour() -> None:
    from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto

    from mlagents_modelreg.host.protocol import (
        ObservationHeader,
        StepEncoder,
        brain_parameters,
        output_message,
    )

    header = ObservationHeader((2,), (1,), "V")
    encoders = {
        key: StepEncoder(key, [header], brain_parameters(key, 0, (3,)))
        for key in ("A?team=0", "B?team=0")
    }
    rows = [np.ones((1, 2), np.float32).tobytes()]
    flags = np.zeros(1, dtype=bool)
    entries = [
        encoder.entry(np.ones(1), flags, flags, [agent_id], rows, [agent_id])
        for agent_id, encoder in enumerate(encoders.values(), start=5)
    ]
    init = b"".join(encoder.take_brain_parameters() for encoder in encoders.values())
    message = UnityMessageProto.FromString(output_message(entries, b"", init))
    output = message.unity_output
    assert [b.brain_name for b in output.rl_initialization_output.brain_parameters] == list(
        encoders
    )
    assert {key: [i.id for i in v.value] for key, v in output.rl_output.agentInfos.items()} == {
        "A?team=0": [5],
        "B?team=0": [6],
    }
    assert output.rl_output.agentInfos["B?team=0"].value[0].group_id == 6


def test_trainer_input_decoder_reads_what_unity_environment_writes() -> None:
    from mlagents_envs.communicator_objects.agent_action_pb2 import AgentActionProto
    from mlagents_envs.communicator_objects.command_pb2 import RESET
    from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto

    from mlagents_modelreg.host.protocol import action_keys, decode_trainer_input

    message = UnityMessageProto()
    message.header.status = 200
    rl_input = message.unity_input.rl_input
    rl_input.command = RESET
    rl_input.side_channel = b"abc"
    for key in ("Other?team=0", "B?team=0", "C?team=0"):
        for k in range(3 if key != "C?team=0" else 1):
            action = AgentActionProto(continuous_actions=[k, -k], discrete_actions=[k, -1])
            rl_input.agent_actions[key].value.append(action)
    decoded = decode_trainer_input(message.SerializeToString(), action_keys(["B", "C"]))
    assert (decoded.status, decoded.command, decoded.side_channel) == (200, RESET, b"abc")
    assert sorted(decoded.actions) == ["B", "C"]
    actions = decoded.actions["B"]
    assert len(actions) == 3 and len(decoded.actions["C"]) == 1
    values = np.frombuffer(b"".join(actions.continuous), "<f4")
    np.testing.assert_array_equal(values, [0, 0, 1, -1, 2, -2])
    assert actions.discrete == [[0, -1], [1, -1], [2, -1]]

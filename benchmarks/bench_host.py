"""Steps/s of a vector env stepped directly vs through the host and UnityEnvironment.

The host loop is also timed alone, against canned trainer replies (no gRPC, no ML-Agents).
The host path is what mlagents-learn runs: UnityEnvironment (ML-Agents' Python side, gRPC
server) launches the host, which serves the env; each step sets random actions for the
deciding agents, as a trainer does. The difference is the per-step cost of the protocol, split
by the host's own timings (logged when it exits) into host-side and trainer-side work.

Usage: python benchmarks/bench_host.py [--steps 2000] [--envs fake,3DBall,3DBallHard]
[--fake-slots 12,120]
"""

from __future__ import annotations

import argparse
import re
import stat
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from mlagents_modelreg.launchers.via_host import free_port

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = Path(__file__).resolve().parent
EPISODE_LENGTH = 100


class ConstantVectorEnv(VectorEnv):
    """A near-free NEXT_STEP env: 8 constant floats, 2 actions, staggered 100-step episodes."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int) -> None:
        self.num_envs = num_envs
        self.single_observation_space = spaces.Box(-1, 1, (8,), np.float32)
        self.single_action_space = spaces.Box(-1, 1, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._obs = np.full((num_envs, 8), 0.5, dtype=np.float32)
        self._t = np.arange(num_envs) % EPISODE_LENGTH
        self._reward = np.full(num_envs, 0.1)
        self._autoreset = np.zeros(num_envs, dtype=bool)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple:
        self._t[:] = np.arange(self.num_envs) % EPISODE_LENGTH
        self._autoreset[:] = False
        return self._obs.copy(), {}

    def step(self, actions: np.ndarray) -> tuple:
        self._t = np.where(self._autoreset, 0, self._t + 1)
        truncated = self._t >= EPISODE_LENGTH
        reward = np.where(self._autoreset, 0.0, self._reward)
        self._autoreset = truncated
        return self._obs.copy(), reward, np.zeros(self.num_envs, dtype=bool), truncated, {}


class EndlessVectorEnv(ConstantVectorEnv):
    """ConstantVectorEnv without episode ends, so every agent decides at every step."""

    def step(self, actions: np.ndarray) -> tuple:
        flags = np.zeros(self.num_envs, dtype=bool)
        return self._obs.copy(), self._reward, flags, flags, {}


def make_constant_env(name: str, *, num_areas: int, seed: int | None) -> VectorEnv:
    """Factory of ConstantVectorEnv with num_areas slots."""
    return ConstantVectorEnv(num_areas)


def _make_direct(name: str, slots: int) -> VectorEnv:
    if name == "fake":
        return ConstantVectorEnv(slots)
    from mlagents_modelreg.launchers.factory import make_for_launcher

    env = make_for_launcher(REPO / "envs" / name, seed=0)
    assert isinstance(env, VectorEnv), f"{name}: serves several behaviours"
    return env


def _random_actions(env: VectorEnv, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32)


def bench_direct(name: str, slots: int, steps: int) -> float:
    """Vector steps/s of the env stepped directly with random actions."""
    env = _make_direct(name, slots)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(_random_actions(env, rng))
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def _launcher(directory: Path, name: str, slots: int) -> Path:
    if name != "fake":
        return REPO / "envs" / name
    script = directory / "Fake"
    script.write_text(
        "#!/bin/sh\n"
        f'PYTHONPATH="{REPO}:{SCRIPTS}" exec "{sys.executable}" -m mlagents_modelreg.host Fake '
        f'--factory bench_host:make_constant_env --areas-per-build {slots} "$@"\n'
    )
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return script


def bench_hosted(name: str, slots: int, steps: int) -> tuple[float, str]:
    """Vector steps/s through UnityEnvironment and the host, and the host's own timings."""
    from mlagents_envs.base_env import ActionTuple
    from mlagents_envs.environment import UnityEnvironment

    with tempfile.TemporaryDirectory() as tmp:
        env = UnityEnvironment(
            file_name=str(_launcher(Path(tmp), name, slots)),
            base_port=free_port(),
            log_folder=tmp,
            timeout_wait=30,
        )
        env.reset()
        behavior = next(iter(env.behavior_specs))
        rng = np.random.default_rng(0)

        def one_step() -> None:
            decisions, _ = env.get_steps(behavior)
            actions = rng.uniform(-1, 1, (len(decisions), 2)).astype(np.float32)
            env.set_actions(behavior, ActionTuple(continuous=actions))
            env.step()

        for _ in range(50):  # warm-up
            one_step()
        start = time.perf_counter()
        for _ in range(steps):
            one_step()
        elapsed = time.perf_counter() - start
        env.close()
        log = (Path(tmp) / "Player-0.log").read_text()
    match = re.findall(r"served \d+ steps: (.*)", log)
    return steps / elapsed, match[-1] if match else "no host timings"


class _CannedTrainer:
    """Answers the host like UnityEnvironment would, from pre-serialized messages."""

    def __init__(self, behavior: str, agents: int, steps: int) -> None:
        from mlagents_envs.communicator_objects.agent_action_pb2 import AgentActionProto
        from mlagents_envs.communicator_objects.command_pb2 import RESET, STEP
        from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto

        def reply(command: int) -> bytes:
            message = UnityMessageProto()
            message.header.status = 200
            rl_input = message.unity_input.rl_input
            rl_input.command = command
            for _ in range(agents):
                values = [0.1, -0.2]
                action = AgentActionProto(
                    continuous_actions=values, vector_actions_deprecated=values
                )
                rl_input.agent_actions[f"{behavior}?team=0"].value.append(action)
            return message.SerializeToString()

        init = UnityMessageProto()
        init.header.status = 200
        init.unity_input.rl_initialization_input.seed = 0
        closing = UnityMessageProto()
        closing.header.status = 400
        self._replies = [init.SerializeToString(), reply(RESET)] + [reply(STEP)] * steps
        self._replies.append(closing.SerializeToString())
        self._next = 0

    def exchange(self, payload: bytes, *, timeout_s: float | None = None) -> bytes:
        self._next += 1
        return self._replies[self._next - 1]


def bench_host_loop(slots: int, steps: int) -> float:
    """Steps/s of the host loop alone: canned trainer replies, no gRPC, a near-free env."""
    from mlagents_modelreg.host.serve import Host

    host = Host(
        "Fake",
        lambda num_areas, seed: EndlessVectorEnv(slots),
        _CannedTrainer("Fake", slots, steps),
    )
    start = time.perf_counter()
    host.run()
    return steps / (time.perf_counter() - start)


def main() -> None:
    """Runs the benchmark and prints one block per env."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--envs", default="fake,3DBall,3DBallHard")
    parser.add_argument("--fake-slots", default="12,120")
    args = parser.parse_args()
    cases: list[tuple[str, int]] = []
    for name in args.envs.split(","):
        if name == "fake":
            cases += [("fake", int(s)) for s in args.fake_slots.split(",")]
        else:
            try:
                import mlagents_modelreg.envs.ball3d  # noqa: F401
            except ImportError:
                print(f"{name}: skipped (mlagents_modelreg.envs.ball3d not importable)")
                continue
            cases.append((name, 12))
    for slots in sorted({s for name, s in cases if name == "fake"}):
        loop = bench_host_loop(slots, args.steps * 5)
        print(
            f"host loop alone ({slots} agents): {loop:.0f} steps/s ({1e6 / loop:.0f} us per step)"
        )
    for name, slots in cases:
        direct = bench_direct(name, slots, args.steps)
        hosted, host_timings = bench_hosted(name, slots, args.steps)
        overhead_us = (1 / hosted - 1 / direct) * 1e6
        print(f"{name} ({slots} agents), {args.steps} steps")
        print(
            f"  direct vector env      {direct:10.0f} steps/s  ({direct * slots:.0f} agent-steps/s)"
        )
        print(
            f"  via host + UnityEnv    {hosted:10.0f} steps/s  ({hosted * slots:.0f} agent-steps/s)"
        )
        print(
            f"  overhead per step      {overhead_us:10.0f} us    "
            f"({overhead_us / slots:.1f} us per agent decision)"
        )
        print(f"  host timings: {host_timings}")


if __name__ == "__main__":
    main()

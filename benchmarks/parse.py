"""Milliseconds to parse and read one step message: ML-Agents' way against this package's.

For step messages of the shapes our launchers send (written by the host's StepEncoder), in one
process: ``stock`` is what ML-Agents 1.1.0 does with a request on Python 3.11 (protobuf's
pure-Python ``FromString``, the pickle round trip of its in-process Pipe, then reading the
observations with ``steps_from_proto``); ``fast`` is ``parse_unity_message`` and the same
``steps_from_proto``, with no Pipe. Medians over ``--repeats``.

    python benchmarks/parse.py
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mlagents_envs.base_env import (
    ActionSpec,
    BehaviorSpec,
    DimensionProperty,
    ObservationSpec,
    ObservationType,
)
from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto
from mlagents_envs.rpc_utils import steps_from_proto

from mlagents_modelreg.host.protocol import (
    ObservationHeader,
    StepEncoder,
    brain_parameters,
    output_message,
)
from mlagents_modelreg.runtime.message_parsing import parse_unity_message

# name: (agents, observation shape as the trainer sees it)
MESSAGES = {
    "3DBallHard (12 agents x 45 floats)": (12, (45,)),
    "HalfCheetahMoreSensor (1 x 145 floats)": (1, (145,)),
    "CartPolePixels (1 x 3x40x90 floats)": (1, (3, 40, 90)),
    "CheetahRunPixels as floats (1 x 9x84x84)": (1, (9, 84, 84)),
}


def _message(agents: int, shape: tuple[int, ...]) -> tuple[bytes, BehaviorSpec]:
    visual = len(shape) == 3
    dims = (1, 2, 2) if visual else (1,)
    header = ObservationHeader(shape, dims, "Camera" if visual else "Vector")
    encoder = StepEncoder("B?team=0", [header], brain_parameters("B?team=0", 2, ()))
    values = np.random.default_rng(0).integers(-255, 256, size=(agents, *shape)) / 255
    entry = encoder.entry(
        np.zeros(agents),
        np.zeros(agents, bool),
        np.zeros(agents, bool),
        list(range(agents)),
        [values.astype("<f4").tobytes()],
    )
    spec = BehaviorSpec(
        [
            ObservationSpec(
                shape, tuple(DimensionProperty(d) for d in dims), ObservationType.DEFAULT, "o"
            )
        ],
        ActionSpec.create_continuous(2),
    )
    return output_message([entry]), spec


def _median_ms(work: Callable[[], object], repeats: int) -> float:
    work()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def _measure(data: bytes, spec: BehaviorSpec, repeats: int) -> tuple[float, float]:
    def read(message: UnityMessageProto) -> None:
        steps_from_proto(message.unity_output.rl_output.agentInfos["B?team=0"].value, spec)

    def stock() -> None:
        read(pickle.loads(pickle.dumps(UnityMessageProto.FromString(data))))

    def fast() -> None:
        read(parse_unity_message(data))

    return _median_ms(stock, repeats), _median_ms(fast, repeats)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args(argv)
    print("| message | bytes | stock ms | fast ms | stock/fast |")
    print("|---|---|---|---|---|")
    for name, (agents, shape) in MESSAGES.items():
        data, spec = _message(agents, shape)
        stock_ms, fast_ms = _measure(data, spec, args.repeats)
        print(
            f"| {name} | {len(data)} | {stock_ms:.2f} | {fast_ms:.2f} | {stock_ms / fast_ms:.1f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

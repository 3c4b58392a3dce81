"""Updates per second of the trainers' optimizers on a shipped config, with a baseline.

For a sac_modelreg config, ML-Agents' stock sac is built from the same SAC hyperparameters
and network settings and timed in the same run, over interleaved rounds of
`sample_mini_batch` + `update` as OffPolicyTrainer does them, on a replay buffer of random
transitions shaped like the behaviour's; then sac_modelreg on each update path
(`update_backend`: ML-Agents' update code, and the fast path). For a dqn_modelreg config
(ML-Agents has no DQN) the baseline is the config in mode `single` on ML-Agents' path, beside
mode `learn` (the regulariser's cost) on both paths. Each sac_modelreg candidate is timed
twice: sampling from ML-Agents' AgentBuffer (the update alone against stock's) and from
MirroredAgentBuffer (what the trainers ship with).

``--floor`` also counts the matrix-multiply FLOPs of one update of each optimizer
(torch.utils.flop_counter) and times the machine's fastest kernel on the update's shapes:
the update's time against the time those FLOPs take at that rate.

    .venv/bin/python benchmarks/bench_updates.py --config 3DBall.yaml
    .venv/bin/python benchmarks/bench_updates.py --config HalfCheetahMoreSensor_single.yaml --floor
    .venv/bin/python benchmarks/bench_updates.py --config CartPolePixels_transfer.yaml --updates 20
"""

from __future__ import annotations

import argparse
import functools
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Optional

import attr
import numpy as np
import torch
import yaml
from mlagents.plugins.trainer_type import register_trainer_plugins
from mlagents.trainers.buffer import AgentBuffer, BufferKey, RewardSignalUtil
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.sac.optimizer_torch import SACSettings, TorchSACOptimizer
from mlagents.trainers.settings import RunOptions, TrainerSettings
from mlagents.trainers.torch_entities.networks import SimpleActor
from mlagents.trainers.trajectory import GroupObsUtil, ObsUtil
from mlagents_envs.base_env import (
    ActionSpec,
    BehaviorSpec,
    DimensionProperty,
    ObservationSpec,
    ObservationType,
)
from torch.utils.flop_counter import FlopCounterMode

from mlagents_modelreg.method.networks import ModelRegActor, ModelRegQNetwork
from mlagents_modelreg.paths import CONFIG_DIR
from mlagents_modelreg.trainers.dqn.optimizer import DQNModelRegOptimizer
from mlagents_modelreg.trainers.linear_kernels import onednn_available, onednn_linear
from mlagents_modelreg.trainers.replay import MirroredAgentBuffer
from mlagents_modelreg.trainers.sac.optimizer import SACModelRegOptimizer
from mlagents_modelreg.trainers.update_backend import UPDATE_BACKENDS

#: Observation shapes (channels first for images) and actions of the shipped behaviours.
BEHAVIORS: dict[str, tuple[list[tuple[int, ...]], ActionSpec]] = {
    "3DBall": ([(8,)], ActionSpec.create_continuous(2)),
    "3DBallHard": ([(27,), (18,)], ActionSpec.create_continuous(2)),
    "CartPole": ([(4,)], ActionSpec.create_discrete((2,))),
    "CartPolePixels": ([(3, 40, 90)], ActionSpec.create_discrete((2,))),
    "CartPolePixelsV0": ([(3, 40, 90)], ActionSpec.create_discrete((2,))),
    "Acrobot": ([(6,)], ActionSpec.create_discrete((3,))),
    "AcrobotPixels": ([(3, 40, 40)], ActionSpec.create_discrete((3,))),
    "CheetahRunPixels": ([(9, 84, 84)], ActionSpec.create_continuous(6)),
    "HalfCheetah": ([(17,)], ActionSpec.create_continuous(6)),
    "HalfCheetahMoreSensor": ([(145,)], ActionSpec.create_continuous(6)),
}


def _spec(behavior: str) -> BehaviorSpec:
    shapes, action_spec = BEHAVIORS[behavior]
    image = (
        DimensionProperty.NONE,
        DimensionProperty.TRANSLATIONAL_EQUIVARIANCE,
        DimensionProperty.TRANSLATIONAL_EQUIVARIANCE,
    )
    specs = [
        ObservationSpec(
            shape,
            image if len(shape) == 3 else (DimensionProperty.NONE,),
            ObservationType.DEFAULT,
            f"obs_{i}",
        )
        for i, shape in enumerate(shapes)
    ]
    return BehaviorSpec(specs, action_spec)


def _buffer(spec: BehaviorSpec, size: int, buffer: AgentBuffer) -> AgentBuffer:
    rng = np.random.default_rng(0)
    for i, obs_spec in enumerate(spec.observation_specs):
        for key in (ObsUtil.get_name_at(i), ObsUtil.get_name_at_next(i)):
            buffer[key].extend(list(rng.random((size, *obs_spec.shape), dtype=np.float32)))
    action_spec = spec.action_spec
    if action_spec.continuous_size:
        actions = rng.uniform(-1, 1, (size, action_spec.continuous_size)).astype(np.float32)
        buffer[BufferKey.CONTINUOUS_ACTION].extend(list(actions))
    else:
        branches = [rng.integers(0, n, size) for n in action_spec.discrete_branches]
        buffer[BufferKey.DISCRETE_ACTION].extend(list(np.stack(branches, axis=1)))
    rewards = list(np.full(size, 0.1, dtype=np.float32))
    buffer[BufferKey.ENVIRONMENT_REWARDS].extend(rewards)
    buffer[RewardSignalUtil.rewards_key("extrinsic")].extend(rewards)
    buffer[BufferKey.DONE].extend([0.0] * size)
    buffer[BufferKey.MASKS].extend([1.0] * size)
    # Trajectory.to_agentbuffer writes these in every run, as (here empty) lists per step.
    group_keys = [
        BufferKey.GROUP_CONTINUOUS_ACTION,
        BufferKey.GROUP_DISCRETE_ACTION,
        BufferKey.GROUPMATE_REWARDS,
        BufferKey.GROUP_NEXT_CONT_ACTION,
        BufferKey.GROUP_NEXT_DISC_ACTION,
        BufferKey.GROUP_DONES,
    ]
    for i in range(len(spec.observation_specs)):
        group_keys += [GroupObsUtil.get_name_at(i), GroupObsUtil.get_name_at_next(i)]
    for key in group_keys:
        buffer[key].extend([[] for _ in range(size)])
    buffer[BufferKey.GROUP_REWARD].extend([0.0] * size)
    return buffer


def _with_backend(settings: TrainerSettings, backend: str, **more: Any) -> TrainerSettings:
    hyperparameters = attr.evolve(settings.hyperparameters, update_backend=backend, **more)
    return attr.evolve(settings, hyperparameters=hyperparameters)


def _sac_modelreg(settings: TrainerSettings, spec: BehaviorSpec, behavior: str) -> Any:
    hyperparameters = settings.hyperparameters
    return SACModelRegOptimizer(
        TorchPolicy(
            0,
            spec,
            settings.network_settings,
            ModelRegActor,
            {"conditional_sigma": True, "tanh_squash": True, **hyperparameters.network_kwargs()},
        ),
        settings,
        behavior_name=behavior,
        results_dir="results",
    )


def _sac_cases(settings: TrainerSettings, spec: BehaviorSpec, behavior: str) -> list:
    """(name, optimizer, sample from the mirrored buffer too) of stock sac and ours."""
    hyperparameters = settings.hyperparameters
    stock_fields = {f.name for f in attr.fields(SACSettings)}
    stock_settings = attr.evolve(
        settings,
        trainer_type="sac",
        hyperparameters=SACSettings(
            **{k: v for k, v in attr.asdict(hyperparameters).items() if k in stock_fields}
        ),
    )
    stock = TorchSACOptimizer(
        TorchPolicy(
            0,
            spec,
            stock_settings.network_settings,
            SimpleActor,
            {"conditional_sigma": True, "tanh_squash": True},
        ),
        stock_settings,
    )
    cases = [Case("stock sac", stock)]
    for backend in UPDATE_BACKENDS:

        def make(backend: str = backend, **more: Any) -> SACModelRegOptimizer:
            return _sac_modelreg(_with_backend(settings, backend, **more), spec, behavior)

        cases.append(Case(f"sac_modelreg {backend}", make(), make, mirrored=True))
    return cases


def _dqn_cases(settings: TrainerSettings, spec: BehaviorSpec, behavior: str) -> list:
    """Mode single (the baseline) and learn (the regulariser's cost), on both paths."""

    def build(mode: str, backend: str, **more: Any) -> DQNModelRegOptimizer:
        trainer_settings = _with_backend(settings, backend, mode=mode, transfer_from=None, **more)
        policy = TorchPolicy(
            0,
            spec,
            trainer_settings.network_settings,
            ModelRegQNetwork,
            trainer_settings.hyperparameters.network_kwargs(),
        )
        return DQNModelRegOptimizer(
            policy, trainer_settings, behavior_name=behavior, results_dir="results"
        )

    return [
        Case(
            f"dqn_modelreg {mode} {backend}",
            build(mode, backend),
            functools.partial(build, mode, backend),
        )
        for backend in UPDATE_BACKENDS
        for mode in ("single", "learn")
    ]


@dataclass
class Case:
    """One optimizer timed.

    Attributes:
        name: Its row.
        optimizer: The optimizer.
        make: Builds it again with more hyperparameters (None for stock sac).
        mirrored: Also timed sampling from MirroredAgentBuffer.
    """

    name: str
    optimizer: Any
    make: Optional[Callable[..., Any]] = None
    mirrored: bool = False


def _matmul_flops(case: Case, batch: AgentBuffer, batch_size: int) -> float:
    """Matrix-multiply FLOPs of one update of the case's optimizer.

    The fast path is counted on a twin with `linear_kernel: torch` (the same products): the
    FLOP counter does not see oneDNN's.
    """
    optimizer = case.optimizer
    backend = getattr(optimizer, "backend", None)
    if backend is not None and backend.fast and case.make is not None:
        optimizer = case.make(linear_kernel="torch")
    counter = FlopCounterMode(display=False)
    with counter:
        optimizer.update(batch, batch_size)
    return float(counter.get_total_flops())


def _peak_flops_per_s(batch_size: int, width: int) -> tuple[str, float]:
    """The faster kernel's rate on the update's typical product (forward and backward)."""
    inputs = torch.randn(batch_size, width, requires_grad=True)
    weight = torch.randn(width, width, requires_grad=True)
    rates = {}
    for name, kernel in (("torch", torch.nn.functional.linear), ("onednn", onednn_linear)):
        if name == "onednn" and not onednn_available():
            continue
        best = float("inf")
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(20):
                kernel(inputs, weight).sum().backward()
            best = min(best, (time.perf_counter() - start) / 20)
        rates[name] = 3 * 2 * batch_size * width * width / best
    fastest = max(rates, key=rates.__getitem__)
    return fastest, rates[fastest]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="3DBall.yaml")
    parser.add_argument("--updates", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--buffer-size", type=int, default=50000)
    parser.add_argument(
        "--threads", type=int, default=1, help="torch threads (1: ML-Agents' choice on 2 cores)"
    )
    parser.add_argument(
        "--floor", action="store_true", help="also each update's time against its FLOP floor"
    )
    args = parser.parse_args()
    if args.threads < 1:
        parser.error(f"--threads: expected a positive integer, got {args.threads}")
    register_trainer_plugins()
    torch.set_num_threads(args.threads)

    options = RunOptions.from_dict(yaml.safe_load((CONFIG_DIR / args.config).read_text()))
    behavior, settings = next(iter(options.behaviors.items()))
    if behavior not in BEHAVIORS:
        parser.error(
            f"--config {args.config}: expected a behaviour of {sorted(BEHAVIORS)}, got {behavior!r}"
        )
    spec = _spec(behavior)
    if settings.trainer_type == "dqn_modelreg":
        cases_built = _dqn_cases(settings, spec, behavior)
    else:
        if settings.hyperparameters.parsed_mode.needs_source:
            raise SystemExit("for sac_modelreg, benchmark a config that needs no source")
        cases_built = _sac_cases(settings, spec, behavior)
    plain = _buffer(spec, args.buffer_size, AgentBuffer())
    mirrored = _buffer(spec, args.buffer_size, MirroredAgentBuffer(capacity=args.buffer_size))
    batch_size = settings.hyperparameters.batch_size
    cases = []
    for case in cases_built:
        cases.append((f"{case.name} [AgentBuffer]", case.optimizer, plain))
        if case.mirrored:
            cases.append((f"{case.name} [Mirrored]", case.optimizer, mirrored))

    def rate(optimizer: Callable, buffer: AgentBuffer) -> float:
        start = time.perf_counter()
        for _ in range(args.updates):
            optimizer.update(buffer.sample_mini_batch(batch_size, 1), batch_size)
        return args.updates / (time.perf_counter() - start)

    for _, optimizer, buffer in cases:
        rate(optimizer, buffer)  # warm-up
    rates: dict[str, list[float]] = {name: [] for name, _, _ in cases}
    for _ in range(args.rounds):
        for name, optimizer, buffer in cases:
            rates[name].append(rate(optimizer, buffer))
    network = settings.network_settings
    print(
        f"config {args.config} (behaviour {behavior}, batch {batch_size}, hidden "
        f"{network.hidden_units}x{network.num_layers}, observations "
        f"{[s.shape for s in spec.observation_specs]}), {args.threads} torch thread(s), "
        f"{args.rounds} rounds x {args.updates} updates, buffer of {args.buffer_size}"
    )
    medians = {name: statistics.median(values) for name, values in rates.items()}
    for name, values in rates.items():
        listed = ", ".join(f"{v:.1f}" for v in values)
        print(f"{name:44s}: {medians[name]:8.1f} updates/s  (rounds: {listed})")
    reference = medians[cases[0][0]]
    for name, _, _ in cases[1:]:
        print(f"ratio {name} / {cases[0][0]}: {medians[name] / reference:.2f}")
    if args.floor and any(len(s.shape) == 3 for s in spec.observation_specs):
        print("FLOP floor: not measured for image observations (the update is convolutions)")
    elif args.floor:
        kernel, peak = _peak_flops_per_s(batch_size, network.hidden_units)
        print(
            f"FLOP floor: {kernel} at {peak / 1e9:.0f} GFLOP/s ({batch_size}x"
            f"{network.hidden_units}x{network.hidden_units}, forward and backward)"
        )
        for case in cases_built:
            flops = _matmul_flops(case, plain.sample_mini_batch(batch_size, 1), batch_size)
            median = medians.get(f"{case.name} [Mirrored]", medians[f"{case.name} [AgentBuffer]"])
            floor_ms = 1e3 * flops / peak
            update_ms = 1e3 / median
            print(
                f"{case.name:28s}: {flops / 1e6:6.0f} MFLOP per update, floor {floor_ms:6.2f} ms,"
                f" update {update_ms:6.2f} ms ({update_ms / floor_ms:.2f}x the floor)"
            )


if __name__ == "__main__":
    main()

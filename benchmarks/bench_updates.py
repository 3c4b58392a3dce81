"""Updates per second of the trainers' optimizers on a shipped config, with a baseline.

For a sac_modelreg config, ML-Agents' stock sac is built from the same SAC hyperparameters
and network settings and timed in the same run, over interleaved rounds of
`sample_mini_batch` + `update` as OffPolicyTrainer does them, on a replay buffer of random
transitions shaped like the behaviour's. For a dqn_modelreg config (ML-Agents has no DQN) the
baseline is the same config in mode `single`. Each candidate is timed twice: sampling from
ML-Agents' AgentBuffer (the regulariser's own cost) and from MirroredAgentBuffer (what the
trainers ship with).

    .venv/bin/python benchmarks/bench_updates.py --config 3DBall.yaml
    .venv/bin/python benchmarks/bench_updates.py --config CartPolePixels_transfer.yaml --updates 20
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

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

from mlagents_modelreg.method.networks import ModelRegActor, ModelRegQNetwork
from mlagents_modelreg.paths import CONFIG_DIR
from mlagents_modelreg.trainers.dqn.optimizer import DQNModelRegOptimizer
from mlagents_modelreg.trainers.replay import MirroredAgentBuffer
from mlagents_modelreg.trainers.sac.optimizer import SACModelRegOptimizer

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


def _sac_pair(settings: TrainerSettings, spec: BehaviorSpec, behavior: str) -> tuple:
    hyperparameters = settings.hyperparameters
    ours = SACModelRegOptimizer(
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
    return ("stock sac", stock), ("sac_modelreg", ours)


def _dqn_pair(settings: TrainerSettings, spec: BehaviorSpec, behavior: str) -> tuple:
    def build(trainer_settings: TrainerSettings) -> DQNModelRegOptimizer:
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

    single = attr.evolve(
        settings,
        hyperparameters=attr.evolve(settings.hyperparameters, mode="single", transfer_from=None),
    )
    learn = attr.evolve(
        settings,
        hyperparameters=attr.evolve(settings.hyperparameters, mode="learn", transfer_from=None),
    )
    return ("dqn_modelreg single", build(single)), ("dqn_modelreg learn", build(learn))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="3DBall.yaml")
    parser.add_argument("--updates", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--buffer-size", type=int, default=50000)
    parser.add_argument(
        "--threads", type=int, default=1, help="torch threads (1: ML-Agents' choice on 2 cores)"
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
        pair = _dqn_pair(settings, spec, behavior)
    else:
        if settings.hyperparameters.parsed_mode.needs_source:
            raise SystemExit("for sac_modelreg, benchmark a config that needs no source")
        pair = _sac_pair(settings, spec, behavior)
    plain = _buffer(spec, args.buffer_size, AgentBuffer())
    mirrored = _buffer(spec, args.buffer_size, MirroredAgentBuffer())
    batch_size = settings.hyperparameters.batch_size
    (baseline, baseline_optimizer), (candidate, candidate_optimizer) = pair
    cases = [
        (f"{baseline} [AgentBuffer]", baseline_optimizer, plain),
        (f"{candidate} [AgentBuffer]", candidate_optimizer, plain),
        (f"{candidate} [Mirrored]", candidate_optimizer, mirrored),
    ]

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
        print(f"{name:36s}: {medians[name]:8.1f} updates/s  (rounds: {listed})")
    reference = medians[cases[0][0]]
    for name, _, _ in cases[1:]:
        print(f"ratio {name} / {cases[0][0]}: {medians[name] / reference:.2f}")


if __name__ == "__main__":
    main()

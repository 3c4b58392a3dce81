"""Updates per second of sac_modelreg against ML-Agents' stock sac, same config, same run.

Both trainers' optimizers are built from a shipped config (stock sac gets the same SAC
hyperparameters), fed the same replay buffer of random 3DBall-shaped transitions, and timed
over interleaved rounds of `sample_mini_batch` + `update`, as OffPolicyTrainer does them.

    .venv/bin/python scripts/bench_updates.py [--config 3DBall.yaml] [--updates 300]
"""

from __future__ import annotations

import argparse
import statistics
import time

import attr
import numpy as np
import torch
import yaml
from mlagents.plugins.trainer_type import register_trainer_plugins
from mlagents.trainers.buffer import AgentBuffer, BufferKey, RewardSignalUtil
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.sac.optimizer_torch import SACSettings, TorchSACOptimizer
from mlagents.trainers.settings import RunOptions
from mlagents.trainers.torch_entities.networks import SimpleActor
from mlagents.trainers.trajectory import ObsUtil
from mlagents_envs.base_env import (
    ActionSpec,
    BehaviorSpec,
    DimensionProperty,
    ObservationSpec,
    ObservationType,
)

from mlagents_modelreg.networks import ModelRegActor
from mlagents_modelreg.runs import CONFIG_DIR
from mlagents_modelreg.sac.optimizer import SACModelRegOptimizer

OBS_SIZES = {"3DBall": (8,), "3DBallHard": (27, 18)}


def _spec(obs_sizes: tuple[int, ...]) -> BehaviorSpec:
    specs = [
        ObservationSpec((n,), (DimensionProperty.NONE,), ObservationType.DEFAULT, f"obs_{i}")
        for i, n in enumerate(obs_sizes)
    ]
    return BehaviorSpec(specs, ActionSpec.create_continuous(2))


def _buffer(spec: BehaviorSpec, size: int) -> AgentBuffer:
    rng = np.random.default_rng(0)
    buffer = AgentBuffer()
    for i, obs_spec in enumerate(spec.observation_specs):
        for key in (ObsUtil.get_name_at(i), ObsUtil.get_name_at_next(i)):
            buffer[key].extend(list(rng.normal(size=(size, *obs_spec.shape)).astype(np.float32)))
    buffer[BufferKey.CONTINUOUS_ACTION].extend(
        list(rng.uniform(-1, 1, (size, 2)).astype(np.float32))
    )
    rewards = list(np.full(size, 0.1, dtype=np.float32))
    buffer[BufferKey.ENVIRONMENT_REWARDS].extend(rewards)
    buffer[RewardSignalUtil.rewards_key("extrinsic")].extend(rewards)
    buffer[BufferKey.DONE].extend([0.0] * size)
    buffer[BufferKey.MASKS].extend([1.0] * size)
    buffer[BufferKey.ACTION_MASK].extend([np.ones(0, dtype=np.float32)] * size)
    return buffer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="3DBall.yaml")
    parser.add_argument("--updates", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    register_trainer_plugins()
    torch.set_num_threads(1)

    options = RunOptions.from_dict(yaml.safe_load((CONFIG_DIR / args.config).read_text()))
    behavior, settings = next(iter(options.behaviors.items()))
    hyperparameters = settings.hyperparameters
    spec = _spec(OBS_SIZES[behavior])
    if hyperparameters.parsed_mode.needs_source:
        raise SystemExit("benchmark a config that needs no source (e.g. 3DBall.yaml)")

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
    buffer = _buffer(spec, 20000)
    batch_size = hyperparameters.batch_size

    def rate(optimizer) -> float:
        start = time.perf_counter()
        for _ in range(args.updates):
            optimizer.update(buffer.sample_mini_batch(batch_size, 1), batch_size)
        return args.updates / (time.perf_counter() - start)

    rate(stock), rate(ours)  # warm-up
    stock_rates, our_rates = [], []
    for _ in range(args.rounds):
        stock_rates.append(rate(stock))
        our_rates.append(rate(ours))
    stock_median, our_median = statistics.median(stock_rates), statistics.median(our_rates)
    print(
        f"config {args.config} (behaviour {behavior}, batch {batch_size}, "
        f"hidden {settings.network_settings.hidden_units}x{settings.network_settings.num_layers}, "
        f"mode {hyperparameters.mode}), 1 torch thread, {args.rounds} rounds x {args.updates}"
    )
    print(
        f"stock sac     : {stock_median:7.1f} updates/s  (rounds: "
        f"{', '.join(f'{r:.0f}' for r in stock_rates)})"
    )
    print(
        f"sac_modelreg  : {our_median:7.1f} updates/s  (rounds: "
        f"{', '.join(f'{r:.0f}' for r in our_rates)})"
    )
    print(f"ratio modelreg/stock: {our_median / stock_median:.2f}")


if __name__ == "__main__":
    main()

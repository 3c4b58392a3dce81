"""Small builders for trainer tests: behaviour specs, settings and mini-batches."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from mlagents.trainers.buffer import AgentBuffer, BufferKey, RewardSignalUtil
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.settings import NetworkSettings, TrainerSettings
from mlagents.trainers.trajectory import ObsUtil
from mlagents_envs.base_env import (
    ActionSpec,
    BehaviorSpec,
    DimensionProperty,
    ObservationSpec,
    ObservationType,
)

from mlagents_modelreg.method.networks import ModelRegActor, ModelRegQNetwork
from mlagents_modelreg.trainers.dqn.optimizer import DQNModelRegOptimizer
from mlagents_modelreg.trainers.export import ModelRegModelSaver
from mlagents_modelreg.trainers.sac.optimizer import SACModelRegOptimizer
from mlagents_modelreg.trainers.settings import DQNModelRegSettings, SACModelRegSettings


def behavior_spec(
    obs_sizes: tuple[int, ...] = (8,),
    action_size: int = 2,
    *,
    discrete_branches: tuple[int, ...] = (),
) -> BehaviorSpec:
    """A spec with vector observations of the given sizes and continuous (or discrete) actions."""
    observation_specs = [
        ObservationSpec(
            shape=(size,),
            dimension_property=(DimensionProperty.NONE,),
            observation_type=ObservationType.DEFAULT,
            name=f"obs_{i}",
        )
        for i, size in enumerate(obs_sizes)
    ]
    if discrete_branches:
        return BehaviorSpec(observation_specs, ActionSpec.create_discrete(discrete_branches))
    return BehaviorSpec(observation_specs, ActionSpec.create_continuous(action_size))


def image_spec(height: int = 40, width: int = 90, channels: int = 1) -> ObservationSpec:
    """A channels-first visual observation, as ML-Agents describes a camera sensor."""
    return ObservationSpec(
        shape=(channels, height, width),
        dimension_property=(
            DimensionProperty.NONE,
            DimensionProperty.TRANSLATIONAL_EQUIVARIANCE,
            DimensionProperty.TRANSLATIONAL_EQUIVARIANCE,
        ),
        observation_type=ObservationType.DEFAULT,
        name="CameraSensor",
    )


def trainer_settings(**hyperparameters: Any) -> TrainerSettings:
    """TrainerSettings of sac_modelreg with small networks."""
    defaults: dict[str, Any] = {"batch_size": 16, "buffer_size": 1000, "latent_size": 8}
    defaults.update(hyperparameters)
    return TrainerSettings(
        trainer_type="sac_modelreg",
        hyperparameters=SACModelRegSettings(**defaults),
        network_settings=NetworkSettings(hidden_units=16, num_layers=2, normalize=False),
    )


def make_policy(spec: BehaviorSpec, settings: TrainerSettings, seed: int = 0) -> TorchPolicy:
    """A TorchPolicy with the model-regularised actor."""
    torch.manual_seed(seed)
    hyperparameters = settings.hyperparameters
    return TorchPolicy(
        seed,
        spec,
        settings.network_settings,
        ModelRegActor,
        {"conditional_sigma": True, "tanh_squash": True, **hyperparameters.network_kwargs()},
    )


def make_optimizer(
    spec: BehaviorSpec, settings: TrainerSettings, results_dir: str = "results", seed: int = 0
) -> SACModelRegOptimizer:
    """A policy and its SACModelRegOptimizer."""
    policy = make_policy(spec, settings, seed)
    return SACModelRegOptimizer(
        policy, settings, behavior_name="TestBehavior", results_dir=results_dir
    )


def make_batch(spec: BehaviorSpec, size: int = 16, seed: int = 0) -> AgentBuffer:
    """A random mini-batch with every key the SAC update reads."""
    rng = np.random.default_rng(seed)
    batch = AgentBuffer()
    for i, obs_spec in enumerate(spec.observation_specs):
        batch[ObsUtil.get_name_at(i)].set(
            list(rng.normal(size=(size, *obs_spec.shape)).astype(np.float32))
        )
        batch[ObsUtil.get_name_at_next(i)].set(
            list(rng.normal(size=(size, *obs_spec.shape)).astype(np.float32))
        )
    action_spec = spec.action_spec
    if action_spec.discrete_branches:
        batch[BufferKey.DISCRETE_ACTION].set(
            list(np.stack([rng.integers(0, n, size) for n in action_spec.discrete_branches], 1))
        )
    else:
        batch[BufferKey.CONTINUOUS_ACTION].set(
            list(rng.uniform(-1, 1, size=(size, action_spec.continuous_size)).astype(np.float32))
        )
    rewards = list(rng.normal(size=size).astype(np.float32))
    batch[BufferKey.ENVIRONMENT_REWARDS].set(rewards)
    batch[RewardSignalUtil.rewards_key("extrinsic")].set(rewards)
    batch[BufferKey.DONE].set(list((rng.random(size) < 0.1).astype(np.float32)))
    batch[BufferKey.MASKS].set([1.0] * size)
    return batch


def dqn_settings(**hyperparameters: Any) -> TrainerSettings:
    """TrainerSettings of dqn_modelreg with small networks."""
    defaults: dict[str, Any] = {"batch_size": 16, "buffer_size": 1000, "latent_size": 8}
    defaults.update(hyperparameters)
    return TrainerSettings(
        trainer_type="dqn_modelreg",
        hyperparameters=DQNModelRegSettings(**defaults),
        network_settings=NetworkSettings(hidden_units=16, num_layers=2, normalize=False),
    )


def make_dqn_optimizer(
    spec: BehaviorSpec, settings: TrainerSettings, results_dir: str = "results", seed: int = 0
) -> DQNModelRegOptimizer:
    """A Q-network policy and its DQNModelRegOptimizer."""
    torch.manual_seed(seed)
    hyperparameters = settings.hyperparameters
    policy = TorchPolicy(
        seed,
        spec,
        settings.network_settings,
        ModelRegQNetwork,
        hyperparameters.network_kwargs(),
    )
    return DQNModelRegOptimizer(
        policy, settings, behavior_name="TestBehavior", results_dir=results_dir
    )


def stacked(batch: AgentBuffer, key: Any) -> torch.Tensor:
    """One field of a mini-batch as a tensor."""
    return torch.as_tensor(np.stack(batch[key]))


def reference_double_dqn(
    online: ModelRegQNetwork,
    target: ModelRegQNetwork,
    batch: AgentBuffer,
    *,
    bootstrap: list[torch.Tensor],
    returns: torch.Tensor,
    discounts: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Double DQN written out: Q(o, a) and returns + discounts * Q_t(o_b, argmax Q(o_b))."""
    observations = [stacked(batch, ObsUtil.get_name_at(0))]
    actions = stacked(batch, BufferKey.DISCRETE_ACTION).long()[:, 0]
    with torch.no_grad():
        next_actions = online.q_values(bootstrap).argmax(dim=1, keepdim=True)
        next_q = target.q_values(bootstrap).gather(1, next_actions).squeeze(1)
        q_taken = online.q_values(observations).gather(1, actions[:, None]).squeeze(1)
    return q_taken, returns + discounts * next_q


def reference_one_step_double_dqn(
    online: ModelRegQNetwork, target: ModelRegQNetwork, batch: AgentBuffer, gamma: float = 0.99
) -> tuple[torch.Tensor, torch.Tensor]:
    """reference_double_dqn with r + gamma * (1 - done) * Q_t(o', argmax Q(o'))."""
    rewards = stacked(batch, RewardSignalUtil.rewards_key("extrinsic"))
    dones = stacked(batch, BufferKey.DONE)
    return reference_double_dqn(
        online,
        target,
        batch,
        bootstrap=[stacked(batch, ObsUtil.get_name_at_next(0))],
        returns=rewards,
        discounts=gamma * (1 - dones),
    )


def save_checkpoint(optimizer: Any, folder: Path, step: int = 10) -> Path:
    """Saves policy and optimizer as ModelRegModelSaver does; returns checkpoint.pt."""
    saver = ModelRegModelSaver(optimizer.trainer_settings, str(folder))
    saver.register(optimizer.policy)
    saver.register(optimizer)
    saver.save_checkpoint("Source", step)
    return folder / "checkpoint.pt"


class RunsCodeWhenUnpickled:
    """Pickles to a call of os.makedirs(marker): a file that runs code when it is unpickled."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return (os.makedirs, (self.marker,))

"""Small builders for trainer tests: behaviour specs, settings and mini-batches."""

from __future__ import annotations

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

from mlagents_modelreg.networks import ModelRegActor
from mlagents_modelreg.sac.optimizer import SACModelRegOptimizer
from mlagents_modelreg.settings import SACModelRegSettings


def behavior_spec(obs_sizes: tuple[int, ...] = (8,), action_size: int = 2) -> BehaviorSpec:
    """A spec with vector observations of the given sizes and continuous actions."""
    observation_specs = [
        ObservationSpec(
            shape=(size,),
            dimension_property=(DimensionProperty.NONE,),
            observation_type=ObservationType.DEFAULT,
            name=f"obs_{i}",
        )
        for i, size in enumerate(obs_sizes)
    ]
    return BehaviorSpec(observation_specs, ActionSpec.create_continuous(action_size))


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
        {
            "conditional_sigma": True,
            "tanh_squash": True,
            "latent_size": hyperparameters.latent_size,
            "policy_head_layers": hyperparameters.policy_head_layers,
        },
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
    action_size = spec.action_spec.continuous_size
    batch[BufferKey.CONTINUOUS_ACTION].set(
        list(rng.uniform(-1, 1, size=(size, action_size)).astype(np.float32))
    )
    rewards = list(rng.normal(size=size).astype(np.float32))
    batch[BufferKey.ENVIRONMENT_REWARDS].set(rewards)
    batch[RewardSignalUtil.rewards_key("extrinsic")].set(rewards)
    batch[BufferKey.DONE].set([0.0] * size)
    batch[BufferKey.MASKS].set([1.0] * size)
    return batch

"""The `sac_modelreg` trainer: ML-Agents' SAC with the model-regularised actor."""

from __future__ import annotations

import functools
from typing import cast

from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers
from mlagents.trainers.model_saver.model_saver import BaseModelSaver
from mlagents.trainers.optimizer.torch_optimizer import TorchOptimizer
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.sac.trainer import SACTrainer
from mlagents.trainers.settings import TrainerSettings
from mlagents_envs.base_env import BehaviorSpec

from mlagents_modelreg.export import ModelRegModelSaver
from mlagents_modelreg.networks import ModelRegActor
from mlagents_modelreg.sac.optimizer import SACModelRegOptimizer
from mlagents_modelreg.settings import SACModelRegSettings
from mlagents_modelreg.trainer_support import EpisodeLog, refuse_memory, results_dir_of

TRAINER_NAME = "sac_modelreg"


class SACModelRegTrainer(SACTrainer):
    """SAC whose actor is encoder -> unit-norm latent -> head, regularised by a latent model.

    Args are those of SACTrainer; the hyperparameters are SACModelRegSettings.
    """

    hyperparameters: SACModelRegSettings

    def create_policy(
        self, parsed_behavior_id: BehaviorIdentifiers, behavior_spec: BehaviorSpec
    ) -> TorchPolicy:
        """A TorchPolicy with a ModelRegActor (what the ONNX exporter traces)."""
        refuse_memory(
            TRAINER_NAME, parsed_behavior_id.brain_name, self.trainer_settings.network_settings
        )
        policy = TorchPolicy(
            self.seed,
            behavior_spec,
            self.trainer_settings.network_settings,
            ModelRegActor,
            {
                "conditional_sigma": True,
                "tanh_squash": True,
                **self.hyperparameters.network_kwargs(),
            },
        )
        self.maybe_load_replay_buffer()
        return policy

    def create_optimizer(self) -> TorchOptimizer:
        """The SAC optimizer with the latent dynamics regulariser."""
        return SACModelRegOptimizer(
            cast(TorchPolicy, self.policy),
            self.trainer_settings,
            behavior_name=self.brain_name,
            results_dir=results_dir_of(self.artifact_path),
        )

    @functools.cached_property
    def episode_log(self) -> EpisodeLog:
        """The per-episode returns of this run (episodes.csv)."""
        return EpisodeLog(self.artifact_path)

    def _update_end_episode_stats(self, agent_id: str, optimizer: TorchOptimizer) -> None:
        self.episode_log.record(self._step, self.collected_rewards["environment"].get(agent_id, 0))
        super()._update_end_episode_stats(agent_id, optimizer)

    @staticmethod
    def create_model_saver(
        trainer_settings: TrainerSettings, model_path: str, load: bool
    ) -> BaseModelSaver:
        """ML-Agents' saver with an ONNX exporter that works on current torch."""
        return ModelRegModelSaver(trainer_settings, model_path, load)

    @staticmethod
    def get_trainer_name() -> str:
        return TRAINER_NAME

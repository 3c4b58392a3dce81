"""The `sac_modelreg` trainer: ML-Agents' SAC with the model-regularised actor."""

from __future__ import annotations

import os
from typing import cast

from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers
from mlagents.trainers.exception import UnityTrainerException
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

TRAINER_NAME = "sac_modelreg"


class SACModelRegTrainer(SACTrainer):
    """SAC whose actor is encoder -> unit-norm latent -> head, regularised by a latent model.

    Args are those of SACTrainer; the hyperparameters are SACModelRegSettings.
    """

    def __init__(
        self,
        behavior_name: str,
        reward_buff_cap: int,
        trainer_settings: TrainerSettings,
        training: bool,
        load: bool,
        seed: int,
        artifact_path: str,
    ) -> None:
        if trainer_settings.network_settings.memory is not None:
            raise UnityTrainerException(
                f"{TRAINER_NAME}: behaviour {behavior_name!r} sets network_settings.memory; "
                "expected no memory (recurrent encoders are not supported)"
            )
        super().__init__(
            behavior_name,
            reward_buff_cap,
            trainer_settings,
            training,
            load,
            seed,
            artifact_path,
        )
        self.hyperparameters: SACModelRegSettings = cast(
            SACModelRegSettings, trainer_settings.hyperparameters
        )

    def create_policy(
        self, parsed_behavior_id: BehaviorIdentifiers, behavior_spec: BehaviorSpec
    ) -> TorchPolicy:
        """A TorchPolicy with a ModelRegActor (what the ONNX exporter traces)."""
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
            results_dir=os.path.dirname(os.path.dirname(os.path.abspath(self.artifact_path))),
        )

    @staticmethod
    def create_model_saver(
        trainer_settings: TrainerSettings, model_path: str, load: bool
    ) -> BaseModelSaver:
        """ML-Agents' saver with an ONNX exporter that works on current torch."""
        return ModelRegModelSaver(trainer_settings, model_path, load)

    @staticmethod
    def get_trainer_name() -> str:
        return TRAINER_NAME

"""The `sac_modelreg` trainer: ML-Agents' SAC with the model-regularised actor."""

from __future__ import annotations

from typing import cast

from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers
from mlagents.trainers.optimizer.torch_optimizer import TorchOptimizer
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.sac.trainer import SACTrainer
from mlagents_envs.base_env import BehaviorSpec

from mlagents_modelreg.networks import ModelRegActor
from mlagents_modelreg.sac.optimizer import SACModelRegOptimizer
from mlagents_modelreg.settings import SACModelRegSettings
from mlagents_modelreg.trainer_support import ModelRegTrainerMixin, refuse_memory, results_dir_of

TRAINER_NAME = "sac_modelreg"


class SACModelRegTrainer(ModelRegTrainerMixin, SACTrainer):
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

    @staticmethod
    def get_trainer_name() -> str:
        return TRAINER_NAME

"""The `sac_modelreg` trainer: ML-Agents' SAC with the model-regularised actor."""

from __future__ import annotations

from typing import Any

from mlagents.trainers.sac.trainer import SACTrainer
from mlagents.trainers.trajectory import Trajectory

from mlagents_modelreg.method.networks import ModelRegActor
from mlagents_modelreg.trainers.sac.optimizer import SACModelRegOptimizer
from mlagents_modelreg.trainers.settings import SACModelRegSettings
from mlagents_modelreg.trainers.trainer_mixin import ModelRegTrainerMixin

TRAINER_NAME = "sac_modelreg"


class SACModelRegTrainer(ModelRegTrainerMixin, SACTrainer):
    """SAC whose actor is encoder -> unit-norm latent -> head, regularised by a latent model.

    Args are those of SACTrainer; the hyperparameters are SACModelRegSettings.
    """

    trainer_name = TRAINER_NAME
    actor_class = ModelRegActor
    optimizer_class = SACModelRegOptimizer
    hyperparameters: SACModelRegSettings

    def actor_kwargs(self) -> dict[str, Any]:
        """SAC's squashed Gaussian policy, as ML-Agents' SACTrainer builds it."""
        return {"conditional_sigma": True, "tanh_squash": True, **super().actor_kwargs()}

    def _process_trajectory(self, trajectory: Trajectory) -> None:
        """ML-Agents' SAC (normalisers updated there), then `new_input_statistics_steps`."""
        started_at = self._step
        super()._process_trajectory(trajectory)
        self.observe_new_inputs(trajectory, started_at)

    @staticmethod
    def get_trainer_name() -> str:
        return TRAINER_NAME

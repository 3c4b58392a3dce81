"""Small pieces both model-regularised trainers need from ML-Agents' trainer set-up."""

from __future__ import annotations

import os

from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.settings import NetworkSettings


def refuse_memory(trainer_name: str, behavior_name: str, network_settings: NetworkSettings) -> None:
    """Stops a behaviour that asks for a recurrent network, which the latent model cannot use.

    Raises:
        UnityTrainerException: If `network_settings.memory` is set.
    """
    if network_settings.memory is not None:
        raise UnityTrainerException(
            f"{trainer_name}: behaviour {behavior_name!r} sets network_settings.memory; "
            "expected no memory (recurrent encoders are not supported)"
        )


def results_dir_of(artifact_path: str) -> str:
    """The results folder (`--results-dir`) of a trainer's `results/<run-id>/<behaviour>`."""
    return os.path.dirname(os.path.dirname(os.path.abspath(artifact_path)))

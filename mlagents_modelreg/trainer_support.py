"""Small pieces both model-regularised trainers need from ML-Agents' trainer set-up."""

from __future__ import annotations

import functools
import json
import os
from typing import Any, TextIO

from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers
from mlagents.trainers.buffer import AgentBuffer
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.model_saver.model_saver import BaseModelSaver
from mlagents.trainers.policy.policy import Policy
from mlagents.trainers.settings import NetworkSettings, TrainerSettings
from mlagents.trainers.trajectory import ObsUtil
from mlagents_envs.logging_util import get_logger

from mlagents_modelreg.export import ModelRegModelSaver
from mlagents_modelreg.replay import MirroredAgentBuffer
from mlagents_modelreg.settings import Mode
from mlagents_modelreg.time_aligned import AlignmentData, AlignmentDataError, pretrain_encoders

logger = get_logger(__name__)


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


class EpisodeLog:
    """Appends one row per finished episode to `<behaviour folder>/episodes.csv`.

    TensorBoard's 'Environment/Cumulative Reward' averages the episodes of each summary
    period; comparing methods "after N episodes", as the paper does for CartPole, needs the
    episodes themselves. Rows are `step,return`.

    Args:
        artifact_path: The trainer's `results/<run-id>/<behaviour>` folder.
        resume: Append to the file of the run being resumed; otherwise (a new run, also
            with --force over an old one) start a new file.
    """

    FILE_NAME = "episodes.csv"

    def __init__(self, artifact_path: str, *, resume: bool) -> None:
        self.path = os.path.join(artifact_path, self.FILE_NAME)
        self._file: TextIO | None = None
        if not resume and os.path.exists(self.path):
            os.remove(self.path)

    def record(self, step: int, episode_return: float) -> None:
        """Writes one episode."""
        if self._file is None:
            os.makedirs(os.path.dirname(self.path), exist_ok=True)
            is_new = not os.path.exists(self.path)
            self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - kept open
            if is_new:
                self._file.write("step,return\n")
        self._file.write(f"{step},{episode_return:.6g}\n")
        self._file.flush()


def read_episode_returns(behavior_dir: str) -> list[float]:
    """The returns of a run's episodes in the order they ended (empty if none logged).

    Steps only grow within a run and its resumptions; if the file still holds an older run
    (written before new runs started new files), only the rows after the last drop in step
    are returned.
    """
    path = os.path.join(behavior_dir, EpisodeLog.FILE_NAME)
    if not os.path.exists(path):
        return []
    rows: list[tuple[int, float]] = []
    with open(path, encoding="utf-8") as file:
        for line in file:
            step, _, value = line.strip().partition(",")
            if step.isdigit():
                if rows and int(step) < rows[-1][0]:
                    rows = []
                rows.append((int(step), float(value)))
    return [value for _, value in rows]


class ModelRegTrainerMixin:
    """What both trainers add to ML-Agents' trainer classes; list it before their base.

    A replay buffer that samples with numpy (MirroredAgentBuffer), the ONNX exporter that
    works on current torch, the per-episode log, and a set-up that cannot write over a run:
    ML-Agents keeps a policy in `self.policies` before the optimizer exists and saves every
    trainer in a `finally:` even when set-up failed, so a failed transfer source or resume
    would save an empty checkpoint over the trained one. Here the policy is only kept once
    the optimizer is built and the saver has registered and loaded it. In mode time_aligned
    the encoders are pre-trained on the alignment file once that is done, in a new run only
    (a resumed run loads the pre-trained weights from its checkpoint).
    """

    artifact_path: str
    brain_name: str
    collected_rewards: dict[str, dict[str, float]]
    load: bool
    policies: dict[str, Policy]
    hyperparameters: Any
    trainer_settings: Any
    optimizer: Any
    seed: int
    _step: int

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.update_buffer = MirroredAgentBuffer(self.replay_capacity)

    @property
    def replay_capacity(self) -> int:
        """Transitions the replay buffer can come to hold.

        buffer_size, or max_steps if fewer: a run never stores more transitions than it takes
        steps.
        """
        return min(self.hyperparameters.buffer_size, self.trainer_settings.max_steps)

    @functools.cached_property
    def episode_log(self) -> EpisodeLog:
        """The per-episode returns of this run (episodes.csv)."""
        return EpisodeLog(self.artifact_path, resume=self.load)

    def add_policy(self, parsed_behavior_id: BehaviorIdentifiers, policy: Policy) -> None:
        """ML-Agents' add_policy; on any failure the trainer is left with no policy to save.

        Raises:
            Whatever building the optimizer or loading the checkpoint raised.
        """
        try:
            super().add_policy(parsed_behavior_id, policy)  # type: ignore[misc]
            if self.hyperparameters.parsed_mode is Mode.TIME_ALIGNED and not self.load:
                self._pretrain_time_aligned(policy)
        except BaseException:
            self.policies.clear()
            raise

    def _pretrain_time_aligned(self, policy: Policy) -> None:
        """Fits the encoders to the alignment file's source latents (mode time_aligned).

        Raises:
            UnityTrainerException: The file is missing, unreadable, or made for other
                observations or another latent size.
        """
        path = self.hyperparameters.alignment_data
        try:
            data = AlignmentData.load(path)
            data.check_fits(
                path,
                [spec.shape for spec in policy.behavior_spec.observation_specs],
                self.hyperparameters.latent_size,
            )
        except AlignmentDataError as error:
            raise UnityTrainerException(f"hyperparameters.alignment_data: {error}") from error
        encoders = self.optimizer.time_aligned_encoders()
        if self.trainer_settings.network_settings.normalize:
            # The normalisers would otherwise still be at mean 0, variance 1 when the encoder
            # is fitted, and move to the observations' statistics as training starts.
            pairs = AgentBuffer()
            for index, observations in enumerate(data.observations):
                pairs[ObsUtil.get_name_at(index)].extend(list(observations))
            for encoder in encoders:
                encoder.update_normalization(pairs)
        result = pretrain_encoders(
            encoders,
            data,
            epochs=self.hyperparameters.alignment_epochs,
            batch_size=self.hyperparameters.alignment_batch_size,
            learning_rate=self.hyperparameters.learning_rate,
            seed=self.seed,
        )
        self.optimizer.after_encoder_pretraining()
        summary = {"alignment_data": os.path.abspath(path), **result.summary()}
        os.makedirs(self.artifact_path, exist_ok=True)
        with open(os.path.join(self.artifact_path, "alignment.json"), "w") as file:
            json.dump(summary, file, indent=2)
        logger.info(
            f"{self.brain_name}: time-aligned pre-training, {result.pairs} pairs, "
            f"{len(result.losses)} batches: L_align {result.losses[0]:.5f} -> "
            f"{result.losses[-1]:.5f} (the mean source latent would give "
            f"{result.mean_latent_loss:.5f})"
        )

    def save_model(self) -> None:
        """Saves model and replay buffer, unless set-up failed (then the run is left alone)."""
        if not self.policies:
            logger.warning(
                f"{self.brain_name}: set-up did not finish; nothing saved, the run's files are "
                "as they were"
            )
            return
        super().save_model()  # type: ignore[misc]

    def _update_end_episode_stats(self, agent_id: str, optimizer: Any) -> None:
        self.episode_log.record(self._step, self.collected_rewards["environment"].get(agent_id, 0))
        super()._update_end_episode_stats(agent_id, optimizer)  # type: ignore[misc]

    @staticmethod
    def create_model_saver(
        trainer_settings: TrainerSettings, model_path: str, load: bool
    ) -> BaseModelSaver:
        """ML-Agents' saver with an ONNX exporter that works on current torch."""
        return ModelRegModelSaver(trainer_settings, model_path, load)

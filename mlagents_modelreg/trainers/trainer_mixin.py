"""What both model-regularised trainers add to ML-Agents' trainer classes, in one mixin."""

from __future__ import annotations

import functools
import json
import os
import threading
from typing import Any, ClassVar

import numpy as np
import torch
from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers
from mlagents.trainers.buffer import AgentBuffer
from mlagents.trainers.exception import TrainerConfigError, UnityTrainerException
from mlagents.trainers.model_saver.model_saver import BaseModelSaver
from mlagents.trainers.optimizer.torch_optimizer import TorchOptimizer
from mlagents.trainers.policy.policy import Policy
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.settings import NetworkSettings, TrainerSettings
from mlagents.trainers.stats import StatsReporter
from mlagents.trainers.torch_entities.networks import SimpleActor
from mlagents.trainers.trajectory import ObsUtil, Trajectory
from mlagents_envs.base_env import BehaviorSpec
from mlagents_envs.logging_util import get_logger
from mlagents_envs.side_channel.stats_side_channel import StatsAggregationMethod

from mlagents_modelreg.trainers.atomic_write import replaced_atomically
from mlagents_modelreg.trainers.counts import SavedCount, update_steps_at
from mlagents_modelreg.trainers.episode_log import EpisodeLog
from mlagents_modelreg.trainers.export import ModelRegModelSaver
from mlagents_modelreg.trainers.new_input_statistics import ObservedNewInputs, new_columns
from mlagents_modelreg.trainers.replay import MirroredAgentBuffer
from mlagents_modelreg.trainers.resources import (
    MEMORY_TAG,
    PEAK_MEMORY_TAG,
    STEPS_PER_SECOND_TAG,
    ResourceMeter,
)
from mlagents_modelreg.trainers.time_aligned import (
    AlignmentData,
    AlignmentDataError,
    pretrain_encoders,
)
from mlagents_modelreg.trainers.torch_threads import apply_torch_threads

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


class ModelRegTrainerMixin:
    """What both trainers add to ML-Agents' trainer classes; list it before their base.

    A replay buffer that samples with numpy (MirroredAgentBuffer), the ONNX exporter that
    works on current torch, the per-episode log, and a set-up that cannot write over a run:
    ML-Agents keeps a policy in `self.policies` before the optimizer exists and saves every
    trainer in a `finally:` even when set-up failed, so a failed transfer source or resume
    would save an empty checkpoint over the trained one. Here the policy is only kept once
    the optimizer is built and the saver has registered and loaded it. In mode time_aligned
    the encoders are pre-trained on the alignment file once that is done, in a new run only
    (a resumed run loads the pre-trained weights from its checkpoint). What the run costs
    (memory, steps per second) is added to its stats as it advances
    (mlagents_modelreg.trainers.resources).

    A trainer names its actor and optimizer classes (and its name); the policy and the
    optimizer are built here the same way for both.
    """

    #: The trainer type's name in YAML (`trainer_type:`).
    trainer_name: ClassVar[str]
    #: The policy's network: encoder -> unit-norm latent -> head.
    actor_class: ClassVar[type[SimpleActor]]
    #: The optimizer with the latent dynamics regulariser; takes the policy, the trainer
    #: settings, and the keywords behavior_name and results_dir.
    optimizer_class: ClassVar[type[TorchOptimizer]]

    artifact_path: str
    brain_name: str
    checkpoint_replay_buffer: bool
    collected_rewards: dict[str, dict[str, float]]
    is_training: bool
    load: bool
    policies: dict[str, Policy]
    hyperparameters: Any
    trainer_settings: Any
    optimizer: Any
    policy: Any
    seed: int
    steps_per_update: float
    reward_signal_steps_per_update: float
    update_steps: int
    reward_signal_update_steps: int
    _step: int
    _stats_reporter: StatsReporter

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        apply_torch_threads()  # here, not at plugin load: ML-Agents swallows errors there
        super().__init__(*args, **kwargs)
        self.update_buffer = MirroredAgentBuffer(self.replay_capacity)
        self._advancing = threading.RLock()
        self._replay_buffer_saved_at: tuple[int, int] | None = None
        self._resource_meter = ResourceMeter()
        #: Mode inherit with new_input_statistics_steps, in a new run: until that step.
        self._observed_new_inputs: ObservedNewInputs | None = None

    def advance(self) -> None:
        """ML-Agents' advance (trajectories in, updates, checkpoints), never beside a save.

        Then the run's memory, at most every 10 s (mlagents_modelreg.trainers.resources).
        """
        with self._advancing:
            super().advance()  # type: ignore[misc]
        self._record_resources()

    def _write_summary(self, step: int) -> None:
        """ML-Agents' summary, with the memory and the pace up to it."""
        self._record_resources(summary=True)
        super()._write_summary(step)  # type: ignore[misc]

    def _record_resources(self, *, summary: bool = False) -> None:
        sample = self._resource_meter.sample(int(self._step), summary=summary)
        if sample is None:
            return
        self._stats_reporter.add_stat(MEMORY_TAG, sample.memory_mib)
        most_recent = StatsAggregationMethod.MOST_RECENT
        self._stats_reporter.add_stat(PEAK_MEMORY_TAG, sample.peak_memory_mib, most_recent)
        if sample.steps_per_second is not None:
            self._stats_reporter.add_stat(
                STEPS_PER_SECOND_TAG, sample.steps_per_second, most_recent
            )

    @property
    def replay_capacity(self) -> int:
        """Transitions the replay buffer can come to hold.

        buffer_size, or max_steps if fewer: a run never stores more transitions than it takes
        steps.
        """
        return min(self.hyperparameters.buffer_size, self.trainer_settings.max_steps)

    def maybe_load_replay_buffer(self) -> None:
        """ML-Agents' own; a resumed run that saved no replay buffer says what that means.

        ML-Agents resumes such a run from its checkpoint with an empty buffer without a word,
        so the rest of its curve differs from an uninterrupted run's (and a DQN run explores
        little by then, so it refills the buffer from a narrow policy).
        """
        if self.load and not self.checkpoint_replay_buffer:
            logger.warning(
                f"{self.brain_name}: resuming without the replay buffer "
                "(hyperparameters.save_replay_buffer is false): training goes on from the "
                "checkpoint with an empty buffer (updates start again after buffer_init_steps "
                "steps), so the rest of this run's curve is not what an uninterrupted run "
                "gives. Set save_replay_buffer: true for runs that may be resumed."
            )
        super().maybe_load_replay_buffer()  # type: ignore[misc]

    def save_replay_buffer(self) -> None:
        """ML-Agents' own file, written whole or not at all, and once per state.

        ML-Agents writes it in place (a kill during the write leaves a truncated file, which
        the resume cannot read) and, at the end of a run, twice: OffPolicyTrainer.save_model
        saves it in `_checkpoint` and again after it (seconds for a HalfCheetah run, minutes
        for a large pixel buffer). A buffer unchanged since the last save (same step, same
        size) is not written again.
        """
        state = (int(self._step), self.update_buffer.num_experiences)
        filename = os.path.join(self.artifact_path, "last_replay_buffer.hdf5")
        if state == self._replay_buffer_saved_at and os.path.isfile(filename):
            logger.debug(f"Experience Replay Buffer unchanged since its last save: {filename}")
            return
        logger.info(f"Saving Experience Replay Buffer to {filename}...")
        with replaced_atomically(filename) as file:
            self.update_buffer.save_to_file(file, step=state[0])
        logger.info(f"Saved Experience Replay Buffer ({os.path.getsize(filename)} bytes).")
        self._replay_buffer_saved_at = state

    def actor_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of `actor_class` besides ML-Agents' own four."""
        return self.hyperparameters.network_kwargs()

    def check_behavior(self, behavior_name: str, behavior_spec: BehaviorSpec) -> None:
        """Refuses, before anything is built, a behaviour this trainer cannot learn.

        Raises:
            UnityTrainerException: Naming the behaviour and what it asks for.
        """
        refuse_memory(self.trainer_name, behavior_name, self.trainer_settings.network_settings)

    def create_policy(
        self, parsed_behavior_id: BehaviorIdentifiers, behavior_spec: BehaviorSpec
    ) -> TorchPolicy:
        """A TorchPolicy with `actor_class` (what the ONNX exporter traces)."""
        self.check_behavior(parsed_behavior_id.brain_name, behavior_spec)
        policy = TorchPolicy(
            self.seed,
            behavior_spec,
            self.trainer_settings.network_settings,
            self.actor_class,
            self.actor_kwargs(),
        )
        self.maybe_load_replay_buffer()  # type: ignore[attr-defined]
        return policy

    def create_optimizer(self) -> TorchOptimizer:
        """`optimizer_class` for the trainer's policy, told where its run's results are."""
        return self.optimizer_class(  # type: ignore[call-arg]
            self.policy,
            self.trainer_settings,
            behavior_name=self.brain_name,
            results_dir=results_dir_of(self.artifact_path),
        )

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
            self._count_updates_made_before()
            if self.load:
                self._forget_episodes_after_the_checkpoint()
                self._check_the_replay_buffer_step()
            if self.hyperparameters.parsed_mode.spec.pretrains_on_pairs and not self.load:
                self._pretrain_time_aligned(policy)
            if self.hyperparameters.new_input_statistics_steps > 0 and not self.load:
                self._observed_new_inputs = self._new_input_observer(policy)
        except BaseException:
            self.policies.clear()
            raise

    def _new_input_observer(self, policy: Policy) -> ObservedNewInputs:
        """new_input_statistics_steps: every normaliser of the run, the policy's and the
        optimizer's (a resumed run has the estimate in its checkpoint).

        Raises:
            TrainerConfigError: Where the key would do nothing: no normaliser of an
                observation that holds both inherited and new columns.
        """
        actor = policy.actor  # type: ignore[attr-defined]
        widths = [int(size) for size in actor.network_body.observation_encoder.embedding_sizes]
        modules = [actor, *self.optimizer.get_modules().values()]
        observed = ObservedNewInputs(
            [module for module in modules if isinstance(module, torch.nn.Module)],
            new_columns(widths, self.hyperparameters.input_maps),
            steps=self.hyperparameters.new_input_statistics_steps,
        )
        if not observed.normalizers:
            raise TrainerConfigError(
                "hyperparameters.new_input_statistics_steps: expected 0 where no observation "
                "holds both inherited and new inputs under network_settings.normalize: true "
                f"(nothing to observe), got {self.hyperparameters.new_input_statistics_steps!r}"
            )
        return observed

    def observe_new_inputs(self, trajectory: Trajectory, started_at: int) -> None:
        """new_input_statistics_steps: adds a trajectory that started at step `started_at`.

        Each trainer's `_process_trajectory` calls it after its own normaliser update (so the
        estimate written is the last word on the new columns until the window ends).
        """
        observed = self._observed_new_inputs
        if observed is None or not self.is_training:
            return
        if not observed.observing(started_at):
            self._observed_new_inputs = None
            return
        observed.observe(
            [
                np.stack([step.obs[index] for step in trajectory.steps])
                for index in range(len(trajectory.steps[0].obs))
            ]
        )

    def _forget_episodes_after_the_checkpoint(self) -> None:
        dropped = self.episode_log.forget_after(self._step)
        if dropped:
            logger.warning(
                f"{self.brain_name}: resumed from the checkpoint at step {self._step}; the "
                f"{dropped} episodes logged after it (the run stopped without saving) are "
                "dropped from episodes.csv and played again"
            )

    def _check_the_replay_buffer_step(self) -> None:
        # ML-Agents writes the checkpoint and then the replay buffer: a run killed between
        # the two goes on from the new checkpoint with the previous save's buffer.
        saved_at = self.update_buffer.saved_at_step
        if self.checkpoint_replay_buffer and saved_at is not None and saved_at != self._step:
            logger.warning(
                f"{self.brain_name}: the replay buffer was saved at step {saved_at}, the "
                f"checkpoint at step {self._step} (the run was stopped between the two "
                "saves); training goes on with that buffer, so the rest of this run's curve "
                "is not what an uninterrupted run gives"
            )

    def _count_updates_made_before(self) -> None:
        """Sets ML-Agents' update counters to the updates this run has made so far.

        ML-Agents 1.1.0 (OffPolicyTrainer.add_policy) sets a resumed run's `update_steps` to
        step / steps_per_update, but its update loop counts from buffer_init_steps on, so a
        resumed run would make no policy update for buffer_init_steps steps. The optimizer's
        own count, saved with the checkpoint, says how many were made (fewer than the step
        implies if the run was stopped in a burst of updates: those are made up at the first
        update after the resume, as an uninterrupted run would have made them). A checkpoint
        written without the count gets the one an uninterrupted run has at its step. A new
        run starts every saved count at 0, also one initialised from another run's
        checkpoint (`--initialize-from`, which loads those counts with the rest). The
        reward-signal updates (GAIL, curiosity; with extrinsic rewards alone, a mini-batch
        drawn and not used) are counted the same way. A run resumed without its replay
        buffer waits buffer_init_steps steps again before it updates its policy.
        """
        steps_with_updates = max(0, self._step - self.hyperparameters.buffer_init_steps)
        counts = (
            (self.optimizer.update_count, self.steps_per_update),
            (self.optimizer.reward_signal_update_count, self.reward_signal_steps_per_update),
        )
        if not self.load:
            for module in self.optimizer.get_modules().values():
                if isinstance(module, SavedCount):
                    module.value = 0
        for count, steps_per_update in counts:
            if not (self.load and count.restored):
                count.value = update_steps_at(steps_with_updates, steps_per_update) - 1
        self.update_steps = self.optimizer.update_count.value + 1
        self.reward_signal_update_steps = self.optimizer.reward_signal_update_count.value + 1
        if self.load and self.update_buffer.num_experiences == 0:
            # Resumed without a replay buffer: collect buffer_init_steps steps again before
            # updating the policy (ML-Agents' own count), not a burst of updates on the first
            # batch; the reward signals go on from the step, with no burst either.
            self.update_steps = update_steps_at(self._step, self.steps_per_update)
            self.reward_signal_update_steps = update_steps_at(
                steps_with_updates, self.reward_signal_steps_per_update
            )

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
            encoders, targets = zip(*self.optimizer.time_aligned_encoders(), strict=True)
            data.check_holds(path, targets)
        except AlignmentDataError as error:
            raise UnityTrainerException(f"hyperparameters.alignment_data: {error}") from error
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
            head_divergence=self.optimizer.alignment_head_divergence,
            head_weight=self.hyperparameters.alignment_head_weight,
            targets=targets,
        )
        self.optimizer.after_encoder_pretraining()
        summary = {"alignment_data": os.path.abspath(path), **result.summary()}
        os.makedirs(self.artifact_path, exist_ok=True)
        with open(os.path.join(self.artifact_path, "alignment.json"), "w") as file:
            json.dump(summary, file, indent=2)
        logger.info(f"{self.brain_name}: {result.describe(encoders=len(encoders))}")

    def save_model(self) -> None:
        """Saves model and replay buffer, unless set-up failed (then the run is left alone).

        With `threaded: true` ML-Agents saves from its main thread after waiting 1 s for the
        trainer thread, which may still be inside a burst of updates (a minute of them in a
        HalfCheetah run); the save then waits for that advance to end, so the checkpoint
        holds one consistent state (networks, optimizer, counts and replay buffer).
        """
        if not self.policies:
            logger.warning(
                f"{self.brain_name}: set-up did not finish; nothing saved, the run's files are "
                "as they were"
            )
            return
        if not self._advancing.acquire(blocking=False):
            logger.info(f"{self.brain_name}: saving once the trainer thread's updates end")
            self._advancing.acquire()
        try:
            super().save_model()  # type: ignore[misc]
        finally:
            self._advancing.release()

    def _update_end_episode_stats(self, agent_id: str, optimizer: Any) -> None:
        self.episode_log.record(self._step, self.collected_rewards["environment"].get(agent_id, 0))
        super()._update_end_episode_stats(agent_id, optimizer)  # type: ignore[misc]

    @staticmethod
    def create_model_saver(
        trainer_settings: TrainerSettings, model_path: str, load: bool
    ) -> BaseModelSaver:
        """ML-Agents' saver with an ONNX exporter that works on current torch."""
        return ModelRegModelSaver(trainer_settings, model_path, load)

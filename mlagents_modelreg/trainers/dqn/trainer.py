"""The `dqn_modelreg` trainer: DQN on ML-Agents' off-policy trainer, model-regularised."""

from __future__ import annotations

from typing import Any

import numpy as np
from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers
from mlagents.trainers.buffer import BufferKey
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.policy.policy import Policy
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.trainer.off_policy_trainer import OffPolicyTrainer
from mlagents.trainers.trajectory import Trajectory
from mlagents_envs.base_env import BehaviorSpec

from mlagents_modelreg.method.networks import ModelRegQNetwork
from mlagents_modelreg.trainers.dqn.optimizer import DQNModelRegOptimizer
from mlagents_modelreg.trainers.multistep import add_multi_step_fields
from mlagents_modelreg.trainers.replay import PrioritizedAgentBuffer
from mlagents_modelreg.trainers.settings import DQNModelRegSettings
from mlagents_modelreg.trainers.trainer_mixin import ModelRegTrainerMixin

TRAINER_NAME = "dqn_modelreg"


def check_action_spec(behavior_name: str, behavior_spec: BehaviorSpec) -> None:
    """Refuses what a single-branch DQN cannot learn, naming the behaviour.

    Raises:
        UnityTrainerException: For continuous actions or several discrete branches.
    """
    action_spec = behavior_spec.action_spec
    if action_spec.continuous_size > 0:
        raise UnityTrainerException(
            f"{TRAINER_NAME}: behaviour {behavior_name!r} has {action_spec.continuous_size} "
            "continuous actions; expected discrete actions only (use sac_modelreg for "
            "continuous actions)"
        )
    if len(action_spec.discrete_branches) != 1:
        raise UnityTrainerException(
            f"{TRAINER_NAME}: behaviour {behavior_name!r} has discrete branches "
            f"{action_spec.discrete_branches}; expected exactly one branch"
        )


class DQNModelRegTrainer(ModelRegTrainerMixin, OffPolicyTrainer):
    """DQN with an encoder -> unit-norm latent -> Q head network and the latent model.

    Args are those of ML-Agents' OffPolicyTrainer; the hyperparameters are
    DQNModelRegSettings.
    """

    trainer_name = TRAINER_NAME
    actor_class = ModelRegQNetwork
    optimizer_class = DQNModelRegOptimizer
    policy: TorchPolicy
    optimizer: DQNModelRegOptimizer
    hyperparameters: DQNModelRegSettings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.hyperparameters.prioritized_replay:
            self.update_buffer = PrioritizedAgentBuffer(
                alpha=self.hyperparameters.prioritized_replay_alpha,
                beta=self.hyperparameters.prioritized_replay_beta,
                epsilon=self.hyperparameters.prioritized_replay_epsilon,
                capacity=self.replay_capacity,
            )

    def _process_trajectory(self, trajectory: Trajectory) -> None:
        """Adds a trajectory to the replay buffer and advances the exploration schedule."""
        started_at = self._step
        super()._process_trajectory(trajectory)
        agent_id = trajectory.agent_id
        agent_buffer = trajectory.to_agentbuffer()
        self._warn_if_group_reward(agent_buffer)
        if self.is_training:
            self.policy.actor.update_normalization(agent_buffer)
        self.observe_new_inputs(trajectory, started_at)
        self.collected_rewards["environment"][agent_id] += np.sum(
            agent_buffer[BufferKey.ENVIRONMENT_REWARDS]
        )
        rewards = np.zeros(agent_buffer.num_experiences, dtype=np.float32)
        for name, reward_signal in self.optimizer.reward_signals.items():
            evaluated = reward_signal.evaluate(agent_buffer) * reward_signal.strength
            self.collected_rewards[name][agent_id] += np.sum(evaluated)
            rewards += evaluated
        if trajectory.steps[-1].interrupted:
            # A time limit is no terminal state: bootstrap from the real next observation.
            agent_buffer[BufferKey.DONE][-1] = False
        if self.hyperparameters.n_step > 1:
            add_multi_step_fields(
                agent_buffer,
                rewards,
                n_step=self.hyperparameters.n_step,
                gamma=self.optimizer.gamma,
            )
        self._append_to_update_buffer(agent_buffer)
        epsilon = self.hyperparameters.epsilon_at(self._step) if self.is_training else 0.0
        self.policy.actor.exploration_epsilon = epsilon
        self._stats_reporter.add_stat("Policy/Epsilon", epsilon)
        if isinstance(self.update_buffer, PrioritizedAgentBuffer):
            self.update_buffer.beta = self.hyperparameters.importance_exponent_at(
                self._step, self.trainer_settings.max_steps
            )
        if trajectory.done_reached:
            self._update_end_episode_stats(agent_id, self.optimizer)
            if self.is_training:
                self.optimizer.end_episode()

    def check_behavior(self, behavior_name: str, behavior_spec: BehaviorSpec) -> None:
        """Also refuses continuous actions and several discrete branches."""
        super().check_behavior(behavior_name, behavior_spec)
        check_action_spec(behavior_name, behavior_spec)

    def add_policy(self, parsed_behavior_id: BehaviorIdentifiers, policy: Policy) -> None:
        """Also sets the epsilon-greedy actor's epsilon for the run's step.

        A resumed run's step is known only once its checkpoint is loaded; set any earlier, its
        first trajectory would explore with exploration_initial_eps.
        """
        super().add_policy(parsed_behavior_id, policy)
        self.policy.actor.exploration_epsilon = (
            self.hyperparameters.epsilon_at(self._step) if self.is_training else 0.0
        )

    def get_policy(self, name_behavior_id: str) -> Policy:
        """The trainer's only policy."""
        return self.policy

    @staticmethod
    def get_trainer_name() -> str:
        return TRAINER_NAME

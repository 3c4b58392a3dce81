"""ML-Agents' SAC update (`TorchSACOptimizer.update`) without the work whose result it drops.

The same forward passes, the same loss hooks (`sac_q_loss`, `sac_value_loss`,
`sac_policy_loss`, `sac_entropy_loss`, which sac_modelreg extends with the regulariser) in
the same order, the same three Adam steps and the same soft update of the target V, for the
case sac_modelreg supports (continuous actions, no memory). What differs:
- Q1's pass on the policy's sampled actions runs with Q1's weights out of the graph. ML-Agents
  computes their gradients from the policy loss and then zeroes them (value_optimizer's
  zero_grad) before Q1's own loss is back-propagated; here they are never computed, and the
  gradients that reach the actions through Q1 are the same.
- Adam and the soft update are torch's fused / multi-tensor versions (UpdateBackend).
Every optimizer sees the gradients of its own loss only, as in ML-Agents, so the result
differs from `TorchSACOptimizer.update` by rounding only.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch
from mlagents.trainers.buffer import AgentBuffer, BufferKey, RewardSignalUtil
from mlagents.trainers.sac.optimizer_torch import TorchSACOptimizer
from mlagents.trainers.torch_entities.agent_action import AgentAction
from mlagents.trainers.torch_entities.utils import ModelUtils
from mlagents.trainers.trajectory import ObsUtil

from mlagents_modelreg.trainers.update_backend import UpdateBackend


@contextlib.contextmanager
def _weights_out_of_graph(parameters: list[torch.nn.Parameter]) -> Iterator[None]:
    """Forward passes inside record no gradient path to these parameters of a network.

    Gradients still flow through the network to its inputs (the sampled actions). Frozen
    parameters (requires_grad False already) stay frozen.
    """
    parameters = [p for p in parameters if p.requires_grad]
    for parameter in parameters:
        parameter.requires_grad_(False)
    try:
        yield
    finally:
        for parameter in parameters:
            parameter.requires_grad_(True)


def fast_sac_update(
    optimizer: TorchSACOptimizer, batch: AgentBuffer, backend: UpdateBackend
) -> dict[str, float]:
    """One SAC update of `optimizer` on `batch`; returns ML-Agents' update stats.

    Args:
        optimizer: A TorchSACOptimizer (or subclass) of a policy with continuous actions and
            no memory.
        batch: The mini-batch, as ML-Agents' SAC trainer samples it.
        backend: The fast UpdateBackend (Adam flags, soft update).
    """
    policy = optimizer.policy
    rewards = {
        name: ModelUtils.list_to_tensor(batch[RewardSignalUtil.rewards_key(name)])
        for name in optimizer.reward_signals
    }
    n_obs = len(policy.behavior_spec.observation_specs)
    current_obs = [ModelUtils.list_to_tensor(obs) for obs in ObsUtil.from_buffer(batch, n_obs)]
    next_obs = [ModelUtils.list_to_tensor(obs) for obs in ObsUtil.from_buffer_next(batch, n_obs)]
    act_masks = ModelUtils.list_to_tensor(batch[BufferKey.ACTION_MASK])
    actions = AgentAction.from_buffer(batch)

    actor_body = policy.actor.network_body
    q_network = optimizer.q_network
    q_network.q1_network.network_body.copy_normalization(actor_body)
    q_network.q2_network.network_body.copy_normalization(actor_body)
    optimizer.target_network.network_body.copy_normalization(actor_body)
    optimizer._critic.network_body.copy_normalization(actor_body)
    sampled_actions, run_out, _ = policy.actor.get_action_and_stats(
        current_obs, masks=act_masks, memories=None, sequence_length=1
    )
    log_probs = run_out["log_probs"]
    value_estimates, _ = optimizer._critic.critic_pass(current_obs, None, sequence_length=1)

    cont_sampled_actions = sampled_actions.continuous_tensor
    with _weights_out_of_graph(backend.parameters_of(q_network.q1_network)):
        q1p_out, _ = q_network.q1_network(current_obs, actions=cont_sampled_actions)
    with torch.no_grad():
        q2p_out, _ = q_network.q2_network(current_obs, actions=cont_sampled_actions)
    q1_out, q2_out = q_network(current_obs, actions.continuous_tensor)

    with torch.no_grad():
        target_values, _ = optimizer.target_network(next_obs, memories=None, sequence_length=1)
    masks = ModelUtils.list_to_tensor(batch[BufferKey.MASKS], dtype=torch.bool)
    dones = ModelUtils.list_to_tensor(batch[BufferKey.DONE])

    q1_loss, q2_loss = optimizer.sac_q_loss(q1_out, q2_out, target_values, dones, rewards, masks)
    value_loss = optimizer.sac_value_loss(log_probs, value_estimates, q1p_out, q2p_out, masks)
    policy_loss = optimizer.sac_policy_loss(log_probs, q1p_out, masks)
    entropy_loss = optimizer.sac_entropy_loss(log_probs, masks)
    total_value_loss = q1_loss + q2_loss + value_loss

    decay_lr = optimizer.decay_learning_rate.get_value(policy.get_current_step())
    adams = (optimizer.policy_optimizer, optimizer.value_optimizer, optimizer.entropy_optimizer)
    backend.prepare(adams)
    for adam, loss in zip(adams, (policy_loss, total_value_loss, entropy_loss), strict=True):
        ModelUtils.update_learning_rate(adam, decay_lr)
        adam.zero_grad()
        loss.backward()
        adam.step()

    backend.soft_update(optimizer._critic, optimizer.target_network, optimizer.tau)
    return {
        "Losses/Policy Loss": policy_loss.item(),
        "Losses/Value Loss": value_loss.item(),
        "Losses/Q1 Loss": q1_loss.item(),
        "Losses/Q2 Loss": q2_loss.item(),
        "Policy/Discrete Entropy Coeff": torch.mean(
            torch.exp(optimizer._log_ent_coef.discrete)
        ).item(),
        "Policy/Continuous Entropy Coeff": torch.mean(
            torch.exp(optimizer._log_ent_coef.continuous)
        ).item(),
        "Policy/Learning Rate": decay_lr,
    }

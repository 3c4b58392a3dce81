"""n-step returns for dqn_modelreg, stored in ML-Agents' replay buffer.

For row t of a trajectory of L rows and a horizon of n steps, with m = min(n, L - t):

    return    G_t = r_t + gamma r_{t+1} + ... + gamma^(m-1) r_{t+m-1}
    discount  d_t = gamma^m * (1 - done_{t+m-1})
    offset    k_t = m - 1

and the TD target is G_t + d_t * Q_target(o'_{t+k_t}, argmax Q(o'_{t+k_t})). ML-Agents cuts
an episode into trajectories of `time_horizon` rows, so the last n - 1 rows of a cut have a
shorter lookahead (m < n), which is still an unbiased multi-step target of length m. The
1-step fields stay as they are: the latent model is a one-step model and keeps using them.

The lookahead observation is not stored twice: a trajectory is appended to the replay buffer
as contiguous rows, so it is row t + k_t's next observation, gathered when sampling.
"""

from __future__ import annotations

import enum
from typing import Union

import numpy as np
from mlagents.trainers.buffer import AgentBuffer, BufferKey


class MultiStepKey(enum.Enum):
    """Prefixes of the buffer fields n-step returns add (keys are (prefix, suffix) pairs)."""

    RETURN = "n_step_return"
    DISCOUNT = "n_step_discount"
    OFFSET = "n_step_offset"
    NEXT_OBSERVATION = "n_step_next_obs"


MultiStepBufferKey = tuple[MultiStepKey, Union[str, int]]

RETURN_KEY: MultiStepBufferKey = (MultiStepKey.RETURN, "")
DISCOUNT_KEY: MultiStepBufferKey = (MultiStepKey.DISCOUNT, "")
OFFSET_KEY: MultiStepBufferKey = (MultiStepKey.OFFSET, "")


def next_observation_key(index: int) -> MultiStepBufferKey:
    """Key of observation `index` at the end of the lookahead (only in mini-batches)."""
    return (MultiStepKey.NEXT_OBSERVATION, index)


def decode_key(encoded: str) -> MultiStepBufferKey | None:
    """The key that AgentBuffer._encode_key wrote as `encoded`, or None if not ours."""
    prefix, _, suffix = encoded.partition(":")
    try:
        kind = MultiStepKey(prefix)
    except ValueError:
        return None
    return (kind, int(suffix) if kind is MultiStepKey.NEXT_OBSERVATION else suffix)


def multi_step_fields(
    rewards: np.ndarray, dones: np.ndarray, *, n_step: int, gamma: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """G_t, d_t and k_t (see the module docstring) for one trajectory.

    Args:
        rewards: Reward of each row, all reward signals summed and scaled.
        dones: 1.0 where the episode terminated at that row (only the last row can).
        n_step: The horizon n >= 1.
        gamma: The discount.

    Returns:
        Returns, bootstrap discounts (0 where the lookahead ends in a terminal state) and
        row offsets of the lookahead's last row, each of shape (len(rewards),).
    """
    length = len(rewards)
    returns = np.zeros(length, dtype=np.float32)
    discounts = np.zeros(length, dtype=np.float32)
    offsets = np.zeros(length, dtype=np.float32)
    for row in range(length):
        steps = min(n_step, length - row)
        window = np.asarray(rewards[row : row + steps], dtype=np.float64)
        returns[row] = float(np.sum(window * gamma ** np.arange(steps)))
        last = row + steps - 1
        discounts[row] = gamma**steps * (1.0 - float(dones[last]))
        offsets[row] = steps - 1
    return returns, discounts, offsets


def add_multi_step_fields(
    trajectory: AgentBuffer, rewards: np.ndarray, *, n_step: int, gamma: float
) -> None:
    """Writes G_t, d_t and k_t of one trajectory's rows into its AgentBuffer."""
    dones = np.asarray(trajectory[BufferKey.DONE], dtype=np.float32)
    returns, discounts, offsets = multi_step_fields(rewards, dones, n_step=n_step, gamma=gamma)
    trajectory[RETURN_KEY].set(list(returns))
    trajectory[DISCOUNT_KEY].set(list(discounts))
    trajectory[OFFSET_KEY].set(list(offsets))

"""Mode inherit, `new_input_learning_rate_scale`: the new inputs' first weights learn slower.

An inherited network computes at its first step what the source's computed (trainers/inherit.py):
the first layer's weights of the new inputs start at 0. Adam then moves each of them by about
the learning rate per update whatever its gradient's size, so within a few thousand updates
the new inputs add to the first layer's output a signal that the rest of the network never
saw (measured on HopperMoreSensor, after about 9k actor updates: root mean square 0.37 against
the old inputs' 1.38; docs/results/hopper/README.md). Scaling the gradient would not slow
Adam; scaling each update does: after every update these weights are set to their value before
it plus `scale` times the update's change (Adam's own moments as they are). Beyond the paper.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence

import torch

from mlagents_modelreg.trainers.inherit import InputMap, new_first_layer_columns


class NewInputRate:
    """Scales each update of the new inputs' first-layer weights of some networks.

    Args:
        networks: The inherited networks whose optimisers step them (SAC: the actor, and Q1,
            Q2 and V where they were inherited; DQN: the Q-network).
        maps: `inherited_inputs`.
        scale: The factor, in (0, 1]; 1 changes nothing.
    """

    def __init__(
        self, networks: Sequence[torch.nn.Module], maps: Sequence[InputMap], scale: float
    ) -> None:
        if not 0 < scale <= 1:
            raise ValueError(f"scale: expected a number in (0, 1], got {scale!r}")
        self.scale = scale
        self._columns: list[tuple[torch.nn.Parameter, torch.Tensor]] = []
        for network in networks:
            for name, mask in new_first_layer_columns(network, maps).items():
                if mask.any():
                    parameter = network.get_parameter(name)
                    self._columns.append((parameter, torch.as_tensor(mask)))

    @property
    def weights(self) -> int:
        """How many weights are scaled."""
        return sum(int(mask.sum()) * p.shape[0] for p, mask in self._columns)

    @contextlib.contextmanager
    def scaled(self) -> Iterator[None]:
        """Around one update: what it changes in those weights, times `scale`."""
        if self.scale == 1 or not self._columns:
            yield
            return
        before = [p.detach()[:, mask].clone() for p, mask in self._columns]
        yield
        with torch.no_grad():
            for (parameter, mask), old in zip(self._columns, before, strict=True):
                parameter[:, mask] = old + self.scale * (parameter[:, mask] - old)

"""Mode inherit, `new_input_statistics_steps`: the new inputs' normalisation from this run's data.

An inherited run starts with the source's normalisers (trainers/inherit.py), counted as the
source's many steps, so that the old inputs are normalised as the source's networks expect.
The new columns of those observations start at ML-Agents' own prior, mean 0 and variance 1,
and with that count they move to their data's mean and variance at the source's pace: after
as many steps as the source trained they are halfway. Inputs whose spread is far from 1 (the
more-sensor tasks' cinert and cvel, standard deviations of 0.002-8) then reach the networks
shrunk or stretched by that factor for the whole run, and their weights learn on that scale.

With `new_input_statistics_steps: N` the new columns' mean and variance are instead those of
this run's own observations over its first steps (every trajectory that starts before step
N), written into every normaliser of the run (the actor's, and the critics') after each of
those trajectories, counted as the normaliser's whole count (so they go on moving at the old
columns' pace); a column those steps hold constant keeps the prior's variance 1. The new columns'
weights start at 0, so until the first update this changes nothing the networks compute;
with N at most `buffer_init_steps` no update ever sees the estimate change. Beyond the paper.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import torch
from mlagents.trainers.torch_entities.encoders import Normalizer, VectorInput

from mlagents_modelreg.trainers.inherit import InputMap

#: At or below this variance over the observed steps a new column counts as constant.
CONSTANT_VARIANCE = 1e-8


def new_columns(widths: Sequence[int], maps: Sequence[InputMap]) -> dict[int, np.ndarray]:
    """The columns of each observation that the source did not have, where it had some.

    Only observations that some entry of `inherited_inputs` reads start with the source's
    count; the others keep ML-Agents' own normaliser (count 1), which already adapts at once.

    Args:
        widths: This run's observations' widths.
        maps: `inherited_inputs`.

    Returns:
        Observation index -> boolean mask over its columns (True: new), for the observations
        that hold inherited and new columns.
    """
    masks = {}
    for observation, width in enumerate(widths):
        entries = [entry for entry in maps if entry.observation == observation]
        if not entries:
            continue
        new = np.ones(width, dtype=bool)
        for entry in entries:
            new[entry.start : entry.start + entry.size] = False
        if new.any():
            masks[observation] = new
    return masks


class _RunningMoments:
    """Count, mean and summed squared deviation of some columns, merged batch by batch."""

    def __init__(self, width: int) -> None:
        self.count = 0
        self.mean = np.zeros(width)
        self.squares = np.zeros(width)

    def add(self, batch: np.ndarray) -> None:
        """Chan et al.'s parallel merge of a batch (rows: observations) into the moments."""
        batch_count = len(batch)
        if batch_count == 0:
            return
        batch_mean = batch.mean(axis=0)
        batch_squares = ((batch - batch_mean) ** 2).sum(axis=0)
        total = self.count + batch_count
        delta = batch_mean - self.mean
        self.mean = self.mean + delta * batch_count / total
        self.squares = self.squares + batch_squares + delta**2 * self.count * batch_count / total
        self.count = total

    @property
    def variance(self) -> np.ndarray:
        return self.squares / self.count


def vector_normalizers(networks: Iterable[torch.nn.Module]) -> list[tuple[int, Normalizer]]:
    """Every normaliser of a vector observation in `networks`, with its observation's index.

    A network body is a module with an `observation_encoder` (ML-Agents' NetworkBody and this
    package's subclasses); each is listed once however many names reach it.
    """
    found: dict[int, tuple[int, Normalizer]] = {}
    for network in networks:
        for module in network.modules():
            encoder = getattr(module, "observation_encoder", None)
            for index, processor in enumerate(getattr(encoder, "processors", ())):
                if isinstance(processor, VectorInput) and processor.normalizer is not None:
                    found[id(processor.normalizer)] = (index, processor.normalizer)
    return list(found.values())


class ObservedNewInputs:
    """Writes the new columns' mean and variance, from this run's first steps, into the run.

    Args:
        networks: Every network of the run (the actor, the critics and their targets, any
            copies); their normalisers of the observations in `masks` are written.
        masks: new_columns() of the run's observations.
        steps: N: the trajectories that start before this run's step N are observed.
    """

    def __init__(
        self, networks: Iterable[torch.nn.Module], masks: dict[int, np.ndarray], *, steps: int
    ) -> None:
        self.normalizers = [
            (index, normalizer)
            for index, normalizer in vector_normalizers(networks)
            if index in masks
        ]
        for index, normalizer in self.normalizers:
            if len(normalizer.running_mean) != len(masks[index]):
                raise ValueError(
                    f"expected a normaliser of observation {index} with {len(masks[index])} "
                    f"columns, got {len(normalizer.running_mean)}"
                )
        self.masks = masks
        self.steps = steps
        self.moments = {index: _RunningMoments(int(mask.sum())) for index, mask in masks.items()}

    def observing(self, step: int) -> bool:
        """Whether a trajectory that starts at `step` is still observed."""
        return step < self.steps

    def observe(self, observations: Sequence[np.ndarray]) -> None:
        """Adds one trajectory's observations and writes the estimate so far.

        Args:
            observations: The trajectory's observations, one array (steps x columns) per
                observation of the behaviour, in order.
        """
        for index, mask in self.masks.items():
            rows = np.asarray(observations[index], dtype=np.float64)  # steps x columns
            self.moments[index].add(rows[:, mask])
        with torch.no_grad():
            for index, normalizer in self.normalizers:
                moments = self.moments[index]
                if moments.count == 0:
                    continue
                columns = torch.as_tensor(self.masks[index])
                count = float(normalizer.normalization_steps)
                mean = torch.as_tensor(moments.mean, dtype=normalizer.running_mean.dtype)
                # A column the first steps hold (almost) constant keeps the prior's variance 1:
                # its data's scale is unknown, and a variance near 0 at the source's count
                # would clip it at +-5 for most of the run once it moves.
                variance = np.where(moments.variance > CONSTANT_VARIANCE, moments.variance, 1.0)
                summed = torch.as_tensor(variance * count, dtype=normalizer.running_variance.dtype)
                normalizer.running_mean[columns] = mean.to(normalizer.running_mean.device)
                normalizer.running_variance[columns] = summed.to(normalizer.running_variance.device)

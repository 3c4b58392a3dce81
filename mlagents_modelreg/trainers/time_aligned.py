"""The time-aligned baseline's data and pre-training (the paper's appendix, Gupta et al. 2017).

The source policy plays episodes in the source environment; the target environment replays
the same actions from the same seeds; each target observation is paired with the source
encoder's latent of the same time step (:mod:`mlagents_modelreg.research.alignment_rollouts`
collects them, `mlagents-modelreg align` writes them). Before its normal training, a target run in
mode `time_aligned` fits its encoder to those latents with L_align
(:func:`mlagents_modelreg.method.regularizer.alignment_loss`) for `alignment_epochs` batches.

The file is a numpy `.npz`: `observation_<i>` (pairs, *shape) for each target observation,
`source_latent` (pairs, d) float32, and `meta`, a JSON string saying where the pairs came
from. A source whose critics have latents of their own (`latent_q_networks`) also gives
`source_latent_<critic>` (pairs, d) for each (`q1`, `q2`, and `value` with
`regularize_critic`): its critics' latents of the same source observations, to which a
target with `latent_q_networks` fits its critics' encoders. Camera frames are stored as
uint8 where that is exact (see :mod:`mlagents_modelreg.trainers.replay_storage`'s
codecs), so a file of CheetahRunPixels frames holds a quarter of their float32 bytes.

No ML-Agents import: the trainers and the tests use this module as is.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
from torch import nn

from mlagents_modelreg.method.regularizer import alignment_loss
from mlagents_modelreg.trainers.atomic_write import replaced_atomically
from mlagents_modelreg.trainers.replay_storage import CODECS, smallest_exact_encoding

FORMAT_VERSION = 1
_LATENT_KEY = "source_latent"
_CRITIC_LATENT_PREFIX = "source_latent_"
_META_KEY = "meta"
#: The name under which `pretrain_encoders` finds the source actor's latents.
ACTOR_LATENTS = "actor"


class AlignmentDataError(Exception):
    """An alignment file is missing, unreadable, or does not fit the run that reads it."""


def _observation_key(index: int) -> str:
    return f"observation_{index}"


@dataclass(frozen=True)
class AlignmentData:
    """Target observations paired with the source latents of the same time steps.

    Attributes:
        observations: One float32 array (pairs, *shape) per target observation.
        source_latents: float32 (pairs, latent_size), unit norm.
        meta: Where the pairs came from (source checkpoint, environments, seed, steps,
            steps whose agents did not match); written into the file as JSON.
        critic_latents: The source critics' latents of the same observations, by critic
            (``q1``, ``q2``, ``value``), each float32 (pairs, latent_size); empty unless the
            source's critics have latents of their own (`latent_q_networks`).
    """

    observations: list[np.ndarray]
    source_latents: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    critic_latents: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pairs = len(self.source_latents)
        if self.source_latents.ndim != 2:
            raise ValueError(
                f"source_latents: expected shape (pairs, latent_size), "
                f"got {self.source_latents.shape}"
            )
        for index, observation in enumerate(self.observations):
            if len(observation) != pairs:
                raise ValueError(
                    f"observations[{index}]: expected {pairs} rows (one per source latent), "
                    f"got {len(observation)}"
                )
        for name, latents in self.critic_latents.items():
            if latents.shape != self.source_latents.shape:
                raise ValueError(
                    f"critic_latents[{name!r}]: expected shape {self.source_latents.shape} "
                    f"(the actor's latents'), got {latents.shape}"
                )

    def latents_named(self, name: str) -> np.ndarray:
        """The source latents an encoder is fitted to: the actor's or a critic's.

        Raises:
            KeyError: The file holds no latents of that critic.
        """
        if name == ACTOR_LATENTS:
            return self.source_latents
        return self.critic_latents[name]

    @property
    def pairs(self) -> int:
        """Number of (target observation, source latent) pairs."""
        return len(self.source_latents)

    @property
    def latent_size(self) -> int:
        """Size of the source latents."""
        return int(self.source_latents.shape[1])

    def save(self, path: str | Path) -> None:
        """Writes the pairs to a compressed `.npz`, whole or not at all (the folder must exist)."""
        arrays: dict[str, np.ndarray] = {
            _LATENT_KEY: np.asarray(self.source_latents, dtype=np.float32)
        }
        for index, observation in enumerate(self.observations):
            _, arrays[_observation_key(index)] = smallest_exact_encoding(observation)
        for name, latents in self.critic_latents.items():
            arrays[_CRITIC_LATENT_PREFIX + name] = np.asarray(latents, dtype=np.float32)
        meta = {**self.meta, "format_version": FORMAT_VERSION, "pairs": self.pairs}
        arrays[_META_KEY] = np.array(json.dumps(meta))
        with replaced_atomically(path) as file:
            np.savez_compressed(file, **arrays)

    @staticmethod
    def load(path: str | Path) -> AlignmentData:
        """Reads a file written by :meth:`save`.

        Raises:
            AlignmentDataError: Naming the file and what is missing or wrong in it.
        """
        try:
            with np.load(path, allow_pickle=False) as saved:
                contents = {key: saved[key] for key in saved.files}
        except FileNotFoundError as error:
            raise AlignmentDataError(f"{path}: alignment file not found") from error
        except (OSError, ValueError, zipfile.BadZipFile) as error:
            raise AlignmentDataError(
                f"{path}: expected an alignment file written by `mlagents-modelreg align` "
                f"(a numpy .npz), got something else ({error})"
            ) from error
        missing = [key for key in (_LATENT_KEY, _META_KEY) if key not in contents]
        if missing:
            raise AlignmentDataError(
                f"{path}: expected the entries {[_LATENT_KEY, _META_KEY]} of an alignment "
                f"file, missing {missing} (it holds {sorted(contents)})"
            )
        count = sum(1 for key in contents if key.startswith("observation_"))
        observations = []
        for index in range(count):
            key = _observation_key(index)
            if key not in contents:
                raise AlignmentDataError(f"{path}: expected entry {key!r}, got {sorted(contents)}")
            stored = contents[key]
            codec = next((c for c in CODECS if c.dtype == stored.dtype), None)
            if codec is None:
                raise AlignmentDataError(
                    f"{path}: entry {key!r}: expected dtype uint8, int16 or float32, "
                    f"got {stored.dtype}"
                )
            observations.append(codec.decode(stored))
        try:
            meta = json.loads(str(contents[_META_KEY]))
        except json.JSONDecodeError as error:
            raise AlignmentDataError(f"{path}: entry 'meta': expected JSON, got {error}") from error
        critic_latents = {
            key[len(_CRITIC_LATENT_PREFIX) :]: contents[key].astype(np.float32)
            for key in sorted(contents)
            if key.startswith(_CRITIC_LATENT_PREFIX)
        }
        try:
            return AlignmentData(
                observations, contents[_LATENT_KEY].astype(np.float32), meta, critic_latents
            )
        except ValueError as error:
            raise AlignmentDataError(f"{path}: {error}") from error

    def check_fits(
        self, path: str, observation_shapes: Sequence[tuple[int, ...]], latent_size: int
    ) -> None:
        """Raises AlignmentDataError unless the pairs fit a run's observations and latent.

        Args:
            path: The file, for the message.
            observation_shapes: The run's observation shapes, in order.
            latent_size: The run's latent_size.
        """
        own = [tuple(o.shape[1:]) for o in self.observations]
        expected = [tuple(s) for s in observation_shapes]
        if own != expected:
            raise AlignmentDataError(
                f"{path}: expected target observations of shapes {expected} (this run's "
                f"behaviour), got {own}; was it made for another target environment? "
                f"({self.meta.get('target_env', 'target unknown')})"
            )
        if self.latent_size != latent_size:
            raise AlignmentDataError(
                f"{path}: expected source latents of size {latent_size} (this run's "
                f"latent_size), got {self.latent_size}"
            )
        if self.pairs == 0:
            raise AlignmentDataError(f"{path}: expected at least one pair, got none")

    def check_holds(self, path: str, names: Sequence[str]) -> None:
        """Raises AlignmentDataError unless the file holds the latents of each name."""
        missing = [n for n in names if n != ACTOR_LATENTS and n not in self.critic_latents]
        if missing:
            needs = ["latent_q_networks: true"]
            if "value" in missing:
                needs.append("regularize_critic: true (for 'value')")
            raise AlignmentDataError(
                f"{path}: expected the source critics' latents {missing} (entries "
                f"{[_CRITIC_LATENT_PREFIX + n for n in missing]}, which `mlagents-modelreg "
                f"align` records from a source trained with {' and '.join(needs)}), got "
                f"{sorted(self.critic_latents) or 'none'}"
            )


class AlignedEncoder(Protocol):
    """What `pretrain_encoders` needs of an encoder (LatentNetworkBody has it)."""

    training: bool

    def encode(self, inputs: list[torch.Tensor]) -> torch.Tensor: ...

    def train(self, mode: bool = True) -> Any: ...

    def parameters(self, recurse: bool = True) -> Iterator[nn.Parameter]: ...


@dataclass(frozen=True)
class AlignmentResult:
    """How the alignment pre-training went.

    Attributes:
        losses: L_align of each pre-training batch, in order.
        pairs: Pairs it drew from.
        mean_latent_loss: L_align of an encoder that gives every observation the mean source
            latent: the scale to read the losses against (a loss well below it means the
            encoder tells the observations apart as the source does).
        least_loss: The least L_align any encoder (of unit-norm latents) can reach on the
            actor's latents of these pairs (see :func:`indistinct_pairs`): above 0 where pairs
            with the same target observation have different source latents.
        indistinct_share: Share of the pairs whose target observation another pair has too.
        head_losses: The head's divergence of each batch (policy distillation), in order;
            empty without it (the batch's loss is L_align + head_weight * divergence).
    """

    losses: list[float]
    pairs: int
    mean_latent_loss: float = float("nan")
    head_losses: list[float] = field(default_factory=list)
    least_loss: float = float("nan")
    indistinct_share: float = float("nan")

    def summary(self) -> dict[str, Any]:
        """First, last and every hundredth loss (what a run writes to alignment.json)."""
        summary = {
            "pairs": self.pairs,
            "epochs": len(self.losses),
            "mean_latent_loss": self.mean_latent_loss,
            "least_loss": self.least_loss,
            "indistinct_share": self.indistinct_share,
            "first_loss": self.losses[0] if self.losses else None,
            "last_loss": self.losses[-1] if self.losses else None,
            "loss_every_100": _every_hundredth(self.losses),
        }
        if self.head_losses:
            summary["first_head_loss"] = self.head_losses[0]
            summary["last_head_loss"] = self.head_losses[-1]
            summary["head_loss_every_100"] = _every_hundredth(self.head_losses)
        return summary

    def describe(self, *, encoders: int) -> str:
        """One line for the run's log: the losses, and the scales to read them against.

        Args:
            encoders: How many encoders were fitted (L_align is their sum; the mean-latent and
                least-loss figures are the actor's).

        Returns:
            The line; the least loss only where some pairs cannot be told apart, the head's
            divergence only with policy distillation.
        """
        text = (
            f"time-aligned pre-training, {self.pairs} pairs, {len(self.losses)} batches: "
            f"L_align {self.losses[0]:.5f} -> {self.losses[-1]:.5f}"
        )
        if encoders > 1:
            text += f", summed over {encoders} encoders"
        text += (
            " (for the actor's latents the mean source latent would give "
            f"{self.mean_latent_loss:.5f}"
        )
        if self.least_loss > 0:
            text += (
                f"; {self.indistinct_share:.1%} of the pairs share their observation with "
                f"another, so no encoder goes below {self.least_loss:.5f}"
            )
        text += ")"
        if self.head_losses:
            text += (
                f"; the source head's divergence {self.head_losses[0]:.4f} -> "
                f"{self.head_losses[-1]:.4f}"
            )
        return text


def indistinct_pairs(
    observations: Sequence[np.ndarray], latents: np.ndarray
) -> tuple[float, float]:
    """How much of the source latents the target observations cannot tell apart.

    Pairs whose target observations are equal, bit for bit (a CartPole frame difference of a
    cart and pole that did not move a pixel is all zeros), get one latent from any encoder.
    The encoders' latents are unit vectors, so the best one for a group is its mean source
    latent's direction u = s / |s| (s the group's sum), which leaves sum |z|^2 - 2 |s| + n
    of squared error to the group's n latents z.

    Args:
        observations: One array (pairs, *shape) per target observation.
        latents: (pairs, d) source latents (unit vectors).

    Returns:
        The share of the pairs whose target observation another pair has too, and the least
        L_align (mean squared error over pairs and latent elements) an encoder of unit-norm
        latents can reach on them.
    """
    if not len(latents):
        return 0.0, 0.0
    groups: dict[bytes, int] = {}
    ids = np.empty(len(latents), dtype=np.int64)
    for row in range(len(latents)):
        digest = hashlib.blake2b(digest_size=16)
        for observation in observations:
            digest.update(np.ascontiguousarray(observation[row]).tobytes())
        ids[row] = groups.setdefault(digest.digest(), len(groups))
    sizes = np.bincount(ids, minlength=len(groups))
    sums = np.zeros((len(groups), latents.shape[1]), dtype=np.float64)
    np.add.at(sums, ids, latents.astype(np.float64))
    squared = np.zeros(len(groups), dtype=np.float64)
    np.add.at(squared, ids, np.sum(latents.astype(np.float64) ** 2, axis=1))
    errors = squared - 2.0 * np.linalg.norm(sums, axis=1) + sizes
    shared = sizes > 1  # a pair alone is reached exactly (rounding aside)
    share = float(np.mean(shared[ids]))
    return share, max(0.0, float(errors[shared].sum())) / latents.size


def _every_hundredth(losses: list[float]) -> dict[str, float]:
    return {str(i): loss for i, loss in enumerate(losses) if i % 100 == 0}


def pretrain_encoders(
    encoders: Sequence[AlignedEncoder],
    data: AlignmentData,
    *,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    seed: int = 0,
    head_divergence: Callable[[torch.Tensor, torch.Tensor], torch.Tensor] | None = None,
    head_weight: float = 0.0,
    targets: Sequence[str] | None = None,
) -> AlignmentResult:
    """Fits encoders to the source latents: `epochs` Adam steps of summed L_align.

    Each step draws `batch_size` pairs at random (with replacement, so a file of fewer pairs
    still gives full batches); every encoder gets the same batch. Encoders are trained in
    train mode (BatchNorm normalises with the batch, as in their normal training) and left in
    the mode they had. With `head_weight` > 0 the first encoder's loss also carries
    `head_weight * head_divergence(its latents, the source latents)`: how differently the
    source's (loaded, frozen) head acts on the two (policy distillation, beyond the paper).
    Only the encoders' parameters are trained and get gradients; the head's are left alone.

    Args:
        encoders: Modules with an `encode(list of tensors) -> (batch, d)` method. Their
            `encoder_parameters()` are trained where they have one (LatentNetworkBody: phi
            without the policy head), else all their parameters.
        data: The pairs.
        epochs: Number of steps.
        batch_size: Pairs per step.
        learning_rate: Adam's learning rate.
        seed: Seed of the batch draws.
        head_divergence: (latents, source latents) -> scalar divergence of the head's outputs
            on the first from its outputs on the second (the second a fixed target).
        head_weight: Weight of that divergence; 0 leaves it out.
        targets: Per encoder, the latents it is fitted to (see AlignmentData.latents_named);
            default: the source actor's, for every encoder.

    Returns:
        The loss of each step (summed over the encoders); `mean_latent_loss`, `least_loss`
        and `indistinct_share` are the actor latents'.
    """
    if head_weight > 0 and head_divergence is None:
        raise ValueError(f"head_weight {head_weight!r}: expected a head_divergence, got none")
    parameters = [
        p
        for encoder in encoders
        for p in getattr(encoder, "encoder_parameters", encoder.parameters)()
        if p.requires_grad
    ]
    optimizer = torch.optim.Adam(parameters, lr=learning_rate)
    generator = np.random.default_rng(seed)
    observations = [torch.as_tensor(o) for o in data.observations]
    names = list(targets) if targets is not None else [ACTOR_LATENTS] * len(encoders)
    if len(names) != len(encoders):
        raise ValueError(f"targets: expected one per encoder ({len(encoders)}), got {len(names)}")
    source_latents = [torch.as_tensor(data.latents_named(name)) for name in names]
    modes = [encoder.training for encoder in encoders]
    losses: list[float] = []
    head_losses: list[float] = []
    try:
        for encoder in encoders:
            encoder.train()
        for _ in range(epochs):
            rows = torch.as_tensor(generator.integers(0, data.pairs, size=batch_size))
            batch = [o[rows] for o in observations]
            batch_targets = [latents[rows] for latents in source_latents]
            latents = [encoder.encode(batch) for encoder in encoders]
            latent_loss = sum(
                (
                    alignment_loss(latent, target)
                    for latent, target in zip(latents, batch_targets, strict=True)
                ),
                start=torch.zeros(()),
            )
            loss = latent_loss
            if head_divergence is not None and head_weight > 0:
                head_loss = head_divergence(latents[0], batch_targets[0])
                loss = loss + head_weight * head_loss
                head_losses.append(head_loss.item())
            optimizer.zero_grad()
            loss.backward(inputs=parameters)
            optimizer.step()
            losses.append(latent_loss.item())
    finally:
        for encoder, mode in zip(encoders, modes, strict=True):
            encoder.train(mode)
    centred = data.source_latents - data.source_latents.mean(axis=0, keepdims=True)
    share, least = indistinct_pairs(data.observations, data.source_latents)
    return AlignmentResult(
        losses,
        data.pairs,
        float(np.mean(centred**2)),
        head_losses,
        least_loss=least,
        indistinct_share=share,
    )

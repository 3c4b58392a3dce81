"""Mode `inherit` (beyond the paper): the source's networks widened to a new observation.

Where the new observation still holds the old inputs (a sensor added beside the old ones, a
broken one left out, the paper's more-sensor tasks, whose observation is the old one with
cinert and cvel appended), nothing has to be learned again: each network's first layer takes
the source's weights for the columns that read the old inputs and 0 for the rest, every
other weight is the source's, and the run starts with the source's policy, critics and
normalisation. At the first step the new network computes on the new observation exactly
what the source's computed on the old one; the new inputs get gradients as any weight does.

ML-Agents' network bodies concatenate their observations' encodings (a vector observation's
own values, normalised with `normalize: true`) and, in SAC's Q networks, the action after
them, and feed that to `_body_endoder`'s first linear layer. Only that layer and the
observations' processors depend on the observation; everything after them is copied as is.

`inherited_inputs` says where the old inputs are: a list of entries `{observation, start,
source_start, size}`: `size` columns of this run's observation `observation` (a vector),
from its column `start`, are the source's columns `source_start` on, counted along the
source's observations concatenated in their order (all of them vectors). The more-sensor
tasks: `[{size: 17}]` (HalfCheetah, Walker2d) or `[{size: 11}]` (Hopper).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import torch
from mlagents.trainers.torch_entities.encoders import VectorInput

#: The first linear layer of an ML-Agents network body, after the observations' encodings.
FIRST_LAYER = "_body_endoder.seq_layers.0.weight"
#: The observations' processors of a network body (normalisers, visual encoders).
PROCESSORS = "observation_encoder.processors."
#: The second name ML-Agents' NetworkBody registers its processors under (its state dict
#: holds both).
PROCESSOR_ALIAS = "processors."
NORMALIZER = "normalizer."
_ENTRY_KEYS = ("observation", "start", "source_start", "size")


class InheritanceError(ValueError):
    """The source's networks cannot be carried into this run as `inherited_inputs` says."""


@dataclass(frozen=True)
class InputMap:
    """One entry of `inherited_inputs`: where some of the source's inputs are in this run.

    Attributes:
        observation: This run's observation (index in the behaviour's observations).
        start: The first of its columns that reads the source's inputs.
        source_start: The source's column they are, along its observations concatenated.
        size: How many columns.
    """

    observation: int
    start: int
    source_start: int
    size: int

    def describe(self) -> str:
        """E.g. "observation 0 [0:17] <- the source's [0:17]"."""
        return (
            f"observation {self.observation} [{self.start}:{self.start + self.size}] <- the "
            f"source's [{self.source_start}:{self.source_start + self.size}]"
        )


def _is_index(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def parse_input_maps(value: Any) -> tuple[InputMap, ...]:
    """Reads `inherited_inputs` as YAML gives it.

    Args:
        value: A non-empty list of mappings with `size` (an integer >= 1) and optionally
            `observation`, `start`, `source_start` (integers >= 0, default 0).

    Returns:
        The entries, in order.

    Raises:
        ValueError: "expected ..., got ..." naming the bad entry; also where two entries
            give the same column of this run or of the source.
    """
    if not isinstance(value, list) or not value:
        raise ValueError(
            "expected a non-empty list of {observation, start, source_start, size} "
            f"(e.g. [{{size: 17}}]), got {value!r}"
        )
    maps = []
    for index, entry in enumerate(value):
        if not isinstance(entry, dict) or "size" not in entry:
            raise ValueError(f"entry {index}: expected a mapping with a size, got {entry!r}")
        unknown = sorted(set(entry) - set(_ENTRY_KEYS))
        if unknown:
            raise ValueError(f"entry {index}: expected keys among {_ENTRY_KEYS}, got {unknown}")
        fields = {key: entry.get(key, 0) for key in _ENTRY_KEYS}
        for key, number in fields.items():
            if not _is_index(number) or (key == "size" and number < 1):
                least = 1 if key == "size" else 0
                raise ValueError(
                    f"entry {index}: {key}: expected an integer >= {least}, got {number!r}"
                )
        maps.append(InputMap(**fields))
    for first_index, first in enumerate(maps):
        for second in maps[first_index + 1 :]:
            same_target = first.observation == second.observation and _overlap(
                first.start, second.start, first.size, second.size
            )
            if same_target or _overlap(
                first.source_start, second.source_start, first.size, second.size
            ):
                raise ValueError(
                    f"expected entries that give each column once, got {first.describe()} and "
                    f"{second.describe()}"
                )
    return tuple(maps)


def _overlap(first: int, second: int, first_size: int, second_size: int) -> bool:
    return first < second + second_size and second < first + first_size


def _bodies(network: torch.nn.Module) -> dict[str, tuple[list[int], list[bool]]]:
    """Each network body in `network`, by its state-dict prefix: its observations' widths
    (what each processor gives the first layer) and which of them are vectors.

    A body is a module with an `observation_encoder` (ML-Agents' NetworkBody and this
    package's subclasses).
    """
    bodies = {}
    for name, module in network.named_modules():
        encoder = getattr(module, "observation_encoder", None)
        if encoder is not None and hasattr(encoder, "embedding_sizes"):
            widths = [int(size) for size in encoder.embedding_sizes]
            vectors = [isinstance(processor, VectorInput) for processor in encoder.processors]
            bodies[f"{name}." if name else ""] = (widths, vectors)
    return bodies


def new_first_layer_columns(
    network: torch.nn.Module, maps: Sequence[InputMap]
) -> dict[str, torch.Tensor]:
    """The columns of each body's first layer that read no input of the source.

    Those that `inherited_state` sets to 0: every column of the observations' encodings that
    no entry of `maps` fills (a whole new observation's too); SAC's action columns after them
    are the source's.

    Args:
        network: An inherited network (the actor, a critic, DQN's Q-network).
        maps: `inherited_inputs`.

    Returns:
        The first layer's parameter name -> boolean mask over its input columns (True: new).
    """
    masks = {}
    for prefix, (widths, _) in _bodies(network).items():
        name = prefix + FIRST_LAYER
        weight = network.get_parameter(name)
        offsets = [sum(widths[:index]) for index in range(len(widths))]
        new = torch.zeros(weight.shape[1], dtype=torch.bool)
        new[: sum(widths)] = True
        for entry in maps:
            if entry.observation < len(widths):
                column = offsets[entry.observation] + entry.start
                new[column : column + entry.size] = False
        masks[name] = new
    return masks


def _check_vectors(
    source_keys: Sequence[str],
    prefix: str,
    vectors: Sequence[bool],
    maps: Sequence[InputMap],
    *,
    what: str,
) -> None:
    """Refuses a source with an observation that is not a vector, and entries on one here.

    A vector observation's processor holds at most a normaliser; any other key under the
    source's processors is an encoder of another kind of observation (a camera's).
    """
    for key in source_keys:
        rest = key[len(prefix) :].split(".", 3)  # processors alias or observation_encoder
        tail = rest[3] if rest[0] == "observation_encoder" else ".".join(rest[2:])
        if not tail.startswith(NORMALIZER):
            raise InheritanceError(
                f"{what}: expected a source whose observations are all vectors, got an "
                f"encoder of another kind ({key})"
            )
    for entry in maps:
        if entry.observation < len(vectors) and not vectors[entry.observation]:
            raise InheritanceError(
                f"{what}: {entry.describe()}: expected a vector observation, got one that "
                "is not (a camera's inputs cannot take a vector's weights)"
            )


def inherited_state(
    source_state: Mapping[str, torch.Tensor],
    network: torch.nn.Module,
    maps: Sequence[InputMap],
    *,
    what: str,
) -> dict[str, torch.Tensor]:
    """The source's state of one network, widened to this run's observations.

    Args:
        source_state: The source's state dict of the same network.
        network: This run's network (its own state gives the shapes, and the processors of
            observations the source did not have).
        maps: Where the source's inputs are (`inherited_inputs`).
        what: The network in words, for messages ("the policy", "Q1 and Q2").

    Returns:
        A full state dict for `network.load_state_dict`.

    Raises:
        InheritanceError: Naming what does not fit: an entry outside either side's columns,
            a key one side has and the other not, another shape, normalisation on one side
            only, or a source observation that is not a normalised vector.
    """
    own_state = network.state_dict()
    bodies = _bodies(network)
    if not bodies:
        raise InheritanceError(
            f"{what}: expected a network with an ML-Agents network body, got none"
        )
    handled: set[str] = set()
    for prefix in bodies:
        processors = (prefix + PROCESSORS, prefix + PROCESSOR_ALIAS)
        handled.update(key for key in (*own_state, *source_state) if key.startswith(processors))
        handled.add(prefix + FIRST_LAYER)

    # The architecture first: a key one side has and the other not (the processors aside, which
    # differ with the observations) says more than any count of columns.
    def architectural(key: str) -> bool:
        return key not in handled or key.endswith(FIRST_LAYER)

    problems = [
        f"{key} missing in the source"
        for key in own_state
        if key not in source_state and architectural(key)
    ] + [
        f"{key} only in the source"
        for key in source_state
        if key not in own_state and architectural(key)
    ]
    problems += [
        f"{key} {tuple(source_state[key].shape)} (expected {tuple(value.shape)})"
        for key, value in own_state.items()
        if key not in handled
        and key in source_state
        and tuple(source_state[key].shape) != tuple(value.shape)
    ]
    if problems:
        raise InheritanceError(
            f"{what}: expected the source's network with this run's settings (hidden_units, "
            f"num_layers, latent and critic keys) but for its observations, got: "
            f"{'; '.join(sorted(problems)[:6])}"
        )
    state = {key: source_state[key].clone() for key in own_state if key not in handled}
    for prefix, (widths, vectors) in bodies.items():
        processors = (prefix + PROCESSORS, prefix + PROCESSOR_ALIAS)
        source_keys = [key for key in source_state if key.startswith(processors)]
        _check_vectors(source_keys, prefix, vectors, maps, what=what)
        first_layer = prefix + FIRST_LAYER
        weight, source_columns = _widened_first_layer(
            source_state[first_layer],
            own_state[first_layer],
            widths,
            maps,
            what=f"{what}: {first_layer}",
        )
        state[first_layer] = weight
        state.update({key: own_state[key] for key in own_state if key.startswith(processors)})
        normalizers = _inherited_normalizers(
            source_state, own_state, prefix, widths, maps, source_columns, what=what
        )
        for key, value in normalizers.items():
            state[key] = value
            alias = prefix + PROCESSOR_ALIAS + key[len(prefix + PROCESSORS) :]
            if alias in own_state:
                state[alias] = value
    return state


def _widened_first_layer(
    source_weight: torch.Tensor,
    own_weight: torch.Tensor,
    widths: Sequence[int],
    maps: Sequence[InputMap],
    *,
    what: str,
) -> tuple[torch.Tensor, int]:
    """The first layer: the source's columns where the maps say, 0 elsewhere, the action after."""
    if source_weight.shape[0] != own_weight.shape[0]:
        raise InheritanceError(
            f"{what}: expected {own_weight.shape[0]} units as this run's, "
            f"got {source_weight.shape[0]}"
        )
    trailing = own_weight.shape[1] - sum(widths)  # SAC's Q networks: the action's columns
    source_columns = source_weight.shape[1] - trailing
    offsets = [sum(widths[:index]) for index in range(len(widths))]
    weight = torch.zeros_like(own_weight)
    for entry in maps:
        if entry.observation >= len(widths):
            raise InheritanceError(
                f"{what}: {entry.describe()}: expected an observation below {len(widths)}, "
                f"this run's count, got {entry.observation}"
            )
        if entry.start + entry.size > widths[entry.observation]:
            raise InheritanceError(
                f"{what}: {entry.describe()}: expected columns within the observation's "
                f"{widths[entry.observation]}, got up to {entry.start + entry.size}"
            )
        if entry.source_start + entry.size > source_columns:
            raise InheritanceError(
                f"{what}: {entry.describe()}: expected columns within the source's "
                f"{source_columns}, got up to {entry.source_start + entry.size}"
            )
        column = offsets[entry.observation] + entry.start
        weight[:, column : column + entry.size] = source_weight[
            :, entry.source_start : entry.source_start + entry.size
        ]
    if trailing:
        weight[:, -trailing:] = source_weight[:, -trailing:]
    return weight, source_columns


def _inherited_normalizers(
    source_state: Mapping[str, torch.Tensor],
    own_state: Mapping[str, torch.Tensor],
    prefix: str,
    widths: Sequence[int],
    maps: Sequence[InputMap],
    source_columns: int,
    *,
    what: str,
) -> dict[str, torch.Tensor]:
    """The running statistics of the inherited columns, taken from the source's.

    A normaliser divides by sqrt(running_variance / normalization_steps), one count per
    observation: a target observation takes the largest count of the source's observations it
    reads, the inherited columns the source's mean and variance at that count, the new ones
    mean 0 and variance 1 (ML-Agents' start); they move to the data's at the count's pace.
    """
    source_stats = _source_statistics(source_state, prefix, source_columns, what=what)
    state: dict[str, torch.Tensor] = {}
    for observation, width in enumerate(widths):
        base = f"{prefix}{PROCESSORS}{observation}.{NORMALIZER}"
        own_has = base + "running_mean" in own_state
        entries = [entry for entry in maps if entry.observation == observation]
        if entries and own_has != (source_stats is not None):
            raise InheritanceError(
                f"{what}: expected both runs to set network_settings.normalize alike, got it "
                f"{'on' if own_has else 'off'} here and {'off' if own_has else 'on'} in the source"
            )
        if not own_has or not entries or source_stats is None:
            continue
        mean, variance, steps = source_stats
        count = max(
            float(steps[entry.source_start : entry.source_start + entry.size].max())
            for entry in entries
        )
        running_mean = torch.zeros(width)
        running_variance = torch.full((width,), count)
        for entry in entries:
            columns = slice(entry.start, entry.start + entry.size)
            sources = slice(entry.source_start, entry.source_start + entry.size)
            running_mean[columns] = mean[sources]
            running_variance[columns] = variance[sources] * count
        own_steps = own_state[base + "normalization_steps"]
        state[base + "running_mean"] = running_mean.to(own_state[base + "running_mean"].dtype)
        state[base + "running_variance"] = running_variance.to(
            own_state[base + "running_variance"].dtype
        )
        state[base + "normalization_steps"] = (
            torch.tensor(count).to(own_steps.dtype).reshape(own_steps.shape)
        )
    return state


def _source_statistics(
    source_state: Mapping[str, torch.Tensor], prefix: str, source_columns: int, *, what: str
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None:
    """Per source column: mean, variance (per sample) and the count it was taken over."""
    means, variances, counts = [], [], []
    observation = 0
    while f"{prefix}{PROCESSORS}{observation}.{NORMALIZER}running_mean" in source_state:
        base = f"{prefix}{PROCESSORS}{observation}.{NORMALIZER}"
        steps = source_state[base + "normalization_steps"].double().reshape(())
        means.append(source_state[base + "running_mean"].double())
        variances.append(source_state[base + "running_variance"].double() / steps)
        counts.append(torch.full_like(means[-1], float(steps)))
        observation += 1
    if not means:
        return None
    if sum(len(mean) for mean in means) != source_columns:
        raise InheritanceError(
            f"{what}: expected a source whose observations are all vectors (their "
            f"normalisers cover {sum(len(mean) for mean in means)} of its {source_columns} "
            "inputs)"
        )
    return torch.cat(means), torch.cat(variances), torch.cat(counts)

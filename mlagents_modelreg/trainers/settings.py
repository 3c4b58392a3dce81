"""YAML hyperparameters that the model-regularised trainers add to ML-Agents' own.

Every key lives under `hyperparameters:` in a behaviour's trainer config. ML-Agents already
rejects unknown keys; the validators here reject bad values with
"hyperparameters.<key>: expected ..., got ..." before any environment starts.
"""

# No `from __future__ import annotations`: cattrs 1.5 needs real types on attrs fields.

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple, NewType, Optional

import attr
import cattr
from mlagents.trainers.exception import TrainerConfigError
from mlagents.trainers.sac.optimizer_torch import SACSettings
from mlagents.trainers.settings import OffPolicyHyperparamSettings

from mlagents_modelreg.method.kickstart import kickstart_weight_at
from mlagents_modelreg.method.modes import MODE_NAMES, Mode
from mlagents_modelreg.method.regularizer import MODEL_LOSSES, TRANSITION_NORMALIZATIONS
from mlagents_modelreg.trainers.inherit import InputMap, parse_input_maps
from mlagents_modelreg.trainers.linear_kernels import LINEAR_KERNELS
from mlagents_modelreg.trainers.torch_threads import torch_threads
from mlagents_modelreg.trainers.update_backend import UPDATE_BACKENDS

#: How lambda changes over a run: fixed, or linear from `regularizer_weight` to 0 at max_steps.
WEIGHT_SCHEDULES = ("constant", "linear")
#: How DQN's epsilon falls from `exploration_initial_eps` to `exploration_final_eps`.
EXPLORATION_SCHEDULES = ("linear", "exponential")
#: Pixel encoders: ML-Agents' `vis_encode_type`, or the paper's conv-BatchNorm encoder.
PIXEL_ENCODERS = ("mlagents", "paper")
#: Policy heads after the latent: ML-Agents' LinearEncoder (Swish), or the authors' ReLU MLP.
POLICY_HEADS = ("mlagents", "paper")
#: The phases of a run that reuses a source (ModelRegFields.phase_of_update): the regulariser
#: alone trains the encoders, then the critics alone learn, then everything learns.
BINDING_PHASE, CRITIC_WARMUP_PHASE, FULL_PHASE = "binding", "critic_warmup", "full"
#: What `target_update_interval` counts.
TARGET_UPDATE_UNITS = ("updates", "episodes")


#: Field types that cattrs hands to the validators below as YAML wrote them. ML-Agents
#: structures each hyperparameter with cattrs by its declared type before any validator
#: runs: `int` makes "abc" a bare "invalid literal for int()" and cuts 8.5 to 8, `bool` makes
#: "no" True, `str` makes 5 "5". Declared with these types, the value reaches our validators
#: unconverted, and they refuse it naming the key.
#: A type checker sees them as the plain types they hold.
if TYPE_CHECKING:
    Integer = int
    Number = float
    Flag = bool
    Text = str
    Listing = list
else:
    Integer = NewType("Integer", int)
    Number = NewType("Number", float)
    Flag = NewType("Flag", bool)
    Text = NewType("Text", str)
    Listing = NewType("Listing", list)
_UNCONVERTED = (Integer, Number, Flag, Text, Optional[Number], Optional[Text], Optional[Listing])
cattr.register_structure_hook_func(lambda t: t in _UNCONVERTED, lambda value, _t: value)


def _expect(predicate: Callable[[Any], bool], expectation: str) -> Callable[..., None]:
    def validate(_instance: Any, attribute: attr.Attribute, value: Any) -> None:
        if not predicate(value):
            raise TrainerConfigError(
                f"hyperparameters.{attribute.name}: expected {expectation}, got {value!r}"
            )

    return validate


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_optional_text(value: Any) -> bool:
    return value is None or (isinstance(value, str) and value.strip() != "")


def _is_finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


class _ModeOnlyKey(NamedTuple):
    """A key that does something only in some modes; set in another, it is refused.

    Attributes:
        key: The key.
        unset: Its default, the value it must keep in the other modes.
        modes: Which modes it does something in.
        elsewhere: Why it does nothing in the others ("which ...").
        they: How the error's "(only [modes] ...)" ends.
    """

    key: str
    unset: Any
    modes: Callable[[Mode], bool]
    elsewhere: str
    they: str = "do"

    def check(self, settings: Any, mode: Mode) -> None:
        """Raises TrainerConfigError if `settings` set the key in a mode it does nothing in."""
        value = getattr(settings, self.key)
        if value != self.unset and not self.modes(mode):
            allowed = [m.value for m in Mode if self.modes(m)]
            raise TrainerConfigError(
                f"hyperparameters.{self.key}: expected {_as_yaml(self.unset)} in mode "
                f"'{mode.value}', which {self.elsewhere} (only {allowed} {self.they}), got "
                f"{_as_yaml(value)}"
            )


def _as_yaml(value: Any) -> str:
    """A value as YAML spells it (true, false, none), else as Python writes it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return "none" if value is None else repr(value)


def _regularized(mode: Mode) -> bool:
    return mode.uses_regularizer


def _loads_policy(mode: Mode) -> bool:
    return mode.spec.loads_policy


def _inherits(mode: Mode) -> bool:
    return mode.spec.inherits


#: The keys of both trainers that only some modes use.
_MODE_ONLY_KEYS = (
    _ModeOnlyKey(
        "transition_loss_normalization", "none", _regularized, "has no regulariser", "have one"
    ),
    _ModeOnlyKey(
        "binding_warmup_steps", 0, _regularized, "has no regulariser to bind with", "have one"
    ),
    _ModeOnlyKey(
        "latent_moment_weight",
        0,
        lambda mode: bool(mode.spec.loads),
        "loads no source model and so no source latent statistics",
    ),
    _ModeOnlyKey("kickstart_weight", 0, _loads_policy, "loads no policy to keep the new one near"),
    _ModeOnlyKey(
        "inherited_inputs",
        None,
        _inherits,
        "carries no network into this run's observations",
    ),
    _ModeOnlyKey(
        "new_input_statistics_steps",
        0,
        _inherits,
        "carries no normaliser into this run's observations",
    ),
    _ModeOnlyKey(
        "new_input_learning_rate_scale",
        1.0,
        _inherits,
        "carries no network into this run's observations",
    ),
    _ModeOnlyKey(
        "alignment_head_weight",
        0,
        lambda mode: mode.spec.pretrains_on_pairs and mode.spec.reuses_heads,
        "does not fit its encoder to pairs under the source's head",
    ),
)


def _check_input_maps(_instance: Any, _attribute: attr.Attribute, value: Any) -> None:
    if value is not None:
        try:
            parse_input_maps(value)
        except ValueError as error:
            raise TrainerConfigError(f"hyperparameters.inherited_inputs: {error}") from error


@attr.s(auto_attribs=True)
class ModelRegFields:
    """The hyperparameters that both model-regularised trainers add.

    Attributes:
        mode: One of MODE_NAMES; see mlagents_modelreg.method.modes.MODE_TABLE.
        transfer_from: Source of the transferred weights: the path of a source run's
            `checkpoint.pt` (or of its behaviour folder), or a source run id looked up in the
            results folder. Required by the transfer and finetune modes, refused otherwise.
        regularizer_weight: lambda in L_base + lambda * (L_P + L_R). The paper uses 10 for
            3DBall, 18 for CartPole, 1 for MuJoCo. L_P and L_R are averaged over every
            element (batch x latent dims), as in the authors' code.
        regularizer_weight_schedule: "constant", or "linear": lambda falls linearly from
            `regularizer_weight` at step 0 to 0 at `max_steps` (the authors' ML-Agents fork
            for 3DBallHard).
        model_loss: Element-wise loss of L_P and L_R: "mse" (squared error) or "huber"
            (SmoothL1, the authors' CartPole code).
        latent_size: Size d of the L2-normalised encoder output.
        policy_head_layers: Hidden layers (of `network_settings.hidden_units`) between the
            latent and the action distribution; 0 gives the paper's failing linear head.
        pixel_encoder: Encoder of visual observations: "mlagents" uses
            `network_settings.vis_encode_type`; "paper" the paper's three 5x5 convolutions
            (16, 32, 32 channels, stride 2) and a linear layer (images of 29x29 or more).
        policy_head: Layers of the head: "mlagents" (ML-Agents' LinearEncoder: Swish,
            Kaiming-normal weights, zero biases; for DQN also ML-Agents' Q layer) or "paper"
            (the authors' build_mlp: torch's default Linear initialisation and ReLU; for DQN
            also a default-initialised Q layer).
        model_learning_rate: Adam learning rate of P, R and the action encoder; defaults to
            `learning_rate`.
        alignment_data: Mode time_aligned: the `.npz` file of paired target observations and
            source latents that `mlagents-modelreg align` writes. Required by that mode,
            refused otherwise.
        alignment_epochs: Mode time_aligned: Adam steps of the alignment pre-training, each
            on one batch (paper: 1000).
        alignment_batch_size: Mode time_aligned: pairs per pre-training batch, drawn at
            random (paper: 256).
        alignment_head_weight: Mode time_aligned_reuse: weight of policy distillation in the
            alignment pre-training (beyond the paper): the source's head, loaded and frozen,
            should act on the new encoder's latent of a target observation as it does on the
            source latent of the same step (SAC: KL of the policy's Gaussians; DQN: KL of
            the softened Q-values, `alignment_head_temperature`), added to L_align with this
            weight. 0 (the default) fits the latents alone.
        transition_loss_normalization: "none" (the paper's L_P) or "no_change": L_P divided
            by the error of predicting no change, so that latents which stand still or
            collapse cannot make it small (beyond the paper; regularised modes only).
        latent_moment_weight: Weight of a loss that matches the mean and covariance of the
            new encoder's latents to the source's, which a source saves with its model
            (beyond the paper; 0 turns it off; modes that load the source's model only).
        binding_warmup_steps: For the updates of the first this many steps (this /
            `steps_per_update` updates) the regulariser alone trains the encoders (the base
            learner's losses are left out), so that the new encoder is bound to the frozen
            model before it learns from rewards (beyond the paper; regularised modes only; 0
            turns it off).
        inherited_inputs: Mode inherit (beyond the paper): where this run's observations hold
            the source's inputs, a list of {observation, start, source_start, size} (indices
            default 0): `size` columns of vector observation `observation` from `start` are
            the source's columns from `source_start` (along its observations concatenated).
            The more-sensor tasks: [{size: 17}] (HalfCheetah, Walker2d), [{size: 11}]
            (Hopper). See trainers/inherit.py.
        new_input_statistics_steps: Mode inherit: 0 starts the new inputs' normalisation at
            ML-Agents' prior (mean 0, variance 1) counted as the source's steps, so it moves
            to their data's at the source's pace; N > 0 sets it from this run's observations
            of the trajectories that start before step N (with N at most buffer_init_steps no
            update sees it change). Refused where no normalised observation holds both.
            See trainers/new_input_statistics.py (beyond the paper).
        new_input_learning_rate_scale: Mode inherit: each update of the first-layer weights
            of the new inputs (those no `inherited_inputs` entry gives) of every inherited
            network is scaled by this factor, in (0, 1]: they learn this much slower than
            the rest, so that the new inputs enter the inherited networks gradually (Adam
            steps each weight by about the learning rate, whatever its gradient's size).
            1 changes nothing. See trainers/new_input_rate.py (beyond the paper).
        kickstart_weight: Modes that load the source's policy (reuse modes, inherit): weight
            of the KL divergence from the policy as it was when full training began (after
            the warm-ups) to the policy being trained, on the batch's observations, added to
            the loss (kickstarting, Schmitt et al. 2018; beyond the paper). SAC: KL of the policy's
            Gaussians, added to the policy loss; DQN: KL of the softened Q-values
            (`kickstart_temperature`), added to the TD loss. It falls linearly to 0 over
            `kickstart_steps`. 0 turns it off.
        kickstart_steps: Steps over which `kickstart_weight` falls to 0 (counted in updates,
            as the warm-ups); at least 1 when `kickstart_weight` is set.
        update_backend: "fast" (the default): ML-Agents' losses in the same order on the
            fastest matrix multiply of the machine, fused Adam and without the passes whose
            results ML-Agents throws away; numbers differ by rounding only, and learning
            does not (docs/results/3dball/fast). "mlagents": ML-Agents' update code as it is,
            bit for bit, as every result in docs/results before 2026-12-24 was trained (the
            grids that made them say so). See update_backend.py.
        linear_kernel: update_backend fast: the kernel of the linear layers, "auto" (the
            faster of oneDNN and torch's own, timed once per machine and kept, so that
            later runs take the same; linear_kernels.py), "onednn" or "torch". Refused with
            update_backend mlagents unless "auto".
    """

    mode: Text = attr.ib(
        default=Mode.LEARN.value,
        validator=_expect(lambda v: v in MODE_NAMES, f"one of {MODE_NAMES}"),
    )
    transfer_from: Optional[Text] = attr.ib(
        default=None,
        validator=_expect(_is_optional_text, "a checkpoint path or run id (a non-empty string)"),
    )
    regularizer_weight: Number = attr.ib(
        default=1.0,
        validator=_expect(lambda v: _is_finite_number(v) and v >= 0, "a finite number >= 0"),
    )
    regularizer_weight_schedule: Text = attr.ib(
        default="constant",
        validator=_expect(lambda v: v in WEIGHT_SCHEDULES, f"one of {WEIGHT_SCHEDULES}"),
    )
    model_loss: Text = attr.ib(
        default="mse",
        validator=_expect(lambda v: v in MODEL_LOSSES, f"one of {MODEL_LOSSES}"),
    )
    latent_size: Integer = attr.ib(
        default=32, validator=_expect(lambda v: _is_int(v) and v >= 1, "an integer >= 1")
    )
    policy_head_layers: Integer = attr.ib(
        default=2, validator=_expect(lambda v: _is_int(v) and v >= 0, "an integer >= 0")
    )
    pixel_encoder: Text = attr.ib(
        default="mlagents",
        validator=_expect(lambda v: v in PIXEL_ENCODERS, f"one of {PIXEL_ENCODERS}"),
    )
    policy_head: Text = attr.ib(
        default="mlagents",
        validator=_expect(lambda v: v in POLICY_HEADS, f"one of {POLICY_HEADS}"),
    )
    model_learning_rate: Optional[Number] = attr.ib(
        default=None,
        validator=_expect(
            lambda v: v is None or (_is_finite_number(v) and v > 0), "a number > 0 or null"
        ),
    )
    alignment_data: Optional[Text] = attr.ib(
        default=None,
        validator=_expect(_is_optional_text, "the path of an alignment file (a non-empty string)"),
    )
    alignment_epochs: Integer = attr.ib(
        default=1000, validator=_expect(lambda v: _is_int(v) and v >= 1, "an integer >= 1")
    )
    alignment_batch_size: Integer = attr.ib(
        default=256, validator=_expect(lambda v: _is_int(v) and v >= 1, "an integer >= 1")
    )
    alignment_head_weight: Number = attr.ib(
        default=0.0,
        validator=_expect(lambda v: _is_finite_number(v) and v >= 0, "a finite number >= 0"),
    )
    transition_loss_normalization: Text = attr.ib(
        default="none",
        validator=_expect(
            lambda v: v in TRANSITION_NORMALIZATIONS, f"one of {TRANSITION_NORMALIZATIONS}"
        ),
    )
    latent_moment_weight: Number = attr.ib(
        default=0.0,
        validator=_expect(lambda v: _is_finite_number(v) and v >= 0, "a finite number >= 0"),
    )
    binding_warmup_steps: Integer = attr.ib(
        default=0, validator=_expect(lambda v: _is_int(v) and v >= 0, "an integer >= 0")
    )
    inherited_inputs: Optional[Listing] = attr.ib(default=None, validator=_check_input_maps)
    new_input_statistics_steps: Integer = attr.ib(
        default=0, validator=_expect(lambda v: _is_int(v) and v >= 0, "an integer >= 0")
    )
    new_input_learning_rate_scale: Number = attr.ib(
        default=1.0,
        validator=_expect(lambda v: _is_finite_number(v) and 0 < v <= 1, "a number in (0, 1]"),
    )
    kickstart_weight: Number = attr.ib(
        default=0.0,
        validator=_expect(lambda v: _is_finite_number(v) and v >= 0, "a finite number >= 0"),
    )
    kickstart_steps: Integer = attr.ib(
        default=0, validator=_expect(lambda v: _is_int(v) and v >= 0, "an integer >= 0")
    )
    update_backend: Text = attr.ib(
        default="fast",
        validator=_expect(lambda v: v in UPDATE_BACKENDS, f"one of {UPDATE_BACKENDS}"),
    )
    linear_kernel: Text = attr.ib(
        default="auto",
        validator=_expect(lambda v: v in LINEAR_KERNELS, f"one of {LINEAR_KERNELS}"),
    )

    def __attrs_post_init__(self) -> None:
        torch_threads()  # refuses a bad MLAGENTS_MODELREG_TORCH_THREADS before the env starts
        if self.update_backend == "mlagents" and self.linear_kernel != "auto":
            raise TrainerConfigError(
                "hyperparameters.linear_kernel: expected 'auto' with update_backend "
                "'mlagents', which runs torch's own linear as ML-Agents does (only "
                f"update_backend 'fast' chooses a kernel), got {self.linear_kernel!r}"
            )
        mode = Mode(self.mode)
        for mode_only_key in _MODE_ONLY_KEYS:
            mode_only_key.check(self, mode)
        if self.kickstart_weight > 0 and self.kickstart_steps < 1:
            raise TrainerConfigError(
                "hyperparameters.kickstart_steps: expected an integer >= 1 with "
                f"kickstart_weight {self.kickstart_weight!r}, got {self.kickstart_steps!r}"
            )
        if mode.spec.pretrains_on_pairs and self.alignment_data is None:
            raise TrainerConfigError(
                "hyperparameters.alignment_data: expected the alignment file that "
                f"`mlagents-modelreg align` writes for mode '{mode.value}', got none"
            )
        if not mode.spec.pretrains_on_pairs and self.alignment_data is not None:
            raise TrainerConfigError(
                "hyperparameters.alignment_data: expected no alignment file for mode "
                f"'{mode.value}' (only {[m.value for m in Mode if m.spec.pretrains_on_pairs]} read "
                f"one), got {self.alignment_data!r}"
            )
        if mode.spec.inherits and self.inherited_inputs is None:
            raise TrainerConfigError(
                "hyperparameters.inherited_inputs: expected where this run's observations hold "
                f"the source's inputs for mode '{mode.value}' (e.g. [{{size: 17}}]: the first 17 "
                "columns of observation 0 are the source's 17), got none"
            )
        if mode.needs_source and self.transfer_from is None:
            raise TrainerConfigError(
                f"hyperparameters.transfer_from: expected a source checkpoint or run id for "
                f"mode '{mode.value}', got none"
            )
        if not mode.needs_source and self.transfer_from is not None:
            raise TrainerConfigError(
                f"hyperparameters.transfer_from: expected no source for mode '{mode.value}' "
                f"(only {[m.value for m in Mode if m.needs_source]} load one), "
                f"got {self.transfer_from!r}"
            )

    @property
    def critic_warmup_length(self) -> int:
        """Steps in which only the critics learn; none for a trainer without separate critics."""
        return 0

    def phase_of_update(self, updates_made: int) -> str:
        """The phase of an update, after `updates_made` updates, by the steps they stand for.

        Counted in updates, not in the trainer's step: ML-Agents takes in a trajectory when it
        ends or reaches `time_horizon`, and then makes all its updates at once, so a good
        policy's 12 agents x 1000 steps move the step past a warm-up of 10k steps before the
        first of that burst's updates (seen in the first runs of time_aligned_reuse). Update
        k stands for the steps k * `steps_per_update` to (k + 1) * `steps_per_update`.
        """
        steps_per_update = float(getattr(self, "steps_per_update"))  # noqa: B009 - the base's
        return self.phase_at(int(updates_made * steps_per_update))

    def starts_full_training(self, updates_made: int) -> bool:
        """Whether the update after `updates_made` updates is the first of the full phase
        (where kickstarting takes its teacher)."""
        if self.phase_of_update(updates_made) != FULL_PHASE:
            return False
        return updates_made == 0 or self.phase_of_update(updates_made - 1) != FULL_PHASE

    def kickstart_weight_after(self, updates_made: int) -> float:
        """The kickstarting weight of an update, counted as phase_of_update counts."""
        steps = updates_made * float(getattr(self, "steps_per_update"))  # noqa: B009
        warmups = self.binding_warmup_steps + self.critic_warmup_length
        return kickstart_weight_at(
            max(0.0, steps - warmups), self.kickstart_weight, self.kickstart_steps
        )

    def phase_at(self, step: int) -> str:
        """The training phase at a step: BINDING_PHASE, CRITIC_WARMUP_PHASE or FULL_PHASE."""
        if step < self.binding_warmup_steps:
            return BINDING_PHASE
        if step < self.binding_warmup_steps + self.critic_warmup_length:
            return CRITIC_WARMUP_PHASE
        return FULL_PHASE

    def network_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ModelRegActor and ModelRegQNetwork."""
        return {
            "latent_size": self.latent_size,
            "policy_head_layers": self.policy_head_layers,
            "pixel_encoder": self.pixel_encoder,
            "policy_head": self.policy_head,
        }

    def regularizer_weight_at(self, step: int, max_steps: int) -> float:
        """lambda at a training step, following `regularizer_weight_schedule`."""
        if self.regularizer_weight_schedule == "constant" or max_steps <= 0:
            return self.regularizer_weight
        return self.regularizer_weight * max(0.0, 1.0 - step / max_steps)

    @property
    def input_maps(self) -> tuple[InputMap, ...]:
        """`inherited_inputs` read (empty when not set)."""
        return () if self.inherited_inputs is None else parse_input_maps(self.inherited_inputs)

    @property
    def parsed_mode(self) -> Mode:
        """The mode as a Mode member."""
        return Mode(self.mode)

    @property
    def effective_model_learning_rate(self) -> float:
        """The learning rate of the dynamics model (`learning_rate` unless set)."""
        if self.model_learning_rate is None:
            return getattr(self, "learning_rate")  # noqa: B009 - defined by the trainer's base
        return self.model_learning_rate


@attr.s(auto_attribs=True)
class SACModelRegSettings(SACSettings, ModelRegFields):
    """Hyperparameters of `sac_modelreg`: ML-Agents' SAC keys, ModelRegFields and the below.

    Attributes:
        stable_encoder_interval: P and R are fitted on a stable copy of the actor's encoder,
            refreshed every this many updates (m in Algorithm 1).
        detach_next_latent: Treat phi(o') as a fixed target in L_P (true, the paper's
            stopgrad). False lets the gradient flow into phi(o') as well, as the authors'
            ML-Agents fork does for 3DBallHard (`detach_next: false`).
        regularize_critic: Give the value network V its own L2-normalised latent of
            `latent_size` and regularise its encoder too (the fork's `encode_critic`; the
            fork regularises V, not Q1 and Q2). Its stable encoder is SAC's target V network.
        latent_q_networks: Give Q1 and Q2 an L2-normalised latent of `latent_size` of their
            own, as `regularize_critic` gives V (not regularised; beyond the paper): each Q is
            then an encoder of o and a head that reads phi(o) and the action, so that the
            reuse modes can load the source's Q heads (`reuse_q_heads`; the source must set it
            too). In the time-aligned modes every critic encoder with a latent (Q1, Q2, and V
            with `regularize_critic`) is then fitted to the source critic's own latents,
            which `mlagents-modelreg align` records from such a source.
        learn_entropy_coefficient: Tune the entropy coefficient alpha, as ML-Agents' SAC
            always does (true), or keep it at `init_entcoef` (false: the fixed alpha of the
            paper's SAC implementation and of the authors' MuJoCo code, alpha 0.2).
        critic_warmup_steps: Modes that load the source's policy (reuse modes, inherit): after
            `binding_warmup_steps`, for the updates of this many steps (counted as
            `binding_warmup_steps`) only the critics (Q1, Q2, V) learn
            while the loaded policy acts and stays as loaded (its encoder still regularised),
            so that the policy's first updates follow a critic of that policy, not a random
            one (beyond the paper; 0 turns it off).
        critic_warmup_holds_actor: With `critic_warmup_steps`: in the critic warm-up hold the
            actor's encoder too (true: no loss trains any of the actor's weights, so the loaded
            policy acts exactly as loaded), or train it by the regulariser alone (false, as
            the reuse modes need for their new encoders). Beyond the paper; for mode inherit,
            whose encoder is the source's already (a Hopper screen saw the regulariser alone
            move it: its gradient is about 0, yet Adam makes full-size steps of it).
        reuse_value_head: Modes that reuse the source's heads: also load V's head (and the
            target V's) where both runs give V a latent (`regularize_critic: true`); false
            leaves V new. No effect in the other modes.
        reuse_q_heads: Modes that reuse the source's heads, with `latent_q_networks`: also
            load Q1's and Q2's heads (true), or learn them anew (false). No effect otherwise
            (Q1 and Q2 without a latent always learn anew).
        reuse_entropy_coefficient: Modes that reuse the source's heads, and inherit: also
            start from the source's tuned entropy coefficient (true), or from `init_entcoef`
            (false). No effect in the other modes.
        inherit_critics: Mode inherit: also load Q1, Q2, V and target V, widened as the actor
            (true), or learn them anew (false: for a source that did not keep its critics;
            `critic_warmup_steps` and `kickstart_weight` then keep the policy while they
            learn). Refused in the other modes.
    """

    stable_encoder_interval: Integer = attr.ib(
        default=100, validator=_expect(lambda v: _is_int(v) and v >= 1, "an integer >= 1")
    )
    detach_next_latent: Flag = attr.ib(
        default=True, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    regularize_critic: Flag = attr.ib(
        default=False, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    learn_entropy_coefficient: Flag = attr.ib(
        default=True, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    critic_warmup_steps: Integer = attr.ib(
        default=0, validator=_expect(lambda v: _is_int(v) and v >= 0, "an integer >= 0")
    )
    critic_warmup_holds_actor: Flag = attr.ib(
        default=False, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    latent_q_networks: Flag = attr.ib(
        default=False, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    reuse_value_head: Flag = attr.ib(
        default=True, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    reuse_q_heads: Flag = attr.ib(
        default=True, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    reuse_entropy_coefficient: Flag = attr.ib(
        default=True, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    inherit_critics: Flag = attr.ib(
        default=True, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )

    def __attrs_post_init__(self) -> None:
        ModelRegFields.__attrs_post_init__(self)
        mode = Mode(self.mode)
        _ModeOnlyKey(
            "critic_warmup_steps", 0, _loads_policy, "loads no policy to warm the critics up for"
        ).check(self, mode)
        _ModeOnlyKey(
            "inherit_critics", True, _inherits, "carries no network into this run's observations"
        ).check(self, mode)
        if self.critic_warmup_holds_actor and self.critic_warmup_steps == 0:
            raise TrainerConfigError(
                "hyperparameters.critic_warmup_holds_actor: expected false where "
                "critic_warmup_steps is 0 (there is no critic warm-up to hold the actor in), "
                "got true"
            )
        if self.latent_q_networks and self.policy_head_layers < 1:
            raise TrainerConfigError(
                "hyperparameters.policy_head_layers: expected >= 1 with latent_q_networks: "
                "true (an identity head makes each Q linear in the action), got "
                f"{self.policy_head_layers!r}"
            )
        paired = [m.value for m in Mode if m.spec.reuses_heads and m.spec.pretrains_on_pairs]
        if (
            self.latent_q_networks
            and self.reuse_q_heads
            and mode.spec.reuses_heads
            and not mode.spec.pretrains_on_pairs
        ):
            raise TrainerConfigError(
                f"hyperparameters.reuse_q_heads: expected false in mode '{mode.value}', where "
                "nothing fits the Q encoders to the source's latents before the loaded heads "
                f"read them (only {paired} do), got true"
            )

    @property
    def critic_warmup_length(self) -> int:
        """Steps of the critic warm-up (`critic_warmup_steps`)."""
        return self.critic_warmup_steps


@attr.s(auto_attribs=True)
class DQNModelRegSettings(OffPolicyHyperparamSettings, ModelRegFields):
    """Hyperparameters of `dqn_modelreg`: ML-Agents' off-policy keys, ModelRegFields and below.

    The target network is the stable encoder of Algorithm 1 (the paper's choice for DQN), so
    P and R are fitted on its latents.

    Attributes:
        model_loss: As in ModelRegFields, but "huber" by default (the authors' SmoothL1).
        learning_rate: Adam learning rate of the Q-network (paper: 1e-3).
        buffer_size: Replay buffer size (paper: 10000 for CartPole).
        target_update_interval: Updates (or episodes, see `target_update_unit`) between
            copies of the Q-network into the target network (paper: 10).
        target_update_unit: What `target_update_interval` counts: "updates", or
            "episodes" (finished episodes of all agents, counted as trajectories end; the
            copy follows the 1st, (N+1)-th, (2N+1)-th ... episode, as the authors' CartPole
            code, which copies every 10 episodes).
        double_dqn: Choose the next action with the online network and evaluate it with the
            target network; false gives the vanilla DQN target max_a' Q_target(o', a').
        exploration_initial_eps: Epsilon of epsilon-greedy at step 0.
        exploration_final_eps: Epsilon at the end of the schedule (and in inference); at most
            `exploration_initial_eps`.
        exploration_schedule: "linear": epsilon falls linearly over `exploration_steps`;
            "exponential": epsilon = final + (initial - final) * exp(-step /
            `exploration_decay`) (the authors' CartPole code: 0.05 + 0.85 * exp(-t / 200)).
            Epsilon is refreshed each time a trajectory (`time_horizon` steps) arrives.
        exploration_steps: Steps over which epsilon decays linearly ("linear" schedule).
        exploration_decay: Steps in which epsilon's distance to its final value shrinks by a
            factor e ("exponential" schedule).
        gradient_clip_norm: Maximum global norm of the Q-network's gradient; 0 disables.
        gradient_clip_value: Clamp each element of the gradients of the Q-network and of the
            fitted latent model to [-v, v] (the authors' CartPole code: 1); 0 disables.
            Applied before `gradient_clip_norm` when both are set.
        model_loss_skip_terminal: Leave transitions into terminal states out of L_P and L_R
            (the authors' code; a time-limit interruption is no terminal state and stays in).
        act_with_batch_statistics: With BatchNorm in the encoder (`pixel_encoder: paper`),
            choose actions in train mode, normalising with the statistics of the observations
            acted on and updating the running statistics, as the authors' code does. False
            acts with the running statistics (eval mode), as the exported model does.
        n_step: Bootstrap the TD target after n rewards (n-step returns; 1 is plain DQN).
            The latent model still learns one-step transitions.
        prioritized_replay: Sample transitions in proportion to |TD error| ** alpha
            (proportional prioritized replay, Schaul et al. 2016; the paper uses it for
            Acrobot) and weight the TD loss by importance-sampling weights.
        prioritized_replay_alpha: How strongly priorities shape sampling (0 = uniform).
        prioritized_replay_beta: Importance-sampling exponent at step 0; it rises linearly
            to 1 at `max_steps`.
        prioritized_replay_epsilon: Added to |TD error| so that no transition has
            priority 0.
        alignment_head_temperature: With `alignment_head_weight`: the temperature T of the
            softened Q-values softmax(Q / T) whose KL the distillation takes (Rusu et al.
            2016: 0.01; small T goes after the greedy action, not the Q-values' level).
        kickstart_temperature: With `kickstart_weight`: the temperature T of the softened
            Q-values whose KL kickstarting takes (as `alignment_head_temperature`).
    """

    model_loss: Text = attr.ib(
        default="huber",
        validator=_expect(lambda v: v in MODEL_LOSSES, f"one of {MODEL_LOSSES}"),
    )
    learning_rate: Number = attr.ib(
        default=1e-3, validator=_expect(lambda v: _is_finite_number(v) and v > 0, "a number > 0")
    )
    buffer_size: Integer = attr.ib(
        default=10000, validator=_expect(lambda v: _is_int(v) and v >= 1, "an integer >= 1")
    )
    target_update_interval: Integer = attr.ib(
        default=10, validator=_expect(lambda v: _is_int(v) and v >= 1, "an integer >= 1")
    )
    target_update_unit: Text = attr.ib(
        default="updates",
        validator=_expect(lambda v: v in TARGET_UPDATE_UNITS, f"one of {TARGET_UPDATE_UNITS}"),
    )
    double_dqn: Flag = attr.ib(
        default=True, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    alignment_head_temperature: Number = attr.ib(
        default=0.01,
        validator=_expect(lambda v: _is_finite_number(v) and v > 0, "a finite number > 0"),
    )
    kickstart_temperature: Number = attr.ib(
        default=0.01,
        validator=_expect(lambda v: _is_finite_number(v) and v > 0, "a finite number > 0"),
    )
    exploration_initial_eps: Number = attr.ib(
        default=1.0,
        validator=_expect(lambda v: _is_finite_number(v) and 0 <= v <= 1, "a number in [0, 1]"),
    )
    exploration_final_eps: Number = attr.ib(
        default=0.05,
        validator=_expect(lambda v: _is_finite_number(v) and 0 <= v <= 1, "a number in [0, 1]"),
    )
    exploration_steps: Integer = attr.ib(
        default=10000, validator=_expect(lambda v: _is_int(v) and v >= 0, "an integer >= 0")
    )
    exploration_schedule: Text = attr.ib(
        default="linear",
        validator=_expect(lambda v: v in EXPLORATION_SCHEDULES, f"one of {EXPLORATION_SCHEDULES}"),
    )
    exploration_decay: Number = attr.ib(
        default=200.0,
        validator=_expect(lambda v: _is_finite_number(v) and v > 0, "a number > 0"),
    )
    gradient_clip_norm: Number = attr.ib(
        default=10.0, validator=_expect(lambda v: _is_finite_number(v) and v >= 0, "a number >= 0")
    )
    gradient_clip_value: Number = attr.ib(
        default=0.0, validator=_expect(lambda v: _is_finite_number(v) and v >= 0, "a number >= 0")
    )
    model_loss_skip_terminal: Flag = attr.ib(
        default=True, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    act_with_batch_statistics: Flag = attr.ib(
        default=False, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    n_step: Integer = attr.ib(
        default=1, validator=_expect(lambda v: _is_int(v) and v >= 1, "an integer >= 1")
    )
    prioritized_replay: Flag = attr.ib(
        default=False, validator=_expect(lambda v: isinstance(v, bool), "true or false")
    )
    prioritized_replay_alpha: Number = attr.ib(
        default=0.6,
        validator=_expect(lambda v: _is_finite_number(v) and 0 <= v <= 1, "a number in [0, 1]"),
    )
    prioritized_replay_beta: Number = attr.ib(
        default=0.4,
        validator=_expect(lambda v: _is_finite_number(v) and 0 <= v <= 1, "a number in [0, 1]"),
    )
    prioritized_replay_epsilon: Number = attr.ib(
        default=1e-6, validator=_expect(lambda v: _is_finite_number(v) and v > 0, "a number > 0")
    )

    def __attrs_post_init__(self) -> None:
        ModelRegFields.__attrs_post_init__(self)
        if self.exploration_final_eps > self.exploration_initial_eps:
            raise TrainerConfigError(
                "hyperparameters.exploration_final_eps: expected a number <= "
                f"exploration_initial_eps ({self.exploration_initial_eps!r}), "
                f"got {self.exploration_final_eps!r}"
            )

    def network_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ModelRegQNetwork."""
        return {
            **ModelRegFields.network_kwargs(self),
            "act_with_batch_statistics": self.act_with_batch_statistics,
        }

    def epsilon_at(self, step: int) -> float:
        """Epsilon of the exploration schedule at a training step."""
        if self.exploration_schedule == "exponential":
            return self.exploration_final_eps + (
                self.exploration_initial_eps - self.exploration_final_eps
            ) * math.exp(-step / self.exploration_decay)
        if self.exploration_steps == 0 or step >= self.exploration_steps:
            return self.exploration_final_eps
        fraction = step / self.exploration_steps
        return self.exploration_initial_eps + fraction * (
            self.exploration_final_eps - self.exploration_initial_eps
        )

    def importance_exponent_at(self, step: int, max_steps: int) -> float:
        """Beta of prioritized replay at a training step: linear from its start to 1."""
        fraction = min(step / max_steps, 1.0) if max_steps > 0 else 1.0
        return self.prioritized_replay_beta + fraction * (1.0 - self.prioritized_replay_beta)

"""The modes of both trainers, in one table: what each loads, freezes, fits and regularises.

`hyperparameters.mode` picks a row. The settings validate against it, the dynamics
regulariser is built from it, and the table of modes in docs/modes.md is rendered from it
(`markdown_table`; a test keeps the two equal).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

#: The latent dynamics model's parts, as LatentDynamicsModel names its modules.
ACTION_ENCODER = "action_encoder"
TRANSITION = "transition"
REWARD = "reward"
COMPONENTS = (ACTION_ENCODER, TRANSITION, REWARD)
_SYMBOLS = {ACTION_ENCODER: "psi", TRANSITION: "P", REWARD: "R"}


class Mode(str, enum.Enum):
    """What the trainer does with the latent dynamics model; see MODE_TABLE for each."""

    LEARN = "learn"
    TRANSFER = "transfer"
    TRANSFER_TRANSITION = "transfer_transition"
    TRANSFER_REWARD = "transfer_reward"
    SINGLE = "single"
    FINETUNE = "finetune"
    RANDOM = "random"
    TIME_ALIGNED = "time_aligned"
    TRANSFER_REUSE = "transfer_reuse"
    TIME_ALIGNED_REUSE = "time_aligned_reuse"
    INHERIT = "inherit"

    @property
    def spec(self) -> ModeSpec:
        """This mode's row of MODE_TABLE."""
        return MODE_TABLE[self]

    @property
    def needs_source(self) -> bool:
        """Whether this mode loads weights from `transfer_from`."""
        return self.spec.needs_source

    @property
    def uses_regularizer(self) -> bool:
        """Whether the encoder is trained with lambda * (L_P + L_R)."""
        return self.spec.regularizes

    @property
    def frozen_components(self) -> tuple[str, ...]:
        """The parts of the dynamics model that stay fixed during training."""
        return self.spec.frozen

    @property
    def loaded_components(self) -> tuple[str, ...]:
        """The parts of the dynamics model loaded from the source run."""
        return self.spec.loads


@dataclass(frozen=True)
class ModeSpec:
    """One mode.

    Attributes:
        summary: What it does, in a sentence.
        paper_name: Its name in the paper.
        loads: Model parts loaded from `transfer_from` (and frozen).
        frozen: Model parts never fitted (the loaded ones, or a random model's).
        regularizes: Whether the encoder is trained with lambda * (L_P + L_R).
        loads_policy_head: Whether the source's policy head is loaded (and frozen).
        pretrains_on_pairs: Whether the encoder is first fitted to `alignment_data`.
        reuses_heads: Whether the source's heads are loaded and trained on: the policy head
            and action distribution (DQN: the Q head), SAC's tuned entropy coefficient, V's
            head where both runs give V a latent (`regularize_critic`), and Q1's and Q2's
            heads where both give them one (`latent_q_networks`, modes with pairs only).
        inherits: Whether the source's whole agent is loaded and trained on, every network
            widened to the new observation by `inherited_inputs` (the source's inputs keep
            their weights, the others start at weight 0).
    """

    summary: str
    paper_name: str
    loads: tuple[str, ...] = ()
    frozen: tuple[str, ...] = ()
    regularizes: bool = False
    loads_policy_head: bool = False
    pretrains_on_pairs: bool = False
    reuses_heads: bool = False
    inherits: bool = False

    def __post_init__(self) -> None:
        if not set(self.loads) <= set(self.frozen) <= set(COMPONENTS):
            raise ValueError(
                f"loads and frozen: expected loads within frozen within {COMPONENTS}, got "
                f"{self.loads} and {self.frozen}"
            )

    @property
    def needs_source(self) -> bool:
        """Whether the mode reads the source run's checkpoint."""
        return bool(self.loads) or self.loads_policy_head or self.loads_policy

    @property
    def loads_policy(self) -> bool:
        """Whether the source's policy is loaded and trained on (reuse modes and inherit)."""
        return self.reuses_heads or self.inherits

    @property
    def fitted(self) -> tuple[str, ...]:
        """Model parts fitted during training (only where they regularise the encoder)."""
        if not self.regularizes:
            return ()
        return tuple(part for part in COMPONENTS if part not in self.frozen)


_ALL = COMPONENTS
MODE_TABLE: dict[Mode, ModeSpec] = {
    Mode.LEARN: ModeSpec(
        "learn P and R while training (Algorithm 1), regularise the encoder with them",
        'source task; in a target task "Auxiliary"',
        regularizes=True,
    ),
    Mode.TRANSFER: ModeSpec(
        "load P, R and the action encoder from `transfer_from`, freeze them, regularise a new "
        "encoder with them (Algorithm 2)",
        "ours",
        loads=_ALL,
        frozen=_ALL,
        regularizes=True,
    ),
    Mode.TRANSFER_TRANSITION: ModeSpec(
        "load and freeze P (and the action encoder); R learned in the target",
        "transfer P only",
        loads=(ACTION_ENCODER, TRANSITION),
        frozen=(ACTION_ENCODER, TRANSITION),
        regularizes=True,
    ),
    Mode.TRANSFER_REWARD: ModeSpec(
        "load and freeze R (and the action encoder); P learned in the target",
        "transfer R only",
        loads=(ACTION_ENCODER, REWARD),
        frozen=(ACTION_ENCODER, REWARD),
        regularizes=True,
    ),
    Mode.SINGLE: ModeSpec("same network, no regulariser", "Single"),
    Mode.FINETUNE: ModeSpec(
        "load the source policy head, freeze it, train a new encoder, no regulariser",
        "Fine-tune",
        loads_policy_head=True,
    ),
    Mode.RANDOM: ModeSpec(
        "a random, frozen model regularises the encoder",
        "ablation (random model)",
        frozen=_ALL,
        regularizes=True,
    ),
    Mode.TIME_ALIGNED: ModeSpec(
        "before training, fit the encoder to the source's latents at the same time steps of "
        "replayed episodes (`alignment_data`, see below), then train as `single`",
        "Time-aligned (appendix, after Gupta et al. 2017)",
        pretrains_on_pairs=True,
    ),
    Mode.TRANSFER_REUSE: ModeSpec(
        "as `transfer`, and the source's heads (policy, V, entropy coefficient) are loaded and "
        "trained on; with `binding_warmup_steps` the regulariser alone trains the new "
        "encoder first, with `critic_warmup_steps` the critics alone learn next",
        "beyond the paper",
        loads=_ALL,
        frozen=_ALL,
        regularizes=True,
        reuses_heads=True,
    ),
    Mode.TIME_ALIGNED_REUSE: ModeSpec(
        "as `time_aligned` (the actor's encoder fitted to `alignment_data`), then as "
        "`transfer_reuse`: heads loaded, frozen model regularising (lambda 0 turns it off)",
        "beyond the paper",
        loads=_ALL,
        frozen=_ALL,
        regularizes=True,
        pretrains_on_pairs=True,
        reuses_heads=True,
    ),
    Mode.INHERIT: ModeSpec(
        "where the new observation still holds the source's inputs (`inherited_inputs` says "
        "where): the source's whole agent (encoders, heads, critics, entropy coefficient) "
        "carried over, the new inputs starting at weight 0, and trained on; the frozen model "
        "regularises (lambda 0 turns it off)",
        "beyond the paper",
        loads=_ALL,
        frozen=_ALL,
        regularizes=True,
        inherits=True,
    ),
}
MODE_NAMES = tuple(mode.value for mode in Mode)


def _parts(parts: tuple[str, ...]) -> str:
    return ", ".join(_SYMBOLS[part] for part in parts) or "-"


def markdown_table() -> str:
    """The table of modes in docs/modes.md."""
    rows = [
        "| mode | what it does | paper name | loaded from the source | fitted in the run "
        "| regulariser |",
        "|---|---|---|---|---|---|",
    ]
    for mode, spec in MODE_TABLE.items():
        loaded = "policy head" if spec.loads_policy_head else _parts(spec.loads)
        if spec.reuses_heads:
            loaded += ", heads"
        if spec.inherits:
            loaded += ", every network"
        regulariser = "yes" if spec.regularizes else "no"
        rows.append(
            f"| `{mode.value}` | {spec.summary} | {spec.paper_name} | {loaded} "
            f"| {_parts(spec.fitted)} | {regulariser} |"
        )
    return "\n".join(rows) + "\n"

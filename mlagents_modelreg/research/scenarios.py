"""The paper's transfer scenarios: which launchers and configs, and their default budgets.

Read by `mlagents-modelreg experiment` (mlagents_modelreg.research.experiment) and
scripts/reproduce.py.
"""

from __future__ import annotations

from dataclasses import dataclass

METHOD_MODES = (
    "transfer",
    "single",
    "auxiliary",
    "finetune",
    "transfer_p",
    "transfer_r",
    "time_aligned",
    "transfer_reuse",
    "time_aligned_reuse",
    "inherit",
)
#: The methods whose target runs load the source run (time_aligned: through the pairs that
#: `mlagents-modelreg align` makes of it).
METHODS_WITH_SOURCE = (
    "transfer",
    "finetune",
    "transfer_p",
    "transfer_r",
    "time_aligned",
    "inherit",
)


@dataclass(frozen=True)
class Scenario:
    """A source and a target environment with their configs.

    Attributes:
        source: Source launcher (and behaviour) name.
        target: Target launcher (and behaviour) name.
        source_steps: Default source budget.
        target_steps: Default target budget.
        report_at: Default report points (steps, or episodes if by_episode).
        by_episode: Compare after N episodes instead of N steps.
        source_config: Config name of the source (`<name>.yaml`) when it is not `source`.
        target_config: Config prefix of the targets (`<name>_<method>.yaml`) when it is not
            `target`.
    """

    source: str
    target: str
    source_steps: int
    target_steps: int
    report_at: tuple[int, ...]
    by_episode: bool = False
    source_config: str = ""
    target_config: str = ""


SCENARIOS = {
    "3dball": Scenario("3DBall", "3DBallHard", 120000, 300000, (60000, 120000, 240000)),
    # 200-step episodes (CartPole-v0), as the authors' code and the paper's figure.
    "cartpole": Scenario(
        "CartPoleV0",
        "CartPolePixelsV0",
        60000,
        60000,
        (100, 200),
        True,
        source_config="CartPole",
        target_config="CartPolePixels",
    ),
    "acrobot": Scenario("Acrobot", "AcrobotPixels", 250000, 500000, (250000, 500000)),
    "halfcheetah": Scenario(
        "HalfCheetah", "HalfCheetahMoreSensor", 1000000, 1000000, (200000, 1000000)
    ),
    "hopper": Scenario("Hopper", "HopperMoreSensor", 1000000, 1000000, (200000, 1000000)),
    "walker2d": Scenario("Walker2d", "Walker2dMoreSensor", 1000000, 1000000, (200000, 1000000)),
    "cheetahrun": Scenario("CheetahRun", "CheetahRunPixels", 125000, 125000, (125000,)),
}

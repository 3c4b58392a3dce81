"""The mode table: consistent with the model, the settings and docs/modes.md."""

from __future__ import annotations

from pathlib import Path

import pytest

from mlagents_modelreg.method.modes import COMPONENTS, MODE_TABLE, Mode, ModeSpec, markdown_table
from mlagents_modelreg.method.regularizer import LatentDynamicsModel

MODES_PAGE = Path(__file__).resolve().parents[2] / "docs" / "modes.md"


def test_every_mode_has_a_row() -> None:
    assert set(MODE_TABLE) == set(Mode)


def test_the_component_names_are_the_models_modules() -> None:
    model = LatentDynamicsModel(4, continuous_action_size=2)
    assert {key.split(".", 1)[0] for key in model.state_dict()} == set(COMPONENTS)


#: What each mode did before the table existed (settings.py at 7f3bde6), written out:
#: (needs a source, regularises, frozen parts, fitted parts).
_P, _R, _PSI = "transition", "reward", "action_encoder"
_EXPECTED = {
    Mode.LEARN: (False, True, set(), {_PSI, _P, _R}),
    Mode.TRANSFER: (True, True, {_PSI, _P, _R}, set()),
    Mode.TRANSFER_TRANSITION: (True, True, {_PSI, _P}, {_R}),
    Mode.TRANSFER_REWARD: (True, True, {_PSI, _R}, {_P}),
    Mode.SINGLE: (False, False, set(), set()),
    Mode.FINETUNE: (True, False, set(), set()),
    Mode.RANDOM: (False, True, {_PSI, _P, _R}, set()),
    Mode.TIME_ALIGNED: (False, False, set(), set()),
    # Beyond the paper (2026-12-24): the transfer modes that also reuse the source's heads.
    Mode.TRANSFER_REUSE: (True, True, {_PSI, _P, _R}, set()),
    Mode.TIME_ALIGNED_REUSE: (True, True, {_PSI, _P, _R}, set()),
    # Beyond the paper (2026-12-24, session 27): the source's whole agent, widened.
    Mode.INHERIT: (True, True, {_PSI, _P, _R}, set()),
}


@pytest.mark.parametrize("mode", list(Mode))
def test_each_mode_does_what_it_did_before_the_table(mode: Mode) -> None:
    needs_source, regularizes, frozen, fitted = _EXPECTED[mode]
    assert mode.needs_source is needs_source
    assert mode.uses_regularizer is regularizes
    assert set(mode.frozen_components) == frozen
    assert set(mode.spec.fitted) == fitted


def test_the_paper_modes_read_as_the_paper_says() -> None:
    assert Mode.TRANSFER.loaded_components == COMPONENTS and Mode.TRANSFER.spec.fitted == ()
    assert Mode.LEARN.spec.fitted == COMPONENTS and not Mode.LEARN.needs_source
    assert not Mode.SINGLE.uses_regularizer and not Mode.SINGLE.needs_source
    assert Mode.RANDOM.frozen_components == COMPONENTS and not Mode.RANDOM.needs_source


def test_only_the_reuse_modes_reuse_heads_and_the_paper_modes_stay_as_they_were() -> None:
    reusing = {mode for mode in Mode if mode.spec.reuses_heads}
    assert reusing == {Mode.TRANSFER_REUSE, Mode.TIME_ALIGNED_REUSE}
    assert Mode.TIME_ALIGNED_REUSE.spec.pretrains_on_pairs
    assert not Mode.FINETUNE.spec.reuses_heads and Mode.FINETUNE.spec.loads_policy_head


def test_a_row_cannot_load_what_it_does_not_freeze() -> None:
    with pytest.raises(ValueError, match="expected loads within frozen"):
        ModeSpec("x", "x", loads=("transition",), frozen=())


def test_the_modes_page_shows_the_table() -> None:
    assert markdown_table() in MODES_PAGE.read_text(encoding="utf-8")

"""torch_threads: MLAGENTS_MODELREG_TORCH_THREADS in the trainer process."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import pytest
import torch
from mlagents.trainers.exception import TrainerConfigError
from mlagents.trainers.settings import RunOptions
from trainer_helpers import dqn_settings

from mlagents_modelreg.trainers.torch_threads import (
    TORCH_THREADS_VARIABLE,
    apply_torch_threads,
    torch_threads,
)


@pytest.fixture
def threads_restored() -> Iterator[int]:
    before = torch.get_num_threads()
    yield before
    torch.set_num_threads(before)


def test_unset_or_empty_leaves_ml_agents_choice(threads_restored: int) -> None:
    assert torch_threads({}) is None
    assert torch_threads({TORCH_THREADS_VARIABLE: " "}) is None
    assert apply_torch_threads({}) == threads_restored == torch.get_num_threads()


def test_a_count_is_applied(threads_restored: int) -> None:
    assert torch_threads({TORCH_THREADS_VARIABLE: "2"}) == 2
    assert apply_torch_threads({TORCH_THREADS_VARIABLE: "2"}) == 2 == torch.get_num_threads()
    assert apply_torch_threads({TORCH_THREADS_VARIABLE: "1"}) == 1 == torch.get_num_threads()


@pytest.mark.parametrize("text", ["0", "-1", "two", "1.5"])
def test_a_bad_count_is_refused_by_name(text: str, threads_restored: int) -> None:
    got = re.escape(repr(text))
    expected = f"{TORCH_THREADS_VARIABLE}: expected a positive integer .*, got {got}$"
    with pytest.raises(TrainerConfigError, match=expected):
        apply_torch_threads({TORCH_THREADS_VARIABLE: text})
    assert torch.get_num_threads() == threads_restored


def test_a_trainer_of_this_package_applies_it_when_created(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, threads_restored: int
) -> None:
    from mlagents.plugins.trainer_type import register_trainer_plugins

    from mlagents_modelreg.trainers.dqn.trainer import DQNModelRegTrainer

    register_trainer_plugins()
    wanted = 2 if threads_restored != 2 else 3
    monkeypatch.setenv(TORCH_THREADS_VARIABLE, str(wanted))
    DQNModelRegTrainer("B", 10, dqn_settings(), True, False, 0, str(tmp_path / "B"))
    assert torch.get_num_threads() == wanted


def _behaviour_options(trainer_type: str) -> RunOptions:
    from mlagents.plugins.trainer_type import register_trainer_plugins

    register_trainer_plugins()
    return RunOptions.from_dict({"behaviors": {"B": {"trainer_type": trainer_type}}})


@pytest.mark.parametrize("trainer_type", ["sac_modelreg", "dqn_modelreg"])
def test_a_bad_count_is_refused_when_the_config_is_parsed(
    trainer_type: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """mlagents-learn parses the config before it starts the environment."""
    monkeypatch.setenv(TORCH_THREADS_VARIABLE, "0")
    with pytest.raises(TrainerConfigError, match=f"^{TORCH_THREADS_VARIABLE}: expected"):
        _behaviour_options(trainer_type)


def test_a_config_of_stock_trainers_only_ignores_the_variable(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(TORCH_THREADS_VARIABLE, "0")
    assert _behaviour_options("sac").behaviors["B"].trainer_type == "sac"

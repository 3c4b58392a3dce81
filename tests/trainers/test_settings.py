"""YAML hyperparameters of sac_modelreg, parsed the way mlagents-learn parses them."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import attr
import pytest
import yaml
from mlagents.plugins.trainer_type import register_trainer_plugins
from mlagents.trainers.exception import TrainerConfigError
from mlagents.trainers.sac.optimizer_torch import SACSettings
from mlagents.trainers.settings import OffPolicyHyperparamSettings, RunOptions

from mlagents_modelreg.method.modes import MODE_NAMES, Mode
from mlagents_modelreg.trainers.settings import (
    DQNModelRegSettings,
    ModelRegFields,
    SACModelRegSettings,
)

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True, scope="module")
def _plugins() -> None:
    register_trainer_plugins()


def _run_options(**hyperparameters: Any) -> RunOptions:
    config = {
        "behaviors": {
            "3DBall": {"trainer_type": "sac_modelreg", "hyperparameters": hyperparameters}
        }
    }
    return RunOptions.from_dict(config)


def test_defaults_parse() -> None:
    settings = _run_options().behaviors["3DBall"].hyperparameters
    assert isinstance(settings, SACModelRegSettings)
    assert settings.parsed_mode is Mode.LEARN
    assert settings.effective_model_learning_rate == settings.learning_rate


@pytest.mark.parametrize(
    ("hyperparameters", "message"),
    [
        (
            {"regularizer_weight": -1.0},
            r"regularizer_weight: expected a finite number >= 0, got -1.0",
        ),
        ({"latent_size": 0}, r"latent_size: expected an integer >= 1, got 0"),
        ({"mode": "transfr"}, r"mode: expected one of .*'transfer'.*, got 'transfr'"),
        ({"policy_head_layers": -1}, r"policy_head_layers: expected an integer >= 0, got -1"),
        (
            {"policy_head": "relu"},
            r"policy_head: expected one of \('mlagents', 'paper'\), got 'relu'",
        ),
        ({"stable_encoder_interval": 0}, r"stable_encoder_interval: expected an integer >= 1"),
        ({"model_learning_rate": 0.0}, r"model_learning_rate: expected a number > 0"),
        (
            {"mode": "transfer"},
            r"transfer_from: expected a source .* for mode 'transfer', got none",
        ),
        ({"mode": "learn", "transfer_from": "src"}, r"transfer_from: expected no source"),
        (
            {"mode": "time_aligned"},
            r"alignment_data: expected the alignment file .* for mode 'time_aligned', got none",
        ),
        (
            {"mode": "single", "alignment_data": "pairs.npz"},
            r"alignment_data: expected no alignment file for mode 'single' .* got 'pairs.npz'",
        ),
        ({"alignment_epochs": 0}, r"alignment_epochs: expected an integer >= 1, got 0"),
        ({"alignment_batch_size": 2.5}, r"alignment_batch_size: expected an integer >= 1"),
        ({"latent_sise": 8}, r"latent_sise .* is invalid"),
        (
            {"transition_loss_normalization": "delta"},
            r"transition_loss_normalization: expected one of \('none', 'no_change'\), got 'delta'",
        ),
        (
            {"mode": "single", "transition_loss_normalization": "no_change"},
            r"transition_loss_normalization: expected 'none' in mode 'single'",
        ),
        ({"latent_moment_weight": -0.5}, r"latent_moment_weight: expected a finite number >= 0"),
        (
            {"mode": "learn", "latent_moment_weight": 1.0},
            r"latent_moment_weight: expected 0 in mode 'learn', which loads no source model",
        ),
        ({"binding_warmup_steps": -1}, r"binding_warmup_steps: expected an integer >= 0, got -1"),
        (
            {"mode": "single", "binding_warmup_steps": 100},
            r"binding_warmup_steps: expected 0 in mode 'single', which has no regulariser",
        ),
        ({"critic_warmup_steps": 1.5}, r"critic_warmup_steps: expected an integer >= 0, got 1.5"),
        (
            {"mode": "transfer", "transfer_from": "src", "critic_warmup_steps": 100},
            r"critic_warmup_steps: expected 0 in mode 'transfer', which loads no policy",
        ),
        ({"reuse_value_head": "yes"}, r"reuse_value_head: expected true or false, got 'yes'"),
        (
            {"mode": "time_aligned_reuse", "transfer_from": "src"},
            r"alignment_data: expected the alignment file .* mode 'time_aligned_reuse', got none",
        ),
        (
            {"mode": "time_aligned", "alignment_data": "p.npz", "alignment_head_weight": 1.0},
            r"alignment_head_weight: expected 0 in mode 'time_aligned', which does not fit its "
            r"encoder to pairs under the source's head \(only \['time_aligned_reuse'\] do\), "
            r"got 1.0",
        ),
        (
            {"alignment_head_weight": -1.0},
            r"alignment_head_weight: expected a finite number >= 0, got -1.0",
        ),
    ],
)
def test_bad_hyperparameters_are_refused(hyperparameters: dict, message: str) -> None:
    with pytest.raises(TrainerConfigError, match=message):
        _run_options(**hyperparameters)


def test_every_mode_is_accepted() -> None:
    for mode in MODE_NAMES:
        source = {"transfer_from": "src"} if Mode(mode).needs_source else {}
        if Mode(mode).spec.pretrains_on_pairs:
            source = {**source, "alignment_data": "pairs.npz"}
        if Mode(mode).spec.inherits:
            source = {**source, "inherited_inputs": [{"size": 8}]}
        assert _run_options(mode=mode, **source).behaviors["3DBall"].hyperparameters.mode == mode


@pytest.mark.parametrize(
    "path", sorted((REPO / "trainer_configs").glob("*.yaml")), ids=lambda p: p.name
)
def test_shipped_configs_parse(path: Path) -> None:
    options = RunOptions.from_dict(yaml.safe_load(path.read_text()))
    for behavior in options.behaviors.values():
        assert behavior.trainer_type in ("sac_modelreg", "dqn_modelreg")


@pytest.mark.parametrize(
    ("hyperparameters", "message"),
    [
        ({"latent_size": "abc"}, r"latent_size: expected an integer >= 1, got 'abc'"),
        ({"latent_size": 8.5}, r"latent_size: expected an integer >= 1, got 8.5"),
        ({"policy_head_layers": "2"}, r"policy_head_layers: expected an integer >= 0, got '2'"),
        ({"regularizer_weight": "ten"}, r"regularizer_weight: expected a finite number >= 0"),
        ({"model_learning_rate": "x"}, r"model_learning_rate: expected a number > 0 or null"),
        ({"detach_next_latent": "no"}, r"detach_next_latent: expected true or false, got 'no'"),
        (
            {"learn_entropy_coefficient": 0},
            r"learn_entropy_coefficient: expected true or false, got 0",
        ),
        (
            {"mode": "transfer", "transfer_from": 5},
            r"transfer_from: expected a checkpoint path or run id .*, got 5",
        ),
    ],
)
def test_wrong_types_are_refused_before_conversion(hyperparameters: dict, message: str) -> None:
    with pytest.raises(TrainerConfigError, match=message):
        _run_options(**hyperparameters)


def _dqn_options(**hyperparameters: Any) -> RunOptions:
    behaviour = {"trainer_type": "dqn_modelreg", "hyperparameters": hyperparameters}
    return RunOptions.from_dict({"behaviors": {"CartPole": behaviour}})


def test_exploration_final_eps_above_initial_is_refused() -> None:
    expected = (
        r"exploration_final_eps: expected a number <= exploration_initial_eps \(0.2\), got 0.5"
    )
    with pytest.raises(TrainerConfigError, match=expected):
        _dqn_options(exploration_initial_eps=0.2, exploration_final_eps=0.5)


def test_dqn_integers_arrive_unconverted() -> None:
    with pytest.raises(TrainerConfigError, match=r"n_step: expected an integer >= 1, got 2.5"):
        _dqn_options(n_step=2.5)
    settings = _dqn_options(n_step=3, exploration_final_eps=0.1).behaviors["CartPole"]
    assert settings.hyperparameters.n_step == 3


def test_dqn_distillation_temperature_must_be_positive() -> None:
    with pytest.raises(
        TrainerConfigError, match=r"alignment_head_temperature: expected a finite number > 0, got 0"
    ):
        _dqn_options(alignment_head_temperature=0)
    settings = _dqn_options(alignment_head_temperature=0.1).behaviors["CartPole"]
    assert settings.hyperparameters.alignment_head_temperature == 0.1


HYPERPARAMETERS_PAGE = REPO / "docs" / "hyperparameters.md"


def _documented_keys() -> dict[str, dict[str, str]]:
    """Per table of docs/hyperparameters.md (both, sac, dqn): key -> its default cell."""
    text = HYPERPARAMETERS_PAGE.read_text(encoding="utf-8")
    tables: dict[str, dict[str, str]] = {}
    for name, heading in (
        ("both", "Both trainers:"),
        ("sac", "`sac_modelreg` only:"),
        ("dqn", "`dqn_modelreg` only"),
    ):
        lines = text.split(heading, 1)[1].splitlines()
        start = next(i for i, line in enumerate(lines) if line.startswith("|"))
        end = next(i for i in range(start, len(lines)) if not lines[i].startswith("|"))
        rows = [re.match(r"^\| `([a-z_]+)` \| ([^|]+) \|", line) for line in lines[start:end]]
        tables[name] = {row.group(1): row.group(2).strip() for row in rows if row}
    return tables


def _own_fields(settings: type, *bases: type) -> dict[str, Any]:
    inherited = {f.name for base in bases for f in attr.fields(base)}
    return {f.name: f.default for f in attr.fields(settings) if f.name not in inherited}


def _as_documented(value: Any) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def test_the_hyperparameters_page_lists_every_key_and_its_default() -> None:
    documented = _documented_keys()
    in_code = {
        "both": {f.name: f.default for f in attr.fields(ModelRegFields)},
        "sac": _own_fields(SACModelRegSettings, SACSettings, ModelRegFields),
        "dqn": _own_fields(DQNModelRegSettings, OffPolicyHyperparamSettings, ModelRegFields),
    }
    for table, fields in in_code.items():
        assert set(documented[table]) == set(fields), table
        for key, default in fields.items():
            cell = documented[table][key]
            single = re.fullmatch(r"`([^`]+)`", cell)
            if single is None or key == "model_learning_rate":  # "`mse` (SAC), `huber` (DQN)"
                continue  # model_learning_rate's default reads `learning_rate`
            shown = single.group(1)
            if isinstance(default, (int, float)) and not isinstance(default, bool):
                assert float(shown) == pytest.approx(default), (table, key)
            else:
                assert shown == _as_documented(default), (table, key)

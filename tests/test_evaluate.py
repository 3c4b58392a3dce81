"""`mlagents-modelreg evaluate`: test episodes of an exported policy in a launcher."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from trainer_helpers import behavior_spec, make_policy, trainer_settings

from mlagents_modelreg import cli
from mlagents_modelreg.evaluate import EvaluateError, evaluate
from mlagents_modelreg.export import LegacyOnnxSerializer
from mlagents_modelreg.paths import ENV_DIR


@pytest.fixture(scope="module")
def policy_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An untrained 3DBall policy (8 observations, 2 continuous actions), as a run exports it."""
    folder = tmp_path_factory.mktemp("policy")
    policy = make_policy(behavior_spec((8,), 2), trainer_settings())
    LegacyOnnxSerializer(policy).export_policy_model(str(folder / "3DBall"))
    return folder / "3DBall.onnx"


def test_the_episodes_are_counted_and_deterministic_actions_repeat(policy_file: Path) -> None:
    first = evaluate(policy_file, ENV_DIR / "3DBall", episodes=3, seed=1)
    assert first.largest_action is not None and first.largest_action <= 1.0
    assert "warning" not in first.summary()
    again = evaluate(policy_file, ENV_DIR / "3DBall", episodes=3, seed=1)
    assert first.behavior == "3DBall" and first.deterministic
    assert len(first.returns) == 3 and first.steps > 0
    # 3DBall pays 0.1 per step the ball stays up and -1 when it falls.
    assert all(-1.0 <= value < 100.0 for value in first.returns)
    assert first.returns == again.returns
    assert "3 episodes in" in first.summary() and "mean return" in first.summary()


def test_an_unsquashed_deterministic_output_is_warned_about(tmp_path: Path) -> None:
    # As ML-Agents 1.1.0 exports SAC: the deterministic action is the mean before tanh.
    from mlagents.trainers.torch_entities.distributions import GaussianDistribution

    policy = make_policy(behavior_spec((8,), 2), trainer_settings())
    distribution = policy.actor.action_model._continuous_distribution
    distribution.__class__ = GaussianDistribution
    with torch.no_grad():
        distribution.mu.bias.fill_(2.0)
    LegacyOnnxSerializer(policy).export_policy_model(str(tmp_path / "3DBall"))
    result = evaluate(tmp_path / "3DBall.onnx", ENV_DIR / "3DBall", episodes=1)
    assert result.largest_action is not None and result.largest_action > 1.5
    assert "warning: continuous actions up to" in result.summary()
    assert "(one episode: no interval)" in result.summary()
    stochastic = evaluate(tmp_path / "3DBall.onnx", ENV_DIR / "3DBall", deterministic=False)
    assert "warning" not in stochastic.summary()  # samples are squashed: nothing to say


def test_a_policy_for_other_observations_is_refused_before_any_episode(
    policy_file: Path,
) -> None:
    with pytest.raises(EvaluateError, match=r"expected observations of shapes \[\(8,\)\]"):
        evaluate(policy_file, ENV_DIR / "3DBallHard", episodes=1)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda folder: folder / "missing.onnx", "expected an .onnx file, got none"),
        (lambda folder: _write(folder / "bad.onnx", b"not onnx"), "expected an ONNX policy"),
    ],
)
def test_bad_files_are_refused_with_their_name(tmp_path: Path, make, message: str) -> None:
    path = make(tmp_path)
    with pytest.raises(EvaluateError, match=message) as error:
        evaluate(path, ENV_DIR / "3DBall", episodes=1)
    assert str(path) in str(error.value)


def _write(path: Path, content: bytes) -> Path:
    path.write_bytes(content)
    return path


def test_the_command_prints_the_returns_and_refuses_bad_input(
    policy_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["evaluate", str(policy_file), "--env", str(ENV_DIR / "3DBall"), "--episodes", "2"]
    assert cli.main(args) == 0
    assert "2 episodes in" in capsys.readouterr().out
    assert cli.main([*args[:3], str(tmp_path / "nothing"), "--episodes", "2"]) == 1
    assert "expected a launcher or build, got none" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main([*args[:-1], "0"])
    assert "expected a positive integer, got '0'" in capsys.readouterr().err

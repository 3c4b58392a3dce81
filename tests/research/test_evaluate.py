"""`mlagents-modelreg evaluate`: test episodes of an exported policy in a launcher."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest
from trainer_helpers import (
    behavior_spec,
    dqn_settings,
    make_dqn_optimizer,
    make_policy,
    trainer_settings,
)

from mlagents_modelreg import cli
from mlagents_modelreg.paths import ENV_DIR
from mlagents_modelreg.research.evaluate import (
    EvaluateError,
    Evaluation,
    best_evaluation,
    episode_returns,
    evaluate,
    ranking,
)
from mlagents_modelreg.trainers.export import LegacyOnnxSerializer


@pytest.fixture(scope="module")
def policy_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An untrained 3DBall policy (8 observations, 2 continuous actions), as a run exports it."""
    folder = tmp_path_factory.mktemp("policy")
    policy = make_policy(behavior_spec((8,), 2), trainer_settings())
    LegacyOnnxSerializer(policy).export_policy_model(str(folder / "3DBall"))
    return folder / "3DBall.onnx"


def _steps(*rows: tuple[dict[int, float], dict[int, float]]) -> list:
    """(decision steps, terminal steps) with the agent ids and rewards given."""

    def batch(rewards: dict[int, float]) -> SimpleNamespace:
        return SimpleNamespace(agent_id=list(rewards), reward=list(rewards.values()))

    return [(batch(decided), batch(ended)) for decided, ended in rows]


def test_the_first_episodes_to_start_are_taken_whole() -> None:
    # Agents 1 and 2 start together; 2 ends first, then starts again (not counted: two
    # episodes asked); 1 ends last. The first decision's reward is not the episode's.
    steps = _steps(
        ({1: 5.0, 2: 5.0}, {}),
        ({1: 1.0}, {2: -1.0}),
        ({1: 1.0, 2: 0.0}, {}),
        ({2: 3.0}, {1: 2.0}),
        ({1: 9.0, 2: 9.0}, {}),
    )
    returns, lengths = episode_returns(steps, episodes=2)
    assert (returns, lengths) == ([4.0, -1.0], [3, 1])
    assert episode_returns(steps[:2], episodes=2) == ([-1.0], [1])  # agent 1 never ended


def test_the_episodes_are_counted_and_deterministic_actions_repeat(policy_file: Path) -> None:
    first = evaluate(policy_file, ENV_DIR / "3DBall", episodes=3, seed=1)
    again = evaluate(policy_file, ENV_DIR / "3DBall", episodes=3, seed=1)
    assert first.behavior == "3DBall" and first.deterministic and not first.unsquashed
    assert len(first.returns) == len(first.lengths) == 3 and min(first.lengths) > 0
    # 3DBall pays 0.1 per decision while the ball stays up and -1 when it falls.
    for value, length in zip(first.returns, first.lengths, strict=True):
        assert value == pytest.approx(0.1 * (length - 1) - 1, abs=1e-4) or value == pytest.approx(
            0.1 * length, abs=1e-4
        )
    assert first.returns == again.returns
    assert "3 episodes of" in first.summary() and "warning" not in first.summary()


def test_an_unsquashed_deterministic_output_is_warned_about(tmp_path: Path) -> None:
    # As ML-Agents 1.1.0 exports SAC: the deterministic action is the mean before tanh.
    from mlagents.trainers.torch_entities.distributions import GaussianDistribution

    policy = make_policy(behavior_spec((8,), 2), trainer_settings())
    policy.actor.action_model._continuous_distribution.__class__ = GaussianDistribution
    LegacyOnnxSerializer(policy).export_policy_model(str(tmp_path / "3DBall-5000"))
    result = evaluate(tmp_path / "3DBall-5000.onnx", ENV_DIR / "3DBall", episodes=1)
    assert result.unsquashed and result.behavior == "3DBall"
    assert "warning: this file's deterministic action is the mean before" in result.summary()
    assert "(one episode: no interval)" in result.summary()
    stochastic = evaluate(tmp_path / "3DBall-5000.onnx", ENV_DIR / "3DBall", deterministic=False)
    assert "warning" not in stochastic.summary()  # samples are squashed: nothing to say


def test_a_discrete_policy_acts_with_its_masks(tmp_path: Path) -> None:
    spec = behavior_spec((4,), discrete_branches=(2,))
    policy = make_dqn_optimizer(spec, dqn_settings()).policy
    LegacyOnnxSerializer(policy).export_policy_model(str(tmp_path / "CartPole"))
    result = evaluate(tmp_path / "CartPole.onnx", ENV_DIR / "CartPole", episodes=2)
    # CartPole pays 1 per step: a return is its episode's length.
    assert result.returns == tuple(float(n) for n in result.lengths)


@pytest.mark.parametrize(
    ("env", "message"),
    [
        ("3DBallHard", r"expected observations of shapes \[\(8,\)\]"),
        ("HalfCheetah", None),
    ],
)
def test_a_policy_for_other_observations_or_actions_is_refused_before_any_episode(
    tmp_path: Path, policy_file: Path, env: str, message: str | None
) -> None:
    if message is None:  # 17 observations and 6 actions: a policy of 17 and 2 is refused
        policy = make_policy(behavior_spec((17,), 2), trainer_settings())
        LegacyOnnxSerializer(policy).export_policy_model(str(tmp_path / "HalfCheetah"))
        policy_file, message = (
            tmp_path / "HalfCheetah.onnx",
            r"expected actions \{'continuous': 2\}",
        )
    with pytest.raises(EvaluateError, match=message):
        evaluate(policy_file, ENV_DIR / env, episodes=1)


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
    assert "2 episodes of" in capsys.readouterr().out
    assert cli.main([*args[:3], str(tmp_path / "nothing"), "--episodes", "2"]) == 1
    assert "expected a launcher or build, got none" in capsys.readouterr().err
    not_executable = _write(tmp_path / "build", b"")
    assert cli.main([*args[:3], str(not_executable)]) == 1
    assert "expected an executable launcher or build" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main([*args[:-1], "0"])
    assert "expected a positive integer, got '0'" in capsys.readouterr().err


def _evaluation(name: str, *returns: float) -> Evaluation:
    return Evaluation(Path(name), ENV_DIR / "3DBall", "3DBall", True, returns, (1,) * len(returns))


def test_the_best_is_the_highest_mean_and_the_first_of_equals() -> None:
    low, high, equal = _evaluation("a", 1, 3), _evaluation("b", 5, 1), _evaluation("c", 3, 3)
    assert best_evaluation([low, high, equal]) is high
    assert best_evaluation([equal, high]) is equal
    with pytest.raises(ValueError, match="expected at least one"):
        best_evaluation([])


def test_the_ranking_puts_the_best_first_and_says_its_figure_is_flattered() -> None:
    lines = ranking([_evaluation("a", 1, 3), _evaluation("b", 5, 7)]).splitlines()
    assert lines[0].startswith("2 policies, best first")
    assert lines[1].split()[0] == "b" and lines[2].split()[0] == "a"
    assert lines[1].split()[-1] == "5.0"  # the lowest episode
    assert lines[-1].startswith("best: b;") and "another --seed" in lines[-1]


def test_the_command_ranks_several_policies_and_copies_the_best(
    policy_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = tmp_path / "3DBall-2000.onnx"
    policy = make_policy(behavior_spec((8,), 2), trainer_settings(), seed=7)
    LegacyOnnxSerializer(policy).export_policy_model(str(other.with_suffix("")))
    best = tmp_path / "shipped" / "3DBall.onnx"
    args = ["evaluate", str(policy_file), str(other), "--env", str(ENV_DIR / "3DBall")]
    assert cli.main([*args, "--episodes", "2", "--copy-best", str(best)]) == 0
    out = capsys.readouterr().out
    assert out.count("2 episodes of") == 2 and "2 policies, best first" in out
    chosen = Path(out.split("best: ")[1].split(";")[0])
    assert chosen in (policy_file, other) and best.read_bytes() == chosen.read_bytes()
    assert f"copied {chosen} to {best}" in out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--copy-best", "best.txt"],
            "--copy-best: expected a path ending in .onnx, got 'best.txt'",
        ),
        (["missing.onnx"], "missing.onnx: expected an .onnx file, got none"),
    ],
)
def test_several_policies_are_checked_before_any_episode(
    policy_file: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    args = ["evaluate", str(policy_file), "--env", str(ENV_DIR / "3DBall"), "--episodes", "2"]
    if extra[0].endswith(".onnx"):
        args.insert(2, extra[0])
    else:
        args += extra
    assert cli.main(args) == 1
    captured = capsys.readouterr()
    assert message in captured.err and "episodes of" not in captured.out

"""`mlagents-modelreg inspect`: what a source is, its model's held-out errors, the verdict."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
import yaml
from mlagents_learn_helpers import REPO, mlagents_learn, tiny_config

from mlagents_modelreg import cli
from mlagents_modelreg.method.regularizer import LatentDynamicsModel, normalize_latent
from mlagents_modelreg.research.inspect_source import (
    InspectError,
    ModelErrors,
    checked_launcher,
    inspect,
    is_target,
    load_source_run,
    model_errors,
    paired_verdict,
    target_verdict,
    verdict,
)
from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE

DQN_SOURCE = Path(__file__).resolve().parents[1] / "data" / "dqn_source_5641084" / "checkpoint.pt"


def test_a_file_that_is_not_a_checkpoint_is_named_as_such(tmp_path: Path) -> None:
    path = tmp_path / "checkpoint.pt"
    path.write_text("not a checkpoint")
    with pytest.raises(InspectError, match="not a torch checkpoint"):
        load_source_run(str(path))


def test_a_stock_ml_agents_checkpoint_is_told_what_it_lacks(tmp_path: Path) -> None:
    path = tmp_path / "checkpoint.pt"
    torch.save({"Policy": {}, "Optimizer:value_optimizer": {}, "global_step": {}}, path)
    with pytest.raises(InspectError) as error:
        load_source_run(str(path))
    message = str(error.value)
    assert "stock trainer" in message and "no latent dynamics model" in message
    assert "Optimizer:value_optimizer" in message and "sac_modelreg or dqn_modelreg" in message


def test_a_missing_source_says_where_it_looked(tmp_path: Path) -> None:
    with pytest.raises(InspectError, match=r"no checkpoint\.pt found"):
        load_source_run("no-such-run", str(tmp_path))


def test_without_an_env_it_describes_the_checkpoint() -> None:
    report = inspect(str(DQN_SOURCE), env=None, steps=10, results_dir="results")
    assert "latent size: 8; actions: 2 discrete actions" in report
    assert "steps trained:" in report and "--env" in report


def test_model_errors_are_zero_for_a_perfect_model_and_skip_terminal_rows() -> None:
    torch.manual_seed(0)
    model = LatentDynamicsModel(4, continuous_action_size=2)
    latent = normalize_latent(torch.randn(32, 4))
    action = torch.randn(32, 2)
    with torch.no_grad():
        next_latent, reward = model(latent, action)
    done = torch.zeros(32)
    assert model_errors(model, latent, action, next_latent, reward, done).transition == 0.0
    wrong = next_latent.clone()
    wrong[:5] += 1.0  # transitions into terminal states: their o' is not the model's business
    done[:5] = 1.0
    errors = model_errors(model, latent, action, wrong, reward, done)
    assert errors.transition == 0.0 and errors.reward == 0.0 and errors.transitions == 32
    assert errors.mean_reward == pytest.approx(float(reward.var(unbiased=False)))


@pytest.mark.parametrize(
    ("trained", "word"),
    [
        (ModelErrors(0.001, 0.0, 100, 0.02), "good source"),
        (ModelErrors(0.015, 0.0, 100, 0.02), "weak source"),
        (ModelErrors(0.03, 0.0, 100, 0.02), "poor source"),
    ],
)
def test_the_verdict_weighs_both_references(trained: ModelErrors, word: str) -> None:
    random = ModelErrors(0.13, 0.2, 100, 0.02)
    assert verdict(trained, random).startswith(word)


def test_targets_are_told_from_sources_by_their_mode() -> None:
    targets = ("transfer", "transfer_transition", "transfer_reward", "random")
    assert all(is_target(mode) for mode in targets)
    others = ("learn", "single", "finetune", "time_aligned", "unknown")
    assert not any(is_target(mode) for mode in others)


def test_a_target_is_told_how_much_of_its_change_the_frozen_model_explains() -> None:
    # HalfCheetahMoreSensor transfer-s1 at 200k: transition 0.00316 against no change 0.00354.
    said = target_verdict(ModelErrors(0.00316, 0.0159, 1998, 0.00354, 4.074), "transfer")
    assert said.startswith("target run (mode transfer): the frozen source P explains 11% of")
    assert "the frozen source R explains 99.6% of the reward's variance" in said
    assert "compare with `inspect` on the source" in said


def test_a_part_learned_in_the_target_is_said_to_be_learned() -> None:
    errors = ModelErrors(0.001, 0.5, 100, 0.01, 1.0)
    said = target_verdict(errors, "transfer_reward")
    assert "P (learned here) explains 90%" in said and "the frozen source R explains 50.0%" in said
    said = target_verdict(errors, "transfer_transition")
    assert "the frozen source P explains 90%" in said and "R (learned here) explains" in said
    said = target_verdict(errors, "random")
    assert "the frozen random P" in said and "no source to compare with" in said


def test_another_runs_model_is_named_and_read_as_a_control() -> None:
    # HalfCheetahMoreSensor single-s0 with source s0's model (2026-12-18).
    said = paired_verdict(ModelErrors(0.00976, 28.1, 1998, 0.00661, 2.95), "single", "src")
    assert said.startswith("run (mode single) measured with the model of src: its P predicts")
    assert "no better than assuming nothing changes" in said
    assert "its R predicts the reward no better than its mean (28.10000 vs 2.95000)" in said


@pytest.mark.parametrize(
    ("errors", "expected"),
    [
        (ModelErrors(0.03, 0.1, 100, 0.02, 1.0), "no better than assuming nothing changes"),
        (ModelErrors(0.01, 0.0, 100, 0.02, 0.0), "the reward is constant in these rollouts"),
        (ModelErrors(0.01, 0.1, 100, 0.02), "the reward's variance was not measured"),
    ],
)
def test_a_target_verdict_never_prints_a_meaningless_share(
    errors: ModelErrors, expected: str
) -> None:
    said = target_verdict(errors, "transfer")
    assert expected in said and "nan" not in said and "-" not in said.split(":", 1)[1]


def test_the_command_reports_bad_input_without_a_traceback(tmp_path: Path, capsys) -> None:
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"\x00\x01")
    assert cli.main(["inspect", str(path)]) == 1
    error = capsys.readouterr().err
    assert error.startswith("mlagents-modelreg inspect: ") and "Traceback" not in error
    assert cli.main(["inspect", str(DQN_SOURCE), "--steps", "0"]) == 1


def test_a_launcher_that_cannot_start_is_named_with_its_option(tmp_path: Path) -> None:
    with pytest.raises(
        InspectError, match=r"^--env .*nothing: expected a launcher or build, got none"
    ):
        checked_launcher("--env", str(tmp_path / "nothing"))
    build = tmp_path / "build"
    build.write_bytes(b"")
    with pytest.raises(InspectError, match=r"^--source-env .*got a file it cannot run"):
        checked_launcher("--source-env", str(build))
    build.chmod(0o755)
    assert checked_launcher("--env", str(build)) == build
    assert checked_launcher("--env", str(REPO / "envs" / "3DBall")) == REPO / "envs" / "3DBall"


@pytest.mark.e2e
def test_a_trained_source_is_measured_on_fresh_rollouts(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "source.yaml", max_steps=1200)
    run = mlagents_learn(config, REPO / "envs" / "3DBall", "src", tmp_path)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    report = inspect("src", env=str(REPO / "envs" / "3DBall"), steps=30, results_dir=str(tmp_path))
    lines = dict(line.split(": ", 1) for line in report.splitlines())
    assert lines["behaviour"] == "3DBall (trainer sac_modelreg, mode learn)"
    assert int(lines["held-out transitions"].split()[0]) > 12 * 20
    trained = float(lines["transition error"].split()[0])
    random = float(lines["transition error"].rsplit(" ", 1)[1].rstrip(")"))
    assert trained > 0 and random > 0
    assert lines["verdict"].split()[0] in ("good", "weak", "poor")
    assert lines["cost"].endswith("), trainer and environment processes")
    assert float(lines["cost"].split()[0]) > 0
    # The policy samples its actions from a seeded generator: the same figures again.
    assert inspect(
        "src", env=str(REPO / "envs" / "3DBall"), steps=30, results_dir=str(tmp_path)
    ) == (report)
    # A target trained from it: the frozen model measured on the target's own encoder.
    config = tiny_config(
        "3DBallHard_transfer.yaml", tmp_path / "target.yaml", max_steps=600, transfer_from="src"
    )
    run = mlagents_learn(config, REPO / "envs" / "3DBallHard", "tgt", tmp_path)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    report = inspect(
        "tgt", env=str(REPO / "envs" / "3DBallHard"), steps=30, results_dir=str(tmp_path)
    )
    lines = dict(line.split(": ", 1) for line in report.splitlines())
    assert lines["behaviour"] == "3DBallHard (trainer sac_modelreg, mode transfer)"
    assert "target" in lines and "source" not in lines
    assert lines["verdict"].startswith("target run (mode transfer): the frozen source P ")
    # A run without a model of its own (single), measured with the source's: the control.
    single = tmp_path / "single"
    (single / "3DBallHard").mkdir(parents=True)
    saved = torch.load(tmp_path / "tgt" / "3DBallHard" / "checkpoint.pt", weights_only=True)
    del saved[DYNAMICS_MODULE]
    torch.save(saved, single / "3DBallHard" / "checkpoint.pt")
    config = yaml.safe_load((tmp_path / "tgt" / "configuration.yaml").read_text())
    hyperparameters = config["behaviors"]["3DBallHard"]["hyperparameters"]
    hyperparameters.update(mode="single", transfer_from=None)
    (single / "configuration.yaml").write_text(yaml.safe_dump(config))
    with pytest.raises(InspectError, match="no latent dynamics model"):
        inspect(str(single), env=None, steps=30, results_dir=str(tmp_path))
    report = inspect(
        str(single),
        env=str(REPO / "envs" / "3DBallHard"),
        steps=30,
        results_dir=str(tmp_path),
        model="src",
    )
    lines = dict(line.split(": ", 1) for line in report.splitlines())
    assert lines["model measured"].endswith("src/3DBall/checkpoint.pt")
    assert lines["verdict"].startswith("run (mode single) measured with the model of src: its P")
    config["behaviors"]["3DBallHard"]["trainer_type"] = "sac"
    (single / "configuration.yaml").write_text(yaml.safe_dump(config))
    with pytest.raises(InspectError, match=r"sac_modelreg or dqn_modelreg .*got trainer sac$"):
        inspect(str(single), env=None, steps=30, results_dir=str(tmp_path), model="src")
    config["behaviors"]["3DBallHard"]["trainer_type"] = "sac_modelreg"
    hyperparameters["latent_size"] = 16
    (single / "configuration.yaml").write_text(yaml.safe_dump(config))
    with pytest.raises(InspectError, match="expected a model of this run's latent_size 16, got 8"):
        inspect(str(single), env=None, steps=30, results_dir=str(tmp_path), model="src")


def test_a_target_whose_lambda_is_zero_is_not_told_about_a_weak_binding() -> None:
    trained = ModelErrors(
        transition=0.001, reward=0.01, transitions=100, no_change=0.002, mean_reward=0.02
    )
    said = target_verdict(trained, "time_aligned_reuse", 0.0)
    assert "regularizer_weight is 0" in said and "bound the new encoder weakly" not in said
    assert "bound the new encoder weakly" in target_verdict(trained, "time_aligned_reuse", 10.0)

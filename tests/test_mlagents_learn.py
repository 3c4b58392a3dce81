"""sac_modelreg through mlagents-learn on the 3DBall stand-ins, end to end (tiny budgets)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import onnxruntime
import pytest
import torch
from mlagents_learn_helpers import (
    REPO,
    launcher,
    mlagents_learn,
    mlagents_learn_args,
    start_mlagents_learn,
    tiny_config,
    wait_for,
)

from mlagents_modelreg.research.run_resources import read_run_resources
from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
pytestmark = pytest.mark.e2e

BALL = REPO / "envs" / "3DBall"
BALL_HARD = REPO / "envs" / "3DBallHard"


def _output(completed: subprocess.CompletedProcess) -> str:
    return completed.stdout + completed.stderr


@pytest.fixture(scope="module")
def source_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short 3DBall source run; returns its results folder."""
    results = tmp_path_factory.mktemp("results")
    config = tiny_config("3DBall.yaml", results / "source.yaml")
    completed = mlagents_learn(config, BALL, "source", results)
    assert completed.returncode == 0, _output(completed)[-3000:]
    return results


def test_source_run_writes_mlagents_layout(source_run: Path) -> None:
    run = source_run / "source"
    assert (run / "3DBall" / "checkpoint.pt").is_file()
    assert (run / "3DBall.onnx").is_file()
    assert (run / "run_logs" / "timers.json").is_file()
    assert list((run / "3DBall").glob("events.out.tfevents.*"))
    resources = read_run_resources(str(run / "3DBall"))
    assert resources is not None, "the trainer recorded no Resources/ scalars"
    assert resources.steps_per_second > 0
    assert resources.peak_memory_mib > 100  # torch alone takes more
    saved = torch.load(run / "3DBall" / "checkpoint.pt", weights_only=True)
    assert DYNAMICS_MODULE in saved
    session = onnxruntime.InferenceSession(str(run / "3DBall.onnx"))
    (actions,) = session.run(
        ["deterministic_continuous_actions"], {"obs_0": np.zeros((3, 8), dtype=np.float32)}
    )
    assert actions.shape == (3, 2)


def test_transfer_run_keeps_the_source_model_frozen_through_resume(source_run: Path) -> None:
    config = tiny_config(
        "3DBallHard_transfer.yaml", source_run / "transfer.yaml", transfer_from="source"
    )
    completed = mlagents_learn(config, BALL_HARD, "transfer", source_run)
    assert completed.returncode == 0, _output(completed)[-3000:]
    source = torch.load(source_run / "source" / "3DBall" / "checkpoint.pt", weights_only=True)
    target_path = source_run / "transfer" / "3DBallHard" / "checkpoint.pt"

    def assert_same_model() -> None:
        target = torch.load(target_path, weights_only=True)
        for key, value in source[DYNAMICS_MODULE].items():
            assert torch.equal(target[DYNAMICS_MODULE][key], value), key

    assert_same_model()
    longer = tiny_config(
        "3DBallHard_transfer.yaml",
        source_run / "transfer_longer.yaml",
        max_steps=2500,
        transfer_from="source",
    )
    completed = mlagents_learn(longer, BALL_HARD, "transfer", source_run, "--resume")
    assert completed.returncode == 0, _output(completed)[-3000:]
    assert "Resuming training from step" in _output(completed)
    assert_same_model()
    session = onnxruntime.InferenceSession(str(source_run / "transfer" / "3DBallHard.onnx"))
    assert [i.name for i in session.get_inputs()] == ["obs_0", "obs_1"]


def test_transfer_with_other_latent_size_stops_before_training(source_run: Path) -> None:
    config = tiny_config(
        "3DBallHard_transfer.yaml",
        source_run / "bad_latent.yaml",
        transfer_from="source",
        latent_size=16,
    )
    completed = mlagents_learn(config, BALL_HARD, "bad-latent", source_run)
    assert completed.returncode != 0
    assert "latent_size 8" in _output(completed) and "latent_size 16" in _output(completed)
    assert "Step:" not in _output(completed)


def test_two_environments_and_environment_parameters(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "params.yaml", max_steps=1000)
    with open(config, "a") as file:
        file.write("environment_parameters:\n  mass: 2.0\n  scale: 1.5\n")
    completed = mlagents_learn(config, BALL, "two", tmp_path, "--num-envs=2", "--seed=7")
    assert completed.returncode == 0, _output(completed)[-3000:]
    for worker in (0, 1):
        log = (tmp_path / "two" / "run_logs" / f"Player-{worker}.log").read_text()
        assert "'mass': 2.0" in log and "'scale': 1.5" in log


def test_bad_hyperparameter_stops_before_the_environment_starts(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "bad.yaml", regularizer_weight=-1.0)
    completed = mlagents_learn(config, BALL, "bad", tmp_path)
    assert completed.returncode != 0
    assert "regularizer_weight: expected a finite number >= 0, got -1.0" in _output(completed)
    assert "Connected to Unity environment" not in _output(completed)


def test_non_finite_observations_stop_with_the_behaviour_named(tmp_path: Path) -> None:
    env = launcher(tmp_path / "NanBall", "NanBall", "fixtures.faulty_envs:nan_ball")
    config_text = tiny_config("3DBall.yaml", tmp_path / "nan.yaml").read_text()
    (tmp_path / "nan.yaml").write_text(config_text.replace("3DBall:", "NanBall:"))
    completed = mlagents_learn(tmp_path / "nan.yaml", env, "nan", tmp_path)
    assert completed.returncode != 0
    assert "behaviour 'NanBall': expected finite observations" in _output(completed)


def test_ctrl_c_writes_checkpoint_and_onnx(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "long.yaml", max_steps=10**7)
    log = tmp_path / "learn.log"
    process = start_mlagents_learn(mlagents_learn_args(config, BALL, "interrupted", tmp_path), log)
    try:
        assert wait_for(lambda: "Step: 500." in log.read_text(), 120), log.read_text()[-2000:]
        process.send_signal(signal.SIGINT)
        process.wait(timeout=120)
    finally:
        process.kill()
    assert process.returncode == 0, log.read_text()[-2000:]
    checkpoint = tmp_path / "interrupted" / "3DBall" / "checkpoint.pt"
    assert checkpoint.is_file(), log.read_text()[-2000:]
    assert DYNAMICS_MODULE in torch.load(checkpoint, weights_only=True)
    assert (tmp_path / "interrupted" / "3DBall.onnx").is_file()


def _kill_host(pattern: str) -> None:
    pids = subprocess.run(
        ["pgrep", "-f", pattern], capture_output=True, text=True, check=False
    ).stdout.split()
    assert pids, f"no host process matches {pattern!r}"
    for pid in pids:
        os.kill(int(pid), signal.SIGKILL)


def test_dead_environment_is_restarted_like_a_unity_build(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "long.yaml", max_steps=4000)
    log = tmp_path / "learn.log"
    process = start_mlagents_learn(mlagents_learn_args(config, BALL, "restarted", tmp_path), log)
    try:
        assert wait_for(lambda: "Step: 500." in log.read_text(), 120), log.read_text()[-2000:]
        _kill_host(f"mlagents_modelreg.host.* 3DBall --factory .*{tmp_path}")
        process.wait(timeout=240)
    finally:
        process.kill()
    assert "Restarting worker[0]" in log.read_text()
    assert process.returncode == 0, log.read_text()[-2000:]
    assert (tmp_path / "restarted" / "3DBall.onnx").is_file()


def test_environment_death_stops_training_in_bounded_time(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "long.yaml", max_steps=10**7)
    log = tmp_path / "learn.log"
    args = mlagents_learn_args(config, BALL, "env-dies", tmp_path, "--max-lifetime-restarts=0")
    process = start_mlagents_learn(args, log)
    try:
        assert wait_for(lambda: "Step: 500." in log.read_text(), 120), log.read_text()[-2000:]
        _kill_host(f"mlagents_modelreg.host.* 3DBall --factory .*{tmp_path}")
        killed_at = time.monotonic()
        process.wait(timeout=90)
        assert time.monotonic() - killed_at < 90
    finally:
        process.kill()
    assert process.returncode != 0
    assert "Environment shut down with return code -9" in log.read_text()
    checkpoint = tmp_path / "env-dies" / "3DBall" / "checkpoint.pt"
    assert DYNAMICS_MODULE in torch.load(checkpoint, weights_only=True)


def test_hanging_environment_stops_training_in_bounded_time(tmp_path: Path) -> None:
    env = launcher(tmp_path / "HangBall", "HangBall", "fixtures.faulty_envs:hanging_ball")
    config_text = tiny_config("3DBall.yaml", tmp_path / "c.yaml", max_steps=10**7).read_text()
    (tmp_path / "hang.yaml").write_text(config_text.replace("3DBall:", "HangBall:"))
    args = mlagents_learn_args(
        tmp_path / "hang.yaml", env, "hang", tmp_path, "--max-lifetime-restarts=0"
    )
    args = [a if not a.startswith("--timeout-wait") else "--timeout-wait=10" for a in args]
    start = time.monotonic()
    completed = subprocess.run(args, capture_output=True, text=True, timeout=180, check=False)
    assert time.monotonic() - start < 180
    assert completed.returncode != 0
    assert "took too long to respond" in _output(completed)
    checkpoint = tmp_path / "hang" / "HangBall" / "checkpoint.pt"
    assert DYNAMICS_MODULE in torch.load(checkpoint, weights_only=True)

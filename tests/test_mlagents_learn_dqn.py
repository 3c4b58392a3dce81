"""dqn_modelreg through mlagents-learn, end to end on CartPole (tiny budgets)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnxruntime
import pytest
import torch
import yaml
from mlagents_learn_helpers import REPO, launcher, mlagents_learn

from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE
from mlagents_modelreg.trainers.episode_log import read_episode_returns

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
pytestmark = pytest.mark.e2e


def _config(path: Path, behavior: str, **hyperparameters) -> Path:
    base = {
        "trainer_type": "dqn_modelreg",
        "hyperparameters": {
            "batch_size": 32,
            "buffer_size": 2000,
            "buffer_init_steps": 100,
            "latent_size": 16,
            "regularizer_weight": 18.0,
            "exploration_steps": 500,
            **hyperparameters,
        },
        "network_settings": {"hidden_units": 32, "num_layers": 2},
        "max_steps": 1200,
        "summary_freq": 400,
        "time_horizon": 32,
    }
    path.write_text(yaml.safe_dump({"behaviors": {behavior: base}}))
    return path


def _output(completed) -> str:
    return completed.stdout + completed.stderr


def test_cartpole_source_then_transfer_to_other_observations(tmp_path: Path) -> None:
    source_env = launcher(tmp_path / "CartPole", "CartPole", "fixtures.gym_envs:cartpole", areas=4)
    completed = mlagents_learn(
        _config(tmp_path / "s.yaml", "CartPole"), source_env, "src", tmp_path
    )
    assert completed.returncode == 0, _output(completed)[-3000:]
    returns = read_episode_returns(str(tmp_path / "src" / "CartPole"))
    assert len(returns) > 10 and all(r >= 1 for r in returns)
    source = torch.load(tmp_path / "src" / "CartPole" / "checkpoint.pt", weights_only=True)
    assert source[DYNAMICS_MODULE]["transition.weight"].shape == (2, 16, 16)
    session = onnxruntime.InferenceSession(str(tmp_path / "src" / "CartPole.onnx"))
    (greedy,) = session.run(
        ["deterministic_discrete_actions"],
        {"obs_0": np.zeros((5, 4), np.float32), "action_masks": np.ones((5, 2), np.float32)},
    )
    assert greedy.shape == (5, 1) and set(greedy[:, 0]) <= {0, 1}

    target_env = launcher(
        tmp_path / "CartPoleMore",
        "CartPoleMore",
        "fixtures.gym_envs:cartpole_extra_sensors",
        areas=4,
    )
    config = _config(tmp_path / "t.yaml", "CartPoleMore", mode="transfer", transfer_from="src")
    completed = mlagents_learn(config, target_env, "tgt", tmp_path)
    assert completed.returncode == 0, _output(completed)[-3000:]
    target = torch.load(tmp_path / "tgt" / "CartPoleMore" / "checkpoint.pt", weights_only=True)
    for key, value in source[DYNAMICS_MODULE].items():
        assert torch.equal(target[DYNAMICS_MODULE][key], value), key


def test_continuous_behaviour_is_refused_before_training(tmp_path: Path) -> None:
    config = _config(tmp_path / "c.yaml", "3DBall")
    completed = mlagents_learn(config, REPO / "envs" / "3DBall", "cont", tmp_path)
    assert completed.returncode != 0
    assert "2 continuous actions; expected discrete actions only" in _output(completed)


def test_prioritized_replay_and_n_step_run_completes(tmp_path: Path) -> None:
    env = launcher(tmp_path / "CartPole", "CartPole", "fixtures.gym_envs:cartpole", areas=4)
    config = _config(tmp_path / "p.yaml", "CartPole", prioritized_replay=True, n_step=3)
    completed = mlagents_learn(config, env, "per", tmp_path)
    assert completed.returncode == 0, _output(completed)[-3000:]
    assert len(read_episode_returns(str(tmp_path / "per" / "CartPole"))) > 10
    assert (tmp_path / "per" / "CartPole.onnx").is_file()

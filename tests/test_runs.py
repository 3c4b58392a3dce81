"""runs.run: the experiment launcher's early stop after N episodes."""

from __future__ import annotations

from pathlib import Path

import torch
from mlagents_learn_helpers import free_port

from mlagents_modelreg.runs import RunSpec, run
from mlagents_modelreg.trainer_support import read_episode_returns


def test_run_is_interrupted_after_the_requested_episodes(tmp_path: Path) -> None:
    spec = RunSpec(
        "CartPole.yaml",
        "CartPole",
        "stopped",
        max_steps=50000,
        summary_freq=1000,
        stop_after_episodes=15,
    )

    result = run(spec, results_dir=tmp_path, base_port=free_port())

    assert result.returncode == 0, result.log_path.read_text()[-2000:]
    episodes = read_episode_returns(str(result.run_dir / "CartPole"))
    # A random CartPole episode lasts about 20 steps: 15 episodes end far before max_steps,
    # and the interrupt comes within a second of the 15th.
    assert 15 <= len(episodes) < 500
    checkpoint = torch.load(result.run_dir / "CartPole" / "checkpoint.pt", weights_only=True)
    assert "Policy" in checkpoint
    assert (result.run_dir / "CartPole.onnx").is_file()

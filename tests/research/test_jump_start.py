"""The jump start: the source's policy head on a run's encoder, measured in test episodes."""

from __future__ import annotations

from pathlib import Path

import pytest
from mlagents_learn_helpers import REPO, mlagents_learn, tiny_config

from mlagents_modelreg import cli
from mlagents_modelreg.research.inspect_source import InspectError, inspect
from mlagents_modelreg.research.jump_start import JumpStart


def _lines(report: str) -> dict[str, str]:
    return dict(line.split(": ", 1) for line in report.splitlines() if ": " in line)


def _mean(line: str) -> float:
    return float(line.split()[0])


def test_a_negative_episode_count_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["inspect", "src", "--jump-start", "-1"]) == 1
    assert "--jump-start: expected a number of episodes >= 0, got -1" in capsys.readouterr().err


def test_an_encoder_with_batch_norm_gets_a_note_on_its_running_statistics() -> None:
    plain = JumpStart(source_head=(10.0, 12.0), own_head=(11.0, 13.0))
    assert len(plain.lines()) == 2 and plain.lines()[0].endswith(
        "2 episodes): 11.00 [-1.71, 23.71]"
    )
    normed = JumpStart(source_head=(10.0, 12.0), own_head=(11.0, 13.0), batch_norm=True)
    assert normed.lines()[:2] == plain.lines()
    assert "act on the running statistics saved in the checkpoint" in normed.lines()[2]


@pytest.mark.e2e
def test_the_source_head_is_put_on_the_runs_encoder(tmp_path: Path) -> None:
    source = tiny_config("3DBall.yaml", tmp_path / "source.yaml", max_steps=1200)
    run = mlagents_learn(source, REPO / "envs" / "3DBall", "src", tmp_path)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    hard = str(REPO / "envs" / "3DBallHard")
    # A reuse target that never leaves its binding phase keeps the loaded head as it was:
    # the source's head on its encoder is its own head, episode for episode.
    target = tiny_config(
        "3DBallHard_transfer_reuse.yaml",
        tmp_path / "target.yaml",
        max_steps=600,
        transfer_from="src",
        binding_warmup_steps=10000,
    )
    run = mlagents_learn(target, Path(hard), "reuse", tmp_path)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    lines = _lines(
        inspect("reuse", env=hard, steps=30, results_dir=str(tmp_path), jump_start_episodes=12)
    )
    assert lines["policy head from"].endswith("src/3DBall/checkpoint.pt")
    jump = next(value for key, value in lines.items() if key.startswith("jump start"))
    assert jump == lines["this run's own head on the same episodes"]
    # A transfer target's own head was trained from scratch: the two differ.
    transfer = tiny_config(
        "3DBallHard_transfer.yaml", tmp_path / "transfer.yaml", max_steps=600, transfer_from="src"
    )
    run = mlagents_learn(transfer, Path(hard), "tgt", tmp_path)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    lines = _lines(
        inspect("tgt", env=hard, steps=30, results_dir=str(tmp_path), jump_start_episodes=12)
    )
    jump = next(value for key, value in lines.items() if key.startswith("jump start"))
    assert jump != lines["this run's own head on the same episodes"]
    assert _mean(jump) > -1.0
    with pytest.raises(InspectError, match="--jump-start: expected --model SOURCE"):
        inspect(
            "src",
            env=str(REPO / "envs" / "3DBall"),
            steps=30,
            results_dir=str(tmp_path),
            jump_start_episodes=2,
        )

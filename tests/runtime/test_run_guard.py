"""run_guard: one mlagents-learn per run folder, and run ids that stay inside --results-dir."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
from mlagents.trainers.exception import UnityTrainerException
from mlagents_learn_helpers import (
    REPO,
    mlagents_learn,
    mlagents_learn_args,
    start_mlagents_learn,
    tiny_config,
    wait_for,
)

from mlagents_modelreg.runtime.folder_lock import RUN_LOCK, read_holder
from mlagents_modelreg.runtime.run_guard import check_run_id

BALL = REPO / "envs" / "3DBall"


@pytest.mark.parametrize("run_id", ["../x", "a/../../x", "/tmp/x", "", "."])
def test_a_run_id_that_leaves_the_results_folder_is_refused(run_id: str) -> None:
    with pytest.raises(UnityTrainerException, match="expected a name inside --results-dir"):
        check_run_id(run_id)


@pytest.mark.parametrize("run_id", ["run", "grid/run-s0", "a..b"])
def test_a_run_id_inside_the_results_folder_is_accepted(run_id: str) -> None:
    check_run_id(run_id)


@pytest.mark.e2e
def test_a_second_mlagents_learn_on_a_run_is_refused_and_a_killed_ones_lock_taken_over(
    tmp_path: Path,
) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "long.yaml", max_steps=10**7)
    log = tmp_path / "first.log"
    first = start_mlagents_learn(mlagents_learn_args(config, BALL, "one", tmp_path), log)
    try:
        assert wait_for(lambda: "Step: 500." in log.read_text(), 120), log.read_text()[-2000:]
        holder = read_holder(tmp_path / "one" / RUN_LOCK)
        assert holder is not None and holder.pid == first.pid

        second = mlagents_learn(config, BALL, "one", tmp_path, "--resume")

        output = second.stdout + second.stderr
        assert second.returncode == 1, output[-2000:]
        assert f"held by pid {first.pid} on host" in output
        assert "Traceback" not in output
        assert "Connected to Unity environment" not in output  # refused before training
        assert first.poll() is None  # the first trains on
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=30)
    # Its worker saves nothing and lets go within seconds (it dies with the trainer).
    resumed = mlagents_learn(
        tiny_config("3DBall.yaml", tmp_path / "short.yaml", max_steps=1000),
        BALL,
        "one",
        tmp_path,
        "--resume",
    )
    output = resumed.stdout + resumed.stderr
    assert resumed.returncode == 0, output[-3000:]
    assert f"taking over a stale lock: pid {first.pid} on host" in output
    assert not (tmp_path / "one" / RUN_LOCK).exists()  # let go at exit


@pytest.mark.e2e
def test_a_run_id_escaping_the_results_dir_writes_nothing_outside(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "c.yaml", max_steps=100)
    results = tmp_path / "results"
    completed = mlagents_learn(config, BALL, "../escaped", results, timeout=120)
    output = completed.stdout + completed.stderr
    assert completed.returncode == 1, output[-2000:]
    assert "--run-id: expected a name inside --results-dir" in output
    assert not (tmp_path / "escaped").exists()

"""Faults on --resume through mlagents-learn: the run's files are never written over."""

from __future__ import annotations

import hashlib
import shutil
import signal
import subprocess
from pathlib import Path

import pytest
import torch
from mlagents_learn_helpers import (
    REPO,
    mlagents_learn,
    mlagents_learn_args,
    start_mlagents_learn,
    tiny_config,
    wait_for,
)

from mlagents_modelreg.research.runs import port_in_use
from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
pytestmark = pytest.mark.e2e

BALL = REPO / "envs" / "3DBall"


def _output(completed: subprocess.CompletedProcess) -> str:
    return completed.stdout + completed.stderr


def _digests(run: Path) -> dict[str, str]:
    """sha256 of every checkpoint and ONNX file of a run."""
    return {
        str(path.relative_to(run)): hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(run.rglob("*"))
        if path.suffix in (".pt", ".onnx")
    }


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short source run and a transfer run from it, in one results folder."""
    results = tmp_path_factory.mktemp("results")
    config = tiny_config("3DBall.yaml", results / "source.yaml", max_steps=1000)
    completed = mlagents_learn(config, BALL, "source", results)
    assert completed.returncode == 0, _output(completed)[-3000:]
    config = tiny_config(
        "3DBall.yaml",
        results / "transfer.yaml",
        max_steps=1000,
        mode="transfer",
        transfer_from="source",
    )
    completed = mlagents_learn(config, BALL, "transfer", results)
    assert completed.returncode == 0, _output(completed)[-3000:]
    return results


def _copy_run(results: Path, run_id: str, copy_id: str) -> Path:
    shutil.copytree(results / run_id, results / copy_id)
    return results / copy_id


def _resume(results: Path, run_id: str, **hyperparameters) -> subprocess.CompletedProcess:
    config = tiny_config(
        "3DBall.yaml", results / f"{run_id}.yaml", max_steps=2000, **hyperparameters
    )
    return mlagents_learn(config, BALL, run_id, results, "--resume")


def test_resume_with_other_latent_size_leaves_the_run_as_it_was(runs: Path) -> None:
    run = _copy_run(runs, "source", "latent")
    before = _digests(run)
    completed = _resume(runs, "latent", latent_size=16)
    assert completed.returncode != 0
    output = _output(completed)
    assert "written with latent_size 8" in output and "configured with latent_size 16" in output
    assert "Step:" not in output
    assert _digests(run) == before


def test_resume_with_truncated_checkpoint_leaves_the_run_as_it_was(runs: Path) -> None:
    run = _copy_run(runs, "source", "truncated")
    checkpoint = run / "3DBall" / "checkpoint.pt"
    checkpoint.write_bytes(checkpoint.read_bytes()[:1000])
    before = _digests(run)
    completed = _resume(runs, "truncated")
    assert completed.returncode != 0
    assert "is not a checkpoint this package can load safely" in _output(completed)
    assert _digests(run) == before


def test_resume_of_transfer_run_whose_source_moved_leaves_the_run_as_it_was(runs: Path) -> None:
    run = _copy_run(runs, "transfer", "moved")
    before = _digests(run)
    (runs / "source").rename(runs / "source-moved")
    try:
        completed = _resume(runs, "moved", mode="transfer", transfer_from="source")
    finally:
        (runs / "source-moved").rename(runs / "source")
    assert completed.returncode != 0
    assert "transfer_from" in _output(completed)
    assert "set-up did not finish; nothing saved" in _output(completed)
    assert _digests(run) == before


def _processes_of(folder: Path) -> list[str]:
    """Process ids whose command line names `folder` (worker, host)."""
    found = subprocess.run(["pgrep", "-f", str(folder)], capture_output=True, text=True)
    return found.stdout.split()


def _start_long_run(tmp_path: Path, run_id: str) -> tuple[subprocess.Popen, Path, int]:
    config = tiny_config("3DBall.yaml", tmp_path / "long.yaml", max_steps=10**7)
    log = tmp_path / "learn.log"
    args = mlagents_learn_args(config, BALL, run_id, tmp_path)
    port = int(next(a for a in args if a.startswith("--base-port=")).split("=")[1])
    process = start_mlagents_learn(args, log)
    assert wait_for(lambda: "Step: 500." in log.read_text(), 120), log.read_text()[-2000:]
    return process, log, port


def test_sigterm_saves_like_ctrl_c_and_leaves_no_process(tmp_path: Path) -> None:
    process, log, port = _start_long_run(tmp_path, "terminated")
    try:
        process.send_signal(signal.SIGTERM)
        process.wait(timeout=120)
    finally:
        process.kill()
    assert process.returncode == 0, log.read_text()[-2000:]
    checkpoint = tmp_path / "terminated" / "3DBall" / "checkpoint.pt"
    assert DYNAMICS_MODULE in torch.load(checkpoint, weights_only=True)
    assert (tmp_path / "terminated" / "3DBall.onnx").is_file()
    assert wait_for(lambda: not _processes_of(tmp_path), 10), _processes_of(tmp_path)
    assert wait_for(lambda: not port_in_use(port), 10)


def test_sigkill_of_the_trainer_leaves_no_worker_or_host(tmp_path: Path) -> None:
    process, _, port = _start_long_run(tmp_path, "killed")
    assert len(_processes_of(tmp_path)) >= 2  # ML-Agents' worker and our host
    process.kill()
    process.wait(timeout=10)
    assert wait_for(lambda: not _processes_of(tmp_path), 15), _processes_of(tmp_path)
    assert wait_for(lambda: not port_in_use(port), 10)


def test_trainer_port_listens_on_localhost_only(tmp_path: Path) -> None:
    process, _, port = _start_long_run(tmp_path, "listening")
    try:
        listening = subprocess.run(
            ["ss", "-Hltn", f"sport = :{port}"], capture_output=True, text=True, check=True
        ).stdout
    finally:
        process.kill()
        process.wait(timeout=10)
    addresses = {line.split()[3].rsplit(":", 1)[0] for line in listening.splitlines()}
    assert addresses, listening
    assert addresses <= {"127.0.0.1", "[::1]", "[::ffff:127.0.0.1]"}, listening


def _last_lines(completed: subprocess.CompletedProcess) -> list[str]:
    return [line for line in completed.stderr.splitlines() if line.strip()][-2:]


def test_config_error_ends_with_its_message_and_no_traceback(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "abc.yaml", latent_size="abc")
    completed = mlagents_learn(config, BALL, "abc", tmp_path)
    assert completed.returncode == 1
    assert "Traceback" not in _output(completed)
    assert _last_lines(completed)[-1] == (
        "TrainerConfigError: hyperparameters.latent_size: expected an integer >= 1, got 'abc'"
    )
    assert "--debug" in _last_lines(completed)[0]
    debug = mlagents_learn(config, BALL, "abc-debug", tmp_path, "--debug")
    assert debug.returncode == 1
    assert "Traceback" in debug.stderr


def test_a_bad_torch_thread_count_stops_the_run_by_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Raised when the config is parsed, before the environment starts (not at plugin load,
    where ML-Agents would drop the plugin)."""
    monkeypatch.setenv("MLAGENTS_MODELREG_TORCH_THREADS", "two")
    config = tiny_config("3DBall.yaml", tmp_path / "threads.yaml")
    completed = mlagents_learn(config, BALL, "threads", tmp_path)
    assert completed.returncode == 1
    assert "Traceback" not in _output(completed)
    assert _last_lines(completed)[-1] == (
        "TrainerConfigError: MLAGENTS_MODELREG_TORCH_THREADS: expected a positive integer "
        "(torch threads per trainer process), got 'two'"
    )
    assert "Connected to Unity environment" not in _output(completed)

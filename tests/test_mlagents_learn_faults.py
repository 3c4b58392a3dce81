"""Faults on --resume through mlagents-learn: the run's files are never written over."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
from pathlib import Path

import pytest
from mlagents_learn_helpers import REPO, mlagents_learn, tiny_config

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
    assert _digests(run) == before

"""results_writes: ML-Agents' writes into a run folder replace a planted link, never follow it."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest
from mlagents.trainers.settings import RunOptions
from mlagents_learn_helpers import REPO, mlagents_learn, tiny_config

from mlagents_modelreg.runtime import results_writes
from mlagents_modelreg.trainers.atomic_write import replaced_atomically

PRECIOUS = "someone else's file\n"


def _planted(run: Path, name: str, outside: Path) -> Path:
    """A link at `run/name` to a file outside the results folder; returns the outside file."""
    target = outside / name.replace("/", "-")
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(PRECIOUS)
    link = run / name
    link.parent.mkdir(parents=True, exist_ok=True)
    link.symlink_to(target)
    return target


def _replaced_by_a_file(link: Path, target: Path) -> None:
    assert not link.is_symlink() and link.is_file()
    assert target.read_text() == PRECIOUS


def test_the_final_onnx_copy_replaces_a_link_at_its_place(tmp_path: Path) -> None:
    run, outside = tmp_path / "run", tmp_path / "outside"
    (run / "B").mkdir(parents=True)
    (run / "B" / "B-100.onnx").write_bytes(b"onnx")
    target = _planted(run, "B.onnx", outside)
    saver = SimpleNamespace(model_path=str(run / "B"))
    results_writes.copy_final_model(saver, str(run / "B" / "B-100.pt"))  # type: ignore[arg-type]
    _replaced_by_a_file(run / "B.onnx", target)
    assert (run / "B.onnx").read_bytes() == b"onnx"


def test_timers_configuration_and_status_replace_links_at_their_places(tmp_path: Path) -> None:
    run, outside = tmp_path / "run", tmp_path / "outside"
    timers = _planted(run, "run_logs/timers.json", outside)
    configuration = _planted(run, "configuration.yaml", outside)
    status = _planted(run, "run_logs/training_status.json", outside)
    results_writes.write_timing_tree(str(run / "run_logs"))
    results_writes.write_run_options(str(run), RunOptions())
    results_writes.save_state(str(run / "run_logs" / "training_status.json"))
    _replaced_by_a_file(run / "run_logs" / "timers.json", timers)
    _replaced_by_a_file(run / "configuration.yaml", configuration)
    _replaced_by_a_file(run / "run_logs" / "training_status.json", status)
    assert "name" in json.loads((run / "run_logs" / "timers.json").read_text())
    assert "metadata" in json.loads((run / "run_logs" / "training_status.json").read_text())


def test_a_link_planted_at_the_partial_file_is_not_written_through(tmp_path: Path) -> None:
    target = tmp_path / "elsewhere"
    target.write_text(PRECIOUS)
    (tmp_path / "checkpoint.pt.partial").symlink_to(target)
    with replaced_atomically(tmp_path / "checkpoint.pt") as file:
        file.write(b"new")
    assert (tmp_path / "checkpoint.pt").read_bytes() == b"new"
    assert target.read_text() == PRECIOUS


@pytest.mark.e2e
def test_mlagents_learn_with_force_writes_no_file_through_a_planted_link(tmp_path: Path) -> None:
    results, outside = tmp_path / "results", tmp_path / "outside"
    run = results / "planted"
    targets = [
        _planted(run, name, outside)
        for name in ("3DBall.onnx", "run_logs/timers.json", "configuration.yaml")
    ]
    config = tiny_config("3DBall.yaml", tmp_path / "c.yaml", max_steps=600)
    completed = mlagents_learn(config, REPO / "envs" / "3DBall", "planted", results, "--force")
    assert completed.returncode == 0, (completed.stdout + completed.stderr)[-3000:]
    for target in targets:
        assert target.read_text() == PRECIOUS
    assert not (run / "3DBall.onnx").is_symlink() and (run / "3DBall.onnx").stat().st_size > 0
    assert not (run / "run_logs" / "timers.json").is_symlink()


def test_the_episode_log_replaces_a_link_at_its_place(tmp_path: Path) -> None:
    from mlagents_modelreg.trainers.episode_log import EpisodeLog

    target = _planted(tmp_path, "episodes.csv", tmp_path / "outside")
    log = EpisodeLog(str(tmp_path), resume=True)
    log.record(10, 1.5)
    _replaced_by_a_file(tmp_path / "episodes.csv", target)
    assert (tmp_path / "episodes.csv").read_text() == "step,return\n10,1.5\n"

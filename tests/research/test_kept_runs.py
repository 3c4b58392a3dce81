"""Kept runs: a finished run small enough to commit, restored where a grid goes on."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import pytest
import torch
import yaml
from torch.utils.tensorboard import SummaryWriter
from trainer_helpers import behavior_spec, make_optimizer, save_checkpoint, trainer_settings

from mlagents_modelreg.research.curves import read_curve
from mlagents_modelreg.research.experiment import finished
from mlagents_modelreg.research.inspect_source import load_source_run
from mlagents_modelreg.research.kept_runs import keep_run, restore_run
from mlagents_modelreg.research.runs import RunSpec
from mlagents_modelreg.trainers.checkpoint import (
    DYNAMICS_MODULE,
    ENTROPY_COEFFICIENT_MODULE,
    LATENT_STATISTICS_MODULE,
    POLICY_MODULE,
    Q_NETWORK_MODULE,
    TARGET_VALUE_NETWORK_MODULE,
    VALUE_NETWORK_MODULE,
    load_source,
)


def _write_events(path: Path, machine_path: str) -> None:
    """An events file as ML-Agents writes it: scalars and the hyperparameters as text."""
    with tempfile.TemporaryDirectory() as folder:
        writer = SummaryWriter(folder)
        writer.add_text("Hyperparameters", f"alignment_data: {machine_path}/pairs.npz", 0)
        for step in (500, 1000):
            writer.add_scalar("Environment/Cumulative Reward", step / 100, step)
        writer.close()
        (written,) = Path(folder).glob("events.out.tfevents.*")
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(written, path)


def _finished_source(results: Path, steps: int = 1000) -> Path:
    """A source run folder as mlagents-learn leaves it, with a real checkpoint."""
    run_dir = results / "HalfCheetah-source-s0"
    behavior = run_dir / "HalfCheetah"
    save_checkpoint(make_optimizer(behavior_spec((8,)), trainer_settings()), behavior, steps)
    (behavior / "episodes.csv").write_text("step,return\n1000,-3.5\n")
    _write_events(behavior / "events.out.tfevents.1.vm.1.0", str(results))
    (behavior / "last_replay_buffer.hdf5").write_bytes(b"x" * 1000)
    (run_dir / "HalfCheetah.onnx").write_bytes(b"onnx")
    final = {"steps": steps, "file_path": str(run_dir / "HalfCheetah.onnx"), "reward": 1.0}
    status = {"HalfCheetah": {"checkpoints": [final], "final_checkpoint": final}}
    status["metadata"] = {"mlagents_version": "1.1.0"}  # type: ignore[assignment]
    (run_dir / "run_logs").mkdir()
    (run_dir / "run_logs" / "training_status.json").write_text(json.dumps(status))
    options = {
        "behaviors": {"HalfCheetah": {"trainer_type": "sac_modelreg", "max_steps": steps}},
        "env_settings": {"env_path": str(results.parent / "envs" / "HalfCheetah")},
        "checkpoint_settings": {"results_dir": str(results)},
    }
    (run_dir / "configuration.yaml").write_text(yaml.safe_dump(options))
    return run_dir


def _spec(max_steps: int = 1000) -> RunSpec:
    return RunSpec("HalfCheetah.yaml", "HalfCheetah", "HalfCheetah-source-s0", max_steps)


def test_a_kept_source_holds_what_targets_load_and_nothing_of_this_machine(
    tmp_path: Path,
) -> None:
    run_dir = _finished_source(tmp_path / "results")
    kept = keep_run(run_dir, tmp_path / "kept", is_source=True)
    assert kept == tmp_path / "kept" / "HalfCheetah-source-s0"
    assert sorted(str(p.relative_to(kept)) for p in kept.rglob("*") if p.is_file()) == [
        "HalfCheetah.onnx",
        "HalfCheetah/checkpoint.pt",
        "HalfCheetah/episodes.csv",
        "HalfCheetah/events.out.tfevents.1.vm.1.0",
        "configuration.yaml",
        "run_logs/training_status.json",
    ]
    # Only the behaviour settings, which rebuild the policy; the paths are left behind.
    assert yaml.safe_load((kept / "configuration.yaml").read_text()) == {
        "behaviors": {"HalfCheetah": {"trainer_type": "sac_modelreg", "max_steps": 1000}}
    }
    described = load_source_run(str(kept))  # what `mlagents-modelreg inspect` reads
    assert (described.trainer_type, described.steps) == ("sac_modelreg", 1000)
    original = torch.load(run_dir / "HalfCheetah" / "checkpoint.pt", weights_only=True)
    slim = torch.load(kept / "HalfCheetah" / "checkpoint.pt", weights_only=True)
    # The model and policy, and what the reuse modes load (the optimizers' states stay behind).
    kept_modules = {
        DYNAMICS_MODULE,
        POLICY_MODULE,
        ENTROPY_COEFFICIENT_MODULE,
        LATENT_STATISTICS_MODULE,
        VALUE_NETWORK_MODULE,
        TARGET_VALUE_NETWORK_MODULE,
        Q_NETWORK_MODULE,
    }
    assert set(slim) == kept_modules < set(original)
    assert not any("optimizer" in key for key in slim)
    source = load_source(str(kept / "HalfCheetah" / "checkpoint.pt"))
    for key, value in original[DYNAMICS_MODULE].items():
        assert torch.equal(source.dynamics_state[key], value), key
    for path in kept.rglob("*"):
        if path.is_file() and path.suffix in {".json", ".csv", ".yaml"}:
            assert str(tmp_path) not in path.read_text(), path
    # The events keep the curve and lose the hyperparameters text, which names this machine.
    events = kept / "HalfCheetah" / "events.out.tfevents.1.vm.1.0"
    assert str(tmp_path).encode() not in events.read_bytes()
    original = run_dir / "HalfCheetah" / "events.out.tfevents.1.vm.1.0"
    assert str(tmp_path).encode() in original.read_bytes()
    curve = read_curve(str(kept / "HalfCheetah"))
    assert curve == read_curve(str(run_dir / "HalfCheetah"))
    assert curve.steps == (500, 1000)


def test_a_restored_source_counts_as_finished_and_a_run_already_there_is_left_alone(
    tmp_path: Path,
) -> None:
    keep_dir = tmp_path / "kept"
    keep_run(_finished_source(tmp_path / "first"), keep_dir, is_source=True)
    elsewhere = tmp_path / "elsewhere"
    assert not finished(elsewhere, _spec())
    assert restore_run(keep_dir, "HalfCheetah-source-s0", elsewhere)
    assert finished(elsewhere, _spec())
    assert not finished(elsewhere, _spec(max_steps=2000))  # kept at 1000 steps only

    started_here = tmp_path / "started"
    (started_here / "HalfCheetah-source-s0" / "HalfCheetah").mkdir(parents=True)
    assert not restore_run(keep_dir, "HalfCheetah-source-s0", started_here)
    assert list((started_here / "HalfCheetah-source-s0").rglob("*.pt")) == []
    assert not restore_run(keep_dir, "HalfCheetah-source-s1", elsewhere)  # none kept


def test_a_source_without_a_training_status_is_kept_and_trusted_by_its_onnx(
    tmp_path: Path,
) -> None:
    run_dir = _finished_source(tmp_path / "results")
    (run_dir / "run_logs" / "training_status.json").unlink()  # a run from elsewhere
    keep_run(run_dir, tmp_path / "kept", is_source=True)
    assert restore_run(tmp_path / "kept", run_dir.name, tmp_path / "elsewhere")
    assert finished(tmp_path / "elsewhere", _spec()) == finished(run_dir.parent, _spec())


def test_a_kept_target_holds_its_onnx_and_curve_but_no_model(tmp_path: Path) -> None:
    run_dir = _finished_source(tmp_path / "results")  # the same files a target leaves
    kept = keep_run(run_dir, tmp_path / "kept", is_source=False)
    assert sorted(str(p.relative_to(kept)) for p in kept.rglob("*") if p.is_file()) == [
        "HalfCheetah.onnx",
        "HalfCheetah/episodes.csv",
        "HalfCheetah/events.out.tfevents.1.vm.1.0",
        "run_logs/training_status.json",
    ]
    assert restore_run(tmp_path / "kept", run_dir.name, tmp_path / "elsewhere")
    assert finished(tmp_path / "elsewhere", _spec())


def test_a_run_without_its_onnx_is_refused_and_nothing_is_kept(tmp_path: Path) -> None:
    run_dir = _finished_source(tmp_path / "results")
    (run_dir / "HalfCheetah.onnx").unlink()
    with pytest.raises(ValueError, match=r"expected a finished run \(<behaviour>.onnx beside"):
        keep_run(run_dir, tmp_path / "kept", is_source=True)
    assert not (tmp_path / "kept").exists()


def test_keeping_again_replaces_the_earlier_copy_whole(tmp_path: Path) -> None:
    run_dir = _finished_source(tmp_path / "results")
    keep_run(run_dir, tmp_path / "kept", is_source=True)
    old_events = run_dir / "HalfCheetah" / "events.out.tfevents.1.vm.1.0"
    old_events.rename(run_dir / "HalfCheetah" / "events.out.tfevents.2.vm.2.0")
    kept = keep_run(run_dir, tmp_path / "kept", is_source=True)
    assert sorted(p.name for p in (kept / "HalfCheetah").glob("events.*")) == [
        "events.out.tfevents.2.vm.2.0"
    ]
    assert sorted(p.name for p in (tmp_path / "kept").iterdir()) == ["HalfCheetah-source-s0"]


def test_a_keep_that_fails_half_way_leaves_the_earlier_copy(tmp_path: Path, monkeypatch) -> None:
    run_dir = _finished_source(tmp_path / "results")
    kept = keep_run(run_dir, tmp_path / "kept", is_source=True)
    monkeypatch.setattr(torch, "save", lambda *_, **__: (_ for _ in ()).throw(OSError("full")))
    with pytest.raises(OSError, match="full"):
        keep_run(run_dir, tmp_path / "kept", is_source=True)
    assert (kept / "run_logs" / "training_status.json").is_file()
    assert restore_run(tmp_path / "kept", run_dir.name, tmp_path / "elsewhere")
    assert finished(tmp_path / "elsewhere", _spec())

"""Finished runs kept small enough to commit, so a grid can move to another machine.

A grid's runs take hours (a HalfCheetah source 4-5 on 2 cores, a target 2-3) and live in its
results folder, which a fresh machine does not have. `mlagents-modelreg experiment
--keep-runs DIR` writes each run that finishes to ``DIR/<scenario>/<run id>``: per behaviour
the final `.onnx`, the episode log and the TensorBoard events (the run's curve), and the final
step in `run_logs/training_status.json`; a source also keeps a `checkpoint.pt` with only what
targets load from it (the dynamics model, the policy, and what the reuse modes load: SAC's
tuned entropy coefficient, latent statistics, V, target V and Q networks; no optimizer states
or replay buffer) and the `behaviors` section of its
`configuration.yaml`, which rebuilds its policy (`mlagents-modelreg inspect`, the
time-aligned baseline's rollouts); the rest of that file holds this machine's paths, and so
does ML-Agents' hyperparameters text in the events (alignment_data, transfer_from), which is
left out of the kept events (their scalars and histograms are copied as they are). A grid
started where its results folder lacks a finished run takes the kept one instead of training
it again; a target's curve and report come from its kept events. A kept run cannot be
resumed (`--resume` needs what was left out); to train a run longer, keep its whole run
folder.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import torch
import yaml
from tensorboard.backend.event_processing.event_file_loader import RawEventFileLoader
from tensorboard.compat.proto import event_pb2
from tensorboard.summary.writer.record_writer import RecordWriter

from mlagents_modelreg.research.run_folder import TRAINING_STATUS
from mlagents_modelreg.trainers.checkpoint import (
    CHECKPOINT_NAME,
    DYNAMICS_MODULE,
    ENTROPY_COEFFICIENT_MODULE,
    LATENT_STATISTICS_MODULE,
    POLICY_MODULE,
    Q_NETWORK_MODULE,
    TARGET_VALUE_NETWORK_MODULE,
    VALUE_NETWORK_MODULE,
)
from mlagents_modelreg.trainers.episode_log import EPISODES_FILE

#: The modules of a source checkpoint that its targets read (mlagents_modelreg.trainers.checkpoint).
#: Before 2026-12-24 (commit 51b36a1) only the first two were kept: targets of such a kept source
#: start from init_entcoef and cannot load its critics.
KEPT_MODULES = (
    DYNAMICS_MODULE,
    POLICY_MODULE,
    ENTROPY_COEFFICIENT_MODULE,
    LATENT_STATISTICS_MODULE,
    VALUE_NETWORK_MODULE,
    TARGET_VALUE_NETWORK_MODULE,
    Q_NETWORK_MODULE,
)
#: ML-Agents' record of a run's options, beside its behaviour folders.
CONFIGURATION = "configuration.yaml"


def _behaviors(run_dir: Path) -> list[str]:
    """The behaviours a finished run folder holds: a `<behaviour>.onnx` beside its folder."""
    return sorted(p.stem for p in run_dir.glob("*.onnx") if (run_dir / p.stem).is_dir())


def _keep_behavior_settings(configuration: Path, kept: Path, behaviors: list[str]) -> None:
    """Writes the `behaviors` entries of a run's configuration.yaml, if it has one."""
    if not configuration.is_file():
        return
    settings = (yaml.safe_load(configuration.read_text()) or {}).get("behaviors") or {}
    kept_settings = {name: settings[name] for name in behaviors if name in settings}
    kept.write_text(yaml.safe_dump({"behaviors": kept_settings}, sort_keys=False))


def copy_events_without_text(source: Path, target: Path) -> None:
    """Copies a TensorBoard events file, record for record, leaving out text summaries.

    ML-Agents writes the run's hyperparameters as text, paths of this machine included; the
    scalars and histograms, which the curves and reports read, are copied byte for byte.
    """
    with target.open("wb") as file:
        writer = RecordWriter(file)
        for record in RawEventFileLoader(str(source)).Load():
            event = event_pb2.Event.FromString(record)
            if any(v.metadata.plugin_data.plugin_name == "text" for v in event.summary.value):
                continue
            writer.write(record)
        writer.flush()


def is_kept(keep_dir: Path, run_id: str) -> bool:
    """Whether `keep_dir` holds a whole kept copy of the run (its status is written last)."""
    return (keep_dir / run_id / TRAINING_STATUS).is_file()


def keep_run(run_dir: Path, keep_dir: Path, *, is_source: bool) -> Path:
    """Writes the kept copy of the finished run `run_dir`; returns its folder.

    The copy is built beside its place and renamed into it once whole, replacing an earlier
    copy of the same run: a kill leaves the earlier copy or none, never half of one.

    Args:
        run_dir: A finished run folder (``RESULTS/<scenario>/<run id>``), or a kept copy
            restored into a results folder.
        keep_dir: Where the scenario's kept runs go; the copy is ``keep_dir/<run id>``.
        is_source: Also keep what targets load from the run (a slim `checkpoint.pt`).

    Raises:
        ValueError: `run_dir` holds no `<behaviour>.onnx` beside a `<behaviour>/` folder, or
            a source's behaviour folder has no `checkpoint.pt`.
    """
    behaviors = _behaviors(run_dir)
    if not behaviors:
        raise ValueError(
            f"{run_dir}: expected a finished run (<behaviour>.onnx beside <behaviour>/), got "
            f"{sorted(p.name for p in run_dir.iterdir()) if run_dir.is_dir() else 'no folder'}"
        )
    kept = keep_dir / run_dir.name
    building = keep_dir / f"{run_dir.name}.partial"
    shutil.rmtree(building, ignore_errors=True)  # left by a kill during an earlier keep
    status_file = run_dir / TRAINING_STATUS
    status = json.loads(status_file.read_text()) if status_file.is_file() else {}
    kept_status: dict[str, object] = {"metadata": status.get("metadata", {})}
    for behavior in behaviors:
        behavior_dir, target = run_dir / behavior, building / behavior
        target.mkdir(parents=True)
        if is_source:
            checkpoint = behavior_dir / CHECKPOINT_NAME
            if not checkpoint.is_file():
                raise ValueError(f"{checkpoint}: expected the source's checkpoint, got none")
            saved = torch.load(checkpoint, map_location="cpu", weights_only=True)
            torch.save({k: saved[k] for k in KEPT_MODULES if k in saved}, target / CHECKPOINT_NAME)
        if (behavior_dir / EPISODES_FILE).is_file():
            shutil.copy2(behavior_dir / EPISODES_FILE, target / EPISODES_FILE)
        for events in behavior_dir.glob("events.out.tfevents.*"):
            if events.is_file():
                copy_events_without_text(events, target / events.name)
        shutil.copy2(run_dir / f"{behavior}.onnx", building / f"{behavior}.onnx")
        final = status.get(behavior, {}).get("final_checkpoint", {})
        if "steps" in final:  # without it the grid trusts the .onnx, as for the original
            kept_status[behavior] = {"final_checkpoint": {"steps": final["steps"]}}
    if is_source:
        _keep_behavior_settings(run_dir / CONFIGURATION, building / CONFIGURATION, behaviors)
    (building / TRAINING_STATUS).parent.mkdir(parents=True, exist_ok=True)
    (building / TRAINING_STATUS).write_text(json.dumps(kept_status, indent=4) + "\n")
    if kept.exists():
        replaced = keep_dir / f"{run_dir.name}.replaced"
        shutil.rmtree(replaced, ignore_errors=True)
        kept.rename(replaced)
        building.rename(kept)
        shutil.rmtree(replaced)
    else:
        building.rename(kept)
    return kept


def restore_run(keep_dir: Path, run_id: str, results_folder: Path) -> bool:
    """Copies a kept run into the results folder if it has none of that run.

    A run folder already there (a run that started on this machine) is left alone.

    Returns:
        Whether it was copied.
    """
    kept, run_dir = keep_dir / run_id, results_folder / run_id
    if not is_kept(keep_dir, run_id) or run_dir.exists():
        return False
    shutil.copytree(kept, run_dir)
    return True

"""Finished runs kept small enough to commit, so a grid can move to another machine.

A grid's runs take hours (a HalfCheetah source 4-5 on 2 cores, a target 2-3) and live in its
results folder, which a fresh machine does not have. `mlagents-modelreg experiment
--keep-runs DIR` writes each run that finishes to ``DIR/<scenario>/<run id>``: per behaviour
the final `.onnx`, the episode log and the TensorBoard events (the run's curve), and the final
step in `run_logs/training_status.json`; a source also keeps a `checkpoint.pt` with only what
targets load from it (the dynamics model and the policy; no critic, optimizer states or
replay buffer: about 1.2 MB for HalfCheetah, not 8). A grid started where its results folder
lacks a finished run takes the kept one instead of training it again; a target's curve and
report come from its kept events. A kept run cannot be resumed (`--resume` needs what was
left out); to train a run longer, keep its whole run folder.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import torch

from mlagents_modelreg.checkpoint import CHECKPOINT_NAME, DYNAMICS_MODULE, POLICY_MODULE
from mlagents_modelreg.episode_log import EPISODES_FILE

#: The modules of a source checkpoint that its targets read (mlagents_modelreg.checkpoint).
KEPT_MODULES = (DYNAMICS_MODULE, POLICY_MODULE)
_STATUS = Path("run_logs") / "training_status.json"


def keep_run(run_dir: Path, keep_dir: Path, *, is_source: bool) -> Path:
    """Writes the kept copy of the finished run `run_dir`; returns its folder.

    Args:
        run_dir: A finished run folder (``RESULTS/<scenario>/<run id>``).
        keep_dir: Where the scenario's kept runs go; the copy is ``keep_dir/<run id>``.
        is_source: Also keep what targets load from the run (a slim `checkpoint.pt`).
    """
    kept = keep_dir / run_dir.name
    status_file = run_dir / _STATUS
    status = json.loads(status_file.read_text()) if status_file.is_file() else {}
    kept_status: dict[str, object] = {"metadata": status.get("metadata", {})}
    for behavior_dir in sorted(p.parent for p in run_dir.glob(f"*/{CHECKPOINT_NAME}")):
        behavior = behavior_dir.name
        target = kept / behavior
        target.mkdir(parents=True, exist_ok=True)
        if is_source:
            saved = torch.load(
                behavior_dir / CHECKPOINT_NAME, map_location="cpu", weights_only=True
            )
            torch.save({k: saved[k] for k in KEPT_MODULES if k in saved}, target / CHECKPOINT_NAME)
        for name in [EPISODES_FILE, *(p.name for p in behavior_dir.glob("events.out.tfevents.*"))]:
            if (behavior_dir / name).is_file():
                shutil.copy2(behavior_dir / name, target / name)
        shutil.copy2(run_dir / f"{behavior}.onnx", kept / f"{behavior}.onnx")
        final = status.get(behavior, {}).get("final_checkpoint", {})
        if "steps" in final:  # without it the grid trusts the .onnx, as for the original
            kept_status[behavior] = {"final_checkpoint": {"steps": final["steps"]}}
    (kept / _STATUS).parent.mkdir(parents=True, exist_ok=True)
    (kept / _STATUS).write_text(json.dumps(kept_status, indent=4) + "\n")
    return kept


def restore_run(keep_dir: Path, run_id: str, results_folder: Path) -> bool:
    """Copies a kept run into the results folder if it has none of that run.

    A run folder already there (a run that started on this machine) is left alone.

    Returns:
        Whether it was copied.
    """
    kept, run_dir = keep_dir / run_id, results_folder / run_id
    if not (kept / _STATUS).is_file() or run_dir.exists():
        return False
    shutil.copytree(kept, run_dir)
    return True

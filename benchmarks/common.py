"""What the benchmarks share: writing a config variant, running mlagents-learn, its figures."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from mlagents_modelreg.paths import CONFIG_DIR, ENV_DIR

# ML-Agents' own SAC keys: everything else under hyperparameters in our configs is ours.
STOCK_SAC_KEYS = {
    "learning_rate",
    "learning_rate_schedule",
    "batch_size",
    "buffer_size",
    "buffer_init_steps",
    "tau",
    "steps_per_update",
    "save_replay_buffer",
    "init_entcoef",
    "reward_signal_steps_per_update",
}


def write_config(
    base: str, path: Path, edit: Callable[[dict[str, Any], dict[str, Any]], None]
) -> Path:
    """A shipped config, edited per behaviour as edit(behaviour settings, hyperparameters)."""
    config = yaml.safe_load((CONFIG_DIR / base).read_text())
    for settings in config["behaviors"].values():
        edit(settings, settings["hyperparameters"])
    path.write_text(yaml.safe_dump(config))
    return path


def as_stock_sac(settings: dict[str, Any], hyperparameters: dict[str, Any]) -> None:
    """Turns a sac_modelreg behaviour into ML-Agents' own sac with the same SAC settings."""
    settings["trainer_type"] = "sac"
    for key in [k for k in hyperparameters if k not in STOCK_SAC_KEYS]:
        del hyperparameters[key]
    if settings["network_settings"].get("vis_encode_type") == "paper":
        settings["network_settings"]["vis_encode_type"] = "nature_cnn"


@dataclass(frozen=True)
class RunFigures:
    """What one mlagents-learn run measured.

    Attributes:
        steps: Agent steps of the run.
        advance_s: Seconds in TrainerController.advance (start-up left out).
        updates: Optimizer updates.
        peak_rss_bytes: Peak resident memory of the trainer process.
        shares: Seconds per part of advance (see PROFILE_PARTS).
    """

    steps: int
    advance_s: float
    updates: int
    peak_rss_bytes: int
    shares: dict[str, float]


#: The parts of TrainerController.advance a profile shows: each timers.json node's total.
#: "sampling + rewards" is OffPolicyTrainer._update_policy minus the optimizer's update.
PROFILE_PARTS = (
    "env_step",
    "communicator.exchange",
    "process_trajectory",
    "sampling + rewards",
    "update",
)
_UPDATES = (
    "SACModelRegOptimizer.update",
    "DQNModelRegOptimizer.update",
    "TorchSACOptimizer.update",
)


_PROBE = (
    "import resource, subprocess, sys; "
    "code = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)"
    ".returncode; print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, code)"
)


def _find(node: dict[str, Any], name: str) -> list[dict[str, Any]]:
    found = [child for key, child in node.get("children", {}).items() if key == name]
    for child in node.get("children", {}).values():
        found += _find(child, name)
    return found


def run_mlagents_learn(
    config: Path,
    launcher: str,
    run_id: str,
    results_dir: Path,
    port: int,
    *,
    environment: dict[str, str] | None = None,
    extra: tuple[str, ...] = (),
) -> RunFigures:
    """Runs mlagents-learn in a child Python that reports its peak RSS; reads its timers.

    Raises:
        RuntimeError: mlagents-learn failed (its log is under results_dir/run_id/run_logs).
    """
    command = [
        str(Path(sys.executable).with_name("mlagents-learn")),
        str(config),
        f"--env={ENV_DIR / launcher}",
        f"--run-id={run_id}",
        f"--results-dir={results_dir}",
        f"--base-port={port}",
        "--no-graphics",
        "--force",
        *extra,
    ]
    env = dict(os.environ, **(environment or {}))
    result = subprocess.run(
        [sys.executable, "-c", _PROBE, *command], env=env, capture_output=True, text=True
    )
    rss_kib, code = result.stdout.split()[-2:]
    if code != "0":
        raise RuntimeError(f"{run_id}: mlagents-learn exited with {code}: {' '.join(command)}")
    logs = results_dir / run_id / "run_logs"
    timers = json.loads((logs / "timers.json").read_text())
    (advance,) = _find(timers, "TrainerController.advance")
    # sac_modelreg's update calls ML-Agents' inside it: count the outermost one.
    updates, update_s = 0, 0.0
    for name in _UPDATES:
        nodes = _find(timers, name)
        updates = sum(node.get("count", 0) for node in nodes)
        if updates:
            update_s = sum(node.get("total", 0.0) for node in nodes)
            break

    def total(name: str) -> float:
        return sum(node.get("total", 0.0) for node in _find(timers, name))

    shares = {
        "env_step": total("env_step"),
        "communicator.exchange": total("communicator.exchange"),
        "process_trajectory": total("process_trajectory"),
        "sampling + rewards": total("OffPolicyTrainer._update_policy") - update_s,
        "update": update_s,
    }
    status = json.loads((logs / "training_status.json").read_text())
    (behavior,) = [key for key in status if key != "metadata"]
    steps = int(status[behavior]["checkpoints"][-1]["steps"])
    return RunFigures(steps, float(advance["total"]), int(updates), int(rss_kib) * 1024, shares)

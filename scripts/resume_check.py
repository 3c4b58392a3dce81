"""Does a stopped and resumed run go on as an uninterrupted one? Updates and entropy compared.

Runs one config twice with the same seed: once through, and once sent SIGTERM when its
episode log holds `--stop-after` episodes (mlagents-learn saves then, as on Ctrl-C) and
resumed with `--resume` to the same budget. Prints, for both, the optimizer updates made
(timers.json of each process) and what the final checkpoint holds: the update count and,
for sac_modelreg, the tuned entropy coefficient. The HalfCheetah source config stops in its
first burst of updates (1000 updates after each 1000-step trajectory):

    .venv/bin/python scripts/resume_check.py HalfCheetah.yaml HalfCheetah --out DIR

With `--threaded` the updates run in ML-Agents' trainer thread; its timers are merged into
timers.json when the main thread stops waiting for it (1 s), so updates the thread makes
after that are in the checkpoint's count and not in the timers' figure.
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import torch
import yaml

from mlagents_modelreg.research.runs import first_free_port
from mlagents_modelreg.trainers.checkpoint import ENTROPY_COEFFICIENT_MODULE, UPDATE_COUNT_MODULE

REPO = Path(__file__).resolve().parents[1]


def _config(name: str, steps: int, buffer_init_steps: int, out: Path, threaded: bool) -> Path:
    config = yaml.safe_load((REPO / "trainer_configs" / name).read_text())
    for settings in config["behaviors"].values():
        settings.update(max_steps=steps, summary_freq=1000, checkpoint_interval=10 * steps)
        settings["threaded"] = threaded
        settings["hyperparameters"].update(
            buffer_init_steps=buffer_init_steps, save_replay_buffer=True
        )
    path = out / name
    path.write_text(yaml.safe_dump(config))
    return path


def _learn(config: Path, launcher: str, run_id: str, out: Path, *extra: str) -> subprocess.Popen:
    command = [
        sys.executable,
        "-m",
        "mlagents.trainers.learn",
        str(config),
        f"--env={REPO / 'envs' / launcher}",
        f"--run-id={run_id}",
        f"--results-dir={out}",
        f"--base-port={first_free_port(5900)}",
        "--seed=0",
        "--no-graphics",
        *extra,
    ]
    with open(out / f"{run_id}{'-resumed' if extra else ''}.log", "w") as log:
        return subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)


def _updates(timers: Path) -> int:
    def walk(node: dict[str, Any], name: str) -> int:
        # The trainers' own update (each calls ML-Agents' optimizer update once more inside).
        own = node.get("count", 0) if name.endswith("ModelRegOptimizer.update") else 0
        children = node.get("children", {})
        return own + sum(walk(child, key) for key, child in children.items())

    return walk(json.loads(timers.read_text()), "root")


def _checkpoint(out: Path, run_id: str) -> str:
    behavior = next(p for p in (out / run_id).iterdir() if (p / "checkpoint.pt").is_file())
    saved = torch.load(behavior / "checkpoint.pt", weights_only=True)
    parts = [f"update count {int(saved[UPDATE_COUNT_MODULE]['count'])}"]
    if ENTROPY_COEFFICIENT_MODULE in saved:
        coefficient = saved[ENTROPY_COEFFICIENT_MODULE]["continuous"].exp()
        parts.append(f"entropy coefficient {coefficient.tolist()}")
    return ", ".join(parts)


def main() -> None:
    """Runs the pair and prints what each made."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", help="a config in trainer_configs/")
    parser.add_argument("launcher", help="a launcher in envs/")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--buffer-init-steps", type=int, default=1000)
    parser.add_argument("--stop-after", type=int, default=2, help="episodes before SIGTERM")
    parser.add_argument(
        "--threaded", action="store_true", help="threaded: true (updates in a trainer thread)"
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    config = _config(args.config, args.steps, args.buffer_init_steps, args.out, args.threaded)

    whole = _learn(config, args.launcher, "whole", args.out)
    if whole.wait() != 0:
        sys.exit(f"the uninterrupted run failed: {args.out / 'whole.log'}")

    parts = _learn(config, args.launcher, "parts", args.out)
    episodes = next(iter((args.out / "parts").glob("*/episodes.csv")), None)
    while parts.poll() is None:
        episodes = episodes or next(iter((args.out / "parts").glob("*/episodes.csv")), None)
        if episodes and len(episodes.read_text().splitlines()) > args.stop_after:
            parts.send_signal(signal.SIGTERM)
            break
        time.sleep(0.2)
    if parts.wait() != 0:
        sys.exit(f"the stopped run did not save cleanly: {args.out / 'parts.log'}")
    before_stop = _updates(args.out / "parts" / "run_logs" / "timers.json")
    at_stop = _checkpoint(args.out, "parts")
    resumed = _learn(config, args.launcher, "parts", args.out, "--resume")
    if resumed.wait() != 0:
        sys.exit(f"the resumed run failed: {args.out / 'parts-resumed.log'}")
    after_stop = _updates(args.out / "parts" / "run_logs" / "timers.json")

    print(f"uninterrupted: {_updates(args.out / 'whole' / 'run_logs' / 'timers.json')} updates")
    print(f"  checkpoint: {_checkpoint(args.out, 'whole')}")
    print(f"stopped and resumed: {before_stop} + {after_stop} updates")
    print(f"  checkpoint at the stop: {at_stop}")
    print(f"  checkpoint: {_checkpoint(args.out, 'parts')}")


if __name__ == "__main__":
    main()

"""Bytes per stored transition of the replay buffer: sac_modelreg against ML-Agents' sac.

Runs mlagents-learn on a pixel launcher twice per trainer, with updates off
(``buffer_init_steps`` above ``max_steps``, so every transition stays in the buffer), for
a short and a long run, and takes the peak resident memory of the trainer process
(``ru_maxrss`` of the finished child). The slope between the two runs is the memory one more
transition costs; it is compared with the raw bytes of one uint8 observation and
extrapolated to ``--buffer`` transitions.

    python benchmarks/replay_memory.py CheetahRunPixels --short 300 --long 1500
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]

CONFIGS = {
    "CheetahRunPixels": ("CheetahRunPixels_single.yaml", (9, 84, 84)),
    "CartPolePixelsV0": ("CartPolePixels_single.yaml", (3, 40, 90)),
}
STOCK_KEYS = {  # ML-Agents' own SAC keys: everything else in our configs is ours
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


def _config(launcher: str, trainer: str, steps: int, folder: Path) -> Path:
    config = yaml.safe_load((ROOT / "trainer_configs" / CONFIGS[launcher][0]).read_text())
    (behavior,) = config["behaviors"]
    settings = config["behaviors"][behavior]
    hyperparameters = settings["hyperparameters"]
    if trainer == "sac":
        settings["trainer_type"] = "sac"
        hyperparameters = {k: v for k, v in hyperparameters.items() if k in STOCK_KEYS}
        hyperparameters.setdefault("tau", 0.005)
        settings["network_settings"]["vis_encode_type"] = "nature_cnn"
    hyperparameters["buffer_init_steps"] = 10 * steps
    hyperparameters["buffer_size"] = 10 * steps
    settings["hyperparameters"] = hyperparameters
    settings["max_steps"] = steps
    settings["summary_freq"] = steps
    settings["checkpoint_interval"] = 10 * steps
    path = folder / f"{launcher}-{trainer}-{steps}.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


def peak_rss_bytes(launcher: str, trainer: str, steps: int, folder: Path, port: int) -> int:
    """Peak resident memory of mlagents-learn's trainer process over one run."""
    run_id = f"{launcher}-{trainer}-{steps}"
    command = [
        str(Path(sys.executable).with_name("mlagents-learn")),
        str(_config(launcher, trainer, steps, folder)),
        f"--env={ROOT / 'envs' / launcher}",
        f"--run-id={run_id}",
        f"--results-dir={folder}",
        f"--base-port={port}",
        "--no-graphics",
        "--force",
    ]
    # Each run in its own child python, so ru_maxrss of its children is this run's alone.
    probe = (
        "import resource, subprocess, sys; "
        "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL, "
        "stderr=subprocess.DEVNULL); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe, *command], check=True, capture_output=True, text=True
    )
    return int(result.stdout.strip().splitlines()[-1]) * 1024  # KiB on Linux


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("launcher", choices=sorted(CONFIGS))
    parser.add_argument("--short", type=int, default=300)
    parser.add_argument("--long", type=int, default=1500)
    parser.add_argument("--buffer", type=int, default=100_000)
    parser.add_argument("--base-port", type=int, default=6700)
    args = parser.parse_args(argv)
    frame_bytes = int(np.prod(CONFIGS[args.launcher][1]))
    print(
        f"| trainer | peak RSS @{args.short} | peak RSS @{args.long} | bytes/transition | "
        f"/ raw uint8 frame | {args.buffer} transitions |"
    )
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for index, trainer in enumerate(("sac_modelreg", "sac")):
            port = args.base_port + 10 * index
            short = peak_rss_bytes(args.launcher, trainer, args.short, Path(tmp), port)
            long = peak_rss_bytes(args.launcher, trainer, args.long, Path(tmp), port + 5)
            slope = (long - short) / (args.long - args.short)
            print(
                f"| {trainer} | {short / 2**20:.0f} MiB | {long / 2**20:.0f} MiB | "
                f"{slope / 1024:.1f} KiB | {slope / frame_bytes:.2f} | "
                f"{(short + slope * (args.buffer - args.short)) / 2**30:.1f} GiB |",
                flush=True,
            )
    print(
        f"{platform.node()}: {os.cpu_count()} cores, python {platform.python_version()}; "
        f"raw uint8 frame {frame_bytes / 1024:.1f} KiB"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

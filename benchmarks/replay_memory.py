"""Bytes per stored transition of the replay buffer: sac_modelreg against ML-Agents' sac.

Runs mlagents-learn on a pixel launcher twice per trainer, with updates off
(``buffer_init_steps`` above ``max_steps``, so every transition stays in the buffer), for
a short and a long run, and takes the peak resident memory of the trainer process
(``ru_maxrss`` of the finished child). The slope between the two runs is the memory one more
transition costs; it is compared with the raw bytes of one uint8 observation and
extrapolated to ``--buffer`` transitions.

With ``--fill``, one sac_modelreg run of ``--buffer`` steps fills a buffer of that size
instead (no extrapolation; ML-Agents' sac is left out, it would need about 4x the memory),
and its peak RSS is set against the raw uint8 frames it stores.

    python benchmarks/replay_memory.py CheetahRunPixels --short 300 --long 1500
    python benchmarks/replay_memory.py CheetahRunPixels --fill --buffer 100000
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import (
    ALLOCATOR_SETTINGS,
    allocator_environment,
    as_stock_sac,
    run_mlagents_learn,
    write_config,
)

CONFIGS = {  # SAC pixel launchers: (config, observation shape)
    "CheetahRunPixels": ("CheetahRunPixels_single.yaml", (9, 84, 84)),
}


def peak_rss_bytes(
    launcher: str, trainer: str, steps: int, folder: Path, port: int, allocator: str = "release"
) -> int:
    """Peak resident memory of mlagents-learn's trainer process over one run without updates."""

    def edit(settings: dict, hyperparameters: dict) -> None:
        if trainer == "sac":
            as_stock_sac(settings, hyperparameters)
        hyperparameters["buffer_init_steps"] = 10 * steps
        hyperparameters["buffer_size"] = 10 * steps
        settings["max_steps"] = steps
        settings["summary_freq"] = steps
        settings["checkpoint_interval"] = 10 * steps

    run_id = f"{launcher}-{trainer}-{steps}"
    config = write_config(CONFIGS[launcher][0], folder / f"{run_id}.yaml", edit)
    return run_mlagents_learn(
        config, launcher, run_id, folder, port, base_environment=allocator_environment(allocator)
    ).peak_rss_bytes


def fill(launcher: str, transitions: int, frame_bytes: int, port: int) -> int:
    """Prints the peak RSS of one sac_modelreg run whose buffer holds ``transitions``."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.monotonic()
        peak = peak_rss_bytes(launcher, "sac_modelreg", transitions, Path(tmp), port)
        minutes = (time.monotonic() - start) / 60
    frames = transitions * frame_bytes
    print("| trainer | transitions | peak RSS | raw uint8 frames | peak RSS / frames | minutes |")
    print("|---|---|---|---|---|---|")
    print(
        f"| sac_modelreg | {transitions} | {peak / 2**30:.2f} GiB | {frames / 2**30:.2f} GiB | "
        f"{peak / frames:.2f} | {minutes:.0f} |"
    )
    print(
        f"{platform.node()}: {os.cpu_count()} cores, python {platform.python_version()}; "
        f"raw uint8 frame {frame_bytes / 1024:.1f} KiB"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("launcher", choices=sorted(CONFIGS))
    parser.add_argument("--short", type=int, default=300)
    parser.add_argument("--long", type=int, default=1500)
    parser.add_argument("--buffer", type=int, default=100_000)
    parser.add_argument("--base-port", type=int, default=6700)
    parser.add_argument(
        "--allocator",
        choices=sorted(ALLOCATOR_SETTINGS),
        default="release",
        help="glibc allocator setting of the trainer (benchmarks/common.py)",
    )
    parser.add_argument(
        "--trainers", nargs="+", default=["sac_modelreg", "sac"], choices=["sac_modelreg", "sac"]
    )
    parser.add_argument(
        "--fill", action="store_true", help="fill a --buffer buffer with sac_modelreg and measure"
    )
    args = parser.parse_args(argv)
    frame_bytes = int(np.prod(CONFIGS[args.launcher][1]))
    if args.fill:
        return fill(args.launcher, args.buffer, frame_bytes, args.base_port)
    print(
        f"| trainer | peak RSS @{args.short} | peak RSS @{args.long} | bytes/transition | "
        f"/ raw uint8 frame | {args.buffer} transitions |"
    )
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for index, trainer in enumerate(args.trainers):
            port = args.base_port + 10 * index
            folder, allocator = Path(tmp), args.allocator
            short = peak_rss_bytes(args.launcher, trainer, args.short, folder, port, allocator)
            long = peak_rss_bytes(args.launcher, trainer, args.long, folder, port + 5, allocator)
            slope = (long - short) / (args.long - args.short)
            print(
                f"| {trainer} | {short / 2**20:.0f} MiB | {long / 2**20:.0f} MiB | "
                f"{slope / 1024:.1f} KiB | {slope / frame_bytes:.2f} | "
                f"{(short + slope * (args.buffer - args.short)) / 2**30:.1f} GiB |",
                flush=True,
            )
    print(
        f"{platform.node()}: {os.cpu_count()} cores, python {platform.python_version()}; "
        f"raw uint8 frame {frame_bytes / 1024:.1f} KiB; allocator setting {args.allocator}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""CPU time per update of the trainers' optimizers under three settings of glibc's allocator.

glibc's malloc state belongs to a process, so each (config, setting) pair runs in a fresh
child that registers the plugins as mlagents-learn does, builds the optimizers of
benchmarks/bench_updates.py for the config (for sac_modelreg also ML-Agents' stock sac, for
dqn_modelreg modes single and learn) on a MirroredAgentBuffer of random transitions, and times
``--updates`` updates of each after a warm-up. CPU time (user and system, from getrusage) and
minor page faults per update are what the settings change; they are counted per process, so
other load on the machine changes them little, unlike wall time. The settings:

- ``release``: this package (glibc's own thresholds, free pages released every 5 s);
- ``fixed``: the mmap threshold fixed at 128 KiB, what the plugin did before 2026-12-18
  (``MALLOC_MMAP_THRESHOLD_=131072``);
- ``glibc``: glibc's own, nothing released (``MLAGENTS_MODELREG_RELEASE_MEMORY_S=0``).

    .venv/bin/python benchmarks/allocator.py
    .venv/bin/python benchmarks/allocator.py --configs CartPolePixels_single.yaml --rounds 3
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import ALLOCATOR_SETTINGS as SETTINGS
from common import allocator_environment

REPOSITORY = Path(__file__).resolve().parent.parent
#: config -> (updates per measurement, replay buffer size)
CONFIGS: dict[str, tuple[int, int]] = {
    "CartPolePixels_single.yaml": (120, 2000),  # 10-30 s: several 5 s releases fall in
    "HalfCheetahMoreSensor_single.yaml": (300, 20000),
    "3DBallHard_single.yaml": (600, 20000),
}


def measure(config: str, updates: int, buffer_size: int) -> list[dict[str, float | str]]:
    """In this process: the figures per update of each optimizer the config gives.

    Args:
        config: A shipped config (trainer_configs/).
        updates: Updates timed per optimizer.
        buffer_size: Random transitions in the replay buffer they sample from.

    Returns:
        Per optimizer: its name, CPU ms (user, system), minor page faults and wall ms per
        update, and the releases of free memory that fell into the timed updates.
    """
    sys.path.insert(0, str(REPOSITORY / "benchmarks"))
    import bench_updates
    import torch
    import yaml
    from mlagents.plugins.trainer_type import register_trainer_plugins
    from mlagents.trainers.settings import RunOptions

    from mlagents_modelreg.paths import CONFIG_DIR
    from mlagents_modelreg.runtime.allocator import releases_so_far
    from mlagents_modelreg.trainers.replay import MirroredAgentBuffer

    register_trainer_plugins()
    torch.set_num_threads(1)
    options = RunOptions.from_dict(yaml.safe_load((CONFIG_DIR / config).read_text()))
    behavior, settings = next(iter(options.behaviors.items()))
    spec = bench_updates._spec(behavior)
    if settings.trainer_type == "dqn_modelreg":
        pair = bench_updates._dqn_pair(settings, spec, behavior)
    else:
        pair = bench_updates._sac_pair(settings, spec, behavior)
    buffer = bench_updates._buffer(spec, buffer_size, MirroredAgentBuffer(buffer_size))
    batch_size = settings.hyperparameters.batch_size
    rows: list[dict[str, float | str]] = []
    for name, optimizer in pair:
        for _ in range(max(3, updates // 10)):  # warm-up: the allocator's state settles
            optimizer.update(buffer.sample_mini_batch(batch_size, 1), batch_size)
        before = resource.getrusage(resource.RUSAGE_SELF)
        releases = releases_so_far()
        start = time.perf_counter()
        for _ in range(updates):
            optimizer.update(buffer.sample_mini_batch(batch_size, 1), batch_size)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_SELF)
        rows.append(
            {
                "optimizer": name,
                "user_ms": 1000 * (after.ru_utime - before.ru_utime) / updates,
                "system_ms": 1000 * (after.ru_stime - before.ru_stime) / updates,
                "faults": (after.ru_minflt - before.ru_minflt) / updates,
                "wall_ms": 1000 * wall / updates,
                "releases": releases_so_far() - releases,
            }
        )
    return rows


def _child(config: str, setting: str) -> list[dict[str, float | str]]:
    result = subprocess.run(
        [sys.executable, __file__, "--child", config],
        env=allocator_environment(setting),
        capture_output=True,
        text=True,
        check=False,
        cwd=REPOSITORY,
    )
    if result.returncode != 0:
        raise SystemExit(f"{config} under {setting} failed:\n{result.stderr[-3000:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", nargs="+", default=list(CONFIGS), choices=sorted(CONFIGS))
    parser.add_argument("--rounds", type=int, default=2, help="children per (config, setting)")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(measure(args.child, *CONFIGS[args.child])))
        return 0
    print(
        "| config | optimizer | setting | CPU ms/update (user + system) | page faults/update | "
        "wall ms/update | releases while timed | CPU vs fixed |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for config in args.configs:
        runs: dict[str, list[list[dict[str, float | str]]]] = {s: [] for s in SETTINGS}
        for _ in range(args.rounds):  # interleaved, so that a change in load hits all three
            for setting in SETTINGS:
                runs[setting].append(_child(config, setting))
        for index, first in enumerate(runs["release"][0]):

            def median(setting: str, key: str, index: int = index, runs: dict = runs) -> float:
                return statistics.median(float(r[index][key]) for r in runs[setting])

            fixed_cpu = median("fixed", "user_ms") + median("fixed", "system_ms")
            for setting in SETTINGS:
                user, system = median(setting, "user_ms"), median(setting, "system_ms")
                print(
                    f"| {config.removesuffix('.yaml')} | {first['optimizer']} | {setting} | "
                    f"{user + system:.1f} ({user:.1f} + {system:.1f}) | "
                    f"{median(setting, 'faults'):.0f} | {median(setting, 'wall_ms'):.1f} | "
                    f"{median(setting, 'releases'):.0f} | "
                    f"{(user + system) / fixed_cpu:.2f} |",
                    flush=True,
                )
    print(
        f"{platform.node()}: {os.cpu_count()} cores, python {platform.python_version()}, "
        f"1 torch thread, {args.rounds} children per setting (medians); "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Steps per second of a launcher: stepped directly, and through mlagents-learn both ways.

For each launcher, in one invocation on one machine:
1. ``direct``: the environment the launcher serves, built in this process and stepped with
   random actions (rendering and wrappers included): the rate no transport can beat;
2. ``fast``: mlagents-learn with the launcher as its --env, the trainer taking no updates
   (``buffer_init_steps`` above ``max_steps``), with this package's transport;
3. ``stock``: the same with MLAGENTS_MODELREG_FAST_TRANSPORT=0 (ML-Agents' own request parser
   and Pipe, images as floats).
The rate through mlagents-learn is the environment steps of the run's last summary over the
wall time of ``TrainerController.advance`` in its timers.json (start-up left out); it includes
the policy's forward pass for every decision.

    python benchmarks/transport.py CartPolePixelsV0 CheetahRunPixels 3DBallHard \
        HalfCheetahMoreSensor

Prints one table; ``--markdown`` prints it as a markdown table for benchmarks/RESULTS.md.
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

from common import run_mlagents_learn, write_config

from mlagents_modelreg.host.behaviors import MultiBehaviorEnv
from mlagents_modelreg.host.fast_transport import FAST_TRANSPORT_VARIABLE
from mlagents_modelreg.launchers.factory import make_for_launcher
from mlagents_modelreg.paths import ENV_DIR

# launcher: (config, agent steps per run by default)
CONFIGS = {
    "CartPolePixelsV0": ("CartPolePixels_single.yaml", 600),
    "CheetahRunPixels": ("CheetahRunPixels_single.yaml", 400),
    "HalfCheetahMoreSensor": ("HalfCheetahMoreSensor_single.yaml", 2000),
    "3DBallHard": ("3DBallHard_single.yaml", 12000),
    "3DBall": ("3DBall.yaml", 12000),
}


def _make_env(launcher: str):
    return make_for_launcher(ENV_DIR / launcher, num_areas=1, seed=0)


def direct_rate(launcher: str, steps: int) -> float:
    """Agent steps per second of the launcher's env, stepped in this process.

    Agent steps, as ML-Agents counts them: a step of a 12-area 3DBall is 12.
    """
    env = _make_env(launcher)
    if isinstance(env, MultiBehaviorEnv):
        raise SystemExit(f"{launcher}: serves several behaviours; not measured directly")
    env.action_space.seed(0)
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(max(1, steps // env.num_envs)):
        env.step(env.action_space.sample())
    elapsed = time.perf_counter() - start
    env.close()
    return max(1, steps // env.num_envs) * env.num_envs / elapsed


def trainer_rate(launcher: str, steps: int, fast: bool, folder: Path, port: int) -> float:
    """Trainer steps per second of mlagents-learn on the launcher, without updates."""

    def no_updates(settings: dict, hyperparameters: dict) -> None:
        settings["max_steps"] = steps
        settings["summary_freq"] = steps
        hyperparameters["buffer_init_steps"] = 10 * steps  # no updates
        hyperparameters["buffer_size"] = max(1000, 2 * steps)

    run_id = f"{launcher}-{'fast' if fast else 'stock'}"
    config = write_config(CONFIGS[launcher][0], folder / f"{run_id}.yaml", no_updates)
    figures = run_mlagents_learn(
        config,
        launcher,
        run_id,
        folder,
        port,
        environment={FAST_TRANSPORT_VARIABLE: "1" if fast else "0"},
    )
    return figures.steps / figures.advance_s


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("launchers", nargs="+", choices=sorted(CONFIGS))
    parser.add_argument("--steps", type=int, help="agent steps per run (default: per launcher)")
    parser.add_argument("--base-port", type=int, default=6300)
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for index, launcher in enumerate(args.launchers):
            steps = args.steps or CONFIGS[launcher][1]
            direct = direct_rate(launcher, steps)
            port = args.base_port + 10 * index
            fast = trainer_rate(launcher, steps, True, Path(tmp), port)
            stock = trainer_rate(launcher, steps, False, Path(tmp), port + 5)
            rows.append((launcher, direct, fast, stock))
            print(
                f"{launcher}: direct {direct:.1f}, fast {fast:.1f}, stock {stock:.1f}", flush=True
            )
    header = (
        "launcher",
        "direct steps/s",
        "fast steps/s",
        "stock steps/s",
        "fast/direct",
        "fast/stock",
    )
    lines = (
        [" | ".join(header)]
        if not args.markdown
        else ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    )
    for launcher, direct, fast, stock in rows:
        cells = (
            launcher,
            f"{direct:.1f}",
            f"{fast:.1f}",
            f"{stock:.1f}",
            f"{fast / direct:.2f}",
            f"{fast / stock:.2f}",
        )
        lines.append("| " + " | ".join(cells) + " |" if args.markdown else " | ".join(cells))
    print("\n".join(lines))
    print(
        f"{platform.node()}: {os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
        f"python {platform.python_version()}, numpy {np.__version__}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Wall time per 10k steps: ML-Agents' sac as shipped against sac_modelreg single and transfer.

For each scenario, in one invocation on one machine: a short source run (its quality does not
change the cost of a step), then, on the target launcher and the target's shipped config,
- ``stock sac``: trainer_type sac with the same SAC settings, MLAGENTS_MODELREG_FAST_TRANSPORT=0
  (ML-Agents' request parser, Pipe and busy wait), ML-Agents' replay buffer;
- ``sac_modelreg single`` and ``sac_modelreg transfer`` with this package's transport.
Figures from each run's timers.json (``TrainerController.advance``, so start-up is left out),
the optimizer's update count, the trainer process's peak RSS, and where advance's time went
(stepping the environment, processing trajectories, sampling, the update).

    python benchmarks/sac_speed.py 3dball --steps 12000
    python benchmarks/sac_speed.py halfcheetah --steps 3000
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import PROFILE_PARTS, RunFigures, as_stock_sac, run_mlagents_learn, write_config

from mlagents_modelreg.fast_transport import FAST_TRANSPORT_VARIABLE

# scenario: (source config, source launcher, target config prefix, target launcher)
SCENARIOS = {
    "3dball": ("3DBall.yaml", "3DBall", "3DBallHard", "3DBallHard"),
    "halfcheetah": (
        "HalfCheetah.yaml",
        "HalfCheetah",
        "HalfCheetahMoreSensor",
        "HalfCheetahMoreSensor",
    ),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", choices=sorted(SCENARIOS))
    parser.add_argument("--steps", type=int, default=12000, help="agent steps per target run")
    parser.add_argument("--base-port", type=int, default=6900)
    args = parser.parse_args(argv)
    source_config, source_env, prefix, target_env = SCENARIOS[args.scenario]
    rows: list[tuple[str, RunFigures]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)

        def budget(settings, hyperparameters, steps=args.steps):
            settings["max_steps"] = steps
            settings["summary_freq"] = steps
            settings["checkpoint_interval"] = 10 * steps
            hyperparameters["buffer_init_steps"] = min(
                hyperparameters.get("buffer_init_steps", 0), steps // 4
            )

        source = write_config(
            source_config,
            folder / "source.yaml",
            lambda s, h: budget(s, h, max(2000, args.steps // 4)),
        )
        run_mlagents_learn(source, source_env, "source", folder, args.base_port)

        def transfer(settings, hyperparameters):
            budget(settings, hyperparameters)
            hyperparameters["transfer_from"] = str(folder / "source")

        def stock(settings, hyperparameters):
            budget(settings, hyperparameters)
            as_stock_sac(settings, hyperparameters)

        variants = [
            ("stock sac", f"{prefix}_single.yaml", stock, {FAST_TRANSPORT_VARIABLE: "0"}),
            ("sac_modelreg single", f"{prefix}_single.yaml", budget, {}),
            ("sac_modelreg transfer", f"{prefix}_transfer.yaml", transfer, {}),
        ]
        for index, (name, base, edit, environment) in enumerate(variants):
            config = write_config(base, folder / f"{index}.yaml", edit)
            figures = run_mlagents_learn(
                config,
                target_env,
                f"target-{index}",
                folder,
                args.base_port + 10 * (index + 1),
                environment=environment,
            )
            rows.append((name, figures))
            print(f"{name}: {figures}", flush=True)
    stock_s = rows[0][1].advance_s / rows[0][1].steps
    single_s = rows[1][1].advance_s / rows[1][1].steps
    print(
        # runs end on a trajectory's end: HalfCheetah's 1000-step episodes overshoot --steps
        f"\n| {target_env}, {rows[0][1].steps} steps | s per 10k steps | updates/s | peak RSS | "
        "stock / this |"
    )
    print("|---|---|---|---|---|")
    for name, figures in rows:
        per_step = figures.advance_s / figures.steps
        print(
            f"| {name} | {1e4 * per_step:.0f} | {figures.updates / figures.advance_s:.1f} | "
            f"{figures.peak_rss_bytes / 2**20:.0f} MiB | {stock_s / per_step:.2f} |"
        )
    transfer_s = rows[2][1].advance_s / rows[2][1].steps
    print(f"\n| share of advance, {target_env} | " + " | ".join(PROFILE_PARTS) + " |")
    print("|---|" + "---|" * len(PROFILE_PARTS))
    for name, figures in rows:
        cells = [f"{100 * figures.shares[part] / figures.advance_s:.0f}%" for part in PROFILE_PARTS]
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(
        "(communicator.exchange is inside env_step: the wait for the environment's reply; "
        "update is the optimizer's, sampling the replay draws and reward evaluation around it)"
    )
    print(
        f"\nregulariser's share of wall time (transfer vs single): "
        f"{100 * (transfer_s / single_s - 1):+.0f}%"
    )
    print(f"{platform.node()}: python {platform.python_version()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

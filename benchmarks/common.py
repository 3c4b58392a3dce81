"""What the benchmarks share: writing a config variant, running mlagents-learn, its figures."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from mlagents_modelreg.host.fast_transport import FAST_TRANSPORT_VARIABLE
from mlagents_modelreg.paths import CONFIG_DIR, ENV_DIR
from mlagents_modelreg.trainers.torch_threads import TORCH_THREADS_VARIABLE
from mlagents_modelreg.trainers.update_backend import UPDATE_BACKENDS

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


#: glibc allocator settings the benchmarks compare, as environment variables of the trainer:
#: this package's (free heap pages released every 5 s), the mmap threshold fixed at 128 KiB
#: (what the plugin did before 2026-12-18), and glibc's own with nothing released.
ALLOCATOR_SETTINGS: dict[str, dict[str, str]] = {
    "release": {},
    "fixed": {"MALLOC_MMAP_THRESHOLD_": "131072", "MLAGENTS_MODELREG_RELEASE_MEMORY_S": "0"},
    "glibc": {"MLAGENTS_MODELREG_RELEASE_MEMORY_S": "0"},
}


def allocator_environment(setting: str) -> dict[str, str]:
    """This process's environment for a child that runs with `setting` and no other.

    The user's own glibc variables (MALLOC_*, GLIBC_TUNABLES) and release interval are left
    out, so that each setting is what its name says.
    """
    environment = {
        key: value
        for key, value in os.environ.items()
        if not key.startswith("MALLOC_")
        and key not in ("GLIBC_TUNABLES", "MLAGENTS_MODELREG_RELEASE_MEMORY_S")
    }
    environment.update(ALLOCATOR_SETTINGS[setting])
    return environment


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


def with_backend(backend: str) -> Callable[[dict[str, Any], dict[str, Any]], None]:
    """An edit that sets `update_backend` (the fast path or ML-Agents' update code)."""

    def edit(_settings: dict[str, Any], hyperparameters: dict[str, Any]) -> None:
        hyperparameters["update_backend"] = backend

    return edit


def add_speed_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of the speed benchmarks: update paths, torch threads, a transport row."""
    parser.add_argument(
        "--backends", nargs="+", choices=UPDATE_BACKENDS, default=list(UPDATE_BACKENDS)
    )
    parser.add_argument("--threads", nargs="+", type=int, default=[1], help="torch threads")
    parser.add_argument(
        "--ml-agents-transport",
        action="store_true",
        help="also the baseline with ML-Agents' own transport",
    )


def speed_variants(
    parser: argparse.ArgumentParser,
    args: argparse.Namespace,
    baseline: SpeedVariant,
    trainer: str,
    config_of: Callable[[str], str],
) -> list[SpeedVariant]:
    """The baseline (and with --ml-agents-transport, it again on ML-Agents' transport), then
    single and transfer of `trainer` on each --backends path and --threads count."""
    if any(threads < 1 for threads in args.threads):
        parser.error(f"--threads: expected positive integers, got {args.threads}")
    variants = [baseline]
    if args.ml_agents_transport:
        variants.append(
            dataclasses.replace(
                baseline,
                name=f"{baseline.name}, ML-Agents' transport",
                environment={FAST_TRANSPORT_VARIABLE: "0"},
            )
        )
    return variants + backend_variants(trainer, config_of, args.threads, args.backends)


def backend_variants(
    trainer: str, config_of: Callable[[str], str], threads: list[int], backends: list[str]
) -> list[SpeedVariant]:
    """Single and transfer of `trainer` on each update path and torch thread count.

    Args:
        trainer: The rows' trainer name (sac_modelreg, dqn_modelreg).
        config_of: The shipped config of a method ("single", "transfer").
        threads: MLAGENTS_MODELREG_TORCH_THREADS values.
        backends: `update_backend` values.
    """
    return [
        SpeedVariant(
            f"{trainer} {backend}, {count} thread(s): {method}",
            config_of(method),
            with_backend(backend),
            {TORCH_THREADS_VARIABLE: str(count)},
            transfer=method == "transfer",
        )
        for count in threads
        for backend in backends
        for method in ("single", "transfer")
    ]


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
    base_environment: dict[str, str] | None = None,
    extra: tuple[str, ...] = (),
) -> RunFigures:
    """Runs mlagents-learn in a child Python that reports its peak RSS; reads its timers.

    The child's environment is `base_environment` (default: this process's) with
    `environment` added.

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
    env = dict(os.environ if base_environment is None else base_environment)
    env.update(environment or {})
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


@dataclass(frozen=True)
class SpeedVariant:
    """One target run of a speed comparison.

    Attributes:
        name: Its row in the tables.
        config: The shipped config it starts from.
        edit: A further edit of each behaviour (after the run's budget), or None.
        environment: Extra environment variables of the run.
        transfer: Whether it loads the comparison's source (hyperparameters.transfer_from).
    """

    name: str
    config: str
    edit: Callable[[dict[str, Any], dict[str, Any]], None] | None = None
    environment: dict[str, str] | None = None
    transfer: bool = False


def _budget(settings: dict[str, Any], hyperparameters: dict[str, Any], steps: int) -> None:
    settings["max_steps"] = steps
    settings["summary_freq"] = steps
    settings["checkpoint_interval"] = 10 * steps
    hyperparameters["buffer_init_steps"] = min(
        hyperparameters.get("buffer_init_steps", 0), steps // 4
    )


def compare_speed(
    source: tuple[str, str],
    target_env: str,
    variants: list[SpeedVariant],
    steps: int,
    base_port: int,
) -> list[tuple[str, RunFigures]]:
    """Runs a short source, then each variant on the target, one at a time; their figures.

    The source's length (a quarter of ``steps``, at least 2000) does not change what a target
    step costs. Each run's replay warm-up is cut to a quarter of the run at most.

    Args:
        source: (config, launcher) of the source run.
        target_env: The targets' launcher.
        variants: The target runs, in the order of the tables.
        steps: Agent steps per target run.
        base_port: First port; each run gets its own ten.
    """
    rows: list[tuple[str, RunFigures]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        source_steps = max(2000, steps // 4)
        config = write_config(
            source[0], folder / "source.yaml", lambda s, h: _budget(s, h, source_steps)
        )
        run_mlagents_learn(config, source[1], "source", folder, base_port)
        for index, variant in enumerate(variants):

            def edit(settings, hyperparameters, variant=variant):
                _budget(settings, hyperparameters, steps)
                if variant.transfer:
                    hyperparameters["transfer_from"] = str(folder / "source")
                if variant.edit is not None:
                    variant.edit(settings, hyperparameters)

            config = write_config(variant.config, folder / f"{index}.yaml", edit)
            figures = run_mlagents_learn(
                config,
                target_env,
                f"target-{index}",
                folder,
                base_port + 10 * (index + 1),
                environment=variant.environment,
            )
            rows.append((variant.name, figures))
            print(f"{variant.name}: {figures}", flush=True)
    return rows


def print_speed_tables(
    target_env: str, rows: list[tuple[str, RunFigures]], ratio_header: str
) -> None:
    """Markdown tables of a comparison: cost per 10k steps against the first row, shares.

    ``ratio_header`` heads the column of the first row's time per step over each row's.

    The last lines are the regulariser's share of wall time: each row named "X transfer"
    against the row named "X single", and the update's share against time per update.
    """
    first_s = rows[0][1].advance_s / rows[0][1].steps
    print(
        # runs end on a trajectory's end: HalfCheetah's 1000-step episodes overshoot --steps
        f"\n| {target_env}, {rows[0][1].steps} steps | s per 10k steps | updates/s | peak RSS | "
        f"{ratio_header} |"
    )
    print("|---|---|---|---|---|")
    for name, figures in rows:
        per_step = figures.advance_s / figures.steps
        print(
            f"| {name} | {1e4 * per_step:.0f} | {figures.updates / figures.advance_s:.1f} | "
            f"{figures.peak_rss_bytes / 2**20:.0f} MiB | {first_s / per_step:.2f} |"
        )
    print(f"\n| share of advance, {target_env} | " + " | ".join(PROFILE_PARTS) + " |")
    print("|---|" + "---|" * len(PROFILE_PARTS))
    for name, figures in rows:
        cells = [f"{100 * figures.shares[part] / figures.advance_s:.0f}%" for part in PROFILE_PARTS]
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(
        "(communicator.exchange is inside env_step: the wait for the environment's reply; "
        "update is the optimizer's, sampling the replay draws and reward evaluation around it)"
    )
    per_step = {name: figures.advance_s / figures.steps for name, figures in rows}
    for name, single in per_step.items():
        if not name.endswith(" single"):
            continue
        group = name.removesuffix(" single")
        transfer = per_step.get(f"{group} transfer")
        if transfer is not None:
            print(
                f"regulariser's share of wall time, {group.rstrip(':, ')} "
                f"(transfer vs single): {100 * (transfer / single - 1):+.0f}%"
            )
    print(f"{platform.node()}: python {platform.python_version()}")

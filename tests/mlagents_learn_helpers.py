"""Running mlagents-learn in tests: configs, free ports, launchers."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from mlagents_modelreg.launchers.via_host import free_port

REPO = Path(__file__).resolve().parents[1]


def tiny_config(base: str, path: Path, *, max_steps: int = 1500, **hyperparameters: Any) -> Path:
    """A shipped config with a tiny budget and small networks, written to `path`."""
    config = yaml.safe_load((REPO / "trainer_configs" / base).read_text())
    for behavior in config["behaviors"].values():
        behavior["max_steps"] = max_steps
        behavior["summary_freq"] = 500
        behavior["checkpoint_interval"] = 1000
        behavior["network_settings"]["hidden_units"] = 16
        behavior["hyperparameters"].update({"batch_size": 32, "buffer_size": 5000})
        behavior["hyperparameters"].update(hyperparameters)
    path.write_text(yaml.safe_dump(config))
    return path


def launcher(path: Path, env_name: str, factory: str, *, areas: int = 12) -> Path:
    """An envs/-style launcher serving `factory` under `env_name`."""
    tests_dir = Path(__file__).resolve().parent
    path.write_text(
        "#!/bin/sh\n"
        f'PYTHONPATH="{REPO}:{tests_dir}${{PYTHONPATH:+:$PYTHONPATH}}" exec "{sys.executable}" '
        f'-m mlagents_modelreg.host {env_name} --factory {factory} --areas-per-build {areas} "$@"\n'
    )
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


def mlagents_learn_args(
    config: Path, env: Path, run_id: str, results: Path, *extra: str
) -> list[str]:
    """The mlagents-learn command line of a test run."""
    return [
        sys.executable,
        "-m",
        "mlagents.trainers.learn",
        str(config),
        f"--env={env}",
        f"--run-id={run_id}",
        f"--results-dir={results}",
        f"--base-port={free_port()}",
        "--no-graphics",
        "--timeout-wait=30",
        *extra,
    ]


def mlagents_learn(
    config: Path, env: Path, run_id: str, results: Path, *extra: str, timeout: float = 300
) -> subprocess.CompletedProcess:
    """Runs mlagents-learn to the end and returns its output."""
    return subprocess.run(
        mlagents_learn_args(config, env, run_id, results, *extra),
        capture_output=True,
        text=True,
        timeout=timeout,
        env=dict(os.environ, MLAGENTS_MODELREG_PYTHON=sys.executable),
        check=False,
    )


def start_mlagents_learn(args: list[str], log: Path) -> subprocess.Popen:
    """Starts mlagents-learn with `args` in the background, its output going to `log`."""
    return subprocess.Popen(
        args,
        stdout=open(log, "w"),
        stderr=subprocess.STDOUT,
        env=dict(os.environ, MLAGENTS_MODELREG_PYTHON=sys.executable),
        # As from a terminal: a test run started from a background shell would otherwise
        # pass SIGINT on ignored, and Ctrl-C tests would wait for nothing.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def wait_for(predicate: Callable[[], bool], timeout: float) -> bool:
    """Polls `predicate` every 0.5 s; whether it held within `timeout` seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.5)
    return False


def hunt_launcher(folder: Path) -> Path:
    """A launcher of the two-behaviour PettingZoo fixture `Hunt` (hunters and a prey).

    The launcher imports tests/fixtures: the caller puts tests/ on PYTHONPATH.
    """
    from mlagents_modelreg.launchers import make_launcher
    from mlagents_modelreg.launchers.spec import EnvSpec

    spec = EnvSpec(
        "fixtures.parallel_envs",
        kind="pettingzoo",
        kwargs={"length": 20, "hunter_dies": 10},
        copies=2,
    )
    launcher, _ = make_launcher.write_launcher("Hunt", spec, folder)
    return launcher

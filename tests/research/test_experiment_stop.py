"""`mlagents-modelreg experiment` stopped or killed: its runs save, and none outlives it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from mlagents_learn_helpers import free_port, wait_for

from mlagents_modelreg.research.run_folder import final_step

pytestmark = pytest.mark.e2e

GRID = """\
name: stopped
workers: 1
retries: 0
scenarios:
  3dball:
    methods: [single]
    seeds: [0]
    target_steps: 10000000
    report_at: [1000]
    summary_freq: 500
"""
RUN = "3DBallHard-single-s0"


def _processes_of(folder: Path) -> list[str]:
    """Process ids whose command line names `folder` (mlagents-learn, its worker, its host)."""
    found = subprocess.run(["pgrep", "-f", str(folder)], capture_output=True, text=True)
    return found.stdout.split()


def _start(tmp_path: Path, results: Path, port: int) -> tuple[subprocess.Popen, Path]:
    grid = tmp_path / "grid.yaml"
    grid.write_text(GRID)
    output = tmp_path / f"experiment-{len(list(tmp_path.glob('experiment-*')))}.txt"
    command = [sys.executable, "-m", "mlagents_modelreg.cli", "experiment", str(grid)]
    with open(output, "w") as log:  # the child keeps its own descriptor
        process = subprocess.Popen(
            [*command, "--results-dir", str(results), "--base-port", str(port)],
            stdout=log,
            stderr=subprocess.STDOUT,
            env=dict(os.environ, MLAGENTS_MODELREG_PYTHON=sys.executable),
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as from a tty
        )
    return process, output


def _wait_for_steps(results: Path, beyond: int = 0) -> None:
    log = results / "3dball" / "logs" / f"{RUN}.log"

    def trained() -> bool:
        text = log.read_text() if log.is_file() else ""
        return any(
            int(line.split("Step: ")[1].split(".")[0]) > beyond
            for line in text.splitlines()
            if "Step: " in line
        )

    assert wait_for(trained, 180), log.read_text()[-2000:] if log.is_file() else "no log"


def test_ctrl_c_or_sigkill_of_a_grid_saves_its_runs_and_leaves_no_process(tmp_path: Path) -> None:
    results = tmp_path / "results"
    run_dir = results / "3dball" / RUN
    port = free_port()

    # Ctrl-C: passed on, the run saves, one closing line says where and how to go on.
    grid, output = _start(tmp_path, results, port)
    try:
        _wait_for_steps(results)
        grid.send_signal(signal.SIGINT)
        assert grid.wait(timeout=180) == 130, output.read_text()[-3000:]
    finally:
        grid.kill()
    text = output.read_text()
    saved = final_step(run_dir, "3DBallHard")
    assert saved is not None and saved > 0
    closing = f"stopped by SIGINT (Ctrl-C): saved {RUN} at step {saved}; run the same command"
    last_line = text.rstrip().splitlines()[-1]
    assert last_line.startswith(f"mlagents-modelreg experiment: {closing}"), text[-3000:]
    assert "Traceback" not in text
    assert wait_for(lambda: not _processes_of(results), 15), _processes_of(results)

    # SIGKILL: the run resumed by the second invocation gets SIGTERM from Linux and saves.
    grid, output = _start(tmp_path, results, port)
    try:
        _wait_for_steps(results, beyond=saved + 1000)
        grid.send_signal(signal.SIGKILL)
        grid.wait(timeout=30)
    finally:
        grid.kill()
    assert wait_for(lambda: not _processes_of(results), 120), _processes_of(results)
    again = final_step(run_dir, "3DBallHard")
    assert again is not None and again > saved + 1000

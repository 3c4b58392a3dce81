"""runs: launching mlagents-learn runs, in parallel, stopped after N episodes."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import torch
import yaml
from mlagents_learn_helpers import free_port

from mlagents_modelreg.research import runs
from mlagents_modelreg.research.runs import (
    RunResult,
    RunSpec,
    first_free_port,
    port_reserved,
    run_parallel,
)
from mlagents_modelreg.trainers.episode_log import read_episode_returns

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
end_to_end = pytest.mark.e2e


@end_to_end
def test_parallel_runs_are_interrupted_after_the_requested_episodes(tmp_path: Path) -> None:
    specs = [
        RunSpec(
            "CartPole.yaml",
            "CartPoleV0",
            f"stopped-{seed}",
            max_steps=50000,
            seed=seed,
            summary_freq=1000,
            stop_after_episodes=15,
        )
        for seed in (0, 1)
    ]
    finished: list[RunResult] = []

    results = run_parallel(
        specs, results_dir=tmp_path, base_port=free_port(), on_done=finished.append
    )

    assert [result.spec for result in results] == specs
    assert sorted(r.spec.run_id for r in finished) == ["stopped-0", "stopped-1"]
    for result in results:
        assert result.returncode == 0, result.log_path.read_text()[-2000:]
        episodes = read_episode_returns(str(result.run_dir / "CartPoleV0"))
        # A random CartPole episode lasts about 20 steps: 15 episodes end far before
        # max_steps, and the interrupt comes within a second of the 15th.
        assert 15 <= len(episodes) < 500
        checkpoint = torch.load(result.run_dir / "CartPoleV0" / "checkpoint.pt", weights_only=True)
        assert "Policy" in checkpoint
        assert (result.run_dir / "CartPoleV0.onnx").is_file()


@end_to_end
def test_the_stop_works_in_a_process_that_ignores_ctrl_c(tmp_path: Path) -> None:
    """As under nohup or `&` in a script: children inherit SIGINT ignored."""
    spec = RunSpec(
        "CartPole.yaml",
        "CartPoleV0",
        "background",
        max_steps=50000,
        summary_freq=1000,
        stop_after_episodes=10,
    )
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        (result,) = run_parallel([spec], results_dir=tmp_path, base_port=free_port())
    finally:
        signal.signal(signal.SIGINT, previous)
    assert result.returncode == 0, result.log_path.read_text()[-2000:]
    episodes = read_episode_returns(str(result.run_dir / "CartPoleV0"))
    assert 10 <= len(episodes) < 500
    assert (result.run_dir / "CartPoleV0.onnx").is_file()


def test_a_port_in_use_is_skipped_and_a_free_one_kept() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as taken:
        taken.bind(("localhost", 0))
        taken.listen()
        port = taken.getsockname()[1]
        moved = first_free_port(port)
        assert moved > port
        assert first_free_port(moved) == moved
        with pytest.raises(RuntimeError, match=f"expected a free port in {port}-{port}, got none"):
            first_free_port(port, tries=1)


def _beside(port: int, found: int) -> bool:
    # Another program may hold the next port: the reservation moves past it, within the tries.
    return port < found < port + 10


def test_a_reserved_port_is_skipped_until_its_holder_lets_go(tmp_path: Path) -> None:
    """Two grids started in the same second chose the same port: the bind probe cannot see it."""
    port = free_port()
    with port_reserved(port, lock_dir=tmp_path) as first:
        assert first == port
        with port_reserved(port, lock_dir=tmp_path) as second:
            assert _beside(port, second)
        none_left = f"expected a free port in {port}-{port} that no other run of this package"
        with (
            pytest.raises(RuntimeError, match=none_left),
            port_reserved(port, tries=1, lock_dir=tmp_path),
        ):
            pass
    with port_reserved(port, lock_dir=tmp_path) as again:
        assert again == port
    with pytest.raises(ValueError), port_reserved(port, lock_dir=tmp_path):
        raise ValueError("the run failed")
    with port_reserved(port, lock_dir=tmp_path) as after_a_failure:
        assert after_a_failure == port


def test_a_run_that_lets_go_of_its_port_leaves_no_lock_file(tmp_path: Path) -> None:
    port = free_port()
    with port_reserved(port, lock_dir=tmp_path) as held:
        assert (tmp_path / f"{held}.lock").exists()
    with pytest.raises(ValueError), port_reserved(port, lock_dir=tmp_path):
        raise ValueError("the run failed")
    assert list(tmp_path.iterdir()) == []


def test_a_lock_on_a_file_removed_meanwhile_is_taken_again_on_the_new_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The holder removed the file between this run's open and its flock (and another run
    made a new one): the lock this run got guards a file no path names, so it must start
    again on the one the path names now."""
    path = tmp_path / "5005.lock"
    real_flock = runs.fcntl.flock
    calls: list[int] = []

    def flock_while_the_holder_lets_go(descriptor: int, operation: int) -> None:
        real_flock(descriptor, operation)
        calls.append(os.fstat(descriptor).st_ino)
        if len(calls) == 1:
            path.unlink()  # the holder's _let_go, after this run opened the file ...
            path.touch()  # ... and a third run's open, before this run's check

    monkeypatch.setattr(runs.fcntl, "flock", flock_while_the_holder_lets_go)
    lock = runs._lock_file(path)
    assert lock is not None
    try:
        assert len(calls) == 2 and calls[0] != calls[1]  # the first file was still open
        assert os.fstat(lock).st_ino == path.stat().st_ino == calls[1]
    finally:
        os.close(lock)


def test_letting_go_leaves_a_file_that_is_no_longer_this_runs(tmp_path: Path) -> None:
    """The folder was cleaned out under a running run and another run made a new lock file:
    the first run's release must not remove the second's."""
    port = free_port()
    path = tmp_path / f"{port}.lock"
    with port_reserved(port, lock_dir=tmp_path):
        path.unlink()
        path.touch()  # the other run's file
        other = path.stat().st_ino
    assert path.exists() and path.stat().st_ino == other


def test_a_port_held_by_another_process_is_skipped_and_freed_when_it_dies(tmp_path: Path) -> None:
    port = free_port()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\n"
            "from pathlib import Path\n"
            "from mlagents_modelreg.research.runs import port_reserved\n"
            f"with port_reserved({port}, lock_dir=Path({str(tmp_path)!r})) as p:\n"
            "    print(p, flush=True)\n"
            "    time.sleep(60)\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and int(holder.stdout.readline()) == port
        with port_reserved(port, lock_dir=tmp_path) as moved:
            assert _beside(port, moved)
    finally:
        holder.kill()
        holder.wait()
    with port_reserved(port, lock_dir=tmp_path) as freed:
        assert freed == port


def test_a_run_holds_its_port_while_mlagents_learn_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(runs, "PORT_LOCK_DIR", tmp_path / "locks")
    port = free_port()
    seen: list[int] = []

    def fake_run(spec: RunSpec, results_dir: Path, base_port: int, *_: object) -> RunResult:
        seen.append(base_port)
        taken = "no other run of this package holds"
        with pytest.raises(RuntimeError, match=taken), port_reserved(base_port, tries=1):
            pass
        return RunResult(spec, 0, 0.0, results_dir / spec.run_id, results_dir / "x.log")

    monkeypatch.setattr(runs, "_run_on_port", fake_run)
    spec = RunSpec("CartPole.yaml", "CartPoleV0", "held", max_steps=100)
    assert runs.run(spec, results_dir=tmp_path, base_port=port).returncode == 0
    assert seen == [port]
    with port_reserved(port) as free_again:
        assert free_again == port


def test_a_lock_folder_that_is_a_link_is_refused(tmp_path: Path) -> None:
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "locks").symlink_to(tmp_path / "elsewhere")
    with (
        pytest.raises(RuntimeError, match=r"expected a folder of this user at .*locks, got a link"),
        port_reserved(free_port(), lock_dir=tmp_path / "locks"),
    ):
        pass


@end_to_end
def test_a_run_beside_another_on_its_port_moves_over(tmp_path: Path) -> None:
    """Two experiments on one machine used to fail each other's runs (worker in use)."""
    spec = RunSpec("CartPole.yaml", "CartPoleV0", "beside", max_steps=50000, stop_after_episodes=5)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as taken:
        taken.bind(("localhost", 0))
        taken.listen()
        port = taken.getsockname()[1]
        (result,) = run_parallel([spec], results_dir=tmp_path, base_port=port)
    assert result.returncode == 0, result.log_path.read_text()[-2000:]
    used = yaml.safe_load((result.run_dir / "configuration.yaml").read_text())
    assert used["env_settings"]["base_port"] > port


#: A stand-in for mlagents-learn: makes its run folder, and on SIGTERM saves as the real one
#: does (training_status.json with the final step) and exits 0.
_FAKE_LEARN = """
import json, signal, sys, time
from pathlib import Path
options = dict(a[2:].split("=", 1) for a in sys.argv[1:] if "=" in a)
run = Path(options["results-dir"]) / options["run-id"]
(run / "run_logs").mkdir(parents=True, exist_ok=True)
def save(signum, frame):
    status = {"CartPoleV0": {"final_checkpoint": {"steps": 4200}}}
    (run / "run_logs" / "training_status.json").write_text(json.dumps(status))
    sys.exit(0)
signal.signal(signal.SIGTERM, save)
(run / "started").write_text("")
time.sleep(600)
"""


def test_a_stop_asks_the_running_runs_to_save_and_starts_no_other(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mlagents_learn_helpers import wait_for

    from mlagents_modelreg.research.experiment import stopped_line
    from mlagents_modelreg.runtime import children
    from mlagents_modelreg.runtime.children import RunsStoppedError

    monkeypatch.setattr(runs, "mlagents_learn_command", lambda: [sys.executable, "-c", _FAKE_LEARN])
    specs = [RunSpec("CartPole.yaml", "CartPoleV0", f"run-{i}", max_steps=100) for i in range(3)]

    def stop_once_two_run() -> None:
        both = [tmp_path / f"run-{i}" / "started" for i in (0, 1)]
        assert wait_for(lambda: all(p.exists() for p in both), 60)
        children.stop("SIGTERM")

    stopper = threading.Thread(target=stop_once_two_run)
    stopper.start()
    try:
        with pytest.raises(RunsStoppedError) as stopped:
            run_parallel(specs, results_dir=tmp_path, base_port=free_port(), workers=2)
    finally:
        stopper.join()
        children.reset()
    results = sorted(stopped.value.results, key=lambda r: r.spec.run_id)
    assert [(r.spec.run_id, r.returncode) for r in results] == [("run-0", 0), ("run-1", 0)]
    assert not (tmp_path / "run-2").exists()
    line = stopped_line(stopped.value)
    assert line.startswith("stopped by SIGTERM: saved run-0 at step 4200, run-1 at step 4200;")
    assert "run the same command again" in line


def test_a_run_another_live_process_holds_is_not_started_and_nothing_of_it_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from test_folder_lock import _holder_process

    from mlagents_modelreg.runtime.folder_lock import RUN_LOCK

    started: list[object] = []
    monkeypatch.setattr(runs, "_run_on_port", lambda *args: started.append(args))
    (tmp_path / "orphan").mkdir()
    log = tmp_path / "logs" / "orphan.log"
    log.parent.mkdir()
    log.write_text("the orphan's own log\n")
    holder = _holder_process(tmp_path / "orphan", RUN_LOCK)
    try:
        spec = RunSpec("CartPole.yaml", "CartPoleV0", "orphan", max_steps=100)
        result = runs.run(spec, results_dir=tmp_path, base_port=free_port())
    finally:
        holder.kill()
        holder.wait()
    assert result.returncode == runs.HELD
    assert result.note is not None and f"pid {holder.pid} on host" in result.note
    assert started == []
    assert log.read_text() == "the orphan's own log\n"
    assert not (tmp_path / "configs").exists()

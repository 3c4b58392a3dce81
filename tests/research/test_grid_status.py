"""`mlagents-modelreg experiment --status`: each run's state read from a results folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_experiment import GOOD as GRID

from mlagents_modelreg import cli
from mlagents_modelreg.research.experiment import GridError, load_grid
from mlagents_modelreg.research.grid_status import RunState, format_status, grid_status
from mlagents_modelreg.research.runs import RunSpec, not_started


def _episodes(run_dir: Path, behavior: str, rows: list[tuple[int, float]]) -> None:
    (run_dir / behavior).mkdir(parents=True, exist_ok=True)
    lines = ["step,return"] + [f"{step},{value}" for step, value in rows]
    (run_dir / behavior / "episodes.csv").write_text("\n".join(lines) + "\n")


def _status_file(run_dir: Path, behavior: str, **entry: object) -> None:
    (run_dir / "run_logs").mkdir(parents=True, exist_ok=True)
    (run_dir / "run_logs" / "training_status.json").write_text(json.dumps({behavior: entry}))


def _finished(run_dir: Path, behavior: str, steps: int) -> None:
    _episodes(run_dir, behavior, [(steps, 50.0)])
    (run_dir / f"{behavior}.onnx").write_bytes(b"")
    _status_file(run_dir, behavior, final_checkpoint={"steps": steps})


@pytest.fixture
def folders(tmp_path: Path) -> tuple[Path, Path, Path]:
    grid_file = tmp_path / "grid.yaml"
    grid_file.write_text(GRID)
    results, keep = tmp_path / "results", tmp_path / "kept"
    scenario = results / "3dball"
    _finished(scenario / "3DBall-source-s0", "3DBall", 1000)
    _finished(keep / "3dball" / "3DBall-source-s1", "3DBall", 1000)  # kept only
    started = scenario / "3DBallHard-transfer-s0"
    _episodes(started, "3DBallHard", [(100 * i, float(i)) for i in range(1, 13)])
    (started / "3DBallHard" / "checkpoint.pt").write_bytes(b"")
    (started / "3DBallHard" / "3DBallHard-1100.pt").write_bytes(b"")
    (started / "3DBallHard" / "3DBallHard-600.pt").write_bytes(b"")
    # Written at an earlier exit: older than the checkpoints since.
    _status_file(started, "3DBallHard", checkpoints=[{"steps": 600}])
    _episodes(scenario / "3DBallHard-single-s0", "3DBallHard", [(300, -1.0)])
    (results / "failed.txt").write_text("\n3DBallHard-single-s0\tsome.log\n  \n")
    return grid_file, results, keep


def test_each_state_is_read_from_the_folder(folders: tuple[Path, Path, Path]) -> None:
    grid_file, results, keep = folders
    statuses = {s.spec.run_id: s for s in grid_status(load_grid(grid_file), results, keep)}
    assert {run_id: s.state for run_id, s in statuses.items()} == {
        "3DBall-source-s0": RunState.FINISHED,
        "3DBall-source-s1": RunState.KEPT,
        "3DBallHard-transfer-s0": RunState.STARTED,
        "3DBallHard-single-s0": RunState.FAILED,
        "3DBallHard-transfer-s1": RunState.NOT_STARTED,
        "3DBallHard-single-s1": RunState.NOT_STARTED,
    }
    started = statuses["3DBallHard-transfer-s0"]
    # The last 10 of 12 episodes: returns 3..12, mean 7.5; last logged step 1200.
    assert (started.steps, started.episodes, started.last_mean) == (1200, 12, 7.5)
    assert started.has_checkpoint and started.checkpoint_step == 1100
    assert started.idle_seconds is not None and started.idle_seconds < 600
    assert not statuses["3DBallHard-single-s0"].has_checkpoint
    assert statuses["3DBall-source-s1"].last_mean == 50.0  # read from the kept copy
    assert not statuses["3DBall-source-s0"].kept


def test_the_printed_lines_say_where_each_run_stands(folders: tuple[Path, Path, Path]) -> None:
    grid_file, results, keep = folders
    text = format_status(grid_status(load_grid(grid_file), results, keep), results)
    assert "3DBall-source-s0: finished; 1000 of 1000 steps; mean return of the last 1" in text
    assert "3DBallHard-transfer-s0: started, not finished (running, or stopped); 1200 of" in text
    assert "resumes from its checkpoint at step 1100; mean return of the last 10 episodes 7.5" in (
        text
    )
    assert "3DBallHard-single-s0: failed (in failed.txt); 300 of 2000 steps; last written" in text
    assert "no checkpoint yet: starts again from zero" in text
    # Its source is kept (finished): nothing to wait for.
    assert "3DBallHard-transfer-s1: not started\n" in text
    assert text.splitlines()[-1] == (
        "2 of 6 runs finished (1 of them only kept), 1 started and not finished, 1 failed,"
        " 2 not started"
    )


def test_a_target_whose_source_failed_is_listed_as_not_started(tmp_path: Path) -> None:
    """failed.txt lists such a target too, but it never ran: "failed" would send one to its log."""
    grid_file = tmp_path / "grid.yaml"
    grid_file.write_text(GRID)
    results = tmp_path / "results"
    scenario = results / "3dball"
    _episodes(scenario / "3DBall-source-s0", "3DBall", [(300, -1.0)])
    source = RunSpec("3DBall.yaml", "3DBall", "3DBall-source-s0", max_steps=1000)
    target = RunSpec("3DBallHard_transfer.yaml", "3DBallHard", "3DBallHard-transfer-s0", 2000)
    not_started(target, source, scenario)
    results.joinpath("failed.txt").write_text(
        "3DBall-source-s0\ta.log\n3DBallHard-transfer-s0\tb.log\n"
    )
    statuses = grid_status(load_grid(grid_file), results)
    states = {s.spec.run_id: s.state for s in statuses}
    assert states["3DBall-source-s0"] is RunState.FAILED
    assert states["3DBallHard-transfer-s0"] is RunState.NOT_STARTED
    text = format_status(statuses, results)
    assert "3DBallHard-transfer-s0: not started; waits for 3DBall-source-s0, which failed" in text
    # The source run again (--only) and finished: the target stays in failed.txt, not started.
    _finished(scenario / "3DBall-source-s0", "3DBall", 1000)
    results.joinpath("failed.txt").write_text("3DBallHard-transfer-s0\tb.log\n")
    states = {s.spec.run_id: s.state for s in grid_status(load_grid(grid_file), results)}
    assert states["3DBall-source-s0"] is RunState.FINISHED
    assert states["3DBallHard-transfer-s0"] is RunState.NOT_STARTED
    # A run that did start and failed is failed, whatever its log ends with.
    (scenario / "3DBallHard-transfer-s0").mkdir()
    states = {s.spec.run_id: s.state for s in grid_status(load_grid(grid_file), results)}
    assert states["3DBallHard-transfer-s0"] is RunState.FAILED


def test_a_checkpoint_without_a_status_file_still_counts(tmp_path: Path) -> None:
    grid_file = tmp_path / "grid.yaml"
    grid_file.write_text(GRID)
    behavior = tmp_path / "results" / "3dball" / "3DBall-source-s0" / "3DBall"
    behavior.mkdir(parents=True)
    (behavior / "checkpoint.pt").write_bytes(b"")  # a kill left no training_status.json
    statuses = grid_status(load_grid(grid_file), tmp_path / "results")
    status = next(s for s in statuses if s.spec.run_id == "3DBall-source-s0")
    assert status.state is RunState.STARTED and status.has_checkpoint
    assert status.checkpoint_step is None  # no <behaviour>-<step>.pt names its step
    assert "0 of 1000 steps; last written " in format_status([status], tmp_path)
    assert "ago; resumes from its checkpoint; " not in format_status([status], tmp_path)
    assert format_status([status], tmp_path).splitlines()[1].endswith("resumes from its checkpoint")
    target = next(s for s in statuses if s.spec.run_id == "3DBallHard-transfer-s0")
    assert "waits for 3DBall-source-s0" in format_status([target], tmp_path)


def test_a_kept_copy_counts_only_where_the_run_folder_is_missing_and_at_the_budget(
    folders: tuple[Path, Path, Path],
) -> None:
    grid_file, results, keep = folders
    # Kept short of this grid's budget: not finished.
    _finished(keep / "3dball" / "3DBallHard-single-s1", "3DBallHard", 1500)
    # Kept, but a run folder of its own is here: the grid goes on with the one here.
    _finished(keep / "3dball" / "3DBallHard-transfer-s0", "3DBallHard", 2000)
    statuses = {s.spec.run_id: s for s in grid_status(load_grid(grid_file), results, keep)}
    assert statuses["3DBallHard-single-s1"].state is RunState.NOT_STARTED
    assert statuses["3DBallHard-transfer-s0"].state is RunState.STARTED
    text = format_status(list(statuses.values()), results, keep)
    assert "a kept copy exists, but the run here goes on" in text
    _finished(results / "3dball" / "3DBallHard-transfer-s1", "3DBallHard", 2000)
    keep_run_status = grid_status(load_grid(grid_file), results, keep)
    (finished_here,) = [s for s in keep_run_status if s.spec.run_id == "3DBallHard-transfer-s1"]
    assert finished_here.state is RunState.FINISHED and not finished_here.kept
    assert "3DBall-source-s0: finished; 1000 of 1000 steps" in text


def test_runs_that_stop_after_episodes_count_episodes(tmp_path: Path) -> None:
    grid_file = tmp_path / "grid.yaml"
    grid_file.write_text(
        "name: pixels\nscenarios:\n  cartpole:\n    methods: [single]\n    seeds: [0]\n"
        "    report_at: [50, 100]\n"
    )
    grid = load_grid(grid_file)
    run_dir = tmp_path / "r" / "cartpole" / "CartPolePixelsV0-single-s0"
    _episodes(run_dir, "CartPolePixelsV0", [(200 * i, 1.0) for i in range(1, 6)])
    (single,) = grid_status(grid, tmp_path / "r")
    assert single.spec.stop_after_episodes == 100
    assert "CartPolePixelsV0-single-s0: started, not finished (running, or stopped); 5 of 100" in (
        format_status([single], tmp_path / "r")
    )


def test_missing_folders_are_said(tmp_path: Path) -> None:
    grid_file = tmp_path / "grid.yaml"
    grid_file.write_text(GRID)
    results, keep = tmp_path / "typo", tmp_path / "nokept"
    text = format_status(grid_status(load_grid(grid_file), results, keep), results, keep)
    assert text.startswith(f"(no results folder {results}: nothing has run there)\n")
    assert f"(no kept runs folder {keep}: nothing is kept there)" in text
    assert text.endswith(
        "0 of 6 runs finished (0 of them only kept), 0 started and not"
        " finished, 0 failed, 6 not started"
    )


def test_a_folder_of_another_grid_is_refused(folders: tuple[Path, Path, Path]) -> None:
    grid_file, results, _ = folders
    (results / "grid.yaml").write_text("name: other\n")
    with pytest.raises(GridError, match="holds the runs of grid 'other', not 'small'"):
        grid_status(load_grid(grid_file), results)


def test_the_command_prints_the_status_and_starts_nothing(
    folders: tuple[Path, Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    grid_file, results, keep = folders

    def files() -> list[tuple[Path, int, int]]:
        return sorted(
            (p.relative_to(tmp), p.stat().st_mtime_ns, p.stat().st_size)
            for tmp in (results, keep)
            for p in tmp.rglob("*")
        )

    before = files()
    argv = ["experiment", str(grid_file), "--results-dir", str(results), "--keep-runs", str(keep)]
    assert cli.main([*argv, "--status"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"3dball ({results / '3dball'}):")
    assert "2 of 6 runs finished" in out
    assert files() == before
    assert cli.main([*argv, "--status", "--only", "3DBallHard-*-s0"]) == 0
    only = capsys.readouterr().out
    assert "3DBallHard-transfer-s0:" in only and "3DBall-source-s0:" not in only
    assert only.splitlines()[-1].startswith("0 of 2 runs finished")
    assert cli.main([*argv, "--status", "--only", "nothing-*"]) == 1
    assert "--only: expected patterns matching run ids" in capsys.readouterr().err


def test_a_run_and_a_grid_held_by_live_processes_are_named_with_their_pids(
    folders: tuple[Path, Path, Path],
) -> None:
    from test_folder_lock import _holder_process

    from mlagents_modelreg.runtime.folder_lock import GRID_LOCK, RUN_LOCK

    grid_file, results, _ = folders
    run = _holder_process(results / "3dball" / "3DBallHard-transfer-s0", RUN_LOCK)
    grid = _holder_process(results, GRID_LOCK)
    try:
        statuses = grid_status(load_grid(grid_file), results)
        text = format_status(statuses, results)
    finally:
        for process in (run, grid):
            process.kill()
            process.wait()
    (line,) = [line for line in text.splitlines() if "3DBallHard-transfer-s0:" in line]
    assert f"training now: pid {run.pid} on host " in line
    assert f"(running now: the grid is run by pid {grid.pid} on host " in text
    assert "training now" not in text.replace(line, "")  # the other runs have no holder

"""The per-episode log: episodes.csv written by the trainers, read by runs and reports."""

from __future__ import annotations

from mlagents_modelreg.trainers.episode_log import EpisodeLog, read_episode_returns


def test_episode_log_starts_anew_unless_resumed(tmp_path) -> None:
    EpisodeLog(str(tmp_path), resume=False).record(10, 1.5)
    EpisodeLog(str(tmp_path), resume=True).record(20, 2.5)
    assert read_episode_returns(str(tmp_path)) == [1.5, 2.5]
    EpisodeLog(str(tmp_path), resume=False).record(5, 9.0)
    assert read_episode_returns(str(tmp_path)) == [9.0]


def test_episode_returns_of_the_last_run_in_an_old_file(tmp_path) -> None:
    (tmp_path / "episodes.csv").write_text("step,return\n10,1\n20,2\n5,7\n9,8\n")
    assert read_episode_returns(str(tmp_path)) == [7.0, 8.0]


def test_reading_runs_and_reports_needs_no_mlagents_trainers() -> None:
    import subprocess
    import sys

    code = (
        "import sys, mlagents_modelreg.trainers.episode_log, mlagents_modelreg.research.runs, "
        "mlagents_modelreg.research.report; "
        "sys.exit(any(m.startswith('mlagents.') for m in sys.modules))"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_a_run_resumed_after_a_kill_forgets_the_episodes_after_its_checkpoint(tmp_path) -> None:
    killed = EpisodeLog(str(tmp_path), resume=False)
    for step in range(1000, 36000, 1000):  # killed at 35000, last checkpoint at 20000
        killed.record(step, step / 1000)
    resumed = EpisodeLog(str(tmp_path), resume=True)
    assert resumed.forget_after(20000) == 15
    for step in range(21000, 23000, 1000):
        resumed.record(step, -step / 1000)
    assert read_episode_returns(str(tmp_path)) == [
        *(float(n) for n in range(1, 21)),
        -21.0,
        -22.0,
    ]
    # A run that saved at its stop has nothing after its checkpoint.
    assert EpisodeLog(str(tmp_path), resume=True).forget_after(22000) == 0
    assert (tmp_path / "episodes.csv").read_text().startswith("step,return\n1000,1\n")


def test_a_row_cut_off_by_a_kill_is_left_out_and_dropped_on_resume(tmp_path) -> None:
    (tmp_path / "episodes.csv").write_text("step,return\n1000,1\n2000,2\n3")
    assert read_episode_returns(str(tmp_path)) == [1.0, 2.0]
    resumed = EpisodeLog(str(tmp_path), resume=True)
    assert resumed.forget_after(2000) == 1
    resumed.record(3000, 3.0)
    assert read_episode_returns(str(tmp_path)) == [1.0, 2.0, 3.0]


def test_an_open_log_is_not_rewritten(tmp_path) -> None:
    log = EpisodeLog(str(tmp_path), resume=False)
    log.record(1000, 1.0)
    log.record(2000, 2.0)
    assert log.forget_after(1000) == 0  # a second add_policy in the middle of a run
    log.record(3000, 3.0)
    assert read_episode_returns(str(tmp_path)) == [1.0, 2.0, 3.0]

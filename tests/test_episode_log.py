"""The per-episode log: episodes.csv written by the trainers, read by runs and reports."""

from __future__ import annotations

from mlagents_modelreg.episode_log import EpisodeLog, read_episode_returns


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
        "import sys, mlagents_modelreg.episode_log, mlagents_modelreg.runs, "
        "mlagents_modelreg.report; "
        "sys.exit(any(m.startswith('mlagents.') for m in sys.modules))"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0

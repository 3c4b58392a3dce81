"""The small shared pieces of the trainers."""

from __future__ import annotations

import pytest
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.settings import NetworkSettings

from mlagents_modelreg.trainer_support import EpisodeLog, read_episode_returns, refuse_memory


def test_episode_log_starts_anew_unless_resumed(tmp_path) -> None:
    EpisodeLog(str(tmp_path), resume=False).record(10, 1.5)
    EpisodeLog(str(tmp_path), resume=True).record(20, 2.5)
    assert read_episode_returns(str(tmp_path)) == [1.5, 2.5]
    EpisodeLog(str(tmp_path), resume=False).record(5, 9.0)
    assert read_episode_returns(str(tmp_path)) == [9.0]


def test_recurrent_network_settings_are_refused() -> None:
    settings = NetworkSettings(memory=NetworkSettings.MemorySettings())
    with pytest.raises(UnityTrainerException, match="sets network_settings.memory"):
        refuse_memory("sac_modelreg", "3DBall", settings)


def test_episode_returns_of_the_last_run_in_an_old_file(tmp_path) -> None:
    (tmp_path / "episodes.csv").write_text("step,return\n10,1\n20,2\n5,7\n9,8\n")
    assert read_episode_returns(str(tmp_path)) == [7.0, 8.0]

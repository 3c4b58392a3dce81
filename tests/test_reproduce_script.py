"""scripts/reproduce.py: what counts as a finished run, and the committed curve files."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from mlagents_modelreg.runs import REPO_ROOT, RunSpec

_SPEC = importlib.util.spec_from_file_location("reproduce", REPO_ROOT / "scripts" / "reproduce.py")
assert _SPEC is not None and _SPEC.loader is not None
reproduce = importlib.util.module_from_spec(_SPEC)
sys.modules["reproduce"] = reproduce  # its dataclasses look their module up
_SPEC.loader.exec_module(reproduce)

RUN = RunSpec("3DBallHard_single.yaml", "3DBallHard", "3DBallHard-single-s0", 300000)


def test_a_run_is_finished_once_its_final_onnx_exists(tmp_path: Path) -> None:
    behaviour = tmp_path / RUN.run_id / RUN.env
    behaviour.mkdir(parents=True)
    (behaviour / "checkpoint.pt").write_bytes(b"interrupted runs have only checkpoints")
    assert not reproduce._finished(tmp_path, RUN)
    (tmp_path / RUN.run_id / "3DBallHard.onnx").write_bytes(b"onnx")
    assert reproduce._finished(tmp_path, RUN)


def test_a_committed_curve_counts_as_recorded_and_reads_back(tmp_path: Path) -> None:
    curves = tmp_path / "curves"
    assert not reproduce._recorded(tmp_path, curves, RUN)
    path = reproduce._curve_path(curves, RUN)
    reproduce._write_curve(path, [12000, 24000], [0.5, 99.75], "steps")
    assert reproduce._recorded(tmp_path, curves, RUN)
    assert path.read_text().splitlines()[0] == "steps,return"
    assert reproduce._read_curve_file(path) == ([12000, 24000], [0.5, 99.75])
    assert reproduce._curve_path(None, RUN) is None


@pytest.mark.parametrize(
    ("xs", "ys", "x", "by_episode", "expected"),
    [
        ([10, 20, 30], [1.0, 2.0, 3.0], 25, False, 2.0),  # last summary at or before x
        (list(range(1, 21)), [float(i) for i in range(1, 21)], 20, True, 15.5),  # 10 episodes
    ],
)
def test_value_at(xs: list, ys: list, x: int, by_episode: bool, expected: float) -> None:
    assert reproduce._value_at(xs, ys, x, by_episode) == pytest.approx(expected)


def test_episode_bins_are_means_of_ten_consecutive_episodes() -> None:
    episodes = list(range(1, 26))
    returns = [float(e) for e in episodes]
    ends, means = reproduce._binned(episodes, returns)
    assert ends == [10, 20]  # episodes 21-25 make no full bin
    assert means == [5.5, 15.5]


def test_exponential_smoothing_starts_at_the_first_value() -> None:
    assert reproduce._smoothed([10.0, 0.0, 0.0], weight=0.5) == [10.0, 5.0, 2.5]
    assert reproduce._smoothed([]) == []

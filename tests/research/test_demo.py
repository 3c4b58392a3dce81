"""The demo's report: thresholds, the comparison table, the plot and progress lines."""

from __future__ import annotations

from pathlib import Path

import pytest

from mlagents_modelreg.research import demo
from mlagents_modelreg.research.curves import Curve
from mlagents_modelreg.research.runs import RunSpec, _new_summaries

TRANSFER = Curve(steps=(10, 20, 30, 40), values=(5.0, 60.0, 90.0, 100.0))
SINGLE = Curve(steps=(10, 20, 30, 40), values=(1.0, 2.0, 30.0, 55.0))


def test_steps_to_reach_is_the_first_summary_at_the_threshold() -> None:
    assert demo.steps_to_reach(TRANSFER, 50.0) == 20
    assert demo.steps_to_reach(SINGLE, 50.0) == 40
    assert demo.steps_to_reach(SINGLE, 99.0) is None


def test_comparison_table_has_returns_at_steps_and_steps_to_threshold() -> None:
    table = demo.comparison_table({"transfer": TRANSFER, "single": SINGLE}, [20, 40], 80.0)
    lines = table.splitlines()
    assert lines[0].split() == ["method", "@0k", "@0k", "steps", "to", "80"]
    assert lines[1].split() == ["transfer", "60.0", "100.0", "30"]
    assert lines[2].split() == ["single", "2.0", "55.0", "not", "reached"]


def test_plot_writes_a_png(tmp_path: Path) -> None:
    path = demo.plot_curves(TRANSFER, {"transfer": TRANSFER, "single": SINGLE}, tmp_path / "c.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_progress_line_estimates_time_left(capsys: pytest.CaptureFixture[str]) -> None:
    spec = RunSpec("3DBall.yaml", "3DBall", "demo-run", 1000)
    progress = demo.Progress({"demo-run": 1000})
    progress.started["demo-run"] -= 60.0  # one minute for the first 250 steps
    progress(spec, 250, 12.5)
    line = capsys.readouterr().out
    assert "step     250/1000" in line and "return   12.5" in line
    assert "~ 3.0 min left" in line


def test_summary_lines_are_read_from_the_log_once(tmp_path: Path) -> None:
    log = tmp_path / "run.log"
    log.write_text(
        "[INFO] 3DBall. Step: 6000. Time Elapsed: 20.1 s. Mean Reward: 1.234. Std of Reward\n"
        "[INFO] Exported x.onnx\n"
        "[INFO] 3DBall. Step: 12000. Time Elapsed: 40.2 s. Mean Reward: -0.5. Std"
    )
    found, offset = _new_summaries(log, 0)
    assert found == [(6000, 1.234)]  # the unfinished last line waits for its newline
    with log.open("a") as handle:
        handle.write(" of Reward: 0.1. Training.\n")
    found, _ = _new_summaries(log, offset)
    assert found == [(12000, -0.5)]


def test_the_reuse_target_reads_the_pairs_and_single_does_not(tmp_path: Path) -> None:
    pairs = tmp_path / "demo-3DBall-source" / demo.ALIGNMENT_FILE
    reuse = demo._target_spec("time_aligned_reuse", 1000, 0, pairs)
    single = demo._target_spec("single", 1000, 0, pairs)
    assert reuse.config == "3DBallHard_time_aligned_reuse.yaml"
    assert reuse.transfer_from == demo.SOURCE_ID
    assert reuse.overrides == {"alignment_data": str(pairs.resolve())}
    assert single.overrides is None

"""`mlagents-modelreg report`: grouping by seed suffix, statistics with known answers, outputs."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from torch.utils.tensorboard import SummaryWriter

from mlagents_modelreg import cli
from mlagents_modelreg.research.report import (
    ReportOptionError,
    RunCurve,
    discover,
    mean_over_first,
    report,
    split_run_id,
    steps_to,
    summarize,
    value_at,
)


@pytest.mark.parametrize(
    ("run_id", "expected"),
    [
        ("3DBallHard-transfer-s3", ("3DBallHard-transfer", 3)),
        ("my_run_seed12", ("my_run", 12)),
        ("3DBallHard-transferdetached-s0", ("3DBallHard-transferdetached", 0)),
        ("CartPole-source", ("CartPole-source", None)),
    ],
)
def test_run_ids_split_into_group_and_seed(run_id: str, expected) -> None:
    assert split_run_id(run_id) == expected


def _episodes(results: Path, run_id: str, returns: list[float]) -> None:
    behavior = results / run_id / "CartPolePixelsV0"
    behavior.mkdir(parents=True)
    rows = ["step,return"] + [f"{10 * (i + 1)},{r}" for i, r in enumerate(returns)]
    (behavior / "episodes.csv").write_text("\n".join(rows) + "\n")


def _steps(results: Path, run_id: str, points: list[tuple[int, float]]) -> None:
    behavior = results / run_id / "3DBallHard"
    behavior.mkdir(parents=True)
    writer = SummaryWriter(str(behavior))
    for step, value in points:
        writer.add_scalar("Environment/Cumulative Reward", value, step)
    writer.close()


def test_per_episode_statistics_have_the_known_answers(tmp_path: Path) -> None:
    for seed in range(3):
        _episodes(tmp_path, f"Env-transfer-s{seed}", [float(10 + seed)] * 20)
        _episodes(tmp_path, f"Env-single-s{seed}", [float(seed)] * 10 + [5.0] * 10)
    curves = discover(tmp_path, by_episode=True)
    assert {c.group for c in curves} == {"Env-transfer", "Env-single"}
    summary = summarize(curves, [10, 20], by_episode=True, threshold=8.0)
    # transfer: 10, 11, 12 -> mean 11; single at 10: 0, 1, 2 -> mean 1, at 20: 5.
    assert "| Env-transfer | 3 | 11.0 [" in summary
    assert "| Env-single | 3 | 1.0 [-1.5, 3.5] | 5.0 [5.0, 5.0] | 3.0 [1.8, 4.2] | n/a |" in summary
    # Every transfer seed above every single seed: the smallest p of 3 against 3 is 1/20, so
    # the cell says the test could not go lower (at 20 episodes the single seeds tie, and the
    # tie-corrected test can: 0.032, unmarked).
    assert "| Env-transfer | 0.050 (>= 0.050) | 0.032 | 0.050 (>= 0.050) |" in summary
    # Ratios of means to single's: 11 / 1, 11 / 5, 11 / 3 (mean over training).
    ratios = summary.split("Ratio of the group's mean to Env-single's mean")[1]
    assert "| Env-transfer | 11.00 | 2.20 | 3.67 |" in ratios
    # transfer reaches 8 at its first full 10-episode window; single never does.
    transfer = next(c for c in curves if c.group == "Env-transfer")
    single = next(c for c in curves if c.group == "Env-single")
    assert steps_to(transfer, 8.0, by_episode=True) == 10.0
    assert math.isnan(steps_to(single, 8.0, by_episode=True))


def test_step_curves_come_from_tensorboard_and_the_outputs_are_written(tmp_path: Path) -> None:
    results = tmp_path / "results"
    for seed in range(2):
        _steps(results, f"3DBallHard-single-s{seed}", [(1000, 1.0), (2000, 2.0 + seed)])
        _steps(results, f"3DBallHard-transfer-s{seed}", [(1000, 5.0), (2000, 9.0)])
    paths = report(results, tmp_path / "out", [1500, 2000], threshold=4.0)
    assert [p.name for p in paths] == ["curves.csv", "summary.md", "curves.png"]
    assert all(p.stat().st_size > 0 for p in paths)
    summary = paths[1].read_text()
    assert "| 3DBallHard-single | 2 | 1.0 [1.0, 1.0] | 2.5 [" in summary
    assert "| 3DBallHard-transfer | 2 | 5.0 [5.0, 5.0] | 9.0 [9.0, 9.0] |" in summary
    rows = paths[0].read_text().splitlines()
    assert rows[0] == "group,seed,run_id,step,return" and len(rows) == 1 + 8


def test_one_seed_gets_no_interval_and_a_ratio_needs_a_positive_baseline(
    tmp_path: Path,
) -> None:
    _steps(tmp_path, "3DBallHard-single-s0", [(1000, -2.0), (2000, 4.0)])
    _steps(tmp_path, "3DBallHard-transfer-s0", [(1000, 1.0), (2000, 6.0)])
    summary = summarize(discover(tmp_path), [1000, 2000])
    assert "| 3DBallHard-transfer | 1 | 1.0 (1 seed) | 6.0 (1 seed) |" in summary
    assert "[1.0, 1.0]" not in summary
    ratios = summary.split("Ratio of the group's mean")[1]
    assert "| 3DBallHard-transfer | n/a | 1.50 |" in ratios
    tests = summary.split("Mann-Whitney")[1].split("Ratio")[0]
    assert "| 3DBallHard-transfer | 0.500 (>= 0.500) | 0.500 (>= 0.500) |" in tests


def test_a_run_that_ended_early_has_no_value_past_its_end(tmp_path: Path) -> None:
    # single-s1 is still going at 2000 steps: no value at 4000, no mean over training, and
    # the ratios use single-s0 alone where s1 has no value.
    _steps(tmp_path, "3DBallHard-single-s0", [(1000, 1.0), (2000, 2.0), (3000, 3.0), (4000, 4.0)])
    _steps(tmp_path, "3DBallHard-single-s1", [(1000, 3.0), (2000, 6.0)])
    _steps(
        tmp_path, "3DBallHard-transfer-s0", [(1000, -1.0), (2000, 4.0), (3000, 6.0), (4000, 8.0)]
    )
    curves = discover(tmp_path)
    short = next(c for c in curves if c.run_id == "3DBallHard-single-s1")
    assert value_at(short, 3000, by_episode=False) == 6.0  # within one summary interval
    assert math.isnan(value_at(short, 4000, by_episode=False))
    summary = summarize(curves, [2000, 4000])
    assert "| 3DBallHard-single | 2 | 4.0 [-21.4, 29.4] | 4.0 (1 seed) | 2.5 (1 seed) |" in summary
    assert "| 3DBallHard-single | 1 | 6.0 | n/a | n/a |" in summary
    ratios = summary.split("Ratio of the group's mean")[1].split("Per seed")[0]
    # transfer 4 / single 4 at 2000, 8 / 4 at 4000, mean over training 4.25 / 2.5.
    assert "| 3DBallHard-transfer | 1.00 | 2.00 | 1.70 |" in ratios


def test_value_at_reads_the_last_summary_at_or_before_the_step() -> None:
    curve = RunCurve("r", "g", 0, (100, 200, 300), (1.0, 2.0, 3.0))
    assert value_at(curve, 250, by_episode=False) == 2.0
    assert math.isnan(value_at(curve, 50, by_episode=False))


def test_an_empty_or_missing_folder_is_reported(tmp_path: Path, capsys) -> None:
    assert cli.main(["report", str(tmp_path / "missing")]) == 1
    assert "no such results folder" in capsys.readouterr().err
    assert cli.main(["report", str(tmp_path)]) == 1
    assert "no run with a curve" in capsys.readouterr().err


def test_committed_curve_files_are_read_beside_run_folders(tmp_path: Path) -> None:
    from mlagents_modelreg.research.report import write_curve_file

    _episodes(tmp_path, "Env-single-s0", [1.0] * 10)
    write_curve_file(
        tmp_path / "Env-single-s1.csv",
        RunCurve("Env-single-s1", "Env-single", 1, tuple(range(1, 11)), (3.0,) * 10),
        by_episode=True,
    )
    # A run found both as a folder and as a file is read once, from its folder.
    write_curve_file(
        tmp_path / "Env-single-s0.csv",
        RunCurve("Env-single-s0", "Env-single", 0, (1,), (99.0,)),
        by_episode=True,
    )
    (tmp_path / "Env-other-s0.csv").write_text("steps,return\n100,5.0\n")  # other unit
    curves = discover(tmp_path, by_episode=True)
    assert [(c.run_id, c.ys[0]) for c in curves] == [("Env-single-s0", 1.0), ("Env-single-s1", 3.0)]
    assert "| Env-single | 2 | 2.0 [" in summarize(curves, [10], by_episode=True)
    (steps,) = discover(tmp_path, by_episode=False)
    assert steps.run_id == "Env-other-s0" and steps.xs == (100,)


def test_groups_keep_only_the_groups_asked_for(tmp_path: Path, capsys) -> None:
    for group, value in (("Env-single", 1.0), ("Env-transfer", 2.0), ("Env-variant", 3.0)):
        for seed in (0, 1):
            _episodes(tmp_path, f"{group}-s{seed}", [value] * 10)
    args = ["report", str(tmp_path), "--episodes", "--at", "10", "--out", str(tmp_path / "r")]
    assert cli.main([*args, "--groups", "Env-single", "Env-transfer"]) == 0
    summary = (tmp_path / "r" / "summary.md").read_text()
    assert "| Env-transfer | 2 |" in summary and "| Env-single | 2 |" in summary
    assert "Env-variant" not in summary
    capsys.readouterr()
    assert cli.main([*args, "--groups", "Env-singel"]) == 1
    error = capsys.readouterr().err
    assert "groups: expected groups of" in error and "got 'Env-singel'" in error
    assert "Env-single, Env-transfer, Env-variant" in error


def test_excluded_runs_are_left_out_of_their_group(tmp_path: Path) -> None:
    for seed, value in ((0, 50.0), (1, 50.0), (10, 1.0), (11, 3.0)):
        _episodes(tmp_path, f"Env-variant-s{seed}", [value] * 10)
    args = ["report", str(tmp_path), "--episodes", "--at", "10", "--out", str(tmp_path / "r")]
    assert cli.main([*args, "--exclude", "Env-variant-s[01]", "Env-nothing-*"]) == 0
    summary = (tmp_path / "r" / "summary.md").read_text()
    assert "| Env-variant | 2 | 2.0 [" in summary


def test_a_title_and_a_name_let_reports_share_a_folder(tmp_path: Path) -> None:
    for group, value in (("Env-single", 1.0), ("Env-transfer", 2.0)):
        _episodes(tmp_path, f"{group}-s0", [value] * 10)
    out = tmp_path / "docs"
    args = ["report", str(tmp_path), "--episodes", "--at", "10", "--out", str(out)]
    assert cli.main([*args, "--title", "Env: transfer", "--name", "transfer"]) == 0
    assert cli.main(args) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "curves-transfer.csv",
        "curves-transfer.png",
        "curves.csv",
        "curves.png",
        "summary-transfer.md",
        "summary.md",
    ]
    assert (out / "summary-transfer.md").read_text().startswith("# Env: transfer\n\n")
    assert (out / "summary.md").read_text().startswith(f"# {tmp_path.name}\n\n")


@pytest.mark.parametrize("name", ["", "a/b", ".."])
def test_a_name_that_is_not_part_of_a_file_name_is_refused(
    tmp_path: Path, name: str, capsys
) -> None:
    _episodes(tmp_path, "Env-single-s0", [1.0] * 10)
    args = ["report", str(tmp_path), "--episodes", "--at", "10", "--name", name]
    assert cli.main(args) == 1
    assert f"name: expected a part of a file name (no '/'), got {name!r}" in capsys.readouterr().err
    assert not (tmp_path / "report").exists()


def _corrupt_middle(behavior: Path) -> Path:
    """Flips bytes in the middle of a behaviour's event file, as a bad disk would."""
    (path,) = behavior.glob("events.out.tfevents.*")
    data = bytearray(path.read_bytes())
    for index in range(len(data) // 2, len(data) // 2 + 8):
        data[index] ^= 0x5A
    path.write_bytes(bytes(data))
    return path


def _three_seeds_one_corrupt(tmp_path: Path) -> Path:
    for seed in range(3):
        points = [(step, float(seed + step / 100)) for step in range(100, 2100, 100)]
        _steps(tmp_path, f"Env-single-s{seed}", points)
        _steps(tmp_path, f"Env-transfer-s{seed}", points)
    return _corrupt_middle(tmp_path / "Env-single-s2" / "3DBallHard")


def test_a_corrupt_event_file_is_named_and_its_run_counted_as_left_out(tmp_path: Path) -> None:
    corrupt = _three_seeds_one_corrupt(tmp_path)
    warnings: list[str] = []
    paths = report(tmp_path, tmp_path / "report", [1000], warn=warnings.append)
    (warning,) = warnings
    assert warning.startswith(f"warning: Env-single-s2: {corrupt}: corrupt: the record at byte ")
    summary = paths[1].read_text()
    assert "| Env-single | 2 of 3 |" in summary
    assert "| Env-transfer | 3 |" in summary
    assert "Left out, their files could not be read" in summary and "Env-single-s2" in summary


def test_strict_refuses_a_folder_with_an_unreadable_file_and_writes_nothing(
    tmp_path: Path, capsys
) -> None:
    _three_seeds_one_corrupt(tmp_path)
    status = cli.main(["report", str(tmp_path), "--at", "1000", "--strict"])
    captured = capsys.readouterr()
    assert status == 1
    assert "warning: Env-single-s2: " in captured.err
    assert "1 file(s) of 1 run(s) could not be read" in captured.err
    assert "--strict: no report written" in captured.err
    assert not (tmp_path / "report").exists()
    # Without --strict: exit 0, the warning, and the report of the runs it could read.
    assert cli.main(["report", str(tmp_path), "--at", "1000"]) == 0
    assert "warning: Env-single-s2: " in capsys.readouterr().err


def test_an_event_file_cut_off_in_its_last_record_is_read_with_a_warning_even_strictly(
    tmp_path: Path,
) -> None:
    _steps(tmp_path, "Env-single-s0", [(100, 1.0), (200, 2.0), (300, 3.0)])
    (path,) = (tmp_path / "Env-single-s0" / "3DBallHard").glob("events.out.tfevents.*")
    path.write_bytes(path.read_bytes()[:-5])  # a run killed while writing its last summary
    warnings: list[str] = []
    paths = report(tmp_path, tmp_path / "report", [200], warn=warnings.append, strict=True)
    assert len(warnings) == 1 and "ends in a cut-off record" in warnings[0]
    assert "| Env-single | 0 | 2.0 | 1.5 |" in paths[1].read_text()  # the two whole summaries


def test_a_bad_line_of_episodes_csv_is_named_with_its_line(tmp_path: Path) -> None:
    _episodes(tmp_path, "Env-single-s0", [1.0] * 20)
    _episodes(tmp_path, "Env-single-s1", [2.0] * 20)
    episodes = tmp_path / "Env-single-s1" / "CartPolePixelsV0" / "episodes.csv"
    lines = episodes.read_text().splitlines(keepends=True)
    lines[5] = "60,not-a-number\n"
    episodes.write_text("".join(lines))
    warnings: list[str] = []
    paths = report(tmp_path, tmp_path / "report", [10], by_episode=True, warn=warnings.append)
    assert warnings == [
        f"warning: Env-single-s1: {episodes}:6: expected 'step,return' (an integer and a"
        " number), got '60,not-a-number'"
    ]
    assert "| Env-single | 1 of 2 |" in paths[1].read_text()


def test_a_bad_committed_curve_file_names_its_file_and_line_not_a_traceback(
    tmp_path: Path, capsys
) -> None:
    (tmp_path / "Env-single-s0.csv").write_text("steps,return\n100,1.0\n200,1.5\n")
    (tmp_path / "Env-single-s1.csv").write_text("steps,return\n100,1.0\n2OO,1.5\n")
    status = cli.main(["report", str(tmp_path), "--at", "100", "--strict"])
    captured = capsys.readouterr()
    assert status == 1
    bad = tmp_path / "Env-single-s1.csv"
    assert f"warning: Env-single-s1: {bad}:3: expected 'steps,return'" in captured.err
    assert "'2OO,1.5'" in captured.err
    assert "Traceback" not in captured.err


def _curve(group: str, seed: int, ys: tuple[float, ...]) -> RunCurve:
    return RunCurve(f"{group}-s{seed}", group, seed, tuple(range(10, 10 * len(ys) + 1, 10)), ys)


def test_the_jump_start_is_the_mean_over_the_first_part_of_the_budget() -> None:
    curves = [
        _curve("Env-fast", 0, (50.0, 90.0, 95.0, 95.0, 95.0, 95.0, 95.0, 95.0, 95.0, 95.0)),
        _curve("Env-single", 0, (1.0, 3.0, 5.0, 20.0, 40.0, 60.0, 80.0, 90.0, 95.0, 95.0)),
    ]
    assert mean_over_first(curves[0], 20) == 70.0
    summary = summarize(curves, [50], early=0.2)
    assert "| mean over the first 20% |" in summary
    assert "| Env-fast | 1 | 95.0 (1 seed) | 90.0 (1 seed) | 70.0 (1 seed) |" in summary
    assert "| Env-single | 1 | 40.0 (1 seed) | 48.9 (1 seed) | 2.0 (1 seed) |" in summary


def test_steps_to_a_threshold_are_tested_as_fewer_and_never_getting_there_is_slowest() -> None:
    fast = [_curve("Env-fast", s, (50.0, 95.0) + (95.0,) * 8) for s in range(3)]
    never = [_curve("Env-never", s, (1.0,) * 10) for s in range(3)]
    single = [_curve("Env-single", s, (1.0,) * 5 + (95.0,) * 5) for s in range(3)]
    summary = summarize(fast + never + single, [100], threshold=90)
    table = summary.split("reaches 90 in fewer steps than Env-single")[1].split("Ratio")[0]
    rows = dict(
        line.strip("| ").split(" | ")[:2] for line in table.splitlines() if line.startswith("| Env")
    )
    assert float(rows["Env-fast"].split()[0]) < 0.05
    assert float(rows["Env-never"].split()[0]) > 0.9


def test_an_early_fraction_outside_zero_to_one_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ReportOptionError, match=r"early: expected a fraction in \(0, 1\], got 1.5"):
        report(tmp_path, tmp_path / "out", [], early=1.5)


def test_runs_of_more_folders_join_and_a_two_sided_test_is_added(tmp_path: Path) -> None:
    committed, variant = tmp_path / "committed", tmp_path / "variant"
    for seed, value in enumerate((1.0, 2.0, 3.0)):
        _episodes(committed, f"Env-single-s{seed}", [value] * 10)
        _episodes(variant, f"Env-singlefast-s{seed}", [value + 0.5] * 10)
    args = ["report", str(variant), "--episodes", "--at", "10", "--out", str(tmp_path / "r")]
    assert cli.main([*args, "--also", str(committed), "--two-sided"]) == 0
    summary = (tmp_path / "r" / "summary.md").read_text()
    assert "| Env-singlefast | 3 |" in summary and "| Env-single | 3 |" in summary
    two_sided = summary.split("Two-sided Mann-Whitney U test, group differs from Env-single")[1]
    # 1.5, 2.5, 3.5 against 1, 2, 3: U = 6 of 9, two-sided exact p = 0.7.
    assert "| Env-singlefast | 0.700 |" in two_sided.split("\n\n")[1]
    assert "Two-sided" not in (
        report(variant, tmp_path / "r2", [10], by_episode=True, also=[committed])[1].read_text()
    )


def test_a_run_in_two_folders_is_refused(tmp_path: Path) -> None:
    first, second = tmp_path / "a", tmp_path / "b"
    for folder in (first, second):
        _episodes(folder, "Env-single-s0", [1.0] * 10)
    with pytest.raises(ReportOptionError, match="got Env-single-s0 in more than one"):
        report(first, tmp_path / "r", [10], by_episode=True, also=[second])
    with pytest.raises(FileNotFoundError, match="no such results folder"):
        report(first, tmp_path / "r", [10], by_episode=True, also=[tmp_path / "missing"])


def test_a_curve_file_is_extended_by_its_run_but_never_replaced_by_another(
    tmp_path: Path,
) -> None:
    from mlagents_modelreg.research.report import CurveConflictError, write_curve_file

    path = tmp_path / "Env-source-s0.csv"

    def curve(ys: tuple[float, ...]) -> RunCurve:
        return RunCurve("Env-source-s0", "Env-source", 0, tuple(range(1, len(ys) + 1)), ys)

    write_curve_file(path, curve((1.0, 2.0)), by_episode=True)
    write_curve_file(path, curve((1.0, 2.0)), by_episode=True)  # the same run again
    write_curve_file(path, curve((1.0, 2.0, 3.5)), by_episode=True)  # it went on
    assert path.read_text().splitlines() == ["episodes,return", "1,1.0", "2,2.0", "3,3.5"]
    with pytest.raises(CurveConflictError) as conflict:
        write_curve_file(path, curve((1.0, 2.5, 3.5)), by_episode=True)
    assert (
        "expected no file or the start of run Env-source-s0's curve, got another curve (3 "
        "points; point 2 is (2, 2.0), this run has (2, 2.5))"
    ) in str(conflict.value)
    with pytest.raises(CurveConflictError, match=r"point 3 is \(3, 3.5\), this run has nothing"):
        write_curve_file(path, curve((1.0, 2.0)), by_episode=True)  # shorter: another run
    assert path.read_text().splitlines()[-1] == "3,3.5"
    write_curve_file(path, curve((9.0,)), by_episode=True, replace_other=True)
    assert path.read_text().splitlines() == ["episodes,return", "1,9.0"]
    # A file of the other unit, or not a curve file at all, is left as it is too.
    for text in ("steps,return\n100,5.0\n", "<<<<<<< HEAD\n"):
        path.write_text(text)
        with pytest.raises(CurveConflictError, match="got a file that is not a curve by episodes"):
            write_curve_file(path, curve((1.0,)), by_episode=True)
        assert path.read_text() == text

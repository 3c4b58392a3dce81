"""`mlagents-modelreg experiment`: the grid parser, resumption, retries, one folder per grid."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import pytest
from torch.utils.tensorboard import SummaryWriter

from mlagents_modelreg.research import experiment, runs
from mlagents_modelreg.research.experiment import GridError, load_grid, plan_runs, run_grid
from mlagents_modelreg.research.runs import NOT_STARTED, RunResult, RunSpec
from mlagents_modelreg.trainers.resources import PEAK_MEMORY_TAG, STEPS_PER_SECOND_TAG

GRIDS = Path(__file__).resolve().parents[2] / "trainer_configs" / "grids"

GOOD = """\
name: small
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [transfer, single]
    seeds: [0, 1]
    source_steps: 1000
    target_steps: 2000
    report_at: [1000, 2000]
"""


#: run_grid's keyword arguments for a test that reads neither its lines nor its report.
QUIET: dict[str, Any] = {"print_line": lambda _: None, "run_reports": False}


def _grid(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "grid.yaml"
    path.write_text(text)
    return path


def test_every_shipped_grid_parses() -> None:
    paths = sorted(GRIDS.glob("*.yaml"))
    assert len(paths) >= 14
    names = [load_grid(path).name for path in paths]
    assert len(set(names)) == len(names)


def test_a_grid_plans_sources_for_the_methods_that_load_them(tmp_path: Path) -> None:
    (plan,) = load_grid(_grid(tmp_path, GOOD)).scenarios
    sources, targets = plan_runs(plan)
    assert [s.run_id for s in sources] == ["3DBall-source-s0", "3DBall-source-s1"]
    assert [t.run_id for t in targets] == [
        "3DBallHard-transfer-s0",
        "3DBallHard-single-s0",
        "3DBallHard-transfer-s1",
        "3DBallHard-single-s1",
    ]
    assert {t.max_steps for t in targets} == {2000} and targets[0].transfer_from == sources[
        0
    ].run_id
    single_only = GOOD.replace("[transfer, single]", "[single]")
    (plan,) = load_grid(_grid(tmp_path, single_only)).scenarios
    assert plan_runs(plan)[0] == []


@pytest.mark.parametrize(
    ("edit", "line", "message"),
    [
        (("3dball:", "3dbal:"), 5, "scenarios: expected one of"),
        (("[transfer, single]", "[transfer, sinlge]"), 6, "methods: expected a list from"),
        (("seeds: [0, 1]", "seeds: [zero]"), 7, "seeds: expected a list of integers"),
        (("retries: 1", "retry: 1"), 3, "expected keys from"),
        (("    report_at", "    reportat"), 10, "scenarios.3dball: expected keys from"),
        (
            ("    report_at: [1000, 2000]", "    overrides: {detach_next: true}"),
            10,
            "unknown key 'detach_next'",
        ),
    ],
)
def test_bad_grids_are_refused_with_their_line(
    tmp_path: Path, edit, line: int, message: str
) -> None:
    with pytest.raises(GridError) as error:
        load_grid(_grid(tmp_path, GOOD.replace(*edit)))
    assert f"grid.yaml:{line}: " in str(error.value)
    assert message in str(error.value)


class FakeRuns:
    """Stands in for runs.run under the real run_parallel; records the specs of each call.

    A run leaves a checkpoint; it succeeds (and leaves its .onnx) unless it is told to fail.
    """

    def __init__(self, fail: dict[str, int]) -> None:
        self.fail = dict(fail)  # run id -> how many more times it fails
        self.calls: list[list[RunSpec]] = []
        self.started: list[str] = []

    def install(self, monkeypatch: pytest.MonkeyPatch) -> FakeRuns:
        real_run_parallel = runs.run_parallel

        def run_parallel(specs: list[RunSpec], **kwargs: Any) -> list[RunResult]:
            self.calls.append(list(specs))
            return real_run_parallel(specs, **kwargs)

        monkeypatch.setattr(runs, "run", self.run)
        monkeypatch.setattr(experiment, "run_parallel", run_parallel)
        return self

    def run(self, spec: RunSpec, *, results_dir: Path, **_: Any) -> RunResult:
        self.started.append(spec.run_id)
        run_dir = results_dir / spec.run_id
        (run_dir / spec.env).mkdir(parents=True, exist_ok=True)
        (run_dir / spec.env / "checkpoint.pt").write_bytes(b"")
        failing = self.fail.get(spec.run_id, 0) > 0
        if failing:
            self.fail[spec.run_id] -= 1
        else:
            (run_dir / f"{spec.env}.onnx").write_bytes(b"")
        return RunResult(spec, 1 if failing else 0, 1.0, run_dir, results_dir / "x.log")


def test_finished_runs_are_skipped_and_interrupted_ones_resumed(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    results = tmp_path / "results"
    folder = results / "3dball"
    (folder / "3DBall-source-s0").mkdir(parents=True)
    (folder / "3DBall-source-s0" / "3DBall.onnx").write_bytes(b"")  # finished
    (folder / "3DBallHard-single-s1" / "3DBallHard").mkdir(parents=True)
    (folder / "3DBallHard-single-s1" / "3DBallHard" / "checkpoint.pt").write_bytes(b"")
    fake = FakeRuns({}).install(monkeypatch)
    lines: list[str] = []
    assert run_grid(grid, results, print_line=lines.append, run_reports=False) == []
    ran = [spec for call in fake.calls for spec in call]
    assert "3DBall-source-s0" not in {s.run_id for s in ran}
    assert {s.run_id: s.resume for s in ran}["3DBallHard-single-s1"] is True
    assert {s.run_id: s.resume for s in ran}["3DBallHard-single-s0"] is False
    assert lines[-1].startswith("[6/6 done, 0 failed]")
    # Run again: everything is finished, nothing runs.
    fake.calls.clear()
    run_grid(grid, results, print_line=lines.append, run_reports=False)
    assert all(call == [] for call in fake.calls)


def test_a_failed_run_is_retried_resumed_then_recorded(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = FakeRuns({"3DBallHard-transfer-s0": 1, "3DBallHard-single-s1": 5}).install(monkeypatch)
    lines: list[str] = []
    failures = run_grid(grid, tmp_path / "results", print_line=lines.append, run_reports=False)
    assert [f.spec.run_id for f in failures] == ["3DBallHard-single-s1"]
    retried = [s for s in fake.calls[-1]]
    assert {s.run_id for s in retried} == {"3DBallHard-transfer-s0", "3DBallHard-single-s1"}
    assert all(s.resume for s in retried)  # they left a checkpoint
    recorded = (tmp_path / "results" / "failed.txt").read_text()
    assert recorded.startswith("3DBallHard-single-s1\t")
    assert any("retrying" in line for line in lines)


def test_failed_txt_keeps_earlier_failures_of_runs_not_run_again(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD.replace("retries: 1", "retries: 0")))
    results = tmp_path / "results"
    FakeRuns({"3DBallHard-single-s0": 1, "3DBallHard-single-s1": 2}).install(monkeypatch)
    run_grid(grid, results, **QUIET)
    listed = (results / "failed.txt").read_text().splitlines()
    assert [line.split("\t")[0] for line in listed] == [
        "3DBallHard-single-s0",
        "3DBallHard-single-s1",
    ]
    # Runs only single-s1, which fails again: single-s0's failure, not run, stays listed.
    run_grid(grid, results, only=["3DBallHard-single-s1"], **QUIET)
    listed = (results / "failed.txt").read_text().splitlines()
    assert [line.split("\t")[0] for line in listed] == [
        "3DBallHard-single-s0",
        "3DBallHard-single-s1",
    ]
    # single-s1 succeeds now and leaves the list; single-s0 still waits.
    run_grid(grid, results, only=["3DBallHard-single-s1"], **QUIET)
    assert (results / "failed.txt").read_text().split("\t")[0] == "3DBallHard-single-s0"
    run_grid(grid, results, **QUIET)  # everything finished: nothing listed
    assert (results / "failed.txt").read_text() == ""


def test_failed_txt_edited_by_hand_is_read_line_by_line(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD.replace("retries: 1", "retries: 0")))
    results = tmp_path / "results"
    results.mkdir()
    # No newline at the end, a blank line, a line without a log.
    (results / "failed.txt").write_text("\n3DBallHard-single-s0\nunknown-run\tx.log")
    FakeRuns({"3DBallHard-single-s1": 1}).install(monkeypatch)
    run_grid(grid, results, only=["3DBallHard-single-s1"], **QUIET)
    rows = [line.split("\t")[0] for line in (results / "failed.txt").read_text().splitlines()]
    # single-s0 was not run and is not finished: kept; a run the grid lacks is dropped.
    assert rows == ["3DBallHard-single-s0", "3DBallHard-single-s1"]


def test_a_results_folder_of_another_grid_is_refused(tmp_path, monkeypatch) -> None:
    FakeRuns({}).install(monkeypatch)
    results = tmp_path / "results"
    run_grid(
        load_grid(_grid(tmp_path, GOOD)), results, print_line=lambda _: None, run_reports=False
    )
    other = load_grid(_grid(tmp_path, GOOD.replace("name: small", "name: other")))
    with pytest.raises(GridError, match="holds the runs of grid 'small', not 'other'"):
        run_grid(other, results, print_line=lambda _: None, run_reports=False)


def test_source_overrides_reach_the_sources_only(tmp_path: Path) -> None:
    text = GOOD + "    source_overrides: {regularizer_weight: 1.0}\n    source_tag: lambdaone\n"
    (plan,) = load_grid(_grid(tmp_path, text)).scenarios
    sources, targets = plan_runs(plan)
    assert all(s.overrides == {"regularizer_weight": 1.0} for s in sources)
    assert all(t.overrides is None for t in targets)
    with pytest.raises(GridError, match="source_overrides: expected hyperparameters of 3DBall"):
        unknown = GOOD + "    source_overrides: {lambda: 1.0}\n    source_tag: x\n"
        load_grid(_grid(tmp_path, unknown))


def test_source_overrides_that_change_learning_need_a_source_tag(tmp_path: Path) -> None:
    # Without its own ids a lambda-1 source would be "3DBall-source-s0", and a finished or
    # kept source of the scenario's own (lambda 0) would be taken for it.
    text = GOOD + "    source_overrides: {save_replay_buffer: true, regularizer_weight: 1.0}\n"
    with pytest.raises(
        GridError,
        match=r"grid.yaml:\d+: scenarios.3dball.source_overrides: expected a source_tag with "
        r"\['regularizer_weight'\] .*got no source_tag",
    ):
        load_grid(_grid(tmp_path, text))
    bookkeeping = GOOD + "    source_overrides: {save_replay_buffer: true, update_backend: fast}\n"
    (plan,) = load_grid(_grid(tmp_path, bookkeeping)).scenarios
    sources, _ = plan_runs(plan)
    assert [s.run_id for s in sources] == ["3DBall-source-s0", "3DBall-source-s1"]


def test_time_aligned_targets_get_their_sources_pairs_before_they_run(
    tmp_path, monkeypatch
) -> None:
    from mlagents_modelreg.research import alignment_rollouts

    grid = load_grid(_grid(tmp_path, GOOD.replace("[transfer, single]", "[time_aligned]")))
    fake = FakeRuns({}).install(monkeypatch)
    written: list[tuple[str, int]] = []

    def write_alignment(
        source: str, *, source_env, target_env, out: Path, pairs: int | None, seed: int
    ) -> str:
        assert pairs is None  # the default: 10% of the source's steps
        assert Path(source).name == f"3DBall-source-s{seed}" and Path(source).is_dir()
        assert Path(source_env).name == "3DBall" and Path(target_env).name == "3DBallHard"
        out.write_bytes(b"pairs")
        written.append((out.name, seed))
        return "wrote it"

    monkeypatch.setattr(alignment_rollouts, "write_alignment", write_alignment)
    results = tmp_path / "results"
    assert run_grid(grid, results, print_line=lambda _: None, run_reports=False) == []
    (call,) = fake.calls  # sources and targets in one pool
    sources, targets = call[:2], call[2:]
    assert [s.run_id for s in sources] == ["3DBall-source-s0", "3DBall-source-s1"]
    # Each target's file just before it starts; two workers start them in either order.
    assert sorted(written) == [("alignment-3DBallHard.npz", 0), ("alignment-3DBallHard.npz", 1)]
    for target in targets:
        pairs = Path(target.overrides["alignment_data"])
        assert pairs.is_absolute() and pairs.read_bytes() == b"pairs"
        assert pairs.parent.name == target.transfer_from
    # A second invocation finds the files and makes none.
    written.clear()
    run_grid(grid, results, print_line=lambda _: None, run_reports=False)
    assert written == []


def test_alignment_pairs_are_recorded_in_that_number_into_a_file_of_their_own(
    tmp_path, monkeypatch
) -> None:
    from mlagents_modelreg.research import alignment_rollouts

    aligned = GOOD.replace("[transfer, single]", "[time_aligned]")
    grid = load_grid(_grid(tmp_path, aligned + "    alignment_pairs: 5000\n    tag: p5k\n"))
    FakeRuns({}).install(monkeypatch)
    asked: list[tuple[str, int]] = []

    def write_alignment(source: str, *, out: Path, pairs: int, **_: Any) -> str:
        out.write_bytes(b"pairs")
        asked.append((out.name, pairs))
        return "wrote it"

    monkeypatch.setattr(alignment_rollouts, "write_alignment", write_alignment)
    run_grid(grid, tmp_path / "results", **QUIET)
    assert asked == [("alignment-3DBallHard-5000pairs.npz", 5000)] * 2
    with pytest.raises(GridError, match=r"alignment_pairs: expected an integer >= 1, got 0"):
        load_grid(_grid(tmp_path, aligned + "    alignment_pairs: 0\n    tag: p0\n"))
    # Targets fitted to other pairs must not take the default targets' ids and curves.
    with pytest.raises(GridError, match=r"alignment_pairs: expected with a tag .*got no tag"):
        load_grid(_grid(tmp_path, aligned + "    alignment_pairs: 5000\n"))
    with pytest.raises(
        GridError,
        match=r"alignment_pairs: expected a time_aligned or time_aligned_reuse method, "
        r"got \['transfer', 'single'\]",
    ):
        load_grid(_grid(tmp_path, GOOD + "    alignment_pairs: 5000\n    tag: p5k\n"))


def test_finished_runs_curves_are_written_for_committing(tmp_path, monkeypatch) -> None:
    class RunsWithEpisodes(FakeRuns):
        def run(self, spec: RunSpec, *, results_dir: Path, **kwargs: Any) -> RunResult:
            result = super().run(spec, results_dir=results_dir, **kwargs)
            log = results_dir / spec.run_id / spec.env / "episodes.csv"
            log.write_text("step,return\n10,1.0\n20,3.0\n")
            return result

    text = GOOD.replace("3dball:", "cartpole:").replace("[1000, 2000]", "[2]")
    grid = load_grid(_grid(tmp_path, text.replace("[transfer, single]", "[single]")))
    RunsWithEpisodes({}).install(monkeypatch)
    curves = tmp_path / "curves"
    curves.mkdir()
    committed = "episodes,return\n1,7.0\n2,8.0\n"  # another run of the same id, committed
    (curves / "CartPolePixelsV0-single-s1.csv").write_text(committed)
    lines: list[str] = []
    run_grid(grid, tmp_path / "results", print_line=lines.append, curves_dir=curves)
    assert sorted(p.name for p in curves.iterdir()) == [
        "CartPolePixelsV0-single-s0.csv",
        "CartPolePixelsV0-single-s1.csv",
    ]
    assert (curves / "CartPolePixelsV0-single-s1.csv").read_text() == committed
    (conflict,) = [line for line in lines if line.startswith("curve not written: ")]  # once
    assert "CartPolePixelsV0-single-s1.csv: expected no file or the start of run " in conflict
    assert (curves / "CartPolePixelsV0-single-s0.csv").read_text().split() == [
        "episodes,return",
        "1,1.0",
        "2,3.0",
    ]
    summary = (tmp_path / "results" / "cartpole" / "report" / "summary.md").read_text()
    assert "| CartPolePixelsV0-single | 2 |" in summary


def test_a_grid_stopped_half_way_keeps_the_curves_of_its_finished_runs(
    tmp_path, monkeypatch
) -> None:
    first_done = threading.Event()

    class StoppedAfterOneRun(FakeRuns):
        def run(self, spec: RunSpec, *, results_dir: Path, **kwargs: Any) -> RunResult:
            if spec.seed == 1:
                first_done.wait(10)
                time.sleep(0.2)  # the first run's curve is written meanwhile
                raise KeyboardInterrupt  # the grid is stopped while the second run trains
            log = results_dir / spec.run_id / spec.env / "episodes.csv"
            log.parent.mkdir(parents=True)
            log.write_text("step,return\n10,1.0\n")
            result = super().run(spec, results_dir=results_dir, **kwargs)
            first_done.set()
            return result

    text = GOOD.replace("3dball:", "cartpole:").replace("[1000, 2000]", "[1]")
    grid = load_grid(_grid(tmp_path, text.replace("[transfer, single]", "[single]")))
    StoppedAfterOneRun({}).install(monkeypatch)
    curves = tmp_path / "curves"
    with pytest.raises(KeyboardInterrupt):
        run_grid(grid, tmp_path / "results", print_line=lambda _: None, curves_dir=curves)
    assert [p.name for p in curves.iterdir()] == ["CartPolePixelsV0-single-s0.csv"]


def test_a_tag_names_a_variants_targets_and_bad_tags_are_refused(tmp_path: Path) -> None:
    text = GOOD + "    tag: detached\n    summary_freq: 500\n"
    (plan,) = load_grid(_grid(tmp_path, text)).scenarios
    sources, targets = plan_runs(plan)
    assert [t.run_id for t in targets][:2] == [
        "3DBallHard-transferdetached-s0",
        "3DBallHard-singledetached-s0",
    ]
    assert {s.summary_freq for s in sources + targets} == {500}
    assert sources[0].run_id == "3DBall-source-s0"
    with pytest.raises(GridError, match=r"grid.yaml:11: scenarios.3dball.tag: expected letters"):
        load_grid(_grid(tmp_path, GOOD + "    tag: my-variant\n"))


def test_pairs_come_only_from_finished_sources_and_a_failed_collection_stops_nothing(
    tmp_path, monkeypatch
) -> None:
    from mlagents_modelreg.research import alignment_rollouts

    grid = load_grid(_grid(tmp_path, GOOD.replace("[transfer, single]", "[time_aligned]")))
    fake = FakeRuns({"3DBall-source-s0": 5}).install(monkeypatch)  # s0's source always fails
    asked: list[str] = []

    def write_alignment(source: str, **_: object) -> str:
        asked.append(Path(source).name)
        raise RuntimeError("the environment did not start")

    monkeypatch.setattr(alignment_rollouts, "write_alignment", write_alignment)
    lines: list[str] = []
    failures = run_grid(grid, tmp_path / "results", print_line=lines.append, run_reports=False)
    assert asked == ["3DBall-source-s1"]
    assert any("RuntimeError: the environment did not start" in line for line in lines)
    # Seed 1's target still ran (and would fail on its missing file in a real run); seed 0's
    # did not start, as its source failed.
    assert "3DBallHard-time_aligned-s1" in fake.started
    assert "3DBallHard-time_aligned-s0" not in fake.started
    assert any(
        "3DBallHard-time_aligned-s0: not started, 3DBall-source-s0 failed" in line for line in lines
    )
    failed = {f.spec.run_id: f.returncode for f in failures}
    assert failed["3DBall-source-s0"] == 1 and failed["3DBallHard-time_aligned-s0"] == NOT_STARTED


def test_a_run_interrupted_after_writing_its_onnx_is_resumed_not_skipped(
    tmp_path, monkeypatch
) -> None:
    import json

    grid = load_grid(_grid(tmp_path, GOOD.replace("[transfer, single]", "[single]")))
    folder = tmp_path / "results" / "3dball"
    for seed, steps in ((0, 700), (1, 2003)):  # s0 stopped by Ctrl-C, s1 reached max_steps
        run = folder / f"3DBallHard-single-s{seed}"
        (run / "3DBallHard").mkdir(parents=True)
        (run / "3DBallHard" / "checkpoint.pt").write_bytes(b"")
        (run / "3DBallHard.onnx").write_bytes(b"")
        (run / "run_logs").mkdir()
        status = {"3DBallHard": {"final_checkpoint": {"steps": steps}}}
        (run / "run_logs" / "training_status.json").write_text(json.dumps(status))
    fake = FakeRuns({}).install(monkeypatch)
    run_grid(grid, tmp_path / "results", print_line=lambda _: None, run_reports=False)
    (call,) = [c for c in fake.calls if c]
    assert [(s.run_id, s.resume) for s in call] == [("3DBallHard-single-s0", True)]


def test_a_scenario_can_run_its_target_in_a_launcher_variant(tmp_path, monkeypatch) -> None:
    _variant_launchers(tmp_path, monkeypatch)
    text = GOOD + "    tag: slippery\n    target_launcher: variants/slippery/3DBallHard\n"
    (plan,) = load_grid(_grid(tmp_path, text)).scenarios
    sources, targets = plan_runs(plan)
    assert {t.launcher for t in targets} == {"variants/slippery/3DBallHard"}
    assert {s.launcher for s in sources} == {None}
    assert [s.run_id for s in sources] == ["3DBall-source-s0", "3DBall-source-s1"]
    assert targets[0].run_id == "3DBallHard-transferslippery-s0"
    # A source on a variant gets the tag too, and its targets load it.
    (plan,) = load_grid(
        _grid(tmp_path, text + "    source_launcher: variants/slippery/3DBall\n")
    ).scenarios
    sources, targets = plan_runs(plan)
    assert [s.run_id for s in sources] == ["3DBall-sourceslippery-s0", "3DBall-sourceslippery-s1"]
    assert targets[0].transfer_from == targets[0].after == "3DBall-sourceslippery-s0"


def _variant_launchers(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    envs = tmp_path / "envs"
    (envs / "variants" / "slippery").mkdir(parents=True)
    for name in ("3DBall", "3DBallHard"):
        launcher = envs / "variants" / "slippery" / name
        launcher.write_text("#!/bin/sh\n")
        launcher.chmod(0o755)
    monkeypatch.setattr(experiment, "ENV_DIR", envs)
    return envs


@pytest.mark.parametrize(
    "value",
    [
        "variants/slippery/3DBall",  # serves another behaviour
        "variants/missing/3DBallHard",  # no such file
        "/abs/3DBallHard",
        "variants/../../3DBallHard",
        "not-x",  # the right file, not executable
    ],
)
def test_a_launcher_variant_that_cannot_serve_the_target_is_refused(
    tmp_path, monkeypatch, value: str
) -> None:
    envs = _variant_launchers(tmp_path, monkeypatch)
    (envs / "variants" / "slippery" / "3DBallHard").chmod(0o644 if value == "not-x" else 0o755)
    value = "variants/slippery/3DBallHard" if value == "not-x" else value
    text = GOOD + f"    tag: slippery\n    target_launcher: {value}\n"
    with pytest.raises(GridError, match=r"grid.yaml:12: scenarios.3dball.target_launcher: "):
        load_grid(_grid(tmp_path, text))


def test_a_launcher_variant_without_a_tag_is_refused(tmp_path, monkeypatch) -> None:
    _variant_launchers(tmp_path, monkeypatch)
    text = GOOD + "    target_launcher: variants/slippery/3DBallHard\n"
    with pytest.raises(GridError, match=r"grid.yaml:11: .*target_launcher: expected with a tag"):
        load_grid(_grid(tmp_path, text))


def test_a_target_not_started_because_its_source_failed_keeps_its_own_retries(
    tmp_path, monkeypatch
) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))  # retries: 1
    fake = FakeRuns({"3DBall-source-s0": 1, "3DBallHard-transfer-s0": 1}).install(monkeypatch)
    lines: list[str] = []
    failures = run_grid(grid, tmp_path / "results", print_line=lines.append, run_reports=False)
    assert failures == []
    assert fake.started.count("3DBall-source-s0") == 2
    assert fake.started.count("3DBallHard-transfer-s0") == 2  # its first start, then its retry
    assert any(
        "3DBallHard-transfer-s0: not started, 3DBall-source-s0 failed, retrying" in line
        for line in lines
    )
    assert lines[-1].startswith("[6/6 done, 0 failed]")


class RunsWithStatus(FakeRuns):
    """FakeRuns whose runs leave what a finished mlagents-learn run leaves for kept_runs."""

    def run(self, spec: RunSpec, *, results_dir: Path, **kwargs: Any) -> RunResult:
        import json

        import torch

        from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE, POLICY_MODULE

        result = super().run(spec, results_dir=results_dir, **kwargs)
        run_dir = results_dir / spec.run_id
        torch.save(
            {
                DYNAMICS_MODULE: {"transition.weight": torch.ones(4, 4)},
                POLICY_MODULE: {"w": torch.ones(2)},
                "Optimizer:value_optimizer": {"state": torch.ones(100)},
            },
            run_dir / spec.env / "checkpoint.pt",
        )
        (run_dir / spec.env / "events.out.tfevents.1.vm.1.0").write_bytes(b"")
        status = {spec.env: {"final_checkpoint": {"steps": spec.max_steps}}}
        (run_dir / "run_logs").mkdir(exist_ok=True)
        (run_dir / "run_logs" / "training_status.json").write_text(json.dumps(status))
        return result


def test_kept_runs_let_a_grid_go_on_in_another_results_folder(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))  # retries: 1, so two failures give a run up
    seed_1_fails = {"3DBallHard-transfer-s1": 2, "3DBallHard-single-s1": 2}
    fake = RunsWithStatus(seed_1_fails).install(monkeypatch)
    keep, lines = tmp_path / "kept", []
    run_grid(grid, tmp_path / "first", print_line=lines.append, run_reports=False, keep_runs=keep)
    kept = sorted(p.name for p in (keep / "3dball").iterdir())
    assert kept == [
        "3DBall-source-s0",
        "3DBall-source-s1",
        "3DBallHard-single-s0",
        "3DBallHard-transfer-s0",
    ]
    assert any(line.startswith("3DBall-source-s0: kept in ") for line in lines)
    assert any(line.startswith("3DBallHard-transfer-s0: kept in ") for line in lines)
    target = keep / "3dball" / "3DBallHard-transfer-s0"
    assert (target / "3DBallHard.onnx").is_file()
    assert not (target / "3DBallHard" / "checkpoint.pt").exists()  # only sources keep a model
    assert (keep / "3dball" / "3DBall-source-s0" / "3DBall" / "checkpoint.pt").is_file()

    fake.started.clear()
    lines.clear()
    run_grid(grid, tmp_path / "second", print_line=lines.append, run_reports=False, keep_runs=keep)
    assert sorted(fake.started) == ["3DBallHard-single-s1", "3DBallHard-transfer-s1"]
    assert any(line.startswith("3DBall-source-s1: taken from ") for line in lines)
    assert any(line.startswith("3DBallHard-single-s0: taken from ") for line in lines)
    assert (tmp_path / "second" / "3dball" / "3DBall-source-s0" / "3DBall.onnx").is_file()


def test_finished_sources_of_an_earlier_invocation_are_kept_when_asked(
    tmp_path, monkeypatch
) -> None:
    import json

    import torch

    from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE

    grid = load_grid(_grid(tmp_path, GOOD))
    source = tmp_path / "results" / "3dball" / "3DBall-source-s0"
    (source / "3DBall").mkdir(parents=True)
    torch.save({DYNAMICS_MODULE: {}}, source / "3DBall" / "checkpoint.pt")
    (source / "3DBall.onnx").write_bytes(b"")
    (source / "run_logs").mkdir()
    status = {"3DBall": {"final_checkpoint": {"steps": 1000}}}
    (source / "run_logs" / "training_status.json").write_text(json.dumps(status))
    fake = FakeRuns({}).install(monkeypatch)
    keep = tmp_path / "kept"
    run_grid(grid, tmp_path / "results", print_line=lambda _: None, keep_runs=keep)
    assert "3DBall-source-s0" not in fake.started
    assert (keep / "3dball" / "3DBall-source-s0" / "3DBall" / "checkpoint.pt").is_file()


def test_only_runs_the_matching_runs_and_their_targets_wait_for_selected_sources(
    tmp_path, monkeypatch
) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = FakeRuns({}).install(monkeypatch)
    lines: list[str] = []
    run_grid(
        grid,
        tmp_path / "results",
        print_line=lines.append,
        run_reports=False,
        only=["3DBall-source-s0", "3DBallHard-*-s0"],
    )
    assert sorted(fake.started) == [
        "3DBall-source-s0",
        "3DBallHard-single-s0",
        "3DBallHard-transfer-s0",
    ]
    assert fake.started.index("3DBall-source-s0") < fake.started.index("3DBallHard-transfer-s0")
    assert "3 runs (--only 3DBall-source-s0 3DBallHard-*-s0)" in lines[0]

    fake.started.clear()  # seed 0's source is finished now: its targets may run without it
    (tmp_path / "results" / "3dball" / "3DBallHard-transfer-s0" / "3DBallHard.onnx").unlink()
    run_grid(grid, tmp_path / "results", only=["3DBallHard-transfer-s0"], **QUIET)
    assert fake.started == ["3DBallHard-transfer-s0"]


@pytest.mark.parametrize(
    ("only", "message"),
    [
        (["3DBallHard-tranfser-*"], "--only: expected a pattern matching run ids of this grid"),
        (
            ["3DBallHard-transfer-s1"],
            "--only: 3DBallHard-transfer-s1 needs its source 3DBall-source-s1, which is neither",
        ),
    ],
)
def test_only_refuses_patterns_that_select_nothing_or_a_target_without_its_source(
    tmp_path, monkeypatch, only: list[str], message: str
) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = FakeRuns({}).install(monkeypatch)
    with pytest.raises(GridError, match=message):
        run_grid(grid, tmp_path / "results", print_line=lambda _: None, only=only)
    assert fake.started == []


def test_only_leaves_a_single_target_free_of_any_source(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = FakeRuns({}).install(monkeypatch)
    run_grid(grid, tmp_path / "results", only=["3DBallHard-single-s1"], **QUIET)
    assert fake.started == ["3DBallHard-single-s1"]


def test_the_command_passes_workers_only_and_kept_runs_and_refuses_bad_workers(
    tmp_path, monkeypatch, capsys
) -> None:
    from mlagents_modelreg import cli

    calls: list[dict[str, Any]] = []

    def fake_run_grid(grid: Any, results_dir: Path, **kwargs: Any) -> list[RunResult]:
        calls.append({"workers": grid.workers, "results_dir": results_dir, **kwargs})
        return []

    monkeypatch.setattr(experiment, "run_grid", fake_run_grid)
    path = str(_grid(tmp_path, GOOD))
    common = ["experiment", path, "--results-dir", str(tmp_path / "r")]
    only = ["--only", "3DBallHard-*-s0", "3DBall-source-s0"]
    assert cli.main([*common, "--workers", "1", "--keep-runs", "kept", *only]) == 0
    assert calls[-1]["workers"] == 1 and calls[-1]["keep_runs"] == Path("kept")
    assert calls[-1]["only"] == ["3DBallHard-*-s0", "3DBall-source-s0"]
    assert cli.main([*common, "--keep-sources", "older"]) == 0  # the flag's earlier name
    assert calls[-1]["workers"] == 2 and calls[-1]["keep_runs"] == Path("older")
    assert calls[-1]["only"] is None
    for bad in ("0", "two"):
        with pytest.raises(SystemExit):
            cli.main([*common, "--workers", bad])
        assert f"--workers: expected a positive integer, got '{bad}'" in capsys.readouterr().err
    # GRID after --only is taken as a pattern: said, with what to do, before anything runs.
    count = len(calls)
    assert cli.main(["experiment", *only, path]) == 2
    assert f"--only takes every word after it, and took {path!r}: give GRID first" in (
        capsys.readouterr().err
    )
    assert cli.main(["experiment"]) == 2
    assert "GRID: expected a grid file, got none\n" in capsys.readouterr().err
    assert len(calls) == count


def test_the_command_refuses_a_bad_torch_thread_count_before_any_run(
    tmp_path, monkeypatch, capsys
) -> None:
    from mlagents_modelreg import cli

    fake = FakeRuns({}).install(monkeypatch)
    monkeypatch.setenv("MLAGENTS_MODELREG_TORCH_THREADS", "two")
    path = str(_grid(tmp_path, GOOD))
    assert cli.main(["experiment", path, "--results-dir", str(tmp_path / "r")]) == 1
    assert capsys.readouterr().err == (
        "mlagents-modelreg experiment: MLAGENTS_MODELREG_TORCH_THREADS: expected a positive "
        "integer (torch threads per trainer process), got 'two'\n"
    )
    assert fake.started == []


def test_a_restored_run_kept_again_elsewhere_is_whole(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = RunsWithStatus({}).install(monkeypatch)
    run_grid(grid, tmp_path / "a", keep_runs=tmp_path / "k1", **QUIET)
    run_grid(grid, tmp_path / "b", keep_runs=tmp_path / "k1", **QUIET)  # all restored
    run_grid(grid, tmp_path / "b", keep_runs=tmp_path / "k2", **QUIET)  # the folder moved
    target = tmp_path / "k2" / "3dball" / "3DBallHard-transfer-s0"
    assert sorted(str(p.relative_to(target)) for p in target.rglob("*") if p.is_file()) == [
        "3DBallHard.onnx",
        "3DBallHard/events.out.tfevents.1.vm.1.0",
        "run_logs/training_status.json",
    ]
    fake.started.clear()
    run_grid(grid, tmp_path / "c", keep_runs=tmp_path / "k2", **QUIET)
    assert fake.started == []


def test_a_keep_that_failed_is_done_by_the_next_invocation(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = RunsWithStatus({}).install(monkeypatch)
    keep, lines, failures = tmp_path / "kept", [], []
    real_keep = experiment.keep_run

    def fails_once(run_dir: Path, keep_dir: Path, *, is_source: bool) -> Path:
        if run_dir.name == "3DBall-source-s0" and not failures:
            failures.append(run_dir.name)
            (keep_dir / run_dir.name / "3DBall").mkdir(parents=True)  # an older, partial copy
            raise OSError("No space left on device")
        return real_keep(run_dir, keep_dir, is_source=is_source)

    monkeypatch.setattr(experiment, "keep_run", fails_once)
    run_grid(grid, tmp_path / "a", print_line=lines.append, run_reports=False, keep_runs=keep)
    assert any(
        "3DBall-source-s0: curve or kept copy not written (No space left" in line for line in lines
    )
    lines.clear()
    run_grid(grid, tmp_path / "a", print_line=lines.append, run_reports=False, keep_runs=keep)
    assert any(line.startswith("3DBall-source-s0: kept in ") for line in lines)
    fake.started.clear()
    run_grid(grid, tmp_path / "fresh", print_line=lambda _: None, run_reports=False, keep_runs=keep)
    assert fake.started == []


def test_only_gives_a_time_aligned_target_its_finished_unselected_source(
    tmp_path, monkeypatch
) -> None:
    from mlagents_modelreg.research import alignment_rollouts

    grid = load_grid(_grid(tmp_path, GOOD.replace("[transfer, single]", "[time_aligned]")))
    fake = FakeRuns({}).install(monkeypatch)
    seeds: list[int] = []

    def write_alignment(source: str, *, out: Path, seed: int, **_: Any) -> str:
        out.write_bytes(b"pairs")
        seeds.append(seed)
        return "pairs written"

    monkeypatch.setattr(alignment_rollouts, "write_alignment", write_alignment)
    run_grid(grid, tmp_path / "r", only=["3DBall-source-s0"], **QUIET)
    run_grid(grid, tmp_path / "r", only=["3DBallHard-time_aligned-s0"], **QUIET)
    assert seeds == [0]
    assert fake.started == ["3DBall-source-s0", "3DBallHard-time_aligned-s0"]


def test_only_on_a_fresh_folder_takes_the_kept_source_and_counts_the_selected_runs(
    tmp_path, monkeypatch
) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = RunsWithStatus({}).install(monkeypatch)
    keep = tmp_path / "kept"
    run_grid(grid, tmp_path / "a", keep_runs=keep, only=["3DBall-source-s0"], **QUIET)
    fake.started.clear()
    lines: list[str] = []
    run_grid(
        grid,
        tmp_path / "b",
        print_line=lines.append,
        run_reports=False,
        keep_runs=keep,
        only=["3DBallHard-*-s0"],
    )
    assert sorted(fake.started) == ["3DBallHard-single-s0", "3DBallHard-transfer-s0"]
    assert "3DBall-source-s0: taken from " in lines[0]
    assert [line[:15] for line in lines if line.startswith("[")] == [
        "[1/2 done, 0 fa",
        "[2/2 done, 0 fa",
    ]


def test_only_accepts_a_finished_target_whose_source_is_gone(tmp_path, monkeypatch) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = RunsWithStatus({}).install(monkeypatch)
    keep = tmp_path / "kept"
    run_grid(grid, tmp_path / "a", keep_runs=keep, only=["*-s0"], **QUIET)
    import shutil

    shutil.rmtree(keep / "3dball" / "3DBall-source-s0")  # kept targets, source lost
    fake.started.clear()
    run_grid(grid, tmp_path / "b", keep_runs=keep, only=["3DBallHard-*-s0"], **QUIET)
    assert fake.started == []


def test_a_results_folder_another_live_grid_holds_is_refused_before_any_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from test_folder_lock import _holder_process

    from mlagents_modelreg.runtime.folder_lock import GRID_LOCK

    grid = load_grid(_grid(tmp_path, GOOD))
    results = tmp_path / "results"
    results.mkdir()
    fake = FakeRuns({}).install(monkeypatch)
    holder = _holder_process(results, GRID_LOCK)
    try:
        with pytest.raises(GridError, match=f"held by pid {holder.pid} on host .*twice"):
            run_grid(grid, results, **QUIET)
    finally:
        holder.kill()
        holder.wait()
    assert fake.started == []
    # Its holder gone, the folder is taken over (with a warning) and the grid runs.
    lines: list[str] = []
    assert run_grid(grid, results, print_line=lines.append, run_reports=False) == []
    assert any(f"stale lock: pid {holder.pid}" in line for line in lines)
    assert not (results / GRID_LOCK).exists()


def test_a_run_another_process_holds_is_not_started_nor_retried_and_its_targets_wait(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    fake = FakeRuns({}).install(monkeypatch)
    held = "3DBall-source-s0"
    real_run = fake.run

    def run(spec: RunSpec, *, results_dir: Path, **kwargs: Any) -> RunResult:
        if spec.run_id == held:
            note = "not started: pid 99 on host h trains it"
            return RunResult(spec, runs.HELD, 0.0, results_dir / held, results_dir / "x.log", note)
        return real_run(spec, results_dir=results_dir, **kwargs)

    monkeypatch.setattr(runs, "run", run)
    lines: list[str] = []
    failures = run_grid(grid, tmp_path / "results", print_line=lines.append, run_reports=False)
    assert {f.spec.run_id for f in failures} == {held, "3DBallHard-transfer-s0"}
    assert sum(held in line and "NOT STARTED, not started: pid 99" in line for line in lines) == 1
    assert "3DBallHard-transfer-s0" not in fake.started


def test_the_grids_own_report_is_strict_and_names_the_unreadable_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    grid = load_grid(_grid(tmp_path, GOOD))
    FakeRuns({}).install(monkeypatch)
    folder = tmp_path / "results" / "3dball"
    folder.mkdir(parents=True)
    (folder / "3DBallHard-single-s0.csv").write_text("steps,return\n1000,1.0\n2000,x\n")
    lines: list[str] = []
    with pytest.raises(GridError, match="report of 3dball refused"):
        run_grid(grid, tmp_path / "results", print_line=lines.append)
    assert any(f"{folder / '3DBallHard-single-s0.csv'}:3: expected" in line for line in lines)
    assert not (folder / "report").exists()


def test_a_ctrl_c_the_grid_does_not_pass_on_ends_with_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from mlagents_modelreg import cli

    def interrupted(*args: Any, **kwargs: Any) -> list[RunResult]:
        raise KeyboardInterrupt

    monkeypatch.setattr(experiment, "run_grid", interrupted)
    grid = _grid(tmp_path, GOOD)
    command = ["experiment", str(grid), "--results-dir", str(tmp_path / "r"), "--ray", "local"]
    assert cli.main(command) == 130
    error = capsys.readouterr().err
    assert error.strip().splitlines()[-1].startswith("mlagents-modelreg experiment: interrupted")
    assert "Traceback" not in error


def test_a_full_disk_stops_the_grid_with_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import errno

    from mlagents_modelreg import cli

    def full(*args: Any, **kwargs: Any) -> list[RunResult]:
        raise OSError(errno.ENOSPC, "No space left on device", "r/3dball/logs/x.log")

    monkeypatch.setattr(experiment, "run_grid", full)
    command = ["experiment", str(_grid(tmp_path, GOOD)), "--results-dir", str(tmp_path / "r")]
    assert cli.main(command) == 1
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("mlagents-modelreg experiment: No space left on device while writing")
    assert "r/3dball/logs/x.log: the grid stopped" in last


def test_a_grids_update_backend_reaches_every_run_and_a_scenarios_own_wins(
    tmp_path: Path,
) -> None:
    text = GOOD.replace("retries: 1\n", "retries: 1\nupdate_backend: mlagents\n")
    (plan,) = load_grid(_grid(tmp_path, text)).scenarios
    sources, targets = plan_runs(plan)
    assert all(run.overrides == {"update_backend": "mlagents"} for run in sources + targets)
    own = text + "    overrides: {update_backend: fast, regularizer_weight: 2.0}\n"
    (plan,) = load_grid(_grid(tmp_path, own)).scenarios
    sources, targets = plan_runs(plan)
    assert all(s.overrides == {"update_backend": "mlagents"} for s in sources)
    assert all(
        t.overrides == {"update_backend": "fast", "regularizer_weight": 2.0} for t in targets
    )
    (plain,) = load_grid(_grid(tmp_path, GOOD)).scenarios
    sources, targets = plan_runs(plain)
    assert all(run.overrides is None for run in sources + targets)
    bad = GOOD.replace("retries: 1\n", "retries: 1\nupdate_backend: gpu\n")
    with pytest.raises(GridError, match=r"grid.yaml:4: update_backend: expected one of"):
        load_grid(_grid(tmp_path, bad))


def test_the_grids_behind_the_results_keep_mlagents_update_path() -> None:
    """docs/results was trained on ML-Agents' update code: its grids rerun it bit for bit."""
    for name in ("3dball", "3dball_reuse", "cartpole", "halfcheetah", "halfcheetah_200k"):
        (plan, *_) = load_grid(GRIDS / f"{name}.yaml").scenarios
        sources, targets = plan_runs(plan)
        assert {run.overrides["update_backend"] for run in sources + targets} == {"mlagents"}


def test_a_finished_run_line_tells_its_cost_when_the_run_recorded_it(tmp_path: Path) -> None:
    spec = RunSpec(config="3DBall.yaml", env="3DBall", run_id="src", max_steps=2000)
    recorded, unrecorded = tmp_path / "recorded", tmp_path / "unrecorded"
    writer = SummaryWriter(str(recorded / "3DBall"))
    (recorded / "configuration.yaml").write_text(
        "behaviors:\n  3DBall:\n    hyperparameters:\n      buffer_init_steps: 1000\n"
    )
    for step, pace in ((1000, 150.0), (2000, 50.0)):
        writer.add_scalar(STEPS_PER_SECOND_TAG, pace, step)
        writer.add_scalar(PEAK_MEMORY_TAG, 2048.0, step)
    writer.close()
    lines: list[str] = []
    progress = experiment.Progress(2, 1, lines.append)
    for run_dir in (recorded, unrecorded):
        progress.ended(RunResult(spec, 0, 40.0, run_dir, tmp_path / "log"), final=True)
    assert lines[0].startswith(
        "[1/2 done, 0 failed] src: ok, 40 s, 75.0 steps/s (50.0 once updates run), peak memory "
        "2.00 GiB (up to step 2000);"
    )
    assert lines[1].startswith("[2/2 done, 0 failed] src: ok, 40 s; about")


def test_a_source_tag_names_sources_that_train_otherwise_and_their_targets_load_them(
    tmp_path: Path,
) -> None:
    text = GOOD + "    source_overrides: {regularizer_weight: 1.0}\n    source_tag: lambdaone\n"
    (plan,) = load_grid(_grid(tmp_path, text)).scenarios
    sources, targets = plan_runs(plan)
    assert [s.run_id for s in sources] == ["3DBall-sourcelambdaone-s0", "3DBall-sourcelambdaone-s1"]
    assert {s.overrides["regularizer_weight"] for s in sources} == {1.0}
    transfer = next(t for t in targets if t.run_id == "3DBallHard-transfer-s0")
    assert transfer.transfer_from == transfer.after == "3DBall-sourcelambdaone-s0"
    with pytest.raises(GridError, match=r"source_tag"):
        load_grid(_grid(tmp_path, GOOD + "    source_tag: not-a-tag\n"))

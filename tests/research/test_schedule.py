"""runs.Schedule and run_parallel's order: a target starts once its own source is done."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from mlagents_modelreg.research import runs
from mlagents_modelreg.research.runs import NOT_STARTED, RunResult, RunSpec, Schedule, run_parallel


def _spec(run_id: str, after: str | None = None) -> RunSpec:
    return RunSpec("3DBall.yaml", "3DBall", run_id, 1000, after=after)


SOURCES = [_spec(f"source-s{seed}") for seed in range(3)]
TARGETS = [_spec(f"target-s{seed}", after=f"source-s{seed}") for seed in range(3)]


def test_a_target_starts_once_its_own_source_is_done_not_all_sources() -> None:
    schedule = Schedule(SOURCES + TARGETS)
    assert [schedule.pop_ready(), schedule.pop_ready()] == [0, 1]  # two workers: s0, s1
    assert schedule.end(0, succeeded=True) == []
    assert schedule.pop_ready() == 2  # source s2, the first in the list that may start
    assert schedule.end(1, succeeded=True) == []
    assert schedule.pop_ready() == 3  # target s0 while source s2 still runs
    assert schedule.pop_ready() == 4  # target s1 (a third worker would take it)
    assert schedule.pop_ready() is None  # target s2 waits for source s2
    assert schedule.end(2, succeeded=True) == []
    assert schedule.pop_ready() == 5
    assert not schedule


def test_the_runs_behind_a_failed_run_do_not_start() -> None:
    chain = [_spec("a"), _spec("b", after="a"), _spec("c", after="b"), _spec("d")]
    schedule = Schedule(chain)
    assert schedule.pop_ready() == 0
    assert schedule.pop_ready() == 3
    assert schedule.end(0, succeeded=False) == [1, 2]
    assert not schedule


def test_an_after_outside_the_list_is_taken_as_done() -> None:
    schedule = Schedule([_spec("target-s0", after="source-s0")])  # its source finished earlier
    assert schedule.pop_ready() == 0


class _FakeRun:
    """Stands in for runs.run: records the order, fails the run ids it is given."""

    def __init__(self, failing: set[str]) -> None:
        self.failing = failing
        self.started: list[str] = []

    def __call__(self, spec: RunSpec, *, results_dir: Path, base_port: int, **_: Any) -> RunResult:
        self.started.append(spec.run_id)
        code = 1 if spec.run_id in self.failing else 0
        return RunResult(spec, code, 1.0, results_dir / spec.run_id, results_dir / "x.log")


def test_run_parallel_reports_the_targets_of_a_failed_source_as_not_started(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fake = _FakeRun({"source-s1"})
    monkeypatch.setattr(runs, "run", fake)
    prepared: list[str] = []
    ended: list[str] = []
    results = run_parallel(
        SOURCES + TARGETS,
        results_dir=tmp_path,
        base_port=5000,
        workers=2,
        on_done=lambda result: ended.append(result.spec.run_id),
        before_start=lambda spec: prepared.append(spec.run_id),
    )
    assert [r.spec.run_id for r in results] == [s.run_id for s in SOURCES + TARGETS]
    assert [r.returncode for r in results] == [0, 1, 0, 0, NOT_STARTED, 0]
    assert "target-s1" not in fake.started and sorted(prepared) == sorted(fake.started)
    assert sorted(ended) == sorted(s.run_id for s in SOURCES + TARGETS)
    log = results[4].log_path.read_text()
    assert log == "not started: it waits for source-s1, which failed\n"
    for source, target in zip(SOURCES, TARGETS, strict=True):
        if target.run_id in fake.started:
            assert fake.started.index(source.run_id) < fake.started.index(target.run_id)


@pytest.mark.parametrize(
    "runs_in_a_cycle",
    [[_spec("a", after="a")], [_spec("a", after="b"), _spec("b", after="a")]],
)
def test_runs_that_wait_for_each_other_are_refused_before_any_starts(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, runs_in_a_cycle: list[RunSpec]
) -> None:
    fake = _FakeRun(set())
    monkeypatch.setattr(runs, "run", fake)
    specs = [_spec("independent"), *runs_in_a_cycle]
    with pytest.raises(ValueError, match="after: expected a run that does not wait for 'a'"):
        run_parallel(specs, results_dir=tmp_path, base_port=5000)
    assert fake.started == []


def test_an_error_in_one_run_is_its_failure_and_the_others_are_still_reported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def run(spec: RunSpec, *, results_dir: Path, **_: Any) -> RunResult:
        if spec.run_id == "source-s0":
            raise OSError("disk full")
        return RunResult(spec, 0, 1.0, results_dir / spec.run_id, results_dir / "x.log")

    monkeypatch.setattr(runs, "run", run)
    ended: list[str] = []
    results = run_parallel(
        SOURCES + TARGETS,
        results_dir=tmp_path,
        base_port=5000,
        on_done=lambda result: ended.append(result.spec.run_id),
    )
    assert [r.returncode for r in results] == [1, 0, 0, NOT_STARTED, 0, 0]
    assert sorted(ended) == sorted(s.run_id for s in SOURCES + TARGETS)
    log = results[0].log_path.read_text()
    assert "OSError: disk full" in log
    assert "the run could not be started or waited for" in log

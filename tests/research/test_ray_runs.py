"""Grid runs as Ray tasks: what travels to a task, and real runs through `--ray local`."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from mlagents_modelreg.research import ray_runs, runs
from mlagents_modelreg.research.runs import RunSpec

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
pytestmark = pytest.mark.e2e


def _source_run(root: Path) -> None:
    behaviour = root / "src" / "3DBall"
    behaviour.mkdir(parents=True)
    (behaviour / "checkpoint.pt").write_bytes(b"weights")
    (behaviour / "events.out.tfevents.1").write_bytes(b"curves")
    (root / "src" / "configuration.yaml").write_text("behaviors: {}\n")
    (root / "src" / "alignment-3DBallHard.npz").write_bytes(b"pairs")


def test_a_target_takes_its_sources_checkpoint_and_pairs_and_nothing_else(tmp_path: Path):
    root = tmp_path.resolve()
    _source_run(root)
    pairs = root / "src" / "alignment-3DBallHard.npz"
    spec = RunSpec(
        "3DBallHard_time_aligned.yaml",
        "3DBallHard",
        "tgt",
        100,
        transfer_from="src",
        overrides={"alignment_data": str(pairs)},
    )
    inputs = ray_runs._inputs(spec, root)
    assert sorted(p.relative_to(root).as_posix() for p in inputs) == [
        "src/3DBall/checkpoint.pt",
        "src/alignment-3DBallHard.npz",
        "src/configuration.yaml",
    ]
    task_dir = tmp_path / "task"
    ray_runs._unpack(ray_runs._pack(root, inputs), task_dir)
    moved = ray_runs._relocated(spec, root, task_dir)
    assert Path(moved.overrides["alignment_data"]).read_bytes() == b"pairs"
    assert not (task_dir / "src" / "3DBall" / "events.out.tfevents.1").exists()


def test_a_resumed_run_takes_its_whole_folder(tmp_path: Path):
    root = tmp_path.resolve()
    _source_run(root)
    spec = RunSpec("3DBall.yaml", "3DBall", "src", 100, resume=True)
    assert ray_runs._inputs(spec, root) == [root / "src"]
    pairs = str(root / "src" / "alignment-3DBallHard.npz")
    target = RunSpec(
        "3DBallHard_time_aligned.yaml",
        "3DBallHard",
        "tgt",
        100,
        resume=True,
        overrides={"alignment_data": pairs},
    )
    assert root / "src" / "alignment-3DBallHard.npz" not in ray_runs._inputs(target, root)


def test_without_ray_the_command_says_how_to_install_it(monkeypatch, tmp_path, capsys):
    import builtins

    from mlagents_modelreg import cli

    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray":
            raise ImportError("No module named 'ray'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    grid = tmp_path / "grid.yaml"
    grid.write_text("name: g\nscenarios:\n  3dball:\n    methods: [single]\n    seeds: [0]\n")
    status = cli.main(["experiment", str(grid), "--results-dir", str(tmp_path), "--ray", "local"])
    assert status == 1
    assert "pip install 'mlagents-modelreg[ray]'" in capsys.readouterr().err


def test_runs_through_a_local_ray_instance_come_back_into_the_results_folder(tmp_path: Path):
    pytest.importorskip("ray")
    results = tmp_path / "results"
    source = RunSpec("3DBall.yaml", "3DBall", "src", 240, summary_freq=120)
    target = RunSpec(
        "3DBallHard_transfer.yaml",
        "3DBallHard",
        "tgt",
        240,
        transfer_from="src",
        summary_freq=120,
    )
    broken = RunSpec("3DBall.yaml", "3DBall", "broken", 240, overrides={"latent_size": 0})
    ended: list[str] = []
    sigterm = signal.getsignal(signal.SIGTERM)
    disconnect = ray_runs.connect(ray_runs.LOCAL)
    try:
        first = ray_runs.run_parallel_on_ray(
            [source, broken],
            results_dir=results,
            base_port=7400,
            on_done=lambda r: ended.append(r.spec.run_id),
        )
        (second,) = ray_runs.run_parallel_on_ray([target], results_dir=results, base_port=7500)
    finally:
        disconnect()
    assert signal.getsignal(signal.SIGTERM) is sigterm  # Ray's handler is gone again
    assert [r.returncode for r in first] == [0, 1] and sorted(ended) == ["broken", "src"]
    assert (results / "src" / "3DBall.onnx").is_file()
    assert "latent_size: expected an integer >= 1, got 0" in first[1].log_path.read_text()
    assert second.returncode == 0, second.log_path.read_text()[-2000:]
    assert (results / "tgt" / "3DBallHard.onnx").is_file()
    assert (results / "configs" / "tgt.yaml").is_file()
    # The same run here, outside Ray: the same episodes (runs are deterministic per seed).
    local = runs.run(source, results_dir=tmp_path / "local", base_port=7600)
    assert local.returncode == 0
    episodes = Path("src") / "3DBall" / "episodes.csv"
    assert (tmp_path / "local" / episodes).read_text() == (results / episodes).read_text()

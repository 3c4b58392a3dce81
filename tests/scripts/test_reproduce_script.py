"""scripts/reproduce.py: flags become a one-scenario grid; summaries from committed curves."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from mlagents_modelreg.research.experiment import load_grid, plan_runs

REPO_ROOT = Path(__file__).resolve().parents[2]
_SPEC = importlib.util.spec_from_file_location("reproduce", REPO_ROOT / "scripts" / "reproduce.py")
assert _SPEC is not None and _SPEC.loader is not None
reproduce = importlib.util.module_from_spec(_SPEC)
sys.modules["reproduce"] = reproduce
_SPEC.loader.exec_module(reproduce)


def test_the_flags_become_a_grid_with_the_variants_run_ids(tmp_path: Path) -> None:
    args = reproduce._parser().parse_args(
        [
            "3dball",
            "--seeds",
            "0",
            "1",
            "--methods",
            "transfer",
            "--tag",
            "detached",
            "--target-steps",
            "5000",
            "--summary-freq",
            "1000",
        ]
    )
    path = tmp_path / "grid.yaml"
    path.write_text(reproduce.grid_text(args, {"detach_next_latent": True}))
    (plan,) = load_grid(path).scenarios
    sources, targets = plan_runs(plan)
    assert [s.run_id for s in sources] == ["3DBall-source-s0", "3DBall-source-s1"]
    assert [t.run_id for t in targets] == [
        "3DBallHard-transferdetached-s0",
        "3DBallHard-transferdetached-s1",
    ]
    # ML-Agents' update path unless --update-backend says otherwise: what reproduces docs/results.
    assert targets[0].overrides == {"update_backend": "mlagents", "detach_next_latent": True}
    assert sources[0].overrides == {"update_backend": "mlagents"}
    assert {t.max_steps for t in targets} == {5000}
    assert {s.summary_freq for s in sources + targets} == {1000}


def test_alignment_pairs_reach_the_grid_of_a_tagged_time_aligned_variant(tmp_path: Path) -> None:
    flags = ["cartpole", "--methods", "time_aligned_reuse", "--tag", "p20k"]
    args = reproduce._parser().parse_args([*flags, "--alignment-pairs", "20000"])
    path = tmp_path / "grid.yaml"
    path.write_text(reproduce.grid_text(args, {}))
    (plan,) = load_grid(path).scenarios
    assert plan.alignment_pairs == 20000


def _curve(folder: Path, run_id: str, value: float) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    rows = ["episodes,return"] + [f"{i},{value}" for i in range(1, 101)]
    (folder / f"{run_id}.csv").write_text("\n".join(rows) + "\n")


def test_a_summary_is_remade_from_committed_curves_of_the_runs_asked_for(
    tmp_path: Path, capsys
) -> None:
    curves = tmp_path / "curves"
    for seed, (transfer, single) in enumerate([(40.0, 20.0), (50.0, 10.0), (60.0, 30.0)]):
        _curve(curves, f"CartPolePixelsV0-transfer-s{seed}", transfer)
        _curve(curves, f"CartPolePixelsV0-single-s{seed}", single)
        _curve(curves, f"CartPolePixelsV0-singlepaperhead-s{seed}", 99.0)  # not asked for
    status = reproduce.main(
        [
            "cartpole",
            "--seeds",
            "0",
            "1",
            "2",
            "--report-at",
            "50",
            "100",
            "--summarize-only",
            "--curves-dir",
            str(curves),
            "--results-dir",
            str(tmp_path / "r"),
        ]
    )
    assert status == 0
    summary = (tmp_path / "r" / "summary.md").read_text()
    assert summary.startswith("# CartPoleV0 -> CartPolePixelsV0")
    assert "| CartPolePixelsV0-transfer | 3 | 50.0 [" in summary
    assert "| CartPolePixelsV0-single | 3 | 20.0 [" in summary
    assert "singlepaperhead" not in summary
    assert (tmp_path / "r" / "curves.png").is_file()
    assert "wrote" in capsys.readouterr().out


def test_a_folder_with_runs_is_continued_only_with_resume(tmp_path: Path) -> None:
    (tmp_path / "cartpole" / "CartPoleV0-source-s0").mkdir(parents=True)
    with pytest.raises(SystemExit):
        reproduce.main(["cartpole", "--seeds", "0", "--results-dir", str(tmp_path)])


def test_bad_flags_are_refused_before_anything_runs(tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit):
        reproduce.main(["3dball", "--tag", "my-variant", "--results-dir", str(tmp_path)])
    assert "tag: expected letters and digits" in capsys.readouterr().err
    assert not (tmp_path / "3dball").exists()

"""scripts/training_diagnostics.py: the regulariser's diagnostics of runs, from their logs."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from torch.utils.tensorboard import SummaryWriter

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "training_diagnostics.py"


def _load():
    spec = importlib.util.spec_from_file_location("training_diagnostics", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_row_per_behaviour_with_first_and_last_values_and_the_return(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    behavior = tmp_path / "Env-transfer-s0" / "Env"
    writer = SummaryWriter(str(behavior))
    for step, cosine in ((1000, 0.9), (2000, 0.8), (3000, 0.7)):
        writer.add_scalar("Latent/Mean Pairwise Cosine", cosine, step)
        writer.add_scalar("Losses/Transition Loss", cosine / 100, step)
    writer.close()
    rows = ["step,return"] + [f"{10 * i},{float(i)}" for i in range(1, 21)]
    (behavior / "episodes.csv").write_text("\n".join(rows) + "\n")
    assert _load().main([str(tmp_path / "Env-transfer-s0"), "--at-episode", "20"]) == 0
    row = capsys.readouterr().out.splitlines()[-1]
    # cosine 0.9 -> 0.7, no spread or reward tags, transition 0.009 -> 0.007, mean of 11..20
    assert row == "| Env-transfer-s0 | 0.9 -> 0.7 | - | 0.009 -> 0.007 | - | 15.5 |"

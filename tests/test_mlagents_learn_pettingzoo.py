"""mlagents-learn on a PettingZoo env of two behaviours: one sac_modelreg, one dqn_modelreg."""

from __future__ import annotations

from pathlib import Path

import onnxruntime
import pytest
import yaml
from mlagents_learn_helpers import hunt_launcher, mlagents_learn

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
pytestmark = pytest.mark.e2e

TESTS = Path(__file__).resolve().parent


def _behaviour(trainer_type: str, **hyperparameters: object) -> dict:
    return {
        "trainer_type": trainer_type,
        "hyperparameters": {
            "batch_size": 32,
            "buffer_size": 2000,
            "buffer_init_steps": 50,
            "latent_size": 8,
            **hyperparameters,
        },
        "network_settings": {"hidden_units": 16, "num_layers": 1},
        "max_steps": 300,
        "summary_freq": 100,
        "time_horizon": 16,
    }


def test_two_behaviours_train_and_each_writes_its_onnx(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PYTHONPATH", str(TESTS))  # the launcher imports fixtures.parallel_envs
    launcher = hunt_launcher(tmp_path)
    config = tmp_path / "hunt.yaml"
    behaviours = {
        "Hunt_hunter": _behaviour("sac_modelreg", steps_per_update=10.0),
        "Hunt_prey": _behaviour("dqn_modelreg", exploration_steps=200),
    }
    config.write_text(yaml.safe_dump({"behaviors": behaviours}))
    completed = mlagents_learn(config, launcher, "hunt", tmp_path, timeout=240)
    output = completed.stdout + completed.stderr
    assert completed.returncode == 0, output[-3000:]
    for behaviour, output_name in [
        ("Hunt_hunter", "deterministic_continuous_actions"),
        ("Hunt_prey", "deterministic_discrete_actions"),
    ]:
        onnx_file = tmp_path / "hunt" / f"{behaviour}.onnx"
        assert onnx_file.exists(), sorted(p.name for p in (tmp_path / "hunt").iterdir())
        outputs = [o.name for o in onnxruntime.InferenceSession(str(onnx_file)).get_outputs()]
        assert output_name in outputs
    log = (tmp_path / "hunt" / "run_logs" / "Player-0.log").read_text()
    assert "serving 'Hunt_hunter'" in log and "serving 'Hunt_prey'" in log

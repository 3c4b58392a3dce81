"""Stock ML-Agents trainers (ppo, sac, poca) next to ours in one run, exporting ONNX Unity reads."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import onnxruntime
import pytest
import yaml
from mlagents_learn_helpers import hunt_launcher, mlagents_learn

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
pytestmark = pytest.mark.e2e

TESTS = Path(__file__).resolve().parent
#: Outputs of ML-Agents' ModelSerializer that Unity's inference engine reads.
COMMON_OUTPUTS = {"version_number", "memory_size"}
CONTINUOUS_OUTPUTS = {"continuous_actions", "deterministic_continuous_actions"}
DISCRETE_OUTPUTS = {"discrete_actions", "deterministic_discrete_actions"}


def _behaviour(trainer_type: str, **hyperparameters: object) -> dict:
    return {
        "trainer_type": trainer_type,
        "hyperparameters": {"batch_size": 32, "buffer_size": 256, **hyperparameters},
        "network_settings": {"hidden_units": 16, "num_layers": 1},
        "max_steps": 400,
        "summary_freq": 100,
        "checkpoint_interval": 200,
        "time_horizon": 16,
    }


MODELREG = {"buffer_init_steps": 50, "latent_size": 8}
CASES = {
    "stock-sac-with-dqn_modelreg": {
        "Hunt_hunter": _behaviour("sac", buffer_init_steps=50),
        "Hunt_prey": _behaviour("dqn_modelreg", exploration_steps=200, **MODELREG),
    },
    "stock-ppo-with-sac_modelreg": {
        "Hunt_hunter": _behaviour("sac_modelreg", steps_per_update=10.0, **MODELREG),
        "Hunt_prey": _behaviour("ppo"),
    },
    # POCA reads the group ids that the host sends (one team per behaviour and copy).
    "stock-poca-with-sac_modelreg": {
        "Hunt_hunter": _behaviour("sac_modelreg", steps_per_update=10.0, **MODELREG),
        "Hunt_prey": _behaviour("poca"),
    },
}


def _check_onnx(path: Path, expected_outputs: set[str]) -> None:
    assert [opset.version for opset in onnx.load(str(path)).opset_import] == [9]
    session = onnxruntime.InferenceSession(str(path))
    names = {output.name for output in session.get_outputs()}
    assert COMMON_OUTPUTS | expected_outputs <= names, names
    feeds = {}
    for model_input in session.get_inputs():
        shape = [1 if not isinstance(d, int) else d for d in model_input.shape]
        feeds[model_input.name] = np.ones(shape, dtype=np.float32)
    (version,) = session.run(["version_number"], feeds)
    assert float(np.ravel(version)[0]) == 3.0


@pytest.mark.parametrize("case", sorted(CASES))
def test_stock_trainer_next_to_ours_trains_and_exports(
    case: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PYTHONPATH", str(TESTS))  # the launcher imports fixtures.parallel_envs
    launcher = hunt_launcher(tmp_path)
    config = tmp_path / "mixed.yaml"
    config.write_text(yaml.safe_dump({"behaviors": CASES[case]}))
    completed = mlagents_learn(config, launcher, "mixed", tmp_path, timeout=240)
    output = completed.stdout + completed.stderr
    assert completed.returncode == 0, output[-3000:]
    assert "onnxscript" not in output
    run = tmp_path / "mixed"
    _check_onnx(run / "Hunt_hunter.onnx", CONTINUOUS_OUTPUTS)
    _check_onnx(run / "Hunt_prey.onnx", DISCRETE_OUTPUTS)
    # The checkpoint at checkpoint_interval was exported too (where stock trainers crashed).
    assert list((run / "Hunt_hunter").glob("Hunt_hunter-*.onnx"))
    assert list((run / "Hunt_prey").glob("Hunt_prey-*.onnx"))
    assert not list(run.rglob("*.onnx.data"))

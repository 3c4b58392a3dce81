"""The trainers learn: the shipped source configs reach a return threshold (slow tier).

Runs are deterministic per seed; the thresholds sit well below what the seeds reached in the
measured runs (docs/results/), so a failure means learning broke, not bad luck.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from mlagents_learn_helpers import free_port

from mlagents_modelreg.research.curves import read_curve
from mlagents_modelreg.research.runs import RunSpec, run
from mlagents_modelreg.trainers.episode_log import read_episode_returns

#: Each trains for minutes (up to about 10 on a loaded 2-core machine): past pytest's default
#: timeout of this project.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(3600)]


def test_dqn_modelreg_learns_cartpole_from_state(tmp_path: Path) -> None:
    # CartPole.yaml, seed 0 reached a 10-episode mean of 181.5 at episode 100 (the sources of
    # docs/results/cartpole/); the threshold is 100 within 120 episodes.
    spec = RunSpec(
        "CartPole.yaml", "CartPoleV0", "learns", max_steps=60000, seed=0, stop_after_episodes=120
    )
    result = run(spec, results_dir=tmp_path, base_port=free_port())
    assert result.returncode == 0, result.log_path.read_text()[-2000:]
    returns = read_episode_returns(str(result.run_dir / "CartPoleV0"))[:120]
    means = [sum(returns[i - 10 : i]) / 10 for i in range(10, len(returns) + 1)]
    assert max(means) >= 100, means[-10:]


def test_sac_modelreg_learns_3dball(tmp_path: Path) -> None:
    # 3DBall.yaml (the fork's settings) reached the maximum (100) by 48-66k steps on every
    # measured seed; the threshold is a mean return of 50 by 72k steps.
    spec = RunSpec("3DBall.yaml", "3DBall", "learns", max_steps=72000, seed=0, summary_freq=6000)
    result = run(spec, results_dir=tmp_path, base_port=free_port())
    assert result.returncode == 0, result.log_path.read_text()[-2000:]
    curve = read_curve(str(result.run_dir / "3DBall"))
    assert max(curve.values) >= 50, list(zip(curve.steps, curve.values, strict=True))

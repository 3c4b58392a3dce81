"""Where the repository's shipped files are: trainer configs, env launchers and results."""

from __future__ import annotations

from pathlib import Path

#: The repository root (the package is installed editable from it).
REPO_ROOT = Path(__file__).resolve().parents[1]
#: The shipped trainer configurations (`trainer_configs/*.yaml`, grids in `grids/`).
CONFIG_DIR = REPO_ROOT / "trainer_configs"
#: The env launchers that `mlagents-learn --env=` takes (`envs/NAME` + `NAME.env.yaml`).
ENV_DIR = REPO_ROOT / "envs"
#: The default `--results-dir` of the demo and the experiments.
RESULTS_DIR = REPO_ROOT / "results"

"""docs/results/mujoco/latent_alignment.py: the held-out R^2 of a ridge regression."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
_SPEC = importlib.util.spec_from_file_location(
    "latent_alignment", REPO_ROOT / "docs" / "results" / "mujoco" / "latent_alignment.py"
)
assert _SPEC is not None and _SPEC.loader is not None
latent_alignment = importlib.util.module_from_spec(_SPEC)
sys.modules["latent_alignment"] = latent_alignment
_SPEC.loader.exec_module(latent_alignment)


def test_a_linear_image_scores_one_and_independent_noise_about_zero() -> None:
    rng = np.random.default_rng(0)
    inputs = rng.normal(size=(2000, 8))
    mapped = inputs @ rng.normal(size=(8, 4)) + 3.0
    assert latent_alignment.held_out_r2(inputs, mapped, ridge=1e-9) == pytest.approx(1.0)
    noise = rng.normal(size=(2000, 4))
    assert abs(latent_alignment.held_out_r2(inputs, noise)) < 0.02


def test_half_the_variance_explained_scores_a_half() -> None:
    rng = np.random.default_rng(1)
    inputs = rng.normal(size=(20000, 1))
    targets = inputs + rng.normal(size=(20000, 1))  # var 2, of which 1 explained
    assert latent_alignment.held_out_r2(inputs, targets) == pytest.approx(0.5, abs=0.02)

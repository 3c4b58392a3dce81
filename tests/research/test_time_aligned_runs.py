"""The time-aligned baseline end to end: align a trained 3DBall source, then train on it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from mlagents_envs.base_env import (
    ActionSpec,
    BehaviorSpec,
    DimensionProperty,
    ObservationSpec,
    ObservationType,
)
from mlagents_learn_helpers import REPO, mlagents_learn, tiny_config

from mlagents_modelreg import cli
from mlagents_modelreg.method.networks import eval_mode
from mlagents_modelreg.research.alignment_rollouts import collect_alignment
from mlagents_modelreg.research.inspect_source import load_source_run
from mlagents_modelreg.research.rollouts import rebuild_policy, rebuild_with_critic_encoders
from mlagents_modelreg.trainers.time_aligned import AlignmentData

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
pytestmark = pytest.mark.e2e

BALL = REPO / "envs" / "3DBall"
BALL_HARD = REPO / "envs" / "3DBallHard"


@pytest.fixture(scope="module")
def source(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 3DBall source trained for 1200 steps (its results folder)."""
    results = tmp_path_factory.mktemp("results")
    config = tiny_config("3DBall.yaml", results / "source.yaml", max_steps=1200)
    run = mlagents_learn(config, BALL, "src", results)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    return results


def test_replaying_in_the_same_environment_pairs_each_observation_with_its_own_latent(
    source: Path,
) -> None:
    run = load_source_run("src", str(source))
    data = collect_alignment(run, BALL, BALL, pairs=300, seed=4)
    assert data.meta["mismatched_steps"] == 0
    assert data.pairs >= 300 and data.meta["source_decisions"] == data.pairs
    with torch.no_grad():
        spec = _spec_of(data)
        policy = rebuild_policy(run.checkpoint.path, run.config, run.behavior, spec)
        with eval_mode(policy.actor.network_body):
            own = policy.actor.network_body.encode([torch.as_tensor(data.observations[0])])
    np.testing.assert_allclose(own.numpy(), data.source_latents, atol=1e-6)


def _spec_of(data: AlignmentData) -> BehaviorSpec:
    observation = ObservationSpec(
        data.observations[0].shape[1:],
        (DimensionProperty.NONE,),
        ObservationType.DEFAULT,
        "VectorSensor",
    )
    return BehaviorSpec([observation], ActionSpec.create_continuous(2))


def test_align_then_train_a_time_aligned_target(source: Path, tmp_path: Path, capsys) -> None:
    pairs = tmp_path / "pairs" / "alignment-3DBallHard.npz"
    status = cli.main(
        [
            "align",
            "src",
            "--results-dir",
            str(source),
            "--source-env",
            str(BALL),
            "--target-env",
            str(BALL_HARD),
            "--pairs",
            "400",
            "--out",
            str(pairs),
        ]
    )
    printed = capsys.readouterr().out
    assert status == 0, printed
    assert "0 steps whose agents differed" in printed and pairs.is_file()
    # 3DBallHard's noisy observations are all distinct: any latent can be reached.
    assert "0.0% of the pairs share their target observation with another pair: no " in printed
    assert "below L_align 0.00000" in printed
    data = AlignmentData.load(pairs)
    assert [o.shape[1:] for o in data.observations] == [(27,), (18,)]
    assert data.latent_size == 8

    config = tiny_config(
        "3DBallHard_time_aligned.yaml",
        tmp_path / "target.yaml",
        max_steps=300,
        alignment_data=str(pairs),
        alignment_epochs=60,
    )
    with_normalisation = yaml.safe_load(config.read_text())
    with_normalisation["behaviors"]["3DBallHard"]["network_settings"]["normalize"] = True
    config.write_text(yaml.safe_dump(with_normalisation))
    run = mlagents_learn(config, BALL_HARD, "aligned", tmp_path)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    # The normalisers saw the pairs before the encoder was fitted, then the run's steps.
    saved = torch.load(tmp_path / "aligned" / "3DBallHard" / "checkpoint.pt", weights_only=True)
    steps = [
        value.item()
        for key, value in saved["Policy"].items()
        if key.endswith("normalizer.normalization_steps")
    ]
    assert steps and min(steps) > data.pairs
    summary = json.loads((tmp_path / "aligned" / "3DBallHard" / "alignment.json").read_text())
    assert summary["epochs"] == 60 and summary["pairs"] == data.pairs
    assert summary["last_loss"] < summary["first_loss"]
    assert "time-aligned pre-training" in run.stdout + run.stderr


def test_a_target_with_pairs_for_other_observations_stops_before_training(
    source: Path, tmp_path: Path
) -> None:
    wrong = tmp_path / "wrong.npz"
    AlignmentData([np.zeros((4, 8), np.float32)], np.zeros((4, 8), np.float32)).save(wrong)
    config = tiny_config(
        "3DBallHard_time_aligned.yaml", tmp_path / "target.yaml", alignment_data=str(wrong)
    )
    run = mlagents_learn(config, BALL_HARD, "aligned", tmp_path)
    assert run.returncode != 0
    output = run.stdout + run.stderr
    assert "hyperparameters.alignment_data" in output
    assert "expected target observations of shapes [(27,), (18,)]" in output
    assert not (tmp_path / "aligned" / "3DBallHard" / "checkpoint.pt").exists()


def test_a_reuse_target_distils_the_source_policy_while_it_fits_the_pairs(
    source: Path, tmp_path: Path
) -> None:
    run = load_source_run("src", str(source))
    pairs = tmp_path / "alignment-3DBallHard.npz"
    collect_alignment(run, BALL, BALL_HARD, pairs=300, seed=4).save(pairs)
    config = tiny_config(
        "3DBallHard_time_aligned_reuse.yaml",
        tmp_path / "target.yaml",
        max_steps=200,
        transfer_from=str(run.checkpoint.path),
        alignment_data=str(pairs),
        alignment_epochs=200,
        alignment_head_weight=1.0,
    )
    trained = mlagents_learn(config, BALL_HARD, "distilled", tmp_path)
    assert trained.returncode == 0, trained.stdout[-2000:] + trained.stderr[-2000:]
    summary = json.loads((tmp_path / "distilled" / "3DBallHard" / "alignment.json").read_text())
    assert summary["epochs"] == 200
    # The head's divergence reached the pre-training: one per batch, sampled every 100. Its fall is
    # tested where it is deterministic (tests/trainers/test_time_aligned.py); here a 1200-step
    # source's head is near uniform, so the divergence starts near its floor (~0.002) and one
    # batch's first against its last is noise (it failed once at 0.001909 vs 0.001898).
    sampled = summary["head_loss_every_100"]
    assert sorted(sampled) == ["0", "100"] and all(loss >= 0 for loss in sampled.values())
    assert summary["first_head_loss"] == sampled["0"] and np.isfinite(summary["last_head_loss"])
    assert "the source head's divergence" in trained.stdout + trained.stderr


def test_a_source_with_latent_q_networks_gives_its_critics_latents_and_a_reuse_target_uses_them(
    tmp_path: Path,
) -> None:
    latent_critics = {"latent_q_networks": True, "regularize_critic": True}
    config = tiny_config("3DBall.yaml", tmp_path / "source.yaml", max_steps=600, **latent_critics)
    trained = mlagents_learn(config, BALL, "qsrc", tmp_path)
    assert trained.returncode == 0, trained.stdout[-2000:] + trained.stderr[-2000:]
    run = load_source_run("qsrc", str(tmp_path))
    same = collect_alignment(run, BALL, BALL, pairs=200, seed=4)
    assert sorted(same.critic_latents) == ["q1", "q2", "value"]
    # Each critic's latents are its own encoder's of the recorded observations.
    _, encoders = rebuild_with_critic_encoders(
        run.checkpoint.path, run.config, run.behavior, _spec_of(same)
    )
    observations = [torch.as_tensor(same.observations[0])]
    with torch.no_grad():
        for name in ("q1", "q2", "value"):
            own = encoders[name].encode(observations).numpy()
            np.testing.assert_allclose(own, same.critic_latents[name], atol=1e-6)
    assert not np.allclose(same.critic_latents["q1"], same.source_latents, atol=1e-3)

    pairs = tmp_path / "alignment-3DBallHard.npz"
    collect_alignment(run, BALL, BALL_HARD, pairs=200, seed=4).save(pairs)
    target = tiny_config(
        "3DBallHard_time_aligned_reuse.yaml",
        tmp_path / "target.yaml",
        max_steps=300,
        transfer_from=str(run.checkpoint.path),
        alignment_data=str(pairs),
        alignment_epochs=100,
        **latent_critics,
    )
    reused = mlagents_learn(target, BALL_HARD, "qreuse", tmp_path)
    assert reused.returncode == 0, reused.stdout[-2000:] + reused.stderr[-2000:]
    target_state = torch.load(
        tmp_path / "qreuse" / "3DBallHard" / "checkpoint.pt", weights_only=True
    )["Optimizer:q_network"]
    assert "q2_network.network_body.latent_layer.weight" in target_state
    summary = json.loads((tmp_path / "qreuse" / "3DBallHard" / "alignment.json").read_text())
    assert summary["last_loss"] < summary["first_loss"]
    # A file without the critics' latents is refused before training, naming what it lacks.
    plain = tmp_path / "plain.npz"
    data = AlignmentData.load(pairs)
    AlignmentData(data.observations, data.source_latents).save(plain)
    refused = mlagents_learn(
        tiny_config(
            "3DBallHard_time_aligned_reuse.yaml",
            tmp_path / "refused.yaml",
            transfer_from=str(run.checkpoint.path),
            alignment_data=str(plain),
            **latent_critics,
        ),
        BALL_HARD,
        "refused",
        tmp_path,
    )
    assert refused.returncode != 0
    assert "source_latent_q1" in refused.stdout + refused.stderr

"""The time-aligned baseline's loss, its pairs file and the encoder pre-training."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from torch import nn

from mlagents_modelreg.regularizer import alignment_loss, normalize_latent
from mlagents_modelreg.time_aligned import AlignmentData, AlignmentDataError, pretrain_encoders


def test_the_alignment_loss_is_zero_on_equal_latents_and_sends_no_gradient_to_the_source():
    latent = normalize_latent(torch.randn(5, 4)).requires_grad_(True)
    source = normalize_latent(torch.randn(5, 4)).requires_grad_(True)
    assert alignment_loss(latent.detach(), latent.detach()).item() == 0.0
    loss = alignment_loss(latent, source)
    assert loss.item() == pytest.approx(((latent - source) ** 2).mean().item())
    loss.backward()
    assert source.grad is None
    assert latent.grad is not None and latent.grad.abs().sum() > 0


def test_the_alignment_loss_refuses_latents_of_other_shapes():
    with pytest.raises(ValueError, match=r"expected the shape of latent \(5, 4\), got \(5, 3\)"):
        alignment_loss(torch.zeros(5, 4), torch.zeros(5, 3))


def _frames(count: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.integers(0, 256, size=(count, 3, 8, 8)) / np.float32(255)).astype(np.float32)


def test_pairs_come_back_bit_for_bit_with_frames_stored_as_uint8(tmp_path: Path):
    vector = np.random.default_rng(1).normal(size=(6, 5)).astype(np.float32)
    latents = normalize_latent(torch.randn(6, 4)).numpy()
    data = AlignmentData([_frames(6), vector], latents, {"seed": 3})
    data.save(tmp_path / "pairs.npz")
    with np.load(tmp_path / "pairs.npz") as stored:
        assert stored["observation_0"].dtype == np.uint8
        assert stored["observation_1"].dtype == np.float32
        assert json.loads(str(stored["meta"]))["seed"] == 3
    loaded = AlignmentData.load(tmp_path / "pairs.npz")
    assert loaded.pairs == 6 and loaded.latent_size == 4
    np.testing.assert_array_equal(loaded.observations[0], data.observations[0])
    np.testing.assert_array_equal(loaded.observations[1], vector)
    np.testing.assert_array_equal(loaded.source_latents, latents)
    assert loaded.meta["seed"] == 3 and loaded.meta["pairs"] == 6


def test_rows_that_do_not_match_the_latents_are_refused():
    with pytest.raises(ValueError, match=r"observations\[0\]: expected 3 rows .* got 2"):
        AlignmentData([np.zeros((2, 4), np.float32)], np.zeros((3, 2), np.float32))


def test_bad_files_are_named_with_what_is_wrong(tmp_path: Path):
    with pytest.raises(AlignmentDataError, match="missing.npz: alignment file not found"):
        AlignmentData.load(tmp_path / "missing.npz")
    (tmp_path / "text.npz").write_text("not numpy")
    with pytest.raises(AlignmentDataError, match=r"text.npz: expected an alignment file"):
        AlignmentData.load(tmp_path / "text.npz")
    np.savez(tmp_path / "other.npz", weights=np.zeros(3))
    with pytest.raises(AlignmentDataError, match=r"other.npz: .* missing \['source_latent'"):
        AlignmentData.load(tmp_path / "other.npz")


def test_pairs_made_for_other_observations_or_latents_do_not_fit():
    data = AlignmentData([np.zeros((4, 6), np.float32)], np.zeros((4, 8), np.float32))
    data.check_fits("f.npz", [(6,)], 8)
    with pytest.raises(AlignmentDataError, match=r"f.npz: expected target observations of shapes"):
        data.check_fits("f.npz", [(27,), (18,)], 8)
    with pytest.raises(AlignmentDataError, match=r"expected source latents of size 16 .* got 8"):
        data.check_fits("f.npz", [(6,)], 16)


class _Encoder(nn.Module):
    """phi(o) = normalise(W o), with a head the pre-training must leave alone."""

    def __init__(self) -> None:
        super().__init__()
        self.latent_layer = nn.Linear(6, 4)
        self.policy_head = nn.Linear(4, 4)

    def encode(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        return normalize_latent(self.latent_layer(inputs[0]))

    def encoder_parameters(self) -> list[nn.Parameter]:
        return list(self.latent_layer.parameters())


def test_pretraining_fits_the_encoder_to_reachable_source_latents_and_leaves_the_head():
    torch.manual_seed(0)
    observations = torch.randn(512, 6)
    teacher = nn.Linear(6, 4)
    with torch.no_grad():
        latents = normalize_latent(teacher(observations))
    data = AlignmentData([observations.numpy()], latents.numpy())
    encoder = _Encoder().eval()
    head_before = [p.clone() for p in encoder.policy_head.parameters()]
    result = pretrain_encoders(
        [encoder], data, epochs=400, batch_size=64, learning_rate=1e-2, seed=0
    )
    assert len(result.losses) == 400 and result.pairs == 512
    assert result.losses[-1] < 0.02 * result.losses[0]
    assert not encoder.training  # the mode it had
    for before, after in zip(head_before, encoder.policy_head.parameters(), strict=True):
        assert torch.equal(before, after)
    summary = result.summary()
    assert summary["epochs"] == 400 and summary["last_loss"] == result.losses[-1]
    spread = ((latents - latents.mean(dim=0)) ** 2).mean().item()
    assert summary["mean_latent_loss"] == pytest.approx(spread, rel=1e-5)
    assert sorted(map(int, summary["loss_every_100"])) == [0, 100, 200, 300]


def test_pretraining_draws_full_batches_from_fewer_pairs():
    data = AlignmentData([np.ones((3, 6), np.float32)], np.full((3, 4), 0.5, np.float32))
    result = pretrain_encoders([_Encoder()], data, epochs=2, batch_size=256, learning_rate=1e-3)
    assert len(result.losses) == 2 and result.pairs == 3

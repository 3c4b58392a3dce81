"""The time-aligned baseline's loss, its pairs file and the encoder pre-training."""

from __future__ import annotations

import copy
import json
from contextlib import contextmanager
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from mlagents_envs.base_env import (
    ActionSpec,
    ActionTuple,
    BehaviorSpec,
    DecisionSteps,
    DimensionProperty,
    ObservationSpec,
    ObservationType,
    TerminalSteps,
)
from torch import nn

from mlagents_modelreg.method.kickstart import softened_q_kl
from mlagents_modelreg.method.regularizer import alignment_loss, normalize_latent
from mlagents_modelreg.trainers.time_aligned import (
    AlignmentData,
    AlignmentDataError,
    AlignmentResult,
    indistinct_pairs,
    pretrain_encoders,
)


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


def test_a_save_that_fails_half_way_leaves_the_earlier_pairs_whole(tmp_path: Path, monkeypatch):
    path = tmp_path / "pairs.npz"
    AlignmentData([np.ones((3, 2), np.float32)], np.ones((3, 4), np.float32)).save(path)
    real_savez = np.savez_compressed

    def savez_then_fail(file, **arrays):
        real_savez(file, **arrays)
        file.truncate(10)  # what a kill in the middle of the write leaves
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", savez_then_fail)
    with pytest.raises(KeyboardInterrupt):
        AlignmentData([np.zeros((5, 2), np.float32)], np.zeros((5, 4), np.float32)).save(path)
    assert AlignmentData.load(path).pairs == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pairs.npz"]


def test_rows_that_do_not_match_the_latents_are_refused():
    with pytest.raises(ValueError, match=r"observations\[0\]: expected 3 rows .* got 2"):
        AlignmentData([np.zeros((2, 4), np.float32)], np.zeros((3, 2), np.float32))


def test_bad_files_are_named_with_what_is_wrong(tmp_path: Path):
    with pytest.raises(AlignmentDataError, match=r"missing\.npz: alignment file not found"):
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
    # Random observations are all distinct: an encoder may reach every latent.
    assert summary["least_loss"] == 0.0 and summary["indistinct_share"] == 0.0


def test_pairs_with_equal_observations_set_the_least_loss_any_encoder_can_reach():
    # Two cameras and a blank frame: rows 0, 2 and 4 look the same (both observations) and
    # have different latents; row 1 and 3 share the first observation only.
    first = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], np.float32)
    second = np.array([[0.0], [1.0], [0.0], [2.0], [0.0]], np.float32)
    latents = np.array([[1, 0], [0, 1], [0, 1], [0.6, 0.8], [1, 0]], np.float32)
    share, least = indistinct_pairs([first, second], latents)
    assert share == pytest.approx(3 / 5)
    # The best unit latent for rows 0, 2, 4 points along their mean (2/3, 1/3); rows 1 and 3
    # are told apart. Checked against a fine search over the unit circle.
    group = latents[[0, 2, 4]].astype(np.float64)
    angles = np.linspace(0, 2 * np.pi, 200001)
    circle = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    best = min(((group[:, None, :] - circle[None]) ** 2).sum(axis=(0, 2)))
    assert least == pytest.approx(best / latents.size, rel=1e-6)
    assert least > ((group - group.mean(axis=0)) ** 2).sum() / latents.size  # the mean is no unit
    assert indistinct_pairs([first, second], np.tile(latents[:1], (5, 1)))[1] == pytest.approx(0)


def test_pretraining_draws_full_batches_from_fewer_pairs():
    class CountingEncoder(_Encoder):
        def __init__(self) -> None:
            super().__init__()
            self.batch_sizes: list[int] = []

        def encode(self, inputs: list[torch.Tensor]) -> torch.Tensor:
            self.batch_sizes.append(len(inputs[0]))
            return super().encode(inputs)

    data = AlignmentData([np.ones((3, 6), np.float32)], np.full((3, 4), 0.5, np.float32))
    encoder = CountingEncoder()
    result = pretrain_encoders([encoder], data, epochs=2, batch_size=256, learning_rate=1e-3)
    assert len(result.losses) == 2 and result.pairs == 3
    assert encoder.batch_sizes == [256, 256]


def _distillation_case() -> tuple[AlignmentData, nn.Linear, torch.Tensor]:
    """Pairs whose source latents a linear encoder can reach, and a head acting on them."""
    torch.manual_seed(3)
    observations = torch.randn(512, 6)
    with torch.no_grad():
        latents = normalize_latent(nn.Linear(6, 4)(observations))
    head = nn.Linear(4, 2)
    return AlignmentData([observations.numpy()], latents.numpy()), head, observations


def _divergence_on_all_pairs(
    encoder: _Encoder, head: nn.Linear, data: AlignmentData, observations: torch.Tensor
) -> float:
    with torch.no_grad():
        latent = encoder.encode([observations])
        return softened_q_kl(head(torch.as_tensor(data.source_latents)), head(latent), 0.1).item()


def test_distillation_fits_what_the_frozen_head_does_and_leaves_the_head_without_gradients():
    data, head, observations = _distillation_case()
    head_before = copy.deepcopy(head.state_dict())

    def divergence(latent: torch.Tensor, source_latent: torch.Tensor) -> torch.Tensor:
        return softened_q_kl(head(source_latent), head(latent), 0.1)

    fitted = {}
    for weight in (0.0, 1.0):
        torch.manual_seed(0)
        encoder = _Encoder()
        result = pretrain_encoders(
            [encoder],
            data,
            epochs=60,
            batch_size=64,
            learning_rate=1e-2,
            head_divergence=divergence,
            head_weight=weight,
        )
        fitted[weight] = (_divergence_on_all_pairs(encoder, head, data, observations), result)
    plain, distilled = fitted[0.0][1], fitted[1.0][1]
    assert plain.head_losses == [] and "last_head_loss" not in plain.summary()
    assert len(distilled.head_losses) == 60
    assert distilled.head_losses[-1] < 0.5 * distilled.head_losses[0]
    summary = distilled.summary()
    assert summary["last_head_loss"] == distilled.head_losses[-1]
    assert sorted(map(int, summary["head_loss_every_100"])) == [0]
    # The same batches and start: the distilled encoder acts more like the source under the head.
    assert fitted[1.0][0] < 0.7 * fitted[0.0][0]
    for key, value in head.state_dict().items():
        assert torch.equal(value, head_before[key])
    assert all(p.grad is None for p in head.parameters())


def test_a_head_weight_without_a_divergence_is_refused():
    data, _, _ = _distillation_case()
    with pytest.raises(ValueError, match="expected a head_divergence, got none"):
        pretrain_encoders(
            [_Encoder()], data, epochs=1, batch_size=8, learning_rate=1e-3, head_weight=1.0
        )


# --- collect_alignment on fake environments: which agents decide at which step --------------

#: Agents asking for a decision at each step: a step with none, a reordered one, one missing.
SCHEDULE = [[0, 1], [], [1, 0], [0], [1], [0, 1]]


class _FakeEnv:
    """Agents whose state x moves by their action; the target observes (2x, t), the source
    (x, t); the reward is x. Seeded start: x = seed + agent id."""

    def __init__(self, *, target: bool, seed: int, schedule: list[list[int]]) -> None:
        self.target, self.schedule, self.t = target, schedule, 0
        self.x = {0: float(seed), 1: float(seed) + 1.0}
        observation = ObservationSpec((2,), (DimensionProperty.NONE,), ObservationType.DEFAULT, "o")
        self.spec = BehaviorSpec([observation], ActionSpec.create_continuous(1))
        self.behavior_specs = {"Agent?team=0": self.spec}
        self.actions: list[tuple[int, list[int], np.ndarray]] = []

    def reset(self) -> None:
        pass

    def get_steps(self, _name: str) -> tuple[DecisionSteps, TerminalSteps]:
        agents = self.schedule[self.t] if self.t < len(self.schedule) else []
        if not agents:
            return DecisionSteps.empty(self.spec), TerminalSteps.empty(self.spec)
        scale = 2.0 if self.target else 1.0
        obs = np.array([[scale * self.x[a], float(self.t)] for a in agents], np.float32)
        rewards = np.array([self.x[a] for a in agents], np.float32)
        ids = np.array(agents, np.int32)
        zeros = np.zeros(len(agents), np.int32)
        return (
            DecisionSteps([obs], rewards, ids, None, zeros, np.zeros(len(agents), np.float32)),
            TerminalSteps.empty(self.spec),
        )

    def set_actions(self, _name: str, action: ActionTuple) -> None:
        agents = self.schedule[self.t]
        self.actions.append((self.t, list(agents), action.continuous.copy()))
        for agent, value in zip(agents, action.continuous[:, 0], strict=True):
            self.x[agent] += float(value)

    def step(self) -> None:
        self.t += 1


class _SourceBody(nn.Module):
    def encode(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        return normalize_latent(inputs[0])


class _SourceCriticBody(nn.Module):
    """A critic encoder of another latent than the actor's: normalise(x, -t)."""

    def encode(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        return normalize_latent(inputs[0] * torch.tensor([1.0, -1.0]))


class _SourcePolicy:
    actor = SimpleNamespace(network_body=_SourceBody())

    def get_action(self, decisions: DecisionSteps) -> SimpleNamespace:
        # Agent 0 moves by +0.5, agent 1 by -0.25: a replay with the wrong agent shows.
        moves = np.array([[0.5] if a == 0 else [-0.25] for a in decisions.agent_id], np.float32)
        return SimpleNamespace(env_action=ActionTuple(continuous=moves))


def _collect(monkeypatch, target_schedule: list[list[int]], pairs: int = 6):
    from mlagents_modelreg.launchers import via_host
    from mlagents_modelreg.research import alignment_rollouts
    from mlagents_modelreg.research.inspect_source import SourceRun

    envs: list[_FakeEnv] = []

    @contextmanager
    def started(launcher: Path, _logs: str, *, seed: int):
        env = _FakeEnv(
            target=launcher.name == "target",
            seed=seed,
            schedule=target_schedule if launcher.name == "target" else SCHEDULE,
        )
        envs.append(env)
        yield env

    monkeypatch.setattr(via_host, "started_via_host", started)
    monkeypatch.setattr(
        alignment_rollouts,
        "rebuild_with_critic_encoders",
        lambda *_: (_SourcePolicy(), {"q1": _SourceCriticBody()}),
    )
    run = SourceRun(SimpleNamespace(path="src.pt"), "Agent", "sac_modelreg", "learn", 60, {"x": 1})
    data = alignment_rollouts.collect_alignment(
        run, Path("source"), Path("target"), pairs=pairs, seed=3
    )
    return data, envs


def test_replayed_actions_follow_each_agent_across_empty_and_reordered_steps(monkeypatch):
    data, (source, target) = _collect(monkeypatch, SCHEDULE)
    assert data.meta["source_decisions"] == 6 and data.pairs == 6
    assert data.meta["mismatched_steps"] == 0 and data.meta["reward_mismatched_steps"] == 0
    # Each target agent got the action its source twin took at that step.
    assert [(t, a) for t, a, _ in target.actions] == [(t, a) for t, a, _ in source.actions]
    for (_, _, theirs), (_, _, ours) in zip(source.actions, target.actions, strict=True):
        np.testing.assert_array_equal(theirs, ours)
    # Each pair: the target sees (2x, t), the source latent is normalise(x, t) of that state.
    observed = data.observations[0]
    expected = normalize_latent(torch.as_tensor(observed * np.array([0.5, 1.0], np.float32)))
    np.testing.assert_allclose(data.source_latents, expected.numpy(), atol=1e-6)
    # A critic's latents come from the same source states, pair by pair.
    critic = normalize_latent(torch.as_tensor(observed * np.array([0.5, -1.0], np.float32)))
    np.testing.assert_allclose(data.critic_latents["q1"], critic.numpy(), atol=1e-6)


def test_steps_whose_agents_differ_are_counted_and_left_out(monkeypatch):
    other = [[0, 1], [], [1], [0], [1], [0, 1]]  # at step 2 agent 0 asks for no decision
    data, _ = _collect(monkeypatch, other)
    assert data.meta["mismatched_steps"] == 1
    assert data.pairs == 5 and data.critic_latents["q1"].shape == data.source_latents.shape
    # Agent 0 missed its step-2 action, so from then on its state and rewards differ.
    assert data.meta["reward_mismatched_steps"] >= 1


def test_the_log_line_gives_the_scales_and_the_floor_only_where_pairs_look_alike():
    plain = AlignmentResult(
        losses=[0.5, 0.25, 0.125], pairs=40, mean_latent_loss=0.3, least_loss=0.0
    )
    line = plain.describe(encoders=1)
    assert line == (
        "time-aligned pre-training, 40 pairs, 3 batches: L_align 0.50000 -> 0.12500 "
        "(for the actor's latents the mean source latent would give 0.30000)"
    )
    alike = AlignmentResult(
        losses=[0.5, 0.2],
        pairs=40,
        mean_latent_loss=0.3,
        least_loss=0.1875,
        indistinct_share=0.306,
        head_losses=[0.9, 0.09],
    )
    line = alike.describe(encoders=3)
    assert ", summed over 3 encoders (for the actor's latents" in line
    assert "; 30.6% of the pairs share their observation with another, so no encoder " in line
    assert "goes below 0.18750)" in line
    assert line.endswith("; the source head's divergence 0.9000 -> 0.0900")

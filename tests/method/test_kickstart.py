"""Kickstarting's and policy distillation's math alone: the KLs and the weight's schedule."""

from __future__ import annotations

import pytest
import torch

from mlagents_modelreg.method.kickstart import gaussian_kl, kickstart_weight_at, softened_q_kl


def test_the_divergence_of_a_policy_from_itself_is_zero() -> None:
    mean, std = torch.randn(32, 2), torch.rand(32, 2) + 0.1
    assert gaussian_kl(mean, std, mean, std).item() == pytest.approx(0.0, abs=1e-6)


def test_the_divergence_matches_torch_distributions() -> None:
    teacher = torch.distributions.Normal(torch.randn(16, 3), torch.rand(16, 3) + 0.2)
    student = torch.distributions.Normal(torch.randn(16, 3), torch.rand(16, 3) + 0.2)
    expected = torch.distributions.kl_divergence(teacher, student).sum(-1).mean()
    got = gaussian_kl(teacher.mean, teacher.stddev, student.mean, student.stddev)
    assert got.item() == pytest.approx(expected.item(), rel=1e-5)


def test_only_the_student_gets_gradients() -> None:
    teacher_mean = torch.randn(8, 2, requires_grad=True)
    student_mean = torch.randn(8, 2, requires_grad=True)
    std = torch.ones(8, 2)
    gaussian_kl(teacher_mean, std, student_mean, std).backward()
    assert teacher_mean.grad is None
    assert student_mean.grad is not None and student_mean.grad.abs().sum() > 0


def test_the_weight_falls_linearly_to_zero() -> None:
    assert kickstart_weight_at(0, 2.0, 100) == 2.0
    assert kickstart_weight_at(50, 2.0, 100) == 1.0
    assert kickstart_weight_at(150, 2.0, 100) == 0.0
    assert kickstart_weight_at(10, 0.0, 100) == 0.0
    assert kickstart_weight_at(10, 2.0, 0) == 0.0


def test_softened_q_kl_is_zero_for_the_same_q_values_and_matches_torch() -> None:
    teacher, student = torch.randn(16, 3), torch.randn(16, 3)
    assert softened_q_kl(teacher, teacher, 0.1).item() == pytest.approx(0.0, abs=1e-6)
    expected = torch.distributions.kl_divergence(
        torch.distributions.Categorical(logits=teacher / 0.1),
        torch.distributions.Categorical(logits=student / 0.1),
    ).mean()
    assert softened_q_kl(teacher, student, 0.1).item() == pytest.approx(expected.item(), rel=1e-5)


def test_softened_q_kl_ignores_the_level_and_a_small_temperature_goes_after_the_ranking() -> None:
    teacher = torch.tensor([[1.0, 1.2]])
    # The same margins 10 higher: the level is TD learning's business, not the fit's.
    assert softened_q_kl(teacher, teacher + 10.0, 0.01).item() == pytest.approx(0.0, abs=1e-5)
    ranked_alike, ranked_wrongly = torch.tensor([[0.0, 0.1]]), torch.tensor([[0.1, 0.0]])
    assert softened_q_kl(teacher, ranked_alike, 0.01) < 1.0
    assert softened_q_kl(teacher, ranked_wrongly, 0.01) > 10.0


def test_softened_q_kl_gives_only_the_student_gradients_and_refuses_bad_input() -> None:
    teacher = torch.randn(8, 2, requires_grad=True)
    student = torch.randn(8, 2, requires_grad=True)
    softened_q_kl(teacher, student, 0.5).backward()
    assert teacher.grad is None
    assert student.grad is not None and student.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="temperature: expected a number > 0, got 0"):
        softened_q_kl(teacher, student, 0)
    with pytest.raises(ValueError, match="expected the shape of teacher_q"):
        softened_q_kl(teacher, torch.zeros(8, 3), 0.5)

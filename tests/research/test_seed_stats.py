"""Statistics over seeds, on numbers with known answers."""

import math

import numpy as np
import pytest

from mlagents_modelreg.research.seed_stats import (
    mean_interval,
    rank_test_greater,
    rank_test_two_sided,
    smallest_rank_test_p,
)


def test_interval_of_known_values() -> None:
    # mean 2, sample std 1, n 3: half width = t_{0.975, 2} * 1 / sqrt(3) = 4.3027 / 1.7321.
    interval = mean_interval([1.0, 2.0, 3.0])
    assert interval.mean == pytest.approx(2.0)
    assert interval.high - interval.mean == pytest.approx(4.302653 / math.sqrt(3), rel=1e-5)
    assert interval.mean - interval.low == pytest.approx(interval.high - interval.mean)
    assert interval.count == 3
    assert str(interval) == "2.0 [-0.5, 4.5]"


def test_interval_leaves_out_nan_and_handles_one_or_no_value() -> None:
    assert mean_interval([5.0, math.nan]).count == 1
    single = mean_interval([5.0])
    assert (single.low, single.mean, single.high) == (5.0, 5.0, 5.0)
    assert str(single) == "5.0 (1 seed)"
    empty = mean_interval([math.nan])
    assert empty.count == 0 and math.isnan(empty.mean) and str(empty) == "n/a"


def test_wider_confidence_gives_a_wider_interval() -> None:
    values = [1.0, 4.0, 2.0, 8.0]
    narrow, wide = mean_interval(values, 0.8), mean_interval(values, 0.99)
    assert wide.high - wide.low > narrow.high - narrow.low
    with pytest.raises(ValueError, match="confidence: expected"):
        mean_interval(values, 1.0)


def test_rank_test_of_separated_and_identical_samples() -> None:
    # All 5 treated above all 5 baseline: exact one-sided p = 1 / C(10, 5) = 1 / 252.
    assert rank_test_greater([6, 7, 8, 9, 10], [1, 2, 3, 4, 5]) == pytest.approx(1 / 252)
    assert rank_test_greater([1, 2, 3, 4, 5], [6, 7, 8, 9, 10]) == pytest.approx(1.0)
    assert math.isnan(rank_test_greater([], [1.0]))


def test_the_smallest_p_value_is_that_of_fully_separated_samples() -> None:
    assert smallest_rank_test_p([2.0], [1.0]) == 0.5 == rank_test_greater([2.0], [1.0])
    assert smallest_rank_test_p([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]) == pytest.approx(1 / 20)
    assert smallest_rank_test_p(
        [1.0, 1.1, 1.2, 1.3, 1.4], [0.5, 0.6, 0.7, 0.8, 0.9]
    ) == pytest.approx(1 / 252)
    assert smallest_rank_test_p([9.0, 8.0], [1.0, 2.0, 3.0, 4.0, 5.0]) == pytest.approx(1 / 21)
    assert smallest_rank_test_p([1.0, math.nan], [0.0]) == 0.5
    assert math.isnan(smallest_rank_test_p([], [1.0]))


def test_with_ties_the_smallest_p_value_is_never_above_the_observed_one() -> None:
    # Returns capped at a task's maximum tie; scipy's tie-corrected test then goes below
    # 1 / C(n + m, n) (here 1/6).
    observed = rank_test_greater([1.0, 1.0], [0.0, 0.0])
    assert observed < 1 / 6
    assert smallest_rank_test_p([1.0, 1.0], [0.0, 0.0]) == pytest.approx(observed)
    assert smallest_rank_test_p([0.0, 1.0], [1.0, 0.0]) == pytest.approx(observed)
    rng = np.random.default_rng(0)
    for _ in range(200):
        treated = list(rng.integers(0, 3, rng.integers(1, 6)).astype(float))
        baseline = list(rng.integers(0, 3, rng.integers(1, 6)).astype(float))
        floor = smallest_rank_test_p(treated, baseline)
        assert floor <= rank_test_greater(treated, baseline) + 1e-12


def test_two_sided_rank_test_has_the_known_answers() -> None:
    # Five seeds each, fully separated: the exact two-sided p is 2 / C(10, 5) = 2 / 252.
    assert rank_test_two_sided([6, 7, 8, 9, 10], [1, 2, 3, 4, 5]) == pytest.approx(2 / 252)
    assert rank_test_two_sided([1, 2, 3, 4, 5], [6, 7, 8, 9, 10]) == pytest.approx(2 / 252)
    assert rank_test_two_sided([1.0, 3.0], [2.0, 4.0]) == pytest.approx(1.0 - 1 / 6 * 2)
    assert math.isnan(rank_test_two_sided([], [1.0]))

"""Statistics over seeds: means with confidence intervals and one-sided rank tests.

No ML-Agents import: the experiment scripts and the tests use it on plain numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from scipy import stats


@dataclass(frozen=True)
class Interval:
    """The mean of some values and a confidence interval for it.

    Attributes:
        mean: Sample mean (NaN when there are no values).
        low: Lower end of the interval (the mean itself for a single value, which prints
            without an interval).
        high: Upper end of the interval.
        count: How many values (NaNs are left out).
    """

    mean: float
    low: float
    high: float
    count: int

    def __str__(self) -> str:
        if self.count == 0:
            return "n/a"
        if self.count == 1:  # an interval of zero width would read as certainty
            return f"{self.mean:.1f} (1 seed)"
        return f"{self.mean:.1f} [{self.low:.1f}, {self.high:.1f}]"


def _finite(values: Sequence[float]) -> list[float]:
    return [float(v) for v in values if not math.isnan(v)]


def mean_interval(values: Sequence[float], confidence: float = 0.95) -> Interval:
    """Mean and Student-t confidence interval of the mean (NaNs left out).

    Args:
        values: One value per seed.
        confidence: Coverage of the interval, in (0, 1).

    Returns:
        The interval; with one value its ends are the value, with none everything is NaN.
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence: expected a number in (0, 1), got {confidence!r}")
    kept = _finite(values)
    if not kept:
        return Interval(math.nan, math.nan, math.nan, 0)
    mean = sum(kept) / len(kept)
    if len(kept) == 1:
        return Interval(mean, mean, mean, 1)
    sem = stats.sem(kept)
    half_width = sem * stats.t.ppf(0.5 + confidence / 2, len(kept) - 1)
    return Interval(mean, mean - half_width, mean + half_width, len(kept))


def _rank_test(treated: Sequence[float], baseline: Sequence[float], alternative: str) -> float:
    treated, baseline = _finite(treated), _finite(baseline)
    if not treated or not baseline:
        return math.nan
    return float(stats.mannwhitneyu(treated, baseline, alternative=alternative).pvalue)


def rank_test_greater(treated: Sequence[float], baseline: Sequence[float]) -> float:
    """p-value of a one-sided Mann-Whitney U test that `treated` is larger than `baseline`.

    Args:
        treated: One value per seed of the method under test.
        baseline: One value per seed of the baseline.

    Returns:
        The p-value (exact for small samples without ties); NaN when a side is empty.
    """
    return _rank_test(treated, baseline, "greater")


def rank_test_two_sided(treated: Sequence[float], baseline: Sequence[float]) -> float:
    """p-value of a two-sided Mann-Whitney U test that `treated` and `baseline` differ.

    Args and returns as :func:`rank_test_greater`.
    """
    return _rank_test(treated, baseline, "two-sided")


def smallest_rank_test_p(treated: Sequence[float], baseline: Sequence[float]) -> float:
    """The smallest p-value :func:`rank_test_greater` can give for these seeds' values.

    It is the p-value of the most extreme arrangement of the pooled values: the largest ones
    all treated. Without ties that is 1 / C(n + m, n) (1 and 1 seeds: 0.5; 3 and 3: 0.05; 5 and
    5: 0.004); with ties scipy's tie-corrected test applies, and its floor is lower.

    Args:
        treated: One value per seed of the method under test.
        baseline: One value per seed of the baseline.

    Returns:
        The smallest attainable p-value; NaN when a side is empty.
    """
    treated, baseline = _finite(treated), _finite(baseline)
    if not treated or not baseline:
        return math.nan
    pooled = sorted(treated + baseline)
    return rank_test_greater(pooled[len(baseline) :], pooled[: len(baseline)])

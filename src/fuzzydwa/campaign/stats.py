"""Interval estimates for campaign reports: Wilson score intervals and seeded bootstraps."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

__all__ = ["Interval", "wilson_interval", "bootstrap_mean", "bootstrap_paired_difference"]


@dataclass(frozen=True)
class Interval:
    """A point estimate with a confidence interval.

    Attributes:
        estimate: the point estimate (NaN without data).
        low, high: interval bounds (NaN without data).
        n: observations (pairs for a paired difference).
    """

    estimate: float
    low: float
    high: float
    n: int

    @property
    def defined(self) -> bool:
        """Whether there was data."""
        return self.n > 0 and math.isfinite(self.estimate)


def _z(confidence: float) -> float:
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    return NormalDist().inv_cdf(0.5 + confidence / 2)


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> Interval:
    """Wilson score interval of a binomial proportion.

    ``(p + z^2 / 2n +- z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)`` with ``p = k / n``;
    unlike the normal approximation it stays inside [0, 1] and is sensible at ``k = 0`` or
    ``k = n``.

    Args:
        successes: ``k``, 0 <= k <= n.
        n: trials.
        confidence: coverage (0.95: z = 1.95996).

    Raises:
        ValueError: ``k`` outside ``[0, n]``.
    """
    if n < 0 or successes < 0 or successes > n:
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    z = _z(confidence)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return Interval(p, max(0.0, centre - half), min(1.0, centre + half), n)


def _percentile_bootstrap(values: np.ndarray, n_boot: int, confidence: float,
                          seed: int) -> Interval:
    n = len(values)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    est = float(values.mean())
    if n == 1:
        return Interval(est, est, est, 1)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(n_boot, n))
    means = values[idx].mean(axis=1)
    alpha = (1 - confidence) / 2
    low, high = np.quantile(means, [alpha, 1 - alpha])
    return Interval(est, float(low), float(high), n)


def bootstrap_mean(values: Sequence[float] | np.ndarray, *, n_boot: int = 2000,
                   confidence: float = 0.95, seed: int = 0) -> Interval:
    """Mean with a percentile-bootstrap interval (seeded: the same data give the same interval).

    Args:
        values: observations (NaNs dropped).
        n_boot: bootstrap resamples.
        confidence: coverage.
        seed: seed of the resampling generator.
    """
    x = np.asarray(values, dtype=float)
    return _percentile_bootstrap(x[np.isfinite(x)], n_boot, confidence, seed)


def bootstrap_paired_difference(values: Sequence[float] | np.ndarray,
                                baseline: Sequence[float] | np.ndarray, *, n_boot: int = 2000,
                                confidence: float = 0.95, seed: int = 0) -> Interval:
    """Mean of ``values - baseline`` over pairs, with a percentile-bootstrap interval.

    Pairs are resampled together (the pairing removes the variation between worlds). Pairs with
    a NaN on either side are dropped.

    Args:
        values: one planner's observations.
        baseline: the baseline's observations of the same problems, in the same order.
        n_boot: bootstrap resamples.
        confidence: coverage.
        seed: seed of the resampling generator.

    Raises:
        ValueError: the two sequences differ in length.
    """
    a = np.asarray(values, dtype=float)
    b = np.asarray(baseline, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.shape} vs {b.shape}")
    d = a - b
    return _percentile_bootstrap(d[np.isfinite(d)], n_boot, confidence, seed)

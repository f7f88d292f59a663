"""Interval estimates for the campaign and compare reports.

* :func:`wilson_interval`: the Wilson score interval of a binomial proportion (E. B. Wilson,
  "Probable inference, the law of succession, and statistical inference", JASA 22 (1927),
  209-212; method 3 of R. G. Newcombe, Statistics in Medicine 17 (1998), 857-872).
* :func:`bootstrap_mean`, :func:`bootstrap_paired_difference`, :func:`bootstrap_relative_change`:
  seeded percentile bootstraps (the same data and seed give the same interval).
* :func:`sign_test`: the exact two-sided binomial sign test of paired differences
  (``scipy.stats.binomtest``; zero differences are dropped).
* :func:`replay_signature`, :func:`distinct`: identical replays of a deterministic run (two
  seeds that change nothing, e.g. a world without moving obstacles and without start jitter)
  are one observation, not several: the intervals would otherwise shrink with every replay.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any, TypeVar

import numpy as np

__all__ = ["Interval", "wilson_interval", "bootstrap_mean", "bootstrap_paired_difference",
           "bootstrap_relative_change", "sign_test", "SignTest", "REPLAY_KEYS", "replay_signature",
           "distinct"]

_T = TypeVar("_T")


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
    low = 0.0 if successes == 0 else max(0.0, centre - half)  # exact at the edges, no
    high = 1.0 if successes == n else min(1.0, centre + half)  # float noise around 0 and 1
    return Interval(p, low, high, n)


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


def _paired(values: Sequence[float] | np.ndarray, baseline: Sequence[float] | np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """Both samples as float arrays.

    Raises:
        ValueError: they differ in length.
    """
    a = np.asarray(values, dtype=float)
    b = np.asarray(baseline, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.shape} vs {b.shape}")
    return a, b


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
    a, b = _paired(values, baseline)
    d = a - b
    return _percentile_bootstrap(d[np.isfinite(d)], n_boot, confidence, seed)


def bootstrap_relative_change(values: Sequence[float] | np.ndarray,
                              baseline: Sequence[float] | np.ndarray, *, n_boot: int = 2000,
                              confidence: float = 0.95, seed: int = 0) -> Interval:
    """Relative change of the means, ``(mean(values) - mean(baseline)) / mean(baseline) * 100``.

    Pairs are resampled together, with the same generator as
    :func:`bootstrap_paired_difference`, so the same seed resamples the same pairs. Negative:
    ``values`` lower than the baseline (e.g. faster, shorter). Pairs with a NaN on either side
    are dropped; a baseline mean of zero gives an undefined interval.

    Raises:
        ValueError: the two sequences differ in length.
    """
    a, b = _paired(values, baseline)
    keep = np.isfinite(a) & np.isfinite(b)
    a, b = a[keep], b[keep]
    n = len(a)
    if n == 0 or b.mean() == 0:
        return Interval(math.nan, math.nan, math.nan, n)
    est = float((a.mean() - b.mean()) / b.mean() * 100.0)
    if n == 1:
        return Interval(est, est, est, 1)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(n_boot, n))
    bm = b[idx].mean(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = (a[idx].mean(axis=1) - bm) / bm * 100.0
    ratios = ratios[np.isfinite(ratios)]
    alpha = (1 - confidence) / 2
    low, high = np.quantile(ratios, [alpha, 1 - alpha])
    return Interval(est, float(low), float(high), n)


@dataclass(frozen=True)
class SignTest:
    """The exact sign test of paired differences.

    Attributes:
        below: pairs with a negative difference (``values < baseline``).
        above: pairs with a positive difference.
        ties: pairs with no difference (not counted by the test).
        p_value: two-sided p-value of ``below ~ Binomial(below + above, 1/2)`` (NaN without
            untied pairs).
    """

    below: int
    above: int
    ties: int
    p_value: float


def sign_test(values: Sequence[float] | np.ndarray,
              baseline: Sequence[float] | np.ndarray) -> SignTest:
    """Exact two-sided sign test of ``values - baseline`` (``scipy.stats.binomtest``, p = 1/2).

    Pairs with a NaN on either side are dropped; ties do not count. With ``n`` untied pairs
    the smallest attainable p-value is ``2 / 2**n``, so fewer than 6 pairs can never reach 5 %.

    Raises:
        ValueError: the two sequences differ in length.
    """
    a, b = _paired(values, baseline)
    d = a - b
    d = d[np.isfinite(d)]
    below, above = int(np.sum(d < 0)), int(np.sum(d > 0))
    ties = len(d) - below - above
    if below + above == 0:
        return SignTest(below, above, ties, math.nan)
    from scipy.stats import binomtest

    p = float(binomtest(below, below + above, 0.5, alternative="two-sided").pvalue)
    return SignTest(below, above, ties, min(1.0, p))


REPLAY_KEYS: tuple[str, ...] = ("success", "reached_goal", "collisions", "time_s",
                                "path_length_m", "min_clearance_m", "heading_change_rad",
                                "v_variation", "w_variation", "cycles", "no_admissible_cycles")
"""The deterministic metrics of a run (no wall-clock ones): two runs of one planner on one world
that agree on all of them are identical replays."""


def _canon(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, bool | np.bool_):
        return bool(v)
    try:
        f = float(v)
    except (TypeError, ValueError):
        return v
    if not math.isfinite(f):
        return None
    return float(f"{f:.9g}")  # CSV/JSON round trips keep 9 significant digits at least


def replay_signature(record: Mapping[str, Any]) -> tuple[Any, ...]:
    """The values of :data:`REPLAY_KEYS` of a run record (rounded to 9 significant digits)."""
    return tuple(_canon(record.get(k)) for k in REPLAY_KEYS)


def distinct(items: Iterable[_T], key: Callable[[_T], Hashable]) -> list[_T]:
    """The first item of each group of equal ``key(item)``, in order."""
    seen: set[Hashable] = set()
    out: list[_T] = []
    for it in items:
        k = key(it)
        if k not in seen:
            seen.add(k)
            out.append(it)
    return out

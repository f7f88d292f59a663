"""Weights, normalisation and the choice: the one place where terms become a decision.

The rules are compiled (:func:`weighted_total`, :func:`scaled_argmax`, and NumPy's pairwise
summation written out, :func:`pairwise_sum`) and called by :func:`score` and by the fused cycle
(:mod:`fuzzydwa.planning.fused.cycle`) alike, so both normalise, weigh and choose with the same
arithmetic in the same order.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.compiled import specialised
from fuzzydwa.planning.core.base import TermScore

__all__ = ["score", "normalise", "pairwise_sum", "weighted_total", "scaled_argmax"]

FloatArray = NDArray[np.float64]


@numba.njit(cache=True, inline="always")
def _pairwise_leaf(a: FloatArray, lo: int, n: int) -> float:
    # A block of NumPy's pairwise summation: sequential below 8, eight accumulators to 128.
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    m = n - (n % 8)
    while i < m:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@numba.njit(cache=True, inline="always")
def _pairwise_half(n: int) -> int:
    # The first half's length where NumPy's pairwise summation splits n values.
    n2 = n // 2
    return n2 - n2 % 8


def _pairwise_split_py(a: FloatArray, lo: int, n: int) -> float:
    # One level of NumPy's pairwise summation: a leaf up to 128 values, else the sums of the
    # two halves by the level below (_INNER, a global of each compilation, see _level).
    if n <= 128:
        return _pairwise_leaf(a, lo, n)
    n2 = _pairwise_half(n)
    return float(_INNER(a, lo, n2) + _INNER(a, lo + n2, n - n2))


def _level(inner: Any, name: str) -> Any:
    """:func:`_pairwise_split_py` compiled over ``inner`` as the level below, as ``name``.

    Written out level by level (no recursion: numba's cache does not keep recursive functions
    reliably), from one definition: the same code with ``_INNER`` the level below
    (:func:`fuzzydwa.compiled.specialised`).
    """
    return numba.njit(cache=True, inline="always")(specialised(_pairwise_split_py, name,
                                                               _INNER=inner))


_INNER: Any = None
_pairwise_1 = _level(_pairwise_leaf, "_pairwise_1")
"""One split: NumPy's sum for n <= 240 (each half at most 128)."""
_pairwise_2 = _level(_pairwise_1, "_pairwise_2")
"""Two splits: n <= 464 (each half at most 240)."""
_pairwise_3 = _level(_pairwise_2, "_pairwise_3")
"""Three splits: n <= 912 (each half at most 464)."""


_PAIRWISE_WRITTEN_OUT = 912
"""Up to this many values :func:`pairwise_sum` splits without a stack (:func:`_pairwise_3`)."""


@numba.njit(cache=True)
def pairwise_sum(a: FloatArray, lo: int, n: int) -> float:
    """NumPy's pairwise summation of ``a[lo:lo + n]`` (what ``np.sum`` of float64 does).

    Above 128 values it splits in two halves (the first a multiple of 8 long) and adds their
    sums. Up to three levels of splits are written out (a window of up to 912 samples: the
    score phase's three or so sums a cycle allocated four stack arrays each); beyond, the
    recursion runs on an explicit stack (numba's cache does not keep recursive functions
    reliably).
    """
    if n <= _PAIRWISE_WRITTEN_OUT:
        return _pairwise_3(a, lo, n)
    s_lo = np.empty(64, dtype=np.int64)
    s_n = np.empty(64, dtype=np.int64)
    s_state = np.zeros(64, dtype=np.int64)
    s_left = np.zeros(64)
    top = 1
    s_lo[0] = lo
    s_n[0] = n
    s_state[0] = 0
    result = 0.0
    while top > 0:
        f = top - 1
        fl = s_lo[f]
        fn = s_n[f]
        n2 = fn // 2
        n2 -= n2 % 8
        if fn <= 128 or s_state[f] == 2:
            if fn <= 128:
                val = _pairwise_leaf(a, fl, fn)
            else:
                val = s_left[f] + result  # result holds the right half's sum
            top -= 1
            if top == 0:
                return val
            p = top - 1
            if s_state[p] == 1:
                s_left[p] = val
                s_state[p] = 2
                # then the right half
                s_lo[top] = s_lo[p] + (s_n[p] // 2 - (s_n[p] // 2) % 8)
                s_n[top] = s_n[p] - (s_n[p] // 2 - (s_n[p] // 2) % 8)
                s_state[top] = 0
                top += 1
            else:
                result = val
        else:
            s_state[f] = 1
            s_lo[top] = fl
            s_n[top] = n2
            s_state[top] = 0
            top += 1
    return result


@numba.njit(cache=True)
def weighted_total(raw: FloatArray, ok: NDArray[np.bool_], weights: FloatArray, b: int,
                   tmp: FloatArray, norm: FloatArray, total: FloatArray) -> bool:
    """``total[:b] = sum_t weights[t] * norm[t]``, ``norm[t]`` each term ``raw[t]`` normalised.

    A term is normalised by its sum over the admissible samples ``ok`` (the paper's equation
    10; NumPy's ``sum`` of the masked row, :func:`pairwise_sum`), 0 where that sum is not
    positive and for inadmissible samples. ``tmp`` is scratch of at least ``b`` values.
    Returns whether any sample is admissible.
    """
    any_ok = False
    for i in range(b):
        total[i] = 0.0
        if ok[i]:
            any_ok = True
    for t in range(raw.shape[0]):
        for i in range(b):
            tmp[i] = raw[t, i] if ok[i] else 0.0
        s = 0.0 + pairwise_sum(tmp, 0, b)
        wt = weights[t]
        for i in range(b):
            nrm = 0.0 if s <= 0.0 else tmp[i] / s
            norm[t, i] = nrm
            total[i] += wt * nrm
    return any_ok


@numba.njit(cache=True)
def scaled_argmax(total: FloatArray, scale: FloatArray, ok: NDArray[np.bool_], b: int) -> int:
    """``total[:b] *= scale`` (-inf where not ``ok``) and the index of its first largest value.

    NumPy's ``argmax`` of the masked totals: ties go to the lowest index, a NaN wins.
    """
    for i in range(b):
        total[i] = total[i] * scale[i] if ok[i] else -np.inf
    best = 0
    top = total[0]
    if top != top:
        return 0
    for i in range(1, b):
        g = total[i]
        if g != g:
            return i
        if g > top:
            best = i
            top = g
    return best


def normalise(raw: FloatArray, admissible: NDArray[np.bool_]) -> FloatArray:
    """Divide by the sum over admissible samples (the paper's equation 10); 0 where the sum is 0.

    Inadmissible samples get 0 (:func:`weighted_total`'s rule, one term of weight 1).
    """
    row = np.ascontiguousarray(raw, dtype=np.float64).reshape(1, -1)
    b = row.shape[1]
    norm = np.empty_like(row)
    weighted_total(row, np.ascontiguousarray(admissible, dtype=np.bool_), np.ones(1), b,
                   np.empty(b), norm, np.empty(b))
    return norm[0]


def score(terms: Mapping[str, FloatArray], weights: Sequence[float],
          admissible: NDArray[np.bool_], scale: FloatArray | None = None
          ) -> tuple[int, FloatArray, tuple[TermScore, ...]]:
    """``G = scale * sum_i w_i * normalise(term_i)``; the admissible argmax and its breakdown.

    Args:
        terms: raw ``(B,)`` values, larger is better, in the order the weights apply.
        weights: one weight per term.
        admissible: ``(B,)`` mask; inadmissible samples cannot be chosen.
        scale: optional ``(B,)`` factor in [0, 1] on each sample's total (the safety-margin
            penalty, :attr:`~fuzzydwa.planning.core.window.RolloutBatch.margin_factor`).

    Returns:
        ``(best_index, total, breakdown)``; ``best_index`` is -1 when nothing is admissible.
        Ties go to the lowest index, so the choice is deterministic.
    """
    names = list(terms)
    if len(names) != len(weights):
        raise ValueError(f"{len(names)} terms but {len(weights)} weights")
    ok = np.ascontiguousarray(admissible, dtype=np.bool_)
    b = len(ok)
    raw = np.empty((len(names), b))
    for t, name in enumerate(names):
        raw[t] = np.asarray(terms[name], dtype=float)
    norm = np.empty_like(raw)
    total = np.empty(b)
    if not weighted_total(raw, ok, np.asarray(weights, dtype=np.float64), b, np.empty(b), norm,
                          total):
        return -1, np.full(b, -np.inf), ()
    factor = np.ones(b) if scale is None else np.ascontiguousarray(scale, dtype=np.float64)
    best = scaled_argmax(total, factor, ok, b)
    breakdown = tuple(TermScore(name, float(raw[t, best]), float(norm[t, best]), float(w))
                      for t, (name, w) in enumerate(zip(names, weights, strict=True)))
    return best, total, breakdown

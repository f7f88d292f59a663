"""Weights, normalisation and the choice: the one place where terms become a decision."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.planning.base import TermScore

__all__ = ["score", "normalise"]

FloatArray = NDArray[np.float64]


def normalise(raw: FloatArray, admissible: NDArray[np.bool_]) -> FloatArray:
    """Divide by the sum over admissible samples (the paper's equation 10); 0 where the sum is 0.

    Inadmissible samples get 0.
    """
    raw = np.where(admissible, raw, 0.0)
    total = float(raw.sum())
    if total <= 0.0:
        return np.zeros_like(raw)
    return raw / total


def score(terms: Mapping[str, FloatArray], weights: Sequence[float],
          admissible: NDArray[np.bool_], scale: FloatArray | None = None
          ) -> tuple[int, FloatArray, tuple[TermScore, ...]]:
    """``G = scale * sum_i w_i * normalise(term_i)``; the admissible argmax and its breakdown.

    Args:
        terms: raw ``(B,)`` values, larger is better, in the order the weights apply.
        weights: one weight per term.
        admissible: ``(B,)`` mask; inadmissible samples cannot be chosen.
        scale: optional ``(B,)`` factor in [0, 1] on each sample's total (the safety-margin
            penalty, :attr:`~fuzzydwa.planning.window.RolloutBatch.margin_factor`).

    Returns:
        ``(best_index, total, breakdown)``; ``best_index`` is -1 when nothing is admissible.
        Ties go to the lowest index, so the choice is deterministic.
    """
    names = list(terms)
    if len(names) != len(weights):
        raise ValueError(f"{len(names)} terms but {len(weights)} weights")
    b = len(admissible)
    total = np.zeros(b)
    norms = []
    for name, w in zip(names, weights, strict=True):
        n = normalise(np.asarray(terms[name], dtype=float), admissible)
        norms.append(n)
        total += w * n
    if not admissible.any():
        return -1, np.full(b, -np.inf), ()
    if scale is not None:
        total = total * scale
    masked = np.where(admissible, total, -np.inf)
    best = int(np.argmax(masked))
    breakdown = tuple(TermScore(name, float(terms[name][best]), float(n[best]), float(w))
                      for name, n, w in zip(names, norms, weights, strict=True))
    return best, masked, breakdown

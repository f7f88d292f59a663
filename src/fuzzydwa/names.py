"""Names of settings and parts: units by suffix, what a name means, and "did you mean".

Every setting carries its unit in the last word of its name (``radius_m``, ``v_max_mps``,
``w_max_radps``): :data:`UNITS` and :func:`unit_of` read it. :func:`meaning` folds a name's
words into what they say (speed, vel and velocity are a linear speed, ``_mps`` too), and
:func:`suggest`, the one "did you mean" of the project, finds the closest accepted name by
meaning, then by spelling.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import re
import types
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["UNITS", "unit_of", "meaning", "suggest", "stable_hash"]

UNITS: Mapping[str, str] = types.MappingProxyType({
    "m": "m", "s": "s", "ms": "ms", "mps": "m/s", "mps2": "m/s²", "radps": "rad/s",
    "radps2": "rad/s²", "rad": "rad", "deg": "°", "hz": "Hz", "pct": "%", "cells": "cells",
})
"""Name suffix -> unit: the last ``_word`` of a setting's name is its unit (``radius_m``)."""


def unit_of(name: str) -> str | None:
    """The unit of a setting named ``name`` (``"m/s"`` for ``v_max_mps``), or None."""
    head, sep, suffix = str(name).rpartition("_")
    return UNITS.get(suffix.lower()) if sep and head else None


_SYNONYMS: Mapping[str, str] = types.MappingProxyType({
    **dict.fromkeys(("v", "speed", "vel", "velocity", "linear", "lin"), "v"),
    **dict.fromkeys(("w", "turn", "turning", "yaw", "angular", "omega", "rot", "rotation",
                     "rotational", "spin"), "w"),
    **dict.fromkeys(("a", "acc", "accel", "acceleration", "decel", "deceleration"), "a"),
    **dict.fromkeys(("max", "maximum", "top", "upper"), "max"),
    **dict.fromkeys(("min", "minimum", "lower"), "min"),
    **dict.fromkeys(("tol", "tolerance"), "tolerance"),
})
"""Words of a setting's name that mean the same (speed, vel, velocity: a linear speed)."""

_SUFFIX_MEANING: Mapping[str, tuple[str, ...]] = types.MappingProxyType({
    "mps": ("v",), "radps": ("w",), "mps2": ("a", "v"), "radps2": ("a", "w"),
})
"""Unit suffixes that say what a setting is (``_mps``: a linear speed)."""

_NOISE = frozenset({"rate", "lim", "limit", "of", "the"})


def meaning(name: str) -> frozenset[str]:
    """The words of ``name`` with synonyms folded together and plain units dropped.

    ``max_speed`` and ``v_max_mps`` both give ``{"v", "max"}``; ``radius_m`` gives
    ``{"radius"}``.
    """
    words = re.split(r"[_\-\s.]+", re.sub(r"(?<=[a-z])(?=[A-Z])", "_", str(name)).lower())
    out: set[str] = set()
    for i, word in enumerate(w for w in words if w):
        if word in _SUFFIX_MEANING:
            out.update(_SUFFIX_MEANING[word])
        elif word in _SYNONYMS:
            out.add(_SYNONYMS[word])
        elif word in _NOISE or (i > 0 and word in UNITS):
            continue
        else:
            out.add(word)
    return frozenset(out)


def suggest(word: str, choices: Iterable[str], otherwise: str = "", *,
            ignore_case: bool = False, cutoff: float = 0.6) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``choices``, or ``otherwise``.

    The one "did you mean" of the project: every message that suggests a name uses it.
    Closeness is by meaning first, then by spelling: a choice whose words mean what the
    word's do (:func:`fuzzydwa.fields.meaning`: synonyms such as speed, vel and velocity, and
    unit suffixes such as ``_mps``, folded together) wins when it shares at least two thirds
    of them and more than the closest spelling does, so ``max_speed`` finds ``v_max_mps`` rather
    than ``margin_speed_mps``; otherwise the closest spelling
    (:func:`difflib.get_close_matches`) is suggested.

    Args:
        word: the misspelt name.
        choices: the accepted names.
        otherwise: returned when nothing is close (e.g. ``" (allowed: a, b)"``).
        ignore_case: match regardless of case (``Pm`` finds ``PM``); the suggestion keeps the
            choice's own spelling.
        cutoff: how close a spelling must be, in ``[0, 1]`` (lower finds more, which
            two-letter names such as fuzzy set names need).
    """
    names = [str(c) for c in choices]
    spelt = {(n.lower() if ignore_case else n): n for n in reversed(names)}
    key = str(word).lower() if ignore_case else str(word)
    close = difflib.get_close_matches(key, list(spelt), n=1, cutoff=cutoff)
    by_spelling = spelt[close[0]] if close else None
    by_meaning = _closest_meaning(str(word), names, ignore_case)
    if by_meaning is not None and (by_spelling is None or _overlap(str(word), by_meaning)
                                   > _overlap(str(word), by_spelling)):
        return f"; did you mean '{by_meaning}'?"
    return f"; did you mean '{by_spelling}'?" if by_spelling is not None else otherwise


_MEANING_CUTOFF = 2 / 3
"""Shared meaning (:func:`_overlap`) a suggestion by meaning needs: ``max_vel_x`` finds
``v_max_mps`` (2 of 3 words), ``terms.aa`` does not find ``terms.m`` (1 of 2)."""


def _overlap(a: str, b: str) -> float:
    """Shared meaning of two names: the Jaccard index of their :func:`~fuzzydwa.fields.meaning`."""
    ma, mb = meaning(a), meaning(b)
    return len(ma & mb) / len(ma | mb) if ma and mb else 0.0


def _closest_meaning(word: str, names: Sequence[str], ignore_case: bool) -> str | None:
    """The name sharing the most meaning with ``word`` (two thirds), spelling breaking ties.

    Meaning ignores case, so a name that differs from ``word`` in case only is left to the
    spelling (case-sensitive unless ``ignore_case``).
    """
    best: tuple[float, float] = (_MEANING_CUTOFF, -1.0)
    found = None
    for name in names:
        if not ignore_case and name != word and name.lower() == word.lower():
            continue
        score = (_overlap(word, name),
                 difflib.SequenceMatcher(None, word.lower(), name.lower()).ratio())
        if score[0] >= _MEANING_CUTOFF and score > best:
            best, found = score, name
    return found


def stable_hash(value: Any) -> str:
    """First 12 hex digits of the SHA-256 of ``value`` as canonical JSON (sorted keys)."""
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]

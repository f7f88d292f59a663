"""The one syntax of seeds and world numbers, for campaign files, references and the CLI.

A selection is a count ``n`` (``0 .. n-1``; ``20`` or ``"20"``), an inclusive range ``"A-B"`` or
``"A-B:STEP"``, a list ``"A,B,C"`` (parts may be ranges: ``"0-4,9"``), or a list of integers;
``"all"`` is for BARN worlds only (every world file of the folder). The same text means the same
seeds in ``seeds:`` of a campaign file, ``?seeds=`` of a reference and ``compare --seeds``.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

from fuzzydwa.errors import ConfigError

__all__ = ["Selection", "expand_selection", "parse_seeds"]

Selection = int | list[int] | str
"""World numbers or seeds: a count ``n`` (0 .. n-1), a list, or a string ``"N"`` (a count),
``"A-B[:STEP]"`` (inclusive), ``"A,B,C"`` or (BARN worlds only) ``"all"``."""

_FORMS = "a count, 'A-B', 'A-B:STEP', 'A,B,C' or a list"


def _count(n: int, what: str) -> list[int]:
    if n < 1:
        raise ValueError(f"{what} count must be >= 1, got {n}")
    return list(range(n))


def expand_selection(value: Selection | Sequence[int], what: str = "selection", *,
                     allow_all: bool = False) -> list[int] | None:
    """The integers a selection stands for, in order, without repeats.

    Args:
        value: a count ``n`` (``0 .. n-1``) as an int or a string of digits, a string
            ``"A-B"`` / ``"A-B:STEP"`` (inclusive), ``"A,B,C"`` (each part a number or a range),
            ``"all"``, or a sequence of non-negative integers.
        what: name used in messages.
        allow_all: accept ``"all"`` (returned as None: the caller lists what exists).

    Raises:
        ValueError: an unreadable or empty selection, or a negative number.
    """
    if isinstance(value, bool):
        raise ValueError(f"{what} must be {_FORMS}, got {value!r}")
    if isinstance(value, int):
        return _count(value, what)
    if isinstance(value, numbers.Integral):  # a numpy integer
        return _count(int(value), what)
    if isinstance(value, str):
        text = value.strip().lower()
        if text == "all":
            if not allow_all:
                raise ValueError(f"{what}: 'all' is only for BARN worlds")
            return None
        if text.isdigit():
            return _count(int(text), what)
        out = _parse_parts(text, value, what)
    else:
        try:
            out = [_integer(v) for v in value]
        except (TypeError, ValueError):
            raise ValueError(f"{what} must be {_FORMS}, got {value!r}") from None
    if not out:
        raise ValueError(f"{what} is empty")
    if any(v < 0 for v in out):
        raise ValueError(f"{what} must be >= 0, got {out}")
    return list(dict.fromkeys(out))


def _integer(v: object) -> int:
    if isinstance(v, bool):
        raise TypeError(v)
    if isinstance(v, numbers.Integral):
        return int(v)
    f = float(v)  # type: ignore[arg-type]
    if not f.is_integer():
        raise ValueError(v)
    return int(f)


def _parse_parts(text: str, value: str, what: str) -> list[int]:
    out: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            rng, _, step_text = part.partition(":")
            step = int(step_text) if step_text else 1
            if "-" in rng:
                a_text, b_text = rng.split("-", 1)
                a, b = int(a_text), int(b_text)
                if b < a or step < 1:
                    raise ValueError
                out.extend(range(a, b + 1, step))
            else:
                if step_text:
                    raise ValueError
                out.append(int(rng))
    except ValueError:
        raise ValueError(f"{what}: cannot read {value!r} (use {_FORMS})") from None
    return out


def parse_seeds(value: Selection | Sequence[int], where: str = "seeds") -> tuple[int, ...]:
    """The seeds of a selection (see the module docstring), for an API argument or an option.

    Raises:
        ConfigError: an unreadable or empty selection, a negative seed or ``"all"``, naming
            ``where`` (``--seeds``).
    """
    try:
        out = expand_selection(value, "seeds")
    except ValueError as exc:
        raise ConfigError(str(exc), where) from None
    assert out is not None
    return tuple(out)

"""Plain per-sample reference of the braking-continuation admissibility (shared by the tests).

Written from the rule in docs/design.md, one sample and one step at a time, independently of
the compiled kernel in ``fuzzydwa.planning.window``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

CONTACT_TOL = 1e-6


def continuation_steps(commands: Sequence[tuple[float, float]], a_v: float, a_w: float,
                       dt: float, horizon_steps: int) -> int:
    """Steps checked: the horizon, or until the slowest candidate to stop has stopped."""
    t_stop = max(max(abs(v) / a_v, abs(w) / a_w) for v, w in commands)
    return max(horizon_steps, int(math.ceil(t_stop / dt - 1e-9)) + 1)


def continuation_clearance(pose: tuple[float, float, float], v0: float, w0: float, *,
                           a_v: float, a_w: float, dt: float, n: int,
                           static: Callable[[float, float], float],
                           dynamic: Callable[[float, float, float], float]
                           ) -> tuple[float, float]:
    """``(min static, min dynamic)`` clearance along: one step at (v0, w0), then braking with
    both speeds scaled down together by ``dt / T`` per step (T = max(|v0|/a_v, |w0|/a_w)),
    then standing still, ``n`` steps in all. ``static(x, y)`` and ``dynamic(x, y, t)`` give
    the footprint clearances."""
    t_stop = max(abs(v0) / a_v, abs(w0) / a_w)
    x, y, th = pose
    ms = md = math.inf
    for j in range(n):
        s = 1.0 if j == 0 else (max(0.0, 1.0 - j * dt / t_stop) if t_stop > 0 else 0.0)
        v, w = v0 * s, w0 * s
        x += v * math.cos(th) * dt
        y += v * math.sin(th) * dt
        th += w * dt
        ms = min(ms, static(x, y))
        md = min(md, dynamic(x, y, (j + 1) * dt))
    return ms, md


def admissible_mask(cont: Sequence[tuple[float, float]], speeds: Sequence[float],
                    now: tuple[float, float], margin: float, cap: float) -> list[bool]:
    """The two-tier rule: never closer than now *and* touching; inside the margin only at
    <= cap (or the slowest contact-free sample when none is that slow)."""
    def keeps(c: tuple[float, float], m: float) -> bool:
        return (c[0] >= min(m, now[0] - CONTACT_TOL)) and (c[1] >= min(m, now[1] - CONTACT_TOL))

    contact = [keeps(c, 0.0) for c in cont]
    inside_ok = [(c[0] >= margin and c[1] >= margin) or sp <= cap + 1e-12
                 for c, sp in zip(cont, speeds, strict=True)]
    ok = [a and b for a, b in zip(contact, inside_ok, strict=True)]
    if not any(ok) and any(contact):
        slowest = min(sp for sp, c in zip(speeds, contact, strict=True) if c)
        ok = [c and sp <= slowest + 1e-12 for c, sp in zip(contact, speeds, strict=True)]
    return ok


def margin_factor(cont: tuple[float, float], margin: float) -> float:
    """Score factor of a sample: the share of the margin its continuation keeps."""
    if margin <= 0:
        return 1.0
    return min(max(min(cont) / margin, 0.05), 1.0)

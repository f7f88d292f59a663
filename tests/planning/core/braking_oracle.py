"""Plain per-sample reference of the braking-continuation admissibility (shared by the tests).

Written from the rule in docs/design.md, one sample and one step at a time, independently of
the compiled kernel in ``fuzzydwa.planning.core.window``.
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


def evasive_steps(v_max: float, v_min: float, w_max: float, a_v: float, a_w: float, dt: float,
                  horizon_steps: int) -> int:
    """Steps of the evasive continuation: the horizon, then the longest possible stop."""
    t_max = max(max(v_max, abs(v_min)) / a_v, w_max / a_w)
    return horizon_steps + int(math.ceil(t_max / dt - 1e-9)) + 1


def evasive_clearance(pose: tuple[float, float, float], v0: float, w0: float,
                      velocity: tuple[float, float], *, a_v: float, a_w: float, dt: float,
                      hold: int, n: int, v_lo: float, v_hi: float, w_hi: float,
                      static: Callable[[float, float], float],
                      dynamic: Callable[[float, float, float], float]) -> tuple[float, float]:
    """``(min static, min dynamic)`` clearance along: ``hold`` steps starting at (v0, w0) and
    changing the speeds by (v0, w0) - velocity per step (clipped to the limits), then braking
    on the arc from the speeds reached, then standing still, ``n`` steps in all."""
    dv, dw = v0 - velocity[0], w0 - velocity[1]
    vb, wb = v0, w0
    t_stop = 0.0
    x, y, th = pose
    ms = md = math.inf
    for j in range(n):
        if j < hold:
            if j > 0:
                vb = min(max(vb + dv, v_lo), v_hi)
                wb = min(max(wb + dw, -w_hi), w_hi)
            t_stop = max(abs(vb) / a_v, abs(wb) / a_w)
            s = 1.0
        else:
            e = (j - hold + 1) * dt
            s = max(0.0, 1.0 - e / t_stop) if t_stop > 0 else 0.0
        x += vb * s * math.cos(th) * dt
        y += vb * s * math.sin(th) * dt
        th += wb * s * dt
        ms = min(ms, static(x, y))
        md = min(md, dynamic(x, y, (j + 1) * dt))
    return ms, md


def judged(brake: tuple[float, float], evade: tuple[float, float] | None,
           now: tuple[float, float]) -> tuple[float, float]:
    """The continuation a sample is judged by: braking, or, where braking keeps clear of the
    static map but meets a moving obstacle and evading keeps clear of both, evading (static
    clearance the smaller of the two)."""
    if evade is None:
        return brake
    thr_s, thr_d = now[0] - CONTACT_TOL, now[1] - CONTACT_TOL
    thr_s, thr_d = min(0.0, thr_s), min(0.0, thr_d)
    static_ok = brake[0] >= thr_s
    brake_ok = static_ok and brake[1] >= thr_d
    evade_ok = evade[0] >= thr_s and evade[1] >= thr_d
    if static_ok and not brake_ok and evade_ok:
        return (min(brake[0], evade[0]), evade[1])
    return brake

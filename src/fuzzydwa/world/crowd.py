"""People who react: moving obstacles steered by ORCA or a social force model, step by step.

Scripted motions (:mod:`fuzzydwa.world.obstacles`) are functions of time alone. A *reactive*
motion (:class:`ReactiveMotion`, registered in :data:`~fuzzydwa.world.obstacles.MOTIONS` as
``orca`` and ``sfm``) is a person with a start, a goal and a preferred speed who decides a new
velocity every ``time_step_s`` from what it sees: the other people and, when the robot is
``visible``, the robot. A :class:`~fuzzydwa.world.world.World` with reactive motions builds a
:class:`Crowd` of them; the simulator advances it once per control cycle with the robot's
state (:meth:`Crowd.advance`), and each motion answers ``position(t)`` and ``velocity_at(t)``
from the track the crowd has written so far.

Timing follows CrowdNav (vita-epfl/CrowdNav, ``crowd_sim/envs/crowd_sim.py``): at each
decision instant ``k * time_step_s`` every person decides from the state at that instant (all
at once), then walks that velocity for one time step. The robot's state at an instant between
two control cycles is interpolated on the cycle's straight step. The velocity a person shows at
a decision instant (what the others and the robot see) is the one it walked over the step that
ends there, as CrowdNav's observable state is.

Human policies (:data:`HUMAN_POLICIES`):

* ``orca``: CrowdNav's ORCA human (``crowd_sim/envs/policy/orca.py``) through the RVO2 library's
  Python bindings (``pyrvo``): each person runs its own RVO2 simulator with itself as agent 0
  (preferred velocity toward its goal, capped at its preferred speed), the others as agents whose
  preferred velocity is zero, neighbour distance 10 m, 10 neighbours, time horizons 5 s, radius +
  0.01 m + safety space, its own maximum speed the preferred speed (the others' 1 m/s); it
  keeps walking after its goal (toward it, so it stands there unless pushed). CrowdNav keeps
  one simulator per person and resets positions and velocities every step, which is a fresh
  simulator per person per step; so does this. Static cells of the map are obstacles of that
  simulator (merged into rectangles), so people avoid walls.

Random sources draw people too (``dynamic_motions: [orca]`` or ``[sfm]``,
:meth:`ReactiveMotion.crossing`): each walks across the robot's start-goal line among the
map's walls, its straight way there kept out of them by the generator.
* ``sfm``: the social force model of Helbing & Molnár (Phys. Rev. E 51, 1995) in the form of
  Helbing, Farkas & Vicsek (Nature 407, 2000): relaxation toward the preferred velocity
  (``tau`` 0.5 s) plus exponential body repulsion from the other people, the robot when
  visible, and walls (``A`` 2000 N, ``B`` 0.08 m, mass 80 kg; their Table 1), integrated over
  the time step and capped at the preferred speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.errors import ConfigError
from fuzzydwa.registry import Registry
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import (
    MOTIONS,
    Crossing,
    DynamicObstacle,
    Motion,
    _as_number,
    _as_xy,
)

__all__ = ["ReactiveMotion", "OrcaMotion", "SocialForceMotion", "CrowdSettings", "Crowd",
           "HUMAN_POLICIES", "OrcaHumans", "SocialForceHumans", "point_segment_distance",
           "grid_rectangles"]

FloatArray = NDArray[np.float64]

_EPS_T = 1e-9


@dataclass(frozen=True)
class CrowdSettings:
    """How a world's people are stepped and judged.

    Attributes:
        time_step_s: time between two decisions of the people (s); CrowdNav's 0.25.
        visible: whether the people see the robot (CrowdNav's robot ``visible``).
        end_on_collision: the episode ends at the first contact between the robot and a person
            by CrowdNav's swept test (CrowdNav's rule; off for scenario files).
        discomfort_m: surface distance under which a step counts as discomfort (m); 0.2.
        reward: CrowdNav's reward settings ``(success, collision, discomfort factor, gamma)``.
    """

    time_step_s: float = 0.25
    visible: bool = True
    end_on_collision: bool = False
    discomfort_m: float = 0.2
    reward: tuple[float, float, float, float] = (1.0, -0.25, 0.5, 0.9)

    def __post_init__(self) -> None:
        if not math.isfinite(self.time_step_s) or self.time_step_s <= 0:
            raise ConfigError(f"time_step_s must be > 0, got {self.time_step_s}", "crowd")
        if not math.isfinite(self.discomfort_m) or self.discomfort_m < 0:
            raise ConfigError(f"discomfort_m must be >= 0, got {self.discomfort_m}", "crowd")


class ReactiveMotion(Motion):
    """A person walking from ``start`` to ``goal`` at up to ``v_pref_mps``, reacting to others.

    Its track (positions at the decision instants, the velocity walked over each step) is
    written by the world's :class:`Crowd`; before any step the person stands at its start.
    """

    policy = ""

    def __init__(self, start: tuple[float, float], goal: tuple[float, float],
                 v_pref_mps: float = 1.0) -> None:
        where = f"{self.policy}"
        s = _as_xy(start, f"{where}.start")
        g = _as_xy(goal, f"{where}.goal")
        v = _as_number(v_pref_mps, f"{where}.v_pref_mps")
        if v <= 0:
            raise ConfigError(f"v_pref_mps must be > 0, got {v_pref_mps}", where)
        self.start = (float(s[0]), float(s[1]))
        self.goal = (float(g[0]), float(g[1]))
        self.v_pref_mps = float(v)
        self.reset(0.25)

    def reset(self, time_step_s: float) -> None:
        """Forget the track: the person stands at its start."""
        self._tau = float(time_step_s)
        self._p = np.zeros((64, 2))
        self._v = np.zeros((64, 2))
        self._p[0] = self.start
        self._n = 0  # steps walked: positions 0..n and velocities 0..n-1 are known

    def _append(self, velocity: FloatArray) -> None:
        n = self._n
        if n + 2 > len(self._p):
            self._p = np.concatenate([self._p, np.zeros_like(self._p)])
            self._v = np.concatenate([self._v, np.zeros_like(self._v)])
        self._v[n] = velocity
        self._p[n + 1] = self._p[n] + velocity * self._tau
        self._n = n + 1

    @property
    def now(self) -> tuple[FloatArray, FloatArray]:
        """Position at the latest decision instant and the velocity shown there."""
        n = self._n
        return self._p[n].copy(), (self._v[n - 1].copy() if n else np.zeros(2))

    def _step_of(self, t: FloatArray) -> tuple[NDArray[np.int64], FloatArray]:
        k = np.floor(t / self._tau + _EPS_T).astype(np.int64)
        k = np.clip(k, 0, None)
        return k, t - k * self._tau

    def _at(self, t: float) -> tuple[FloatArray, FloatArray]:
        """:meth:`position` and :meth:`velocity_at` of one time (their arithmetic, scalar)."""
        tau, n = self._tau, self._n
        k = max(math.floor(t / tau + _EPS_T), 0)
        dt = t - k * tau
        if n == 0:
            return self._p[0].copy(), np.zeros(2)
        last = min(k, n)
        vx, vy = self._v[min(last, n - 1)].tolist()
        px, py = self._p[last].tolist()
        c = (k - last) * tau + dt
        p = np.array((px + vx * c, py + vy * c))  # the array arithmetic, on Python floats
        idx = k - 1 if dt < _EPS_T * max(1.0, tau) else k
        shown = np.zeros(2) if idx < 0 else self._v[min(idx, n - 1)].copy()
        return p, shown

    def position(self, t: FloatArray) -> FloatArray:
        """Centre at times ``t``: the track, walked on at its last velocity past its end."""
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return self._at(float(t))[0]
        k, dt = self._step_of(t)
        n = self._n
        last = np.minimum(k, n)
        v = self._v[np.minimum(last, max(n - 1, 0))] if n else np.zeros(t.shape + (2,))
        extra = (k - last) * self._tau + dt
        return np.asarray(self._p[last] + v * extra[..., None])

    def velocity_at(self, t: FloatArray) -> FloatArray:
        """Velocity at times ``t``: at a decision instant, the one walked over the step before."""
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return self._at(float(t))[1]
        k, dt = self._step_of(t)
        n = self._n
        if n == 0:
            return np.zeros(t.shape + (2,))
        on = dt < _EPS_T * max(1.0, self._tau)
        idx = np.where(on, k - 1, k)
        out = self._v[np.clip(idx, 0, n - 1)].copy()
        out[idx < 0] = 0.0
        return np.asarray(out)

    def shifted(self, dt_s: float) -> Motion:
        """The same person: a reactive walk has no phase to shift."""
        return self

    @classmethod
    def crossing(cls, rng: np.random.Generator, cross: Crossing) -> ReactiveMotion:
        """A person walking across the start-goal line at ``cross`` (the random generator's).

        From the half span on one side of the crossing to the half span on the other, at the
        crossing's speed as its preferred speed (at least 0.1 m/s); it steers round the others,
        the robot and the walls on the way (:class:`Crowd`) and stays at its goal.
        """
        c, n, half = cross.centre, cross.across, cross.half_span_m
        start = (float(c[0] - half * n[0]), float(c[1] - half * n[1]))
        goal = (float(c[0] + half * n[0]), float(c[1] + half * n[1]))
        return cls(start, goal, max(float(cross.speed_mps), 0.1))

    def planned_path(self, n: int) -> FloatArray:
        """``n`` points of the straight way from start to goal, the way it means to walk."""
        return np.linspace(self.start, self.goal, max(int(n), 2))

    def path(self, t_end_s: float) -> FloatArray:
        """The positions walked so far (the start alone before any step)."""
        return self._p[: self._n + 1].copy()

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(start={self.start}, goal={self.goal}, "
                f"v_pref_mps={self.v_pref_mps})")


@MOTIONS.register("orca")
class OrcaMotion(ReactiveMotion):
    """A person steered by ORCA (CrowdNav's human policy; see the module notes)."""

    policy = "orca"


@MOTIONS.register("sfm")
class SocialForceMotion(ReactiveMotion):
    """A person steered by the social force model (see the module notes)."""

    policy = "sfm"


# ---------------------------------------------------------------------------------------------
# Human policies
# ---------------------------------------------------------------------------------------------

HUMAN_POLICIES: Registry[Any] = Registry("human policy", error=ConfigError)
"""Policies of people, by the ``policy`` name of their motion: a class built as
``cls(radii, v_pref, time_step_s, grid)`` whose ``decide(pos, vel, goals, robot)`` returns every
person's new velocity ``(N, 2)``; ``robot`` is ``(xy, vxy, radius)`` or None (invisible)."""


def grid_rectangles(grid: OccupancyGrid | None) -> list[tuple[float, float, float, float]]:
    """The occupied cells of ``grid`` as few axis-aligned rectangles ``(x0, y0, x1, y1)``.

    Runs of occupied cells along each row, merged with the same run on the rows above.
    """
    if grid is None or not grid.occupied.any():
        return []
    occ = grid.occupied
    res = grid.resolution_m
    ox, oy = grid.origin_xy_m
    open_runs: dict[tuple[int, int], int] = {}  # (c0, c1) -> first row
    out: list[tuple[float, float, float, float]] = []

    def close(c0: int, c1: int, r0: int, r1: int) -> None:
        out.append((ox + c0 * res, oy + r0 * res, ox + c1 * res, oy + r1 * res))

    for r in range(occ.shape[0] + 1):
        runs: set[tuple[int, int]] = set()
        if r < occ.shape[0]:
            row = np.concatenate([[False], occ[r], [False]])
            edges = np.flatnonzero(row[1:] != row[:-1])
            runs = {(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)}
        for run in list(open_runs):
            if run not in runs:
                close(run[0], run[1], open_runs.pop(run), r)
        for run in runs:
            open_runs.setdefault(run, r)
    return out


@HUMAN_POLICIES.register("orca")
class OrcaHumans:
    """ORCA people as CrowdNav steers them (RVO2 via ``pyrvo``), one simulator per person."""

    neighbor_dist = 10.0
    max_neighbors = 10
    time_horizon = 5.0
    time_horizon_obst = 5.0
    safety_space = 0.0
    max_speed_others = 1.0

    def __init__(self, radii: FloatArray, v_pref: FloatArray, time_step_s: float,
                 grid: OccupancyGrid | None) -> None:
        self.radii = np.asarray(radii, dtype=float)
        self.v_pref = np.asarray(v_pref, dtype=float)
        self.time_step_s = float(time_step_s)
        self._walls = grid_rectangles(grid)
        self._sims: list[Any] = [None] * len(self.radii)

    def _sim(self, i: int, n_agents: int) -> tuple[Any, bool]:
        """Person ``i``'s simulator for ``n_agents`` agents, and whether it is new (empty)."""
        sim = self._sims[i]
        if sim is not None and sim.get_num_agents() == n_agents:
            return sim, False
        import pyrvo

        params = (self.neighbor_dist, self.max_neighbors, self.time_horizon,
                  self.time_horizon_obst)
        sim = pyrvo.RVOSimulator(self.time_step_s, *params, 0.3, 1.0)
        for x0, y0, x1, y1 in self._walls:  # counter-clockwise
            sim.add_obstacle([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        if self._walls:
            sim.process_obstacles()
        self._sims[i] = sim
        return sim, True

    def decide(self, pos: FloatArray, vel: FloatArray, goals: FloatArray,
               robot: tuple[FloatArray, FloatArray, float] | None) -> FloatArray:
        """Every person's new velocity ``(N, 2)`` from the state now.

        Every person's simulator gets every agent's position and velocity anew (a fresh
        simulator, as CrowdNav's), read once as Python floats for all of them; the others'
        preferred velocity, zero, is set when the simulator is made (RVO2 never changes it).
        """
        n = len(pos)
        out = np.zeros((n, 2))
        params = (self.neighbor_dist, self.max_neighbors, self.time_horizon,
                  self.time_horizon_obst)
        pad = 0.01 + self.safety_space
        p_all = [(a, b) for a, b in np.asarray(pos, dtype=float).tolist()]
        v_all = [(a, b) for a, b in np.asarray(vel, dtype=float).tolist()]
        r_all = [r + pad for r in self.radii.tolist()]
        v_pref = self.v_pref.tolist()
        if robot is not None:
            p_all.append((float(robot[0][0]), float(robot[0][1])))
            v_all.append((float(robot[1][0]), float(robot[1][1])))
            r_all.append(float(robot[2]) + pad)
        m = len(p_all)  # the people, then the robot when it is seen
        for i, ((px, py), (gx, gy)) in enumerate(zip(p_all[:n], goals.tolist(), strict=True)):
            order = [i, *range(i), *range(i + 1, m)]  # itself as agent 0, then the others
            sim, new = self._sim(i, m)
            if new:
                for a, j in enumerate(order):
                    sim.add_agent(p_all[j], *params, r_all[j],
                                  v_pref[i] if a == 0 else self.max_speed_others, v_all[j])
                    if a:
                        sim.set_agent_pref_velocity(a, (0.0, 0.0))
            else:
                for a, j in enumerate(order):
                    sim.set_agent_position(a, p_all[j])
                    sim.set_agent_velocity(a, v_all[j])
            dx, dy = gx - px, gy - py
            speed = math.hypot(dx, dy)
            if speed > v_pref[i]:
                dx, dy = dx / speed * v_pref[i], dy / speed * v_pref[i]
            sim.set_agent_pref_velocity(0, (dx, dy))
            sim.do_step()
            v_new = sim.get_agent_velocity(0)
            out[i] = (v_new.x, v_new.y)
        return out


@HUMAN_POLICIES.register("sfm")
class SocialForceHumans:
    """The social force model (Helbing, Farkas & Vicsek 2000; see the module notes)."""

    tau_s = 0.5
    a_n = 2000.0
    b_m = 0.08
    mass_kg = 80.0
    substeps = 5

    def __init__(self, radii: FloatArray, v_pref: FloatArray, time_step_s: float,
                 grid: OccupancyGrid | None) -> None:
        self.radii = np.asarray(radii, dtype=float)
        self.v_pref = np.asarray(v_pref, dtype=float)
        self.time_step_s = float(time_step_s)
        self._field = None if grid is None or not grid.occupied.any() else grid.distance

    def _wall_force(self, p: FloatArray, r: float) -> FloatArray:
        if self._field is None:
            return np.zeros(2)
        h = 0.05
        x, y = float(p[0]), float(p[1])
        d = self._field.at(x, y) - r
        gx = (self._field.at(x + h, y) - self._field.at(x - h, y)) / (2 * h)
        gy = (self._field.at(x, y + h) - self._field.at(x, y - h)) / (2 * h)
        g = np.array([gx, gy])
        norm = float(np.hypot(*g))
        if norm == 0:
            return np.zeros(2)
        return self.a_n * math.exp(-d / self.b_m) * g / norm

    def decide(self, pos: FloatArray, vel: FloatArray, goals: FloatArray,
               robot: tuple[FloatArray, FloatArray, float] | None) -> FloatArray:
        """Every person's velocity after one time step of the forces from the state now."""
        n = len(pos)
        p = np.array(pos, dtype=float)
        v = np.array(vel, dtype=float)
        h = self.time_step_s / self.substeps
        out = np.zeros((n, 2))
        for _ in range(self.substeps):
            d = goals - p
            dist = np.hypot(d[:, 0], d[:, 1])
            e = np.divide(d, dist[:, None], out=np.zeros_like(d), where=dist[:, None] > 1e-9)
            desired = e * np.minimum(self.v_pref, dist / self.tau_s)[:, None]
            f = (desired - v) / self.tau_s * self.mass_kg
            for i in range(n):
                for j in range(n):
                    if j != i:
                        f[i] += self._pair(p[i], p[j], self.radii[i] + self.radii[j])
                if robot is not None:
                    f[i] += self._pair(p[i], robot[0], self.radii[i] + robot[2])
                f[i] += self._wall_force(p[i], self.radii[i])
            v = v + f / self.mass_kg * h
            speed = np.hypot(v[:, 0], v[:, 1])
            over = speed > self.v_pref
            v[over] *= (self.v_pref[over] / speed[over])[:, None]
            p = p + v * h
            out = v
        # the velocity that walks the substeps' displacement in one step
        return np.asarray((p - pos) / self.time_step_s if n else out)

    def _pair(self, a: FloatArray, b: FloatArray, r_sum: float) -> FloatArray:
        d = a - b
        dist = math.hypot(float(d[0]), float(d[1]))
        if dist < 1e-9:
            return np.zeros(2)
        return np.asarray(self.a_n * math.exp((r_sum - dist) / self.b_m) * d / dist)


# ---------------------------------------------------------------------------------------------
# The crowd
# ---------------------------------------------------------------------------------------------

def point_segment_distance(p0: FloatArray, p1: FloatArray) -> FloatArray:
    """Distance from the origin to each segment ``p0[k] -> p1[k]`` (``(K, 2)`` each)."""
    d = p1 - p0
    dd = np.einsum("ij,ij->i", d, d)
    u = np.divide(-np.einsum("ij,ij->i", p0, d), dd, out=np.zeros(len(d)), where=dd > 0)
    u = np.clip(u, 0.0, 1.0)
    c = p0 + u[:, None] * d
    return np.asarray(np.hypot(c[:, 0], c[:, 1]))


class Crowd:
    """The people of one world, stepped together (see the module notes).

    Args:
        members: ``(index in the world's list, obstacle)`` of each reactive obstacle.
        grid: the true static map (walls the people avoid), or None.
        settings: timing and rules.
    """

    def __init__(self, members: list[tuple[int, DynamicObstacle]], grid: OccupancyGrid | None,
                 settings: CrowdSettings) -> None:
        self.settings = settings
        self.index = np.array([i for i, _ in members], dtype=np.int64)
        self.motions: list[ReactiveMotion] = [d.motion for _, d in members]  # type: ignore[misc]
        for _, d in members:
            if d.shape != "disc":
                raise ConfigError(f"a person ({d.motion.policy}) must be a disc, got "  # type: ignore[attr-defined]
                                  f"{d.shape!r}", d.name)
        self.radii = np.array([d.size_m for _, d in members], dtype=float)
        self.v_pref = np.array([m.v_pref_mps for m in self.motions], dtype=float)
        self.goals = np.array([m.goal for m in self.motions], dtype=float).reshape(-1, 2)
        self._grid = grid
        self.reset()

    def reset(self) -> None:
        """Back to the start: every person at its start, no step walked, nothing judged."""
        tau = self.settings.time_step_s
        for m in self.motions:
            m.reset(tau)
        self._policies: dict[str, Any] = {}
        for name in sorted({m.policy for m in self.motions}):
            mask = np.array([m.policy == name for m in self.motions])
            self._policies[name] = (mask, HUMAN_POLICIES.get(name, "motion")(
                self.radii[mask], self.v_pref[mask], tau, self._grid))
        self.k = 0
        self.over = False
        """Whether CrowdNav's collision rule ended the episode."""
        self.log: list[tuple[float, float, float, bool]] = []
        """Per control cycle: ``(t0, t1, min swept surface distance, contact)``."""

    def _decide(self, robot: tuple[FloatArray, FloatArray, float] | None) -> None:
        state = [m.now for m in self.motions]
        pos = np.array([s[0] for s in state]).reshape(-1, 2)
        vel = np.array([s[1] for s in state]).reshape(-1, 2)
        new = np.zeros_like(pos)
        for mask, policy in self._policies.values():
            new[mask] = policy.decide(pos[mask], vel[mask], self.goals[mask], robot)
        # every person of every policy sees everyone: a second pass is not needed for one
        # policy; with two, each sees the others at the same instant's state (above)
        for m, v in zip(self.motions, new, strict=True):
            m._append(v)

    def advance(self, t0: float, xy0: FloatArray, vxy0: FloatArray, t1: float,
                xy1: FloatArray, robot_radius: float) -> None:
        """Walk the people from ``t0`` to ``t1`` while the robot goes ``xy0`` -> ``xy1``.

        Every decision instant in ``[t0, t1)`` is decided with the robot's state there
        (``vxy0``, the robot's velocity over its last step, at ``t0``; on the step between), then
        CrowdNav's swept test of the step is logged.
        """
        tau = self.settings.time_step_s
        xy0 = np.asarray(xy0, dtype=float)
        xy1 = np.asarray(xy1, dtype=float)
        span = t1 - t0
        v_step = (xy1 - xy0) / span if span > 0 else np.zeros(2)
        # the people's state at t0 (before this cycle's decisions): CrowdNav's observable one
        now = [m._at(t0) for m in self.motions]
        p_h = np.array([a for a, _ in now]).reshape(-1, 2)
        v_h = np.array([b for _, b in now]).reshape(-1, 2)
        while self.k * tau < t1 - _EPS_T:
            tk = self.k * tau
            robot = None
            if self.settings.visible:
                if abs(tk - t0) <= _EPS_T:
                    robot = (xy0, np.asarray(vxy0, dtype=float), robot_radius)
                else:
                    robot = (xy0 + v_step * (tk - t0), v_step, robot_radius)
            self._decide(robot)
            self.k += 1
        # CrowdNav's collision test: the people at their shown velocity, the robot at this
        # step's, relative motion over the step against the sum of the radii
        if len(p_h):
            rel0 = p_h - xy0
            rel1 = rel0 + (v_h - v_step) * span
            d = point_segment_distance(rel0, rel1) - self.radii - robot_radius
            dmin = float(d.min())
        else:
            dmin = math.inf
        contact = dmin < 0
        self.log.append((t0, t1, dmin, contact))
        if contact and self.settings.end_on_collision:
            self.over = True

    def metrics(self, reached: bool, v_pref_mps: float) -> dict[str, Any]:
        """CrowdNav's outcome, discomfort, separation and reward of the cycles logged.

        The first step with contact is a collision (CrowdNav tests it before the goal); else a
        reached goal is a success; else a timeout.
        """
        s = self.settings
        steps = len(self.log)
        contact_at = next((j for j, row in enumerate(self.log) if row[3]), None)
        collision = contact_at is not None
        success = bool(reached) and not collision
        end: int = contact_at if contact_at is not None else steps - 1
        success_r, collision_r, factor, gamma = s.reward
        reward = 0.0
        danger = 0
        danger_sum = 0.0
        dmin_all = math.inf
        for j, (t0, t1, d, _) in enumerate(self.log[: end + 1]):
            dmin_all = min(dmin_all, d)
            r = 0.0
            terminal = j == end and (collision or success)
            if terminal:
                r = collision_r if collision else success_r
            elif d < s.discomfort_m:
                danger += 1
                danger_sum += d
                r = (d - s.discomfort_m) * factor * (t1 - t0)
            reward += gamma ** (t0 * v_pref_mps) * r
        t_end = self.log[end][1] if steps else 0.0
        return {
            "success": success,
            "crowd_collision": collision,
            "crowd_timeout": not success and not collision,
            "crowd_time_s": t_end,
            "crowd_steps": end + 1 if steps else 0,
            "discomfort_steps": danger,
            "discomfort_frequency": danger / (end + 1) if steps else 0.0,
            "discomfort_distance_sum_m": danger_sum,
            "min_separation_m": dmin_all if steps else math.inf,
            "crowdnav_reward": reward,
        }

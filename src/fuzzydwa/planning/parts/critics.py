"""Scoring terms, pure functions returning ``(B,)``, and the registered critics built on them.

Every term is a raw value where larger is better; its weight and the normalisation by the sum
over admissible samples (the paper's equation 10) live in
:func:`fuzzydwa.planning.core.scoring.score`, not here.

Registered critics (:data:`fuzzydwa.planning.core.parts.CRITICS`), each ``(robot=, window=, name=,
...)``: ``heading``, ``clearance``, ``velocity`` (Fox et al.), ``passable-heading``,
``dist`` and ``new-velocity`` (the paper's improved terms, section 3.2.2). A new critic is one
class in its own module registered with ``@CRITICS.register("my-critic")``; planners pick it by
name (``planner: sampled`` with ``critics: [...]`` in a scenario file).

Each built-in critic's rule is a compiled term kernel (``*_term_kernel``): its NumPy-facing
function and ``score`` call it over the batch, and it offers it to the fused cycle with
``fused_term()``; a planner whose
critics all do runs its cycles fused (:mod:`fuzzydwa.planning.fused.cycle`). A critic without one
(a user's) makes its planner run the named parts instead, with nothing else changed.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzydwa.config import RobotConfig, WindowConfig, validate_values
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.base import Observation
from fuzzydwa.planning.core.parts import CRITICS, CriticHooks, Cycle, FusedTerm
from fuzzydwa.world.grid import DistanceField, bilinear_low_at, edge_distance
from fuzzydwa.world.obstacles import surface_distance
from fuzzydwa.world.world import ObstacleState

__all__ = [
    "heading",
    "clearance",
    "velocity",
    "passable_sectors",
    "passable_heading",
    "goal_progress",
    "relative_velocity",
    "wrap_angle",
    "CriticBase",
    "critic_term",
    "HeadingCritic",
    "ClearanceCritic",
    "VelocityCritic",
    "PassableHeadingCritic",
    "DistCritic",
    "NewVelocityCritic",
    "KIND_HEADING",
    "KIND_CLEARANCE",
    "KIND_VELOCITY",
    "KIND_PASSABLE_HEADING",
    "KIND_DIST",
    "KIND_NEW_VELOCITY",
    "heading_term_kernel",
    "clearance_term_kernel",
    "velocity_term_kernel",
    "passable_heading_term_kernel",
    "dist_term_kernel",
    "new_velocity_term_kernel",
    "goal_progress_kernel",
    "relative_velocity_kernel",
]

FloatArray = NDArray[np.float64]


def wrap_angle(a: ArrayLike) -> FloatArray:
    """Angles wrapped to ``[-pi, pi)`` (rad)."""
    return np.asarray((np.asarray(a, dtype=np.float64) + np.pi) % (2.0 * np.pi) - np.pi)


def heading(rollouts: FloatArray, target_xy: tuple[float, float]) -> FloatArray:
    """Classic heading: ``180 - |angle from the end heading to the target direction|``.

    Units degrees; range [0, 180]; larger when the rollout ends facing the target (the target
    direction is taken from the rollout's end point).
    """
    end = rollouts[:, -1, :]
    bearing = np.arctan2(target_xy[1] - end[:, 1], target_xy[0] - end[:, 0])
    out = np.empty(len(end))
    heading_term_kernel(bearing, np.ascontiguousarray(end[:, 2]), out)
    return out


def clearance(min_clearance_m: FloatArray, cap_m: float) -> FloatArray:
    """Clearance: smallest footprint clearance along the whole rollout, clipped to [0, cap].

    Units metres; range [0, cap_m]; larger is safer.
    """
    c = np.ascontiguousarray(min_clearance_m, dtype=np.float64)
    out = np.empty(len(c))
    clearance_term_kernel(c, float(cap_m), out)
    return out


def velocity(commands: FloatArray) -> FloatArray:
    """Velocity: the sample's linear speed ``v`` (m/s); larger is faster."""
    out = np.empty(len(commands))
    velocity_term_kernel(np.ascontiguousarray(commands[:, 0], dtype=np.float64), out)
    return out


def passable_sectors(pose: tuple[float, float, float], field: DistanceField,
                     obstacles: ObstacleState, *, n_sectors: int, range_m: float,
                     radius_m: float, step_m: float) -> FloatArray:
    """Free range of each sector of a polar histogram around the robot: ``(n_sectors,)`` m.

    One ray per sector centre (world frame, sector 0 centred on angle ``-pi + pi/n``) is
    marched through the known distance field and the sensed moving obstacles every ``step_m``
    up to ``range_m``; the sector's free range is the distance to the last point before the
    footprint (``radius_m``) would touch an obstacle, or ``range_m`` when none does. Compiled,
    with an early exit per ray; probes that certainly keep the footprint clear (by the map's
    Lipschitz certificate, :meth:`~fuzzydwa.world.grid.DistanceField.clamped_step`, and the
    distance to each obstacle) are not looked up, which changes no result.
    """
    clamp = float(radius_m) + 1.0
    step, mag = field.certificate(clamp)
    lip = max(math.sqrt(2.0) * step / field.resolution_m * (1.0 + 1e-9), 1e-300)
    return _sectors_kernel(float(pose[0]), float(pose[1]), field.values,
                           field.origin_xy_m[0], field.origin_xy_m[1], field.resolution_m,
                           np.ascontiguousarray(obstacles.position, dtype=np.float64),
                           np.asarray(obstacles.size, dtype=np.float64), obstacles.is_square,
                           int(n_sectors), float(range_m), float(radius_m), float(step_m), lip,
                           clamp, 32.0 * 2.0 ** -53 * (mag + clamp + 1.0) + 1e-12)


@numba.njit(cache=True)
def _sectors_kernel(x: float, y: float, values: FloatArray, ox: float, oy: float, res: float,
                    obs_xy: FloatArray, obs_size: FloatArray, obs_square: NDArray[np.bool_],
                    n: int, range_m: float, radius: float, step: float, lip: float,
                    clamp: float, slack: float) -> FloatArray:
    out = np.empty(n)
    m = int(math.ceil(range_m / step))
    k = obs_xy.shape[0]
    inv_lip = (1.0 / lip) * (1.0 - 1e-12)
    for s in range(n):
        ang = -math.pi + (s + 0.5) * (2.0 * math.pi / n)
        c = math.cos(ang)
        sn = math.sin(ang)
        free = range_m
        skip_to = 0.0  # probes up to this distance along the ray keep the footprint clear
        for j in range(1, m + 1):
            r = j * step
            if r <= skip_to:
                continue
            px = x + c * r
            py = y + sn * r
            d, low = bilinear_low_at(values, ox, oy, res, px, py, clamp)
            ahead = (low - slack - radius) * inv_lip
            edge = edge_distance(values, ox, oy, res, px, py) - slack
            if edge < ahead:
                ahead = edge
            for q in range(k):
                e = surface_distance(px, py, obs_xy[q, 0], obs_xy[q, 1], obs_size[q],
                                     obs_square[q])
                if e < d:
                    d = e
                if e - slack - radius < ahead:
                    ahead = e - slack - radius
            if d < radius:
                free = min(max(r - step, 0.0), range_m)
                break
            skip_to = r + ahead - 1e-9 * (1.0 + r)
        out[s] = free
    return out


def passable_heading(rollouts: FloatArray, target_xy: tuple[float, float],
                     pose: tuple[float, float, float], sector_free_m: FloatArray,
                     *, range_m: float, floor: float) -> FloatArray:
    """Heading restricted to the passable area (the paper's section 3.2.2 (1)).

    Rule: the classic heading of each rollout is scaled by ``clip(free / range_m, floor, 1)``,
    where ``free`` is the free range of the histogram sector that contains the bearing from the
    robot to the rollout's end point (:func:`passable_sectors`). A rollout heading into a
    blocked sector keeps at most ``floor`` of its heading score; one into open space keeps all.
    Units degrees; range [0, 180].
    """
    end = np.ascontiguousarray(rollouts[:, -1, :].T)
    bearing = np.arctan2(target_xy[1] - end[1], target_xy[0] - end[0])
    moved = np.arctan2(end[1] - pose[1], end[0] - pose[0])
    out = np.empty(end.shape[1])
    passable_heading_term_kernel(bearing, moved, end[0], end[1], end[2], float(pose[0]),
                                 float(pose[1]),
                                 np.ascontiguousarray(sector_free_m, dtype=np.float64),
                                 float(range_m), float(floor), out)
    return out


def goal_progress(rollouts: FloatArray, target_xy: tuple[float, float],
                  pose: tuple[float, float, float]) -> FloatArray:
    """Dist_goal: how much nearer to the target each rollout ends than the worst one does.

    ``(d_now - d_end) - min over samples of (d_now - d_end)``. Shifting by the worst sample
    (rather than by a constant) keeps the term non-negative without diluting it: after the
    normalisation by the sum over samples a constant offset would flatten the differences.
    Units metres; range [0, 2 v_max horizon]; larger ends nearer the sub-goal.
    """
    end = np.ascontiguousarray(rollouts[:, -1, :2].T)
    out = np.empty(end.shape[1])
    goal_progress_kernel(end[0], end[1], float(pose[0]), float(pose[1]), float(target_xy[0]),
                         float(target_xy[1]), out)
    return out


def relative_velocity(rollouts: FloatArray, commands: FloatArray,
                      pose: tuple[float, float, float], obstacles: ObstacleState,
                      *, range_m: float, step: int) -> FloatArray:
    """ΔVelocity: speed difference to the nearest moving obstacle (section 3.2.2 (3)).

    The closing speed of a sample is the component of ``robot velocity - obstacle velocity``
    along the line from the robot to the nearest sensed moving obstacle (the robot velocity is
    ``v`` along the rollout heading after ``step`` steps). The term is
    ``max over samples of closing - closing``, so samples that close in more slowly (or move
    away) score higher; combined with ``m * Velocity`` it slows the robot near a moving obstacle
    without making it stop. When no moving obstacle is within ``range_m`` (surface distance) the
    term is zero for every sample and so does not change the choice.
    Units m/s; range [0, 2 (v_max + |v_obstacle|)].
    """
    out = np.empty(len(commands))
    v, th, pos, vel, size = _velocity_args(rollouts, commands, obstacles, step)
    relative_velocity_kernel(v, th, pos, vel, size, float(pose[0]), float(pose[1]),
                             float(range_m), out)
    return out


def _velocity_args(rollouts: FloatArray, commands: FloatArray, obstacles: ObstacleState,
                   step: int
                   ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    # (v, heading after ``step`` steps, obstacle positions, velocities, sizes) for the kernels
    th = rollouts[:, min(step, rollouts.shape[1] - 1), 2]
    return (np.ascontiguousarray(commands[:, 0], dtype=np.float64),
            np.ascontiguousarray(th, dtype=np.float64),
            np.ascontiguousarray(obstacles.position, dtype=np.float64),
            np.ascontiguousarray(obstacles.velocity, dtype=np.float64),
            np.ascontiguousarray(obstacles.size, dtype=np.float64))


# ---------------------------------------------------------------------------------------------
# Compiled term kernels (the fused cycle's; the same arithmetic as the functions above)
# ---------------------------------------------------------------------------------------------

KIND_HEADING = 0
"""Term kernel of :class:`HeadingCritic` (:func:`heading_term_kernel`)."""
KIND_CLEARANCE = 1
"""Term kernel of :class:`ClearanceCritic` (:func:`clearance_term_kernel`)."""
KIND_VELOCITY = 2
"""Term kernel of :class:`VelocityCritic` (:func:`velocity_term_kernel`)."""
KIND_PASSABLE_HEADING = 3
"""Term kernel of :class:`PassableHeadingCritic` (:func:`passable_heading_term_kernel`)."""
KIND_DIST = 4
"""Term kernel of :class:`DistCritic` (:func:`dist_term_kernel`)."""
KIND_NEW_VELOCITY = 5
"""Term kernel of :class:`NewVelocityCritic` (:func:`new_velocity_term_kernel`)."""


@numba.njit(cache=True, inline="always")
def _heading_one(bearing: float, end_theta: float) -> float:
    a = bearing - end_theta
    return 180.0 - abs((a + math.pi) % (2.0 * math.pi) - math.pi) * (180.0 / math.pi)


@numba.njit(cache=True)
def heading_term_kernel(bearing: FloatArray, end_theta: FloatArray, out: FloatArray) -> None:
    """:func:`heading`, from NumPy's ``arctan2`` bearings and the end headings.

    ``bearing``: of the target seen from each rollout's end point.
    """
    for i in range(out.shape[0]):
        out[i] = _heading_one(bearing[i], end_theta[i])


@numba.njit(cache=True, inline="always")
def _clip_clearance(c: float, cap: float) -> float:
    return min(max(c, 0.0), cap)


@numba.njit(cache=True)
def clearance_term_kernel(min_clearance: FloatArray, cap: float, out: FloatArray) -> None:
    """:func:`clearance`: the rollout's smallest clearance clipped to ``[0, cap]``."""
    for i in range(out.shape[0]):
        out[i] = _clip_clearance(min_clearance[i], cap)


@numba.njit(cache=True)
def velocity_term_kernel(v: FloatArray, out: FloatArray) -> None:
    """:func:`velocity`: the sample's ``v``."""
    for i in range(out.shape[0]):
        out[i] = v[i]


@numba.njit(cache=True)
def passable_heading_term_kernel(bearing: FloatArray, bearing_moved: FloatArray,
                                 end_x: FloatArray, end_y: FloatArray, end_theta: FloatArray,
                                 x0: float, y0: float, sectors: FloatArray, range_m: float,
                                 floor: float, out: FloatArray) -> None:
    """:func:`passable_heading`, from NumPy's ``arctan2`` bearings.

    ``bearing``: of the target from each end point; ``bearing_moved``: of each end point from
    the robot.
    """
    n = sectors.shape[0]
    for i in range(out.shape[0]):
        base = _heading_one(bearing[i], end_theta[i])
        dx = end_x[i] - x0
        dy = end_y[i] - y0
        b = bearing_moved[i] if math.hypot(dx, dy) > 1e-6 else end_theta[i]
        idx = int((b + math.pi) / (2 * math.pi) * n)
        idx = min(max(idx, 0), n - 1)
        factor = min(max(sectors[idx] / range_m, floor), 1.0)
        out[i] = base * factor


@numba.njit(cache=True)
def goal_progress_kernel(end_x: FloatArray, end_y: FloatArray, x0: float, y0: float,
                         tx: float, ty: float, out: FloatArray) -> None:
    """:func:`goal_progress` of the rollouts ending at ``(end_x, end_y)``."""
    d_now = math.hypot(tx - x0, ty - y0)
    lowest = np.inf
    for i in range(out.shape[0]):
        progress = d_now - math.hypot(tx - end_x[i], ty - end_y[i])
        out[i] = progress
        lowest = min(lowest, progress)
    for i in range(out.shape[0]):
        out[i] = out[i] - lowest


@numba.njit(cache=True)
def dist_term_kernel(min_clearance: FloatArray, end_x: FloatArray, end_y: FloatArray,
                     x0: float, y0: float, tx: float, ty: float, a: float, b: float, cap: float,
                     travel2: float, out: FloatArray) -> None:
    """:class:`DistCritic`'s term; ``travel2`` is twice the farthest a rollout travels."""
    goal_progress_kernel(end_x, end_y, x0, y0, tx, ty, out)
    for i in range(out.shape[0]):
        c = _clip_clearance(min_clearance[i], cap)
        out[i] = a * c / cap + b * out[i] / travel2


@numba.njit(cache=True)
def relative_velocity_kernel(v: FloatArray, th: FloatArray, obs_pos: FloatArray,
                             obs_vel: FloatArray, obs_size: FloatArray, x0: float, y0: float,
                             range_m: float, out: FloatArray) -> None:
    """:func:`relative_velocity` of samples of speed ``v`` heading ``th`` (after the step)."""
    b = out.shape[0]
    k = obs_pos.shape[0]
    near = -1
    if k > 0:
        best = np.inf
        for q in range(k):
            e = math.hypot(obs_pos[q, 0] - x0, obs_pos[q, 1] - y0) - obs_size[q]
            if e < best:
                best = e
                near = q
        if best > range_m:
            near = -1
    if near < 0:
        for i in range(b):
            out[i] = 0.0
        return
    rx = obs_pos[near, 0] - x0
    ry = obs_pos[near, 1] - y0
    u = max(math.hypot(rx, ry), 1e-9)
    ux = rx / u
    uy = ry / u
    top = -np.inf
    for i in range(b):
        vx = v[i] * math.cos(th[i]) - obs_vel[near, 0]
        vy = v[i] * math.sin(th[i]) - obs_vel[near, 1]
        closing = vx * ux + vy * uy
        out[i] = closing
        top = max(top, closing)
    for i in range(b):
        out[i] = top - out[i]


@numba.njit(cache=True)
def new_velocity_term_kernel(v: FloatArray, th: FloatArray, obs_pos: FloatArray,
                             obs_vel: FloatArray, obs_size: FloatArray, x0: float, y0: float,
                             m: float, n: float, range_m: float, v_max: float, out: FloatArray
                             ) -> None:
    """:class:`NewVelocityCritic`'s term (:func:`relative_velocity_kernel`).

    ``th``: each sample's heading after its critic's ``velocity_step`` steps.
    """
    fastest = 0.0
    for q in range(obs_vel.shape[0]):
        fastest = max(fastest, math.hypot(obs_vel[q, 0], obs_vel[q, 1]))
    s_max2 = 2 * (v_max + fastest)
    relative_velocity_kernel(v, th, obs_pos, obs_vel, obs_size, x0, y0, range_m, out)
    for i in range(out.shape[0]):
        out[i] = m * v[i] / v_max + n * out[i] / s_max2


# ---------------------------------------------------------------------------------------------
# Registered critics
# ---------------------------------------------------------------------------------------------

def critic_term(critic: object) -> str:
    """The canonical name of the term ``critic`` fills, for showing weights across planners.

    Planners name their critics as they like (dwa's clearance critic is ``clearance``,
    fuzzy-dwa's improved distance critic ``dist``, its passable heading ``heading``); the
    term is what they have in common: ``heading`` (:class:`HeadingCritic`,
    :class:`PassableHeadingCritic`), ``dist`` (the obstacle-distance term β weighs:
    :class:`ClearanceCritic`, Fox et al.'s *dist*, and :class:`DistCritic`) and ``velocity``
    (:class:`VelocityCritic`, :class:`NewVelocityCritic`). A critic without a ``term`` (a
    user's) is its own: its ``name``. Records keep the critics' names (``weight_<name>``);
    only what shows them side by side (the episode viewer) groups them by term.
    """
    term = getattr(critic, "term", "")
    return str(term) if term else str(getattr(critic, "name", ""))


class CriticBase(CriticHooks):
    """Convenience base of the built-in critics: a name, and the defaults of the hooks.

    The hooks' defaults are :class:`~fuzzydwa.planning.core.parts.CriticHooks`' (no episode state,
    preparation, rejection, debrief or compiled term).

    Args:
        robot, window: the planner's configs.
        name: the term's name in weights and records (default: the class's ``default_name``).

    ``term`` (a class attribute) is the term of the evaluation function
    ``G = α·heading + β·dist + γ·velocity`` (Fox et al. 1997; the paper's equation 9) the
    critic fills, the same for a critic and its improved form (see :func:`critic_term`);
    empty for a critic that fills none of them.
    """

    default_name = ""
    term = ""

    def __init__(self, *, robot: RobotConfig, window: WindowConfig, name: str | None = None
                 ) -> None:
        self.robot = robot
        self.window = window
        self.name = str(name) if name is not None else self.default_name
        if not self.name:
            raise PlannerError("a critic needs a non-empty name", "critic")

    def score(self, cycle: Cycle) -> FloatArray:  # pragma: no cover - abstract
        """Raw ``(B,)`` scores (each critic's own)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


@CRITICS.register("heading")
class HeadingCritic(CriticBase):
    """Fox et al.'s heading toward the target (:func:`heading`), degrees."""

    default_name = "heading"
    term = "heading"

    def score(self, cycle: Cycle) -> FloatArray:
        """Raw ``(B,)`` scores."""
        return heading(cycle.batch.rollouts, cycle.target)

    def fused_term(self) -> FusedTerm:
        """:func:`heading_term_kernel`."""
        return FusedTerm(KIND_HEADING)


@CRITICS.register("clearance")
class ClearanceCritic(CriticBase):
    """Smallest clearance along the rollout, capped at ``window.clearance_cap_m`` (m)."""

    default_name = "clearance"
    term = "dist"

    def score(self, cycle: Cycle) -> FloatArray:
        """Raw ``(B,)`` scores."""
        return clearance(cycle.batch.min_clearance, self.window.clearance_cap_m)

    def fused_term(self) -> FusedTerm:
        """:func:`clearance_term_kernel`."""
        return FusedTerm(KIND_CLEARANCE, (self.window.clearance_cap_m,))


@CRITICS.register("velocity")
class VelocityCritic(CriticBase):
    """The sample's forward speed (m/s)."""

    default_name = "velocity"
    term = "velocity"

    def score(self, cycle: Cycle) -> FloatArray:
        """Raw ``(B,)`` scores."""
        return velocity(cycle.batch.commands)

    def fused_term(self) -> FusedTerm:
        """:func:`velocity_term_kernel`."""
        return FusedTerm(KIND_VELOCITY)


@CRITICS.register("passable-heading")
class PassableHeadingCritic(CriticBase):
    """Heading restricted to the passable area (:func:`passable_heading`, section 3.2.2 (1)).

    Args:
        sectors: sectors of the polar histogram.
        passable_range_m: how far each sector is probed (m).
        blocked_floor: heading factor left to a fully blocked sector, in [0, 1].
    """

    default_name = "passable-heading"
    term = "heading"

    def __init__(self, *, robot: RobotConfig, window: WindowConfig, name: str | None = None,
                 sectors: int = 36, passable_range_m: float = 2.0,
                 blocked_floor: float = 0.2) -> None:
        super().__init__(robot=robot, window=window, name=name)
        self.sectors = int(sectors)
        self.passable_range_m = float(passable_range_m)
        self.blocked_floor = float(blocked_floor)
        validate_values(vars(self), self.name, positive=("sectors", "passable_range_m"),
                        non_negative=("blocked_floor",))
        if self.blocked_floor > 1:
            raise PlannerError(f"blocked_floor must be in [0, 1], got {self.blocked_floor}",
                               self.name)

    def prepare(self, cycle: Cycle) -> None:
        """Probe the polar histogram once for the cycle."""
        cycle.shared[f"{self.name}.sectors"] = self.sector_ranges(cycle.obs)

    def sector_ranges(self, obs: Observation) -> FloatArray:
        """The free range of each sector around the robot (:func:`passable_sectors`)."""
        field = obs.known_grid.distance
        return passable_sectors(obs.pose, field, obs.obstacles, n_sectors=self.sectors,
                                range_m=self.passable_range_m, radius_m=self.robot.radius_m,
                                step_m=max(field.resolution_m, 0.05))

    def fused_term(self) -> FusedTerm:
        """:func:`passable_heading_term_kernel`, the sectors probed in the same compiled call.

        Params: the range, the floor, the number of sectors, the footprint radius (what
        :meth:`sector_ranges` gives :func:`passable_sectors`).
        """
        return FusedTerm(KIND_PASSABLE_HEADING, (self.passable_range_m, self.blocked_floor,
                                                 float(self.sectors), self.robot.radius_m))

    def score(self, cycle: Cycle) -> FloatArray:
        """Raw ``(B,)`` scores."""
        return passable_heading(cycle.batch.rollouts, cycle.target, cycle.obs.pose,
                                cycle.shared[f"{self.name}.sectors"],
                                range_m=self.passable_range_m, floor=self.blocked_floor)


@CRITICS.register("dist")
class DistCritic(CriticBase):
    """``Dist = a * obstacle + b * goal`` (section 3.2.2 (2)), both parts made comparable.

    Obstacle: the clearance term over its cap (0..1); goal: :func:`goal_progress` over twice
    the farthest a rollout can travel (0..1).
    """

    default_name = "dist"
    term = "dist"

    def __init__(self, *, robot: RobotConfig, window: WindowConfig, name: str | None = None,
                 a: float = 1.0, b: float = 1.0) -> None:
        super().__init__(robot=robot, window=window, name=name)
        self.a = float(a)
        self.b = float(b)
        validate_values(vars(self), self.name, non_negative=("a", "b"))

    def score(self, cycle: Cycle) -> FloatArray:
        """Raw ``(B,)`` scores."""
        a, b, cap, travel2 = self.fused_term().params
        batch = cycle.batch
        end = np.ascontiguousarray(batch.rollouts[:, -1, :2].T)
        out = np.empty(end.shape[1])
        pose, target = cycle.obs.pose, cycle.target
        dist_term_kernel(np.ascontiguousarray(batch.min_clearance, dtype=np.float64), end[0],
                         end[1], float(pose[0]), float(pose[1]), float(target[0]),
                         float(target[1]), a, b, cap, travel2, out)
        return out

    def fused_term(self) -> FusedTerm:
        """:func:`dist_term_kernel`."""
        cap = self.window.clearance_cap_m
        travel = self.robot.v_max_mps * self.window.horizon_s
        return FusedTerm(KIND_DIST, (self.a, self.b, cap, 2 * travel))


@CRITICS.register("new-velocity")
class NewVelocityCritic(CriticBase):
    """``NewVelocity = m * Velocity + n * ΔVelocity`` (section 3.2.2 (3)), made comparable.

    Velocity over ``v_max``; :func:`relative_velocity` over twice the largest closing speed.

    Args:
        m, n: the two weights.
        dynamic_range_m: a moving obstacle closer than this engages ΔVelocity (m).
        velocity_step: rollout step whose heading gives the robot's velocity direction.
    """

    default_name = "new-velocity"
    term = "velocity"

    def __init__(self, *, robot: RobotConfig, window: WindowConfig, name: str | None = None,
                 m: float = 1.0, n: float = 1.0, dynamic_range_m: float = 3.0,
                 velocity_step: int = 10) -> None:
        super().__init__(robot=robot, window=window, name=name)
        self.m = float(m)
        self.n = float(n)
        self.dynamic_range_m = float(dynamic_range_m)
        self.velocity_step = int(velocity_step)
        validate_values(vars(self), self.name, positive=("dynamic_range_m",),
                        non_negative=("m", "n", "velocity_step"))

    def score(self, cycle: Cycle) -> FloatArray:
        """Raw ``(B,)`` scores."""
        obs, batch = cycle.obs, cycle.batch
        out = np.empty(len(batch.commands))
        v, th, pos, vel, size = _velocity_args(batch.rollouts, batch.commands, obs.obstacles,
                                               self.velocity_step)
        new_velocity_term_kernel(v, th, pos, vel, size, float(obs.pose[0]), float(obs.pose[1]),
                                 self.m, self.n, self.dynamic_range_m, self.robot.v_max_mps, out)
        return out

    def fused_term(self) -> FusedTerm:
        """:func:`new_velocity_term_kernel`."""
        return FusedTerm(KIND_NEW_VELOCITY, (self.m, self.n, self.dynamic_range_m,
                                             float(self.velocity_step), self.robot.v_max_mps))

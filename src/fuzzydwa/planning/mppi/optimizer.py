"""The MPPI optimiser of Nav2 (``src/optimizer.cpp``), one cycle at a time.

One :meth:`Optimizer.eval_control`:

1. the state's speed is the last command, limited to one control period of acceleration from
   the measured speed (Nav2's ``prepare`` with ``open_loop: false``);
2. the control sequence's first entry is pinned to that speed (it is "now"); noise
   ``N(0, std)`` per axis is added to the sequence for every sample (``cvx, cwz[, cvy]``,
   ``(B, T)``; :func:`sample_controls`, NumPy's generator's variates drawn in compiled code);
   the motion model limits them to the acceleration limits (``vx, wz[, vy]``) and
   :func:`~fuzzydwa.planning.mppi.models.integrate` rolls them out (both in one compiled pass,
   :meth:`~fuzzydwa.planning.mppi.models.MotionModel.rollout`);
3. the critics add their costs; the control-effort term
   ``gamma / std^2 * sum_t (c_t - u_t) u_t`` is added per axis; the weights are the softmax
   ``exp(-(cost - min) / temperature)`` normalised; the new sequence is the weighted mean of
   the samples' controls, Savitzky-Golay smoothed, then held to the speed and acceleration
   limits (the first step with one control period, the rest with ``model_dt``) and the
   motion model's hard constraints;
4. the optimal trajectory is checked for lethal or inscribed cells over the next
   ``collision_lookahead_s`` (Nav2's default trajectory validator); a failure, or CostCritic
   finding every sample in collision, resets the sequence and tries again, up to
   ``retry_attempt_limit`` times (then no command: :meth:`eval_control` returns None);
5. the command is sent and the sequence shifted.

**Control period and model_dt.** Nav2 requires ``controller_period == model_dt`` (it shifts
the sequence by one place per cycle and sends entry 1). Our control period is 0.1 s and the
shipped ``model_dt`` 0.05 s, so here a cycle spans ``k = period / model_dt`` (2) model steps
(a whole multiple is required): the command sent is the mean of entries ``1..k`` (the
speeds the plan holds over the coming period; held for the period it covers the plan's
distance), and the sequence is shifted by ``k`` places (each one Nav2's shift: the last entry
repeated). Everything else keeps Nav2's ``model_dt`` and ``time_steps`` (the rollouts, the
critics' point steps, the smoothing).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.mppi import utils
from fuzzydwa.planning.mppi.critics import CriticData, MppiCritic
from fuzzydwa.planning.mppi.models import Constraints, MotionModel, integrate
from fuzzydwa.planning.mppi.utils import INSCRIBED, LETHAL, CostGrid

__all__ = ["MppiSettings", "Optimizer", "softmax_update", "sample_controls", "PHASES"]

FloatArray = NDArray[np.float64]

PHASES = ("noise", "rollout", "critics", "update")
"""The phases :attr:`Optimizer.timings` reports (s, last cycle)."""


@dataclass(frozen=True)
class MppiSettings:
    """Nav2's optimiser settings, with nav2_bringup's ``nav2_params.yaml`` values.

    Attributes:
        batch_size: samples per iteration (2000).
        time_steps: steps per sample (56).
        model_dt: one step (s; 0.05).
        iteration_count: optimisations per cycle (1).
        temperature: the softmax temperature (0.3), > 0.
        gamma: the control-effort weight (0.015), >= 0.
        vx_std, vy_std, wz_std: sampling noise (0.2, 0.2, 0.4), >= 0.
        retry_attempt_limit: resets tried after a failed optimisation (1).
        sgf_order: the Savitzky-Golay filter's order, 1 or 2 (2).
        collision_lookahead_s: how far the optimal trajectory is checked (s; 2.0).
        seed: the noise generator's seed (the episode's noise is reproducible).
    """

    batch_size: int = 2000
    time_steps: int = 56
    model_dt: float = 0.05
    iteration_count: int = 1
    temperature: float = 0.3
    gamma: float = 0.015
    vx_std: float = 0.2
    vy_std: float = 0.2
    wz_std: float = 0.4
    retry_attempt_limit: int = 1
    sgf_order: int = 2
    collision_lookahead_s: float = 2.0
    seed: int = 0

    def __post_init__(self) -> None:
        where = "mppi"
        ints = {"batch_size": 1, "time_steps": 2, "iteration_count": 1,
                "retry_attempt_limit": 0, "seed": 0}
        for name, low in ints.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
                raise PlannerError(f"{name} must be an integer >= {low}, got {v!r}", where)
        for name in ("model_dt", "temperature"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
                raise PlannerError(f"{name} must be > 0, got {v!r}", where)
        for name in ("gamma", "vx_std", "vy_std", "wz_std", "collision_lookahead_s"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise PlannerError(f"{name} must be >= 0, got {v!r}", where)
        if self.sgf_order not in (1, 2):
            raise PlannerError(f"sgf_order must be 1 or 2, got {self.sgf_order!r}", where)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The settings' names."""
        return tuple(f.name for f in fields(cls))


def softmax_update(costs: FloatArray, controls: FloatArray, temperature: float
                   ) -> tuple[FloatArray, FloatArray]:
    """``(weights (B,), new sequence (T,))``: Nav2's information-theoretic update.

    ``w = exp(-(c - min c) / temperature) / sum(...)``; the sequence is ``controls.T @ w``
    for one axis's sampled controls ``(B, T)``.
    """
    w = np.exp((costs - costs.min()) * (-1.0 / temperature))
    w /= w.sum()
    return w, controls.T @ w


class Optimizer:
    """Nav2's optimiser for one robot.

    Args:
        settings: the optimiser's settings.
        constraints: speed and acceleration limits.
        model: the motion model (its constraints the same).
        critics: the critics, in order.
        controller_period_s: the control period (s): a whole multiple of ``model_dt``.

    Raises:
        PlannerError: the period is shorter than, or not a whole multiple of, ``model_dt``.
    """

    def __init__(self, settings: MppiSettings, constraints: Constraints, model: MotionModel,
                 critics: Sequence[MppiCritic], controller_period_s: float) -> None:
        self.settings = settings
        self.constraints = constraints
        self.model = model
        self.critics = tuple(critics)
        ratio = controller_period_s / settings.model_dt
        k = int(round(ratio))
        if k < 1 or abs(ratio - k) > 1e-6:
            raise PlannerError(f"the control period ({controller_period_s} s) must be a whole "
                               f"multiple of model_dt ({settings.model_dt} s)", "mppi")
        self.period = float(controller_period_s)
        self.shift_steps = k
        b, t = settings.batch_size, settings.time_steps
        holo = model.holonomic
        self._noise = np.empty((3 if holo else 2, b, t))
        self.cvx, self.cwz = self._noise[0], self._noise[1]
        self.cvy: FloatArray | None = self._noise[2] if holo else None
        self.vx = np.empty((b, t))
        self.wz = np.empty((b, t))
        self.vy: FloatArray | None = np.empty((b, t)) if holo else None
        self.traj = (np.empty((b, t)), np.empty((b, t)), np.empty((b, t)))
        # the noise's axes (cvx, cwz[, cvy]): their columns of the sequence and their stds
        self._axes = np.array([0, 2, 1][:len(self._noise)], dtype=np.int64)
        self._stds = np.array([settings.vx_std, settings.wz_std, settings.vy_std]
                              [:len(self._noise)])
        self.timings: dict[str, float] = dict.fromkeys(PHASES, 0.0)
        self.last_data: CriticData | None = None
        self.critic_costs: list[FloatArray] = []
        self.softmax_weights: FloatArray = np.full(b, 1.0 / b)
        self.reset()

    @property
    def holonomic(self) -> bool:
        """Whether the motion model uses ``vy``."""
        return bool(self.model.holonomic)

    def reset(self) -> None:
        """A zero control sequence and history, no last command, the noise seeded again."""
        self.sequence = np.zeros((self.settings.time_steps, 3))
        self.history = np.zeros((4, 3))
        self.last_command = np.zeros(3)
        self.rng = np.random.default_rng(self.settings.seed)
        self._first = True

    def _soft_reset(self) -> None:
        # Nav2's reset inside the fallback: the sequence, history and last command, not the
        # noise generator (it keeps running).
        self.sequence[:] = 0.0
        self.history[:] = 0.0
        self.last_command[:] = 0.0

    # -- one cycle ------------------------------------------------------------------------
    def eval_control(self, pose: tuple[float, float, float], speed: tuple[float, float, float],
                     path: FloatArray, path_yaws: FloatArray, local_path_length: float,
                     costmap: CostGrid | None) -> tuple[float, float, float] | None:
        """The command ``(vx, vy, wz)`` for this period, or None.

        None when the optimisation fails ``retry_attempt_limit + 1`` times in a row (Nav2 throws
        ``NoValidControl``).

        Args:
            pose: the robot's ``(x, y, yaw)``.
            speed: its measured ``(vx, vy, wz)``.
            path: the local path ``(P, 2)``.
            path_yaws: its ``(P,)`` yaws.
            local_path_length: its length (m).
            costmap: the costmap (None: no costs, no validation).
        """
        c = self.constraints
        dt = self.period
        if self._first:
            # nothing sent since the reset: no command to predict the speed towards
            self.last_command[:] = speed
            self._first = False
        state = np.array([
            min(max(self.last_command[0], speed[0] + dt * c.ax_min), speed[0] + dt * c.ax_max),
            min(max(self.last_command[1], speed[1] + dt * c.ay_min), speed[1] + dt * c.ay_max)
            if self.holonomic else 0.0,
            min(max(self.last_command[2], speed[2] - dt * c.az_max), speed[2] + dt * c.az_max)])
        attempts = 0
        while True:
            data = None
            for _ in range(self.settings.iteration_count):
                data = self._optimize(pose, state, path, path_yaws, local_path_length, costmap)
            assert data is not None
            valid = self._validate(pose, costmap)
            if not data.fail_flag and valid:
                break
            attempts += 1
            self._soft_reset()
            if attempts > self.settings.retry_attempt_limit:
                return None
        k = self.shift_steps
        cmd = self.sequence[1:k + 1].mean(axis=0)
        # within one period of acceleration of the measured speed, as the base will hold it
        cmd[0] = min(max(cmd[0], speed[0] + dt * c.ax_min), speed[0] + dt * c.ax_max)
        cmd[1] = min(max(cmd[1], speed[1] + dt * c.ay_min), speed[1] + dt * c.ay_max)
        cmd[2] = min(max(cmd[2], speed[2] - dt * c.az_max), speed[2] + dt * c.az_max)
        command = (float(cmd[0]), float(cmd[1]) if self.holonomic else 0.0, float(cmd[2]))
        self.last_command[:] = command
        for _ in range(k):
            utils.shift_columns_by_one_place(self.sequence.T, -1)
        return command

    def _optimize(self, pose: tuple[float, float, float], state: FloatArray, path: FloatArray,
                  path_yaws: FloatArray, local_path_length: float,
                  costmap: CostGrid | None) -> CriticData:
        s = self.settings
        seq = self.sequence
        holo = self.holonomic
        t0 = time.perf_counter()
        self._state = state
        # inter-iteration constraint: entry 0 is "now" (the sequence is shifted every cycle)
        seq[0, 0] = state[0]
        seq[0, 2] = state[2]
        if holo:
            seq[0, 1] = state[1]
        sample_controls(self.rng, self._noise, self._stds, np.ascontiguousarray(seq.T),
                        self._axes)
        t1 = time.perf_counter()
        vx, wz, vy = self.vx, self.wz, self.vy
        x, y, yaws = self.model.rollout(state, self.cvx, self.cwz, self.cvy, vx, wz, vy, pose,
                                        self.traj)
        t2 = time.perf_counter()
        data = CriticData(vx=vx, wz=wz, vy=vy, x=x, y=y, yaws=yaws,
                          path_x=np.ascontiguousarray(path[:, 0]),
                          path_y=np.ascontiguousarray(path[:, 1]),
                          path_yaws=path_yaws, pose=pose, local_path_length=local_path_length,
                          model_dt=s.model_dt, costs=np.zeros(s.batch_size),
                          motion_model=self.model, constraints=self.constraints,
                          costmap=costmap)
        shares = []
        for critic in self.critics:
            before = data.costs.copy()
            critic.add_costs(data)
            shares.append(data.costs - before)
        self.critic_costs = shares
        t3 = time.perf_counter()
        self._update(data.costs)
        t4 = time.perf_counter()
        self.timings = {"noise": t1 - t0, "rollout": t2 - t1, "critics": t3 - t2,
                        "update": t4 - t3}
        self.last_data = data
        return data

    def _update(self, costs: FloatArray) -> None:
        s = self.settings
        seq = self.sequence
        axes: list[tuple[FloatArray, int, float]] = [(self.cvx, 0, s.vx_std)]
        if s.wz_std > 0:
            axes.append((self.cwz, 2, s.wz_std))
        if self.cvy is not None:
            axes.append((self.cvy, 1, s.vy_std))
        for controls, col, std in axes:
            if std > 0:
                u = seq[:, col]
                # gamma / std^2 * sum_t (c_t - u_t) u_t
                costs += (s.gamma / (std * std)) * (controls @ u - float(u @ u))
        w, new_vx = softmax_update(costs, self.cvx, s.temperature)
        self.softmax_weights = w
        seq[:, 0] = new_vx
        seq[:, 2] = self.cwz.T @ w
        if self.cvy is not None:
            seq[:, 1] = self.cvy.T @ w
        utils.savitzky_golay_filter(seq, self.history, s.sgf_order, shift=True)
        self.apply_constraints(seq, speed=(float(self._state[0]), float(self._state[1]),
                                           float(self._state[2])))

    def apply_constraints(self, seq: FloatArray, speed: tuple[float, float, float] | None = None
                          ) -> None:
        """Nav2's ``applyControlSequenceConstraints`` on a ``(T, 3)`` sequence, in place.

        Entry 0 is pinned to ``speed`` (default: the sequence's own entry 0); each entry is
        held to the speed limits and to one step of acceleration from the previous one (the
        first with one control period, the rest with ``model_dt``); the motion model's hard
        constraints apply before and after.
        """
        self.model.apply_constraints(seq)
        if speed is not None:
            seq[0] = speed
        c, s = self.constraints, self.settings
        _constrain_sequence(seq, self.holonomic, c.vx_min, c.vx_max, c.vy, c.wz, c.ax_min,
                            c.ax_max, c.ay_min, c.ay_max, c.az_max, self.period, s.model_dt)
        self.model.apply_constraints(seq)

    def optimal_trajectory(self, pose: tuple[float, float, float]) -> FloatArray:
        """``(T, 3)`` the control sequence rolled out from ``pose``."""
        seq = self.sequence
        vy = seq[None, :, 1].copy() if self.holonomic else None
        x, y, yaw = integrate(seq[None, :, 0].copy(), seq[None, :, 2].copy(), vy, pose,
                              self.settings.model_dt)
        return np.stack([x[0], y[0], yaw[0]], axis=1)

    def _validate(self, pose: tuple[float, float, float], costmap: CostGrid | None) -> bool:
        # Nav2's DefaultOptimalTrajectoryValidator (circular): no lethal or inscribed cell on
        # the optimal trajectory's first collision_lookahead_s (points off the map skipped).
        if costmap is None:
            return True
        n = min(int(self.settings.collision_lookahead_s / self.settings.model_dt),
                self.settings.time_steps)
        traj = self.optimal_trajectory(pose)[:n]
        res = costmap.resolution_m
        h, w = costmap.costs.shape
        fx = (traj[:, 0] - costmap.origin_xy_m[0]) / res
        fy = (traj[:, 1] - costmap.origin_xy_m[1]) / res
        inside = (fx >= 0) & (fy >= 0) & (fx < w) & (fy < h)
        cost = costmap.costs[fy[inside].astype(np.int64), fx[inside].astype(np.int64)]
        return not bool(np.any((cost == LETHAL) | (cost == INSCRIBED)))

    def expected_costs(self) -> list[float]:
        """Each critic's cost in the last update, averaged under its softmax weights."""
        w = self.softmax_weights
        return [float(c @ w) for c in self.critic_costs]

    def info(self) -> dict[str, Any]:
        """What the last optimisation saw: its phases (ms)."""
        return {f"ms_{k}": v * 1e3 for k, v in self.timings.items()}


@numba.njit(cache=True)
def sample_controls(rng: np.random.Generator, noise: FloatArray, stds: FloatArray,
                    columns: FloatArray, axes: NDArray[np.int64]) -> None:
    """Each sample's controls: ``noise[a, i, j] = N(0, 1) * stds[a] + columns[axes[a], j]``.

    The variates are ``rng.standard_normal(out=noise)``'s, in its order (numba's
    ``Generator`` runs NumPy's ziggurat on the same bit generator, whose state moves on as
    NumPy's would), each scaled and added to the control sequence as it is drawn. ``columns``
    is the ``(3, T)`` sequence's transpose.
    """
    n_axes, b, t = noise.shape
    for a in range(n_axes):
        std = stds[a]
        u = columns[axes[a]]
        for i in range(b):
            for j in range(t):
                noise[a, i, j] = rng.standard_normal() * std + u[j]


@numba.njit(cache=True)
def _clamp_accel(last: float, curr: float, min_delta: float, max_delta: float) -> float:
    if last >= 0:
        lo = last + min_delta
        hi = last + max_delta
    else:
        lo = last - max_delta
        hi = last - min_delta
    return min(hi, max(curr, lo))


@numba.njit(cache=True)
def _constrain_sequence(seq: FloatArray, holo: bool, vx_min: float, vx_max: float,
                        vy_max: float, wz_max: float, ax_min: float, ax_max: float,
                        ay_min: float, ay_max: float, az_max: float, first_dt: float,
                        model_dt: float) -> None:
    dt = first_dt
    vx_last = seq[0, 0]
    vy_last = seq[0, 1] if holo else 0.0
    wz_last = seq[0, 2]
    for i in range(seq.shape[0]):
        if i == 1:
            dt = model_dt
        v = min(vx_max, max(seq[i, 0], vx_min))
        v = _clamp_accel(vx_last, v, dt * ax_min, dt * ax_max)
        seq[i, 0] = v
        vx_last = v
        w = min(wz_max, max(seq[i, 2], -wz_max))
        w = _clamp_accel(wz_last, w, -dt * az_max, dt * az_max)
        seq[i, 2] = w
        wz_last = w
        if holo:
            u = min(vy_max, max(seq[i, 1], -vy_max))
            u = _clamp_accel(vy_last, u, dt * ay_min, dt * ay_max)
            seq[i, 1] = u
            vy_last = u

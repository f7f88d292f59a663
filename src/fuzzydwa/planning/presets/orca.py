"""The robot steered by ORCA, like CrowdNav's ORCA baseline (planner ``orca``).

CrowdNav (vita-epfl/CrowdNav, ``crowd_sim/envs/policy/orca.py``) drives its ORCA robot with an
RVO2 simulator of one step: the robot as agent 0 (radius + 0.01 m + safety space, maximum speed
its ``v_pref``, preferred velocity toward the goal capped at ``v_pref``), each sensed person as
an agent of its radius + 0.01 m + safety space whose preferred velocity is zero (their goals are
unknown), neighbour distance 10 m, 10 neighbours, time horizons 5 s; the new velocity of agent
0 is the command. The robot's velocity and the people's are the ones the observation gives.

On a holonomic robot model (``omni``) the command is that velocity in the body frame,
``(v, 0, vy)`` (the robot does not turn: CrowdNav's holonomic robot keeps its heading). On a
unicycle it is turned
into ``(v, w)``: the heading turns toward the velocity within one cycle's reach and the speed is
the velocity's component along the current heading, the one the unicycle's step moves along
(never backwards), within one cycle's acceleration. The static map is not an ORCA
obstacle here (CrowdNav has none); use it where the map is open.
"""

from __future__ import annotations

import math
from typing import Any

from fuzzydwa.config import RobotConfig, WindowConfig, validate_values
from fuzzydwa.planning.core.base import Decision, Observation, PlannerBase, PlanStatus, Problem
from fuzzydwa.planning.core.parts import PLANNERS
from fuzzydwa.robot import robot_model

__all__ = ["OrcaPlanner"]


class OrcaPlanner(PlannerBase):
    """ORCA for the robot (see the module notes).

    Args:
        robot, window: configs (``window.dt_s`` is the ORCA step).
        safety_space: extra radius of every agent (m); CrowdNav's test uses 0.
        neighbor_dist, max_neighbors, time_horizon, time_horizon_obst: RVO2's settings.
    """

    name = "orca"

    def __init__(self, *, robot: RobotConfig, window: WindowConfig, safety_space: float = 0.0,
                 neighbor_dist: float = 10.0, max_neighbors: int = 10,
                 time_horizon: float = 5.0, time_horizon_obst: float = 5.0) -> None:
        validate_values({"safety_space": safety_space, "neighbor_dist": neighbor_dist,
                         "max_neighbors": max_neighbors, "time_horizon": time_horizon,
                         "time_horizon_obst": time_horizon_obst}, "orca",
                        positive=("neighbor_dist", "max_neighbors", "time_horizon",
                                  "time_horizon_obst"), non_negative=("safety_space",))
        self.robot = robot
        self.window = window
        self.safety_space = float(safety_space)
        self.params = (float(neighbor_dist), int(max_neighbors), float(time_horizon),
                       float(time_horizon_obst))
        self.holonomic = len(robot_model(robot).command_axes) > 2
        self._sim: Any = None
        self._goal = (0.0, 0.0)

    @property
    def global_path(self) -> None:
        """No global path."""
        return None

    @property
    def subgoals(self) -> None:
        """No sub-goals."""
        return None

    def reset(self, problem: Problem) -> None:
        """Start a new episode."""
        self._goal = problem.goal_xy
        self._sim = None

    def _velocity_xy(self, obs: Observation) -> tuple[float, float]:
        v, th = float(obs.velocity[0]), float(obs.pose[2])
        c, s = math.cos(th), math.sin(th)
        if self.holonomic:  # the body-frame (v, w, vy) in the world frame
            u = float(obs.velocity[2]) if len(obs.velocity) > 2 else 0.0
            return (v * c - u * s, v * s + u * c)
        return (v * c, v * s)

    def plan(self, obs: Observation) -> Decision:
        """One RVO2 step from the observation: agent 0's new velocity as the command."""
        import pyrvo

        x, y, th = (float(c) for c in obs.pose)
        people = obs.obstacles
        pad = 0.01 + self.safety_space
        n = 1 + len(people)
        sim = self._sim
        if sim is None or sim.get_num_agents() != n:
            sim = self._sim = pyrvo.RVOSimulator(self.window.dt_s, *self.params, 0.3, 1.0)
            sim.add_agent((x, y), *self.params, self.robot.radius_m + pad,
                          self.robot.v_max_mps, self._velocity_xy(obs))
            for k in range(len(people)):
                p, v = people.position[k], people.velocity[k]
                sim.add_agent((float(p[0]), float(p[1])), *self.params,
                              float(people.size[k]) + pad, 1.0, (float(v[0]), float(v[1])))
        else:
            sim.set_agent_position(0, (x, y))
            sim.set_agent_velocity(0, self._velocity_xy(obs))
            for k in range(len(people)):
                p, v = people.position[k], people.velocity[k]
                sim.set_agent_position(k + 1, (float(p[0]), float(p[1])))
                sim.set_agent_velocity(k + 1, (float(v[0]), float(v[1])))
        gx, gy = obs.goal_xy
        dx, dy = gx - x, gy - y
        dist = math.hypot(dx, dy)
        vp = self.robot.v_max_mps
        pref = (dx / dist * vp, dy / dist * vp) if dist > vp else (dx, dy)
        sim.set_agent_pref_velocity(0, pref)
        for k in range(1, n):
            sim.set_agent_pref_velocity(k, (0.0, 0.0))
        sim.do_step()
        out = sim.get_agent_velocity(0)
        vx, vy = float(out.x), float(out.y)
        model = robot_model(self.robot)
        if self.holonomic:  # the world-frame velocity in the body frame, no turn
            c, s = math.cos(th), math.sin(th)
            want: tuple[float, ...] = (vx * c + vy * s, 0.0, -vx * s + vy * c)
        else:
            want = self._unicycle(vx, vy, th)
        command = model.clamp(want, obs.velocity, self.window.dt_s)
        return Decision(command, PlanStatus.OK, (gx, gy), (), n_samples=1, n_admissible=1,
                        best_index=0)

    def _unicycle(self, vx: float, vy: float, th: float) -> tuple[float, float]:
        speed = math.hypot(vx, vy)
        if speed < 1e-9:
            return (0.0, 0.0)
        err = math.atan2(math.sin(math.atan2(vy, vx) - th), math.cos(math.atan2(vy, vx) - th))
        dt = self.window.dt_s
        w = max(-self.robot.w_max_radps, min(self.robot.w_max_radps, err / dt))
        v = max(0.0, speed * math.cos(err))
        return (min(v, self.robot.v_max_mps), w)


@PLANNERS.register("orca")
def orca_planner(*, robot: RobotConfig, window: WindowConfig, safety_space: float = 0.0,
                 neighbor_dist: float = 10.0, max_neighbors: int = 10, time_horizon: float = 5.0,
                 time_horizon_obst: float = 5.0) -> OrcaPlanner:
    """The robot steered by ORCA like CrowdNav's ORCA baseline (see :class:`OrcaPlanner`)."""
    return OrcaPlanner(robot=robot, window=window, safety_space=safety_space,
                       neighbor_dist=neighbor_dist, max_neighbors=max_neighbors,
                       time_horizon=time_horizon, time_horizon_obst=time_horizon_obst)

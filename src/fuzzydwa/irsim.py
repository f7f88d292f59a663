"""fuzzydwa's planners as IR-SIM behaviours (extra ``[irsim]``; IR-SIM is PyPI ``ir-sim``).

Importing this module registers ``fuzzy_dwa``, ``astar_dwa`` and ``dwa`` for differential-drive
(``diff``) and omnidirectional (``omni_angular``) objects in IR-SIM's behaviour registry
(``irsim.lib.register_behavior_class``), so a world YAML names them as it names IR-SIM's own
``dash`` and ``rvo``::

    robot:
      - kinematics: {name: diff}
        behavior: {name: fuzzy_dwa}
        sensors: [{type: lidar2d, ...}]

and a script loads them with ``env.load_behavior("fuzzydwa.irsim")``. Each cycle the behaviour
reads the robot's IR-SIM lidar scan (its ``valid`` flags: a beam without a hit is no return)
and state, and runs the ROS 2 controller's cycle on them (:class:`fuzzydwa.ros2.core.
ControllerCore`: the lidar pipeline's costmap and tracks, the planner inside the recovery and
compensation layers). The map starts unknown (a square of ``map_size_m`` around the start) and
the moving obstacles are the tracks of what the lidar sees move; with ``obstacles: list`` the
moving obstacles are IR-SIM's own list instead (their true positions and velocities, as
``perception: ideal`` gives them). Behaviour keys: ``horizon_s``, ``map_size_m``,
``map_resolution_m``, ``obstacles`` (``tracks`` or ``list``), and any controller parameter
as ``params: {NAME: VALUE}`` (:mod:`fuzzydwa.ros2.params`).

The robot's limits are IR-SIM's: ``vel_min``/``vel_max`` (v, w), ``acce`` (an unbounded one:
10 m/s^2 and 10 rad/s^2), ``shape`` radius; the control period its ``step_time``. IR-SIM
clips every command to ``vel_min``, so the recovery layer's back-up reverses no faster than
``-vel_min[0]`` and is left out on a robot that cannot reverse (``vel_min[0] >= 0``: IR-SIM
would hold it still for the back-up's 4 s; docs/performance.md, "ROS 2 and IR-SIM").

An omnidirectional robot: the behaviours also drive IR-SIM's ``omni_angular`` kinematics as
fuzzydwa's ``omni`` model (:data:`KINEMATICS`). Frames: IR-SIM's (>= 2.12) ``omni`` and
``omni_angular`` actions are body-frame velocities, ``[forward, lateral(, yaw_rate)]``, turned
into the world frame by the heading inside IR-SIM's step (``omni_angular_kinematics``: ``x +=
(fwd cos(theta) - lat sin(theta)) dt``, ``theta += yaw_rate dt``, the Euler step of
:func:`fuzzydwa.robot.omni_step`), so fuzzydwa's body-frame ``(v, w, vy)`` goes over as
``[[v], [vy], [w]]`` with no rotation; a world-frame ``(vx, vy)`` would be IR-SIM's
``velocity_xy``, not its action. Limits: ``vel_max = [v, vy, w]``, ``acce`` likewise (``vy``
symmetric: the smaller of ``vel_max[1]`` and ``-vel_min[1]``). IR-SIM's plain ``omni`` has no
yaw rate, which fuzzydwa's planners command: a behaviour on it is refused in one line.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.world.world import ObstacleState

__all__ = ["BEHAVIOURS", "KINEMATICS", "IRSIM_BEHAVIOURS", "PlannerBehaviour", "register",
           "run_world", "run_ours", "run_layout", "world_scenario", "reverse_limited",
           "robot_model_of", "irsim_action", "IRSIM_EXTRA_HINT"]

BEHAVIOURS: Mapping[str, str] = MappingProxyType(
    {"fuzzy_dwa": "fuzzy-dwa", "astar_dwa": "astar-dwa", "dwa": "dwa"})
"""IR-SIM behaviour name -> fuzzydwa planner."""

KINEMATICS: Mapping[str, str] = MappingProxyType({"diff": "diff-drive", "omni_angular": "omni"})
"""IR-SIM kinematics the behaviours drive -> fuzzydwa robot model (its command ``(v, w)``,
``(v, w, vy)``)."""

IRSIM_EXTRA_HINT = "IR-SIM is not installed; install the extra: pip install 'fuzzydwa[irsim]'"

_UNBOUNDED_ACCEL = 10.0


def _col(a: Any) -> np.ndarray:
    return np.asarray(a, dtype=float).reshape(-1)


class PlannerBehaviour:
    """One IR-SIM object's planner (IR-SIM builds it once and calls it every step)."""

    planner = "fuzzy-dwa"

    def __init__(self, object_info: Any = None, **behavior: Any) -> None:
        self.object_info = object_info
        self.options = dict(behavior)
        self.core: Any = None
        self.step = 0

    def _settings(self, ego: Any) -> Any:
        from fuzzydwa.ros2.params import controller_settings

        o = self.options
        where = f"irsim behaviour {self.planner}"
        model = robot_model_of(ego.kinematics, f"{where}: {ego.name}")
        limits = _limits(ego, model)
        dt = float(ego._world_param.step_time)
        values: dict[str, Any] = {
            "planner": self.planner, **{f"robot.{k}": v for k, v in limits.items()},
            "robot.radius_m": float(ego.radius), "window.dt_s": dt,
            "window.horizon_s": float(o.get("horizon_s", 2.0)),
            "window.goal_tolerance_m": float(ego.goal_threshold),
            "map_size_m": float(o.get("map_size_m", 30.0)),
            "map_resolution_m": float(o.get("map_resolution_m", 0.1)),
            "watchdog_s": max(0.5, 3 * dt)}
        params = dict(o.get("params", {}))
        given = params.get("robot.model", model)
        if given != model:
            raise FuzzyDWAError(f"robot.model '{given}' cannot drive IR-SIM kinematics "
                                f"'{ego.kinematics}' (its model is '{model}')", where)
        values.update(params)
        settings = controller_settings(values, where)
        return _reverse_limited(settings, float(_col(ego.vel_min)[0]))

    def __call__(self, ego_object: Any = None, external_objects: list[Any] | None = None,
                 **_: Any) -> np.ndarray:
        """The action for this step (IR-SIM's behaviour call).

        ``[[v], [w]]`` for ``diff``, ``[[v], [vy], [w]]`` (body frame) for ``omni_angular``.
        """
        from fuzzydwa.ros2.core import ControllerCore, OdomData, ScanData

        ego = ego_object
        omni = ego.kinematics == "omni_angular"
        stop = np.zeros((3 if omni else 2, 1))
        if ego.goal is None:
            return stop
        if self.core is None:
            self.core = ControllerCore(self._settings(ego))
        core = self.core
        dt = float(ego._world_param.step_time)
        t = self.step * dt
        self.step += 1
        goal = _col(ego.goal)
        core.set_goal((float(goal[0]), float(goal[1])))
        state = _col(ego.state)
        vel = [float(v) for v in _col(ego.velocity)]
        # IR-SIM's [forward, lateral, yaw_rate] (body frame) is fuzzydwa's (v, w, vy)
        ours = (vel[0], vel[2], vel[1]) if omni else (vel[0], vel[1])
        core.on_odom(OdomData(t, (float(state[0]), float(state[1]), float(state[2])), ours))
        scan = ego.get_lidar_scan() if ego.lidar is not None else None
        if scan is None:
            raise FuzzyDWAError("the robot needs a lidar2d sensor", "irsim behaviour")
        ranges = np.asarray(scan["ranges"], dtype=float).copy()
        valid = scan.get("valid")
        if valid is not None:
            ranges[~np.asarray(valid, dtype=bool)] = np.inf  # no hit: no return
        core.on_scan(ScanData(t, ranges, float(scan["angle_min"]), float(scan["angle_max"]),
                              float(scan["angle_increment"]), float(scan["range_min"]),
                              float(scan["range_max"])))
        if self.options.get("obstacles", "tracks") == "list":
            self._list_obstacles(external_objects or [])
        result = core.cycle(t)
        if result is None:
            return stop
        return irsim_action(ego.kinematics, result.command)

    def _list_obstacles(self, objects: list[Any]) -> None:
        """Give the planner IR-SIM's moving obstacles instead of the tracks."""
        moving = [o for o in objects if not getattr(o, "static", False)
                  and getattr(o, "role", "") == "obstacle"]
        pos = np.array([_col(o.state)[:2] for o in moving]).reshape(-1, 2)
        vxy = np.array([_col(o.velocity_xy)[:2] for o in moving]).reshape(-1, 2)
        size = np.array([float(o.radius) for o in moving])
        self.core.given_obstacles = ObstacleState(
            pos, vxy, size, np.zeros(len(moving), dtype=bool),
            np.arange(len(moving), dtype=np.int64))


def robot_model_of(kinematics: str | None, where: str = "irsim") -> str:
    """The fuzzydwa robot model that drives IR-SIM ``kinematics`` (:data:`KINEMATICS`).

    Raises:
        FuzzyDWAError: kinematics the behaviours do not drive (one line; IR-SIM's ``omni``
            has no yaw rate, ``omni_angular`` is the omnidirectional robot they drive).
    """
    model = KINEMATICS.get(str(kinematics))
    if model is None:
        hint = (" (IR-SIM's 'omni' has no yaw rate; an omnidirectional robot is "
                "kinematics: {name: omni_angular})" if kinematics == "omni" else "")
        raise FuzzyDWAError(f"fuzzydwa's planners drive IR-SIM kinematics "
                            f"{', '.join(KINEMATICS)}, not '{kinematics}'{hint}", where)
    return model


def _limits(obj: Any, model: str) -> dict[str, Any]:
    """An IR-SIM robot's ``vel_min``, ``vel_max`` and ``acce`` as fuzzydwa robot settings.

    ``diff``: ``[v, w]``; ``omni_angular``: ``[v, vy, w]`` (``vy`` symmetric in fuzzydwa: the
    smaller of ``vel_max[1]`` and ``-vel_min[1]``, within IR-SIM's clip both ways). The
    forward speed's lower limit is at least 0 (the planner samples forward motion; see
    :func:`reverse_limited`); an unbounded ``acce`` is :data:`_UNBOUNDED_ACCEL`.
    """
    vmin, vmax = _col(obj.vel_min), _col(obj.vel_max)
    acce = [float(a) if math.isfinite(a) else _UNBOUNDED_ACCEL for a in _col(obj.info.acce)]
    w = 2 if model == "omni" else 1
    out: dict[str, Any] = {"v_min_mps": max(0.0, float(vmin[0])),
                           "v_max_mps": float(vmax[0]), "w_max_radps": float(vmax[w]),
                           "a_v_mps2": acce[0], "a_w_radps2": acce[w]}
    if model == "omni":
        out.update({"model": model, "vy_max_mps": min(float(vmax[1]), -float(vmin[1])),
                    "a_vy_mps2": acce[1]})
    return out


def irsim_action(kinematics: str | None, command: tuple[float, ...]) -> np.ndarray:
    """A fuzzydwa command as IR-SIM's action for ``kinematics``.

    ``diff``: ``[[v], [w]]``. ``omni_angular``: ``[[v], [vy], [w]]``, as it is: IR-SIM's omni
    action is the body-frame ``[forward, lateral, yaw_rate]`` (the module docstring), the
    frame of fuzzydwa's ``(v, w, vy)``; a two-axis command has ``vy = 0``.
    """
    if kinematics == "omni_angular":
        vy = float(command[2]) if len(command) > 2 else 0.0
        return np.array([[float(command[0])], [vy], [float(command[1])]])
    return np.array([[float(command[0])], [float(command[1])]])


def reverse_limited(recovery: Mapping[str, Any], v_min: float) -> dict[str, Any]:
    """Recovery settings ``recovery`` with the back-up within IR-SIM's ``vel_min[0]``.

    The planner samples forward motion only (``robot.v_min_mps`` is at least 0), and the
    recovery layer's back-up is the one motion that reverses (at ``backup_speed_mps``). IR-SIM
    clips every command to ``vel_min``: on a robot with ``vel_min[0] >= 0`` a back-up would
    stand still until it times out, so it leaves the behaviours there; with ``vel_min[0] < 0``
    it reverses at most at ``-vel_min[0]``.
    """
    from fuzzydwa.planning.wrappers.recovery import RecoveryConfig

    out = dict(recovery)
    reverse = max(0.0, -float(v_min))
    if reverse <= 0.0:
        names = out.get("behaviours", RecoveryConfig.behaviours)
        out["behaviours"] = [b for b in names if b != "backup"] or ["wait"]
    else:
        out["backup_speed_mps"] = min(
            float(out.get("backup_speed_mps", RecoveryConfig.backup_speed_mps)), reverse)
    return out


def _reverse_limited(settings: Any, v_min: float) -> Any:
    """Controller ``settings`` with :func:`reverse_limited` recovery (when it is on)."""
    recovery = settings.planner_params.get("recovery")
    if not isinstance(recovery, Mapping) or recovery.get("enabled") is False:
        return settings  # recovery off, or a scenario's own settings
    params = {**settings.planner_params, "recovery": reverse_limited(recovery, v_min)}
    return dataclasses.replace(settings, planner_params=params)


IRSIM_BEHAVIOURS = ("dash", "rvo")
"""IR-SIM's own behaviours for a differential-drive robot, to compare with."""


def run_world(world: str, behaviour: str, seed: int, max_steps: int = 1000) -> tuple[str, int]:
    """One episode of an IR-SIM world with the robot's behaviour replaced by ``behaviour``.

    Returns IR-SIM's own outcome (``arrived``, ``collision``; ``timeout`` when neither came
    within ``max_steps``) and the steps run.

    Raises:
        FuzzyDWAError: IR-SIM is missing, the world file does not load, an unknown behaviour.
    """
    register()
    from irsim.lib.behavior.behavior_registry import behaviors_class_map, behaviors_map

    env = _env(world, seed)
    try:
        robot = env.robot
        kin = robot.kinematics
        known = sorted({a for k, a in (*behaviors_class_map, *behaviors_map) if k == kin})
        if behaviour not in known:
            if behaviour in BEHAVIOURS:  # ours, on kinematics they do not drive
                robot_model_of(kin, f"{world}: {robot.name}")
            from fuzzydwa.registry import suggest

            hint = suggest(behaviour, known, " (known: " + ", ".join(known) + ")")
            raise FuzzyDWAError(f"unknown behaviour '{behaviour}'{hint}", "--behaviours")
        beh = robot.obj_behavior
        beh.behavior_dict = {**(beh.behavior_dict or {}), "name": behaviour}
        beh._init_behavior_class()
        for step in range(1, max_steps + 1):
            env.step()
            if robot.collision:
                return "collision", step
            if robot.arrive:
                return "arrived", step
        return "timeout", max_steps
    finally:
        env.end(0)


def _env(world: str, seed: int) -> Any:
    """IR-SIM's environment of ``world`` (headless) for ``seed``.

    Raises:
        FuzzyDWAError: IR-SIM is missing or the world file is not there.
    """
    import os

    os.environ.setdefault("MPLBACKEND", "Agg")
    register()
    import irsim

    if not os.path.isfile(world):
        raise FuzzyDWAError("world file not found", world)
    return irsim.make(world, display=False, headless=True, seed=int(seed), log_level="ERROR")


def _rows(polygon: Any, res: float, width: float, height: float, ox: float, oy: float
          ) -> list[list[float]]:
    """``polygon`` (shapely) as map cells, one rect per run of cells in a row.

    A cell is in when its centre is inside the shape or on its edge.
    """
    import shapely

    x0, y0, x1, y1 = polygon.bounds
    i0, i1 = max(0, int((x0 - ox) // res)), min(int(round(width / res)), int((x1 - ox) // res) + 1)
    j0, j1 = max(0, int((y0 - oy) // res)), min(int(round(height / res)), int((y1 - oy) // res) + 1)
    out: list[list[float]] = []
    for j in range(j0, j1):
        cy = oy + (j + 0.5) * res
        cx = ox + (np.arange(i0, i1) + 0.5) * res
        inside = shapely.intersects_xy(polygon, cx, np.full_like(cx, cy))
        edges = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            out.append([round(float(ox + (i0 + a) * res), 9), round(float(oy + j * res), 9),
                        round(float(ox + (i0 + b) * res), 9),
                        round(float(oy + (j + 1) * res), 9)])
    return out


def _axis_box(vertices: np.ndarray) -> list[float] | None:
    """``[xmin, ymin, xmax, ymax]`` when the ``(2, 4)`` vertices are an axis-aligned box."""
    if vertices.shape != (2, 4):
        return None
    xs, ys = np.round(vertices[0], 9), np.round(vertices[1], 9)
    if len(set(xs.tolist())) == 2 and len(set(ys.tolist())) == 2:
        return [float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())]
    return None


def world_scenario(world: str, seed: int = 0, max_steps: int = 1000,
                   resolution_m: float = 0.1) -> dict[str, Any]:
    """An IR-SIM world, as IR-SIM lays it out for ``seed``, as a fuzzydwa scenario mapping.

    The robot (its disc, ``vel_min``/``vel_max``, ``acce``, ``goal_threshold``; on
    ``omni_angular`` kinematics fuzzydwa's ``omni`` model, :func:`_limits`), its start and
    goal, the step and ``max_steps`` of them as the time limit. Every static obstacle is
    ``new`` (the map starts unknown, as for the behaviours in IR-SIM): an axis-aligned
    rectangle as a ``rect``, a circle as a ``disc``, any other shape as the map cells whose
    centres it holds (one ``rect`` per run of cells in a row). A moving obstacle is a disc
    steered by ORCA (``motion: {type: orca}``) from where IR-SIM places it to the goal IR-SIM
    draws for it, at its ``vel_max`` (IR-SIM's ``wander`` draws a new goal on arrival; an ORCA
    person stays at its goal). Sensing: ``perception: lidar`` (rplidar-a2's noise) over the
    range of the robot's IR-SIM lidar. The recovery's back-up as the IR-SIM behaviour has it
    (:func:`reverse_limited`).

    Raises:
        FuzzyDWAError: IR-SIM is missing, the world file is not there, the robot's
            kinematics are not in :data:`KINEMATICS`, a moving obstacle is not a circle.
    """
    env = _env(world, seed)
    try:
        w = env._world
        ox, oy = (float(v) for v in (w.offset or (0.0, 0.0))[:2])
        width, height = float(w.width), float(w.height)
        dt = float(w.step_time)
        r = env.robot
        limits = _limits(r, robot_model_of(r.kinematics, f"{world}: {r.name}"))
        vmin = _col(r.vel_min)
        start, goal = _col(r.state), _col(r.goal)
        new: list[dict[str, Any]] = []
        dynamic: list[dict[str, Any]] = []
        for o in env.obstacle_list:
            st = _col(o.state)
            if not o.static:
                if o.shape != "circle":
                    raise FuzzyDWAError(f"moving obstacle {o.name} is a {o.shape}; only "
                                        f"circles move in the scenario", world)
                g = _col(o.goal) if o.goal is not None else st
                dynamic.append({"shape": "disc", "size_m": float(o.radius), "name": o.name,
                                "motion": {"type": "orca", "start": [float(st[0]), float(st[1])],
                                           "goal": [float(g[0]), float(g[1])],
                                           "v_pref_mps": float(max(_col(o.vel_max)[:2]))}})
            elif o.shape == "circle":
                new.append({"disc": [float(st[0]), float(st[1]), float(o.radius)]})
            else:
                box = _axis_box(np.asarray(o.vertices, dtype=float))
                if box is not None:
                    new.append({"rect": box})
                else:
                    new.extend({"rect": c} for c in _rows(o.geometry, resolution_m, width,
                                                           height, ox, oy))
        lidar = r.lidar
        return {
            "name": f"irsim-{Path(world).stem}",
            "description": f"IR-SIM's {Path(world).name} laid out for seed {seed}",
            "seed": int(seed),
            "map": {"size_m": [width, height], "resolution_m": resolution_m,
                    "origin_xy_m": [ox, oy], "border": False},
            "robot": {"radius_m": float(r.radius), **limits},
            "window": {"dt_s": dt, "horizon_s": 2.0,
                       "goal_tolerance_m": float(r.goal_threshold)},
            "realism": {"preset": "ideal", "perception": "lidar", "lidar": "rplidar-a2"},
            "sensor": {"range_m": float(lidar.range_max) if lidar is not None else 6.0},
            "recovery": reverse_limited({}, float(vmin[0])),
            "start": {"x": float(start[0]), "y": float(start[1]),
                      "theta_deg": math.degrees(float(start[2]))},
            "goal": {"x": float(goal[0]), "y": float(goal[1])},
            "time_limit_s": round(max_steps * dt, 9),
            "obstacles": {"new": new, "dynamic": dynamic},
        }
    finally:
        env.end(0)


def run_ours(world: str, behaviour: str, seed: int, max_steps: int = 1000
             ) -> tuple[str, int]:
    """:func:`run_world` in fuzzydwa's simulator, with IR-SIM's outcome rule.

    The world as :func:`world_scenario` makes it for ``seed``, run by :func:`run_layout`.

    Raises:
        FuzzyDWAError: as :func:`world_scenario`; a behaviour that is not fuzzydwa's.
    """
    planner = _planner_of(behaviour)
    return run_layout(world_scenario(world, seed, max_steps), planner, seed, world)


def _planner_of(behaviour: str) -> str:
    planner = BEHAVIOURS.get(behaviour)
    if planner is None:
        from fuzzydwa.registry import suggest

        hint = suggest(behaviour, BEHAVIOURS, " (known: " + ", ".join(BEHAVIOURS) + ")")
        raise FuzzyDWAError(f"behaviour '{behaviour}' is IR-SIM's own or unknown; fuzzydwa's "
                            f"simulator runs fuzzydwa's planners only{hint}", "--behaviours")
    return planner


def run_layout(scenario: Mapping[str, Any], planner: str, seed: int,
               source: str = "<irsim layout>") -> tuple[str, int]:
    """One episode of a scenario mapping (:func:`world_scenario`'s) with IR-SIM's outcome rule.

    The first contact ends the episode as ``collision``; ``arrived`` is within the goal
    tolerance; otherwise ``timeout`` at the time limit. Returns the outcome and the steps run.

    Raises:
        FuzzyDWAError: an invalid scenario or planner.
    """
    from fuzzydwa.scenario.build import Scenario
    from fuzzydwa.scenario.schema import parse_scenario
    from fuzzydwa.sim.simulator import Simulator

    sc = Scenario(parse_scenario(dict(scenario), source), source)
    plan = sc.planner(planner)
    run = Simulator(sc.setup(seed)).start()
    plan.reset(run.problem)
    while not run.done:
        run.advance(plan.plan(run.observe()))
        if run.collisions:
            return "collision", run.step
    return ("arrived" if run.reached else "timeout"), run.step


def _behaviour_class(name: str, planner: str) -> type[PlannerBehaviour]:
    return type(f"{name.title().replace('_', '')}Behaviour", (PlannerBehaviour,),
                {"planner": planner, "__doc__": f"The {planner} planner as an IR-SIM "
                                                f"behaviour ({name})."})


def register(behaviours: Mapping[str, str] = BEHAVIOURS) -> list[str]:
    """Register the behaviours with IR-SIM (once; returns the names registered now).

    Raises:
        FuzzyDWAError: IR-SIM is not installed.
    """
    try:
        from irsim.lib import register_behavior_class
        from irsim.lib.behavior.behavior_registry import behaviors_class_map
    except ImportError:
        raise FuzzyDWAError(IRSIM_EXTRA_HINT, "irsim") from None
    done = []
    for name, planner in behaviours.items():
        for kinematics in KINEMATICS:
            if (kinematics, name) in behaviors_class_map:
                continue
            register_behavior_class(kinematics, name)(_behaviour_class(name, planner))
            if name not in done:
                done.append(name)
    return done


try:  # importing the module registers the behaviours (env.load_behavior("fuzzydwa.irsim"))
    register()
except FuzzyDWAError:
    pass

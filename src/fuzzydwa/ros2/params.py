"""The controller node's parameters: names, types, ranges, defaults, and their validation.

Nav2-style: a YAML file ``fuzzydwa_controller: {ros__parameters: {...}}`` whose nested keys are
the dotted parameter names (``robot: {v_max_mps: 1.0}`` is ``robot.v_max_mps``). Every
parameter is declared on the node with a descriptor (its description, its range, read-only
where a change at run time is not safe). Values are checked here, with the project's one-line
errors (``fuzzydwa_controller: window.dt_s must be in [0.02, 1], got 5``), before the node is
built and again for each change at run time; no ROS import.

Which changes are taken at run time: the planner's own (``planner``, ``weights``,
``recovery``, ``compensation``, ``robot.*``, ``window.*``, ``watchdog_s``) rebuild the planner
between two cycles, reset from the robot's current pose (its route is planned again): a
planner holds no commitment beyond its route. Topic types, frames, the cycle's trigger and
rate and the lidar are read-only (the publishers, timers and perception are built with them).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from fuzzydwa.config import RobotConfig, WindowConfig, preset_window, robot_preset
from fuzzydwa.errors import ConfigError, FuzzyDWAError
from fuzzydwa.planning.wrappers.compensation import CompensationConfig
from fuzzydwa.registry import suggest
from fuzzydwa.robot import ROBOT_MODELS, robot_model

__all__ = ["NODE_NAME", "ParamSpec", "PARAMS", "CYCLE_TRIGGERS", "ControllerSettings",
           "load_params_file", "controller_settings", "param_specs", "check_value",
           "REBUILD_PARAMS"]

NODE_NAME = "fuzzydwa_controller"
"""The controller node's name (the key of its section in a parameters file)."""

CYCLE_TRIGGERS = ("timer", "odom")
"""``timer``: a cycle every ``1 / controller_frequency`` of the node's clock (a robot);
``odom``: a cycle on each odometry message, with the scan of its time stamp (a lock-step
simulator: ``fuzzydwa ros2 sim --sync``)."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter.

    Attributes:
        name: dotted name.
        kind: ``str``, ``float``, ``int``, ``bool`` or ``float_list``.
        default: the default (robot and window ones come from the robot preset).
        description: what it is (the descriptor's).
        low, high: inclusive range of a number (None: unbounded).
        choices: allowed strings (None: any).
        read_only: not changeable at run time.
    """

    name: str
    kind: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False


_ROBOT_RANGES: Mapping[str, tuple[float, float, str]] = {
    "v_min_mps": (-5.0, 5.0, "lowest linear speed (m/s; < 0 drives backwards)"),
    "v_max_mps": (0.01, 10.0, "highest linear speed (m/s)"),
    "w_max_radps": (0.01, 10.0, "highest angular speed, both ways (rad/s)"),
    "a_v_mps2": (0.01, 50.0, "linear acceleration and braking limit (m/s^2)"),
    "a_w_radps2": (0.01, 100.0, "angular acceleration and braking limit (rad/s^2)"),
    "radius_m": (0.01, 5.0, "footprint disc radius (m)"),
    "safety_margin_m": (0.0, 2.0, "clearance kept beyond the footprint where possible (m)"),
    "margin_speed_mps": (0.01, 10.0, "speed cap inside the safety margin (m/s)"),
    "vy_max_mps": (0.0, 10.0, "highest sideways speed, both ways, of an omni robot (m/s; "
                   "0: none)"),
    "a_vy_mps2": (0.0, 50.0, "sideways acceleration and braking limit of an omni robot "
                  "(m/s^2; 0: none)"),
}
_WINDOW_RANGES: Mapping[str, tuple[float, float, str]] = {
    "dt_s": (0.01, 1.0, "rollout step (s); the control period of the planner's model"),
    "horizon_s": (0.05, 20.0, "rollout horizon (s)"),
    "v_resolution_mps": (1e-4, 1.0, "linear velocity sample spacing (m/s)"),
    "w_resolution_radps": (1e-4, 1.0, "angular velocity sample spacing (rad/s)"),
    "max_samples_v": (1, 1001, "cap on linear velocity samples"),
    "max_samples_w": (1, 1001, "cap on angular velocity samples"),
    "max_samples_vy": (1, 1001, "cap on sideways velocity samples (omni robots)"),
    "clearance_cap_m": (0.01, 20.0, "d_max of the clearance term (m)"),
    "goal_tolerance_m": (0.01, 10.0, "goal reached within this distance (m)"),
    "subgoal_radius_m": (0.01, 20.0, "switch to the next key sub-goal within this (m)"),
    "conflict_radius_m": (0.0, 10.0, "a moving obstacle this close to a rollout conflicts (m)"),
}
_INT_WINDOW = ("max_samples_v", "max_samples_w", "max_samples_vy")

REBUILD_PARAMS = ("planner", "weights", "recovery", "compensation", "watchdog_s", "robot.model",
                  *(f"robot.{k}" for k in _ROBOT_RANGES), *(f"window.{k}" for k in _WINDOW_RANGES))
"""Parameters whose change at run time rebuilds the planner (see the module docstring)."""


def param_specs(robot: RobotConfig | None = None, window: WindowConfig | None = None
                ) -> tuple[ParamSpec, ...]:
    """Every parameter, robot and window defaults from ``robot`` and ``window``."""
    from fuzzydwa.planning import planner_names
    from fuzzydwa.world.lidar import LIDAR_PRESETS

    robot = robot or RobotConfig()
    window = window or WindowConfig()
    ro = True
    specs = [
        ParamSpec("planner", "str", "fuzzy-dwa", "planner name (fuzzydwa planners)",
                  choices=tuple(planner_names())),
        ParamSpec("weights", "float_list", [], "fixed weights alpha, beta, gamma of dwa and "
                  "astar-dwa ([]: the planner's own)"),
        ParamSpec("recovery", "bool", True, "stuck detection and recovery layer"),
        ParamSpec("compensation", "bool", True, "compensation layer (pose and obstacle "
                  "filters, latency compensation)"),
        ParamSpec("watchdog_s", "float", CompensationConfig().watchdog_s,
                  "scan or odometry older than this: zero velocity (s)", 0.01, 10.0),
        ParamSpec("controller_frequency", "float", 10.0, "cycles per second (cycle_on timer)",
                  1.0, 100.0, read_only=ro),
        ParamSpec("cycle_on", "str", "timer", "timer: a cycle every period of the node's "
                  "clock; odom: one per odometry message (lock-step simulators)",
                  choices=CYCLE_TRIGGERS, read_only=ro),
        ParamSpec("scan_wait_s", "float", 0.05, "cycle_on odom: wait this long (wall time) for "
                  "the scan of an odometry message's time before using the last one (s)",
                  0.0, 1.0, read_only=ro),
        ParamSpec("cmd_vel_stamped", "bool", False, "publish geometry_msgs/TwistStamped "
                  "instead of Twist", read_only=ro),
        ParamSpec("publish_rollouts", "bool", False, "publish every evaluated rollout as "
                  "markers (slower: the planner records them)", read_only=ro),
        ParamSpec("lidar", "str", "rplidar-a2", "lidar preset for the range noise and the "
                  "mounting (the beams come from the scan)", choices=tuple(LIDAR_PRESETS),
                  read_only=ro),
        ParamSpec("map_size_m", "float", 40.0, "side of the local map without /map (m)",
                  1.0, 1000.0, read_only=ro),
        ParamSpec("map_resolution_m", "float", 0.05, "its cell size (m)", 0.005, 1.0,
                  read_only=ro),
        ParamSpec("global_frame", "str", "odom", "frame of the poses, map and plans",
                  read_only=ro),
        ParamSpec("robot_base_frame", "str", "base_link", "the robot's frame", read_only=ro),
    ]
    specs.append(ParamSpec("robot.model", "str", robot.model, "the robot's kinematics: "
                           "diff-drive and ackermann command (v, w), omni (v, w, vy), its "
                           "sideways speed published as cmd_vel's linear.y",
                           choices=tuple(ROBOT_MODELS.names())))
    for k, (lo, hi, d) in _ROBOT_RANGES.items():
        specs.append(ParamSpec(f"robot.{k}", "float", float(getattr(robot, k)), d, lo, hi))
    for k, (lo, hi, d) in _WINDOW_RANGES.items():
        kind = "int" if k in _INT_WINDOW else "float"
        value = getattr(window, k)
        specs.append(ParamSpec(f"window.{k}", kind, int(value) if kind == "int" else
                               float(value), d, lo, hi))
    return tuple(specs)


PARAMS: Mapping[str, Any] = MappingProxyType({s.name: s for s in param_specs()})
"""The parameters with the paper robot's defaults, by name."""

_EXTRA_KEYS = ("robot.preset", "use_sim_time", "scenario")
"""Keys of a parameters file that choose defaults (or are ROS's own), not declared here."""


def check_value(spec: ParamSpec, value: Any, where: str = NODE_NAME) -> Any:
    """``value`` converted to ``spec``'s type and checked against its range or choices.

    Raises:
        ConfigError: a wrong type, a value out of range, an unknown choice (one line).
    """
    n = spec.name
    if spec.kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{n} must be true or false, got {value!r}", where, n)
        return value
    if spec.kind == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{n} must be a string, got {value!r}", where, n)
        if spec.choices is not None and value not in spec.choices:
            hint = suggest(value, spec.choices, f" (known: {', '.join(spec.choices)})")
            what = "planner" if n == "planner" else f"{n} value"
            raise ConfigError(f"unknown {what} '{value}'{hint}", where, n)
        return value
    if spec.kind == "float_list":
        if not isinstance(value, list | tuple) or any(
                isinstance(v, bool) or not isinstance(v, int | float) for v in value):
            raise ConfigError(f"{n} must be a list of numbers, got {value!r}", where, n)
        out = [float(v) for v in value]
        if n == "weights" and out and len(out) != 3:
            raise ConfigError(f"weights needs three numbers (alpha, beta, gamma) or none, got "
                              f"{len(out)}", where, n)
        if not all(math.isfinite(v) for v in out):
            raise ConfigError(f"{n} must be finite, got {value!r}", where, n)
        return out
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{n} must be a number, got {value!r}", where, n)
    if spec.kind == "int":
        if float(value) != int(value):
            raise ConfigError(f"{n} must be an integer, got {value!r}", where, n)
        value = int(value)
    else:
        value = float(value)
    lo, hi = spec.low, spec.high
    if not math.isfinite(value) or (lo is not None and value < lo) or \
            (hi is not None and value > hi):
        raise ConfigError(f"{n} must be in [{lo:g}, {hi:g}], got {value:g}", where, n)
    return value


def _flatten(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in values.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, f"{name}."))
        else:
            out[name] = v
    return out


def load_params_file(path: str | Path, node: str = NODE_NAME) -> dict[str, Any]:
    """The flat parameters of ``node`` in a Nav2-style YAML file.

    ``NODE: {ros__parameters: {...}}`` (or ``/**: ...``, every node's); nested keys become
    dotted names.

    Raises:
        ConfigError: the file is not valid YAML or has no parameters for ``node``.
    """
    from fuzzydwa.config import read_yaml

    where = str(path)
    try:
        data = read_yaml(path)
    except FuzzyDWAError as exc:
        raise ConfigError(exc.message, exc.where or where) from None
    if not isinstance(data, Mapping):
        raise ConfigError("a parameters file is a mapping 'NODE: {ros__parameters: ...}'",
                          where)
    out: dict[str, Any] = {}
    found = False
    for key in ("/**", node, f"/{node}"):
        section = data.get(key)
        if section is None:
            continue
        if not isinstance(section, Mapping) or not isinstance(
                section.get("ros__parameters"), Mapping):
            raise ConfigError(f"'{key}' needs a 'ros__parameters' mapping", where)
        out.update(_flatten(section["ros__parameters"]))
        found = True
    if not found:
        raise ConfigError(f"no parameters for node '{node}' (expected '{node}: "
                          f"{{ros__parameters: ...}}')", where)
    return out


@dataclass(frozen=True)
class ControllerSettings:
    """The validated parameters of one controller node.

    Attributes:
        values: every declared parameter's value, by name.
        robot, window: the configs they make.
        planner: planner name.
        planner_params: the parameters the planner is built with (weights, recovery,
            compensation with the watchdog's limit); with a scenario, over its own.
        scenario: the loaded scenario whose ``planner()`` builds the planner (None: the
            registry's :func:`~fuzzydwa.planning.presets.factory.make_planner`).
    """

    values: Mapping[str, Any]
    robot: RobotConfig
    window: WindowConfig
    planner: str
    planner_params: Mapping[str, Any]
    scenario: Any = None

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def with_values(self, changes: Mapping[str, Any], where: str = NODE_NAME
                    ) -> ControllerSettings:
        """These settings with ``changes`` (validated; the robot preset is kept)."""
        return controller_settings({**self.values, **changes}, where)


def _base_configs(values: Mapping[str, Any], where: str
                  ) -> tuple[RobotConfig, WindowConfig, Any, str | None]:
    """The robot and window the defaults come from: a scenario's, a preset's, or the paper's.

    Also the loaded scenario (``scenario``: a bundled name, a file or a reference such as
    ``barn:...``; None without one) and its planner's name.
    """
    scenario = values.get("scenario")
    if scenario:
        from fuzzydwa.scenario.build import load_scenario, scenario_hooks

        sc = load_scenario(str(scenario))
        spec = scenario_hooks(sc).spec
        name = spec.planner if spec is not None else sc.planner(None).name
        return sc.robot, sc.window, sc, str(name)
    preset = values.get("robot.preset")
    if preset is None:
        return RobotConfig(), WindowConfig(), None, None
    robot = robot_preset(str(preset), f"{where}: robot.preset")
    window = WindowConfig(**preset_window(str(preset)))  # type: ignore[arg-type]
    return robot, window, None, None


def controller_settings(values: Mapping[str, Any], where: str = NODE_NAME
                        ) -> ControllerSettings:
    """Validated settings from parameter values (a file's, the command line's, a change's).

    Unknown names fail with a suggestion; every value is checked against its descriptor,
    then the robot and window configs check their own consistency.

    Raises:
        ConfigError: one line naming the parameter.
    """
    robot0, window0, scenario, scenario_planner = _base_configs(values, where)
    specs = {s.name: s for s in param_specs(robot0, window0)}
    out: dict[str, Any] = {n: s.default for n, s in specs.items()}
    if scenario_planner is not None:
        out["planner"] = scenario_planner
    for name, value in values.items():
        if name in _EXTRA_KEYS:
            out[name] = value
            continue
        spec = specs.get(name)
        if spec is None:
            hint = suggest(name, [*specs, *_EXTRA_KEYS])
            raise ConfigError(f"unknown parameter '{name}'{hint}", where, name)
        out[name] = check_value(spec, value, where)
    try:
        robot = dataclasses.replace(robot0, model=out["robot.model"],
                                    **{k: out[f"robot.{k}"] for k in _ROBOT_RANGES})
        window = WindowConfig(**{**dataclasses.asdict(window0),
                                 **{k: out[f"window.{k}"] for k in _WINDOW_RANGES}})
        robot_model(robot)  # the model's own limits (omni: vy_max_mps, a_vy_mps2 > 0)
    except ConfigError as exc:
        section = "robot" if exc.where == "robot" else "window"
        name = f"{section}.{exc.field}" if exc.field else section
        raise ConfigError(exc.message, where, name) from None
    if scenario is not None:
        changed = [k for k in _WINDOW_RANGES if f"window.{k}" in values]
        if changed:
            raise ConfigError(f"window.{changed[0]}: a scenario's planner keeps the scenario's "
                              f"window (leave out scenario to set it)", where,
                              f"window.{changed[0]}")
        if robot != scenario.robot:
            from fuzzydwa.scenario.build import with_robot

            scenario = with_robot(scenario, robot)
    # over the scenario's own parameters (scenario.planner takes these as overrides), or
    # the whole set
    params: dict[str, Any] = {}
    if out["weights"]:
        params["weights"] = tuple(out["weights"])
    if not out["recovery"]:
        params["recovery"] = {"enabled": False}
    elif scenario is None:
        params["recovery"] = {}
    if not out["compensation"]:
        params["compensation"] = False
    elif scenario is None or "watchdog_s" in values:
        params["compensation"] = {"watchdog_s": out["watchdog_s"]}
    return ControllerSettings(out, robot, window, str(out["planner"]), params, scenario)

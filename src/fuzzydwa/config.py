"""Validated configuration records: robot limits, dynamic-window sampling and evaluation.

Defaults are the paper's Table 2 (Sun et al. 2023), which match the classic MATLAB DWA:
v in [0, 1.0] m/s, |w| <= 20 deg/s, 0.2 m/s^2, 50 deg/s^2, resolutions 0.01 m/s and 1 deg/s,
dt 0.1 s, horizon 3.0 s, R1 0.5 m, R2 1.5 m, goal tolerance 0.5 m.
Named robots (``paper``, ``jackal``, ``limo-ackermann``, ...) are in :data:`ROBOT_PRESETS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar

import yaml

from fuzzydwa.errors import ConfigError
from fuzzydwa.registry import suggest

__all__ = ["read_yaml", "load_unique", "duplicate_key", "RobotConfig", "WindowConfig",
           "SensorConfig", "validate_finite",
           "ROBOT_PRESETS",
           "JACKAL_RADIUS_M", "JACKAL_FOOTPRINT", "LIMO_FOOTPRINT", "LIMO_MIN_TURNING_RADIUS_M",
           "robot_preset", "validate_values"]


def read_yaml(path: str | Path) -> Any:
    """The YAML document in ``path`` (controller and tuning-space files).

    Raises:
        ConfigError: the file cannot be read or parsed, naming the file.
    """
    p = Path(path)
    try:
        data, dup = load_unique(p.read_text(encoding="utf-8"))
        if dup is not None:
            raise ConfigError(f"invalid YAML: duplicate key {dup[0]!r} (line {dup[1]})", str(p))
        return data
    except OSError as exc:
        raise ConfigError(f"cannot read file: {exc.strerror or exc}", str(p)) from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"invalid YAML: {exc}", str(p)) from None


def load_unique(text: str) -> tuple[Any, tuple[str, int] | None]:
    """The YAML document in ``text`` (as ``yaml.safe_load``) and its first repeated key.

    The text is parsed once: the node tree is checked with :func:`duplicate_key`, then the data
    constructed from it. The key is None when no mapping repeats one.

    Raises:
        yaml.YAMLError: malformed YAML.
    """
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
        dup = duplicate_key(root)  # first: constructing merges ``<<`` keys into the nodes
        data = loader.construct_document(root) if root is not None else None
    finally:
        loader.dispose()
    return data, dup


def duplicate_key(root: yaml.Node | None) -> tuple[str, int] | None:
    """The first key that a mapping of the node tree ``root`` repeats, and its line (1-based).

    YAML forbids repeated keys, but PyYAML keeps the last value silently: a file with two
    ``planners:`` or two ``name:`` lines would run something other than what its author read.
    None when no mapping repeats a key (merge keys ``<<`` are not keys of the mapping).
    """
    stack = [root] if root is not None else []
    visited: set[int] = set()  # aliases share nodes, and may make a cycle
    while stack:
        node = stack.pop()
        if id(node) in visited:
            continue
        visited.add(id(node))
        if isinstance(node, yaml.MappingNode):
            seen: set[tuple[str, str]] = set()  # (tag, text): 1 and "1" are two keys
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                    if (key.tag, key.value) in seen:
                        return key.value, key.start_mark.line + 1
                    seen.add((key.tag, key.value))
                stack.extend((key, value))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
    return None


def validate_finite(obj: object, where: str, *, positive: tuple[str, ...] = (),
                    non_negative: tuple[str, ...] = ()) -> None:
    """Raise :class:`ConfigError` when a float field is NaN/inf or out of its sign range."""
    validate_values({f.name: getattr(obj, f.name) for f in fields(obj)},  # type: ignore[arg-type]
                    where, positive=positive, non_negative=non_negative)


def validate_values(values: Mapping[str, object], where: str, *,
                    positive: tuple[str, ...] = (), non_negative: tuple[str, ...] = ()) -> None:
    """:func:`validate_finite` for named values (e.g. a part's constructor arguments)."""
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            continue
        if not math.isfinite(value):
            raise ConfigError(f"{name} must be finite, got {value}", where, name)
        if name in positive and value <= 0:
            raise ConfigError(f"{name} must be > 0, got {value}", where, name)
        if name in non_negative and value < 0:
            raise ConfigError(f"{name} must be >= 0, got {value}", where, name)


@dataclass(frozen=True)
class RobotConfig:
    """A robot's limits and footprint (a disc or a convex polygon); ``model`` its kinematics.

    Attributes:
        v_min_mps, v_max_mps: linear speed limits (m/s); the paper uses [0, 1.0].
        w_max_radps: angular speed limit (rad/s), symmetric; 20 deg/s.
        a_v_mps2: linear acceleration and braking limit (m/s^2); 0.2.
        a_w_radps2: angular acceleration and braking limit (rad/s^2); 50 deg/s.
        radius_m: footprint disc radius (m). The same footprint decides a collision in the
            simulator and a rejected trajectory in the planner. With ``footprint`` set it is the
            polygon's circumradius about the turning centre (what A* inflation and other
            disc stand-ins use); a value given with a polygon is replaced by it.
        footprint: convex polygon vertices ``((x, y), ...)`` in the body frame (x forward, the
            turning centre at the origin), or None for the disc of ``radius_m``
            (:mod:`fuzzydwa.world.footprint`).
        model: the robot model's name (:data:`fuzzydwa.robot.ROBOT_MODELS`): its kinematics,
            window, braking and continuation (``diff-drive``; ``ackermann``, ``omni``).
        safety_margin_m: clearance the planners keep beyond the footprint where the free space
            allows (m), like a costmap's inflation: a motion whose braking continuation comes
            closer than this to an obstacle is rejected while any motion stays outside it; in
            passages narrower than the footprint plus twice the margin the robot still passes,
            at no more than ``margin_speed_mps``. 0 disables the margin.
        margin_speed_mps: speed cap while only motions inside the margin are left (m/s).
        min_turning_radius_m: the smallest turning radius (m) of a car-like robot
            (``model: ackermann``, which needs it > 0); 0, none (other models ignore it).
        vy_max_mps: the sideways speed limit (m/s, symmetric) of an omnidirectional robot
            (``model: omni``, which needs it > 0); 0, none (other models ignore it).
        a_vy_mps2: its sideways acceleration and braking limit (m/s^2; ``model: omni`` needs
            it > 0); 0, none.
    """

    v_min_mps: float = 0.0
    v_max_mps: float = 1.0
    w_max_radps: float = math.radians(20.0)
    a_v_mps2: float = 0.2
    a_w_radps2: float = math.radians(50.0)
    radius_m: float = 0.3
    safety_margin_m: float = 0.1
    margin_speed_mps: float = 0.3
    footprint: tuple[tuple[float, float], ...] | None = None
    model: str = "diff-drive"
    min_turning_radius_m: float = 0.0
    vy_max_mps: float = 0.0
    a_vy_mps2: float = 0.0

    POSITIVE: ClassVar[tuple[str, ...]] = ("v_max_mps", "w_max_radps", "a_v_mps2", "a_w_radps2",
                                           "radius_m", "margin_speed_mps")
    """Fields that must be > 0 (every number must be finite)."""
    NON_NEGATIVE: ClassVar[tuple[str, ...]] = ("safety_margin_m", "min_turning_radius_m",
                                               "vy_max_mps", "a_vy_mps2")
    """Fields that must be >= 0."""

    def __post_init__(self) -> None:
        if self.footprint is not None:
            try:
                pts = tuple((float(x), float(y)) for x, y in self.footprint)
            except (TypeError, ValueError):
                raise ConfigError("footprint must be a list of (x, y) vertices", "robot",
                                  "footprint") from None
            if len(pts) < 3 or not all(math.isfinite(c) for p in pts for c in p):
                raise ConfigError("footprint needs at least 3 finite (x, y) vertices", "robot",
                                  "footprint")
            object.__setattr__(self, "footprint", pts)
            object.__setattr__(self, "radius_m", max(math.hypot(x, y) for x, y in pts))
        validate_finite(self, "robot", positive=self.POSITIVE, non_negative=self.NON_NEGATIVE)
        if self.v_min_mps > self.v_max_mps:
            raise ConfigError(f"v_min_mps ({self.v_min_mps}) exceeds v_max_mps "
                              f"({self.v_max_mps})", "robot", "v_min_mps")


@dataclass(frozen=True)
class WindowConfig:
    """How the dynamic window is sampled and rolled out.

    Attributes:
        dt_s: control period and rollout step (s); 0.1.
        horizon_s: prediction horizon of each rollout (s); 3.0.
        v_resolution_mps: linear velocity sample spacing (m/s); 0.01.
        w_resolution_radps: angular velocity sample spacing (rad/s); 1 deg/s.
        max_samples_v, max_samples_w: caps on the grid size per axis (the grid is thinned evenly
            when the window would hold more); keeps a cycle bounded for fast robots.
        max_samples_vy: the cap of the sideways axis of an omnidirectional robot's window
            (``model: omni``; sampled every ``v_resolution_mps`` like ``v``); 11.
        clearance_cap_m: d_max of the clearance term (m); 2.0.
        goal_tolerance_m: goal reached within this distance of the robot centre (m); 0.5.
        subgoal_radius_m: R2, switch to the next key sub-goal within this distance (m); 1.5.
        conflict_radius_m: R1, a moving obstacle whose predicted clearance to a rollout falls
            under this distance is "in conflict" with it (m); 0.5.
        threads: CPU threads a fused cycle evaluates the window's rollouts and braking
            continuations on (contiguous ranges of samples side by side, the same decisions
            bit for bit); 1, serial. For wide windows on a machine with cores to spare (a
            campaign already runs one episode per core).
    """

    dt_s: float = 0.1
    horizon_s: float = 3.0
    v_resolution_mps: float = 0.01
    w_resolution_radps: float = math.radians(1.0)
    max_samples_v: int = 101
    max_samples_w: int = 101
    max_samples_vy: int = 11
    clearance_cap_m: float = 2.0
    goal_tolerance_m: float = 0.5
    subgoal_radius_m: float = 1.5
    conflict_radius_m: float = 0.5
    threads: int = 1

    POSITIVE: ClassVar[tuple[str, ...]] = (
        "dt_s", "horizon_s", "v_resolution_mps", "w_resolution_radps", "clearance_cap_m",
        "goal_tolerance_m", "subgoal_radius_m", "max_samples_v", "max_samples_w", "max_samples_vy",
        "threads")
    """Fields that must be > 0 (every number must be finite)."""
    NON_NEGATIVE: ClassVar[tuple[str, ...]] = ("conflict_radius_m",)
    """Fields that must be >= 0."""

    def __post_init__(self) -> None:
        validate_finite(self, "window", positive=self.POSITIVE, non_negative=self.NON_NEGATIVE)
        if self.horizon_s < self.dt_s:
            raise ConfigError(f"horizon_s ({self.horizon_s}) is shorter than dt_s ({self.dt_s})",
                              "window", "horizon_s")

    @property
    def steps(self) -> int:
        """Rollout length T in steps."""
        return max(1, int(round(self.horizon_s / self.dt_s)))


@dataclass(frozen=True)
class SensorConfig:
    """Range sensor with line of sight on the true grid.

    Attributes:
        range_m: sensing range (m); 5.0.
    """

    range_m: float = 5.0

    POSITIVE: ClassVar[tuple[str, ...]] = ("range_m",)
    """Fields that must be > 0 (every number must be finite)."""

    def __post_init__(self) -> None:
        validate_finite(self, "sensor", positive=self.POSITIVE)


# ---------------------------------------------------------------------------------------------
# Robot presets
# ---------------------------------------------------------------------------------------------

JACKAL_RADIUS_M = 0.25
"""Disc radius standing for the Clearpath Jackal's 0.508 x 0.430 m footprint (m).

Half the Jackal's length (Clearpath, Jackal UGV datasheet: 508 x 430 x 250 mm), between its
inscribed (0.215 m) and circumscribed (0.333 m) radii; ``jackal-rect`` uses the rectangle itself
(:data:`JACKAL_FOOTPRINT`).
"""

JACKAL_FOOTPRINT: tuple[tuple[float, float], ...] = (
    (-0.254, -0.215), (0.254, -0.215), (0.254, 0.215), (-0.254, 0.215))
"""The Jackal's 0.508 x 0.430 m rectangle about its centre, x forward (Clearpath datasheet)."""

_JACKAL = RobotConfig(v_min_mps=0.0, v_max_mps=2.0, w_max_radps=1.57, a_v_mps2=10.0,
                      a_w_radps2=20.0, radius_m=JACKAL_RADIUS_M)

_CROWDNAV = RobotConfig(v_min_mps=0.0, v_max_mps=1.0, w_max_radps=math.pi, a_v_mps2=10.0,
                        a_w_radps2=10.0 * math.pi, radius_m=0.3)

LIMO_FOOTPRINT: tuple[tuple[float, float], ...] = (
    (-0.161, -0.110), (0.161, -0.110), (0.161, 0.110), (-0.161, 0.110))
"""The AgileX LIMO's 0.322 x 0.220 m outline about its centre, x forward (AgileX, LIMO user
manual, Tech specifications: overall dimension 322 x 220 x 251 mm)."""

LIMO_MIN_TURNING_RADIUS_M = 0.4
"""The AgileX LIMO's minimum turning radius in Ackermann mode (m; LIMO user manual)."""

_LIMO_V_MAX = 1.0  # no-load max. speed (m/s; LIMO user manual)

RIDGEBACK_FOOTPRINT: tuple[tuple[float, float], ...] = (
    (-0.480, -0.3965), (0.480, -0.3965), (0.480, 0.3965), (-0.480, 0.3965))
"""The Clearpath Ridgeback's 0.960 x 0.793 m outline about its centre, x forward (Clearpath,
Ridgeback user manual, System Specifications: 960 x 793 mm)."""

ROBOT_PRESETS: Mapping[str, RobotConfig] = MappingProxyType({
    "paper": RobotConfig(),
    "jackal": _JACKAL,
    # the same limits; the rectangle's circumradius replaces the disc's radius
    "jackal-rect": replace(_JACKAL, footprint=JACKAL_FOOTPRINT),
    "crowdnav": _CROWDNAV,
    "crowdnav-paper": replace(_CROWDNAV, a_v_mps2=0.2, a_w_radps2=math.radians(50.0)),
    # any velocity of at most v_pref at once, the heading kept (CrowdNav's holonomic robot)
    "crowdnav-holonomic": replace(_CROWDNAV, model="omni", v_min_mps=-1.0, vy_max_mps=1.0,
                                  a_vy_mps2=10.0),

    "limo-ackermann": RobotConfig(
        v_min_mps=0.0, v_max_mps=_LIMO_V_MAX,
        w_max_radps=_LIMO_V_MAX / LIMO_MIN_TURNING_RADIUS_M, footprint=LIMO_FOOTPRINT,
        model="ackermann", min_turning_radius_m=LIMO_MIN_TURNING_RADIUS_M),
    # Clearpath's ridgeback_control/config/control.yaml: x and y 1.1 m/s at 2.5 m/s^2, yaw
    # 2.0 rad/s at 1.0 rad/s^2
    "ridgeback": RobotConfig(
        v_min_mps=-1.1, v_max_mps=1.1, w_max_radps=2.0, a_v_mps2=2.5, a_w_radps2=1.0,
        footprint=RIDGEBACK_FOOTPRINT, model="omni", vy_max_mps=1.1, a_vy_mps2=2.5),
})
"""Named robots for scenario files (``robot: jackal``), campaign sources and ``--robot``.

* ``paper``: the paper's robot, :class:`RobotConfig`'s defaults (Sun et al. 2023, Table 2).
* ``jackal``: a Clearpath Jackal as BARN drives it. ``v_max_mps`` 2.0 is Clearpath's published
  top speed (Jackal UGV datasheet), the speed BARN's optimal time assumes (Perille et al.,
  SSRR 2020). ``a_v_mps2`` 10, ``a_w_radps2`` 20 and ``w_max_radps`` 1.57 are the limits of the
  BARN organisers' ``move_base`` baseline (github.com/Daffan/the-barn-challenge,
  ``jackal_helper/configs/params/base_local_planner_params.yaml``: ``acc_lim_x: 10.0``,
  ``acc_lim_theta: 20.0``, ``max_vel_theta: 1.57``; that baseline caps ``max_vel_x`` at 0.5,
  which is its tuning, not the robot's limit). Forward only (``v_min_mps`` 0), disc radius
  :data:`JACKAL_RADIUS_M`. The safety margin and margin speed are :class:`RobotConfig`'s.
* ``jackal-rect``: the same Jackal with its real rectangle footprint.
* ``crowdnav``: CrowdNav's robot (vita-epfl/CrowdNav, ``crowd_nav/configs/env.config``: radius
  0.3 m, ``v_pref`` 1 m/s) with its unicycle limits (``crowd_nav/policy/cadrl.py``: speeds in
  [0, v_pref], rotations within ±π/4 per 0.25 s step, so ``w_max_radps`` π; CrowdNav has no
  acceleration limit: any of them is reached in one 0.1 s cycle here, ``a_v_mps2`` 10,
  ``a_w_radps2`` 10π).
* ``crowdnav-paper``: the same robot with the paper robot's acceleration limits (0.2 m/s²,
  50°/s²; Sun et al. 2023, Table 2).
* ``crowdnav-holonomic``: CrowdNav's holonomic robot (``crowd_sim/envs/utils/agent.py``: any
  velocity of at most v_pref, at once, the heading kept), for the ``orca`` robot policy: the
  ``omni`` model with 1 m/s both ways on both axes (``v_min_mps`` -1, ``vy_max_mps`` 1; the
  policy keeps the speed within v_pref) and CrowdNav's lack of an acceleration limit as the
  unicycle's (``a_vy_mps2`` 10 like ``a_v_mps2``: any change in one 0.1 s cycle).

* ``limo-ackermann``: an AgileX LIMO in its Ackermann mode, a car-like robot (``model:
  ackermann``). From its datasheet (AgileX, LIMO user manual, "Tech specifications"): the
  0.322 x 0.220 m outline (:data:`LIMO_FOOTPRINT`), the no-load top speed of 1 m/s and the
  minimum turning radius of 0.4 m in Ackermann mode (:data:`LIMO_MIN_TURNING_RADIUS_M`).
  ``w_max_radps`` 2.5 is what these two allow (1 m/s on the 0.4 m circle). The datasheet gives
  no acceleration, steering-rate or reverse-speed limit: forward only (``v_min_mps`` 0) and the
  accelerations, safety margin and margin speed are :class:`RobotConfig`'s defaults (the
  paper robot's), not the LIMO's.
* ``ridgeback``: a Clearpath Ridgeback, an omnidirectional (mecanum) base (``model: omni``).
  Its 0.960 x 0.793 m outline (:data:`RIDGEBACK_FOOTPRINT`) and 1.1 m/s top speed from
  Clearpath's Ridgeback user manual (System Specifications); the limits of each axis from
  the velocity controller Clearpath ships for it (github.com/ridgeback/ridgeback,
  ``ridgeback_control/config/control.yaml``): forward and sideways 1.1 m/s both ways at
  2.5 m/s² (``v_min_mps`` -1.1: it drives backwards as well as forwards), yaw 2.0 rad/s at
  1.0 rad/s². Safety margin and margin speed are :class:`RobotConfig`'s.
"""


PRESET_WINDOWS: Mapping[str, Mapping[str, float | int]] = MappingProxyType({
    "crowdnav": MappingProxyType({"horizon_s": 0.7, "max_samples_v": 21, "max_samples_w": 21}),
    "crowdnav-paper": MappingProxyType({"horizon_s": 0.7, "max_samples_v": 21,
                                        "max_samples_w": 21}),
    "jackal": MappingProxyType({"horizon_s": 0.7, "max_samples_v": 21, "max_samples_w": 21}),
    "jackal-rect": MappingProxyType({"horizon_s": 0.7, "max_samples_v": 21,
                                     "max_samples_w": 21}),
    "ridgeback": MappingProxyType({"max_samples_v": 11, "max_samples_w": 11,
                                   "max_samples_vy": 7}),
})
"""Window settings a robot preset brings along (under the file's own ``window`` keys).

The paper's 3 s horizon suits its 1 m/s, 0.2 m/s^2 robot. At the Jackal's 2 m/s with 10 m/s^2 the
whole speed range is reachable every cycle and a 3 s rollout runs 6 m, through the walls of a
4.5 m BARN field, so stopping scored best and the robot stood still in open space. The horizon
was chosen on every tenth BARN world (``examples/campaigns/jackal-horizon.yaml``, numbers in
docs/performance.md): 0.6 s and 0.7 s were best (29-30 of 30, score 0.452) and 0.7 s keeps more
look-ahead. The braking continuation is checked to standstill whatever the horizon, so a short
horizon costs no safety.

The ``crowdnav`` robots turn at up to π rad/s: a 3 s rollout at 2 rad/s is a full circle, whose
end can face the goal, so fuzzy-dwa looped in open space and timed out on all of CrowdNav's
validation cases 0-19 (seeds 0-19, not the test cases); with the Jackal's 0.7 s it reached 11 of
20 (docs/performance.md).

The ``ridgeback`` reaches ±0.25 m/s of ``v`` and ``vy`` a cycle (2.5 m/s²): at the default
resolution its window is 51 x 12 x 11 = 6732 samples, each with a polygon footprint, about
0.8 s a cycle for fuzzy-dwa (which then timed out on ``open-field``, seed 0). Capped at
11 x 11 x 7 = 847 it takes about 50 ms and reaches the goal (fuzzy-dwa and dwa, ``open-field``
seed 0); at 7 x 11 x 7 fuzzy-dwa timed out again, so 11 x 11 x 7 it is (a cap for compute,
not a property of the robot).
"""


def preset_window(robot: RobotConfig | str | None) -> dict[str, float | int]:
    """The window settings of a preset, by name or by a robot equal to the preset (else {})."""
    if robot is None:
        return {}
    if isinstance(robot, str):
        return dict(PRESET_WINDOWS.get(robot, {}))
    for name, preset in ROBOT_PRESETS.items():
        if preset == robot:
            return dict(PRESET_WINDOWS.get(name, {}))
    return {}


def robot_preset(name: str, where: str = "robot") -> RobotConfig:
    """The robot preset ``name`` (see :data:`ROBOT_PRESETS`).

    Raises:
        ConfigError: an unknown name, with the known ones and a "did you mean" suggestion.
    """
    preset = ROBOT_PRESETS.get(str(name))
    if preset is None:
        hint = suggest(str(name), ROBOT_PRESETS)
        raise ConfigError(f"unknown robot preset '{name}' (known: "
                          f"{', '.join(sorted(ROBOT_PRESETS))}){hint}", where, "preset")
    return preset

"""BARN worlds (Perille et al., "Benchmarking Metric Ground Navigation", SSRR 2020).

Data layout (``world_NNN.npy`` and ``paths/path_NNN.npy``, see ``shared/data/README.md``): a BARN
world is a 30 x 30 uint8 array ``[row, col]``, 1 = obstacle, one cylinder of radius 0.075 m per
occupied cell, cell ``(r, c)`` centred at ``x = -4.425 + 0.15 r``, ``y = 5.175 + 0.15 c``. Rows 0
and 29 are solid side walls; the field spans x in [-4.5, 0] and y in [5.1, 9.6].

How fuzzydwa embeds it (choices of this module):

* Grid: cells of 0.15 m, the BARN cells themselves: grid column ``ix = r``, grid row ``iy = c``
  (so ``occupied[iy, ix] = world[ix, iy]``, the transpose). The distance field puts an occupied
  cell's surface half a cell (0.075 m) from its centre, which is exactly the BARN cylinder radius
  along the grid axes.
* Outside the field: open space. The field is embedded in a free strip of the same width
  (x in [-4.5, 0]) from y = 1.5 m (1.5 m behind the start) to y = 15.0 m (2 m beyond the goal),
  closed by one cell of wall along its edge (so the side walls, rows 0 and 29, continue past the
  field). The robot cannot drive around the field; it has to cross it. ``side_margin_m`` adds
  free space beside the side walls (inside the border), which opens a way around the field.
* Robot: a disc of radius 0.25 m (:data:`JACKAL_RADIUS_M`, defined with the robot presets in
  :mod:`fuzzydwa.config`) for the Clearpath Jackal (0.508 x 0.430 m: half its length; between
  its inscribed 0.215 m and circumscribed 0.333 m). The generator keeps a 5 x 5-cell C-space
  free around the reference path, so every path cell has at least 0.45 - 0.075 = 0.375 m of
  clearance: the 0.25 m disc fits with 0.125 m to spare.
* Start ``(-2.25, 3.0)`` facing +y (yaw 1.57), goal ``(-2.25, 13.0)``; success within 1 m of the
  goal with no collision within 100 s. By default the speed limits are the paper's robot
  (1 m/s, 20 deg/s), not a Jackal's 2 m/s; since BARN's optimal time assumes 2 m/s, the best
  reachable score is 0.5. The ``jackal`` robot preset (``robot: jackal`` in a source,
  ``--robot jackal``) has the Jackal's limits.
* Score per run: ``success * t_opt / clip(t, 2 t_opt, 8 t_opt)``, ``t_opt`` = length of the
  polyline start -> reference path cell centres -> goal, over 2 m/s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import JACKAL_RADIUS_M
from fuzzydwa.errors import MapError
from fuzzydwa.world.grid import OccupancyGrid, check_map_cells

__all__ = [
    "BARN_CELL_M",
    "BARN_FIELD_ORIGIN_XY",
    "BARN_START_POSE",
    "BARN_GOAL_XY",
    "BARN_TIME_LIMIT_S",
    "BARN_GOAL_TOLERANCE_M",
    "BARN_REFERENCE_SPEED_MPS",
    "JACKAL_RADIUS_M",
    "BarnWorld",
    "barn_numbers",
    "barn_files",
    "load_barn_world",
    "barn_grid",
    "reference_polyline",
    "reference_time_s",
    "barn_score",
]

BARN_CELL_M = 0.15
"""Cell size of a BARN world (m)."""
BARN_FIELD_ORIGIN_XY = (-4.5, 5.1)
"""World position of the lower-left corner of BARN cell (0, 0) (m)."""
BARN_START_POSE = (-2.25, 3.0, 1.57)
"""Start ``(x, y, yaw)``: 2.1 m before the field, facing +y."""
BARN_GOAL_XY = (-2.25, 13.0)
"""Goal, 3.4 m beyond the field."""
BARN_TIME_LIMIT_S = 100.0
"""Time limit (s)."""
BARN_GOAL_TOLERANCE_M = 1.0
"""Success radius around the goal (m)."""
BARN_REFERENCE_SPEED_MPS = 2.0
"""Speed the optimal time assumes (m/s)."""

_WORLD_RE = re.compile(r"^world_(\d+)\.npy$")


@dataclass(frozen=True, eq=False)
class BarnWorld:
    """One BARN world with its reference path.

    Attributes:
        number: world number (``NNN`` of the file name).
        field: ``(30, 30)`` bool, ``[row, col]`` as in the file, True = obstacle.
        path_cells: ``(n, 2)`` int ``(row, col)`` cells of the reference path.
        source: the world file, for messages.
        mirrored: the file's world reflected across its start-goal line (:meth:`mirror`).
    """

    number: int
    field: NDArray[np.bool_]
    path_cells: NDArray[np.int64]
    source: str
    mirrored: bool = False

    @property
    def t_opt_s(self) -> float:
        """BARN's optimal time: reference polyline length over 2 m/s (s)."""
        return reference_time_s(self.path_cells)

    def mirror(self) -> BarnWorld:
        """This world reflected across the line from start to goal (rows ``r -> 29 - r``).

        BARN's start and goal lie on the field's centre line (x = -2.25 m, between rows 14
        and 15), so the reflection is another world of the same kind with the same start,
        goal, reference length and difficulty, and an obstacle layout no planner was tuned
        on: ``mirror: true`` in a BARN source gives a held-out set of the shared worlds.
        """
        rows = self.field.shape[0]
        cells = self.path_cells.copy()
        cells[:, 0] = rows - 1 - cells[:, 0]
        return BarnWorld(self.number, np.ascontiguousarray(self.field[::-1, :]), cells,
                         self.source, not self.mirrored)

    def grid(self, *, side_margin_m: float = 0.0) -> OccupancyGrid:
        """The field embedded in open space (see :func:`barn_grid`)."""
        return barn_grid(self.field, side_margin_m=side_margin_m, source=self.source)


def barn_files(directory: str | Path, number: int) -> tuple[Path, Path]:
    """``(world file, path file)`` of world ``number`` in ``directory`` (not checked)."""
    d = Path(directory)
    return d / f"world_{number:03d}.npy", d / "paths" / f"path_{number:03d}.npy"


def barn_numbers(directory: str | Path) -> list[int]:
    """World numbers present in ``directory``, sorted.

    Raises:
        MapError: the folder does not exist or holds no world file.
    """
    d = Path(directory)
    if not d.is_dir():
        raise MapError("BARN folder not found", str(d))
    out = sorted(int(m.group(1)) for p in d.iterdir() if (m := _WORLD_RE.match(p.name)))
    if not out:
        raise MapError("no world_NNN.npy files in the BARN folder", str(d))
    return out


def load_barn_world(directory: str | Path, number: int) -> BarnWorld:
    """Read world ``number`` and its reference path from a BARN folder.

    Raises:
        MapError: a missing or malformed world or path file.
    """
    wpath, ppath = barn_files(directory, number)
    if not wpath.is_file():
        raise MapError(f"BARN world {number} not found", str(wpath))
    if not ppath.is_file():
        raise MapError(f"BARN reference path of world {number} not found", str(ppath))
    try:
        arr = np.load(wpath, allow_pickle=False, mmap_mode="r")  # the shape, before reading
        cells = np.load(ppath, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise MapError(f"cannot read numpy array: {exc}", str(wpath)) from None
    if arr.ndim != 2 or arr.shape[0] < 3 or arr.shape[1] < 3:
        raise MapError(f"a BARN world is a 2-D array, got shape {arr.shape}", str(wpath))
    check_map_cells(arr.shape[0], arr.shape[1], str(wpath))
    cells = np.asarray(cells)
    if cells.ndim != 2 or cells.shape[1] != 2 or len(cells) < 1 or cells.dtype.kind not in "iu":
        raise MapError(f"a BARN path is an (n, 2) integer array, got {cells.dtype} "
                       f"{cells.shape}", str(ppath))
    if np.any(cells < 0) or np.any(cells >= np.array(arr.shape)):
        raise MapError("BARN path cells lie outside the world", str(ppath))
    return BarnWorld(number, np.asarray(arr) != 0, cells.astype(np.int64), str(wpath))


def barn_grid(field: NDArray[np.bool_], *, y_min_m: float = 1.5, y_max_m: float = 15.0,
              side_margin_m: float = 0.0, source: str = "barn") -> OccupancyGrid:
    """The BARN field embedded in a free strip holding the start and the goal, walled round.

    Args:
        field: ``(R, C)`` obstacles ``[row, col]`` (row -> x, col -> y).
        y_min_m: where the strip starts along y (m); rounded outwards to whole cells.
        y_max_m: where the strip ends along y (m); rounded outwards to whole cells.
        side_margin_m: free space added beyond the side walls on both sides (m).
        source: name for messages.
    """
    res = BARN_CELL_M
    rows, cols = field.shape
    ox, oy = BARN_FIELD_ORIGIN_XY
    below = max(0, math.ceil((oy - y_min_m) / res - 1e-9))
    above = max(0, math.ceil((y_max_m - (oy + cols * res)) / res - 1e-9))
    side = max(0, math.ceil(side_margin_m / res - 1e-9))
    occ = np.zeros((below + cols + above, side + rows + side), dtype=bool)
    occ[below:below + cols, side:side + rows] = np.asarray(field, dtype=bool).T
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid(occ, res, (ox - side * res, oy - below * res), source)


def reference_polyline(path_cells: NDArray[np.int64]) -> NDArray[np.float64]:
    """Start, the centres of the path cells, and the goal: ``(n + 2, 2)`` (m)."""
    c = np.asarray(path_cells, dtype=float)
    ox, oy = BARN_FIELD_ORIGIN_XY
    xy = np.column_stack([ox + (c[:, 0] + 0.5) * BARN_CELL_M, oy + (c[:, 1] + 0.5) * BARN_CELL_M])
    return np.vstack([np.array(BARN_START_POSE[:2]), xy, np.array(BARN_GOAL_XY)])


def reference_time_s(path_cells: NDArray[np.int64],
                     speed_mps: float = BARN_REFERENCE_SPEED_MPS) -> float:
    """BARN's ``t_opt``: the reference polyline's length over ``speed_mps`` (s)."""
    pts = reference_polyline(path_cells)
    return float(np.hypot(*np.diff(pts, axis=0).T).sum()) / speed_mps


def barn_score(success: bool, time_s: float, t_opt_s: float) -> float:
    """BARN score of one run: ``success * t_opt / clip(t, 2 t_opt, 8 t_opt)``, in [0, 0.5]."""
    if not success or not math.isfinite(time_s) or t_opt_s <= 0:
        return 0.0
    return float(t_opt_s / min(max(time_s, 2.0 * t_opt_s), 8.0 * t_opt_s))

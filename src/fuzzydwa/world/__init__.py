"""World model: occupancy grids, distance fields, obstacles, sensor and the world itself."""

from fuzzydwa.world.grid import (
    DistanceField,
    MovingAIQuery,
    OccupancyGrid,
    from_array,
    load_image,
    load_map,
    load_movingai,
    load_movingai_scen,
    load_ros_yaml,
)

__all__ = [
    "DistanceField",
    "MovingAIQuery",
    "OccupancyGrid",
    "from_array",
    "load_image",
    "load_map",
    "load_movingai",
    "load_movingai_scen",
    "load_ros_yaml",
]

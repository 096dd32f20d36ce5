"""Shared pieces of the demo robot's plugins: the map, geometry, grids, A* and settings.

The web view and tests use :func:`load_map` / :func:`map_from_config` to get the map as data
(:class:`MapData`, with :meth:`MapData.to_dict` for JSON).
"""

from fawkes.plugins._demo.astar import astar, label_components
from fawkes.plugins._demo.geometry import (
    normalize_angle,
    points_in_polygons,
    points_segments_distance,
    quaternion_to_yaw,
    raycast,
    yaw_to_quaternion,
)
from fawkes.plugins._demo.grid import Grid
from fawkes.plugins._demo.map import (
    BUNDLED_MAPS_DIR,
    MAP_CONFIG_KEY,
    MapData,
    Pose2D,
    bundled_maps,
    load_map,
    map_from_config,
    parse_map,
    resolve_map_path,
)

__all__ = [
    "BUNDLED_MAPS_DIR",
    "MAP_CONFIG_KEY",
    "Grid",
    "MapData",
    "Pose2D",
    "astar",
    "bundled_maps",
    "label_components",
    "load_map",
    "map_from_config",
    "normalize_angle",
    "parse_map",
    "points_in_polygons",
    "points_segments_distance",
    "quaternion_to_yaw",
    "raycast",
    "resolve_map_path",
    "yaw_to_quaternion",
]

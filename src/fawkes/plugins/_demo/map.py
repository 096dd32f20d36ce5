"""The demo world's map: polygons read from a YAML file, as data for every demo component.

The sim ray-casts against it, localization matches scans against it, the navigator plans on
it, and the web view draws it. The format (one YAML mapping; all lengths in metres, angles in
radians, the map frame right-handed with X east, Y north)::

    name: office                 # shown by the web view
    frame: map                   # frame name of poses on this map
    bounds: [0, 0, 20, 15]       # xmin, ymin, xmax, ymax of the area of interest
    wall_thickness: 0.15         # thickness of every entry of `walls`
    walls:                       # wall centre lines [x1, y1, x2, y2]; each becomes a
      - [0, 0, 20, 0]            #   rectangle, extended by half the thickness at both ends
    obstacles:                   # solid polygons [[x, y], ...] (furniture, pillars)
      - [[1, 1], [2.5, 1], [2.5, 1.8], [1, 1.8]]
    unmapped_obstacles: []       # solid polygons that only the simulated world contains
    start: [2, 7.5, 0]           # the robot's start pose x, y, ori
    places:                      # named poses (PlaceGotoMessage, agent waypoints)
      kitchen: [17, 3, 1.57]

:func:`load_map` reads a file, :func:`map_from_config` the map named by the config key
``/demo/map`` (a bundled map name such as ``office``, or a path to a YAML file).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np
import yaml

from fawkes.plugins._demo.geometry import FloatArray, grid_in_polygons, points_segments_distance
from fawkes.plugins._demo.grid import Grid

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = [
    "BUNDLED_MAPS_DIR",
    "MAP_CONFIG_KEY",
    "MapData",
    "Pose2D",
    "bundled_maps",
    "load_map",
    "map_from_config",
    "parse_map",
    "resolve_map_path",
]

MAP_CONFIG_KEY = "/demo/map"
"""Config key naming the demo map: a bundled map name or a path to a map YAML file."""

BUNDLED_MAPS_DIR = Path(__file__).resolve().parent.parent / "sim" / "maps"
"""Directory of the maps shipped with the package (``fawkes/plugins/sim/maps``)."""

DEFAULT_MAP = "office"

Pose2D = tuple[float, float, float]
"""A planar pose ``(x, y, ori)``."""


@dataclass(frozen=True, eq=False)
class MapData:
    """A loaded map: solid polygons, their edges as segments, start pose and named places.

    Attributes:
        name: The map's name.
        frame: Frame name of poses on the map.
        bounds: ``(xmin, ymin, xmax, ymax)`` of the area of interest.
        polygons: Solid polygons known to the robot (walls and obstacles), each ``(K, 2)``.
        unmapped_polygons: Solid polygons that exist only in the simulated world.
        segments: ``(N, 4)`` edges of ``polygons``.
        world_segments: ``(M, 4)`` edges of ``polygons`` and ``unmapped_polygons`` (what the
            simulated laser sees).
        start: The robot's start pose.
        places: Named poses.
        source: Where the map was read from.
    """

    name: str
    frame: str
    bounds: tuple[float, float, float, float]
    polygons: tuple[FloatArray, ...]
    unmapped_polygons: tuple[FloatArray, ...]
    segments: FloatArray
    world_segments: FloatArray
    start: Pose2D
    places: Mapping[str, Pose2D]
    source: str = ""
    _grids: dict[tuple[float, float, bool], Grid] = field(default_factory=dict, repr=False)

    def in_bounds(self, x: float, y: float) -> bool:
        """True if ``(x, y)`` lies within :attr:`bounds`."""
        x0, y0, x1, y1 = self.bounds
        return x0 <= x <= x1 and y0 <= y <= y1

    def distance_grid(self, resolution: float, margin: float = 0.5, world: bool = False) -> Grid:
        """Signed distance to the nearest obstacle boundary per cell (negative inside).

        The grid covers :attr:`bounds` plus ``margin`` on every side. Results are cached per
        map object and arguments.

        Args:
            resolution: Cell size in metres.
            margin: Extra border around the bounds in metres.
            world: Include ``unmapped_polygons`` (the simulated world's view).
        """
        key = (float(resolution), float(margin), bool(world))
        grid = self._grids.get(key)
        if grid is not None:
            return grid
        if resolution <= 0.0:
            raise ValueError(f"grid resolution must be > 0, got {resolution}")
        x0, y0, x1, y1 = self.bounds
        ox, oy = x0 - margin, y0 - margin
        w = max(1, math.ceil((x1 - x0 + 2 * margin) / resolution))
        h = max(1, math.ceil((y1 - y0 + 2 * margin) / resolution))
        empty = Grid(ox, oy, resolution, np.zeros((h, w)))
        centers = empty.cell_centers()
        polys = self.polygons + (self.unmapped_polygons if world else ())
        segs = self.world_segments if world else self.segments
        dist = points_segments_distance(centers, segs)
        dist = np.minimum(dist, 1e3)
        inside = grid_in_polygons(*empty.cell_axes(), polys).ravel()
        dist[inside] *= -1.0
        grid = Grid(ox, oy, resolution, dist.reshape(h, w))
        self._grids[key] = grid
        return grid

    def to_dict(self) -> dict[str, object]:
        """The map as plain JSON-ready data (for the web view).

        Keys: ``name``, ``frame``, ``bounds`` (4 floats), ``polygons`` and
        ``unmapped_polygons`` (lists of ``[[x, y], ...]``), ``start`` (``[x, y, ori]``),
        ``places`` (name → ``[x, y, ori]``), ``source``.
        """
        return {
            "name": self.name,
            "frame": self.frame,
            "bounds": list(self.bounds),
            "polygons": [p.tolist() for p in self.polygons],
            "unmapped_polygons": [p.tolist() for p in self.unmapped_polygons],
            "start": list(self.start),
            "places": {k: list(v) for k, v in self.places.items()},
            "source": self.source,
        }


# ---------------------------------------------------------------------- loading


def _floats(value: object, n: int | None, what: str, where: str) -> list[float]:
    if not isinstance(value, (list, tuple)) or (n is not None and len(value) != n):
        count = f"{n} numbers" if n is not None else "a list of numbers"
        raise ValueError(f"map {where}: {what} must be {count}, got {value!r}")
    out: list[float] = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"map {where}: {what} has a non-number {v!r}")
        out.append(float(v))
    return out


def _pose(value: object, what: str, where: str) -> Pose2D:
    if isinstance(value, (list, tuple)) and len(value) == 2:
        x, y = _floats(value, 2, what, where)
        return (x, y, 0.0)
    x, y, ori = _floats(value, 3, what, where)
    return (x, y, ori)


def _polygon(value: object, what: str, where: str) -> FloatArray:
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        raise ValueError(f"map {where}: {what} must be a list of at least 3 [x, y], got {value!r}")
    pts = [_floats(p, 2, what, where) for p in value]
    return np.asarray(pts, dtype=np.float64)


def _wall_polygon(line: list[float], thickness: float) -> FloatArray:
    x1, y1, x2, y2 = line
    dx, dy = x2 - x1, y2 - y1
    length = math.hypot(dx, dy)
    half = 0.5 * thickness
    if length == 0.0:
        ux, uy = 1.0, 0.0
    else:
        ux, uy = dx / length, dy / length
    nx, ny = -uy * half, ux * half
    ax, ay = x1 - ux * half, y1 - uy * half
    bx, by = x2 + ux * half, y2 + uy * half
    return np.asarray(
        [[ax - nx, ay - ny], [bx - nx, by - ny], [bx + nx, by + ny], [ax + nx, ay + ny]],
        dtype=np.float64,
    )


def _edges(polygons: tuple[FloatArray, ...]) -> FloatArray:
    if not polygons:
        return np.zeros((0, 4))
    parts = [np.hstack([p, np.roll(p, -1, axis=0)]) for p in polygons]
    return np.vstack(parts)


def parse_map(data: object, source: str = "<data>") -> MapData:
    """Build a :class:`MapData` from the parsed YAML mapping (see the module docstring).

    Raises:
        ValueError: If the data breaks the format (the message names the source and key).
    """
    if not isinstance(data, dict):
        raise ValueError(f"map {source}: expected a mapping at the top level")
    known = {
        "name",
        "frame",
        "bounds",
        "wall_thickness",
        "walls",
        "obstacles",
        "unmapped_obstacles",
        "start",
        "places",
    }
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"map {source}: unknown keys {unknown}")
    name = str(data.get("name", Path(source).stem))
    frame = str(data.get("frame", "map"))
    b = _floats(data.get("bounds"), 4, "bounds", source)
    if not (b[0] < b[2] and b[1] < b[3]):
        raise ValueError(f"map {source}: bounds must be [xmin, ymin, xmax, ymax], got {b}")
    thickness = _floats([data.get("wall_thickness", 0.15)], 1, "wall_thickness", source)[0]
    if thickness <= 0.0:
        raise ValueError(f"map {source}: wall_thickness must be > 0, got {thickness}")
    polys: list[FloatArray] = []
    for i, w in enumerate(data.get("walls") or []):
        polys.append(_wall_polygon(_floats(w, 4, f"walls[{i}]", source), thickness))
    for i, o in enumerate(data.get("obstacles") or []):
        polys.append(_polygon(o, f"obstacles[{i}]", source))
    unmapped = tuple(
        _polygon(o, f"unmapped_obstacles[{i}]", source)
        for i, o in enumerate(data.get("unmapped_obstacles") or [])
    )
    start = _pose(data.get("start", [0.0, 0.0, 0.0]), "start", source)
    places_raw = data.get("places") or {}
    if not isinstance(places_raw, dict):
        raise ValueError(f"map {source}: places must be a mapping name: [x, y, ori]")
    places = {str(k): _pose(v, f"places.{k}", source) for k, v in places_raw.items()}
    mapped = tuple(polys)
    return MapData(
        name=name,
        frame=frame,
        bounds=(b[0], b[1], b[2], b[3]),
        polygons=mapped,
        unmapped_polygons=unmapped,
        segments=_edges(mapped),
        world_segments=_edges(mapped + unmapped),
        start=start,
        places=MappingProxyType(places),
        source=source,
    )


def load_map(path: str | Path) -> MapData:
    """Read a map YAML file.

    Raises:
        FileNotFoundError: If the file does not exist.
        ValueError: If it is not valid YAML or breaks the map format.
    """
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    try:
        # libyaml's parser when PyYAML has it (the same safe loader, ~5x faster: the sim,
        # the localization and the navigator each read the map at start-up)
        data = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as e:
        raise ValueError(f"map {p}: not valid YAML: {e}") from e
    return parse_map(data, str(p))


def bundled_maps() -> list[str]:
    """Names of the maps shipped with the package."""
    return sorted(p.stem for p in BUNDLED_MAPS_DIR.glob("*.yaml"))


def resolve_map_path(spec: str) -> Path:
    """The file of a map spec: a bundled map name (``office``) or a path to a YAML file."""
    spec = spec.strip() or DEFAULT_MAP
    if "/" not in spec and "\\" not in spec and not spec.endswith((".yaml", ".yml")):
        return BUNDLED_MAPS_DIR / f"{spec}.yaml"
    return Path(spec).expanduser()


_cache: dict[tuple[str, int, int], MapData] = {}
_CACHE_SIZE = 4


def map_from_config(config: ConfigReader | None) -> MapData:
    """The map named by ``/demo/map`` (default: the bundled ``office`` map).

    Maps are immutable, so the last few loaded are kept (keyed by file, modification time
    and size): the demo's plugins share one map object and its cached grids, and reloading
    a plugin does not recompute them. An edited file is read again.
    """
    spec = DEFAULT_MAP
    if config is not None:
        spec = str(config.get_string(MAP_CONFIG_KEY, DEFAULT_MAP))
    path = resolve_map_path(spec).resolve()
    st = path.stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    world = _cache.get(key)
    if world is None:
        world = load_map(path)
        if len(_cache) >= _CACHE_SIZE:
            _cache.pop(next(iter(_cache)))
        _cache[key] = world
    return world

"""The demo robot's pieces: map format, geometry, A*, sim clock and base, planner, follower,
scan matcher, and the parsing of poses and waypoints."""

from __future__ import annotations

import itertools
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from fawkes import Application
from fawkes.clock import TimeSource
from fawkes.config import Configuration
from fawkes.plugins._demo import (
    MAP_CONFIG_KEY,
    Grid,
    astar,
    bundled_maps,
    label_components,
    load_map,
    map_from_config,
    normalize_angle,
    parse_map,
    points_in_polygons,
    points_segments_distance,
    quaternion_to_yaw,
    raycast,
    resolve_map_path,
    yaw_to_quaternion,
)
from fawkes.plugins._demo.geometry import grid_in_polygons
from fawkes.plugins._demo.settings import cfg_pose, parse_pose
from fawkes.plugins.agent import parse_waypoints
from fawkes.plugins.localization import ScanMatcher
from fawkes.plugins.navigator import DriveLimits, GlobalPlanner, PathFollower, safe_command
from fawkes.plugins.sim import BaseParams, DiffDriveBase, SimClock, stepped_mode

SQUARE = "bounds: [0, 0, 4, 4]\nwalls: [[0, 0, 4, 0], [4, 0, 4, 4], [4, 4, 0, 4], [0, 4, 0, 0]]\n"


# ---------------------------------------------------------------------- map


def test_bundled_office_map_is_data_for_the_web_view() -> None:
    assert "office" in bundled_maps()
    world = load_map(resolve_map_path("office"))
    assert world.name == "office" and world.frame == "map"
    assert world.bounds == (0.0, 0.0, 20.0, 15.0)
    assert world.segments.shape == (4 * len(world.polygons), 4)
    assert world.world_segments.shape[0] > world.segments.shape[0]  # + the unmapped parcel
    assert {"kitchen", "lab", "workshop"} <= set(world.places)
    data = json.loads(json.dumps(world.to_dict()))
    assert data["bounds"] == [0.0, 0.0, 20.0, 15.0]
    assert len(data["polygons"]) == len(world.polygons)
    assert all(len(p) >= 3 and len(p[0]) == 2 for p in data["polygons"])
    assert data["start"] == [2.0, 7.25, 0.0]
    assert data["places"]["kitchen"] == [10.0, 2.0, -1.5708]


def test_walls_become_rectangles_of_the_wall_thickness() -> None:
    world = parse_map({"bounds": [0, 0, 5, 5], "wall_thickness": 0.2, "walls": [[1, 1, 4, 1]]})
    (poly,) = world.polygons
    assert poly.min(axis=0) == pytest.approx([0.9, 0.9])
    assert poly.max(axis=0) == pytest.approx([4.1, 1.1])


def test_distance_grid_is_signed() -> None:
    world = parse_map({"bounds": [0, 0, 4, 4], "obstacles": [[[1, 1], [3, 1], [3, 3], [1, 3]]]})
    grid = world.distance_grid(0.1)
    assert grid.value_at(2.0, 2.0) < -0.9  # deep inside the obstacle
    assert grid.value_at(0.45, 2.0) == pytest.approx(0.5, abs=0.08)
    assert world.distance_grid(0.1) is grid  # cached


@pytest.mark.parametrize(
    ("data", "words"),
    [
        ({"bounds": [0, 0, 1]}, "bounds"),
        ({"bounds": [2, 0, 1, 1]}, "bounds"),
        ({"bounds": [0, 0, 1, 1], "walls": [[0, 0, 1]]}, "walls[0]"),
        ({"bounds": [0, 0, 1, 1], "obstacles": [[[0, 0], [1, 1]]]}, "obstacles[0]"),
        ({"bounds": [0, 0, 1, 1], "colour": "red"}, "unknown keys"),
        ({"bounds": [0, 0, 1, 1], "start": [0, "x", 0]}, "start"),
        ({"bounds": [0, 0, 1, 1], "places": {"a": [1]}}, "places.a"),
        ({"bounds": [0, 0, 1, 1], "wall_thickness": 0}, "wall_thickness"),
        ([1, 2], "mapping"),
    ],
)
def test_bad_maps_are_refused_with_the_key(data: object, words: str) -> None:
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]")):
        parse_map(data, "test.yaml")


def test_map_files_and_the_config_key(tmp_path: Path) -> None:
    path = tmp_path / "square.yaml"
    path.write_text(SQUARE + "start: [2, 2]\n", encoding="utf-8")
    cfg = Configuration()
    cfg.set_string(MAP_CONFIG_KEY, str(path))
    world = map_from_config(cfg)
    assert world.start == (2.0, 2.0, 0.0) and world.source == str(path.resolve())
    assert map_from_config(cfg) is world
    path.write_text(SQUARE + "start: [1, 1, 0.5]\n", encoding="utf-8")
    assert map_from_config(cfg).start == (1.0, 1.0, 0.5)  # edited: read again
    (tmp_path / "bad.yaml").write_text("bounds: [0, 0\n", encoding="utf-8")
    with pytest.raises(ValueError, match="not valid YAML"):
        load_map(tmp_path / "bad.yaml")
    with pytest.raises(FileNotFoundError):
        load_map(tmp_path / "missing.yaml")
    assert resolve_map_path("office").name == "office.yaml"
    assert resolve_map_path("./x.yaml") == Path("./x.yaml")


def test_the_isolated_plugins_warm_ups_make_the_grids_init_takes(tmp_path: Path) -> None:
    from fawkes.plugins.localization import LocalizationPlugin
    from fawkes.plugins.localization.thread import matching_grid
    from fawkes.plugins.navigator import NavigatorPlugin
    from fawkes.plugins.navigator.thread import planning_resolution

    path = tmp_path / "square.yaml"
    path.write_text(SQUARE + "start: [2, 2]\n", encoding="utf-8")
    cfg = Configuration()
    cfg.set_string(MAP_CONFIG_KEY, str(path))
    cfg.set_float("/demo/localization/resolution", 0.2)
    cfg.set_float("/demo/navigator/resolution", 0.25)
    world = map_from_config(cfg)
    assert world._grids == {}  # a map just read: no grid yet
    LocalizationPlugin._warm_up(cfg)
    NavigatorPlugin._warm_up(cfg)
    made = dict(world._grids)
    assert sorted(k[0] for k in made) == [0.2, 0.25]
    # what the threads' init() then take is the grid made ahead, and it equals a fresh one
    grid = matching_grid(cfg)
    assert grid is made[(0.2, 0.5, False)]
    planner = GlobalPlanner(world, resolution=planning_resolution(cfg))
    assert planner.grid is made[(0.25, 0.5, False)]
    fresh = parse_map(yaml.safe_load(path.read_text()), str(path)).distance_grid(0.2)
    assert np.array_equal(fresh.data, grid.data)
    cfg.set_bool("/demo/localization/scan_matching", False)
    assert matching_grid(cfg) is None  # no matcher, no grid


# ---------------------------------------------------------------------- geometry


def test_angles_and_quaternions() -> None:
    assert normalize_angle(3 * math.pi) == pytest.approx(math.pi)
    assert normalize_angle(-math.pi) == pytest.approx(math.pi)
    assert normalize_angle(-0.5) == pytest.approx(-0.5)
    for yaw in (-3.0, -1.0, 0.0, 0.7, 3.1):
        assert quaternion_to_yaw(yaw_to_quaternion(yaw)) == pytest.approx(yaw)
    assert quaternion_to_yaw((0.0, 0.0, 0.0, 0.0)) == 0.0


def test_raycast_in_a_square_room() -> None:
    world = parse_map({"bounds": [0, 0, 4, 4], "obstacles": [[[0, 0], [4, 0], [4, 4], [0, 4]]]})
    # from inside the solid square every ray hits its boundary
    angles = np.deg2rad(np.array([0.0, 90.0, 180.0, 270.0, 45.0]))
    r = raycast(world.segments, 1.0, 1.0, angles, 10.0)
    assert r == pytest.approx([3.0, 3.0, 1.0, 1.0, 3.0 * math.sqrt(2)])
    short = raycast(world.segments, 1.0, 1.0, angles, 2.0)
    assert np.isinf(short[[0, 1, 4]]).all() and short[2] == pytest.approx(1.0)
    assert np.isinf(raycast(np.zeros((0, 4)), 0.0, 0.0, angles, 5.0)).all()


def test_points_in_concave_polygon_and_distances() -> None:
    ell = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)
    pts = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 1.5], [1.5, 1.5], [3.0, 3.0]])
    assert points_in_polygons(pts, [ell]).tolist() == [True, True, True, False, False]
    segs = np.array([[0.0, 0.0, 2.0, 0.0]])
    d = points_segments_distance(np.array([[1.0, 1.0], [3.0, 0.0], [-1.0, -1.0]]), segs)
    assert d == pytest.approx([1.0, 1.0, math.sqrt(2)])


def test_grid_in_polygons_equals_points_in_polygons() -> None:
    # the row-wise crossing count (a map's distance grid) must give exactly the per-point
    # answer: random polygons (concave, self-crossing, with horizontal edges and vertices on
    # the grid's rows and columns), grids reaching past them, no polygon, one outside
    rng = np.random.default_rng(11)
    for trial in range(40):
        res = float(rng.choice([0.05, 0.1, 0.25, 0.5]))
        xs = -1.0 + (np.arange(int(rng.integers(1, 90))) + 0.5) * res
        ys = -2.0 + (np.arange(int(rng.integers(1, 70))) + 0.5) * res
        polygons = []
        for _ in range(int(rng.integers(0, 6))):
            k = int(rng.integers(3, 12))
            poly = rng.uniform(-2.0, 6.0, size=(k, 2))
            if trial % 2:  # vertices on cell centres, horizontal and vertical edges
                poly[:, 0] = rng.choice(xs, size=k)
                poly[:, 1] = rng.choice(ys, size=k)
                poly[1::3, 1] = poly[0::3, 1][: poly[1::3].shape[0]]
            polygons.append(poly)
        if trial == 0:
            polygons.append(np.array([[50.0, 50.0], [51.0, 50.0], [51.0, 51.0]]))
        gx, gy = np.meshgrid(xs, ys)
        points = np.column_stack([gx.ravel(), gy.ravel()])
        got = grid_in_polygons(xs, ys, polygons)
        assert got.shape == (ys.size, xs.size)
        assert got.ravel().tolist() == points_in_polygons(points, polygons).tolist()
    office = load_map(resolve_map_path("office"))
    for world in (False, True):
        grid = office.distance_grid(0.05, world=world)
        polys = office.polygons + (office.unmapped_polygons if world else ())
        inside = points_in_polygons(grid.cell_centers(), polys).reshape(grid.data.shape)
        assert (np.signbit(grid.data) == inside).all()  # -0.0 on a boundary inside
    empty = Grid(0.0, 0.0, 0.5, np.zeros((3, 4)))
    cols, rows = empty.cell_axes()
    assert cols.tolist() == [0.25, 0.75, 1.25, 1.75] and rows.tolist() == [0.25, 0.75, 1.25]


# ---------------------------------------------------------------------- A*


def _pairs_distance(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Reference: the distance of every point to every segment (a points x segments
    matrix), the minimum per point."""
    ax, ay = segments[:, 0], segments[:, 1]
    ex, ey = segments[:, 2] - ax, segments[:, 3] - ay
    len2 = ex * ex + ey * ey
    wx = points[:, 0:1] - ax
    wy = points[:, 1:2] - ay
    u = np.where(len2 > 0.0, np.clip((wx * ex + wy * ey) / np.where(len2 > 0, len2, 1.0), 0, 1), 0)
    return np.asarray(np.hypot(wx - u * ex, wy - u * ey).min(axis=1))


def test_tiled_point_segment_distances_equal_every_pair() -> None:
    # the tiling (used for a map's distance grid) must find each point's nearest segment:
    # compare with all pairs on random clouds, grids and degenerate segments
    rng = np.random.default_rng(7)
    for trial in range(30):
        n_points = int(rng.integers(2500, 4000))  # enough points to be tiled
        scale = float(rng.uniform(0.5, 30.0))
        if trial % 2:
            points = rng.normal(size=(n_points, 2)) * scale
        else:
            side = int(math.sqrt(n_points))
            xs, ys = np.meshgrid(np.arange(side) * 0.05, np.arange(side) * 0.05)
            points = np.column_stack([xs.ravel(), ys.ravel()])
        segments = rng.normal(size=(int(rng.integers(9, 40)), 4)) * scale
        if trial % 3 == 0:
            segments[::4, 2:] = segments[::4, :2]  # points as segments
        got = points_segments_distance(points, segments)
        assert got == pytest.approx(_pairs_distance(points, segments), rel=1e-9, abs=1e-12)
    office = load_map(resolve_map_path("office"))
    grid = office.distance_grid(0.25)
    centres = grid.cell_centers()
    assert np.abs(grid.data).ravel() == pytest.approx(
        np.minimum(_pairs_distance(centres, office.segments), 1e3)
    )


def _flood_labels(free: np.ndarray) -> np.ndarray:
    """Reference: 4-connected components by flood fill, numbered by their first cell."""
    h, w = free.shape
    labels = np.zeros((h, w), dtype=np.int32)
    current = 0
    for r0, c0 in itertools.product(range(h), range(w)):
        if not free[r0, c0] or labels[r0, c0]:
            continue
        current += 1
        labels[r0, c0] = current
        stack = [(r0, c0)]
        while stack:
            r, c = stack.pop()
            for rr, cc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
                if 0 <= rr < h and 0 <= cc < w and free[rr, cc] and not labels[rr, cc]:
                    labels[rr, cc] = current
                    stack.append((rr, cc))
    return labels


def test_component_labels_equal_a_flood_fill() -> None:
    rng = np.random.default_rng(11)
    for _ in range(150):
        shape = (int(rng.integers(0, 30)), int(rng.integers(0, 30)))
        free = rng.random(shape) < rng.uniform(0.1, 0.9)
        labels = label_components(free)
        assert labels.dtype == np.int32
        assert np.array_equal(labels, _flood_labels(free))


def test_astar_goes_through_the_gap_and_never_cuts_corners() -> None:
    free = np.ones((7, 7), dtype=bool)
    free[3, :] = False
    free[3, 5] = True  # the gap
    cost = np.zeros((7, 7))
    path = astar(free, cost, (0, 0), (6, 0))
    assert path is not None
    assert path[0] == (0, 0) and path[-1] == (6, 0)
    assert (3, 5) in path
    for (r0, c0), (r1, c1) in itertools.pairwise(path):
        assert max(abs(r1 - r0), abs(c1 - c0)) == 1
        if r0 != r1 and c0 != c1:
            assert free[r0, c1] and free[r1, c0]
    free[3, 5] = False
    assert astar(free, cost, (0, 0), (6, 0)) is None
    labels = label_components(free)
    assert labels[0, 0] != labels[6, 0] and labels[3, 3] == 0


def test_astar_prefers_cheap_cells() -> None:
    free = np.ones((5, 9), dtype=bool)
    cost = np.zeros((5, 9))
    cost[2, 1:8] = 50.0  # the straight row is expensive
    path = astar(free, cost, (2, 0), (2, 8))
    assert path is not None
    assert all(r != 2 for r, c in path if 1 <= c <= 7)


# ---------------------------------------------------------------------- sim


def test_sim_clock_steps_and_scales() -> None:
    clock = SimClock(start_usec=1_000_000)
    assert isinstance(clock, TimeSource)
    clock.set_stepped()
    t0 = clock.now_usec()
    clock.advance(0.25)
    assert clock.now_usec() - t0 == 250_000
    assert clock.get_time() - clock.get_time() == 0.0
    clock.set_real_time(20.0)
    a = time.monotonic()
    s0 = clock.now_usec()
    time.sleep(0.02)
    s1 = clock.now_usec()
    b = time.monotonic()
    assert (s1 - s0) / 1e6 <= 20.0 * (b - a) + 1e-3
    assert (s1 - s0) / 1e6 >= 20.0 * 0.02 - 1e-3
    clock.advance(100.0)  # ignored in real mode
    assert clock.now_usec() - s1 < 50e6
    with pytest.raises(ValueError):
        clock.set_real_time(0.0)


@pytest.mark.parametrize(
    ("mode", "executor", "period", "stepped"),
    [
        ("auto", "inline", 0, True),
        ("auto", "inline", 33333, False),
        ("auto", "threaded", 0, False),
        ("step", "threaded", 33333, True),
        ("real", "inline", 0, False),
    ],
)
def test_stepped_mode(mode: str, executor: str, period: int, stepped: bool) -> None:
    cfg = Configuration()
    cfg.set_string("/demo/sim/time_mode", mode)
    cfg.set_string("/fawkes/mainapp/executor", executor)
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", period)
    assert stepped_mode(cfg) is stepped
    cfg.set_string("/demo/sim/time_mode", "sometimes")
    with pytest.raises(ValueError, match="time_mode"):
        stepped_mode(cfg)


def test_real_time_factor_follows_the_config_at_run_time() -> None:
    cfg = Configuration()
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    cfg.set_string("/demo/sim/time_mode", "real")
    cfg.set_float("/demo/sim/real_time_factor", 2.0)
    app = Application(cfg)
    try:
        app.plugin_manager.load("sim")
        source = app.clock.source
        sim_clock = getattr(source, "sim_clock", None)
        assert isinstance(sim_clock, SimClock)
        assert sim_clock.real_time_factor == 2.0
        cfg.set_float("/demo/sim/real_time_factor", 8.0)
        assert sim_clock.real_time_factor == 8.0
        cfg.set_float("/demo/sim/real_time_factor", -1.0)  # refused
        assert sim_clock.real_time_factor == 8.0
    finally:
        app.stop()


def test_base_watchdog_limits_and_braking() -> None:
    free = np.zeros((0, 4))
    p = BaseParams(acceleration=1.0, deceleration=4.0, max_velocity=0.5, command_timeout=0.5)
    base = DiffDriveBase(p, 0.0, 0.0, 0.0)
    base.command(2.0, 9.0, now=0.0)
    assert (base.des_v, base.des_omega) == (0.5, p.max_rotation)
    base.command(0.5, 0.0, now=0.0)
    for i in range(10):
        base.step(0.1, free, now=0.1 * (i + 1) * 0.4)  # commands "fresh" (<= 0.4 s old)
    assert base.v == pytest.approx(0.5)
    base.command(0.0, 0.0, now=0.4)
    base.step(0.1, free, now=0.5)
    assert base.v == pytest.approx(0.1)  # braking at 4 m/s²
    base.command(0.5, 0.0, now=1.0)
    base.step(1.0, free, now=1.4)
    base.step(0.2, free, now=1.6)  # 0.6 s after the command: the watchdog stops it
    assert base.des_v == 0.0
    assert base.path_length > 0.0
    assert base.odo_x == pytest.approx(base.x) and base.odo_y == pytest.approx(base.y)


# ---------------------------------------------------------------------- navigator pieces


def test_planner_snaps_near_wall_goals_and_avoids_added_obstacles() -> None:
    world = load_map(resolve_map_path("office"))
    planner = GlobalPlanner(world)
    near_wall = planner.plan((2.0, 7.25), (4.0, 8.3))  # 0.125 m from the corridor wall
    assert near_wall.ok
    assert near_wall.goal[1] < 8.3 and planner.is_free(*near_wall.goal)
    straight = planner.plan((2.0, 7.25), (9.0, 7.25))
    assert straight.ok
    # obstacles across the southern part of the corridor at x = 7.5: around them, north
    ys = np.arange(6.1, 7.6, 0.1)
    # (the points next to the wall are on the map already and are skipped)
    assert planner.add_obstacles(np.column_stack([np.full(ys.shape, 7.5), ys])) >= len(ys) - 3
    assert not planner.is_free(7.5, 7.25)
    detour = planner.plan((2.0, 7.25), (9.0, 7.25))
    assert detour.ok
    pts = np.asarray(detour.waypoints)
    xs = np.linspace(pts[:-1, 0], pts[1:, 0], 50).ravel()
    ys_path = np.linspace(pts[:-1, 1], pts[1:, 1], 50).ravel()
    assert ys_path[np.abs(xs - 7.5) < 0.3].min() > 7.5 + 0.3
    # the whole corridor blocked: the corridor is the only way from west to east
    ys = np.arange(6.1, 8.45, 0.1)
    planner.add_obstacles(np.column_stack([np.full(ys.shape, 7.5), ys]))
    assert not planner.plan((2.0, 7.25), (9.0, 7.25)).ok
    planner.clear_overlay()
    assert planner.is_free(7.5, 7.25)


def test_path_follower_progress_and_lookahead() -> None:
    f = PathFollower([(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)])
    assert f.remaining_distance(0.0, 0.0) == pytest.approx(4.0)
    assert f.lookahead(0.0, 0.0, 1.0) == pytest.approx((1.0, 0.0))
    f.update(1.95, 0.02)
    assert f.segment == 1
    assert f.lookahead(2.0, 0.5, 1.0) == pytest.approx((2.0, 1.5))
    assert f.remaining_distance(2.0, 1.0) == pytest.approx(1.0)
    assert f.remaining_waypoints() == [(2.0, 2.0)]


def test_safe_command_keeps_off_laser_points() -> None:
    limits = DriveLimits(max_velocity=0.8, max_rotation=1.5, robot_radius=0.25, margin=0.05)
    none = np.zeros((0, 2))
    assert safe_command(0.8, 0.1, none, limits) == (0.8, 0.1, False)
    across = np.linspace(-1.0, 1.0, 41)
    wall = np.column_stack([np.full(41, 0.6), across])  # a wall 0.6 m ahead: turn away
    v, w, blocked = safe_command(0.8, 0.0, wall, limits)
    assert not blocked and 0.0 < v < 0.5 and w != 0.0
    v, w, blocked = safe_command(0.3, 0.0, wall, limits, max_length=0.2)  # goal before it
    assert (v, w, blocked) == (0.3, 0.0, False)
    wall = np.column_stack([np.full(41, 0.35), across])  # 0.1 m from the disc: stop
    v, w, blocked = safe_command(0.8, 0.0, wall, limits)
    assert blocked and v == 0.0
    post = np.array([[0.55, 0.05]])  # a thin post just left of straight ahead
    v, w, blocked = safe_command(0.5, 0.0, post, limits)
    assert not blocked and v > 0.0 and w < 0.0  # swerves right around it


def test_scan_matcher_recovers_a_small_offset() -> None:
    world = load_map(resolve_map_path("office"))
    angles = np.deg2rad(np.arange(360.0))
    x, y, th = 4.0, 7.0, 0.3
    ranges = raycast(world.segments, x, y, th + angles, 8.0)
    ranges = np.where(np.isfinite(ranges), ranges, 0.0)
    matcher = ScanMatcher(world.distance_grid(0.05))
    result = matcher.match(x + 0.2, y - 0.15, th - 0.08, ranges)
    assert result.ok
    assert math.hypot(result.x - x, result.y - y) < 0.03
    assert abs(result.theta - th) < 0.01
    assert result.covariance.shape == (3, 3)
    blind = matcher.match(x, y, th, np.zeros(360))
    assert not blind.ok


# ---------------------------------------------------------------------- settings


def test_poses_and_waypoints_from_config() -> None:
    assert parse_pose("1, 2") == (1.0, 2.0, 0.0)
    assert parse_pose("1,2,-0.5") == (1.0, 2.0, -0.5)
    for bad in ("1", "1,2,3,4", "a,b", "1,nan"):
        with pytest.raises(ValueError):
            parse_pose(bad)
    cfg = Configuration()
    assert cfg_pose(cfg, "/p") is None
    cfg.set_string("/p", "")
    assert cfg_pose(cfg, "/p") is None
    cfg.set_floats("/p", [1.0, 2.0, 0.5])
    assert cfg_pose(cfg, "/p") == (1.0, 2.0, 0.5)
    cfg.set_bool("/p", True)
    with pytest.raises(ValueError):
        cfg_pose(cfg, "/p")
    wps = parse_waypoints(["kitchen", "1,2", " 3,4,1.5 "])
    assert [(w.place, w.x, w.y, w.ori) for w in wps] == [
        ("kitchen", 0.0, 0.0, 0.0),
        ("", 1.0, 2.0, 0.0),
        ("", 3.0, 4.0, 1.5),
    ]
    with pytest.raises(ValueError):
        parse_waypoints(["1,2", " "])

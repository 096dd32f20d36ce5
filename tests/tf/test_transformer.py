"""Transformer numerics and errors (SPEC §20): interpolation, slerp, chains, expiry."""

from __future__ import annotations

import math

import pytest

from fawkes.clock import Time
from fawkes.errors import (
    ConnectivityError,
    ExtrapolationError,
    TransformError,
    UnknownFrameError,
)
from fawkes.tf import (
    StampedTransform,
    Transform,
    Transformer,
    quaternion_from_rpy,
    quaternion_from_yaw,
    slerp,
)

S45 = math.sin(math.pi / 4)


def st(
    parent: str,
    child: str,
    t: float,
    x: float,
    y: float,
    yaw: float,
    z: float = 0.0,
    static: bool = False,
) -> StampedTransform:
    return StampedTransform(
        parent, child, Time.from_float(t), Transform((x, y, z), quaternion_from_yaw(yaw)), static
    )


def approx(a: tuple[float, ...], b: tuple[float, ...], tol: float = 1e-9) -> bool:
    return len(a) == len(b) and all(abs(x - y) <= tol for x, y in zip(a, b, strict=True))


def same_rotation(a: tuple[float, ...], b: tuple[float, ...], tol: float = 1e-9) -> bool:
    return approx(a, b, tol) or approx(a, tuple(-v for v in b), tol)


# ---------------------------------------------------------------- slerp and types


def test_slerp_half_way_about_x_is_ninety_degrees() -> None:
    q180 = (1.0, 0.0, 0.0, 0.0)  # 180° about X
    assert approx(slerp((0.0, 0.0, 0.0, 1.0), q180, 0.5), (S45, 0.0, 0.0, S45))
    assert approx(slerp((0.0, 0.0, 0.0, 1.0), q180, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert approx(slerp((0.0, 0.0, 0.0, 1.0), q180, 1.0), q180)


def test_slerp_quarter_way_is_a_quarter_of_the_angle() -> None:
    q = slerp((0.0, 0.0, 0.0, 1.0), quaternion_from_yaw(math.radians(80)), 0.25)
    assert approx(q, (0.0, 0.0, math.sin(math.radians(10)), math.cos(math.radians(10))))


def test_slerp_takes_the_short_way_for_a_negated_quaternion() -> None:
    b = tuple(-v for v in quaternion_from_yaw(math.radians(60)))
    q = slerp((0.0, 0.0, 0.0, 1.0), b, 0.5)  # type: ignore[arg-type]
    assert same_rotation(q, quaternion_from_yaw(math.radians(30)))


def test_slerp_of_nearly_equal_rotations_stays_unit_length() -> None:
    a = quaternion_from_yaw(1e-8)
    q = slerp((0.0, 0.0, 0.0, 1.0), a, 0.5)
    assert abs(sum(v * v for v in q) - 1.0) < 1e-12
    assert same_rotation(q, quaternion_from_yaw(0.5e-8), 1e-12)


def test_compose_and_inverse_by_hand() -> None:
    a = Transform.from_2d(1.0, 0.0, math.pi / 2)
    b = Transform.from_2d(2.0, 0.0, 0.0)
    c = a * b  # b then a: (2,0) rotated 90° -> (0,2), plus (1,0)
    assert approx(c.translation, (1.0, 2.0, 0.0))
    assert math.isclose(c.yaw, math.pi / 2)
    assert approx((c.inverse() * c).translation, (0.0, 0.0, 0.0))
    assert approx(c.inverse().apply((1.0, 2.0, 0.0)), (0.0, 0.0, 0.0))


def test_rpy_quaternion_matches_ros_convention() -> None:
    q = quaternion_from_rpy(math.pi / 2, 0.0, 0.0)
    assert approx(q, (S45, 0.0, 0.0, S45))
    # yaw 90° then the point (1,0,0) lies on +Y
    assert approx(
        Transform((0, 0, 0), quaternion_from_rpy(0, 0, math.pi / 2)).apply((1, 0, 0)),
        (0.0, 1.0, 0.0),
    )


def test_transform_create_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="translation"):
        Transform.create((1.0, 2.0))
    with pytest.raises(ValueError, match="not a usable rotation"):
        Transform.create((0, 0, 0), (0, 0, 0, 0))
    assert approx(Transform.create((0, 0, 0), (0, 0, 0, 2)).rotation, (0.0, 0.0, 0.0, 1.0))


# ---------------------------------------------------------------- interpolation


def test_interpolation_between_two_stamps() -> None:
    tf = Transformer()
    tf.set_transform(st("odom", "base_link", 1.0, 0.0, 0.0, 0.0))
    tf.set_transform(st("odom", "base_link", 3.0, 2.0, 4.0, math.pi / 2))
    mid = tf.lookup("odom", "base_link", 2.0)
    assert approx(mid.translation, (1.0, 2.0, 0.0))
    assert approx(mid.rotation, (0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8)))
    quarter = tf.lookup("odom", "base_link", Time.from_float(1.5))
    assert approx(quarter.translation, (0.5, 1.0, 0.0))
    assert math.isclose(quarter.transform.yaw, math.pi / 8)
    assert quarter.stamp == Time.from_float(1.5)
    exact = tf.lookup("odom", "base_link", 3.0)
    assert approx(exact.translation, (2.0, 4.0, 0.0))


def test_latest_time_is_the_latest_common_to_the_chain() -> None:
    tf = Transformer()
    for t in (1.0, 2.0, 3.0):
        tf.set_transform(st("odom", "base_link", t, t, 0.0, 0.0))
    for t in (1.0, 2.5):
        tf.set_transform(st("map", "odom", t, 0.0, t, 0.0))
    got = tf.lookup("map", "base_link")
    assert got.stamp == Time.from_float(2.5)
    assert approx(got.translation, (2.5, 2.5, 0.0))


# ---------------------------------------------------------------- the tree


def demo_tree(tf: Transformer) -> None:
    tf.set_transform(st("map", "odom", 1.0, 1.0, 0.0, math.pi / 2))
    tf.set_transform(st("odom", "base_link", 1.0, 2.0, 0.0, 0.0))
    tf.set_transform(st("base_link", "laser", 0.0, 0.5, 0.0, 0.0, z=0.3, static=True))
    tf.set_transform(st("base_link", "camera", 0.0, 0.0, 1.0, 0.0, static=True))


def test_chain_through_the_tree() -> None:
    tf = Transformer()
    demo_tree(tf)
    laser = tf.lookup("map", "laser", 1.0)
    assert approx(laser.translation, (1.0, 2.5, 0.3))
    assert math.isclose(laser.transform.yaw, math.pi / 2)
    assert approx(tf.transform_point("map", (1.0, 0.0, 0.0), "laser", 1.0), (1.0, 3.5, 0.3))
    assert approx(tf.transform_point("laser", (1.0, 2.5, 0.3), "map", 1.0), (0.0, 0.0, 0.0))
    # siblings below base_link: camera origin seen from the laser
    cam = tf.lookup("laser", "camera")
    assert approx(cam.translation, (-0.5, 1.0, -0.3))
    assert cam.static and cam.stamp.is_zero()
    assert tf.lookup("odom", "odom").transform == Transform()


def test_static_transform_is_valid_at_any_time() -> None:
    tf = Transformer(cache_time=1.0)
    demo_tree(tf)
    for t in (0.001, 1e6, None):
        assert approx(tf.lookup("base_link", "laser", t).translation, (0.5, 0.0, 0.3))


def test_transforms_lists_the_newest_of_every_link() -> None:
    tf = Transformer()
    demo_tree(tf)
    tf.set_transform(st("odom", "base_link", 2.0, 3.0, 0.0, 0.0))
    got = {(t.frame, t.child_frame): t for t in tf.transforms()}
    assert set(got) == {
        ("map", "odom"),
        ("odom", "base_link"),
        ("base_link", "laser"),
        ("base_link", "camera"),
    }
    assert got[("odom", "base_link")].stamp == Time.from_float(2.0)
    assert got[("odom", "base_link")].translation == (3.0, 0.0, 0.0)
    assert got[("base_link", "laser")].static and not got[("map", "odom")].static
    assert tf.frames() == ["base_link", "camera", "laser", "map", "odom"]
    assert tf.parent("laser") == "base_link" and tf.parent("map") is None
    text = tf.frames_text()
    assert "base_link -> laser: static" in text
    assert "odom -> base_link: 2 stamps from 1.000 s to 2.000 s, 1.0 Hz" in text


def test_listener_callback_gets_every_stored_transform() -> None:
    tf = Transformer(cache_time=1.0)
    seen: list[StampedTransform] = []
    tf.add_listener(seen.append)
    tf.set_transform(st("a", "b", 5.0, 1, 0, 0))
    assert not tf.set_transform(st("a", "b", 3.0, 1, 0, 0))  # older than the buffer
    tf.remove_listener(seen.append)
    tf.set_transform(st("a", "b", 6.0, 1, 0, 0))
    assert [s.stamp.to_float() for s in seen] == [5.0]


# ---------------------------------------------------------------- errors and expiry


def test_buffer_expiry_drops_old_stamps() -> None:
    tf = Transformer(cache_time=1.0)
    for i in range(7):
        tf.set_transform(st("odom", "base_link", i * 0.5, i * 0.5, 0.0, 0.0))
    first, last = tf.time_range("base_link") or (Time(), Time())
    assert (first.to_float(), last.to_float()) == (2.0, 3.0)
    with pytest.raises(ExtrapolationError) as ei:
        tf.lookup("odom", "base_link", 1.0)
    e = ei.value
    assert "past" in str(e) and "from 2.000 s to 3.000 s" in str(e)
    assert (e.time, e.earliest, e.latest) == (1.0, 2.0, 3.0)
    assert approx(tf.lookup("odom", "base_link", 2.25).translation, (2.25, 0.0, 0.0))


def test_extrapolation_into_the_future_names_the_link_and_range() -> None:
    tf = Transformer()
    demo_tree(tf)
    tf.set_transform(st("odom", "base_link", 2.0, 3.0, 0.0, 0.0))
    with pytest.raises(
        ExtrapolationError,
        match=r"future: 'map' -> 'odom' is known only at "
        r"1\.000 s",
    ) as ei:
        tf.lookup("map", "laser", 1.5)
    assert ei.value.target == "map" and ei.value.source == "laser"
    assert not tf.can_transform("map", "laser", 1.5)
    assert tf.can_transform("odom", "laser", 1.5)


def test_unknown_frame_error_lists_the_known_frames() -> None:
    tf = Transformer()
    demo_tree(tf)
    with pytest.raises(
        UnknownFrameError,
        match=r"unknown frame 'gripper' \(known frames: "
        r"base_link, camera, laser, map, odom\)",
    ) as ei:
        tf.lookup("map", "gripper")
    assert ei.value.frame == "gripper"
    assert isinstance(ei.value, LookupError) and isinstance(ei.value, TransformError)


def test_disconnected_trees_raise_connectivity_error() -> None:
    tf = Transformer()
    demo_tree(tf)
    tf.set_transform(st("world", "table", 1.0, 0.0, 0.0, 0.0))
    with pytest.raises(ConnectivityError, match="'laser' has root 'map', 'table' has root 'world'"):
        tf.lookup("table", "laser")


def test_new_parent_restarts_the_link() -> None:
    tf = Transformer()
    tf.set_transform(st("a", "c", 1.0, 1.0, 0.0, 0.0))
    tf.set_transform(st("b", "c", 2.0, 2.0, 0.0, 0.0))
    assert tf.parent("c") == "b"
    with pytest.raises(ExtrapolationError):
        tf.lookup("b", "c", 1.0)


@pytest.mark.parametrize(
    ("bad", "match"),
    [(0, "cache_time must be > 0"), (-1.0, "> 0"), ("10", "seconds > 0")],
)
def test_bad_cache_time(bad: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Transformer(bad)  # type: ignore[arg-type]


def test_bad_transforms_are_refused() -> None:
    tf = Transformer()
    with pytest.raises(ValueError, match="to itself"):
        tf.set_transform(st("a", "a", 1.0, 0, 0, 0))
    with pytest.raises(ValueError, match="both frame names"):
        tf.set_transform(st("", "a", 1.0, 0, 0, 0))
    with pytest.raises(TypeError, match="time must be"):
        tf.lookup("a", "a", "now")  # type: ignore[arg-type]

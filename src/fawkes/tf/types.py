"""Rigid transforms and quaternions: the value types of ``fawkes.tf``.

Quaternions are ``(x, y, z, w)`` tuples, as in ``TransformInterface`` and ROS. A
:class:`Transform` maps points of a child frame into its parent frame:
``p_parent = rotation * p_child + translation``. A :class:`StampedTransform` adds the two
frame names and the time the transform was measured.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from fawkes.clock import Time

__all__ = [
    "IDENTITY_ROTATION",
    "Quaternion",
    "StampedTransform",
    "Transform",
    "Vector3",
    "quaternion_from_rpy",
    "quaternion_from_yaw",
    "quaternion_multiply",
    "quaternion_normalize",
    "quaternion_rotate",
    "quaternion_to_yaw",
    "slerp",
]

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]

IDENTITY_ROTATION: Quaternion = (0.0, 0.0, 0.0, 1.0)


def quaternion_normalize(q: Sequence[float], what: str = "rotation") -> Quaternion:
    """``q`` scaled to unit length.

    Raises:
        ValueError: If ``q`` does not have four finite elements or has (near) zero length;
            the message names ``what``.
    """
    if len(q) != 4:
        raise ValueError(f"{what}: a quaternion has 4 elements (x, y, z, w), got {len(q)}")
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"{what}: {tuple(q)!r} is not a usable rotation quaternion")
    return (x / n, y / n, z / n, w / n)


def quaternion_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """The Hamilton product ``a * b`` (first rotate by ``b``, then by ``a``)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def quaternion_rotate(q: Quaternion, v: Sequence[float]) -> Vector3:
    """The vector ``v`` rotated by the unit quaternion ``q``."""
    x, y, z, w = q
    vx, vy, vz = float(v[0]), float(v[1]), float(v[2])
    # t = 2 * cross(q.xyz, v); v' = v + w * t + cross(q.xyz, t)
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """The rotation by ``yaw`` radians about the Z axis."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> Quaternion:
    """The rotation of fixed-axis roll (X), pitch (Y), yaw (Z) angles, radians (as ROS)."""
    cr, sr = math.cos(roll / 2.0), math.sin(roll / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def quaternion_to_yaw(q: Quaternion) -> float:
    """The rotation about Z (radians) of ``q``, for planar robots."""
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def slerp(a: Quaternion, b: Quaternion, t: float) -> Quaternion:
    """Spherical linear interpolation from ``a`` (t=0) to ``b`` (t=1) on the shorter arc.

    For nearly equal rotations it falls back to normalised linear interpolation (the two agree
    there to far below double precision of the angle).
    """
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    if dot < 0.0:  # q and -q are the same rotation: take the short way
        b = (-b[0], -b[1], -b[2], -b[3])
        dot = -dot
    if dot > 0.9999995:
        r = tuple(a[i] + t * (b[i] - a[i]) for i in range(4))
        return quaternion_normalize(r)
    theta = math.acos(min(dot, 1.0))
    s = math.sin(theta)
    wa = math.sin((1.0 - t) * theta) / s
    wb = math.sin(t * theta) / s
    return (
        wa * a[0] + wb * b[0],
        wa * a[1] + wb * b[1],
        wa * a[2] + wb * b[2],
        wa * a[3] + wb * b[3],
    )


@dataclass(frozen=True, slots=True)
class Transform:
    """A rigid transform: rotate, then translate.

    Attributes:
        translation: ``(x, y, z)`` in metres.
        rotation: Unit quaternion ``(x, y, z, w)``.
    """

    translation: Vector3 = (0.0, 0.0, 0.0)
    rotation: Quaternion = IDENTITY_ROTATION

    @classmethod
    def create(
        cls,
        translation: Sequence[float] = (0.0, 0.0, 0.0),
        rotation: Sequence[float] = IDENTITY_ROTATION,
    ) -> Transform:
        """A transform from any sequences; the rotation is normalised.

        Raises:
            ValueError: If the translation does not have three finite numbers or the rotation
                is not a usable quaternion.
        """
        if len(translation) != 3:
            raise ValueError(f"translation: 3 elements (x, y, z) needed, got {len(translation)}")
        t = (float(translation[0]), float(translation[1]), float(translation[2]))
        if not all(math.isfinite(v) for v in t):
            raise ValueError(f"translation: {t!r} is not finite")
        return cls(t, quaternion_normalize(rotation))

    @classmethod
    def from_2d(cls, x: float, y: float, yaw: float) -> Transform:
        """A planar transform: ``(x, y)`` and a rotation by ``yaw`` about Z."""
        return cls((float(x), float(y), 0.0), quaternion_from_yaw(yaw))

    def __mul__(self, other: Transform) -> Transform:
        """The composition ``self ∘ other``: first ``other``, then ``self``."""
        r = quaternion_rotate(self.rotation, other.translation)
        t = self.translation
        return Transform(
            (t[0] + r[0], t[1] + r[1], t[2] + r[2]),
            quaternion_multiply(self.rotation, other.rotation),
        )

    def inverse(self) -> Transform:
        """The transform that undoes this one."""
        x, y, z, w = self.rotation
        q: Quaternion = (-x, -y, -z, w)
        t = quaternion_rotate(q, self.translation)
        return Transform((-t[0], -t[1], -t[2]), q)

    def apply(self, point: Sequence[float]) -> Vector3:
        """``point`` (x, y, z; a 2-D point gets z=0) mapped by this transform."""
        p = (float(point[0]), float(point[1]), float(point[2]) if len(point) > 2 else 0.0)
        r = quaternion_rotate(self.rotation, p)
        t = self.translation
        return (r[0] + t[0], r[1] + t[1], r[2] + t[2])

    @property
    def yaw(self) -> float:
        """The rotation about Z, radians."""
        return quaternion_to_yaw(self.rotation)


@dataclass(frozen=True, slots=True)
class StampedTransform:
    """A transform from ``child_frame`` into ``frame`` at a time.

    ``transform.apply(p)`` maps a point given in ``child_frame`` into ``frame``; equivalently
    the transform places the child frame's origin and axes in the parent.

    Attributes:
        frame: The parent (target) frame.
        child_frame: The child (source) frame.
        stamp: When the transform was measured (zero time: static, valid at any time).
        transform: The transform itself.
        static: True for a transform that never changes.
    """

    frame: str
    child_frame: str
    stamp: Time
    transform: Transform
    static: bool = False

    @property
    def translation(self) -> Vector3:
        """The transform's translation."""
        return self.transform.translation

    @property
    def rotation(self) -> Quaternion:
        """The transform's rotation quaternion."""
        return self.transform.rotation

    def __str__(self) -> str:
        t, q = self.translation, self.rotation
        kind = "static" if self.static else f"at {self.stamp.to_float():.3f} s"
        return (
            f"{self.frame} -> {self.child_frame} ({kind}): translation "
            f"[{t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}], rotation "
            f"[{q[0]:.3f}, {q[1]:.3f}, {q[2]:.3f}, {q[3]:.3f}] (yaw {self.transform.yaw:.3f})"
        )

"""Static transforms from the configuration (``/fawkes/tf/static/<name>/...``).

Each entry below ``/fawkes/tf/static/`` is one transform::

    fawkes:
      tf:
        static:
          laser:                       # any name
            frame: base_link           # parent
            child_frame: laser
            translation: [0.1, 0.0, 0.3]
            rotation: [0.0, 0.0, 0.0, 1.0]   # quaternion x, y, z, w; or instead:
            # yaw: 0.0  (pitch, roll: radians, fixed axes as ROS)

The ``static_transforms`` plugin publishes them (as static ``TransformInterface`` data).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.clock import Time
from fawkes.errors import ConfigError
from fawkes.tf.types import StampedTransform, Transform, quaternion_from_rpy

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader
    from fawkes.config.values import ConfigValue

__all__ = ["STATIC_PREFIX", "static_transforms_from_config"]

STATIC_PREFIX = "/fawkes/tf/static/"

_KEYS = {"frame", "child_frame", "translation", "rotation", "yaw", "pitch", "roll"}


def _floats(value: object, n: int, path: str) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ConfigError(f"{path}: expected a list of {n} numbers, got {value!r}", path=path)
    try:
        return [float(v) for v in value]
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: expected numbers, got {value!r}", path=path) from None


def static_transforms_from_config(config: ConfigReader) -> list[StampedTransform]:
    """Every static transform configured below ``/fawkes/tf/static/``, by entry name.

    Raises:
        ConfigError: For an entry without ``frame``/``child_frame``, an unknown key, a
            translation that is not 3 numbers, a rotation that is not a usable quaternion.
    """
    entries: dict[str, dict[str, ConfigValue]] = {}
    for e in config.search(STATIC_PREFIX):
        rest = e.path[len(STATIC_PREFIX) :]
        name, sep, key = rest.partition("/")
        if not sep or "/" in key:
            raise ConfigError(
                f"{e.path}: expected {STATIC_PREFIX}<name>/<key> "
                f"(keys: {', '.join(sorted(_KEYS))})",
                path=e.path,
            )
        if key not in _KEYS:
            raise ConfigError(
                f"{e.path}: unknown key {key!r} (one of {', '.join(sorted(_KEYS))})", path=e.path
            )
        entries.setdefault(name, {})[key] = e.value
    out = []
    for name, d in sorted(entries.items()):
        base = STATIC_PREFIX + name
        frame, child = d.get("frame"), d.get("child_frame")
        for key, v in (("frame", frame), ("child_frame", child)):
            if not isinstance(v, str) or not v:
                raise ConfigError(f"{base}/{key}: a frame name is required", path=f"{base}/{key}")
        assert isinstance(frame, str) and isinstance(child, str)
        translation = _floats(d.get("translation", [0.0, 0.0, 0.0]), 3, f"{base}/translation")
        if "rotation" in d:
            if any(k in d for k in ("yaw", "pitch", "roll")):
                raise ConfigError(
                    f"{base}: give either rotation or yaw/pitch/roll, not both", path=base
                )
            rotation = _floats(d["rotation"], 4, f"{base}/rotation")
        else:
            angles = []
            for k in ("roll", "pitch", "yaw"):
                angle = d.get(k, 0.0)
                try:
                    if isinstance(angle, list):
                        raise TypeError(f"{k} is a list")
                    angles.append(float(angle))
                except (TypeError, ValueError):
                    raise ConfigError(
                        f"{base}/{k}: expected radians, got {d.get(k)!r}", path=f"{base}/{k}"
                    ) from None
            rotation = list(quaternion_from_rpy(*angles))
        try:
            tf = Transform.create(translation, rotation)
        except ValueError as e:
            raise ConfigError(f"{base}: {e}", path=base) from None
        out.append(StampedTransform(frame, child, Time(), tf, static=True))
    return out

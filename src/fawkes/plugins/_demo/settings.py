"""Interface ids of the demo robot and typed reading of its ``/demo/...`` config keys.

Every key has a built-in default (the same as in ``conf.d/demo.yaml``), so the demo plugins
also run on an empty ``Configuration()``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from fawkes.plugins._demo.map import Pose2D

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = [
    "AGENT_ID",
    "BUMPER_ID",
    "LASER_ID",
    "LOCALIZATION_ID",
    "MOTOR_ID",
    "NAVIGATOR_ID",
    "NAVPATH_ID",
    "ODOMETRY_ID",
    "POSE_ID",
    "SIM_POSE_ID",
    "cfg_bool",
    "cfg_float",
    "cfg_int",
    "cfg_pose",
    "cfg_str",
    "open_reader",
    "open_writer",
    "parse_pose",
    "resolve_types",
]

MOTOR_ID = "Motor"
"""``MotorInterface::Motor``: the base (writer: sim)."""
LASER_ID = "Laser"
"""``Laser360Interface::Laser``: the 360° laser (writer: sim)."""
ODOMETRY_ID = "Odometry"
"""``Position3DInterface::Odometry``: odometry pose in frame ``odom`` (writer: sim)."""
SIM_POSE_ID = "SimPose"
"""``Position3DInterface::SimPose``: ground-truth pose in frame ``map`` (writer: sim)."""
BUMPER_ID = "Bumper"
"""``SwitchInterface::Bumper``: ``enabled`` while touching an obstacle (writer: sim)."""
POSE_ID = "Pose"
"""``Position3DInterface::Pose``: the estimated pose in frame ``map`` (writer: localization)."""
NAVIGATOR_ID = "Navigator"
"""``NavigatorInterface::Navigator`` (writer: navigator)."""
NAVPATH_ID = "NavPath"
"""``NavPathInterface::NavPath``: the planned path (writer: navigator)."""
AGENT_ID = "Agent"
"""``SwitchInterface::Agent``: ``enabled`` while the agent patrols (writer: agent)."""
LOCALIZATION_ID = "Localization"
"""``LocalizationInterface::Localization``: takes SetInitialPoseMessage (writer: localization)."""


def cfg_float(config: ConfigReader | None, path: str, default: float) -> float:
    """``config.get_float(path, default)``, refusing non-finite values."""
    value = float(config.get_float(path, default)) if config is not None else default
    if not math.isfinite(value):
        raise ValueError(f"config {path}: expected a finite number, got {value}")
    return value


def cfg_int(config: ConfigReader | None, path: str, default: int) -> int:
    """``config.get_int(path, default)``."""
    return int(config.get_int(path, default)) if config is not None else default


def cfg_bool(config: ConfigReader | None, path: str, default: bool) -> bool:
    """``config.get_bool(path, default)``."""
    return bool(config.get_bool(path, default)) if config is not None else default


def cfg_str(config: ConfigReader | None, path: str, default: str) -> str:
    """``config.get_string(path, default)``."""
    return str(config.get_string(path, default)) if config is not None else default


def parse_pose(text: str) -> Pose2D:
    """Parse ``"x,y"`` or ``"x,y,ori"`` (metres, radians).

    Raises:
        ValueError: If the text is not two or three comma-separated numbers.
    """
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (2, 3):
        raise ValueError(f"expected 'x,y' or 'x,y,ori', got {text!r}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"expected 'x,y' or 'x,y,ori', got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"pose {text!r} has a non-finite number")
    return (values[0], values[1], values[2] if len(values) == 3 else 0.0)


def cfg_pose(config: ConfigReader | None, path: str) -> Pose2D | None:
    """A pose from config: an ``"x,y[,ori]"`` string or a list of 2 or 3 numbers.

    Returns None if the key is missing or empty.
    """
    if config is None or not config.exists(path):
        return None
    value = config.get_value(path)
    if isinstance(value, str):
        return parse_pose(value) if value.strip() else None
    if isinstance(value, list):
        if not value:
            return None
        if len(value) in (2, 3) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
        ):
            return parse_pose(",".join(str(v) for v in value))
    raise ValueError(f"config {path}: expected 'x,y[,ori]' or [x, y, ori], got {value!r}")


def open_writer(blackboard: Any, type_name: str, ident: str) -> Any:
    """Open ``type_name::ident`` for writing, by type name.

    By name, the blackboard uses the registry's class: the standard library's, or the C++
    XML definition if its directory is registered, so the demo agrees with other components.
    """
    return blackboard.open_for_writing(type_name, ident)


def open_reader(blackboard: Any, type_name: str, ident: str) -> Any:
    """Open ``type_name::ident`` for reading, by type name (see :func:`open_writer`)."""
    return blackboard.open_for_reading(type_name, ident)


def resolve_types(*type_names: str) -> None:
    """Resolve the interface types ``type_names`` now, as an open would (the registry: a type
    of ``/fawkes/interfaces/paths`` before the standard library, whose classes are built at
    their first use): an isolated plugin's warm-up resolves those its ``init()`` opens,
    ahead of the load, where the main process would wait for them."""
    from fawkes.interface import registry

    for name in type_names:
        registry.get(name)

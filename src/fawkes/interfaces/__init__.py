"""The standard interface library: the well-known Fawkes interface types in Python.

Each type has the type name, fields, lengths, enums, constants and message types of the
Fawkes XML definition of the same name, so fawkes-py components and C++ Fawkes agree on
the data. The classes are written in the declarative form (see
:mod:`fawkes.interface.declarative`) and hash that form; register the XML files with
:func:`fawkes.interface.registry.add_path` where the exact C++ hashes are needed.

The registry resolves these types by name, e.g.
``fawkes.interface.registry.get("Position3DInterface")``.

Each class is built when it is first used (PEP 562: ``from fawkes.interfaces import X``, the
registry's lookup by name, ``fawkes.interfaces.X``): building the 28 classes costs a start-up
about 0.1 s, and a deployment uses a few of them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fawkes.interfaces.battery import BatteryInterface
    from fawkes.interfaces.game_state import GameStateInterface
    from fawkes.interfaces.gripper import GripperInterface
    from fawkes.interfaces.heartbeat import HeartbeatInterface
    from fawkes.interfaces.imu import IMUInterface
    from fawkes.interfaces.joint import JointInterface
    from fawkes.interfaces.joystick import JoystickInterface
    from fawkes.interfaces.key_value import KeyValueInterface
    from fawkes.interfaces.kicker import KickerInterface
    from fawkes.interfaces.laser360 import Laser360Interface
    from fawkes.interfaces.laser720 import Laser720Interface
    from fawkes.interfaces.laser1080 import Laser1080Interface
    from fawkes.interfaces.led import LedInterface
    from fawkes.interfaces.localization import LocalizationInterface
    from fawkes.interfaces.motor import MotorInterface
    from fawkes.interfaces.nav_path import NavPathInterface
    from fawkes.interfaces.navigator import NavigatorInterface
    from fawkes.interfaces.object_position import ObjectPositionInterface
    from fawkes.interfaces.position2d_track import Position2DTrackInterface
    from fawkes.interfaces.position3d import Position3DInterface
    from fawkes.interfaces.skiller import SkillerInterface
    from fawkes.interfaces.skiller_debug import SkillerDebugInterface
    from fawkes.interfaces.speech_recognition import SpeechRecognitionInterface
    from fawkes.interfaces.speech_synth import SpeechSynthInterface
    from fawkes.interfaces.switch import SwitchInterface
    from fawkes.interfaces.test import TestInterface
    from fawkes.interfaces.transform import TransformInterface
    from fawkes.interfaces.visual_display2d import VisualDisplay2DInterface

__all__ = [
    "BatteryInterface",
    "GameStateInterface",
    "GripperInterface",
    "HeartbeatInterface",
    "IMUInterface",
    "JointInterface",
    "JoystickInterface",
    "KeyValueInterface",
    "KickerInterface",
    "Laser360Interface",
    "Laser720Interface",
    "Laser1080Interface",
    "LedInterface",
    "LocalizationInterface",
    "MotorInterface",
    "NavPathInterface",
    "NavigatorInterface",
    "ObjectPositionInterface",
    "Position2DTrackInterface",
    "Position3DInterface",
    "SkillerDebugInterface",
    "SkillerInterface",
    "SpeechRecognitionInterface",
    "SpeechSynthInterface",
    "SwitchInterface",
    "TestInterface",
    "TransformInterface",
    "VisualDisplay2DInterface",
]

#: The module of each class, imported on first use.
_LAZY = {
    "BatteryInterface": "battery",
    "GameStateInterface": "game_state",
    "GripperInterface": "gripper",
    "HeartbeatInterface": "heartbeat",
    "IMUInterface": "imu",
    "JointInterface": "joint",
    "JoystickInterface": "joystick",
    "KeyValueInterface": "key_value",
    "KickerInterface": "kicker",
    "Laser1080Interface": "laser1080",
    "Laser360Interface": "laser360",
    "Laser720Interface": "laser720",
    "LedInterface": "led",
    "LocalizationInterface": "localization",
    "MotorInterface": "motor",
    "NavPathInterface": "nav_path",
    "NavigatorInterface": "navigator",
    "ObjectPositionInterface": "object_position",
    "Position2DTrackInterface": "position2d_track",
    "Position3DInterface": "position3d",
    "SkillerDebugInterface": "skiller_debug",
    "SkillerInterface": "skiller",
    "SpeechRecognitionInterface": "speech_recognition",
    "SpeechSynthInterface": "speech_synth",
    "SwitchInterface": "switch",
    "TestInterface": "test",
    "TransformInterface": "transform",
    "VisualDisplay2DInterface": "visual_display2d",
}


def __getattr__(name: str) -> object:
    home = _LAZY.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})

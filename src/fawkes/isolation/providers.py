"""Worker-side aspect providers: what an isolated plugin's threads get in their process.

A worker process builds its own :class:`~fawkes.aspect.AspectManager` with these providers:

- ``ConfigurableAspect``: a copy of the main configuration (:func:`config_copy`); the main
  process sends every change, so change handlers in the worker fire as in the main process.
- ``LoggingAspect``: a :class:`~fawkes.logging.Logger` whose one target
  (:class:`ForwardingTarget`) sends each record to the main process, where it enters the
  application's log under the thread's name.
- ``ClockAspect``: a clock on the same time: system time, or (when the application's clock
  follows a simulator) the main clock's time, sent with every wake-up (:class:`FollowedTime`).
- ``BlockedTimingAspect``: the hook is recorded; the main process's proxy thread sits in the
  hook and wakes this thread over its channel (:class:`NoHooks` is the worker's registry).
- ``BlackBoardAspect`` and ``TransformAspect``: over the shared-memory blackboard.

Everything else cannot be offered across a process boundary (a thread producer hands thread
objects, the main loop and the web view live in the main process); :func:`check_aspects`
refuses such a thread at load time, naming the aspect.
"""

from __future__ import annotations

import logging as _stdlog
import threading
import time
from typing import TYPE_CHECKING

from fawkes.aspect.aspect import aspects_of
from fawkes.aspect.blackboard import BlackBoardAspect
from fawkes.aspect.blocked_timing import BlockedTimingAspect, WakeupHook
from fawkes.aspect.clock import ClockAspect
from fawkes.aspect.configurable import ConfigurableAspect
from fawkes.aspect.logging import LoggingAspect
from fawkes.aspect.tf import TransformAspect
from fawkes.clock.time import Time
from fawkes.config.configuration import Configuration
from fawkes.logging.record import COMPONENT_ATTR

if TYPE_CHECKING:
    from fawkes.core.thread import Thread
    from fawkes.isolation.channel import Channel

__all__ = [
    "SUPPORTED_ASPECTS",
    "FollowedTime",
    "ForwardingTarget",
    "NoHooks",
    "check_aspects",
    "config_copy",
    "unsupported_aspects",
]

#: The aspects an isolated thread may have (all others fail at load time).
SUPPORTED_ASPECTS: tuple[type, ...] = (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    TransformAspect,
)

_WHY_NOT = {
    "ThreadProducerAspect": "it hands thread objects to the main process",
    "MainLoopAspect": "the main loop runs in the main process",
    "PluginDirectorAspect": "the plugin manager lives in the main process",
    "WebviewAspect": "web view routes run in the main process",
    "NetworkAspect": "the network hub lives in the main process",
    "TimeSourceAspect": "the application's clock lives in the main process",
    "AspectProviderAspect": "aspect providers must live in the main process",
    "VisionMasterAspect": "camera objects cannot be shared between processes",
    "VisionAspect": "camera objects cannot be shared between processes",
    "SyncPointManagerAspect": "syncpoints are not shared between processes",
    "SyncPointAspect": "syncpoints are not shared between processes",
}


def unsupported_aspects(thread: object) -> list[str]:
    """The names of the thread's aspects that an isolated worker cannot offer."""
    return [a.__name__ for a in aspects_of(thread) if a not in SUPPORTED_ASPECTS]


def check_aspects(thread: Thread) -> str | None:
    """None if ``thread`` can run in a worker, else a sentence naming the first bad aspect."""
    bad = unsupported_aspects(thread)
    if not bad:
        return None
    why = _WHY_NOT.get(bad[0], "it is not offered across a process boundary")
    return (
        f"thread {thread.name!r} has aspect {bad[0]}, which an isolated plugin cannot use ({why})"
    )


def config_copy(entries: list[tuple[str, str, object]]) -> Configuration:
    """An in-memory configuration holding ``entries`` (path, type name, value)."""
    config = Configuration()
    for path, type_name, value in entries:
        config.set_value(path, value, type_name)
    return config


class NoHooks:
    """The worker's hook registry: nothing to register (the main loop drives the proxy)."""

    def add_thread(self, hook: WakeupHook, thread: Thread) -> None:
        """Accept the registration (the hook was told to the main process at load)."""

    def remove_thread(self, thread: Thread) -> None:
        """Nothing to undo."""


class FollowedTime:
    """A time source following the main clock, which sends its time with every wake-up.

    Between two wake-ups the time stays at the last value received, as a simulator stepped by
    the main loop keeps it during an iteration (so a worker stamps exactly what an in-process
    thread would). Only when no wake-up came for :attr:`HOLD` seconds (a worker with no
    thread in a hook) does it advance by the elapsed system time.
    """

    #: Seconds the last received time is held before it is extrapolated.
    HOLD = 0.5

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._base = Time.now_system()
        self._at = time.monotonic()

    def update(self, seconds: float) -> None:
        """The main clock said ``seconds`` just now."""
        base = Time.from_float(seconds)
        with self._lock:
            self._base = base
            self._at = time.monotonic()

    def get_time(self) -> Time:
        """The followed time now."""
        with self._lock:
            base, at = self._base, self._at
        idle = time.monotonic() - at
        return base if idle < self.HOLD else base + idle


class ForwardingTarget(_stdlog.Handler):
    """A log target that sends each record to the main process over the control channel."""

    def __init__(self, channel: Channel) -> None:
        super().__init__()
        self._channel = channel

    def emit(self, record: _stdlog.LogRecord) -> None:
        """Send level, component and the message (with the traceback text, if any)."""
        try:
            text = record.getMessage()
            if record.exc_info and record.exc_info[0] is not None:
                text += "\n" + _stdlog.Formatter().formatException(record.exc_info)
            elif record.exc_text:
                text += "\n" + record.exc_text
            component = getattr(record, COMPONENT_ATTR, None) or record.name
            self._channel.send(("log", int(record.levelno), str(component), text))
        except (ConnectionError, OSError, ValueError, TypeError):
            # the main process is gone (nothing to log to), or the record cannot be formatted
            return

"""``BlockedTimingAspect``: the thread is woken once per main-loop iteration at its hook.

The main loop runs ten hooks in sense-think-act order (:class:`WakeupHook`); threads of one
hook run concurrently, hooks one after another. A BlockedTimingAspect thread runs in
``WAIT_FOR_WAKEUP`` mode (an explicit ``CONTINUOUS`` fails to initialise) and is woken at
``wakeup_hook`` every iteration.
"""

from __future__ import annotations

from enum import IntEnum
from typing import TYPE_CHECKING, Protocol

from fawkes.aspect.aspect import Aspect, AspectIniFin
from fawkes.core.opmode import OpMode

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = ["BlockedTimingAspect", "BlockedTimingAspectIniFin", "HookRegistry", "WakeupHook"]


class WakeupHook(IntEnum):
    """The main loop's hooks, in the order they run in every iteration."""

    PRE_LOOP = 0
    """Before anything else: reset per-iteration state."""
    SENSOR_ACQUIRE = 1
    """Read raw data from sensors."""
    SENSOR_PREPARE = 2
    """Prepare sensor data (filters, conversions)."""
    SENSOR_PROCESS = 3
    """Process sensor data (detection, localisation)."""
    WORLDSTATE = 4
    """Fuse everything into a world model."""
    THINK = 5
    """Decide what to do (agent)."""
    SKILL = 6
    """Execute skills (behaviour engine)."""
    ACT = 7
    """Compute actuator commands (motion, navigation)."""
    ACT_EXEC = 8
    """Send the commands to the actuators."""
    POST_LOOP = 9
    """After everything: logging, recording."""


class HookRegistry(Protocol):
    """Where BlockedTimingAspect threads are registered (the main loop's executor)."""

    def add_thread(self, hook: WakeupHook, thread: Thread) -> None:
        """Wake ``thread`` at ``hook`` from now on."""
        ...

    def remove_thread(self, thread: Thread) -> None:
        """Stop waking ``thread``."""
        ...


class BlockedTimingAspect(Aspect):
    """Thread aspect: woken once per main-loop iteration at ``wakeup_hook``.

    Attributes:
        wakeup_hook: The hook to run at (class attribute; may be set per instance).
    """

    wakeup_hook: WakeupHook | None = None

    def _aspect_opmode(self) -> OpMode | None:
        """A blocked-timing thread waits for its wake-up (``Thread._default_opmode``)."""
        return OpMode.WAIT_FOR_WAKEUP


class BlockedTimingAspectIniFin(AspectIniFin):
    """Checks the mode, then registers the thread at its hook."""

    aspect = BlockedTimingAspect

    def __init__(self, registry: HookRegistry) -> None:
        self._registry = registry
        self._count = 0

    def init(self, thread: Thread) -> None:
        """Force WAIT_FOR_WAKEUP (refuse CONTINUOUS) and register at the hook."""
        assert isinstance(thread, BlockedTimingAspect)
        hook = thread.wakeup_hook
        if hook is None:
            raise ValueError("BlockedTimingAspect needs wakeup_hook (a WakeupHook)")
        hook = WakeupHook(hook)
        if thread.opmode is OpMode.CONTINUOUS:
            raise ValueError(
                "BlockedTimingAspect requires OpMode.WAIT_FOR_WAKEUP, but the thread was "
                "created with OpMode.CONTINUOUS"
            )
        thread.opmode = OpMode.WAIT_FOR_WAKEUP
        self._registry.add_thread(hook, thread)
        self._count += 1

    def finalize(self, thread: Thread) -> None:
        """Unregister from the hook."""
        self._registry.remove_thread(thread)
        self._count -= 1

    def detach(self, thread: Thread) -> None:
        """Unregister from the hook at once (an abandoned thread is never woken again)."""
        self._registry.remove_thread(thread)

    def users(self) -> int:
        """Number of registered threads."""
        return self._count

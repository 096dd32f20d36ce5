"""``SyncPointManagerAspect`` and ``SyncPointAspect``: threads synchronised by syncpoints.

``SyncPointManagerAspect`` gives ``self.syncpoint_manager`` for custom use. A
``SyncPointAspect`` thread is a CONTINUOUS thread whose every loop first waits on
``syncpoint_wait_for`` (if set; ``syncpoint_wait_type`` WAIT_FOR_ONE or WAIT_FOR_ALL) and
emits ``syncpoint_emit`` (if set) after ``loop()`` returned: a pipeline stage that runs
whenever its input is ready, independent of the main loop's hooks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource
from fawkes.core.opmode import OpMode
from fawkes.core.syncpoint import WAIT_FOR_ONE, SyncPoint, WakeupType
from fawkes.core.syncpoint_manager import SyncPointManager
from fawkes.errors import SyncPointTimeoutError

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = [
    "SyncPointAspect",
    "SyncPointAspectIniFin",
    "SyncPointManagerAspect",
    "SyncPointManagerAspectIniFin",
]

#: How often a waiting SyncPointAspect thread checks whether it should stop (seconds).
_STOP_POLL = 0.1


class SyncPointManagerAspect(Aspect):
    """Thread aspect: the syncpoint manager as ``self.syncpoint_manager``."""

    syncpoint_manager = AspectResource[SyncPointManager]("SyncPointManagerAspect")


class SyncPointManagerAspectIniFin(AspectIniFin):
    """Hands each thread the syncpoint manager."""

    aspect = SyncPointManagerAspect

    def __init__(self, manager: SyncPointManager) -> None:
        self._manager = manager

    def init(self, thread: Thread) -> None:
        """Give the thread the manager."""
        assert isinstance(thread, SyncPointManagerAspect)
        thread.syncpoint_manager = self._manager

    def finalize(self, thread: Thread) -> None:
        """Take it away again."""
        assert isinstance(thread, SyncPointManagerAspect)
        del thread.syncpoint_manager


class SyncPointAspect(Aspect):
    """Thread aspect: each loop waits for one syncpoint and emits another.

    Attributes:
        syncpoint_wait_for: Identifier to wait on before each loop, or None.
        syncpoint_wait_type: ``WAIT_FOR_ONE`` (default) or ``WAIT_FOR_ALL``.
        syncpoint_emit: Identifier to emit after each loop, or None.
    """

    syncpoint_wait_for: str | None = None
    syncpoint_wait_type: WakeupType = WAIT_FOR_ONE
    syncpoint_emit: str | None = None


class SyncPointAspectIniFin(AspectIniFin):
    """Wraps the thread's loop with the wait and the emit."""

    aspect = SyncPointAspect

    def __init__(self, manager: SyncPointManager) -> None:
        self._manager = manager
        self._held: dict[int, tuple[SyncPoint | None, SyncPoint | None]] = {}

    def init(self, thread: Thread) -> None:
        """Get the syncpoints, register as emitter, wrap ``loop``."""
        assert isinstance(thread, SyncPointAspect)
        if thread.opmode is OpMode.WAIT_FOR_WAKEUP:
            raise ValueError("SyncPointAspect threads run CONTINUOUS, not WAIT_FOR_WAKEUP")
        thread.opmode = OpMode.CONTINUOUS
        name = thread.name
        wait_sp = emit_sp = None
        try:
            if thread.syncpoint_wait_for:
                wait_sp = self._manager.get_syncpoint(name, thread.syncpoint_wait_for)
            if thread.syncpoint_emit:
                emit_sp = self._manager.get_syncpoint(name, thread.syncpoint_emit)
                emit_sp.register_emitter(name)
        except Exception:
            self._release(name, wait_sp, emit_sp)
            raise
        self._held[id(thread)] = (wait_sp, emit_sp)
        inner: Callable[[], None] = thread.loop
        wait_type = thread.syncpoint_wait_type

        def loop() -> None:
            if wait_sp is not None:
                while True:
                    if thread.stop_requested():
                        return
                    try:
                        wait_sp.wait(name, wait_type, timeout=_STOP_POLL)
                        break
                    except SyncPointTimeoutError:
                        continue
            inner()
            if emit_sp is not None:
                emit_sp.emit(name)

        thread.__dict__["loop"] = loop

    def _release(self, name: str, wait_sp: SyncPoint | None, emit_sp: SyncPoint | None) -> None:
        if emit_sp is not None:
            if emit_sp.is_emitter(name):
                emit_sp.unregister_emitter(name)
            self._manager.release_syncpoint(name, emit_sp)
        if wait_sp is not None:
            self._manager.release_syncpoint(name, wait_sp)

    def finalize(self, thread: Thread) -> None:
        """Unregister, release the syncpoints, unwrap ``loop``."""
        wait_sp, emit_sp = self._held.pop(id(thread), (None, None))
        self._release(thread.name, wait_sp, emit_sp)
        thread.__dict__.pop("loop", None)

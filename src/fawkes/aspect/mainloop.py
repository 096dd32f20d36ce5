"""``MainLoopAspect``: the thread replaces the main loop's iteration.

Instead of running the ten hooks itself, the main loop then wakes this thread once per
iteration; its ``loop()`` decides which hooks run, through
``self.mainloop_executor.wakeup_and_wait(hook, timeout)``. At most one such thread exists.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource
from fawkes.aspect.blocked_timing import WakeupHook
from fawkes.core.opmode import OpMode

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = ["MainLoopAspect", "MainLoopAspectIniFin", "MainLoopExecutor", "MainLoopHost"]


class MainLoopExecutor(Protocol):
    """What a MainLoopAspect thread drives: the hooks of the blocked-timing threads."""

    def wakeup_and_wait(self, hook: WakeupHook, timeout: float | None = None) -> None:
        """Run the threads of ``hook`` and wait until they are done or ``timeout`` passed."""
        ...


class MainLoopHost(Protocol):
    """The main loop, which hands its iteration to the MainLoopAspect thread."""

    def set_mainloop_thread(self, thread: Thread | None) -> None:
        """Use ``thread`` for each iteration (None: iterate normally again)."""
        ...

    def executor(self) -> MainLoopExecutor:
        """The executor the thread drives."""
        ...


class MainLoopAspect(Aspect):
    """Thread aspect: this thread's ``loop()`` is the main-loop iteration."""

    mainloop_executor = AspectResource[MainLoopExecutor]("MainLoopAspect")

    def _aspect_opmode(self) -> OpMode | None:
        """The main-loop thread is woken once per iteration (``Thread._default_opmode``)."""
        return OpMode.WAIT_FOR_WAKEUP


class MainLoopAspectIniFin(AspectIniFin):
    """Installs the (single) main-loop thread."""

    aspect = MainLoopAspect

    def __init__(self, host: MainLoopHost) -> None:
        self._host = host
        self._owner: Thread | None = None

    def init(self, thread: Thread) -> None:
        """Check uniqueness and mode, hand over the executor, install the thread."""
        assert isinstance(thread, MainLoopAspect)
        if self._owner is not None:
            raise ValueError(f"thread {self._owner.name!r} replaces the main loop already")
        if thread.opmode is OpMode.CONTINUOUS:
            raise ValueError("MainLoopAspect requires OpMode.WAIT_FOR_WAKEUP")
        thread.opmode = OpMode.WAIT_FOR_WAKEUP
        thread.mainloop_executor = self._host.executor()
        self._host.set_mainloop_thread(thread)
        self._owner = thread

    def finalize(self, thread: Thread) -> None:
        """Give the iteration back to the main loop."""
        if self._owner is thread:
            self._host.set_mainloop_thread(None)
            self._owner = None
        assert isinstance(thread, MainLoopAspect)
        del thread.mainloop_executor

    def detach(self, thread: Thread) -> None:
        """Give the iteration back to the main loop at once (the thread was abandoned)."""
        if self._owner is thread:
            self._host.set_mainloop_thread(None)
            self._owner = None

    def users(self) -> int:
        """1 while a main-loop thread is installed."""
        return 0 if self._owner is None else 1

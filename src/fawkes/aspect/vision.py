"""``VisionMasterAspect`` and ``VisionAspect``: one camera provider, many vision threads.

The master thread provides ``vision_master`` (camera access); vision threads use it and
cannot exist without it (``DependencyViolationError``). While any vision thread runs, the
master cannot be finalised, so its plugin cannot be unloaded (a one-to-many dependency).
A ``CYCLIC`` vision thread runs ``WAIT_FOR_WAKEUP`` (the master wakes it per frame), a
``CONTINUOUS`` one loops on its own.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from fawkes.aspect.aspect import Aspect, AspectIniFin
from fawkes.core.opmode import OpMode
from fawkes.errors import DependencyViolationError

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = [
    "VisionAspect",
    "VisionAspectIniFin",
    "VisionMasterAspect",
    "VisionMasterAspectIniFin",
]


class VisionMasterAspect(Aspect):
    """Thread aspect: this thread provides camera access (``vision_master``).

    Attributes:
        vision_master: The provider object handed to vision threads (default: the thread).
    """

    vision_master: object = None


class VisionAspect(Aspect):
    """Thread aspect: a vision thread using the master's cameras.

    Attributes:
        vision_thread_mode: ``VisionAspect.CYCLIC`` (default, WAIT_FOR_WAKEUP) or
            ``VisionAspect.CONTINUOUS``.
        vision_master: Set at initialisation to the master's provider object.
    """

    CYCLIC: ClassVar[str] = "cyclic"
    CONTINUOUS: ClassVar[str] = "continuous"
    vision_thread_mode: str = "cyclic"

    def _aspect_opmode(self) -> OpMode | None:
        """CYCLIC: WAIT_FOR_WAKEUP, CONTINUOUS: CONTINUOUS (``Thread._default_opmode``)."""
        if self.vision_thread_mode == VisionAspect.CONTINUOUS:
            return OpMode.CONTINUOUS
        return OpMode.WAIT_FOR_WAKEUP


class VisionMasterAspectIniFin(AspectIniFin):
    """Registers the one vision master; vetoes its finalisation while vision threads run."""

    aspect = VisionMasterAspect

    def __init__(self) -> None:
        self.master: Thread | None = None
        self.vision_threads: list[Thread] = []

    def provider(self) -> object:
        """The master's provider object (None without a master)."""
        if self.master is None:
            return None
        assert isinstance(self.master, VisionMasterAspect)
        return self.master.vision_master or self.master

    def init(self, thread: Thread) -> None:
        """Refuse a second master."""
        if self.master is not None:
            raise ValueError(f"there is a vision master already ({self.master.name!r})")
        self.master = thread

    def prepare_finalize(self, thread: Thread) -> bool:
        """The master may go only when no vision thread uses it."""
        return not (thread is self.master and self.vision_threads)

    def finalize(self, thread: Thread) -> None:
        """Forget the master."""
        if thread is self.master:
            self.master = None

    def users(self) -> int:
        """Number of vision threads using the master."""
        return len(self.vision_threads)


class VisionAspectIniFin(AspectIniFin):
    """Connects vision threads to the master (refused without one)."""

    aspect = VisionAspect

    def __init__(self, master: VisionMasterAspectIniFin) -> None:
        self._master = master

    def init(self, thread: Thread) -> None:
        """Set the mode and hand over the master; no master → DependencyViolationError."""
        assert isinstance(thread, VisionAspect)
        if self._master.master is None:
            raise DependencyViolationError(
                f"vision thread {thread.name!r} needs a VisionMasterAspect thread, but none "
                "is loaded",
                thread=thread.name,
            )
        mode = thread.vision_thread_mode
        if mode not in (VisionAspect.CYCLIC, VisionAspect.CONTINUOUS):
            raise ValueError(f"vision_thread_mode must be CYCLIC or CONTINUOUS, got {mode!r}")
        want = OpMode.WAIT_FOR_WAKEUP if mode == VisionAspect.CYCLIC else OpMode.CONTINUOUS
        if thread.opmode is not None and thread.opmode is not want:
            raise ValueError(f"a {mode} vision thread needs {want.name}, got {thread.opmode.name}")
        thread.opmode = want
        thread.__dict__["vision_master"] = self._master.provider()
        self._master.vision_threads.append(thread)

    def finalize(self, thread: Thread) -> None:
        """Release the master."""
        self._master.vision_threads = [t for t in self._master.vision_threads if t is not thread]
        thread.__dict__.pop("vision_master", None)

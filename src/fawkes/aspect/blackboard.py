"""``BlackBoardAspect``: gives a thread ``self.blackboard``.

The thread gets an owner-tagged view of the application's blackboard (owner: the thread's
name, or ``blackboard_owner``). The view remembers what it opened and registered, so when
the thread is finalised, interfaces it forgot to close are closed and listeners it forgot to
unregister are unregistered: an unloaded plugin never leaks interfaces.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource
from fawkes.blackboard.blackboard import BlackBoard
from fawkes.blackboard.tracking import TrackingBlackBoard

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = ["BlackBoardAspect", "BlackBoardAspectIniFin"]


class BlackBoardAspect(Aspect):
    """Thread aspect: access to the blackboard as ``self.blackboard``.

    Attributes:
        blackboard_owner: Owner name for opened interfaces (default: the thread's name).
    """

    blackboard_owner: str | None = None
    blackboard = AspectResource[TrackingBlackBoard]("BlackBoardAspect")


class BlackBoardAspectIniFin(AspectIniFin):
    """Hands each thread a tracking view of ``blackboard``; cleans up after it."""

    aspect = BlackBoardAspect

    def __init__(self, blackboard: BlackBoard) -> None:
        self._bb = blackboard

    def init(self, thread: Thread) -> None:
        """Give the thread its view."""
        assert isinstance(thread, BlackBoardAspect)
        owner = thread.blackboard_owner or thread.name
        thread.blackboard = TrackingBlackBoard(self._bb, owner)

    def finalize(self, thread: Thread) -> None:
        """Close what the thread left open, then remove the view."""
        assert isinstance(thread, BlackBoardAspect)
        view = thread.__dict__.get(BlackBoardAspect.blackboard.key)
        if isinstance(view, TrackingBlackBoard):
            view.release_all()
        del thread.blackboard

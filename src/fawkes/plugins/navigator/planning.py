"""``PlanningThread``: the navigator's A* search, off the blocked ACT hook.

A* on the office map takes 10-50 ms, on a loaded machine several times that: too long for
a thread at a hook with a 66 ms budget (it made the main loop overrun with every new goal).
So the navigator's ACT thread only *asks* for a path (:meth:`PlanningThread.request`) and
picks the answer up in a later cycle (:meth:`PlanningThread.result`); this continuous thread
of the same plugin does the search. It owns the :class:`GlobalPlanner` while it runs: every
change of the planner's obstacle overlay travels with a request, so the grid is only touched
here. A newer request supersedes an older one (its answer is dropped); each wait for work is
bounded, so the thread notices a stop within :data:`POLL_INTERVAL`.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from fawkes.aspect import LoggingAspect
from fawkes.core import Thread
from fawkes.plugins._demo.geometry import FloatArray
from fawkes.plugins.navigator.planner import GlobalPlanner, PlanResult

__all__ = ["PlanRequest", "PlanningThread"]

#: Seconds between checks for a stop request while idle.
POLL_INTERVAL = 0.1

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class PlanRequest:
    """What to plan: from ``start`` to ``goal``, after the overlay changes.

    Attributes:
        serial: Names the request; the answer carries it.
        start: The robot's position.
        goal: The goal.
        clear_overlay: Forget the laser obstacles added before (a new goal).
        obstacles: Laser points (world frame) to add to the overlay first, or None.
    """

    serial: int
    start: Point
    goal: Point
    clear_overlay: bool = False
    obstacles: FloatArray | None = None


@dataclass(frozen=True, slots=True)
class PlanAnswer:
    """The answer to request ``serial``, with the points of the overlay that were used."""

    serial: int
    result: PlanResult
    obstacles_used: int


class PlanningThread(Thread, LoggingAspect):
    """Runs the A* requests of the navigator's ACT thread (continuous, one at a time).

    Args:
        name: The thread's name.
    """

    def __init__(self, name: str = "NavigatorPlanningThread") -> None:
        super().__init__(name)
        self.planner: GlobalPlanner | None = None
        self._cond = threading.Condition()
        self._request: PlanRequest | None = None
        self._answer: PlanAnswer | None = None
        self._serial = 0
        self._working = False

    def attach(self, planner: GlobalPlanner) -> None:
        """Hand over the planner (the navigator builds it in its ``init()``)."""
        with self._cond:
            self.planner = planner

    def request(
        self,
        start: Point,
        goal: Point,
        *,
        clear_overlay: bool = False,
        obstacles: FloatArray | None = None,
    ) -> int:
        """Ask for a path; returns the serial its answer will carry (supersedes older asks)."""
        with self._cond:
            self._serial += 1
            self._request = PlanRequest(self._serial, start, goal, clear_overlay, obstacles)
            self._answer = None
            self._cond.notify_all()
            return self._serial

    def drop_request(self) -> None:
        """Drop the pending request and any answer not picked up (``cancel()`` is the
        thread's own: stop it)."""
        with self._cond:
            self._serial += 1
            self._request = None
            self._answer = None

    def result(self, serial: int) -> PlanAnswer | None:
        """The answer to request ``serial`` once it is there (taken: returned only once)."""
        with self._cond:
            answer = self._answer
            if answer is None or answer.serial != serial:
                return None
            self._answer = None
            return answer

    def wait_idle(self, timeout: float) -> bool:
        """Wait until no request is pending or being planned (at most ``timeout`` seconds).

        For stepped simulations and tests: stepping on only after this makes the answer
        arrive in the next cycle, deterministically. Returns False on timeout.
        """
        with self._cond:
            return self._cond.wait_for(lambda: self._request is None and not self._working, timeout)

    def loop(self) -> None:
        with self._cond:
            if self._request is None:
                self._cond.wait(POLL_INTERVAL)
            req, self._request = self._request, None
            planner = self.planner
            if req is None or planner is None:
                return
            self._working = True
        try:
            self._plan(req, planner)
        finally:
            with self._cond:
                self._working = False
                self._cond.notify_all()

    def _plan(self, req: PlanRequest, planner: GlobalPlanner) -> None:
        used = 0
        if req.clear_overlay:
            planner.clear_overlay()
        if req.obstacles is not None:
            used = planner.add_obstacles(req.obstacles)
        try:
            result = planner.plan(req.start, req.goal)
        except Exception as e:  # noqa: BLE001 - a planner bug: logged, answered as a failed plan
            self.logger.log_error(self.name, f"planning failed: {type(e).__name__}: {e}")
            result = PlanResult(False, reason=f"planning failed: {type(e).__name__}")
        with self._cond:
            if req.serial == self._serial:  # not superseded meanwhile
                self._answer = PlanAnswer(req.serial, result, used)
                self._cond.notify_all()

    def prepare_finalize_user(self) -> bool:
        """Wake the thread from its wait so it stops at once."""
        with self._cond:
            self._cond.notify_all()
        return True

"""``SyncPoint``: a named point where threads wait for the threads that produce their input.

As in C++ Fawkes (``libs/syncpoint``, Till Hofmann): emitters register at a syncpoint and
``emit()`` it when their data is ready; watchers ``wait()`` for one emit (WAIT_FOR_ONE) or for
every registered emitter (WAIT_FOR_ALL). Identifiers are hierarchical paths (``/a/b``); every
syncpoint knows its parent (``/a``, then ``/``), an emitter of a child is an emitter of the
parent too, and each emit is passed on to the parents. Syncpoints are never created directly:
the :class:`~fawkes.core.SyncPointManager` hands them out.

Differences to C++ Fawkes, on purpose: WAIT_FOR_ALL counts the emits since the wait started
(not since the last completed round), and a timeout raises :class:`SyncPointTimeoutError`
naming the late emitters instead of only logging them.
"""

from __future__ import annotations

import enum
import threading
import time
from dataclasses import dataclass

from fawkes.errors import (
    SyncPointAlreadyRegisteredError,
    SyncPointInvalidIdentifierError,
    SyncPointMultipleWaitCallsError,
    SyncPointNotRegisteredError,
    SyncPointTimeoutError,
)

__all__ = [
    "WAIT_FOR_ALL",
    "WAIT_FOR_ONE",
    "SyncPoint",
    "SyncPointStatistics",
    "WakeupType",
    "validate_identifier",
]


class WakeupType(enum.Enum):
    """What a :meth:`SyncPoint.wait` waits for (C++ ``SyncPoint::WakeupType``)."""

    WAIT_FOR_ONE = "wait_for_one"
    """Return at the next emit by any emitter."""

    WAIT_FOR_ALL = "wait_for_all"
    """Return when every emitter registered at the start of the wait has emitted."""


WAIT_FOR_ONE = WakeupType.WAIT_FOR_ONE
WAIT_FOR_ALL = WakeupType.WAIT_FOR_ALL


def validate_identifier(identifier: str) -> str:
    """Return ``identifier`` if it is a valid syncpoint identifier.

    Valid: a non-empty path that starts with ``/`` and does not end with ``/`` (except the
    root ``/`` itself) and has no empty element (``//``).

    Raises:
        SyncPointInvalidIdentifierError: If it is not.
    """
    if not isinstance(identifier, str):
        raise SyncPointInvalidIdentifierError(
            f"syncpoint identifier must be a str, not {type(identifier).__name__}",
            syncpoint=repr(identifier),
        )
    problem = None
    if not identifier:
        problem = "is empty"
    elif not identifier.startswith("/"):
        problem = "does not start with '/'"
    elif identifier != "/" and identifier.endswith("/"):
        problem = "ends with '/'"
    elif "//" in identifier:
        problem = "has an empty path element ('//')"
    if problem is not None:
        raise SyncPointInvalidIdentifierError(
            f"invalid syncpoint identifier {identifier!r}: {problem}", syncpoint=identifier
        )
    return identifier


@dataclass(frozen=True, slots=True)
class SyncPointStatistics:
    """A snapshot of a syncpoint's use; times in seconds (``time.perf_counter``).

    Attributes:
        identifier: The syncpoint's identifier.
        emits: Emits received (direct ones and those passed on from children).
        waits: Completed ``wait()`` calls (timeouts included).
        timeouts: ``wait()`` calls that timed out.
        last_wait_time: Duration of the last wait; 0.0 before the first.
        mean_wait_time: Mean duration of a wait; 0.0 before the first.
        max_wait_time: Longest wait; 0.0 before the first.
    """

    identifier: str
    emits: int
    waits: int
    timeouts: int
    last_wait_time: float
    mean_wait_time: float
    max_wait_time: float


class _Waiter:
    """One running ``wait()``: what it still waits for."""

    __slots__ = ("emit_count", "outstanding", "type")

    def __init__(self, type: WakeupType, emit_count: int, outstanding: set[str]) -> None:
        self.type = type
        self.emit_count = emit_count  # the syncpoint's emit count when the wait started
        self.outstanding = outstanding  # WAIT_FOR_ALL: emitters that have not emitted yet


class SyncPoint:
    """A hierarchical synchronisation point; get one from the SyncPointManager.

    A component (usually a thread name) must hold the syncpoint (``get_syncpoint``) — or one
    of its children — to register as emitter, emit or wait.

    Class attributes ``SyncPoint.WAIT_FOR_ONE`` / ``SyncPoint.WAIT_FOR_ALL`` are the
    :class:`WakeupType` values (also module constants).
    """

    WAIT_FOR_ONE = WakeupType.WAIT_FOR_ONE
    WAIT_FOR_ALL = WakeupType.WAIT_FOR_ALL

    def __init__(self, identifier: str, parent: SyncPoint | None = None) -> None:
        self._identifier = validate_identifier(identifier)
        self._parent = parent
        # Serialises (un)registrations along the whole tree, so the counts of the parents stay
        # consistent with the children; shared by every syncpoint of one tree.
        self._tree_lock: threading.Lock = parent._tree_lock if parent else threading.Lock()
        self._cond = threading.Condition(threading.Lock())
        # component -> number of registrations: direct, plus one per registering child
        self._emitters: dict[str, int] = {}
        self._direct_emitters: set[str] = set()
        # component -> number of holds: direct, plus one per held child
        self._watchers: dict[str, int] = {}
        self._holders: set[str] = set()  # components that got this syncpoint directly
        self._waiting: dict[str, _Waiter] = {}
        self._emit_count = 0
        self._waits = 0
        self._timeouts = 0
        self._last_wait = 0.0
        self._total_wait = 0.0
        self._max_wait = 0.0

    def __repr__(self) -> str:
        return f"<SyncPoint {self._identifier!r}>"

    # ------------------------------------------------------------------ queries

    def get_identifier(self) -> str:
        """The identifier, e.g. ``/sensors/laser``."""
        return self._identifier

    @property
    def identifier(self) -> str:
        """The identifier (same as :meth:`get_identifier`)."""
        return self._identifier

    @property
    def parent(self) -> SyncPoint | None:
        """The parent syncpoint (``/a`` for ``/a/b``); None for the root ``/``."""
        return self._parent

    def get_watchers(self) -> frozenset[str]:
        """The components holding this syncpoint or one of its children."""
        with self._cond:
            return frozenset(self._watchers)

    def get_emitters(self) -> frozenset[str]:
        """The registered emitters, those of the children included."""
        with self._cond:
            return frozenset(self._emitters)

    def is_emitter(self, component: str) -> bool:
        """True if ``component`` is an emitter here (directly or through a child)."""
        with self._cond:
            return component in self._emitters

    def is_watcher(self, component: str) -> bool:
        """True if ``component`` holds this syncpoint or one of its children."""
        with self._cond:
            return component in self._watchers

    def is_waiting(self, component: str) -> bool:
        """True while ``component`` is inside :meth:`wait` on this syncpoint."""
        with self._cond:
            return component in self._waiting

    def statistics(self) -> SyncPointStatistics:
        """A snapshot of the emit and wait statistics."""
        with self._cond:
            return SyncPointStatistics(
                identifier=self._identifier,
                emits=self._emit_count,
                waits=self._waits,
                timeouts=self._timeouts,
                last_wait_time=self._last_wait,
                mean_wait_time=self._total_wait / self._waits if self._waits else 0.0,
                max_wait_time=self._max_wait,
            )

    # ------------------------------------------------------------------ emitters

    def register_emitter(self, component: str) -> None:
        """Register ``component`` as an emitter here (and so at every parent).

        Raises:
            SyncPointNotRegisteredError: If ``component`` does not hold this syncpoint.
            SyncPointAlreadyRegisteredError: If it is registered here already.
        """
        with self._tree_lock:
            with self._cond:
                self._require_watcher(component, "register as emitter")
                if component in self._direct_emitters:
                    raise SyncPointAlreadyRegisteredError(
                        f"component {component!r} is already an emitter of syncpoint "
                        f"{self._identifier!r}",
                        syncpoint=self._identifier,
                        component=component,
                    )
                self._direct_emitters.add(component)
                self._emitters[component] = self._emitters.get(component, 0) + 1
            if self._parent is not None:
                self._parent._add_emitter(component)

    def unregister_emitter(self, component: str) -> None:
        """Unregister ``component`` as emitter here (and at the parents).

        Running WAIT_FOR_ALL waits stop waiting for it (and return if it was the last one).

        Raises:
            SyncPointNotRegisteredError: If ``component`` is not registered here directly.
        """
        with self._tree_lock:
            with self._cond:
                if component not in self._direct_emitters:
                    raise SyncPointNotRegisteredError(
                        f"component {component!r} cannot unregister from syncpoint "
                        f"{self._identifier!r}: it is not a registered emitter",
                        syncpoint=self._identifier,
                        component=component,
                    )
                self._direct_emitters.discard(component)
                self._remove_emitter_locked(component)
            if self._parent is not None:
                self._parent._drop_emitter(component)

    def _add_emitter(self, component: str) -> None:
        """A child registered ``component``: count it here and at the parents."""
        sp: SyncPoint | None = self
        while sp is not None:
            with sp._cond:
                sp._emitters[component] = sp._emitters.get(component, 0) + 1
            sp = sp._parent

    def _drop_emitter(self, component: str) -> None:
        """A child unregistered ``component``: uncount it here and at the parents."""
        sp: SyncPoint | None = self
        while sp is not None:
            with sp._cond:
                sp._remove_emitter_locked(component)
            sp = sp._parent

    def _remove_emitter_locked(self, component: str) -> None:
        n = self._emitters.get(component, 0) - 1
        if n > 0:
            self._emitters[component] = n
            return
        self._emitters.pop(component, None)
        released = False
        for waiter in self._waiting.values():
            if component in waiter.outstanding:
                waiter.outstanding.discard(component)
                released = released or not waiter.outstanding
        if released:
            self._cond.notify_all()

    # ------------------------------------------------------------------ emit and wait

    def emit(self, component: str) -> None:
        """Emit the syncpoint: wake WAIT_FOR_ONE waiters, tick off ``component`` for
        WAIT_FOR_ALL waiters; the emit is passed on to every parent.

        Raises:
            SyncPointNotRegisteredError: If ``component`` is no emitter here (neither directly
                nor through a child).
        """
        with self._cond:
            if component not in self._emitters:
                raise SyncPointNotRegisteredError(
                    f"component {component!r} emitted syncpoint {self._identifier!r} "
                    "without being a registered emitter",
                    syncpoint=self._identifier,
                    component=component,
                )
            self._emit_locked(component)
        sp = self._parent
        while sp is not None:
            with sp._cond:
                sp._emit_locked(component)
            sp = sp._parent

    def _emit_locked(self, component: str) -> None:
        self._emit_count += 1
        if self._waiting:
            for waiter in self._waiting.values():
                waiter.outstanding.discard(component)
            self._cond.notify_all()

    def wait(
        self,
        component: str,
        type: WakeupType = WakeupType.WAIT_FOR_ONE,
        timeout: float | None = None,
    ) -> None:
        """Block until the syncpoint is emitted.

        Args:
            component: The waiting component; it must hold this syncpoint (or a child).
            type: WAIT_FOR_ONE (default, as in C++ Fawkes): return at the next emit by any
                emitter. WAIT_FOR_ALL: return once every emitter registered when the wait
                started has emitted since then (at once if there are none; an emitter that
                unregisters meanwhile is no longer waited for).
            timeout: Seconds to wait at most; None waits forever.

        Raises:
            SyncPointTimeoutError: The timeout passed first; the waiter is released and
                ``late_emitters`` names the emitters that had not emitted (for WAIT_FOR_ONE:
                every registered emitter), sorted.
            SyncPointMultipleWaitCallsError: ``component`` is already waiting here.
            SyncPointNotRegisteredError: ``component`` does not hold this syncpoint.
        """
        if not isinstance(type, WakeupType):
            raise TypeError(f"wait type must be a WakeupType, not {type!r}")
        start = time.perf_counter()
        deadline = None if timeout is None else time.monotonic() + timeout
        cond = self._cond
        with cond:
            self._require_watcher(component, "wait")
            if component in self._waiting:
                raise SyncPointMultipleWaitCallsError(
                    f"component {component!r} is already waiting on syncpoint {self._identifier!r}",
                    syncpoint=self._identifier,
                    component=component,
                )
            if type is WakeupType.WAIT_FOR_ALL and not self._emitters:
                self._record_wait(time.perf_counter() - start, timed_out=False)
                return
            waiter = _Waiter(type, self._emit_count, set(self._emitters))
            self._waiting[component] = waiter
            try:
                while not self._satisfied(waiter):
                    if deadline is None:
                        cond.wait()
                        continue
                    remaining = deadline - time.monotonic()
                    if remaining <= 0 or not cond.wait(remaining):
                        if self._satisfied(waiter):
                            break
                        late = sorted(
                            waiter.outstanding
                            if type is WakeupType.WAIT_FOR_ALL
                            else self._emitters
                        )
                        self._record_wait(time.perf_counter() - start, timed_out=True)
                        raise SyncPointTimeoutError(
                            f"component {component!r} timed out after {timeout} s waiting "
                            f"for syncpoint {self._identifier!r} ({type.name}); late "
                            f"emitters: {', '.join(late) if late else 'none'}",
                            syncpoint=self._identifier,
                            component=component,
                            late_emitters=late,
                        )
            finally:
                del self._waiting[component]
            self._record_wait(time.perf_counter() - start, timed_out=False)

    def wait_for_one(self, component: str, timeout: float | None = None) -> None:
        """``wait(component, WAIT_FOR_ONE, timeout)``."""
        self.wait(component, WakeupType.WAIT_FOR_ONE, timeout)

    def wait_for_all(self, component: str, timeout: float | None = None) -> None:
        """``wait(component, WAIT_FOR_ALL, timeout)``."""
        self.wait(component, WakeupType.WAIT_FOR_ALL, timeout)

    def _satisfied(self, waiter: _Waiter) -> bool:
        if waiter.type is WakeupType.WAIT_FOR_ONE:
            return self._emit_count != waiter.emit_count
        return not waiter.outstanding

    def _record_wait(self, elapsed: float, *, timed_out: bool) -> None:
        self._waits += 1
        if timed_out:
            self._timeouts += 1
        self._last_wait = elapsed
        self._total_wait += elapsed
        if elapsed > self._max_wait:
            self._max_wait = elapsed

    def _require_watcher(self, component: str, what: str) -> None:
        if component not in self._watchers:
            raise SyncPointNotRegisteredError(
                f"component {component!r} cannot {what} at syncpoint {self._identifier!r}: "
                "it does not hold it (get it from the SyncPointManager first)",
                syncpoint=self._identifier,
                component=component,
            )

    # ------------------------------------------------------------------ for the manager

    def _add_watcher(self, component: str) -> None:
        with self._cond:
            self._watchers[component] = self._watchers.get(component, 0) + 1

    def _drop_watcher(self, component: str) -> None:
        with self._cond:
            n = self._watchers.get(component, 0) - 1
            if n > 0:
                self._watchers[component] = n
            else:
                self._watchers.pop(component, None)

"""``Thread``: a named fawkes thread, its operation mode and its loop statistics.

A fawkes thread (C++ ``fawkes::Thread``) is an object with a life cycle: the thread manager
runs ``init()``, then ``start()`` spawns a Python thread that runs ``once()`` and ``loop()``,
and after ``stop()`` and ``join()`` the manager runs ``finalize()``. In ``CONTINUOUS`` mode the
thread loops on its own; in ``WAIT_FOR_WAKEUP`` mode every loop waits for a ``wakeup()`` (the
main loop wakes BlockedTimingAspect threads once per iteration at their hook).

Where a thread is in that life cycle is one :class:`ThreadState` (new, sleeping, busy,
stopping, stopped), never a set of flags that could contradict each other; the transitions
are listed there.

The wake-up hand-off is on the main loop's critical path, so it is built from the cheapest
primitives CPython has: a ``threading.Lock`` used as a binary semaphore that the thread
sleeps on, and a small lock guarding the state and the queue of pending wake-ups. Whoever
takes a thread out of ``SLEEPING`` releases the semaphore, exactly once; the thread goes to
sleep right after the done callbacks of its loop (which may wake the next hook), so a waker
hands the interpreter lock over instead of competing for it.

Failures (SPEC §6, §24): an exception escaping ``loop()`` is logged and counted and the thread
goes on; the same failure again and again is logged once with its traceback and then as a
count at most every :data:`FAILURE_LOG_INTERVAL` seconds. ``SystemExit`` or
``KeyboardInterrupt`` raised by ``once()`` or ``loop()`` is a failure of the thread: it is
logged and counted, the thread stops cleanly (pending wake-ups are answered, it is no longer
busy) and :meth:`Thread.failure` says why.
"""

from __future__ import annotations

import enum
import logging
import math
import os
import select
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import partial

from fawkes._context import _local as _context_local
from fawkes._context import acting_as
from fawkes._logroute import hand_down
from fawkes.core.opmode import OpMode
from fawkes.errors import ThreadError

__all__ = [
    "FAILURE_LOG_INTERVAL",
    "DoneCallback",
    "Thread",
    "ThreadState",
    "ThreadStatistics",
    "WakeChannel",
]

_log = logging.getLogger("fawkes.thread")
_perf_counter = time.perf_counter
_select = select.select

#: Descriptors from this number on cannot be given to ``select()`` (FD_SETSIZE).
_SELECT_LIMIT = 1024

#: Repeats of the same failure of one thread are summed up at most once in this many seconds.
FAILURE_LOG_INTERVAL = 5.0

DoneCallback = Callable[["Thread"], None]
"""Called (in the fawkes thread) with the thread after the loop a wake-up triggered."""


class ThreadState(enum.Enum):
    """Where a :class:`Thread` is in its life cycle; exactly one state holds at any time.

    The states replace the flags ``started``/``stop_requested``/``sleeping``/``in_loop`` of
    earlier versions, whose combinations could contradict each other. Transitions (all under
    the thread's state lock; "pending" is the queue of counted wake-ups):

    ============  =====================================================  ============
    from          event                                                  to
    ============  =====================================================  ============
    NEW           ``start()``, WAIT_FOR_WAKEUP, nothing pending          SLEEPING
    NEW           ``start()``, CONTINUOUS, or wake-ups pending           BUSY
    NEW           ``cancel()`` (pending wake-ups are called back)        STOPPED
    SLEEPING      a wake-up (the waker releases the thread)              BUSY
    SLEEPING      ``cancel()`` or a failure (the thread is released)     STOPPED
    BUSY          its loop ended and nothing is pending                  SLEEPING
    BUSY          ``cancel()`` or a failure                              STOPPING
    STOPPING      its loop ended (the thread exits)                      STOPPED
    any           the Python thread ends                                 STOPPED
    ============  =====================================================  ============

    ``NEW`` also covers a thread driven only by ``run_inline()``, which is never started.
    """

    #: Constructed, ``start()`` not called; wake-ups are queued and run after ``start()``.
    NEW = "new"
    #: Started and idle: no loop runs or is pending; blocked until the next wake-up.
    SLEEPING = "sleeping"
    #: A loop runs or is pending; a running CONTINUOUS thread is BUSY for its whole run.
    BUSY = "busy"
    #: Stop requested while busy: the running loop finishes, no other loop runs.
    STOPPING = "stopping"
    #: Stop requested while idle, or the thread ended: it never runs a loop again.
    STOPPED = "stopped"


_NEW = ThreadState.NEW
_SLEEPING = ThreadState.SLEEPING
_BUSY = ThreadState.BUSY
_STOPPING = ThreadState.STOPPING
_STOPPED = ThreadState.STOPPED


@dataclass(frozen=True, slots=True)
class ThreadStatistics:
    """A snapshot of a thread's loop statistics; times are seconds (``time.perf_counter``).

    Attributes:
        name: The thread's name.
        loops: How many times ``loop()`` ran (also those that raised).
        exceptions: How many exceptions escaped ``once()`` and ``loop()``.
        last_loop_time: Duration of the last ``loop()``; 0.0 before the first.
        mean_loop_time: Mean duration of ``loop()``; 0.0 before the first.
        max_loop_time: Longest ``loop()``; 0.0 before the first.
        failed: Why the thread stopped on a failure (``SystemExit``/``KeyboardInterrupt`` in
            ``once()`` or ``loop()``), or None.
        overruns: How many ``loop()`` calls took longer than the loop budget
            (:meth:`Thread.set_loop_budget`; the main loop's ``max_thread_time``), measured
            like ``max_loop_time``.
    """

    name: str
    loops: int
    exceptions: int
    last_loop_time: float
    mean_loop_time: float
    max_loop_time: float
    failed: str | None = None
    overruns: int = 0


class _FailureLog:
    """Rate limit of one thread's failure messages (identical repeats become a count).

    Two failures are identical if they are of the same type with the same message, raised
    from the same method. The first is logged with its traceback; repeats within
    :data:`FAILURE_LOG_INTERVAL` seconds are only counted, and the count is logged with the
    next repeat after the interval, or when another failure comes, or when the thread ends.
    """

    __slots__ = ("count", "key", "last", "text")

    def __init__(self) -> None:
        self.key: tuple[str, str, str] | None = None
        self.text = ""
        self.count = 0
        self.last = 0.0

    def failed(self, thread: str, where: str, exc: BaseException) -> None:
        key = (where, type(exc).__qualname__, str(exc))
        now = _perf_counter()
        if key == self.key:
            self.count += 1
            if now - self.last >= FAILURE_LOG_INTERVAL:
                self.flush(thread)
            return
        self.flush(thread)
        self.key = key
        self.text = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        self.last = now
        _log.error(
            "exception in %s of thread %r (repeats are counted, logged every %.0f s)",
            where,
            thread,
            FAILURE_LOG_INTERVAL,
            exc_info=exc,
        )

    def flush(self, thread: str) -> None:
        """Log the count of repeats not logged yet, if any."""
        if self.count and self.key is not None:
            _log.error(
                "exception in %s of thread %r repeated %d more times in %.1f s: %s",
                self.key[0],
                thread,
                self.count,
                _perf_counter() - self.last,
                self.text,
            )
            self.count = 0
        self.last = _perf_counter()


def _no_channel() -> None:
    """The wake-up channel of a thread that has none (not started, or CONTINUOUS)."""
    raise ThreadError("internal: this thread has no wake-up channel")


def _no_close() -> None:
    """Closing the channel of a thread that has none: nothing to do."""


class WakeChannel:
    """A binary semaphore for one sleeping thread, whose signal and wait release the GIL.

    An ``eventfd`` (Linux) or a pipe: its write and read release the interpreter lock for the
    system call, so the woken thread can take the GIL while its waker is still in the kernel.
    Measured between two Python threads, a round trip costs half the time and CPU of a
    ``threading.Lock`` hand-off (a Lock release wakes the other thread while holding the GIL,
    so it mostly wakes only to wait for the GIL). If no file descriptor is left, a Lock is
    used. Each :meth:`signal` must be consumed by exactly one :meth:`sleep` or :meth:`wait`
    (the callers' protocol guarantees that); :meth:`close` releases the descriptors.

    Attributes:
        signal: Wake the sleeper (or let its next sleep return at once).
        sleep: Block until signalled.
    """

    __slots__ = ("_close", "_fd", "_lock", "_poll", "_rlist", "signal", "sleep")

    def __init__(self) -> None:
        self._lock: threading.Lock | None = None
        self._rlist: list[int] = []  # [fd] for select() in wait(), if select() can take it
        self._poll: select.poll | None = None  # for a descriptor select() cannot take
        try:
            if sys.platform == "linux":
                fd = os.eventfd(0)  # close-on-exec
                self.signal: Callable[[], object] = partial(os.eventfd_write, fd, 1)
                self.sleep: Callable[[], object] = partial(os.eventfd_read, fd)
                self._fd = fd
                self._close: tuple[int, ...] = (fd,)
                if fd < _SELECT_LIMIT:
                    self._rlist = [fd]
                return
            r, w = os.pipe()
        except OSError:
            lock = self._lock = threading.Lock()
            lock.acquire()
            self.signal, self.sleep = lock.release, lock.acquire
            self._fd, self._close = -1, ()
            return
        self.signal = partial(os.write, w, b"\0")
        self.sleep = partial(os.read, r, 1)
        self._fd, self._close = r, (r, w)
        if r < _SELECT_LIMIT:
            self._rlist = [r]

    def wait(self, timeout: float) -> bool:
        """Block until signalled or ``timeout`` seconds passed; True if signalled."""
        if timeout < 0.0:
            timeout = 0.0
        # select(), not poll(): poll() rounds its timeout up to whole milliseconds, which
        # made a padded 100 Hz loop wake up to 1 ms late. poll() only for a descriptor
        # beyond select()'s FD_SETSIZE.
        rlist = self._rlist
        if rlist:
            if not _select(rlist, (), (), timeout)[0]:
                return False
        elif self._lock is not None:
            return self._lock.acquire(timeout=timeout)
        else:
            poll = self._poll
            if poll is None:
                poll = self._poll = select.poll()
                poll.register(self._fd, select.POLLIN)
            if not poll.poll(timeout * 1000.0):
                return False
        self.sleep()
        return True

    def close(self) -> None:
        """Close the descriptors (idempotent); no signal may follow."""
        fds, self._close = self._close, ()
        for fd in fds:
            os.close(fd)


class _ThreadCore:
    """What a :class:`Thread` shares with its wakers, and its loop statistics.

    Kept in one object of this one class with slots, not on the thread itself: the hot paths
    (a wake-up, a loop's bookkeeping) run the same code for threads of every user class, and
    an attribute of the thread would be looked up in each instance's dictionary (the aspects
    fill it) by code that sees many classes, which the interpreter cannot specialise. A slot
    of one fixed class is one indexed load. Everything but ``asleep`` is written under
    ``state``; ``st`` is read without it where an old value cannot mislead (the woken thread
    after its sleep: only a stop changes it then).

    Attributes:
        state: The state lock.
        st: The :class:`ThreadState`.
        pending: The queue of counted wake-ups while the thread is not SLEEPING: one list
            of done callbacks each.
        woken: The done callbacks of the wake-up that took the thread out of SLEEPING (set
            by the waker before its signal, taken by the thread after its sleep; a tuple,
            never changed, so one can be shared by the threads a hook wakes).
        asleep: True from entering SLEEPING until the thread's one sleep for it returned
            (touched only by the running thread).
        idle_waiters: How many callers wait on the idle condition.
        wake: What a waker calls to release the thread from SLEEPING (``_wake_signal``).
        inline_ready: ``run_inline()`` ran ``once()`` and no stop was requested since: the
            inline executor's one check per thread.
        loops, exceptions, last_time, total_time, max_time, overruns: The statistics.
        budget: The loop budget (:meth:`Thread.set_loop_budget`; ``inf``: none).
    """

    __slots__ = (
        "asleep",
        "budget",
        "exceptions",
        "idle_waiters",
        "inline_ready",
        "last_time",
        "loops",
        "max_time",
        "overruns",
        "pending",
        "st",
        "state",
        "total_time",
        "wake",
        "woken",
    )

    def __init__(self) -> None:
        self.state = threading.Lock()
        self.st = _NEW
        self.pending: deque[list[DoneCallback]] = deque()
        self.asleep = False
        self.idle_waiters = 0
        self.wake: Callable[[], object] = _no_channel
        self.woken: tuple[DoneCallback, ...] = ()
        self.inline_ready = False
        self.loops = 0
        self.exceptions = 0
        self.last_time = 0.0
        self.total_time = 0.0
        self.max_time = 0.0
        self.budget = math.inf
        self.overruns = 0


class Thread:
    """A named fawkes thread; subclass it (together with aspects) and override the life cycle.

    Life cycle, in order (each hook is a method to override; all default to doing nothing):

    1. ``init()`` — by the thread manager, in the manager's Python thread, after the
       framework initialised all aspects and before ``start()``.
    2. ``once()`` — in the thread, once, before the first ``loop()``.
    3. ``loop()`` — in the thread, repeatedly (CONTINUOUS) or once per wake-up
       (WAIT_FOR_WAKEUP).
    4. ``prepare_finalize_user()`` — by the thread manager before an unload; False vetoes it.
    5. ``finalize()`` — by the thread manager after ``stop()`` and ``join()``, so never while
       ``loop()`` runs; then the framework finalises the aspects.

    ``Thread.__init__`` calls ``super().__init__()`` without arguments, so aspect mixins
    later in the bases may have an ``__init__`` of their own (without parameters).

    Args:
        name: The thread's name, unique within one Application (the thread manager checks);
            default: the class name.
        opmode: The operation mode; None (default) lets the aspects decide, see
            :meth:`_default_opmode`.

    Attributes:
        name: The thread's name.
    """

    name: str

    def __init__(self, name: str | None = None, opmode: OpMode | None = None) -> None:
        super().__init__()
        if name is not None and not isinstance(name, str):
            raise TypeError(f"thread name must be a str, not {type(name).__name__}")
        if opmode is not None and not isinstance(opmode, OpMode):
            raise TypeError(f"opmode must be an OpMode or None, not {opmode!r}")
        self.name = name if name is not None else type(self).__name__
        self.__opmode: OpMode | None = opmode
        self.__resolved: OpMode | None = None
        self.__coalesce = False
        # State shared with the running thread (guarded by the state lock ``__c.state``) and
        # the statistics: one _ThreadCore, see there.
        c = self.__c = _ThreadCore()
        self.__idle = threading.Condition(c.state)
        # The wake-up channel of a started WAIT_FOR_WAKEUP thread (made by start()): the
        # thread blocks in __sleep() once per SLEEPING it entered, and whoever takes it out
        # of SLEEPING calls __signal() exactly once (``__c.wake``: __signal for a loop, see
        # _wake_signal). ``__c.asleep`` (touched only by the running thread) is True from
        # entering SLEEPING until that one __sleep() returned.
        self.__signal: Callable[[], object] = _no_channel
        self.__sleep: Callable[[], object] = _no_channel
        self.__close_channel: Callable[[], None] = _no_close
        self.__py_thread: threading.Thread | None = None  # set by start(): started() is True
        self.__inline_once_done = False  # run_inline() ran once() (not a life-cycle state)
        self.__failure: str | None = None
        self.__failure_log = _FailureLog()

    def __repr__(self) -> str:
        mode = self.__resolved or self.__opmode
        state = self.__c.st.value
        return f"<{type(self).__name__} {self.name!r} {mode.name if mode else 'auto'} {state}>"

    # ------------------------------------------------------------------ life cycle hooks

    def init(self) -> None:
        """Set the thread up; override it.

        Runs once, called by the thread manager in its own Python thread after every aspect of
        this thread was initialised (``self.blackboard``, ``self.config``, ... are usable) and
        before ``start()``. Open interfaces, read the configuration and allocate resources
        here. Raising makes the thread fail to initialise: it never starts, and its aspects are
        finalised again.
        """

    def once(self) -> None:
        """Do the one-time work of the running thread; override it.

        Runs in the thread, once, right before the first ``loop()`` (for WAIT_FOR_WAKEUP at the
        first wake-up). Put here what must happen in the thread itself but only once. An
        exception is logged and counted, and the first ``loop()`` runs anyway.
        """

    def loop(self) -> None:
        """Do one cycle of the thread's work; override it.

        Runs in the thread: for CONTINUOUS again and again until the thread is stopped (a
        CONTINUOUS thread must block or sleep in ``loop()`` to not spin; one that does not override
        ``loop()`` sleeps until it is stopped), for WAIT_FOR_WAKEUP
        once per wake-up (for BlockedTimingAspect once per main loop iteration at its hook).
        Read inputs, compute, write outputs here, and return quickly. An exception is logged
        with traceback and counted; the thread goes on with its next loop.
        """

    def prepare_finalize_user(self) -> bool:
        """Agree to be finalised, or veto it; override it.

        Called by the thread manager before the thread is stopped for an unload, while the
        thread still runs. Return False to veto the unload (e.g. while a motion must be
        completed); the default agrees (True). Do not release resources here.
        """
        return True

    def finalize(self) -> None:
        """Tear the thread down; override it.

        Runs once, called by the thread manager after the thread was stopped and joined (so
        never while ``loop()`` runs) and before the aspects are finalised (their resources are
        still usable). Close interfaces and release what ``init()`` acquired here.
        """

    def _default_opmode(self) -> OpMode:
        """The opmode used when none was given: what the aspects ask for, else CONTINUOUS.

        An aspect asks by defining ``_aspect_opmode(self) -> OpMode | None`` (the first one in
        the bases wins): BlockedTimingAspect, MainLoopAspect and a CYCLIC VisionAspect give
        WAIT_FOR_WAKEUP. The aspect classes come after ``Thread`` in the bases, so they cannot
        override this method itself.
        """
        ask: Callable[[], OpMode | None] | None = getattr(self, "_aspect_opmode", None)
        mode = ask() if ask is not None else None
        return mode if mode is not None else OpMode.CONTINUOUS

    # ------------------------------------------------------------------ for the thread manager

    def _run_init(self) -> None:
        """Run ``init()`` in the caller's Python thread, acting as this fawkes thread."""
        with acting_as(self.name):
            self.init()

    def _run_prepare_finalize(self) -> bool:
        """Run ``prepare_finalize_user()`` acting as this fawkes thread; return its answer."""
        with acting_as(self.name):
            return bool(self.prepare_finalize_user())

    def _run_finalize(self) -> None:
        """Run ``finalize()`` in the caller's Python thread, acting as this fawkes thread."""
        with acting_as(self.name):
            self.finalize()

    # ------------------------------------------------------------------ opmode

    @property
    def opmode(self) -> OpMode | None:
        """The opmode: as given (None = decided by the aspects) until ``start()`` resolves it.

        Settable before ``start()`` (``ThreadError`` afterwards).
        """
        return self.__resolved if self.__resolved is not None else self.__opmode

    @opmode.setter
    def opmode(self, value: OpMode | None) -> None:
        if value is not None and not isinstance(value, OpMode):
            raise TypeError(f"opmode must be an OpMode or None, not {value!r}")
        if self.__py_thread is not None:
            raise ThreadError(
                f"cannot change the opmode of thread {self.name!r} after start()",
                thread=self.name,
            )
        self.__opmode = value

    def resolved_opmode(self) -> OpMode:
        """The opmode the thread runs (or will run) with: the given one, else the default."""
        if self.__resolved is not None:
            return self.__resolved
        return self.__opmode if self.__opmode is not None else self._default_opmode()

    def set_coalesce_wakeups(self, coalesce: bool = True) -> None:
        """With True, wake-ups pending while the thread is busy collapse into one loop."""
        with self.__c.state:
            self.__coalesce = bool(coalesce)

    @property
    def coalesce_wakeups(self) -> bool:
        """Whether pending wake-ups collapse into one loop."""
        return self.__coalesce

    def _wake_signal(self, signal: Callable[[], object]) -> Callable[[], object]:
        """The call that releases this sleeping thread for one loop; ``signal`` by default.

        ``start()`` asks once (holding the thread's state lock: only build the callable here).
        The result is called by the waker (in the waker's Python thread) each time a
        wake-up takes the thread out of ``SLEEPING``, and must call ``signal`` exactly once. A
        subclass may wrap it to start work elsewhere at that moment: an isolated plugin's
        proxy sends the wake-up to its worker process first, so the worker runs while this
        thread is still being scheduled. A stop request releases the thread with ``signal``
        itself, never with this.
        """
        return signal

    # ------------------------------------------------------------------ control

    def start(self) -> None:
        """Start the thread: a daemon Python thread named after this one runs the loop.

        The opmode is resolved now. The Python thread carries the attribute
        ``fawkes_thread_name``, so ``fawkes._context`` knows which fawkes thread runs there.

        Raises:
            ThreadError: If the thread was started before, or ``Thread.__init__`` never ran.
        """
        if "_Thread__c" not in self.__dict__:
            raise ThreadError(
                f"{type(self).__name__}.__init__ did not call Thread.__init__",
                thread=getattr(self, "name", None),
            )
        with self.__c.state:
            if self.__py_thread is not None:
                raise ThreadError(f"thread {self.name!r} was started already", thread=self.name)
            py = threading.Thread(target=self.__run, name=self.name, daemon=True)
            py.fawkes_thread_name = self.name  # type: ignore[attr-defined]
            self.__py_thread = py
            self.__resolved = self.resolved_opmode()
            continuous = self.__resolved is OpMode.CONTINUOUS
            if not continuous:
                channel = WakeChannel()
                self.__signal, self.__sleep = channel.signal, channel.sleep
                self.__c.wake = self._wake_signal(channel.signal)
                self.__close_channel = channel.close
            if self.__c.st is _NEW:  # (a thread cancelled before start() ends at once)
                self.__c.st = _BUSY if continuous or self.__c.pending else _SLEEPING
                self.__c.asleep = self.__c.st is _SLEEPING
        hand_down(py, self)  # logs for the application that added this thread
        try:
            py.start()
        except BaseException:
            self.__close_channel()
            raise

    def wakeup(self, done: DoneCallback | None = None) -> bool:
        """Request one more loop of a WAIT_FOR_WAKEUP thread.

        Wake-ups are counted: each adds one pending loop, unless coalescing is on
        (:meth:`set_coalesce_wakeups`), where all pending wake-ups give one loop. Wake-ups
        before ``start()`` are kept and run after it.

        Args:
            done: Called in the thread with this thread as argument after the loop this
                wake-up triggered finished (also when ``loop()`` raised). With coalescing, all
                callbacks of the collapsed wake-ups run after that one loop. If the thread
                stops before that loop ran, the callback is called as the thread exits (the
                loop never runs), so nobody waits forever.

        Returns:
            True if the wake-up was taken; False if ignored because the thread is CONTINUOUS
            or stopping — then ``done`` is never called.
        """
        mode = self.__resolved
        if mode is None:
            mode = self.resolved_opmode()
        if mode is OpMode.CONTINUOUS:
            return False
        with self.__c.state:
            st = self.__c.st
            if st is _STOPPING or st is _STOPPED:
                return False
            c = self.__c
            pending = c.pending
            if st is _SLEEPING:  # (nothing is pending)
                c.woken = (done,) if done is not None else ()
                c.st = _BUSY
                c.wake()  # we took it out of SLEEPING: the one signal it is owed
            elif self.__coalesce and pending:
                if done is not None:
                    pending[-1].append(done)
            else:
                pending.append([done] if done is not None else [])
            return True

    def wakeup_if_idle(self, done: DoneCallback | None = None) -> bool:
        """Like :meth:`wakeup`, but only if the thread is not :meth:`busy` (atomically).

        This is the main loop executor's call: a thread still busy from the last wake-up is
        skipped, not queued. Returns True if the thread was woken (``done`` will be called).
        Only a ``SLEEPING`` thread is woken: not one that is not started yet (initialised
        while the loop runs; it joins once started), a CONTINUOUS one (always ``BUSY``) or a
        stopping one.
        """
        c = self.__c
        state = c.state
        state.acquire()  # explicit acquire/release: half the cost of ``with`` on this path
        if c.st is not _SLEEPING:
            state.release()
            return False
        c.st = _BUSY
        c.woken = (done,) if done is not None else ()
        wake = c.wake  # (an attribute load specialises; a method-call form on it cannot)
        state.release()
        # Out of SLEEPING only through us, so we owe the thread exactly this one signal; last,
        # so that the woken thread does not find the state lock held by us.
        wake()
        return True

    @staticmethod
    def _wakeup_idle_threads(
        threads: tuple[Thread, ...], done: DoneCallback
    ) -> list[Thread] | None:
        """:meth:`wakeup_if_idle` with ``done`` for each of ``threads``, in order.

        The threaded executor's call for the threads of one hook: the steps of
        :meth:`wakeup_if_idle` written out in one loop (it runs for every thread in every
        iteration). Returns the threads that were not woken (not ``SLEEPING``), in order, or
        None if every one was woken (the usual case).
        """
        skipped: list[Thread] | None = None
        woken = (done,)  # (shared: never changed, see _ThreadCore.woken)
        for t in threads:
            c = t.__c
            state = c.state
            state.acquire()
            if c.st is not _SLEEPING:
                state.release()
                skipped = [t] if skipped is None else [*skipped, t]
                continue
            c.st = _BUSY
            c.woken = woken
            wake = c.wake
            state.release()
            wake()  # (out of SLEEPING only through us: the one signal it is owed)
        return skipped

    @property
    def thread_state(self) -> ThreadState:
        """Where the thread is in its life cycle (a snapshot; see :class:`ThreadState`)."""
        return self.__c.st

    def busy(self) -> bool:
        """True while a loop runs or is pending (a running CONTINUOUS thread is always busy)."""
        with self.__c.state:
            return not self.__idle_now()

    def wait_loop_done(self, timeout: float | None = None) -> bool:
        """Wait until the thread is not :meth:`busy`: no loop running or pending.

        For a CONTINUOUS thread that means until it exited. Done callbacks of the last loop may
        still be running when this returns.

        Returns:
            True if the thread became idle, False on timeout.

        Raises:
            ThreadError: If called from the thread itself (it would wait for itself).
        """
        py = self.__py_thread
        if py is not None and py is threading.current_thread():
            raise ThreadError(
                f"thread {self.name!r} cannot wait for its own loop to finish", thread=self.name
            )
        with self.__idle:
            self.__c.idle_waiters += 1
            try:
                return self.__idle.wait_for(self.__idle_now, timeout)
            finally:
                self.__c.idle_waiters -= 1

    def __idle_now(self) -> bool:
        """Not busy (the caller holds __state): the predicate of :meth:`wait_loop_done`."""
        st = self.__c.st
        return not (st is _BUSY or st is _STOPPING or (st is _NEW and self.__c.pending))

    def cancel(self) -> None:
        """Ask the thread to stop and wake it; does not wait (see :meth:`join`).

        The thread finishes the ``loop()`` it is running (it is not interrupted) and never runs
        ``loop()`` again; pending wake-ups are dropped (their done callbacks are called).
        ``finalize()`` is not called: the thread manager calls it after :meth:`join`.
        """
        dropped: list[list[DoneCallback]] = []
        with self.__c.state:
            if self.__py_thread is None:
                dropped = list(self.__c.pending)
                self.__c.pending.clear()
            self.__request_stop()
        self.__call_done(dropped)

    def __request_stop(self) -> None:
        """Move to STOPPING/STOPPED (caller holds __state); release a sleeping thread."""
        self.__c.inline_ready = False
        st = self.__c.st
        if st is _BUSY:
            self.__c.st = _STOPPING
            if self.__c.idle_waiters:
                self.__idle.notify_all()  # a CONTINUOUS thread without loop() waits there
        elif st is _SLEEPING:
            self.__c.st = _STOPPED
            self.__signal()  # we took it out of SLEEPING: the one signal it is owed
        elif st is _NEW:
            self.__c.st = _STOPPED

    def stop(self) -> None:
        """Same as :meth:`cancel`: ask the thread to stop; :meth:`join` waits for it."""
        self.cancel()

    def join(self, timeout: float | None = None) -> bool:
        """Wait for the Python thread to end; True if it ended (or never started)."""
        py = self.__py_thread
        if py is None:
            return True
        py.join(timeout)
        return not py.is_alive()

    def failure(self) -> str | None:
        """Why the thread stopped on a failure (``SystemExit``/``KeyboardInterrupt`` in
        ``once()`` or ``loop()``), or None while it did not."""
        return self.__failure

    def stop_requested(self) -> bool:
        """True once :meth:`cancel`/:meth:`stop` was called; a long ``loop()`` may poll it."""
        st = self.__c.st
        return st is _STOPPING or st is _STOPPED

    def is_running(self) -> bool:
        """True while the thread's Python thread is alive."""
        py = self.__py_thread
        return py is not None and py.is_alive()

    def started(self) -> bool:
        """True once :meth:`start` was called (also after the thread ended)."""
        return self.__py_thread is not None

    def run_inline(self) -> None:
        """Run one loop in the calling Python thread (what the inline executor does).

        The first call runs ``once()`` before ``loop()``. Exceptions are logged and counted
        as in the thread's own loop. A stopped thread does nothing.
        """
        st = self.__c.st
        if st is _STOPPING or st is _STOPPED:
            return
        # What acting_as() does, without a generator context manager: this runs for every
        # thread in every inline iteration.
        local = _context_local
        previous: str | None = getattr(local, "name", None)
        local.name = self.name
        try:
            if not self.__inline_once_done:
                self.__inline_once_done = True
                self.__run_once()
                if self.__failure is not None:
                    return
                with self.__c.state:
                    st = self.__c.st
                    self.__c.inline_ready = st is not _STOPPING and st is not _STOPPED
            # __run_loop() written out: this runs for every thread in every inline iteration
            failed = False
            start = _perf_counter()
            try:
                self.loop()
            except Exception as e:  # noqa: BLE001 - thread loop boundary: logged (rate-limited) and counted
                failed = True
                self.__failure_log.failed(self.name, "loop()", e)
            except (SystemExit, KeyboardInterrupt) as e:
                if self.__interrupts_caller(e):
                    raise
                elapsed = _perf_counter() - start
                with self.__c.state:
                    self.__record(elapsed, True)
                self.__fail("loop()", e)
                return
            elapsed = _perf_counter() - start
            c = self.__c
            state = c.state
            state.acquire()
            c.loops += 1
            if failed:
                c.exceptions += 1
            c.last_time = elapsed
            c.total_time += elapsed
            if elapsed > c.max_time:
                c.max_time = elapsed
            if elapsed > c.budget:
                c.overruns += 1
            state.release()
        finally:
            # None means "not looked up yet" to fawkes._context, like a missing attribute;
            # storing it (not deleting) keeps the next getattr() a hit (a miss costs more
            # than the whole loop() call)
            local.name = previous

    @staticmethod
    def _run_inline_hooks(
        hooks: tuple[tuple[Thread, ...], ...], times: list[float]
    ) -> list[tuple[int, Thread]] | None:
        """:meth:`run_inline` for the threads of each hook in order: an inline iteration.

        ``hooks`` holds the threads of each hook; the duration of hook ``i`` is stored in
        ``times[i]`` (an empty hook is left alone). Each thread takes the steps of
        :meth:`run_inline`, written out in one loop (it runs for every thread in every
        iteration); a thread's first call (``once()``), and one asked to stop, goes through
        :meth:`run_inline` itself. The context name is
        restored once at the end.

        Returns:
            ``(hook index, thread)`` for each thread whose ``loop()`` took longer than its
            loop budget (:meth:`set_loop_budget`), in order; None if there was none.
        """
        local = _context_local
        previous: str | None = getattr(local, "name", None)
        perf = _perf_counter
        late: list[tuple[int, Thread]] | None = None
        try:
            for i, threads in enumerate(hooks):
                if not threads:
                    continue
                first = perf()
                for t in threads:
                    c = t.__c  # (slots of one class from here on: see _ThreadCore)
                    if not c.inline_ready:
                        loops = c.loops
                        t.run_inline()
                        if c.loops > loops and c.last_time > c.budget:
                            late = [*late, (i, t)] if late else [(i, t)]
                        continue
                    local.name = t.name
                    start = perf()
                    try:
                        t.loop()
                    except Exception as e:  # noqa: BLE001 - thread loop boundary: logged (rate-limited) and counted
                        t.__failure_log.failed(t.name, "loop()", e)
                        elapsed = perf() - start
                        c.state.acquire()
                        c.exceptions += 1
                    except (SystemExit, KeyboardInterrupt) as e:
                        if t.__interrupts_caller(e):
                            raise
                        elapsed = perf() - start
                        with c.state:
                            t.__record(elapsed, True)
                        t.__fail("loop()", e)
                        if elapsed > c.budget:
                            late = [*late, (i, t)] if late else [(i, t)]
                        continue
                    else:
                        elapsed = perf() - start
                        c.state.acquire()
                    c.loops += 1
                    c.last_time = elapsed
                    c.total_time += elapsed
                    if elapsed > c.max_time:
                        c.max_time = elapsed
                    if elapsed > c.budget:
                        c.overruns += 1
                        late = [*late, (i, t)] if late else [(i, t)]
                    c.state.release()
                times[i] = perf() - first
        finally:
            local.name = previous  # (None: "not looked up yet", see run_inline)
        return late

    def statistics(self) -> ThreadStatistics:
        """A snapshot of the loop statistics."""
        with self.__c.state:
            loops = self.__c.loops
            return ThreadStatistics(
                name=self.name,
                loops=loops,
                exceptions=self.__c.exceptions,
                last_loop_time=self.__c.last_time,
                mean_loop_time=self.__c.total_time / loops if loops else 0.0,
                max_loop_time=self.__c.max_time,
                failed=self.__failure,
                overruns=self.__c.overruns,
            )

    def _failure_counts(self) -> tuple[int, str | None]:
        """``(exceptions, failure)`` of :meth:`statistics` without building the snapshot.

        For the driver of an isolated plugin's thread, which answers every loop with them.
        """
        return self.__c.exceptions, self.__failure

    def set_loop_budget(self, seconds: float | None) -> None:
        """Count a ``loop()`` longer than ``seconds`` as an overrun (None: no budget).

        The main loop's executor sets its ``max_thread_time`` here, so a thread's overruns are
        measured exactly like its ``max_loop_time``.
        """
        self.__c.budget = math.inf if seconds is None or seconds <= 0 else float(seconds)

    # ------------------------------------------------------------------ the running thread

    def __run(self) -> None:
        try:
            if self.__resolved is OpMode.CONTINUOUS:
                self.__run_continuous()
            else:
                self.__run_wait_for_wakeup()
        finally:
            self.__failure_log.flush(self.name)
            with self.__c.state:
                # Left early (an exception) after entering SLEEPING: if someone took us out,
                # their signal is owed and must arrive before the channel closes.
                owed = self.__c.asleep and self.__c.st is not _SLEEPING
                self.__c.asleep = False
                self.__c.st = _STOPPED
                self.__c.inline_ready = False
                dropped = list(self.__c.pending)
                self.__c.pending.clear()
                if self.__c.idle_waiters:
                    self.__idle.notify_all()
            if owed:
                self.__sleep()
            self.__close_channel()
            self.__call_done(dropped)

    def __run_continuous(self) -> None:
        if self.__c.st is not _BUSY:
            return  # cancelled before it ran
        self.__run_once()
        if type(self).loop is Thread.loop:
            # No loop() of its own: nothing to repeat, so sleep until stopped instead of
            # spinning an empty loop (which would hold a core and starve every other thread).
            self.__sleep_until_stopped()
            return
        while self.__c.st is _BUSY:
            self.__run_loop()

    def __sleep_until_stopped(self) -> None:
        """Wait on the idle condition until a stop request notifies it (CONTINUOUS only)."""
        idle = self.__idle
        with idle:
            self.__c.idle_waiters += 1
            try:
                while self.__c.st is _BUSY:
                    idle.wait()
            finally:
                self.__c.idle_waiters -= 1

    def __run_wait_for_wakeup(self) -> None:
        """The WAIT_FOR_WAKEUP thread: one loop per pending wake-up, asleep in between.

        The hot path of the threaded main loop (it runs for every thread in every iteration,
        and on a cold cache each Python line of it costs): one state-lock round trip after
        each loop that records it and, when nothing is pending, enters SLEEPING; then the
        done callbacks (which may wake the next hook), the sleep, and the callbacks of the
        wake-up that ended it, which its waker left in ``woken`` (no lock: the thread is
        BUSY now, which only a stop changes; a loop that starts as a stop comes is the same
        as one that started just before it). With wake-ups queued while it was busy, one
        more round trip takes the next of them. The first wake-up runs ``once()`` before its
        loop. The thread sleeps exactly once per SLEEPING it entered (also if it was taken out
        of it before it got there), so every signal is consumed by the sleep it was meant for.
        """
        c = self.__c  # (every access below is a slot of one class: see _ThreadCore)
        callbacks: Sequence[DoneCallback]
        state = c.state
        sleep = self.__sleep
        pending = c.pending
        perf = _perf_counter
        if c.asleep:  # start() made us SLEEPING
            sleep()
            c.asleep = False
            if c.st is not _BUSY:
                self.__unwoken()
                return
            callbacks = c.woken
        else:
            state.acquire()
            if c.st is not _BUSY or not pending:
                state.release()
                return  # STOPPING/STOPPED: pending wake-ups are answered as the thread ends
            callbacks = pending.popleft()
            state.release()
        self.__run_once()
        if self.__failure is not None:
            self.__call_done([callbacks])
            return
        while True:
            start = perf()
            try:
                self.loop()
            except Exception as e:  # noqa: BLE001 - thread loop boundary: logged (rate-limited) and counted
                self.__failure_log.failed(self.name, "loop()", e)
                elapsed = perf() - start
                state.acquire()
                c.exceptions += 1
            except (SystemExit, KeyboardInterrupt) as e:
                elapsed = perf() - start
                self.__fail("loop()", e)  # STOPPING now: the thread ends after this loop
                state.acquire()
                c.exceptions += 1
            else:
                elapsed = perf() - start
                state.acquire()
            # __record() written out: this runs for every thread in every iteration
            c.loops += 1
            c.last_time = elapsed
            c.total_time += elapsed
            if elapsed > c.max_time:
                c.max_time = elapsed
            if elapsed > c.budget:
                c.overruns += 1
            asleep = c.st is _BUSY and not pending
            if asleep:
                c.st = _SLEEPING  # a waker signals once it takes us out of it
                c.asleep = True
            if c.idle_waiters:
                self.__idle.notify_all()
            state.release()
            for cb in callbacks:
                try:
                    cb(self)
                except Exception:  # noqa: BLE001 - callback boundary: logged, the thread goes on
                    _log.exception("exception in a wake-up done callback of thread %r", self.name)
            if asleep:
                sleep()
                c.asleep = False
                if c.st is _BUSY:  # (read without the lock: only a stop changes it now)
                    callbacks = c.woken  # set by our waker before its signal
                    continue
                self.__unwoken()
                return
            state.acquire()
            if c.st is not _BUSY or not pending:
                state.release()
                return  # STOPPING/STOPPED: pending wake-ups are answered as the thread ends
            callbacks = pending.popleft()
            state.release()

    def __unwoken(self) -> None:
        """Back from the sleep but stopped: answer the wake-up that took us out, if any.

        STOPPING: a wake-up took the thread out of SLEEPING, then a stop came before its loop
        ran; its callbacks go to the front of the pending ones, which are answered as the
        thread ends. STOPPED: the stop itself released the sleep; there is no wake-up.
        """
        c = self.__c
        with c.state:
            if c.st is _STOPPING:
                c.pending.appendleft(list(c.woken))

    def __record(self, elapsed: float, failed: bool) -> None:
        """Count one finished ``loop()`` of ``elapsed`` seconds (caller holds __state)."""
        self.__c.loops += 1
        if failed:
            self.__c.exceptions += 1
        self.__c.last_time = elapsed
        self.__c.total_time += elapsed
        if elapsed > self.__c.max_time:
            self.__c.max_time = elapsed
        if elapsed > self.__c.budget:
            self.__c.overruns += 1

    def __run_once(self) -> None:
        try:
            self.once()
        except Exception as e:  # noqa: BLE001 - thread loop boundary: logged (rate-limited) and counted
            with self.__c.state:
                self.__c.exceptions += 1
            self.__failure_log.failed(self.name, "once()", e)
        except (SystemExit, KeyboardInterrupt) as e:
            if self.__interrupts_caller(e):
                raise
            with self.__c.state:
                self.__c.exceptions += 1
            self.__fail("once()", e)

    def __interrupts_caller(self, exc: BaseException) -> bool:
        """True for a real Ctrl-C in the main Python thread running an inline loop.

        That one is the user's interrupt of the whole program, not the plugin's failure.
        """
        return (
            isinstance(exc, KeyboardInterrupt)
            and threading.current_thread() is threading.main_thread()
        )

    def __fail(self, where: str, exc: BaseException) -> None:
        """The thread failed (``SystemExit``/``KeyboardInterrupt``): log it and stop it."""
        reason = f"{type(exc).__name__} raised in {where}" + (f": {exc}" if str(exc) else "")
        with self.__c.state:
            if self.__failure is None:
                self.__failure = reason
            self.__request_stop()
        _log.error(
            "thread %r failed: %s; the thread is stopped (marked failed)",
            self.name,
            reason,
            exc_info=exc,
        )

    def __run_loop(self) -> None:
        """Run ``loop()`` once and record it (a CONTINUOUS thread's loop, and inline runs)."""
        failed = False
        fatal: BaseException | None = None
        start = _perf_counter()
        try:
            self.loop()
        except Exception as e:  # noqa: BLE001 - thread loop boundary: logged (rate-limited) and counted
            failed = True
            self.__failure_log.failed(self.name, "loop()", e)
        except (SystemExit, KeyboardInterrupt) as e:
            if self.__interrupts_caller(e):
                raise
            failed = True
            fatal = e
        elapsed = _perf_counter() - start
        if fatal is not None:
            self.__fail("loop()", fatal)
        state = self.__c.state
        state.acquire()
        self.__record(elapsed, failed)
        state.release()

    def __call_done(self, dropped: Iterable[Sequence[DoneCallback]]) -> None:
        for callbacks in dropped:
            for cb in callbacks:
                try:
                    cb(self)
                except Exception:  # noqa: BLE001 - callback boundary: logged, the thread goes on
                    _log.exception("exception in a wake-up done callback of thread %r", self.name)

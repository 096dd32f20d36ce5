"""Executors: how the main loop runs the threads of one hook.

Both executors keep the same registry of blocked-timing threads per :class:`WakeupHook`
(they are the ``HookRegistry`` of ``BlockedTimingAspect``):

* :class:`ThreadedExecutor` (Fawkes semantics) wakes every thread of the hook, which then run
  concurrently in their own Python threads, and waits until all are done or
  ``max_thread_time`` passed. A late thread is not cancelled: it is not woken while still
  busy (missed wake-ups are not queued), and rejoins once it finished. The wait is one lock
  used as a binary semaphore, released by the last thread.
  A whole iteration (:meth:`ThreadedExecutor.run_iteration`) is *chained*: the last thread of
  a hook to finish wakes the next hook's threads from its done callback, so the loop's thread
  sleeps once per iteration instead of once per hook (half the thread hand-offs). It wakes
  only when the iteration is done or when the current hook used up ``max_thread_time``; then
  it takes over, warns about the late threads and starts the next hook itself. Threads
  and the loop's thread sleep on :class:`~fawkes.core.WakeChannel` s (an eventfd), whose
  signal releases the interpreter lock for the system call: a woken thread takes the GIL
  instead of waking only to wait for it (half the CPU of a ``threading.Lock`` hand-off).
* :class:`InlineExecutor` calls each thread's loop itself, in registration order, in the
  calling thread: deterministic, for simulation, tests and maximum rate.

Overruns are attributed to the thread that caused them, and counted the way the thread's own
``max_loop_time`` is measured: a thread overran when one of its ``loop()`` calls took longer
than ``max_thread_time``. When a hook runs out of time, its busy threads are only *suspects*:
a thread that was still waiting for the CPU (woken, but its loop had not started, e.g. while
another thread held the interpreter lock, or while its ``once()`` ran) did not cause the
overrun. Once a suspect's loop finished, its measured duration decides: longer than the
budget is an overrun (counted, and named in a warning rate-limited per thread), otherwise it
is a debug record. A thread busy for much longer than the budget (:data:`STUCK_FACTOR` times,
at least a second) is warned about while still busy. The first :data:`GRACE_LOOPS` loops of a
thread after it was added (start-up, plugin load: imports, caches, first allocations) are
counted but logged at debug level only.
"""

from __future__ import annotations

import abc
import logging
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

from fawkes.aspect.blocked_timing import WakeupHook
from fawkes.core.thread import Thread, ThreadStatistics, WakeChannel

__all__ = ["BlockedTimingExecutor", "HookRun", "InlineExecutor", "ThreadedExecutor"]

_log = logging.getLogger("fawkes.mainloop")
_perf = time.perf_counter

#: At most one "thread is late" warning per thread in this many seconds.
LATE_WARNING_INTERVAL = 5.0
#: The first loops of a thread after it was added are not warned about (only counted).
GRACE_LOOPS = 2
#: A suspect still busy after this many budgets (and at least 1 s) is warned about at once.
STUCK_FACTOR = 10.0

_HOOKS = tuple(WakeupHook)
_wakeup_idle = Thread._wakeup_idle_threads
_N_HOOKS = len(_HOOKS)
#: ``_Chain.index`` while the next hook is being started.
_ADVANCING = -1

#: Results of one iteration: the duration of each hook (seconds, in hook order) and whether
#: every thread of the hook was in time.
IterationTimes = tuple[list[float], list[bool]]


class HookRun:
    """One run of a hook in the threaded executor: counts the threads still running.

    The counter starts one above the number of threads (the executor's own share, given back
    once every thread was woken), so a thread finishing early cannot release the waiter
    before all threads were woken.
    """

    __slots__ = ("_count", "_lock", "done_event")

    def __init__(self, n: int) -> None:
        self._count = n + 1
        self._lock = threading.Lock()
        self.done_event = threading.Lock()
        self.done_event.acquire()

    def finished(self, thread: Thread | None = None) -> None:
        """One participant finished; the last one releases the waiter."""
        with self._lock:
            self._count -= 1
            last = self._count == 0
        if last:
            self.done_event.release()

    def wait(self, timeout: float | None) -> bool:
        """Wait until every participant finished; False on timeout."""
        if timeout is None:
            return self.done_event.acquire()
        return self.done_event.acquire(timeout=timeout)


@dataclass
class _ThreadTiming:
    """Per-thread bookkeeping of the executor."""

    hook: WakeupHook
    last_warning: float = -1e9


@dataclass
class _Suspect:
    """A thread that was busy when its hook ran out of time, until its loop is measured."""

    thread: Thread
    hook: WakeupHook
    budget: float
    loops: int  # loops it had finished when it became a suspect
    since: float
    reported: bool = False  # warned about (and counted) while still busy


class BlockedTimingExecutor(abc.ABC):
    """The registry of blocked-timing threads per hook, shared by both executors."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._hooks: dict[WakeupHook, tuple[Thread, ...]] = {h: () for h in WakeupHook}
        #: The threads of each hook in hook order (``_hooks`` as one tuple, kept with it).
        self._seq: tuple[tuple[Thread, ...], ...] = tuple(() for _ in _HOOKS)
        self._timing: dict[int, _ThreadTiming] = {}
        self._suspects: dict[int, _Suspect] = {}
        self._suspect_lock = threading.Lock()
        #: ``perf_counter()`` of the last :meth:`add_thread` (start-up, plugin loads).
        self.last_added = -1e9
        self._budget: float | None = None  # the max_thread_time the threads count against

    def add_thread(self, hook: WakeupHook, thread: Thread) -> None:
        """Wake ``thread`` at ``hook`` from the next iteration on."""
        with self._lock:
            self._hooks[hook] = (*self._hooks[hook], thread)
            self._seq = tuple(self._hooks[h] for h in _HOOKS)
            self._timing[id(thread)] = _ThreadTiming(hook)
            self.last_added = _perf()
        thread.set_loop_budget(self._budget)

    def remove_thread(self, thread: Thread) -> None:
        """Stop waking ``thread``."""
        with self._lock:
            for hook, threads in self._hooks.items():
                if any(t is thread for t in threads):
                    self._hooks[hook] = tuple(t for t in threads if t is not thread)
            self._seq = tuple(self._hooks[h] for h in _HOOKS)
            self._timing.pop(id(thread), None)
        with self._suspect_lock:
            self._suspects.pop(id(thread), None)

    def threads(self, hook: WakeupHook) -> tuple[Thread, ...]:
        """The threads of ``hook`` in registration order."""
        return self._hooks[hook]

    def all_threads(self) -> list[tuple[WakeupHook, Thread]]:
        """Every registered thread with its hook, in hook order."""
        return [(h, t) for h in WakeupHook for t in self._hooks[h]]

    def overruns(self, thread: Thread) -> int:
        """How many loops of ``thread`` took longer than the budget of its hook.

        Counted by the thread itself (:meth:`Thread.set_loop_budget`), exactly as its
        ``max_loop_time`` is measured, so a thread with overruns has a max above the budget.
        """
        if self._suspects:
            self.check_suspects()
        if id(thread) not in self._timing:
            return 0
        return thread.statistics().overruns

    def set_budget(self, budget: float | None) -> None:
        """Make every thread count its loops against ``budget`` (``max_thread_time``)."""
        if budget == self._budget:
            return
        self._budget = budget
        for _hook, t in self.all_threads():
            t.set_loop_budget(budget)

    @abc.abstractmethod
    def run_hook(self, hook: WakeupHook, timeout: float | None) -> bool:
        """Run the threads of ``hook``; True if all finished within ``timeout``."""

    def run_iteration(self, timeout: float | None) -> IterationTimes:
        """Run every hook in order, each with the budget ``timeout`` (None: no limit).

        Returns:
            The duration of each hook in hook order, and for each hook whether every thread
            finished in time.
        """
        if timeout != self._budget:
            self.set_budget(timeout)
        times = [0.0] * _N_HOOKS
        oks = [True] * _N_HOOKS
        run = self.run_hook
        for i, hook in enumerate(_HOOKS):
            t0 = _perf()
            oks[i] = run(hook, timeout)
            times[i] = _perf() - t0
        return times, oks

    def run_padded(
        self, timeout: float | None, until: float, stop: threading.Event
    ) -> tuple[list[float], list[bool], float]:
        """Run an iteration like :meth:`run_iteration`, then sleep until ``until``.

        ``until`` is a ``perf_counter()`` time; the sleep ends early when ``stop`` is set or
        :meth:`interrupt` is called. Returns the hook times, the in-time flags and the
        ``perf_counter()`` time at which the iteration's work ended (before the sleep).
        """
        times, oks = self.run_iteration(timeout)
        end = _perf()
        if until > end and not stop.is_set():
            stop.wait(until - end)
        return times, oks, end

    def pad(self, seconds: float, stop: threading.Event) -> bool:
        """Sleep ``seconds`` (the rest of a period) or until ``stop`` is set.

        Returns:
            True if the sleep ended early for :meth:`interrupt` or ``stop``.
        """
        return stop.wait(seconds)

    def interrupt(self) -> None:  # noqa: B027 - optional: only the threaded executor pads itself
        """End a :meth:`run_padded` or :meth:`pad` sleep early (a stop, or a task for the gap)."""

    def wakeup_and_wait(self, hook: WakeupHook, timeout: float | None = None) -> None:
        """Run the threads of ``hook`` and wait (the API of a MainLoopAspect thread)."""
        self.run_hook(hook, timeout)

    def _late(self, thread: Thread, hook: WakeupHook, budget: float | None) -> None:
        """``thread`` was busy when ``hook`` used up ``budget``: a suspect until measured."""
        if budget is None or id(thread) not in self._timing:
            return
        key = id(thread)
        with self._suspect_lock:
            if key in self._suspects:
                return
            loops = thread.statistics().loops
            self._suspects[key] = _Suspect(thread, hook, budget, loops, _perf())

    def check_suspects(self) -> None:
        """Decide about the suspects whose loop finished (cheap when there are none)."""
        with self._suspect_lock:
            if not self._suspects:
                return
            now = _perf()
            for key, s in list(self._suspects.items()):
                timing = self._timing.get(key)
                if timing is None:
                    del self._suspects[key]
                    continue
                ts = s.thread.statistics()
                if ts.loops > s.loops:  # its loop is over: its own duration decides
                    del self._suspects[key]
                    if s.reported:
                        continue
                    if ts.last_loop_time > s.budget:
                        self._overrun(s.thread, timing, s.hook, s.budget, ts)
                    else:
                        _log.debug(
                            "hook %s ran over max_thread_time (%.3f s) while thread %r waited "
                            "to run (its loop took %.1f ms): not its overrun",
                            s.hook.name,
                            s.budget,
                            s.thread.name,
                            ts.last_loop_time * 1e3,
                        )
                elif not s.thread.busy():
                    del self._suspects[key]  # it stopped without running the loop
                elif not s.reported and now - s.since > max(1.0, STUCK_FACTOR * s.budget):
                    s.reported = True
                    _log.warning(
                        "thread %r at hook %s has been busy for %.1f s (max_thread_time %.3f s; "
                        "it keeps running and rejoins when done)",
                        s.thread.name,
                        s.hook.name,
                        now - s.since + s.budget,
                        s.budget,
                    )

    def _overrun(
        self,
        thread: Thread,
        timing: _ThreadTiming,
        hook: WakeupHook,
        budget: float,
        ts: ThreadStatistics,
    ) -> None:
        now = _perf()
        loops, took = ts.loops, ts.last_loop_time
        if loops <= GRACE_LOOPS:
            _log.debug(
                "thread %r at hook %s: loop %d took %.1f ms, more than max_thread_time "
                "(%.3f s); not warned in the first %d loops after start or load",
                thread.name,
                hook.name,
                loops,
                took * 1e3,
                budget,
                GRACE_LOOPS,
            )
            return
        if now - timing.last_warning >= LATE_WARNING_INTERVAL:
            timing.last_warning = now
            _log.warning(
                "thread %r at hook %s exceeded max_thread_time (%.3f s): its loop took %.1f ms "
                "(overrun #%d; it keeps running and rejoins when done)",
                thread.name,
                hook.name,
                budget,
                took * 1e3,
                ts.overruns,
            )


class ThreadedExecutor(BlockedTimingExecutor):
    """Wakes a hook's threads to run concurrently and waits for all (Fawkes semantics)."""

    def __init__(self) -> None:
        super().__init__()
        #: The loop's thread sleeps on it during a chained iteration (see run_iteration).
        self._channel: WakeChannel | None = None
        self._closer: weakref.finalize[[], ThreadedExecutor] | None = None
        # The loop's thread sleeping through the padding of run_padded(): interrupt() signals
        # the channel once, and only then (the chain does not signal while it pads).
        self._pad_lock = threading.Lock()
        self._padding = False
        self._nudged = False
        self._early = False  # interrupted while not padding: the next padding ends at once

    def run_hook(self, hook: WakeupHook, timeout: float | None) -> bool:
        """Wake every idle thread of ``hook`` and wait until they finished or time is up.

        A thread still busy from an earlier iteration is skipped (counted as an overrun).

        Returns:
            True if every woken thread finished in time (a thread still busy from earlier
            and skipped does not make the hook late: its own overrun is counted once).
        """
        threads = self._hooks[hook]
        if not threads:
            return True
        run = HookRun(len(threads))
        finished = run.finished
        if timeout != self._budget:
            self.set_budget(timeout)
        if self._suspects:
            self.check_suspects()
        for t in threads:
            if not t.wakeup_if_idle(finished):
                finished(None)
                if t.busy():
                    self._late(t, hook, timeout)  # still busy from an earlier iteration
        finished(None)
        if run.wait(timeout):
            return True
        for t in threads:
            if t.busy():
                self._late(t, hook, timeout)
        return False

    def run_iteration(self, timeout: float | None) -> IterationTimes:
        """Run every hook in order, chained through the threads' done callbacks.

        The caller sleeps until the iteration is over; it wakes early only when the current
        hook exceeded ``timeout``, to warn about its late threads and start the next hook.
        """
        chain = self._start(timeout, True)
        self._wait_end(chain, timeout)
        return chain.times, chain.oks

    def run_padded(
        self, timeout: float | None, until: float, stop: threading.Event
    ) -> tuple[list[float], list[bool], float]:
        """Run an iteration and sleep until ``until``, waking once (see the base class).

        While the iteration runs before ``until``, the chain does not signal its end: the
        loop's thread sleeps through the iteration and the padding in one wait (it wakes
        earlier only to take over a hook that used up ``timeout``, or when interrupted). If
        the iteration is still running at ``until``, it waits for the end as
        :meth:`run_iteration` does.
        """
        chain = self._start(timeout, False)
        # The usual period, in as few steps as the loop's thread can take (its code is cold
        # every period, so each step costs): one padding sleep to ``until`` (the first hook's
        # budget does not end before it), then the iteration is over.
        wait = until - _perf()
        if timeout is None or wait <= timeout:
            if wait <= 0.0:
                pass
            elif self.pad(wait, stop):
                until = 0.0  # interrupted: wait for the end, no more padding
            elif chain.index == _N_HOOKS:  # (set under the chain's lock, after ``end``)
                return chain.times, chain.oks, chain.end
        lock = chain.lock
        pad = self.pad
        while True:
            now = _perf()
            lock.acquire()
            index = chain.index
            if index != _N_HOOKS and now >= until:
                chain.notify = True  # from now on its end is signalled
            lock.release()
            if index == _N_HOOKS:
                if now < until:
                    pad(until - now, stop)
                return chain.times, chain.oks, chain.end
            if chain.notify:
                break
            wait = until - now
            if timeout is not None:
                # chain.remaining(timeout), written out (once per period on the loop's thread)
                left = chain.hook_start + timeout - now if index >= 0 else timeout
                if left < wait:
                    wait = left if left > 0.0 else 0.0
            if pad(wait, stop):
                until = now  # interrupted: wait for the end, no more padding
                continue
            if timeout is not None and chain.index != _N_HOOKS:  # (take_over checks again)
                chain.take_over(timeout)
        self._wait_end(chain, timeout)
        return chain.times, chain.oks, chain.end

    def _start(self, timeout: float | None, notify: bool) -> _Chain:
        """Start a chained iteration (the first hook's threads are woken)."""
        if timeout != self._budget:
            self.set_budget(timeout)
        if self._suspects:
            self.check_suspects()
        channel = self._channel
        if channel is None:
            channel = self._channel = WakeChannel()
            self._closer = weakref.finalize(self, channel.close)
        chain = _Chain(self, self._seq, timeout, channel.signal, notify)
        chain.advance(-1)
        return chain

    def _wait_end(self, chain: _Chain, timeout: float | None) -> None:
        """Wait for the end of ``chain``, whose end is signalled (``notify``).

        Finished by another thread, the chain signals exactly once, and we consume that
        signal before returning, so the channel is clean for the next iteration.
        """
        if chain.finished_here:
            return
        channel = self._channel
        assert channel is not None
        if timeout is None:
            channel.sleep()
            return
        wait = chain.remaining(timeout)
        while not channel.wait(wait):
            chain.take_over(timeout)
            if chain.finished_here:
                break
            wait = chain.remaining(timeout)

    def pad(self, seconds: float, stop: threading.Event) -> bool:
        """Sleep ``seconds`` on the channel; True if :meth:`interrupt` (or ``stop``) ended it.

        Only :meth:`interrupt` signals the channel meanwhile (once), and a signal it sent is
        consumed here, also one that arrived after the wait timed out. Only the loop's thread
        calls it, while no iteration signals.
        """
        channel = self._channel
        if channel is None:
            channel = self._channel = WakeChannel()
            self._closer = weakref.finalize(self, channel.close)
        lock = self._pad_lock
        lock.acquire()  # explicit acquire/release: this runs once per period
        if self._early or stop.is_set():
            self._early = False
            lock.release()
            return True
        self._padding = True
        lock.release()
        signalled = channel.wait(seconds) if seconds > 0 else False
        lock.acquire()
        self._padding = False
        nudged = self._nudged
        self._nudged = False
        lock.release()
        if nudged and not signalled:
            channel.sleep()  # sent under the lock before we took it: returns at once
        return nudged

    def interrupt(self) -> None:
        """End the padding sleep of :meth:`run_padded` early (or the next one, if none runs).

        An early end only costs a wake-up: the main loop sleeps the rest of its period itself.
        """
        with self._pad_lock:
            if not self._padding:
                self._early = True
            elif not self._nudged and self._channel is not None:
                self._nudged = True
                self._channel.signal()

    def close(self) -> None:
        """Release the wake-up channel of the loop's thread (made again when needed).

        Only while no iteration runs (the main loop calls it when it stopped).
        """
        closer, self._closer = self._closer, None
        self._channel = None
        if closer is not None:
            closer()


class _Chain:
    """One chained iteration of the threaded executor.

    ``index`` is the hook running now (``_ADVANCING`` before the first hook starts,
    ``_N_HOOKS`` when the iteration is over). Each started hook gets a list of *tokens*,
    ``[True, False, ...]``, one per thread: every thread of the hook takes one with
    ``list.pop()`` when its loop finished (the advancer takes the token of a thread it could
    not wake), and the loop's thread, taking over a hook that used up
    its time budget, takes the ``True`` at the front with ``pop(0)``. ``list.pop`` is one
    atomic step under the interpreter lock, so exactly one party gets the ``True``: the last
    thread to finish, or the take-over. That one becomes the only *advancer*: it records the
    hook's time and wakes the following hooks' threads. A late thread finishing after its hook
    was taken over gets a ``False`` (or finds the list empty) and changes nothing. This costs
    a finishing thread one C call instead of a lock round trip and a counter.
    """

    __slots__ = (
        "budget",
        "end",
        "ex",
        "finished_here",
        "hook_start",
        "hooks",
        "index",
        "lock",
        "notify",
        "oks",
        "owner",
        "signal",
        "times",
        "tokens",
    )

    def __init__(
        self,
        ex: ThreadedExecutor,
        hooks: tuple[tuple[Thread, ...], ...],
        budget: float | None,
        signal: Callable[[], object],
        notify: bool = True,
    ) -> None:
        self.ex = ex
        self.budget = budget
        self.hooks = hooks
        self.lock = threading.Lock()  # guards the end of the iteration (finish, notify)
        self.index = _ADVANCING
        self.hook_start = 0.0
        self.times = [0.0] * _N_HOOKS
        self.oks = [True] * _N_HOOKS
        self.tokens: list[list[bool]] = [_NO_TOKENS] * _N_HOOKS
        self.signal = signal  # wakes the loop's thread; called once, by finish()
        self.owner = threading.get_ident()  # the loop's thread
        self.finished_here = False  # finished by the loop's thread itself: no signal
        self.notify = notify  # signal the end (False while the loop's thread pads through it)
        self.end = 0.0  # perf_counter() when the iteration ended

    def finished(self, index: int, _thread: Thread) -> None:
        """A thread of hook ``index`` finished its loop: the one taking the ``True`` advances."""
        try:
            last = self.tokens[index].pop()
        except IndexError:
            return  # the hook was taken over and every token is gone
        if last:
            self.advance(index)

    def advance(self, finished: int) -> None:
        """Record hook ``finished`` (-1: none yet) and start the next non-empty hooks.

        Only the advancer calls this. It returns as soon as a hook has a thread running (the
        last thread to finish continues), or after the last hook (releasing the waiter). The
        tokens of a hook are in place before its first thread is woken, so a woken thread
        finishing early cannot end the hook before every thread was tried; once the last one
        is woken this touches the chain no more (the woken threads may be finishing it
        already). A thread still busy from an earlier iteration is not woken: once the others
        were woken, the advancer takes its token for it (:meth:`_skipped`). Written as one
        loop: it runs once per hook and iteration.
        """
        try:
            now = _perf()
            if finished >= 0 and self.times[finished] == 0.0:
                self.times[finished] = now - self.hook_start
            index = finished + 1
            while index < _N_HOOKS:
                threads = self.hooks[index]
                if threads:
                    # (in this order: take_over() reads index, then hook_start and tokens)
                    self.tokens[index] = mine = [True] + [False] * (len(threads) - 1)
                    self.hook_start = now
                    self.index = index
                    skipped = _wakeup_idle(threads, partial(self.finished, index))
                    if skipped is None:
                        return  # every thread was woken: the last one to finish continues
                    for t in skipped:
                        last = self._skipped(index, t, mine)
                        if last is None:
                            return  # taken over meanwhile (its time was up)
                        if last:
                            break  # the skipped threads ended the hook: we go on
                    else:
                        return  # a thread was woken: the last one to finish continues
                    now = _perf()
                    self.times[index] = now - self.hook_start
                index += 1
            self.finish()
        except Exception:  # noqa: BLE001 - main-loop boundary: logged, the iteration ends cleanly
            _log.exception("main loop: starting the next hook failed; ending the iteration")
            self.finish()

    def finish(self) -> None:
        """End the iteration and wake the loop's thread (once, and only if it waits for it).

        The signal is sent holding the lock, so a loop's thread that saw the end under the
        lock knows the signal is in the channel (it consumes it before the channel is reused
        or closed).
        """
        end = _perf()
        with self.lock:
            if self.index == _N_HOOKS:
                return
            self.end = end
            self.index = _N_HOOKS
            if threading.get_ident() == self.owner:
                self.finished_here = True  # (only the loop's thread reads it)
            elif self.notify:
                self.signal()

    def _skipped(self, index: int, t: Thread, tokens: list[bool]) -> bool | None:
        """Thread ``t`` of hook ``index`` was not woken (busy, stopping): it counts as done.

        Returns:
            True if that finished the hook (the caller is the advancer now), False if other
            threads of the hook still count, None if the hook was taken over meanwhile.
        """
        if t.busy():  # still busy from an earlier iteration: not woken
            self.ex._late(t, _HOOKS[index], self.budget)
        try:
            return tokens.pop()
        except IndexError:
            return None

    def take_over(self, timeout: float) -> bool:
        """On the loop's thread after waiting ``timeout``: end an overdue hook and go on.

        Returns:
            False if no hook is overdue (the caller waits again).
        """
        index = self.index
        if index < 0 or index >= _N_HOOKS:
            return False
        elapsed = _perf() - self.hook_start
        if elapsed < timeout:
            return False
        try:
            self.tokens[index].pop(0)  # the True: the hook is ours (nobody else can advance)
        except IndexError:
            return False  # its last thread just took it: the chain goes on without us
        self.times[index] = elapsed
        self.oks[index] = False
        hook = _HOOKS[index]
        for t in self.hooks[index]:
            if t.busy():
                self.ex._late(t, hook, timeout)
        self.advance(index)
        return True

    def remaining(self, timeout: float) -> float:
        """Seconds until the current hook's budget is used up (``timeout`` if unknown)."""
        index = self.index
        if index < 0 or index >= _N_HOOKS:
            return timeout
        return max(0.0, self.hook_start + timeout - _perf())


#: The tokens of a hook not started (yet): nothing to take.
_NO_TOKENS: list[bool] = []
#: ``False`` tokens to copy from (a hook of n threads gets ``True`` and n - 1 of them).
_FALSES = (False,) * 256


class InlineExecutor(BlockedTimingExecutor):
    """Runs a hook's threads one after another in the calling thread, deterministically."""

    def __init__(self) -> None:
        super().__init__()
        self.loop_runner: Callable[[Thread], None] = _run_inline

    def run_hook(self, hook: WakeupHook, timeout: float | None) -> bool:
        """Call each thread's loop in registration order (``timeout`` only for reporting)."""
        if timeout != self._budget:
            self.set_budget(timeout)
        ok = True
        runner = self.loop_runner
        direct = runner is _run_inline
        start = _perf()
        for t in self._hooks[hook]:
            if direct:
                t.run_inline()
            else:
                runner(t)
            end = _perf()
            if timeout is not None and end - start > timeout:
                ok = False
                self._late(t, hook, timeout)
                self.check_suspects()  # its loop is over: measured at once
            start = end
        return ok

    def run_iteration(self, timeout: float | None) -> IterationTimes:
        """Run every hook's loops in order in the calling thread (two clock reads per loop)."""
        if self.loop_runner is not _run_inline:
            return super().run_iteration(timeout)
        if timeout != self._budget:
            self.set_budget(timeout)
        times = [0.0] * _N_HOOKS
        oks = [True] * _N_HOOKS
        late = Thread._run_inline_hooks(self._seq, times)  # budgets: ``timeout`` (set_budget)
        if late is not None:
            for n, (i, t) in enumerate(late):
                oks[i] = False
                self._late(t, _HOOKS[i], timeout)
                if n + 1 == len(late) or late[n + 1][0] != i:
                    self.check_suspects()  # the hook's late loops are over: measured at once
        return times, oks


def _run_inline(thread: Thread) -> None:
    thread.run_inline()

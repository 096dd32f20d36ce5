"""``MainLoop``: the sense-think-act loop of an application (Fawkes' ``FawkesMainThread``).

Each iteration runs the ten hooks in order through the executor, then runs the tasks that
waited for a gap (plugin loads and unloads: never while a hook runs), then pads the
iteration to the desired period. Padding is drift-free (the schedule advances by exactly one
period), and an iteration that starts more than 10 % of the period late — because the one
before overran, or the wake-up from the padding came late — re-synchronises the schedule
instead of shortening the following periods.

Config (read at :meth:`MainLoop.configure`, called by ``start()`` and ``step()``):
``/fawkes/mainapp/desired_loop_time`` (µs, default 33333; 0 = as fast as possible; at most
10 s), ``/fawkes/mainapp/max_thread_time`` (µs, default 66666; 0 = no limit; at most 60 s),
``/fawkes/mainapp/enable_looptime_warnings`` (default true),
``/fawkes/mainapp/executor`` (``threaded`` default, or ``inline``).
"""

from __future__ import annotations

import logging
import math
import operator
import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

from fawkes._service import Service
from fawkes.aspect.blocked_timing import WakeupHook
from fawkes.core.thread import Thread
from fawkes.mainloop.executor import BlockedTimingExecutor, InlineExecutor, ThreadedExecutor
from fawkes.mainloop.statistics import (
    HookStatistics,
    MainLoopStatistics,
    ThreadTimingStatistics,
)

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["MainLoop"]

_log = logging.getLogger("fawkes.mainloop")
_perf = time.perf_counter
_add = operator.add
_N_HOOKS = len(WakeupHook)
R = TypeVar("R")

#: Window of recent periods kept for the jitter percentiles.
JITTER_WINDOW = 2000
#: At most one loop-time warning in this many seconds.
LOOPTIME_WARNING_INTERVAL = 5.0
#: Iterations after start-up or a thread was added (plugin load) without loop-time warnings.
GRACE_ITERATIONS = 3

#: Largest ``/fawkes/mainapp/desired_loop_time`` (µs): 10 s.
MAX_DESIRED_LOOP_TIME_US = 10_000_000
#: Largest ``/fawkes/mainapp/max_thread_time`` (µs): 60 s.
MAX_THREAD_TIME_US = 60_000_000
#: How long ``start()`` waits for the first iteration to begin (seconds); it begins at once
#: unless the machine is badly overloaded, and ``start()`` returns anyway after this.
FIRST_ITERATION_TIMEOUT = 5.0
#: How often a caller waiting for a gap of the loop looks whether the loop is still alive
#: (seconds): if it died, the caller runs its work itself instead of waiting forever.
_ALIVE_POLL = 0.2
#: How often the loop, waiting for its main-loop thread's iteration, looks whether it is asked
#: to stop or the thread died (seconds).
_MAINLOOP_THREAD_POLL = 0.5


class _Task:
    __slots__ = ("done", "error", "fn", "result")

    def __init__(self, fn: Callable[[], Any]) -> None:
        self.fn = fn
        self.done = threading.Event()
        self.result: Any = None
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            self.result = self.fn()
        except BaseException as e:  # noqa: BLE001 - handed to the caller, who re-raises it
            self.error = e
        finally:
            self.done.set()


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)


def config_time(
    config: ConfigReader | None,
    path: str,
    default: float,
    maximum: float,
    unit: str,
    minimum: float = 0.0,
) -> float:
    """Read a time value of the configuration, range-checked (SPEC §24).

    A value that is no number, not finite, or outside ``[minimum, maximum]`` is a logged error
    and ``default`` is used, so a typo can never stop the loop (a huge value used to end it
    with ``OverflowError``).

    Args:
        config: The configuration, or None (gives ``default``).
        path: The config path.
        default: Used when the value is missing or unusable.
        maximum: The largest accepted value.
        unit: The unit for the error message (``"µs"``, ``"s"``).
        minimum: The smallest accepted value.
    """
    if config is None:
        return default
    try:
        value = config.get_value(path, default)
    except Exception:  # noqa: BLE001 - config boundary: logged, the default is used
        _log.exception("reading %s failed; using %s %s", path, default, unit)
        return default
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or not minimum <= value <= maximum
    ):
        _log.error(
            "config %s: %r is out of range (a number from %s to %s %s); using the default %s %s",
            path,
            value,
            _num(minimum),
            _num(maximum),
            unit,
            _num(default),
            unit,
        )
        return default
    return float(value)


class MainLoop:
    """The main loop: hooks in order, gaps for plugin changes, padding, statistics.

    Args:
        config: The configuration (a ``Configuration``), or None.
    """

    def __init__(self, config: ConfigReader | None = None) -> None:
        self._config = config
        self._executor: BlockedTimingExecutor = ThreadedExecutor()
        self._executor_name = "threaded"
        self.desired_period = 0.033333
        self.max_thread_time: float | None = 0.066666
        self.looptime_warnings = True
        self._iter_lock = threading.RLock()
        self._tasks: queue.SimpleQueue[_Task] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._thread: Service | None = None
        self._first_iteration = threading.Event()
        #: The threaded executor sleeps through the padding with the iteration (the loop's
        #: thread wakes once per period, not at the end of the hooks too). False: the loop
        #: pads on its stop event after :meth:`iterate` (tests drive that with a fake clock).
        self._pad_in_executor = True
        self._mainloop_thread: Thread | None = None
        # statistics
        self._iterations = 0
        self._loop_total = 0.0
        self._loop_max = 0.0
        self._loop_last = 0.0
        self._period_last = 0.0
        self._period_total = 0.0
        self._periods = 0
        self._jitter: deque[float] = deque(maxlen=JITTER_WINDOW)
        self._jitter_total = 0.0
        self._overruns = 0
        self._resyncs = 0
        self._last_warning = -1e9
        self._seen_added = -1e9
        self._grace_until = GRACE_ITERATIONS  # the first iterations after start-up
        # Per-hook statistics as lists in hook order, updated per iteration by C-level
        # map() calls (a Python loop over ten hook objects cost more than the iteration's
        # own bookkeeping): runs, total, max and last time of each hook, and its overruns.
        self._hook_runs = 0  # iterations that ran the hooks (every hook runs in each)
        self._hook_total = [0.0] * _N_HOOKS
        self._hook_max = [0.0] * _N_HOOKS
        self._hook_last = [0.0] * _N_HOOKS
        self._hook_overruns = [0] * _N_HOOKS
        self.configure()

    # ================================================================== configuration

    def configure(self) -> None:
        """Read the main-loop keys from the configuration (only while not running)."""
        cfg = self._config
        self.desired_period = (
            config_time(
                cfg, "/fawkes/mainapp/desired_loop_time", 33333, MAX_DESIRED_LOOP_TIME_US, "µs"
            )
            / 1e6
        )
        mtt = config_time(cfg, "/fawkes/mainapp/max_thread_time", 66666, MAX_THREAD_TIME_US, "µs")
        mtt /= 1e6
        self.max_thread_time = mtt if mtt > 0 else None
        warn = cfg.get_value("/fawkes/mainapp/enable_looptime_warnings", True) if cfg else True
        self.looptime_warnings = bool(warn)
        name = str(cfg.get_value("/fawkes/mainapp/executor", "threaded")) if cfg else "threaded"
        self.set_executor(name)

    def set_executor(self, name: str) -> None:
        """Switch between ``"threaded"`` and ``"inline"`` (keeps the registered threads).

        Raises:
            ValueError: For another name.
        """
        if name == self._executor_name:
            return
        if name not in ("threaded", "inline"):
            raise ValueError(f"/fawkes/mainapp/executor: unknown executor {name!r}")
        new: BlockedTimingExecutor = InlineExecutor() if name == "inline" else ThreadedExecutor()
        old = self._executor
        for hook, t in old.all_threads():
            new.add_thread(hook, t)
        self._executor = new
        if isinstance(old, ThreadedExecutor):
            old.close()
        self._executor_name = name

    def executor(self) -> BlockedTimingExecutor:
        """The executor, which is also the hook registry of BlockedTimingAspect."""
        return self._executor

    @property
    def executor_name(self) -> str:
        """``"threaded"`` or ``"inline"``."""
        return self._executor_name

    def add_thread(self, hook: WakeupHook, thread: Thread) -> None:
        """Register a blocked-timing thread (delegates to the executor)."""
        self._executor.add_thread(hook, thread)

    def remove_thread(self, thread: Thread) -> None:
        """Unregister a blocked-timing thread (delegates to the executor)."""
        self._executor.remove_thread(thread)

    def set_mainloop_thread(self, thread: Thread | None) -> None:
        """Let a MainLoopAspect thread run each iteration (None: run the hooks here)."""
        self._mainloop_thread = thread

    # ================================================================== iterations

    def iterate(self) -> None:
        """Run one iteration (all hooks, or the MainLoopAspect thread), then the gap tasks."""
        self._iterate(None)

    def _iterate(self, until: float | None) -> None:
        """:meth:`iterate`; with ``until`` (a ``perf_counter()`` time) the executor also sleeps
        until then before the gap tasks run (one wake-up of the loop's thread per period)."""
        with self._iter_lock:
            start = _perf()
            mt = self._mainloop_thread
            if mt is not None and mt.started():  # not before it started (init() may run)
                self._run_mainloop_thread(mt)
                self._record_iteration(_perf() - start, None)
            else:
                if until is None:
                    times, oks = self._executor.run_iteration(self.max_thread_time)
                    end = _perf()
                else:
                    times, oks, end = self._executor.run_padded(
                        self.max_thread_time, until, self._stop
                    )
                self._hook_runs += 1
                self._hook_total = list(map(_add, self._hook_total, times))
                self._hook_max = list(map(max, self._hook_max, times))
                self._hook_last = times
                if False in oks:
                    over = zip(self._hook_overruns, oks, strict=True)
                    self._hook_overruns = [n + (not ok) for n, ok in over]
                self._record_iteration(end - start, times)
        if not self._tasks.empty():
            self._run_tasks()

    def _run_mainloop_thread(self, thread: Thread) -> None:
        if self._executor_name == "inline":
            thread.run_inline()
            return
        done = threading.Event()
        if thread.wakeup_if_idle(lambda _t: done.set()):
            while not done.wait(_MAINLOOP_THREAD_POLL):
                if self._stop.is_set() or not thread.is_running():
                    break

    def _record_iteration(self, work: float, times: list[float] | None = None) -> None:
        self._iterations += 1
        ex = self._executor
        if ex.last_added != self._seen_added:  # threads were added: a new grace period
            self._seen_added = ex.last_added
            self._grace_until = self._iterations - 1 + GRACE_ITERATIONS
        self._loop_last = work
        self._loop_total += work
        if work > self._loop_max:
            self._loop_max = work
        period = self.desired_period
        if period > 0 and work > 1.1 * period:
            self._overruns += 1
            now = _perf()
            if self._iterations <= self._grace_until:
                _log.debug(
                    "main loop iteration took %.1f ms (desired %.1f ms) right after start-up "
                    "or a plugin load: not warned",
                    work * 1e3,
                    period * 1e3,
                )
            elif self.looptime_warnings and now - self._last_warning >= LOOPTIME_WARNING_INTERVAL:
                self._last_warning = now
                _log.warning(
                    "main loop iteration took %.1f ms, desired loop time is %.1f ms%s",
                    work * 1e3,
                    period * 1e3,
                    self._slowest(times),
                )
        if not self._first_iteration.is_set():
            self._first_iteration.set()

    def _slowest(self, times: list[float] | None) -> str:
        """``" (slowest: hook ACT 80.2 ms, its thread Nav 79.9 ms)"``: who took the time."""
        if not times:
            return ""
        i = max(range(len(times)), key=times.__getitem__)
        hook = list(WakeupHook)[i]
        text = f" (slowest: hook {hook.name} {times[i] * 1e3:.1f} ms"
        threads = self._executor.threads(hook)
        if threads:
            stats = [(t.statistics().last_loop_time, t.name) for t in threads]
            took, name = max(stats)
            text += f", its thread {name!r} {took * 1e3:.1f} ms"
        return text + ")"

    def step(self, n: int = 1) -> None:
        """Run ``n`` iterations back to back in the caller, without padding.

        Raises:
            RuntimeError: If the loop runs in its background thread.
        """
        if self._thread is not None and self._thread.is_alive():
            raise RuntimeError("step() is for a main loop that is not started; stop() it first")
        for _ in range(n):
            self.iterate()

    # ================================================================== gaps

    def _run_tasks(self) -> None:
        tasks = self._tasks
        if tasks.empty():  # the common case, without the cost of raising queue.Empty
            return
        while True:
            try:
                task = tasks.get_nowait()
            except queue.Empty:
                return
            task.run()

    def run_between_iterations(self, fn: Callable[[], R]) -> R:
        """Run ``fn`` in the gap between two iterations and return its result.

        From the loop's own thread, or while the loop is not running, ``fn`` runs at once
        (holding the iteration lock, so no ``step()`` overlaps). Otherwise it is queued and
        runs after the current iteration: a pending task always gets the next gap, also with
        ``desired_loop_time`` 0.
        """
        loop_thread = self._thread
        if loop_thread is None or not loop_thread.is_alive() or loop_thread.is_current():
            with self._iter_lock:
                return fn()
        task = _Task(fn)
        self._tasks.put(task)
        self._executor.interrupt()  # the loop's thread may be sleeping through its padding
        while not task.done.wait(_ALIVE_POLL):
            if not loop_thread.is_alive():
                # the loop ended before our gap: run it here, once, if nobody took it
                self._run_tasks()
        if task.error is not None:
            raise task.error
        return task.result  # type: ignore[no-any-return]

    # ================================================================== background loop

    def start(self) -> None:
        """Run the loop in a background thread; returns after the first iteration began."""
        if self._thread is not None and self._thread.is_alive():
            return
        self._stop.clear()
        self._first_iteration.clear()
        t = Service("fawkes-mainloop", self._run)
        self._thread = t
        t.start()
        self._first_iteration.wait(FIRST_ITERATION_TIMEOUT)

    def _run(self) -> None:
        # Written with few steps: the loop's thread runs this once per period, with a cold
        # cache each time (a step costs several times what it costs warm).
        stop = self._stop
        next_start = _perf()  # when the coming iteration is due
        last_start: float | None = None
        padded = False  # the executor pads (from the second iteration on: start() waits
        # for the first iteration's statistics)
        while not stop.is_set():
            now = _perf()
            period = self.desired_period
            if period > 0 and now > next_start + 0.1 * period:
                # Starting late (the previous iteration overran, or the wake-up from the
                # padding came late): re-synchronise the schedule to now instead of
                # shortening the next period to catch up.
                self._resyncs += 1
                next_start = now
            if last_start is not None:
                self._period_last = p = now - last_start
                self._period_total += p
                self._periods += 1
                if period > 0:
                    dev = abs(p - period)
                    self._jitter.append(dev)
                    self._jitter_total += dev
            last_start = now
            if not padded:
                padded = period > 0 and self._pad_in_executor and self._first_iteration.is_set()
            try:
                if padded:
                    self._iterate(next_start + period)
                else:
                    self.iterate()
            except Exception:  # noqa: BLE001 - main-loop boundary: logged, the loop goes on
                _log.exception("main loop iteration failed")
            if period <= 0:
                continue
            next_start += period
            # The rest of the period (all of it after the first iteration, or after a task
            # ended the executor's padding early): a task for the gap ends it early as well.
            while True:
                delay = next_start - _perf()
                if delay <= 0 or stop.is_set():
                    break
                if not self._pad_in_executor:
                    stop.wait(delay)
                    break
                if not self._executor.pad(delay, stop):
                    break
                self._run_tasks()
        self._run_tasks()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the background loop and join it (idempotent)."""
        self._stop.set()
        self._executor.interrupt()
        t = self._thread
        if t is not None:
            t.join(timeout)
        self._thread = None
        ex = self._executor
        if isinstance(ex, ThreadedExecutor) and (t is None or not t.is_alive()):
            with self._iter_lock:  # not while a step() runs elsewhere
                ex.close()

    def is_running(self) -> bool:
        """True while the background loop runs."""
        t = self._thread
        return t is not None and t.is_alive()

    def wait_first_iteration(self, timeout: float | None = None) -> bool:
        """Wait until the first iteration (of a start() or step()) ran."""
        return self._first_iteration.wait(timeout)

    # ================================================================== statistics

    def statistics(self) -> MainLoopStatistics:
        """A snapshot of the loop's statistics."""
        n = self._iterations
        jitter = sorted(self._jitter)
        p99 = jitter[min(len(jitter) - 1, int(0.99 * len(jitter)))] if jitter else 0.0
        ex = self._executor
        runs = self._hook_runs
        total, mx, last, over = (
            self._hook_total,
            self._hook_max,
            self._hook_last,
            self._hook_overruns,
        )
        hooks = tuple(
            HookStatistics(
                hook=h.name,
                threads=len(ex.threads(h)),
                runs=runs,
                last_time=last[i],
                mean_time=total[i] / runs if runs else 0.0,
                max_time=mx[i],
                overruns=over[i],
            )
            for i, h in enumerate(WakeupHook)
        )
        threads: list[ThreadTimingStatistics] = []
        for hook, t in ex.all_threads():
            ts = t.statistics()
            threads.append(
                ThreadTimingStatistics(
                    name=t.name,
                    hook=hook.name,
                    loops=ts.loops,
                    last_time=ts.last_loop_time,
                    mean_time=ts.mean_loop_time,
                    max_time=ts.max_loop_time,
                    overruns=ex.overruns(t),
                    exceptions=ts.exceptions,
                    failed=ts.failed,
                )
            )
        return MainLoopStatistics(
            running=self.is_running(),
            executor=self._executor_name,
            iterations=n,
            desired_period=self.desired_period,
            max_thread_time=self.max_thread_time or 0.0,
            last_loop_time=self._loop_last,
            mean_loop_time=self._loop_total / n if n else 0.0,
            max_loop_time=self._loop_max,
            last_period=self._period_last,
            mean_period=self._period_total / self._periods if self._periods else 0.0,
            jitter_mean=self._jitter_total / self._periods if self._periods else 0.0,
            jitter_p99=p99,
            jitter_max=jitter[-1] if jitter else 0.0,
            loop_time_overruns=self._overruns,
            resyncs=self._resyncs,
            hooks=hooks,
            threads=tuple(threads),
        )

"""Main-loop statistics as data: frozen dataclasses the CLI and the web view render."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["HookStatistics", "MainLoopStatistics", "ThreadTimingStatistics"]


@dataclass(frozen=True, slots=True)
class HookStatistics:
    """Timing of one hook over the iterations so far (seconds).

    Attributes:
        hook: The hook's name (``"THINK"``).
        threads: Number of threads registered at the hook.
        runs: How often the hook ran.
        last_time: Duration of its last run.
        mean_time: Mean duration.
        max_time: Longest duration.
        overruns: Runs in which a thread was late (max_thread_time exceeded or still busy).
    """

    hook: str
    threads: int
    runs: int
    last_time: float
    mean_time: float
    max_time: float
    overruns: int


@dataclass(frozen=True, slots=True)
class ThreadTimingStatistics:
    """Timing of one blocked-timing thread (seconds).

    Attributes:
        name: The thread's name.
        hook: The hook it runs at.
        loops: How many loops it ran.
        last_time: Duration of its last loop.
        mean_time: Mean loop duration.
        max_time: Longest loop.
        overruns: How often it was late for its hook.
        exceptions: Exceptions that escaped its loop.
        failed: Why the thread stopped on a failure (``SystemExit``/``KeyboardInterrupt`` in
            its loop), or None.
    """

    name: str
    hook: str
    loops: int
    last_time: float
    mean_time: float
    max_time: float
    overruns: int
    exceptions: int
    failed: str | None = None


@dataclass(frozen=True, slots=True)
class MainLoopStatistics:
    """The main loop's statistics (seconds).

    Attributes:
        running: True while the loop runs in its background thread.
        executor: ``"threaded"`` or ``"inline"``.
        iterations: Iterations run so far.
        desired_period: The desired loop time (0: as fast as possible).
        max_thread_time: The per-hook time budget (0: no limit).
        last_loop_time: Work time of the last iteration (without padding).
        mean_loop_time: Mean work time.
        max_loop_time: Longest work time.
        last_period: Start-to-start time of the last two iterations.
        mean_period: Mean start-to-start time.
        jitter_mean: Mean absolute deviation of the period from the desired period.
        jitter_p99: 99th percentile of that deviation (over the recent window).
        jitter_max: Largest deviation (over the recent window).
        loop_time_overruns: Iterations whose work took more than 1.1 times the desired period.
        resyncs: Iterations that started too late and re-synchronised the schedule.
        hooks: Per-hook statistics in hook order.
        threads: Per-thread statistics in hook order.
    """

    running: bool
    executor: str
    iterations: int
    desired_period: float
    max_thread_time: float
    last_loop_time: float
    mean_loop_time: float
    max_loop_time: float
    last_period: float
    mean_period: float
    jitter_mean: float
    jitter_p99: float
    jitter_max: float
    loop_time_overruns: int
    resyncs: int
    hooks: tuple[HookStatistics, ...]
    threads: tuple[ThreadTimingStatistics, ...]

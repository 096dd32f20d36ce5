"""The main loop (Fawkes' ``libs/baseapp`` main thread): hooks, executors, thread manager.

:class:`MainLoop` runs the ten :class:`WakeupHook` hooks in sense-think-act order every
iteration, through a threaded (Fawkes semantics) or inline (deterministic) executor, pads to
the desired period, and opens a gap between iterations for plugin loads. The
:class:`ThreadManager` adds threads with their aspects and removes them again.
"""

from fawkes.aspect.blocked_timing import WakeupHook
from fawkes.mainloop.executor import (
    BlockedTimingExecutor,
    HookRun,
    InlineExecutor,
    ThreadedExecutor,
)
from fawkes.mainloop.mainloop import MainLoop
from fawkes.mainloop.statistics import HookStatistics, MainLoopStatistics, ThreadTimingStatistics
from fawkes.mainloop.thread_manager import AbandonedThread, ThreadManager

__all__ = [
    "AbandonedThread",
    "BlockedTimingExecutor",
    "HookRun",
    "HookStatistics",
    "InlineExecutor",
    "MainLoop",
    "MainLoopStatistics",
    "ThreadManager",
    "ThreadTimingStatistics",
    "ThreadedExecutor",
    "WakeupHook",
]

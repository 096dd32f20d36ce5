"""Threads and syncpoints (Fawkes' ``libs/core/threading`` and ``libs/syncpoint``).

:class:`Thread` is the unit every plugin contributes; :class:`OpMode` says whether it loops on
its own or waits for wake-ups. :class:`SyncPointManager` hands out hierarchical
:class:`SyncPoint` objects that let threads wait for the threads producing their input.
:class:`Service` is the one start/stop/join of every other background thread of the framework
(network loops, workers, watchers).
"""

from fawkes._service import JOIN_TIMEOUT, Service, ServiceState, ServiceStatistics
from fawkes.core.opmode import OpMode
from fawkes.core.syncpoint import (
    WAIT_FOR_ALL,
    WAIT_FOR_ONE,
    SyncPoint,
    SyncPointStatistics,
    WakeupType,
)
from fawkes.core.syncpoint_manager import SyncPointManager
from fawkes.core.thread import DoneCallback, Thread, ThreadState, ThreadStatistics, WakeChannel

__all__ = [
    "JOIN_TIMEOUT",
    "WAIT_FOR_ALL",
    "WAIT_FOR_ONE",
    "DoneCallback",
    "OpMode",
    "Service",
    "ServiceState",
    "ServiceStatistics",
    "SyncPoint",
    "SyncPointManager",
    "SyncPointStatistics",
    "Thread",
    "ThreadState",
    "ThreadStatistics",
    "WakeChannel",
    "WakeupType",
]

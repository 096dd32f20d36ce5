"""Aspects (Fawkes' ``libs/aspect``): mixins that give threads framework services.

Combine them with :class:`fawkes.core.Thread`::

    class MyThread(Thread, BlockedTimingAspect, BlackBoardAspect, LoggingAspect):
        wakeup_hook = WakeupHook.THINK

The framework initialises every aspect (in the order of the bases) before ``init()`` and
finalises them in reverse after ``finalize()``; either all succeed or the thread never starts.
"""

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectManager, AspectResource, aspects_of
from fawkes.aspect.aspect_provider import AspectProviderAspect
from fawkes.aspect.blackboard import BlackBoardAspect
from fawkes.aspect.blocked_timing import BlockedTimingAspect, WakeupHook
from fawkes.aspect.clock import ClockAspect, TimeSourceAspect
from fawkes.aspect.configurable import ConfigurableAspect
from fawkes.aspect.logging import LoggingAspect
from fawkes.aspect.mainloop import MainLoopAspect
from fawkes.aspect.network import NetworkAspect
from fawkes.aspect.plugin_director import PluginDirectorAspect
from fawkes.aspect.syncpoint import SyncPointAspect, SyncPointManagerAspect
from fawkes.aspect.tf import TransformAspect, TransformAspectMode
from fawkes.aspect.thread_producer import ThreadProducerAspect
from fawkes.aspect.vision import VisionAspect, VisionMasterAspect
from fawkes.aspect.webview import WebviewAspect, WebviewNavEntry

__all__ = [
    "Aspect",
    "AspectIniFin",
    "AspectManager",
    "AspectProviderAspect",
    "AspectResource",
    "BlackBoardAspect",
    "BlockedTimingAspect",
    "ClockAspect",
    "ConfigurableAspect",
    "LoggingAspect",
    "MainLoopAspect",
    "NetworkAspect",
    "PluginDirectorAspect",
    "SyncPointAspect",
    "SyncPointManagerAspect",
    "ThreadProducerAspect",
    "TimeSourceAspect",
    "TransformAspect",
    "TransformAspectMode",
    "VisionAspect",
    "VisionMasterAspect",
    "WakeupHook",
    "WebviewAspect",
    "WebviewNavEntry",
    "aspects_of",
]

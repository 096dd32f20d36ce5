"""Process-isolated plugins (SPEC §16): a plugin's threads in a worker process of their own.

CPython threads share one interpreter lock; a CPU-bound plugin in a worker process runs on
another core, and a crash of its process cannot take the application down. Isolate a plugin
with ``/fawkes/plugins/<name>/isolated: true`` (or ``fawkes run --isolate NAME``); its code is
unchanged. See ``docs/isolation.md``.

- :class:`IsolationManager`: the application's side (one per Application).
- :class:`IsolatedPlugin`, :class:`WorkerProcess`: one worker and its handle.
- :class:`ProxyThread`, :class:`HookProxyThread`: a worker thread's stand-in in the main loop.
- :class:`Channel`: the framed local channel between the processes.
- :func:`check_aspects`, :data:`SUPPORTED_ASPECTS`: what a worker can offer its threads.
"""

from fawkes.isolation.channel import Channel, ChannelClosed
from fawkes.isolation.manager import (
    ISOLATED_KEY,
    IsolationManager,
    WorkerStatistics,
    isolated_key,
)
from fawkes.isolation.plugin_worker import IsolatedPlugin
from fawkes.isolation.process import WorkerProcess, WorkerResources, describe_exit, read_resources
from fawkes.isolation.providers import SUPPORTED_ASPECTS, check_aspects, unsupported_aspects
from fawkes.isolation.proxy import HookProxyThread, ProxyThread

__all__ = [
    "ISOLATED_KEY",
    "SUPPORTED_ASPECTS",
    "Channel",
    "ChannelClosed",
    "HookProxyThread",
    "IsolatedPlugin",
    "IsolationManager",
    "ProxyThread",
    "WorkerProcess",
    "WorkerResources",
    "WorkerStatistics",
    "check_aspects",
    "describe_exit",
    "isolated_key",
    "read_resources",
    "unsupported_aspects",
]

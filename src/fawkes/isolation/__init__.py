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

The names are imported on first use (PEP 562): a worker process (``python -m
fawkes.isolation.worker``) and ``fawkes run``, which starts the workers before it builds the
application, import this package without the blackboard, the main loop and the plugin
manager behind :class:`IsolationManager`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fawkes.isolation.channel import Channel, ChannelClosed
    from fawkes.isolation.manager import (
        ISOLATED_KEY,
        IsolationManager,
        WorkerStatistics,
        isolated_key,
    )
    from fawkes.isolation.plugin_worker import IsolatedPlugin
    from fawkes.isolation.process import (
        WorkerProcess,
        WorkerResources,
        describe_exit,
        read_resources,
    )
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

#: The module of each public name.
_HOME = {
    "Channel": "channel",
    "ChannelClosed": "channel",
    "ISOLATED_KEY": "manager",
    "IsolationManager": "manager",
    "WorkerStatistics": "manager",
    "isolated_key": "manager",
    "IsolatedPlugin": "plugin_worker",
    "WorkerProcess": "process",
    "WorkerResources": "process",
    "describe_exit": "process",
    "read_resources": "process",
    "SUPPORTED_ASPECTS": "providers",
    "check_aspects": "providers",
    "unsupported_aspects": "providers",
    "HookProxyThread": "proxy",
    "ProxyThread": "proxy",
}


def __getattr__(name: str) -> object:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})

"""The ``examples`` plugin: a writer, a reader and one thread per main-loop hook.

Load it with ``fawkes run -p examples`` (or ``app.plugin_manager.load("examples")``). It is
the smallest complete tour of the framework a plugin author sees, and the CLI tests drive it.

Threads, in the order they are initialised:

``ExampleWriterThread`` (``WORLDSTATE``; blackboard, logging)
    Opens ``TestInterface::Example`` for writing. Every iteration it first handles the
    queued messages, then counts ``test_uint`` up by one (the iteration counter; it wraps
    at 2**32) and writes the interface:

    - ``SetTestIntMessage``: ``test_int`` = the message's ``test_int`` (kept until the next
      such message; nothing else touches it),
    - ``SetTestStringMessage``: ``test_string`` = the message's ``test_string``,
    - ``CalculateMessage``: ``result`` = ``summand + addend``.

    So ``fawkes bb send TestInterface::Example SetTestIntMessage test_int=5`` followed by
    ``fawkes bb show TestInterface::Example`` shows ``test_int`` 5 and ``test_uint``
    still counting.

``ExampleReaderThread`` (``THINK``; blackboard, logging)
    Opens ``TestInterface::Example`` for reading and reads it every iteration. Every
    ``/examples/calculate_interval`` iterations (uint, default 30) it sends a
    ``CalculateMessage`` and watches ``result`` until the writer's answer arrives (a message
    round trip: the writer handles it in the next iteration's WORLDSTATE, the reader sees
    the sum at THINK of that iteration), logging the round trip at debug level. An answer
    that does not come within 10 iterations is logged as a warning and given up.

``ExampleHookThread[<HOOK>]`` (each of the other eight hooks; logging)
    Do nothing but log their hook at debug level, to show every hook running in order.

The plugin has no dependencies and keeps nothing open when it is unloaded.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.aspect import WakeupHook
from fawkes.plugin import Plugin
from fawkes.plugins.examples.threads import (
    INTERFACE_ID,
    ExampleHookThread,
    ExampleReaderThread,
    ExampleWriterThread,
    hook_thread,
)

if TYPE_CHECKING:
    from fawkes.core import Thread

__all__ = [
    "CALCULATE_INTERVAL_PATH",
    "INTERFACE_ID",
    "ExampleHookThread",
    "ExampleReaderThread",
    "ExampleWriterThread",
    "ExamplesPlugin",
]

#: Config path of the reader's message interval (in main-loop iterations).
CALCULATE_INTERVAL_PATH = "/examples/calculate_interval"

#: The hooks that get a do-nothing thread (all but the writer's and the reader's).
NOOP_HOOKS = tuple(h for h in WakeupHook if h not in (WakeupHook.WORLDSTATE, WakeupHook.THINK))


class ExamplesPlugin(Plugin):
    """Writer and reader of ``TestInterface::Example`` plus one no-op thread per hook."""

    description = (
        "Example: writer and reader of TestInterface::Example (messages round trip), "
        "one thread per main-loop hook"
    )

    def threads(self) -> list[Thread]:
        """The writer, the reader, and the eight hook threads."""
        interval = 30
        if self.config is not None:
            interval = int(self.config.get_uint(CALCULATE_INTERVAL_PATH, 30))
        return [
            ExampleWriterThread(),
            ExampleReaderThread(calculate_interval=interval),
            *(hook_thread(h) for h in NOOP_HOOKS),
        ]


PLUGIN = ExamplesPlugin

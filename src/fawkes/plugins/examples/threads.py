"""The threads of the ``examples`` plugin (see :mod:`fawkes.plugins.examples`).

``TestInterface`` is resolved through the interface registry when the threads start, so with
the C++ XML in ``/fawkes/interfaces/paths`` the plugin writes the type C++ peers know (same
hash); without, it is the bundled definition.
"""

from __future__ import annotations

from typing import Any, cast

from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, LoggingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.errors import NoWritingInstanceError

__all__ = [
    "INTERFACE_ID",
    "ExampleHookThread",
    "ExampleReaderThread",
    "ExampleWriterThread",
    "hook_thread",
]

#: The id of the interface the writer provides: ``TestInterface::Example``.
INTERFACE_ID = "Example"

#: Iterations the reader waits for the answer to a CalculateMessage before giving up.
ANSWER_TIMEOUT = 10

_UINT32 = 1 << 32


class ExampleWriterThread(Thread, BlockedTimingAspect, BlackBoardAspect, LoggingAspect):
    """Writes ``TestInterface::Example``: handles its messages, counts ``test_uint`` up."""

    wakeup_hook = WakeupHook.WORLDSTATE

    def __init__(self) -> None:
        super().__init__(name="ExampleWriterThread")
        self.messages_handled = 0

    def init(self) -> None:
        """Open the interface for writing and publish its first state."""
        types = self.blackboard.interface_types
        iface: Any = self.blackboard.open_for_writing(types.get("TestInterface"), INTERFACE_ID)
        self.iface: Any = iface
        iface.test_string = "hello from examples"
        iface.write()
        self.logger.log_info(self.name, f"writing {iface.uid()}")

    def loop(self) -> None:
        """Handle the queued messages, count the iteration, write."""
        iface = self.iface
        for msg in iface.messages():
            self.messages_handled += 1
            kind = msg.type_name()
            if kind == "SetTestIntMessage":
                iface.test_int = msg.test_int
                self.logger.log_info(self.name, f"test_int = {msg.test_int}")
            elif kind == "SetTestStringMessage":
                iface.test_string = msg.test_string
                self.logger.log_info(self.name, f"test_string = {msg.test_string!r}")
            elif kind == "CalculateMessage":
                iface.result = _int32(msg.summand + msg.addend)
                self.logger.log_debug(
                    self.name, f"result = {msg.summand} + {msg.addend} = {iface.result}"
                )
        iface.test_uint = (iface.test_uint + 1) % _UINT32
        iface.write()

    def finalize(self) -> None:
        """Close the interface."""
        self.blackboard.close(self.iface)


class ExampleReaderThread(Thread, BlockedTimingAspect, BlackBoardAspect, LoggingAspect):
    """Reads ``TestInterface::Example`` and now and then asks the writer to add two numbers.

    Args:
        calculate_interval: Send a ``CalculateMessage`` every this many iterations (0: never).

    Attributes:
        round_trips: How many answers arrived so far.
    """

    wakeup_hook = WakeupHook.THINK

    def __init__(self, calculate_interval: int = 30) -> None:
        super().__init__(name="ExampleReaderThread")
        self.calculate_interval = calculate_interval
        self.round_trips = 0
        self._iterations = 0
        self._expected: int | None = None
        self._sent_at = 0

    def init(self) -> None:
        """Open the interface for reading."""
        self.iface: Any = self.blackboard.open_for_reading(
            self.blackboard.interface_types.get("TestInterface"), INTERFACE_ID
        )

    def loop(self) -> None:
        """Read; check for the answer; send the next question when it is time."""
        self._iterations += 1
        iface = self.iface
        iface.read()
        if self._expected is not None:
            waited = self._iterations - self._sent_at
            if iface.result == self._expected:
                self.round_trips += 1
                self.logger.log_debug(
                    self.name,
                    f"round trip {self.round_trips}: result {iface.result} "
                    f"after {waited} iteration(s)",
                )
                self._expected = None
            elif waited > ANSWER_TIMEOUT:
                self.logger.log_warn(
                    self.name, f"no answer to CalculateMessage after {waited} iterations"
                )
                self._expected = None
        every = self.calculate_interval
        if self._expected is None and every > 0 and self._iterations % every == 0:
            self._ask(iface)

    def _ask(self, iface: Any) -> None:
        summand, addend = self._iterations % 1_000_000, 1000
        if iface.result == summand + addend:
            addend += 1  # make sure the answer changes result, so it can be seen
        try:
            iface.msgq_enqueue(iface.CalculateMessage(summand=summand, addend=addend))
        except NoWritingInstanceError:
            return  # no writer right now; ask again next interval
        self._expected = summand + addend
        self._sent_at = self._iterations

    def finalize(self) -> None:
        """Close the interface."""
        self.blackboard.close(self.iface)


class ExampleHookThread(Thread, BlockedTimingAspect, LoggingAspect):
    """Does nothing at its hook but log that it ran (at debug level).

    Subclasses set ``wakeup_hook``; :func:`hook_thread` makes one per hook.
    """

    def loop(self) -> None:
        """Log the hook."""
        hook = self.wakeup_hook
        self.logger.log_debug(self.name, f"{hook.name if hook is not None else '?'} hook")


_hook_classes: dict[WakeupHook, type[ExampleHookThread]] = {}


def hook_thread(hook: WakeupHook) -> ExampleHookThread:
    """A new do-nothing thread named ``ExampleHookThread[<HOOK>]`` woken at ``hook``."""
    cls = _hook_classes.get(hook)
    if cls is None:
        cls = cast(
            "type[ExampleHookThread]",
            type(
                f"ExampleHookThread_{hook.name}",
                (ExampleHookThread,),
                {"wakeup_hook": hook, "__module__": __name__},
            ),
        )
        _hook_classes[hook] = cls
    return cls(name=f"ExampleHookThread[{hook.name}]")


def _int32(v: int) -> int:
    """``v`` wrapped into the int32 range (as C++ Fawkes' int addition would)."""
    return (v + (1 << 31)) % _UINT32 - (1 << 31)

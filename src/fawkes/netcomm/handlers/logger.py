"""``NetworkLoggerHandler``: log records to subscribed clients (component 4, ``fflogview``).

A client sends ``SUBSCRIBE`` and from then on gets one ``LOGMESSAGE`` per record at or above
the Logger's level; a record with an exception is followed by one frame per line of the
exception text, each with the exception bit (as C++ sends the messages of an exception).
``UNSUBSCRIBE`` ends the subscription (C++ ``fflogview`` never sends it, it just
disconnects, which also ends it).
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING

from fawkes.netcomm.frame import Frame, encode_frame
from fawkes.netcomm.handler import FawkesNetworkHandler
from fawkes.netcomm.ids import ComponentId, LoggerMsg
from fawkes.netcomm.log_messages import LogMessage, level_to_wire

if TYPE_CHECKING:
    from fawkes.logging.logger import Logger
    from fawkes.logging.record import LogRecord
    from fawkes.netcomm.server import FawkesNetworkServer

__all__ = ["NetworkLoggerHandler"]

_log = logging.getLogger("fawkes.netcomm")


class NetworkLoggerHandler(FawkesNetworkHandler):
    """Sends the records of a fawkes-py Logger to subscribed clients.

    Args:
        logger: Anything with ``add_listener(cb)``/``remove_listener(cb)`` calling ``cb``
            with :class:`~fawkes.logging.LogRecord` objects (a :class:`~fawkes.logging.Logger`).
        server: The server to send through.
    """

    component_id = ComponentId.NETWORKLOGGER

    def __init__(self, logger: Logger, server: FawkesNetworkServer) -> None:
        self._logger = logger
        self._server = server
        self._subscribers: frozenset[int] = frozenset()
        self._lock = threading.Lock()
        logger.add_listener(self._on_record)

    def subscribers(self) -> frozenset[int]:
        """Ids of the subscribed clients."""
        return self._subscribers

    def handle_frame(self, client_id: int, frame: Frame) -> None:
        """``SUBSCRIBE`` / ``UNSUBSCRIBE``; anything else is ignored."""
        with self._lock:
            if frame.msgid == LoggerMsg.SUBSCRIBE:
                self._subscribers = self._subscribers | {client_id}
            elif frame.msgid == LoggerMsg.UNSUBSCRIBE:
                self._subscribers = self._subscribers - {client_id}
            else:
                _log.debug("network logger: ignoring message %d", frame.msgid)

    def client_disconnected(self, client_id: int) -> None:
        """Forget the client's subscription."""
        with self._lock:
            self._subscribers = self._subscribers - {client_id}

    def shutdown(self) -> None:
        """Stop listening to the Logger."""
        self._logger.remove_listener(self._on_record)
        self._subscribers = frozenset()

    def _on_record(self, record: LogRecord) -> None:
        subscribers = self._subscribers
        if not subscribers:
            return
        level = level_to_wire(record.level)
        sec, usec = record.time.sec, record.time.usec
        comp = record.component
        frames = [
            encode_frame(
                ComponentId.NETWORKLOGGER,
                LoggerMsg.LOGMESSAGE,
                LogMessage(level, False, sec, usec, comp, record.message).encode(),
            )
        ]
        if record.exception:
            for line in record.exception.splitlines():
                if line.strip():
                    frames.append(
                        encode_frame(
                            ComponentId.NETWORKLOGGER,
                            LoggerMsg.LOGMESSAGE,
                            LogMessage(level, True, sec, usec, comp, line).encode(),
                        )
                    )
        for client in subscribers:
            for data in frames:
                if not self._server.send_raw(client, data):
                    break

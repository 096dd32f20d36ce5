"""The per-client and per-interface state of the WebSocket hub (see :mod:`fawkes.webview.hub`)."""

from __future__ import annotations

import asyncio
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.logging.level import LogLevel

__all__ = [
    "LIST_EVERY",
    "MAX_LOG_BACKLOG",
    "MAX_MESSAGE",
    "MAX_UIDS",
    "RETRY_OPEN",
    "STATS_EVERY",
    "TICK",
    "Client",
    "Subscription",
]

#: Seconds between two ticks of the hub (so at most 10 updates per second).
TICK = 0.1
#: Ticks between statistics messages (2 Hz).
STATS_EVERY = 5
#: Ticks between checks of the interface and plugin lists (1 Hz).
LIST_EVERY = 10
#: Seconds between attempts to open a missing interface.
RETRY_OPEN = 1.0
#: Interfaces one client may subscribe to.
MAX_UIDS = 64
#: Largest request (characters) a client may send.
MAX_MESSAGE = 64 * 1024
#: Log records kept for a slow client (and the largest backlog).
MAX_LOG_BACKLOG = 500


class Client:
    """What one WebSocket client wants, and what waits to be sent to it (coalesced)."""

    __slots__ = (
        "interfaces",
        "log_level",
        "log_skip",
        "logs",
        "pending",
        "plugins",
        "stats",
        "uids",
        "wake",
    )

    def __init__(self) -> None:
        self.uids: set[str] = set()
        self.log_level: LogLevel | None = None
        self.stats = False
        self.interfaces = False
        self.plugins = False
        self.pending: dict[str, dict[str, object]] = {}
        self.logs: list[dict[str, object]] = []
        self.log_skip: set[int] = set()
        self.wake = asyncio.Event()

    def push(self, key: str, message: dict[str, object]) -> None:
        self.pending[key] = message
        self.wake.set()

    def push_logs(self, records: list[dict[str, object]]) -> None:
        self.logs.extend(records)
        if len(self.logs) > MAX_LOG_BACKLOG:
            del self.logs[: len(self.logs) - MAX_LOG_BACKLOG]
        self.wake.set()

    def take(self) -> list[dict[str, object]]:
        out = list(self.pending.values())
        self.pending.clear()
        if self.logs:
            out.append({"type": "log", "records": self.logs})
            self.logs = []
        return out


class Subscription:
    """One subscribed interface: its shared reader and the last data message."""

    __slots__ = ("last", "missing_sent", "reader", "retry_at")

    def __init__(self) -> None:
        self.reader: Interface | None = None
        self.last: dict[str, object] | None = None
        self.retry_at = 0.0
        self.missing_sent = False

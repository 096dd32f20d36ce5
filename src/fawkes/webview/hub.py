"""``Hub``: the WebSocket ``/api/ws`` that streams interface data, log records and statistics.

A client subscribes to what it shows::

    {"op": "subscribe", "uids": ["Position3DInterface::Pose"]}
    {"op": "unsubscribe", "uids": ["Position3DInterface::Pose"]}
    {"op": "log", "level": "info", "backlog": 300}   (null stops the log stream)
    {"op": "stats", "enable": true}
    {"op": "interfaces", "enable": true}    (the interface list, sent when it changes)
    {"op": "plugins", "enable": true}       (the plugin list, sent when a plugin comes or goes)

and gets ``{"type": "data", "uid", "timestamp", "data"}``, ``{"type": "missing", "uid"}``,
``{"type": "log", "records"}`` (with ``"backlog": true`` first: the cached records,
newest first, then live records oldest first, none twice), ``{"type": "stats", "stats"}``,
``{"type": "interfaces", "interfaces"}``, ``{"type": "plugins", "plugins"}`` or
``{"type": "error", "error"}``.

Everything runs in the server's event loop: one tick every 0.1 s reads the subscribed
interfaces (one reader per interface, shared by all clients; only interfaces someone
subscribed to are read) and sends what changed. Log records arrive in the logging thread and
are only appended to a thread-safe deque there; the tick hands them on. Per client, data of
one interface is coalesced (a slow client gets the newest values, not a backlog). With no
client connected, the hub does nothing at all.
"""

from __future__ import annotations

import asyncio
import collections
import json
import logging
import time
from typing import TYPE_CHECKING, Any

from starlette.websockets import WebSocket, WebSocketDisconnect

from fawkes.errors import FawkesError
from fawkes.logging.level import LogLevel
from fawkes.webview._hub_state import (
    LIST_EVERY,
    MAX_LOG_BACKLOG,
    MAX_MESSAGE,
    MAX_UIDS,
    RETRY_OPEN,
    STATS_EVERY,
    TICK,
    Client,
    Subscription,
)
from fawkes.webview._plain import plain

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.logging.record import LogRecord
    from fawkes.webview.services import WebviewServices

__all__ = ["MAX_MESSAGE", "Hub"]

_log = logging.getLogger("fawkes.webview")


class Hub:
    """Streams blackboard data, log records and statistics to WebSocket clients.

    Args:
        services: What the web view reads.
        stats: Returns the statistics as a dict (or None).
        plugins: Returns the plugin list.
    """

    def __init__(
        self,
        services: WebviewServices,
        stats: Any = None,
        plugins: Any = None,
    ) -> None:
        self._services = services
        self._stats_fn = stats
        self._plugins_fn = plugins
        self._clients: set[Client] = set()
        self._subs: dict[str, Subscription] = {}
        self._task: asyncio.Task[None] | None = None
        self._log_queue: collections.deque[LogRecord] = collections.deque(maxlen=2000)
        self._log_on = False
        self._plugins_dirty = True
        self._plugin_listening = False
        self._ticks = 0
        self._last_list: list[Any] | None = None
        self._closing = False

    # ------------------------------------------------------------------ counts (for tests)

    def clients(self) -> int:
        """Connected clients."""
        return len(self._clients)

    def open_readers(self) -> int:
        """Readers the hub holds now."""
        return sum(1 for s in self._subs.values() if s.reader is not None)

    # ------------------------------------------------------------------ the endpoint

    async def endpoint(self, ws: WebSocket) -> None:
        """Serve one WebSocket client until it goes away or the server stops."""
        await ws.accept()
        if self._closing:
            await ws.close(1001)
            return
        client = Client()
        self._clients.add(client)
        self._ensure_running()
        sender = asyncio.create_task(self._send_loop(ws, client))
        try:
            await self._receive_loop(ws, client)
        finally:
            sender.cancel()
            try:
                await sender
            except asyncio.CancelledError:
                pass
            except Exception:  # noqa: BLE001 - the sender ends with its connection: logged
                _log.debug("web view: a WebSocket sender ended with an error", exc_info=True)
            self._clients.discard(client)
            self._drop_unused()
            if not self._clients:
                await self._stop_ticking()

    async def _receive_loop(self, ws: WebSocket, client: Client) -> None:
        while True:
            try:
                text = await ws.receive_text()
            except (WebSocketDisconnect, RuntimeError, KeyError):
                return
            try:
                self._handle(client, text)
            except ValueError as e:
                client.push("error", {"type": "error", "error": str(e)})
            except Exception as e:  # noqa: BLE001 - bad input must never take the server down: logged
                _log.exception("web view: handling a WebSocket request failed")
                client.push("error", {"type": "error", "error": f"internal error: {e}"})

    async def _send_loop(self, ws: WebSocket, client: Client) -> None:
        while True:
            await client.wake.wait()
            client.wake.clear()
            for message in client.take():
                await ws.send_text(json.dumps(message, allow_nan=False))

    # ------------------------------------------------------------------ requests

    def _handle(self, client: Client, text: str) -> None:
        if len(text) > MAX_MESSAGE:
            raise ValueError(f"request of {len(text)} characters exceeds {MAX_MESSAGE}")
        try:
            req = json.loads(text)
        except (ValueError, RecursionError) as e:
            raise ValueError(f"request is not valid JSON: {e}") from None
        if not isinstance(req, dict):
            raise ValueError("request must be a JSON object with an 'op'")
        op = req.get("op")
        if op in ("subscribe", "unsubscribe"):
            uids = req.get("uids")
            if not isinstance(uids, list) or not all(isinstance(u, str) for u in uids):
                raise ValueError(f"{op}: 'uids' must be a list of 'Type::id' strings")
            if op == "subscribe":
                self._subscribe(client, uids)
            else:
                client.uids.difference_update(uids)
                self._drop_unused()
        elif op == "log":
            level = req.get("level")
            backlog = req.get("backlog", 0)
            if isinstance(backlog, bool) or not isinstance(backlog, int):
                raise ValueError("log: 'backlog' must be a number of records")
            client.log_level = None if level is None else LogLevel.parse(level)
            self._update_log_listener()
            if client.log_level is not None and backlog > 0:
                self._send_backlog(client, min(backlog, MAX_LOG_BACKLOG))
        elif op in ("stats", "interfaces", "plugins"):
            enable = req.get("enable", True)
            if not isinstance(enable, bool):
                raise ValueError(f"{op}: 'enable' must be true or false")
            setattr(client, op, enable)
            if enable and op == "stats":
                self._send_stats([client])
            elif enable and op == "interfaces":
                client.push("interfaces", self._interfaces_message()[1])
            elif enable and op == "plugins":
                self._listen_plugins()
                self._send_plugins([client])
        else:
            raise ValueError(
                f"unknown op {op!r} (subscribe, unsubscribe, log, stats, interfaces, plugins)"
            )

    def _subscribe(self, client: Client, uids: list[str]) -> None:
        for uid in uids:
            if "::" not in uid:
                raise ValueError(f"subscribe: {uid!r} is not a 'Type::id' uid")
        if len(client.uids | set(uids)) > MAX_UIDS:
            raise ValueError(f"subscribe: at most {MAX_UIDS} interfaces per client")
        for uid in uids:
            client.uids.add(uid)
            sub = self._subs.get(uid)
            if sub is None:
                sub = self._subs[uid] = Subscription()
                self._poll(uid, sub, time.monotonic())
            elif sub.last is not None:
                client.push("data:" + uid, sub.last)
            elif sub.missing_sent:
                client.push("data:" + uid, {"type": "missing", "uid": uid})

    # ------------------------------------------------------------------ ticking

    def _ensure_running(self) -> None:
        if self._task is None or self._task.done():
            self._task = asyncio.create_task(self._tick_loop())

    async def _stop_ticking(self) -> None:
        task, self._task = self._task, None
        if task is not None:
            task.cancel()
            try:
                await task
            except asyncio.CancelledError:
                pass
            except Exception:  # noqa: BLE001 - the tick loop's own bug: logged, the hub stops
                _log.exception("web view: the hub's tick loop failed")
        self.release()

    async def _tick_loop(self) -> None:
        while True:
            await asyncio.sleep(TICK)
            try:
                self._tick()
            except Exception:  # noqa: BLE001 - hub tick boundary: logged, the hub goes on
                _log.exception("web view: hub tick failed")

    def _tick(self) -> None:
        self._ticks += 1
        now = time.monotonic()
        for uid, sub in list(self._subs.items()):
            self._poll(uid, sub, now)
        if self._log_queue:
            self._send_logs()
        if self._ticks % STATS_EVERY == 0:
            wanted = [c for c in self._clients if c.stats]
            if wanted:
                self._send_stats(wanted)
        if self._ticks % LIST_EVERY == 0:
            wanted = [c for c in self._clients if c.interfaces]
            if wanted:
                changed, message = self._interfaces_message()
                if changed:
                    for c in wanted:
                        c.push("interfaces", message)
            if self._plugins_dirty:
                wanted = [c for c in self._clients if c.plugins]
                if wanted:
                    self._send_plugins(wanted)

    def _poll(self, uid: str, sub: Subscription, now: float) -> None:
        bb = self._services.blackboard
        reader = sub.reader
        if reader is None:
            if now < sub.retry_at:
                return
            sub.retry_at = now + RETRY_OPEN
            reader = self._open(uid)
            if reader is None:
                if not sub.missing_sent:
                    sub.missing_sent = True
                    sub.last = None
                    self._fan_out(uid, {"type": "missing", "uid": uid})
                return
            sub.reader = reader
            sub.missing_sent = False
            first = True
        else:
            first = False
        try:
            if not reader.has_writer() and reader.num_readers() <= 1:
                # Only this reader keeps the interface alive: let it go, look again later.
                bb.close(reader)
                sub.reader = None
                sub.retry_at = now + RETRY_OPEN
                return
            reader.read()
        except (FawkesError, OSError):  # the writer's side went away: opened again later
            _log.debug("web view: reading %s failed", uid, exc_info=True)
            sub.reader = None
            return
        if first or reader.refreshed() or reader.changed():
            message = {
                "type": "data",
                "uid": uid,
                "timestamp": reader.timestamp().to_float(),
                "data": plain(reader.to_dict()),
            }
            sub.last = message
            self._fan_out(uid, message)

    def _open(self, uid: str) -> Interface | None:
        type_name, _, ident = uid.partition("::")
        bb = self._services.blackboard
        try:
            infos = bb.list(type_name, ident)
            if not infos or not (infos[0].has_writer or infos[0].num_readers > 0):
                return None
            opened = bb.open_multiple_for_reading(type_name, ident, self._services.owner)
        except (FawkesError, ValueError, OSError):  # a bad uid, gone or another definition
            _log.debug("web view: opening %s failed", uid, exc_info=True)
            return None
        for extra in opened[1:]:
            bb.close(extra)
        return opened[0] if opened else None

    def _fan_out(self, uid: str, message: dict[str, object]) -> None:
        for c in self._clients:
            if uid in c.uids:
                c.push("data:" + uid, message)

    def _drop_unused(self) -> None:
        wanted: set[str] = set()
        for c in self._clients:
            wanted |= c.uids
        for uid in [u for u in self._subs if u not in wanted]:
            sub = self._subs.pop(uid)
            if sub.reader is not None:
                self._close_reader(sub.reader)
        self._update_log_listener()

    def _close_reader(self, reader: Interface) -> None:
        try:
            self._services.blackboard.close(reader)
        except (FawkesError, OSError):  # the blackboard went away meanwhile
            _log.debug("web view: closing %s failed", reader.uid(), exc_info=True)

    # ------------------------------------------------------------------ log, stats, lists

    def _on_log(self, record: LogRecord) -> None:
        """Log listener (runs in the logging thread): only queue the record."""
        if self._log_on:
            self._log_queue.append(record)

    def _update_log_listener(self) -> None:
        want = any(c.log_level is not None for c in self._clients)
        if want == self._log_on:
            return
        logger = self._services.root_logger()
        self._log_on = want
        try:
            if want:
                logger.add_listener(self._on_log)
            else:
                logger.remove_listener(self._on_log)
                self._log_queue.clear()
        except Exception:  # noqa: BLE001 - logged, the hub goes on
            _log.exception("web view: (un)registering the log listener failed")

    def _send_backlog(self, client: Client, n: int) -> None:
        """The cached records (newest first); live ones already queued are not sent again.

        The listener is registered before the cache is read, so a record logged meanwhile
        is in both; the cache target and the listener get the same ``LogRecord`` object.
        """
        logger = self._services.root_logger()
        cache = getattr(logger, "cache_target", None)
        records = cache.records(n, min_level=client.log_level) if cache is not None else []
        client.logs = []
        client.log_skip = {id(r) for r in records}
        redact = self._services.redact_record
        client.push(
            "log-backlog",
            {"type": "log", "backlog": True, "records": [redact(r.to_dict()) for r in records]},
        )

    def _send_logs(self) -> None:
        records = []
        while self._log_queue:
            records.append(self._log_queue.popleft())
        for c in self._clients:
            level = c.log_level
            if level is None:
                continue
            redact = self._services.redact_record
            skip, c.log_skip = c.log_skip, set()
            chosen = [
                redact(r.to_dict()) for r in records if r.level >= level and id(r) not in skip
            ]
            if chosen:
                c.push_logs(chosen)

    def _send_stats(self, clients: list[Client]) -> None:
        stats = self._stats_fn() if self._stats_fn is not None else None
        if stats is None:
            return
        message = {"type": "stats", "time": time.time(), "stats": plain(stats)}
        for c in clients:
            c.push("stats", message)

    def _interfaces_message(self) -> tuple[bool, dict[str, object]]:
        from fawkes.webview.api_blackboard import info_dict

        owner = self._services.owner
        infos = [info_dict(i, owner) for i in self._services.blackboard.list_all()]
        shape = [(i["uid"], i["writer"], i["readers"]) for i in infos]
        changed = shape != self._last_list
        self._last_list = shape
        return changed, {"type": "interfaces", "interfaces": infos}

    def _listen_plugins(self) -> None:
        if not self._plugin_listening:
            self._plugin_listening = True
            self._services.plugin_manager.add_listener(self)

    def plugin_loaded(self, name: str) -> None:
        """Plugin listener: the plugin list changed (runs in the main loop's gap)."""
        self._plugins_dirty = True

    def plugin_unloaded(self, name: str) -> None:
        """Plugin listener: the plugin list changed (runs in the main loop's gap)."""
        self._plugins_dirty = True

    def _send_plugins(self, clients: list[Client]) -> None:
        self._plugins_dirty = False
        if self._plugins_fn is None:
            return
        message = {"type": "plugins", "plugins": self._plugins_fn()}
        for c in clients:
            c.push("plugins", message)

    # ------------------------------------------------------------------ shutdown

    def release(self) -> None:
        """Close every reader and unregister every listener (the hub can start again)."""
        for sub in self._subs.values():
            if sub.reader is not None:
                self._close_reader(sub.reader)
                sub.reader = None
        if not self._clients:
            self._subs.clear()
        if self._log_on and not self._clients:
            self._update_log_listener()
        if self._plugin_listening and not self._clients:
            self._plugin_listening = False
            try:
                self._services.plugin_manager.remove_listener(self)
            except Exception:  # noqa: BLE001 - cleanup: logged, the hub still stops
                _log.debug("web view: removing the plugin listener failed", exc_info=True)

    def close(self) -> None:
        """Refuse new clients and release everything (after the server stopped)."""
        self._closing = True
        self._clients.clear()
        self._update_log_listener()
        self.release()

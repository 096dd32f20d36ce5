"""``PluginNetworkHandler``: the plugin manager over the network (component 1, ``ffplugin``).

Requests and replies as recorded from Fawkes 1.3 (PROTOCOL-NOTES §4): ``LOAD`` → ``LOADED`` or
``LOAD_FAILED`` (the reason goes to the log), loading a loaded plugin is a success, unloading a
plugin that is not loaded is a success (``UNLOADED``), a veto gives ``UNLOAD_FAILED``;
``LIST_AVAIL`` → ``AVAIL_LIST`` (name and description alternating), ``LIST_LOADED`` →
``LOADED_LIST``; watchers (``SUBSCRIBE_WATCH``) get ``LOADED``/``UNLOADED`` whenever a plugin
is loaded or unloaded by anyone.

Loading and unloading wait for a gap between main-loop iterations, so requests run in the
handler's own worker thread, one after another in arrival order (replies to one client keep
the order of its requests); the network thread never blocks on them.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Collection
from typing import TYPE_CHECKING, Any

from fawkes._service import Service
from fawkes.errors import PluginError
from fawkes.netcomm.frame import Frame
from fawkes.netcomm.handler import FawkesNetworkHandler
from fawkes.netcomm.ids import ComponentId, PluginMsg
from fawkes.netcomm.plugin_messages import (
    PluginAvailListMessage,
    PluginListMessage,
    PluginNameMessage,
)

if TYPE_CHECKING:
    from fawkes.netcomm.server import FawkesNetworkServer

__all__ = ["LOG_COMPONENT", "PluginNetworkHandler"]

_log = logging.getLogger("fawkes.netcomm")

#: The component name of this handler's log messages (as in C++).
LOG_COMPONENT = "PluginNetworkHandler"
_CID = ComponentId.PLUGINMANAGER
#: How long :meth:`PluginNetworkHandler.shutdown` waits for a request still running (seconds):
#: a load or unload waits for a main-loop gap, which cannot come while the main loop itself
#: stops the handler; the worker then ends on its own right after that request.
_SHUTDOWN_JOIN = 2.0


def _quiet(exc: BaseException) -> BaseException:
    """A plugin error as C++ logs it: its message lines, without our call stack."""
    if isinstance(exc, PluginError):
        exc.__suppress_context__ = True
        return exc.with_traceback(None)
    return exc


class _StdlibLog:
    """Fawkes-style log calls on the stdlib logger (when no fawkes Logger is given)."""

    def log_info(self, component: str, message: str, *args: object) -> None:
        _log.info(f"{component}: {message}", *args)

    def log_error(self, component: str, message: str, *args: object) -> None:
        _log.error(f"{component}: {message}", *args)

    def log_exception(self, component: str, exc: BaseException, message: object = None) -> None:
        _log.error("%s: %s", component, message or exc, exc_info=exc)


class PluginNetworkHandler(FawkesNetworkHandler):
    """Serves a :class:`~fawkes.plugin.PluginManager` to network clients.

    Args:
        plugin_manager: The plugin manager (``load``, ``unload``, ``loaded``, ``available``,
            ``add_listener``, ``remove_listener``).
        server: The server to send through.
        logger: Where "Loading plugin ..." and failures are logged (an object with
            ``log_info``/``log_error``/``log_exception``, e.g. a thread's ``self.logger``);
            None logs to the stdlib logger ``fawkes.netcomm``.
        protected: Plugins that cannot be unloaded over the network (the plugin running this
            server: unloading it would cut the connection the request came on).
    """

    component_id = _CID

    def __init__(
        self,
        plugin_manager: Any,
        server: FawkesNetworkServer,
        logger: object = None,
        protected: Collection[str] = (),
    ) -> None:
        self._pm = plugin_manager
        self._server = server
        self._logger: Any = logger if logger is not None else _StdlibLog()
        self._protected = frozenset(protected)
        self._watchers: frozenset[int] = frozenset()
        self._lock = threading.Lock()
        self._requests: queue.SimpleQueue[tuple[int, int, str] | None] = queue.SimpleQueue()
        self._worker = Service(
            "fawkesnet-plugin-requests",
            self._work,
            wake=lambda: self._requests.put(None),
            join_timeout=_SHUTDOWN_JOIN,
        )
        self._worker.start()
        plugin_manager.add_listener(self)

    # ------------------------------------------------------------------ plugin listener

    def plugin_loaded(self, name: str) -> None:
        """Tell the watchers."""
        self._notify(PluginMsg.LOADED, name)

    def plugin_unloaded(self, name: str) -> None:
        """Tell the watchers."""
        self._notify(PluginMsg.UNLOADED, name)

    def _notify(self, msgid: int, name: str) -> None:
        watchers = self._watchers
        if watchers:
            try:
                payload = PluginNameMessage(name).encode()
            except ValueError:
                _log.warning("plugin name %r is too long to be sent to watchers", name)
                return
            self._server.broadcast(_CID, msgid, payload, watchers)

    # ------------------------------------------------------------------ frames

    def handle_frame(self, client_id: int, frame: Frame) -> None:
        """Queue a request for the worker; (un)subscribe watchers at once."""
        m = frame.msgid
        if m == PluginMsg.SUBSCRIBE_WATCH:
            with self._lock:
                self._watchers = self._watchers | {client_id}
        elif m == PluginMsg.UNSUBSCRIBE_WATCH:
            with self._lock:
                self._watchers = self._watchers - {client_id}
        elif m in (PluginMsg.LOAD, PluginMsg.UNLOAD):
            name = PluginNameMessage.decode(frame.payload).name
            self._requests.put((client_id, m, name))
        elif m in (PluginMsg.LIST_AVAIL, PluginMsg.LIST_LOADED):
            self._requests.put((client_id, m, ""))
        else:
            _log.debug("plugin handler: ignoring message %d from client %d", m, client_id)

    def client_disconnected(self, client_id: int) -> None:
        """Forget the client as a watcher."""
        with self._lock:
            self._watchers = self._watchers - {client_id}

    # ------------------------------------------------------------------ worker

    def _work(self) -> None:
        while True:
            req = self._requests.get()
            if req is None:
                return
            try:
                self._serve(*req)
            except Exception:  # noqa: BLE001 - request boundary: logged, the handler goes on
                _log.exception("plugin request %r failed", req)

    def _reply(self, client_id: int, msgid: int, payload: bytes = b"") -> None:
        self._server.send(client_id, _CID, msgid, payload)

    def _serve(self, client_id: int, msgid: int, name: str) -> None:
        log = self._logger
        if msgid == PluginMsg.LOAD:
            log.log_info(LOG_COMPONENT, "Loading plugin %s", name)
            try:
                self._pm.load(name)
            except Exception as e:  # noqa: BLE001 - plugin load (plugin code): logged, answered LOAD_FAILED
                log.log_exception(LOG_COMPONENT, _quiet(e), f"Failed to load plugin {name}")
                self._reply(client_id, PluginMsg.LOAD_FAILED, PluginNameMessage(name).encode())
            else:
                self._reply(client_id, PluginMsg.LOADED, PluginNameMessage(name).encode())
        elif msgid == PluginMsg.UNLOAD:
            if name in self._protected:
                log.log_error(
                    LOG_COMPONENT,
                    "Refusing to unload plugin %s: it serves this network connection",
                    name,
                )
                self._reply(client_id, PluginMsg.UNLOAD_FAILED, PluginNameMessage(name).encode())
                return
            log.log_info(LOG_COMPONENT, "UNloading plugin %s", name)
            try:
                self._pm.unload(name)
            except Exception as e:  # noqa: BLE001 - plugin unload (plugin code): logged, answered UNLOAD_FAILED
                log.log_exception(LOG_COMPONENT, _quiet(e), f"Failed to unload plugin {name}")
                self._reply(client_id, PluginMsg.UNLOAD_FAILED, PluginNameMessage(name).encode())
            else:
                self._reply(client_id, PluginMsg.UNLOADED, PluginNameMessage(name).encode())
        elif msgid == PluginMsg.LIST_AVAIL:
            try:
                entries = tuple((p.name, p.description) for p in self._pm.available())
                payload = PluginAvailListMessage(entries).encode()
            except Exception:  # noqa: BLE001 - request boundary: logged, answered as failed
                _log.exception("listing the available plugins failed")
                self._reply(client_id, PluginMsg.AVAIL_LIST_FAILED)
            else:
                self._reply(client_id, PluginMsg.AVAIL_LIST, payload)
        elif msgid == PluginMsg.LIST_LOADED:
            try:
                payload = PluginListMessage(tuple(self._pm.loaded())).encode()
            except Exception:  # noqa: BLE001 - request boundary: logged, answered as failed
                _log.exception("listing the loaded plugins failed")
                self._reply(client_id, PluginMsg.LOADED_LIST_FAILED)
            else:
                self._reply(client_id, PluginMsg.LOADED_LIST, payload)

    def shutdown(self) -> None:
        """Stop listening to the plugin manager; stop and join the worker.

        A request still running waits for a main-loop gap; if that gap cannot come (the
        caller is the main loop itself) the worker is given two seconds and then left to
        finish on its own, which it does right after that request.
        """
        try:
            self._pm.remove_listener(self)
        except Exception:  # noqa: BLE001 - cleanup: logged, the handler still shuts down
            _log.exception("removing the plugin listener failed")
        self._worker.stop()

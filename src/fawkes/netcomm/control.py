"""``FawkesProtocolControlClient``: the ``fawkes`` tools against a Fawkes network server.

``fawkes plugin|config|log|bb ... -r fawkes://HOST[:PORT]`` talk to a C++ Fawkes (or a
fawkes-py instance with the ``fawkesnet`` plugin) over the Fawkes protocol instead of Zenoh.
This client offers the operations those tools use (``plugin.list``, ``config.get``,
``bb.show``, ``log.follow`` ...) with the same results as the control endpoint of a fawkes-py
instance, built from the protocol's messages:

- plugins: ``LIST_AVAIL``/``LIST_LOADED``, ``LOAD``, ``UNLOAD`` (a reload is both). The
  protocol says only *that* a load failed; the reason is in the server's log.
- config: ``GET_VALUE``, ``SET_*``, ``ERASE_VALUE``, and ``SUBSCRIBE`` for the listing and
  for watching. C++ Fawkes (1.3.0 and upstream) answers ``SET_BOOL``/``SET_STRING`` with
  ``INV_VALUE`` (its bug, PROTOCOL-NOTES §5), which is reported as a failed set.
- log: the protocol has no history; ``fawkes log`` shows nothing, ``fawkes log -f`` follows.
- blackboard: a :class:`~fawkes.netcomm.FawkesRemoteBlackBoard` (dialect detected).
"""

from __future__ import annotations

import queue
from collections.abc import Collection, Iterator
from typing import Any

from fawkes.errors import (
    ConfigEntryNotFoundError,
    ControlError,
    NetworkError,
    PluginLoadError,
    PluginNotFoundError,
    PluginUnloadError,
)
from fawkes.netcomm.client import FawkesNetworkClient
from fawkes.netcomm.config_messages import (
    SET_MSGID,
    VALUE_TYPE,
    ConfigDescriptorMessage,
    ConfigListMessage,
    ConfigValueMessage,
)
from fawkes.netcomm.decode import decode_frame
from fawkes.netcomm.frame import Frame
from fawkes.netcomm.handler import FawkesNetworkClientHandler
from fawkes.netcomm.ids import ComponentId, ConfigMsg, LoggerMsg, PluginMsg
from fawkes.netcomm.log_messages import LogMessage
from fawkes.netcomm.plugin_messages import (
    PluginAvailListMessage,
    PluginListMessage,
    PluginNameMessage,
)
from fawkes.netcomm.server import DEFAULT_PORT, parse_address

__all__ = ["SCHEME", "FawkesProtocolControlClient", "parse_fawkes_url"]

#: The ``-r`` prefix that selects the Fawkes protocol.
SCHEME = "fawkes://"

_P = ComponentId.PLUGINMANAGER
_C = ComponentId.CONFIGMANAGER
_L = ComponentId.NETWORKLOGGER
_VALUE_REPLIES = {*VALUE_TYPE, ConfigMsg.INV_VALUE}
_LEVELS = {0: "DEBUG", 1: "INFO", 2: "WARN", 4: "ERROR"}
_LEVEL_RANK = {"DEBUG": 0, "INFO": 1, "WARN": 2, "ERROR": 3}


def parse_fawkes_url(text: str) -> tuple[str, int]:
    """``fawkes://HOST[:PORT]`` as (host, port); the port defaults to 1910.

    Raises:
        ValueError: If ``text`` does not start with ``fawkes://`` or the address is bad.
    """
    if not text.startswith(SCHEME):
        raise ValueError(f"-r {text!r}: a Fawkes protocol address is fawkes://HOST[:PORT]")
    rest = text[len(SCHEME) :].rstrip("/")
    if not rest or "/" in rest:
        raise ValueError(f"-r {text!r}: expected fawkes://HOST[:PORT] (no instance name)")
    return parse_address(rest, DEFAULT_PORT)


class _Queue(FawkesNetworkClientHandler):
    """Hands the frames of one component to a consumer thread."""

    def __init__(self) -> None:
        self.frames: queue.SimpleQueue[Frame | None] = queue.SimpleQueue()

    def inbound_received(self, frame: Frame) -> None:
        self.frames.put(frame)

    def connection_died(self) -> None:
        self.frames.put(None)


def _entry(msg: ConfigValueMessage) -> dict[str, object]:
    value = list(msg.value) if msg.is_list else msg.value
    if msg.type == "float":  # float32 on the wire: show the value it stands for
        value = [float(f"{v:.7g}") for v in value] if msg.is_list else float(f"{value:.7g}")
    return {
        "path": msg.path,
        "type": msg.type_name(),
        "value": value,
        "is_default": msg.is_default,
    }


class FawkesProtocolControlClient:
    """The control operations of the ``fawkes`` tools over the Fawkes protocol.

    Args:
        host: The Fawkes network server.
        port: Its port.
        timeout: Seconds to wait for the connection and for each reply.

    Raises:
        NetworkError: If the server cannot be reached.
    """

    def __init__(self, host: str, port: int = DEFAULT_PORT, timeout: float = 5.0) -> None:
        self.host = host
        self.port = port
        self.timeout = timeout
        self._client = FawkesNetworkClient(host, port, auto_reconnect=False)
        self._client.connect(timeout)

    def close(self) -> None:
        """Disconnect."""
        self._client.disconnect()

    # ------------------------------------------------------------------ dispatch

    def call(self, op: str, **args: object) -> Any:
        """Run one operation and return its result (as the control endpoint would).

        Raises:
            ControlError: For an operation the Fawkes protocol does not offer.
            NetworkError: If the server does not answer.
        """
        fn = getattr(self, "_op_" + op.replace(".", "_"), None)
        if fn is None:
            raise ControlError(
                f"{op!r} is not available over the Fawkes protocol (fawkes://)", kind="BadRequest"
            )
        return fn(**args)

    def stream(self, op: str, **args: object) -> Iterator[dict[str, object]]:
        """The items of a streaming operation (``{"result"}``, ``{"event"}``…, ``{"end"}``)."""
        fn = getattr(self, "_stream_" + op.replace(".", "_"), None)
        if fn is None:
            raise ControlError(
                f"{op!r} is not available over the Fawkes protocol (fawkes://)", kind="BadRequest"
            )
        it: Iterator[dict[str, object]] = fn(**args)
        return it

    def _request(self, cid: int, msgid: int, payload: bytes, replies: Collection[int]) -> Frame:
        return self._client.request(cid, msgid, payload, replies, self.timeout)

    # ------------------------------------------------------------------ plugins

    def _loaded(self) -> list[str]:
        f = self._request(
            _P, PluginMsg.LIST_LOADED, b"", {PluginMsg.LOADED_LIST, PluginMsg.LOADED_LIST_FAILED}
        )
        if f.msgid != PluginMsg.LOADED_LIST:
            raise ControlError("the server could not list the loaded plugins")
        return list(PluginListMessage.decode(f.payload).names)

    def _op_plugin_list(self) -> list[dict[str, object]]:
        f = self._request(
            _P, PluginMsg.LIST_AVAIL, b"", {PluginMsg.AVAIL_LIST, PluginMsg.AVAIL_LIST_FAILED}
        )
        avail = PluginAvailListMessage.decode(f.payload).entries if f.payload else ()
        loaded = self._loaded()
        rows = {
            name: {"name": name, "description": desc, "loaded": name in loaded}
            for name, desc in avail
        }
        for name in loaded:
            rows.setdefault(name, {"name": name, "description": "", "loaded": True})
        return [{**r, "meta": False, "threads": []} for _n, r in sorted(rows.items())]

    def _load_one(self, name: str) -> None:
        payload = PluginNameMessage(name).encode()
        f = self._request(_P, PluginMsg.LOAD, payload, {PluginMsg.LOADED, PluginMsg.LOAD_FAILED})
        if f.msgid == PluginMsg.LOAD_FAILED:
            raise PluginLoadError(
                f"loading plugin {name!r} failed on {self.host}:{self.port} (its log says why)",
                plugin=name,
            )

    def _op_plugin_load(self, names: str | list[str]) -> dict[str, object]:
        wanted = names.split(",") if isinstance(names, str) else list(names)
        for name in (n.strip() for n in wanted):
            if name:
                self._load_one(name)
        return {"loaded": self._loaded()}

    def _unload_one(self, name: str) -> None:
        payload = PluginNameMessage(name).encode()
        replies = {PluginMsg.UNLOADED, PluginMsg.UNLOAD_FAILED}
        f = self._request(_P, PluginMsg.UNLOAD, payload, replies)
        if f.msgid == PluginMsg.UNLOAD_FAILED:
            raise PluginUnloadError(
                f"unloading plugin {name!r} failed on {self.host}:{self.port} (its log says why)",
                plugin=name,
            )

    def _op_plugin_unload(self, name: str) -> dict[str, object]:
        was_loaded = name in self._loaded()
        if not was_loaded and name not in {r["name"] for r in self._op_plugin_list()}:
            raise PluginNotFoundError(f"unknown plugin {name!r}", plugin=name)
        self._unload_one(name)
        return {"name": name, "was_loaded": was_loaded}

    def _op_plugin_reload(self, name: str) -> dict[str, object]:
        self._unload_one(name)
        self._load_one(name)
        return {"name": name, "loaded": name in self._loaded()}

    # ------------------------------------------------------------------ config

    def _get(self, path: str) -> ConfigValueMessage | None:
        payload = ConfigDescriptorMessage(path).encode()
        f = self._request(_C, ConfigMsg.GET_VALUE, payload, _VALUE_REPLIES)
        if f.msgid == ConfigMsg.INV_VALUE:
            return None
        msg = decode_frame(f)
        assert isinstance(msg, ConfigValueMessage)
        return msg

    def _op_config_get(self, path: str) -> dict[str, object]:
        msg = self._get(path)
        if msg is None:
            raise ConfigEntryNotFoundError(f"no config value at {path}", path=path)
        return _entry(msg)

    def _op_config_set(
        self,
        path: str,
        text: str | None = None,
        value: Any = None,
        type: str | None = None,
    ) -> dict[str, object]:
        from fawkes.config import Configuration
        from fawkes.control import config_ops

        known = Configuration()  # the type already at the path decides, as locally
        current = self._get(path)
        if current is not None:
            known.set_value(path, _entry(current)["value"], current.type_name())
        checked, type_name = config_ops.value_for(
            known, path, text=text, value=value, value_type=type
        )
        is_list = type_name.endswith("[]")
        base = type_name[:-2] if is_list else type_name
        msg = ConfigValueMessage(path, base, tuple(checked) if is_list else checked, is_list, False)
        f = self._request(_C, SET_MSGID[base], msg.encode(string_nul=False), _VALUE_REPLIES)
        if f.msgid == ConfigMsg.INV_VALUE:
            raise ControlError(
                f"the server refused to set {path} ({type_name}); C++ Fawkes refuses every "
                "bool and string set (its bug)"
            )
        reply = decode_frame(f)
        assert isinstance(reply, ConfigValueMessage)
        return _entry(reply)

    def _op_config_erase(self, path: str) -> dict[str, object]:
        payload = ConfigDescriptorMessage(path).encode()
        f = self._request(
            _C, ConfigMsg.ERASE_VALUE, payload, {ConfigMsg.VALUE_ERASED, ConfigMsg.INV_VALUE}
        )
        rest = self._get(path)
        return {
            "path": path,
            "erased": f.msgid == ConfigMsg.VALUE_ERASED,
            "entry": _entry(rest) if rest is not None else None,
        }

    def _listing(self) -> list[ConfigValueMessage]:
        f = self._request(_C, ConfigMsg.SUBSCRIBE, b"", {ConfigMsg.LIST})
        self._client.enqueue(_C, ConfigMsg.UNSUBSCRIBE)
        return list(ConfigListMessage.decode(f.payload).entries)

    def _op_config_list(self, prefix: str = "") -> list[dict[str, object]]:
        entries = [e for e in self._listing() if e.path.startswith(prefix)]
        return [_entry(e) for e in sorted(entries, key=lambda e: e.path)]

    def _stream_config_watch(self, prefix: str = "") -> Iterator[dict[str, object]]:
        q = _Queue()
        self._client.register_handler(_C, q)
        try:
            f = self._request(_C, ConfigMsg.SUBSCRIBE, b"", {ConfigMsg.LIST})
            first = [e for e in ConfigListMessage.decode(f.payload).entries]
            yield {"result": [_entry(e) for e in first if e.path.startswith(prefix)]}
            while True:
                frame = q.frames.get()
                if frame is None:
                    yield {"end": True, "reason": "the connection to the server ended"}
                    return
                msg = decode_frame(frame)
                if isinstance(msg, ConfigValueMessage) and msg.path.startswith(prefix):
                    yield {"event": {"change": "set", **_entry(msg)}}
                elif frame.msgid == ConfigMsg.VALUE_ERASED and isinstance(
                    msg, ConfigDescriptorMessage
                ):
                    if msg.path.startswith(prefix):
                        yield {"event": {"change": "erased", "path": msg.path}}
        finally:
            self._client.deregister_handler(_C, q)

    # ------------------------------------------------------------------ log

    def _op_log(self, n: int = 0, level: str = "debug") -> dict[str, object]:
        return {"records": [], "cache": False}  # the protocol keeps no history

    def _stream_log_follow(self, n: int = 0, level: str = "debug") -> Iterator[dict[str, object]]:
        least = _LEVEL_RANK.get(level.upper(), 0)
        q = _Queue()
        self._client.register_handler(_L, q)
        try:
            self._client.enqueue(_L, LoggerMsg.SUBSCRIBE)
            yield {"result": {"records": [], "cache": False}}
            while True:
                frame = q.frames.get()
                if frame is None:
                    yield {"end": True, "reason": "the connection to the server ended"}
                    return
                if frame.msgid != LoggerMsg.LOGMESSAGE:
                    continue
                m = LogMessage.decode(frame.payload)
                name = _LEVELS.get(m.level, "ERROR")
                if _LEVEL_RANK[name] < least:
                    continue
                yield {
                    "event": {
                        "time": m.sec + m.usec / 1e6,
                        "sec": m.sec,
                        "usec": m.usec,
                        "level": name,
                        "component": m.component,
                        "message": m.message,
                        "exception": m.exception,
                    }
                }
        finally:
            self._client.deregister_handler(_L, q)

    # ------------------------------------------------------------------ blackboard

    def _blackboard(self) -> Any:
        from fawkes.netcomm.remote_blackboard import FawkesRemoteBlackBoard

        return FawkesRemoteBlackBoard(
            self.host, self.port, timeout=self.timeout, auto_reconnect=False
        )

    def _op_bb_list(self, type: str = "*", id: str = "*") -> list[dict[str, object]]:
        from fawkes.control import blackboard_ops

        with self._blackboard() as bb:
            rows: list[dict[str, object]] = blackboard_ops.list_interfaces(bb, type, id)
            return rows

    def _op_bb_show(self, uid: str) -> dict[str, object]:
        from fawkes.control import blackboard_ops

        with self._blackboard() as bb:
            return blackboard_ops.show_interface(bb, uid)

    def _op_bb_send(self, uid: str, message: str, fields: dict[str, object]) -> Any:
        from fawkes.control import blackboard_ops

        with self._blackboard() as bb:
            return blackboard_ops.send_message(bb, uid, message, fields)

    def _stream_bb_watch(
        self, uid: str, interval: float = 0.1, every_write: bool = False
    ) -> Iterator[dict[str, object]]:
        from fawkes.blackboard.interface_listener import BlackBoardInterfaceListener
        from fawkes.control import blackboard_ops

        bb = self._blackboard()
        try:
            iface = blackboard_ops.open_existing(bb, uid)
            events: queue.SimpleQueue[bool] = queue.SimpleQueue()

            class Watch(BlackBoardInterfaceListener):
                def bb_interface_data_refreshed(self, _i: Any) -> None:
                    if every_write:
                        events.put(True)

                def bb_interface_data_changed(self, _i: Any) -> None:
                    if not every_write:
                        events.put(True)

            w = Watch(f"fawkes-watch/{uid}")
            w.bbil_add_data_interface(iface)
            bb.register_listener(w)
            iface.read()
            yield {"result": blackboard_ops.snapshot(iface)}
            while True:
                try:
                    events.get(timeout=max(interval, 0.05))
                except queue.Empty:
                    if not bb.is_alive():
                        yield {"end": True, "reason": "the connection to the server ended"}
                        return
                    continue
                iface.read()
                yield {"event": blackboard_ops.snapshot(iface)}
        except NetworkError as e:
            yield {"end": True, "reason": str(e)}
        finally:
            bb.shutdown()

"""``ConfigNetworkHandler``: the configuration over the network (component 3, ``ffconfig``).

- ``GET_VALUE`` (and the typed ``GET_*``, which C++ treats alike) → the value in its own type
  (``UINT_VALUE``, ``STRING_VALUE``, ... — lists with ``num_values``), or ``INV_VALUE`` if
  there is none.
- ``SET_UINT``/``INT``/``FLOAT``/``BOOL``/``STRING`` (and ``SET_DEFAULT_*``, scalars and lists)
  set the value and answer with the new value; subscribers get it pushed first. **Fixed
  upstream bug:** Fawkes 1.3 answers every scalar ``SET_BOOL`` and ``SET_STRING`` with
  ``INV_VALUE`` (a copy-pasted ``msgid == MSG_CONFIG_SET_INT`` test makes it call
  ``set_default_bool/string``, which its YAML backend rejects); fawkes-py sets them.
- ``ERASE_VALUE`` → ``VALUE_ERASED`` (the default layer with the ``is_default`` bit).
- ``SUBSCRIBE`` → one ``LIST`` of every value (defaults first, then host values), and from then
  on every change is pushed (``*_VALUE``, or ``VALUE_ERASED`` when no value is left);
  ``UNSUBSCRIBE`` ends that (upstream ignores it and keeps pushing until disconnect).

Values the wire cannot carry (integers beyond 32 bits, floats beyond float32, strings over
65535 bytes, paths over 127 bytes) are answered with ``INV_VALUE`` and left out of ``LIST``
and of pushes, with a log message.
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING

from fawkes.netcomm.config_messages import (
    SET_TYPE,
    VALUE_MSGID,
    ConfigDescriptorMessage,
    ConfigListMessage,
    ConfigValueMessage,
    check_representable,
)
from fawkes.netcomm.frame import Frame
from fawkes.netcomm.handler import FawkesNetworkHandler
from fawkes.netcomm.ids import ComponentId, ConfigMsg

if TYPE_CHECKING:
    from fawkes.config.configuration import Configuration
    from fawkes.config.values import ConfigEntry
    from fawkes.netcomm.server import FawkesNetworkServer

__all__ = ["ConfigNetworkHandler"]

_log = logging.getLogger("fawkes.netcomm")
_CID = ComponentId.CONFIGMANAGER
_GETS = range(ConfigMsg.GET_FLOAT, ConfigMsg.GET_VALUE + 1)
_IGNORED = (
    ConfigMsg.GET_COMMENT,
    ConfigMsg.GET_DEFAULT_COMMENT,
    ConfigMsg.SET_COMMENT,
    ConfigMsg.SET_DEFAULT_COMMENT,
)


def value_message(entry: ConfigEntry) -> ConfigValueMessage | str:
    """The wire message of a config entry, or why it cannot be sent."""
    is_list = entry.type.endswith("[]")
    base = entry.type[:-2] if is_list else entry.type
    if base not in VALUE_MSGID:
        return f"unknown value type {entry.type!r}"
    problem = check_representable(entry.type, entry.value)
    if problem is not None:
        return problem
    if len(entry.path.encode("utf-8")) > 127:
        return "the path is longer than 127 bytes"
    value = tuple(entry.value) if is_list else entry.value  # type: ignore[arg-type]
    if is_list and not value:
        # An empty list goes out as C++'s own server sends one: UINT, num_values 0, no value
        # bytes (config.json[17], /dynamixel/example/servos). As STRING a C++ client would
        # read a scalar string from bytes that are not there.
        base = "uint"
    return ConfigValueMessage(entry.path, base, value, is_list, entry.is_default)


class ConfigNetworkHandler(FawkesNetworkHandler):
    """Serves a :class:`~fawkes.config.Configuration` to network clients.

    It is also the configuration's change handler (``prefix`` ``""``) that pushes changes
    to subscribers.

    Args:
        config: The configuration.
        server: The server to send through.
    """

    component_id = _CID
    prefix = ""

    def __init__(self, config: Configuration, server: FawkesNetworkServer) -> None:
        self._config = config
        self._server = server
        self._subscribers: frozenset[int] = frozenset()
        self._lock = threading.Lock()
        config.add_change_handler(self)

    def subscribers(self) -> frozenset[int]:
        """Ids of the subscribed clients."""
        return self._subscribers

    # ------------------------------------------------------------------ sending

    def _send_inv(self, client_id: int, path: str) -> None:
        try:
            payload = ConfigDescriptorMessage(path).encode()
        except ValueError:
            payload = ConfigDescriptorMessage("?").encode()
        self._server.send(client_id, _CID, ConfigMsg.INV_VALUE, payload)

    def _send_entry(self, client_id: int, path: str) -> None:
        try:
            entry = self._config.get_entry(path)
        except (KeyError, ValueError):
            self._send_inv(client_id, path)
            return
        msg = value_message(entry)
        if isinstance(msg, str):
            _log.warning("config value %s cannot be sent: %s", path, msg)
            self._send_inv(client_id, path)
            return
        self._server.send(client_id, _CID, VALUE_MSGID[msg.type], msg.encode())

    # ------------------------------------------------------------------ frames

    def handle_frame(self, client_id: int, frame: Frame) -> None:
        """Answer one config request."""
        m = frame.msgid
        if m in _GETS:
            path = ConfigDescriptorMessage.decode(frame.payload).path
            self._send_entry(client_id, path)
        elif m in SET_TYPE:
            self._set(client_id, m, frame.payload)
        elif m == ConfigMsg.ERASE_VALUE:
            self._erase(client_id, frame.payload)
        elif m == ConfigMsg.SUBSCRIBE:
            with self._lock:
                self._subscribers = self._subscribers | {client_id}
            self._send_list(client_id)
        elif m == ConfigMsg.UNSUBSCRIBE:
            with self._lock:
                self._subscribers = self._subscribers - {client_id}
        elif m in _IGNORED:
            _log.debug("config handler: comments are not supported (message %d)", m)
        else:
            _log.debug("config handler: ignoring message %d from client %d", m, client_id)

    def _set(self, client_id: int, msgid: int, payload: bytes) -> None:
        type_name, default = SET_TYPE[msgid]
        msg = ConfigValueMessage.decode_typed(payload, type_name, "config set")
        method = f"set_{'default_' if default else ''}{type_name}{'s' if msg.is_list else ''}"
        value: object = list(msg.value) if msg.is_list else msg.value
        try:
            getattr(self._config, method)(msg.path, value)
        except Exception as e:  # noqa: BLE001 - a client's request: logged, answered as invalid
            _log.warning("config set of %s from client %d failed: %s", msg.path, client_id, e)
            self._send_inv(client_id, msg.path)
            return
        self._send_entry(client_id, msg.path)

    def _erase(self, client_id: int, payload: bytes) -> None:
        desc = ConfigDescriptorMessage.decode(payload)
        try:
            if desc.is_default:
                self._config.erase_default(desc.path)
            else:
                self._config.erase(desc.path)
        except Exception as e:  # noqa: BLE001 - a client's request: logged, answered as invalid
            _log.warning("config erase of %s from client %d failed: %s", desc.path, client_id, e)
            self._send_inv(client_id, desc.path)
            return
        self._server.send(
            client_id,
            _CID,
            ConfigMsg.VALUE_ERASED,
            ConfigDescriptorMessage(desc.path, desc.is_default).encode(),
        )

    def _send_list(self, client_id: int) -> None:
        entries = self._config.search("")
        ordered = [e for e in entries if e.is_default] + [e for e in entries if not e.is_default]
        out: list[ConfigValueMessage] = []
        for e in ordered:
            msg = value_message(e)
            if isinstance(msg, str):
                _log.info("config value %s left out of the network list: %s", e.path, msg)
            else:
                out.append(msg)
        self._server.send(client_id, _CID, ConfigMsg.LIST, ConfigListMessage(tuple(out)).encode())

    def client_disconnected(self, client_id: int) -> None:
        """Forget the client's subscription."""
        with self._lock:
            self._subscribers = self._subscribers - {client_id}

    def shutdown(self) -> None:
        """Stop hearing about configuration changes."""
        self._config.remove_change_handler(self)
        self._subscribers = frozenset()

    # ------------------------------------------------------------------ change handler

    def config_value_changed(self, path: str, value: object) -> None:
        """Push the new value to the subscribers."""
        subscribers = self._subscribers
        if not subscribers:
            return
        try:
            msg = value_message(self._config.get_entry(path))
        except (KeyError, ValueError):
            return
        if isinstance(msg, str):
            _log.info("config change of %s not pushed: %s", path, msg)
            return
        self._server.broadcast(_CID, VALUE_MSGID[msg.type], msg.encode(), subscribers)

    def config_value_erased(self, path: str) -> None:
        """Tell the subscribers that no value is left at ``path``."""
        subscribers = self._subscribers
        if subscribers:
            try:
                payload = ConfigDescriptorMessage(path).encode()
            except ValueError:
                return
            self._server.broadcast(_CID, ConfigMsg.VALUE_ERASED, payload, subscribers)

"""The component handlers beyond the recorded conversations: every config value type and list,
defaults, pushes and UNSUBSCRIBE; the logger's UNSUBSCRIBE; plugin watchers and the protected
``fawkesnet`` plugin; the plugin's listen address; a running main loop."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from typing import Any

import pytest

from fawkes.app import Application
from fawkes.config import Configuration
from fawkes.errors import PluginLoadError
from fawkes.netcomm import (
    ComponentId,
    ConfigMsg,
    FawkesNetworkClient,
    FawkesNetworkClientHandler,
    Frame,
    LoggerMsg,
    PluginMsg,
    decode_frame,
)
from fawkes.netcomm.config_messages import (
    SET_MSGID,
    ConfigDescriptorMessage,
    ConfigListMessage,
    ConfigValueMessage,
)
from fawkes.netcomm.log_messages import LogMessage
from fawkes.netcomm.plugin_messages import PluginListMessage, PluginNameMessage
from fawkes.plugins.fawkesnet import LISTEN_KEY

from ._fixtures import fawkes_app, fawkesnet_server

C = ComponentId.CONFIGMANAGER
VALUE_REPLIES = {30, 31, 32, 33, 34, ConfigMsg.INV_VALUE, ConfigMsg.VALUE_ERASED}


class Inbox(FawkesNetworkClientHandler):
    def __init__(self) -> None:
        self.frames: list[Frame] = []
        self.cond = threading.Condition()

    def inbound_received(self, frame: Frame) -> None:
        with self.cond:
            self.frames.append(frame)
            self.cond.notify_all()

    def wait(self, pred: Any) -> Any:
        with self.cond:
            assert self.cond.wait_for(lambda: any(pred(f) for f in self.frames), 5), self.frames
            return next(decode_frame(f) for f in self.frames if pred(f))


@pytest.fixture
def cfg_client() -> Iterator[tuple[Configuration, FawkesNetworkClient, Application]]:
    cfg = Configuration()
    with fawkes_app(config=cfg) as (app, port):
        client = FawkesNetworkClient("127.0.0.1", port, auto_reconnect=False)
        client.connect()
        try:
            yield cfg, client, app
        finally:
            client.disconnect()


def _get(client: FawkesNetworkClient, path: str) -> Any:
    reply = client.request(
        C, ConfigMsg.GET_VALUE, ConfigDescriptorMessage(path).encode(), VALUE_REPLIES
    )
    return decode_frame(reply)


def _set(client: FawkesNetworkClient, msg: ConfigValueMessage, default: bool = False) -> Any:
    msgid = SET_MSGID[msg.type] + (6 if default else 0)
    return decode_frame(client.request(C, msgid, msg.encode(string_nul=False), VALUE_REPLIES))


@pytest.mark.parametrize(
    ("type_name", "value", "is_list", "expected"),
    [
        ("uint", 7, False, 7),
        ("int", -7, False, -7),
        ("float", 1.5, False, 1.5),
        ("bool", True, False, True),
        ("string", "hello wire", False, "hello wire"),
        ("uint", (1, 2, 3), True, [1, 2, 3]),
        ("int", (-1, 5), True, [-1, 5]),
        ("float", (0.5, 2.0), True, [0.5, 2.0]),
        ("bool", (True, False), True, [True, False]),
        ("string", ("a", "", "ccc"), True, ["a", "", "ccc"]),
    ],
)
def test_set_and_get_every_value_type(
    cfg_client: tuple[Configuration, FawkesNetworkClient, Application],
    type_name: str,
    value: Any,
    is_list: bool,
    expected: Any,
) -> None:
    cfg, client, _ = cfg_client
    path = f"/net/{type_name}{'s' if is_list else ''}"
    reply = _set(client, ConfigValueMessage(path, type_name, value, is_list))
    assert reply == ConfigValueMessage(path, type_name, value, is_list)
    assert cfg.get_value(path) == expected
    assert cfg.get_type(path) == (f"{type_name}[]" if is_list else type_name)
    assert _get(client, path) == reply
    # SET_BOOL / SET_STRING work (Fawkes 1.3 answers INV_VALUE), and so do the defaults
    dpath = path + "_default"
    assert _set(client, ConfigValueMessage(dpath, type_name, value, is_list), default=True) == (
        ConfigValueMessage(dpath, type_name, value, is_list, is_default=True)
    )
    assert cfg.is_default(dpath)


def test_missing_unsendable_and_erased_values(
    cfg_client: tuple[Configuration, FawkesNetworkClient, Application],
) -> None:
    cfg, client, _ = cfg_client
    assert _get(client, "/does/not/exist") == ConfigDescriptorMessage("/does/not/exist")
    assert _get(client, "not-a-path") == ConfigDescriptorMessage("not-a-path")
    cfg.set_uint("/big", 2**40)  # no 64-bit integers on the wire
    assert _get(client, "/big") == ConfigDescriptorMessage("/big")
    cfg.set_ints("/empty", [])  # as C++ sends an empty list: UINT, num_values 0, no values
    assert _get(client, "/empty") == ConfigValueMessage("/empty", "uint", (), True)
    cfg.set_strings("/empty_strings", [])  # not STRING: C++ would read a scalar string
    raw = client.request(
        C,
        ConfigMsg.GET_VALUE,
        ConfigDescriptorMessage("/empty_strings").encode(),
        VALUE_REPLIES,
    )
    assert (raw.msgid, len(raw.payload)) == (ConfigMsg.UINT_VALUE, 132)
    cfg.set_default_string("/layered", "default")
    cfg.set_string("/layered", "host")
    erased = client.request(
        C, ConfigMsg.ERASE_VALUE, ConfigDescriptorMessage("/layered").encode(), VALUE_REPLIES
    )
    assert decode_frame(erased) == ConfigDescriptorMessage("/layered")
    assert _get(client, "/layered") == ConfigValueMessage(
        "/layered", "string", "default", is_default=True
    )
    erased = client.request(
        C,
        ConfigMsg.ERASE_VALUE,
        ConfigDescriptorMessage("/layered", is_default=True).encode(),
        VALUE_REPLIES,
    )
    assert erased.msgid == ConfigMsg.VALUE_ERASED
    assert not cfg.exists("/layered")


def test_subscribe_lists_pushes_and_unsubscribe_stops(
    cfg_client: tuple[Configuration, FawkesNetworkClient, Application],
) -> None:
    cfg, client, _ = cfg_client
    cfg.set_default_uint("/d/one", 1)
    cfg.set_string("/h/two", "two")
    cfg.set_uint("/big", 2**40)
    inbox = Inbox()
    client.register_handler(C, inbox)
    listing = decode_frame(client.request(C, ConfigMsg.SUBSCRIBE, b"", {ConfigMsg.LIST}))
    assert isinstance(listing, ConfigListMessage)
    entries = {e.path: e for e in listing.entries}
    assert entries["/d/one"] == ConfigValueMessage("/d/one", "uint", 1, is_default=True)
    assert entries["/h/two"].value == "two" and "/big" not in entries
    paths = [e.path for e in listing.entries]
    assert paths.index("/d/one") < paths.index("/h/two")  # defaults first, as in C++
    cfg.set_int("/h/pushed", -3)
    assert inbox.wait(lambda f: f.msgid == ConfigMsg.INT_VALUE) == ConfigValueMessage(
        "/h/pushed", "int", -3
    )
    cfg.erase("/h/pushed")
    assert inbox.wait(lambda f: f.msgid == ConfigMsg.VALUE_ERASED) == ConfigDescriptorMessage(
        "/h/pushed"
    )
    handler = next(h for h in fawkesnet_server(_app(cfg_client)).handlers() if h.component_id == C)
    assert len(handler.subscribers()) == 1
    client.enqueue(C, ConfigMsg.UNSUBSCRIBE)
    # the reply to a later request proves the UNSUBSCRIBE was handled before it
    _get(client, "/h/two")
    assert not handler.subscribers()
    n = len(inbox.frames)
    cfg.set_int("/h/after", 1)
    _get(client, "/h/two")
    assert all(f.msgid != ConfigMsg.INT_VALUE for f in inbox.frames[n:])


def _app(t: tuple[Configuration, FawkesNetworkClient, Application]) -> Application:
    return t[2]


def test_logger_subscription_and_unsubscribe() -> None:
    with fawkes_app() as (app, port):
        client = FawkesNetworkClient("127.0.0.1", port, auto_reconnect=False)
        inbox = Inbox()
        client.register_handler(ComponentId.NETWORKLOGGER, inbox)
        client.connect()
        try:
            handler = next(
                h
                for h in fawkesnet_server(app).handlers()
                if h.component_id == ComponentId.NETWORKLOGGER
            )
            client.enqueue(ComponentId.NETWORKLOGGER, LoggerMsg.SUBSCRIBE)
            while not handler.subscribers():
                threading.Event().wait(0.002)
            app.logger.log_warn("TestComponent", "a %s warning", "remote")
            try:
                raise RuntimeError("boom\nsecond line")
            except RuntimeError as e:
                app.logger.log_exception("TestComponent", e, "it failed")
            app.logger.log_debug("TestComponent", "below the level: not sent")
            warn = inbox.wait(lambda f: True)
            assert isinstance(warn, LogMessage)
            assert (warn.level, warn.exception, warn.component, warn.message) == (
                2,
                False,
                "TestComponent",
                "a remote warning",
            )
            last = inbox.wait(lambda f: b"second line" in f.payload)
            assert last.exception and last.level == 4
            msgs = [decode_frame(f) for f in inbox.frames]
            assert any(m.message == "it failed" and not m.exception for m in msgs)
            assert not any("below the level" in m.message for m in msgs)
            client.enqueue(ComponentId.NETWORKLOGGER, LoggerMsg.UNSUBSCRIBE)
            while handler.subscribers():
                threading.Event().wait(0.002)
        finally:
            client.disconnect()


def test_plugin_watchers_and_the_protected_fawkesnet_plugin() -> None:
    cfg = Configuration()
    with fawkes_app(config=cfg) as (app, port):
        app.start()  # plugin requests wait for gaps of a running main loop
        P = ComponentId.PLUGINMANAGER
        watcher = FawkesNetworkClient("127.0.0.1", port, auto_reconnect=False)
        inbox = Inbox()
        watcher.register_handler(P, inbox)
        watcher.connect()
        client = FawkesNetworkClient("127.0.0.1", port, auto_reconnect=False)
        client.connect()
        try:
            watcher.enqueue(P, PluginMsg.SUBSCRIBE_WATCH)
            watcher.request(P, PluginMsg.LIST_LOADED, b"", {PluginMsg.LOADED_LIST})
            name = PluginNameMessage("ballposlog").encode()
            assert client.request(P, PluginMsg.LOAD, name, {2, 3}).msgid == PluginMsg.LOADED
            assert inbox.wait(lambda f: f.msgid == PluginMsg.LOADED) == PluginNameMessage(
                "ballposlog"
            )
            assert app.plugin_manager.is_loaded("ballposlog")
            assert client.request(P, PluginMsg.UNLOAD, name, {5, 6}).msgid == PluginMsg.UNLOADED
            inbox.wait(lambda f: f.msgid == PluginMsg.UNLOADED)
            own = PluginNameMessage("fawkesnet").encode()
            assert client.request(P, PluginMsg.UNLOAD, own, {5, 6}).msgid == PluginMsg.UNLOAD_FAILED
            loaded = client.request(P, PluginMsg.LIST_LOADED, b"", {PluginMsg.LOADED_LIST})
            assert decode_frame(loaded) == PluginListMessage(("fawkesnet",))
        finally:
            client.disconnect()
            watcher.disconnect()


def test_listen_address_in_use_fails_the_load() -> None:
    with fawkes_app() as (app, port):
        cfg = Configuration()
        cfg.set_string(LISTEN_KEY, f"127.0.0.1:{port}")
        other = Application(cfg)
        try:
            with pytest.raises(PluginLoadError, match="cannot listen"):
                other.plugin_manager.load("fawkesnet")
            assert not other.plugin_manager.is_loaded("fawkesnet")
        finally:
            other.stop()
        assert app.plugin_manager.is_loaded("fawkesnet")


def test_listen_address_forms() -> None:
    import socket as _socket

    probe = _socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    cfg = Configuration()
    cfg.set_uint(LISTEN_KEY, port)  # a bare port number: loopback
    app = Application(cfg)
    try:
        app.plugin_manager.load("fawkesnet")
        server = fawkesnet_server(app)
        assert (server.host, server.port) == ("127.0.0.1", port)
    finally:
        app.stop()
    bad = Configuration()
    bad.set_string(LISTEN_KEY, "127.0.0.1:notaport")
    other = Application(bad)
    try:
        with pytest.raises(PluginLoadError, match="notaport"):
            other.plugin_manager.load("fawkesnet")
    finally:
        other.stop()

"""The hub's settings, its life cycle in an Application, NetworkAspect, and log publication."""

from __future__ import annotations

import json
import socket
import threading
from typing import Any

import pytest

from fawkes.app import Application
from fawkes.aspect.network import NetworkAspect
from fawkes.config import Configuration
from fawkes.core import Thread
from fawkes.errors import CannotInitializeThreadError, ConfigError, NetworkError
from fawkes.net import NetworkHub, NetworkSettings, RemoteBlackBoard
from fawkes.net.session import close_session, open_session, undeclare, zenoh_config

from ._support import endpoint, free_port, network_config, served_app, wait_until


def test_settings_defaults_and_values() -> None:
    s = NetworkSettings(Configuration())
    assert not s.enabled and s.mode == "peer" and s.listen == ["local"]
    assert s.connect == [] and s.multicast is False and s.instance
    cfg = network_config("robo", 7500)
    cfg.set_value("/fawkes/network/connect", "tcp/127.0.0.1:7501, tcp/127.0.0.1:7502")
    cfg.set_value("/fawkes/network/zenoh/transport/link/tx/lease", 3000)
    s = NetworkSettings(cfg)
    assert s.enabled and s.instance == "robo" and s.listen == ["local", "tcp/127.0.0.1:7500"]
    assert s.network_listen == ["tcp/127.0.0.1:7500"] and s.local and s.has_network
    assert s.connect == ["tcp/127.0.0.1:7501", "tcp/127.0.0.1:7502"]
    assert s.extra == {"transport/link/tx/lease": 3000}
    assert json.loads(s.zenoh_config().get_json("transport/link/tx/lease")) == 3000


@pytest.mark.parametrize(
    "path, value, problem",
    [
        ("/fawkes/network/mode", "satellite", "mode"),
        ("/fawkes/network/listen", [1, 2], "listen"),
        ("/fawkes/network/lease_ms", "long", "lease_ms"),
        ("/fawkes/network/data_congestion", "maybe", "data_congestion"),
        ("/fawkes/instance_name", "bad/name", "instance_name"),
        ("/fawkes/network/read_only", "yes", "read_only"),
        ("/fawkes/network/auth/user", "alone", "password go together"),
        ("/fawkes/network/auth/dictionary_file", "/no/such/file", "no such file"),
        ("/fawkes/network/auth/tls/root_ca_certificate", 5, "must be a string"),
    ],
)
def test_bad_settings_are_config_errors(path: str, value: Any, problem: str) -> None:
    cfg = Configuration()
    cfg.set_value(path, value)
    with pytest.raises(ConfigError, match=problem):
        NetworkSettings(cfg)


def test_application_starts_and_stops_the_hub() -> None:
    port = free_port()
    app = Application(network_config("lifecycle", port))
    assert app.network is not None and not app.network.is_running()
    app.start()
    assert app.network.is_running() and app.network.instance_name == "lifecycle"
    with RemoteBlackBoard(endpoint(port), "lifecycle", timeout=2.0) as bb:
        assert bb.is_alive()
    app.stop()
    assert not app.network.is_running()
    with socket.socket() as s:  # nobody listens on the port again
        # SO_REUSEADDR: a closed connection in TIME_WAIT does not count, a listener does.
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))
        s.listen()


def test_network_off_by_default_and_with_a_bad_config() -> None:
    assert Application(Configuration()).network is None
    cfg = network_config("x", free_port())
    cfg.set_value("/fawkes/network/mode", "nonsense")
    app = Application(cfg)
    assert app.network is None  # logged, the application runs without the network
    app.stop()


def test_a_taken_port_is_reported_and_the_application_runs_on() -> None:
    holder, port = served_app("first")
    try:
        app = Application(network_config("second", port))
        records: list[Any] = []
        app.logger.add_listener(records.append)
        app.start()
        assert app.is_running() and app.network is not None and not app.network.is_running()
        assert any("network hub not started" in r.message for r in records)
        app.stop()
        with pytest.raises(NetworkError):
            NetworkHub(app).start()
    finally:
        holder.stop()


class _NetThread(Thread, NetworkAspect):
    def __init__(self) -> None:
        super().__init__("net-thread")
        self.got: Any = None
        self._idle = threading.Event()

    def init(self) -> None:
        self.got = self.network

    def loop(self) -> None:
        self._idle.wait(0.01)


def test_network_aspect_gives_the_hub_and_starts_it() -> None:
    port = free_port()
    app = Application(network_config("aspect", port))
    try:
        t = _NetThread()
        app.thread_manager.add(t)  # before app.start(): the aspect starts the hub
        assert t.got is app.network and app.network is not None and app.network.is_running()
        assert t.network.session is app.network.session
        app.thread_manager.remove(t)
        assert not hasattr(t, "network")
    finally:
        app.stop()


def test_network_aspect_without_network_fails_to_initialise() -> None:
    app = Application(Configuration())
    try:
        with pytest.raises(CannotInitializeThreadError, match="network is disabled"):
            app.thread_manager.add(_NetThread())
    finally:
        app.stop()


def test_log_records_are_published() -> None:
    app, port = served_app("logger")
    cfg = zenoh_config(mode="client", connect=[endpoint(port)], connect_timeout_ms=2000)
    s = open_session(cfg)
    got: list[dict[str, Any]] = []
    try:
        sub = s.declare_subscriber(
            "fawkes/logger/log", lambda smp: got.append(json.loads(smp.payload.to_bytes()))
        )

        def published() -> bool:
            app.logger.log_warn("nettest", "over the network")
            return any(r["message"] == "over the network" for r in got)

        assert wait_until(published, step=0.05)
        rec = next(r for r in got if r["message"] == "over the network")
        assert rec["level"] == "WARN" and rec["component"] == "nettest"
        undeclare(sub)
    finally:
        close_session(s)
        app.stop()


def test_the_network_session_gets_the_hubs_access_control_unless_one_is_given(
    tmp_path: Any,
) -> None:
    cfg = network_config("aclbot", 7600)
    zc = NetworkSettings(cfg).zenoh_config()
    assert json.loads(zc.get_json("access_control/enabled")) is True
    rules = json.loads(zc.get_json("access_control/rules"))
    assert {"fawkes/aclbot/bb/data/**", "fawkes/aclbot/log"} <= {
        k for r in rules for k in r["key_exprs"]
    }
    cfg.set_value("/fawkes/network/zenoh/access_control/enabled", False)
    assert (
        json.loads(NetworkSettings(cfg).zenoh_config().get_json("access_control/enabled")) is False
    )
    own = tmp_path / "zenoh.json5"
    own.write_text('{access_control: {enabled: true, default_permission: "allow"}}')
    cfg = network_config("aclbot", 7600, **{"/fawkes/network/zenoh_config_file": str(own)})
    zc = NetworkSettings(cfg).zenoh_config()
    assert json.loads(zc.get_json("access_control/rules")) in (None, [])

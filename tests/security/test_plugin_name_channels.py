"""Attack: a plugin "name" that is a path, on every channel (issue 10 item 1, SPEC §24).

Before the fix ``fawkes plugin load ../outside/evil``, an absolute path, or the same name
through Zenoh remote control or the unauthenticated ``fawkesnet`` plugin imported any ``.py``
file on the machine into the robot process. Here an "evil" module next to the plugin
directory writes a marker file when imported; on every channel the load must fail and the
marker must never appear. Loopback and Unix sockets only; every wait is bounded.
"""

from __future__ import annotations

import contextlib
import shutil
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import Application
from fawkes.cli.main import main as cli_main
from fawkes.config import Configuration
from fawkes.control import ControlHandlers, UnixControlServer, runtime_dir, socket_path
from fawkes.errors import ControlError

EVIL = """
from pathlib import Path
Path({marker!r}).write_text("imported")
from fawkes.plugin import Plugin


class Evil(Plugin):
    description = "must never be imported"
"""


@pytest.fixture
def layout(tmp_path: Path) -> Iterator[dict[str, Path]]:
    """``plugins/`` (the plugin path), ``outside/evil.py`` and the marker it would write."""
    plugins = tmp_path / "plugins"
    plugins.mkdir()
    outside = tmp_path / "outside"
    outside.mkdir()
    marker = tmp_path / "IMPORTED"
    (outside / "evil.py").write_text(EVIL.format(marker=str(marker)))
    yield {"plugins": plugins, "evil": outside / "evil.py", "marker": marker}
    assert not marker.exists(), "a plugin name reached a file outside the plugin paths"


def attack_names(evil: Path) -> list[str]:
    return ["../outside/evil", str(evil.with_suffix("")), str(evil), "../outside/evil.py"]


def config_for(layout: dict[str, Path]) -> Configuration:
    cfg = Configuration()
    cfg.set_strings("/fawkes/plugins/paths", [str(layout["plugins"])])
    return cfg


# ---------------------------------------------------------------------- control socket, CLI


@pytest.fixture
def xdg(monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A short, private XDG_RUNTIME_DIR (socket paths are limited to 107 bytes)."""
    d = Path(tempfile.mkdtemp(prefix="fps", dir="/tmp"))
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(d))
    yield d
    shutil.rmtree(d, ignore_errors=True)


def test_control_socket_and_cli(
    layout: dict[str, Path], xdg: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    app = Application(config_for(layout))
    server = UnixControlServer(
        ControlHandlers(app, "evilbot"), socket_path("evilbot", runtime_dir(create=True))
    )
    server.start()
    try:
        handlers = ControlHandlers(app, "evilbot")
        for name in attack_names(layout["evil"]):
            for op, args in (
                ("plugin.load", {"names": name}),
                ("plugin.load", {"names": [name]}),
                ("plugin.unload", {"name": name}),
                ("plugin.reload", {"name": name}),
            ):
                reply = handlers.handle({"op": op, "args": args})
                assert not reply["ok"] and reply["error"]["kind"] == "PluginNotFoundError"
                assert "dotted Python identifier" in reply["error"]["message"]
            for words in (["load", name], ["unload", name], ["reload", name]):
                status = cli_main(["plugin", *words, "--name", "evilbot"])
                err = capsys.readouterr().err
                assert status == 1, err
                assert "dotted Python identifier" in err
        assert app.plugin_manager.loaded() == []
    finally:
        server.stop()
        app.stop()


# ---------------------------------------------------------------------- Zenoh remote control


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def test_zenoh_remote_control(layout: dict[str, Path], xdg: Path) -> None:
    pytest.importorskip("zenoh", reason="the Zenoh channel needs eclipse-zenoh")
    import fawkes.net
    from fawkes.net import ZenohControlClient

    port = _free_port()
    tcp = f"tcp/127.0.0.1:{port}"
    # Remote control is served on the owner-only local socket where the hub has one (TCP
    # control needs credentials there); otherwise on the loopback TCP endpoint.
    local: Any = getattr(fawkes.net, "local_endpoint", None)
    cfg = config_for(layout)
    cfg.set_value("/fawkes/instance_name", "evilnet")
    cfg.set_value("/fawkes/network/enable", True)
    cfg.set_value("/fawkes/network/listen", ["local", tcp] if local else [tcp])
    cfg.set_value("/fawkes/mainapp/desired_loop_time", 10000)
    app = Application(cfg)
    app.start()
    try:
        assert app.network is not None and app.network.is_running()
        where = local("evilnet") if local else tcp
        with ZenohControlClient(where, "evilnet", timeout=10.0) as ctl:
            for name in attack_names(layout["evil"]):
                for op, args in (
                    ("plugin.load", {"names": name}),
                    ("plugin.unload", {"name": name}),
                    ("plugin.reload", {"name": name}),
                ):
                    with pytest.raises(ControlError, match="dotted Python identifier"):
                        ctl.call(op, **args)
        assert app.plugin_manager.loaded() == []
    finally:
        app.stop()


# ---------------------------------------------------------------------- fawkesnet


@pytest.fixture
def short_evil(layout: dict[str, Path]) -> Iterator[Path]:
    """An evil module at a short absolute path (fawkesnet names are at most 31 bytes)."""
    d = Path(tempfile.mkdtemp(prefix="fe", dir="/tmp"))
    evil = d / "evil.py"
    evil.write_text(EVIL.format(marker=str(layout["marker"])))
    yield evil
    shutil.rmtree(d, ignore_errors=True)


def test_fawkesnet_plugin_component(layout: dict[str, Path], short_evil: Path) -> None:
    from fawkes.netcomm import ComponentId, FawkesNetworkClient, PluginMsg
    from fawkes.netcomm.plugin_messages import PluginNameMessage
    from fawkes.plugins.fawkesnet import LISTEN_KEY

    cfg = config_for(layout)
    cfg.set_string(LISTEN_KEY, "127.0.0.1:0")
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    app = Application(cfg)
    app.start()  # plugin requests wait for gaps of a running main loop
    client: Any = None
    try:
        app.plugin_manager.load("fawkesnet")
        server: Any = app.plugin_manager.threads_of("fawkesnet")[0].server  # type: ignore[attr-defined]
        client = FawkesNetworkClient("127.0.0.1", server.port, auto_reconnect=False)
        client.connect()
        P = ComponentId.PLUGINMANAGER
        for name in [*attack_names(short_evil)[1:], "../outside/evil", "../outside/evil.py"]:
            payload = PluginNameMessage(name).encode()
            reply = client.request(P, PluginMsg.LOAD, payload, {PluginMsg.LOADED, 3})
            assert reply.msgid == PluginMsg.LOAD_FAILED
            reply = client.request(P, PluginMsg.UNLOAD, payload, {PluginMsg.UNLOADED, 6})
            assert reply.msgid == PluginMsg.UNLOAD_FAILED
        assert app.plugin_manager.loaded() == ["fawkesnet"]
        cache = app.logger.cache_target
        assert cache is not None
        logged = "\n".join(
            f"{r.message}\n{r.exception or ''}" for r in cache.records(min_level="error")
        )
        assert "dotted Python identifier" in logged
    finally:
        if client is not None:
            with contextlib.suppress(Exception):
                client.disconnect()
        app.stop()


# ---------------------------------------------------------------------- web view


def test_web_view_plugin_api(layout: dict[str, Path]) -> None:
    from starlette.testclient import TestClient

    cfg = config_for(layout)
    cfg.set_value("/webview/port", 0, "uint")
    cfg.set_value("/webview/token", "evil-test-token-0123456789", "string")
    app = Application(cfg)
    app.start()
    try:
        app.plugin_manager.load("webview")
        thread: Any = app.plugin_manager.threads_of("webview")[0]
        auth = {"Authorization": "Bearer evil-test-token-0123456789"}
        with TestClient(thread.server.app, base_url=thread.url) as web:
            for name in [*attack_names(layout["evil"]), "..", "evil.py"]:
                quoted = name.replace("/", "%2F")
                for path in (f"/api/plugins/{quoted}", f"/api/plugins/{name}"):
                    r = web.put(path, json={"desired_state": "loaded"}, headers=auth)
                    assert r.status_code in (400, 404, 405), (path, r.status_code)
                    r = web.post(f"{path}/reload", headers=auth)
                    assert r.status_code in (400, 404, 405), (path, r.status_code)
        assert app.plugin_manager.loaded() == ["webview"]
    finally:
        app.stop()

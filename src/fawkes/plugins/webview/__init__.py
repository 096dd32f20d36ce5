"""The ``webview`` plugin: serves the web view (SPEC §17) while it is loaded.

Config:

``/webview/host`` (string, default ``127.0.0.1``)
    The address to bind; loopback unless you mean to expose the robot.
``/webview/port`` (uint, default 8088)
    The port; 0 picks a free one (the log line says which).
``/webview/token`` (string, default empty: the instance's stored token)
    The token mutating requests need (``Authorization: Bearer <token>``). Empty: the token
    stored (0600) in ``$XDG_STATE_HOME/fawkes/webview-<instance>.token``, made on first use
    and kept across restarts (``fawkes webview token [--new]`` shows or replaces it). It is
    printed at start-up to stdout only, with a URL that hands it to the pages; it never
    reaches a log target.
``/webview/allowed_hosts`` (list of strings, default empty)
    Host names besides the bound address (``127.0.0.1``, ``localhost``, ``[::1]``) under
    which the web view answers, e.g. ``robot.local`` or ``robot.example.org:443``.

One thread, ``webview``: its ``init()`` binds the socket and starts the server (a taken port
fails the load with the reason), its ``finalize()`` stops the server and joins its thread.
The thread itself never loops (WAIT_FOR_WAKEUP, never woken): all work happens in the
server's event loop.
"""

from __future__ import annotations

import sys
from typing import Any

from fawkes.aspect import (
    BlackBoardAspect,
    ConfigurableAspect,
    LoggingAspect,
    PluginDirectorAspect,
)
from fawkes.aspect.webview import WebviewAspect
from fawkes.control.paths import host_name
from fawkes.core import OpMode, Thread
from fawkes.plugin import Plugin

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "WebviewPlugin", "WebviewThread"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8088

#: Config path of the instance name (as ``fawkes run`` sets it).
INSTANCE_NAME_PATH = "/fawkes/instance_name"


class WebviewThread(
    Thread,
    BlackBoardAspect,
    ConfigurableAspect,
    LoggingAspect,
    PluginDirectorAspect,
    WebviewAspect,
):
    """Runs the web view server from ``init()`` to ``finalize()``.

    Attributes:
        server: The running ``WebviewServer`` (None outside init..finalize).
    """

    def __init__(self) -> None:
        super().__init__("webview", OpMode.WAIT_FOR_WAKEUP)
        self.server: Any = None

    def _config(self, path: str, default: Any, kind: type) -> Any:
        value = self.config.get_value(path, default)
        if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
            raise ValueError(f"{path} must be an integer port, got {value!r}")
        if kind is str and not isinstance(value, str):
            raise ValueError(f"{path} must be a string, got {value!r}")
        return value

    def _allowed_hosts(self) -> tuple[str, ...]:
        value: object = self.config.get_value("/webview/allowed_hosts", [])
        if isinstance(value, str):
            value = [v for v in value.replace(",", " ").split() if v]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise ValueError(f"/webview/allowed_hosts must be a list of host names, got {value!r}")
        return tuple(v.strip() for v in value if isinstance(v, str) and v.strip())

    def instance_name(self) -> str:
        """The instance's name: ``/fawkes/instance_name``, else the host name."""
        value = self.config.get_value(INSTANCE_NAME_PATH, "")
        return value if isinstance(value, str) and value else host_name()

    def _protected(self) -> set[str]:
        """The plugins whose unload would stop this thread (its own, and meta plugins of it)."""
        mine: set[str] = set()
        stats = self.plugin_manager.statistics()
        for status in stats.loaded:
            if self.name in status.threads:
                mine.add(status.name)
        for status in stats.loaded:
            if status.meta and mine & set(status.members):
                mine.add(status.name)
        return mine

    def init(self) -> None:
        """Read the config, start the server, announce the URL and the token."""
        from fawkes.control.paths import check_instance_name
        from fawkes.webview import WebviewServer, WebviewServices
        from fawkes.webview.token import TokenStore, token_path

        host = self._config("/webview/host", DEFAULT_HOST, str)
        port = self._config("/webview/port", DEFAULT_PORT, int)
        if not 0 <= port <= 65535:
            raise ValueError(f"/webview/port must be 0..65535, got {port}")
        configured = self._config("/webview/token", "", str)
        store: TokenStore | None = None
        if configured:
            token = configured
        else:
            store = TokenStore(token_path(check_instance_name(self.instance_name())))
            token = store.current()
        services = WebviewServices(
            blackboard=self.blackboard,
            config=self.config,
            logger=self.logger,
            plugin_manager=self.plugin_manager,
            registry=self.webview_registry,
            token=token,
            owner=self.name,
            protected_plugins=self._protected,
            allowed_hosts=self._allowed_hosts(),
            token_source=store.current if store is not None else None,
        )
        server = WebviewServer(services, host, port)
        server.start()
        self.server = server
        # The token goes to stdout only, never to a log target (SPEC §24).
        where = (
            f"stored in {store.path}; 'fawkes webview token' prints it"
            if store is not None
            else "configured in /webview/token"
        )
        self.logger.log_info(
            self.name,
            f"web view on {server.url}/ (the token is {where}; the URL printed on stdout "
            "hands it to the browser)",
        )
        print(f"fawkes web view: {server.url}/#token={token}", file=sys.stdout, flush=True)

    def finalize(self) -> None:
        """Stop the server and join its threads; close the readers kept for messages."""
        from fawkes.control.blackboard_ops import close_message_sender

        server, self.server = self.server, None
        if server is not None and not server.stop():
            self.logger.log_warn(self.name, "web view server threads did not all stop in time")
        close_message_sender(self.blackboard, self.name)

    @property
    def url(self) -> str:
        """The server's base URL (empty when not running)."""
        return str(self.server.url) if self.server is not None else ""

    @property
    def token(self) -> str:
        """The access token (empty when not running)."""
        return str(self.server.services.current_token()) if self.server is not None else ""


class WebviewPlugin(Plugin):
    """Web view: browse the blackboard, plugins, log, config and statistics in a browser."""

    description = "Web view: blackboard, plugins, log, config, statistics and the robot"

    def threads(self) -> list[Thread]:
        """The one server thread."""
        return [WebviewThread()]


PLUGIN = WebviewPlugin

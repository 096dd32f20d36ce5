"""``HostGuard``: the web view answers only requests addressed to it, and WebSockets only from
its own pages (SPEC §24).

Two attacks from a web page a user happens to open while the web view runs:

* **DNS rebinding**: ``evil.example`` resolves to 127.0.0.1 after the page loaded, so the
  page's scripts may read the web view as if it were their own site. Their requests carry
  ``Host: evil.example:8088``; the web view answers only ``Host`` values naming its bound
  address (``127.0.0.1:PORT``, ``localhost:PORT``, ``[::1]:PORT``, the bound host) or a name
  configured in ``/webview/allowed_hosts``.
* **Cross-site WebSocket hijacking**: a page of another origin opens
  ``ws://127.0.0.1:8088/api/ws`` (browsers do not apply CORS to WebSockets) and reads live
  data and logs. A request with an ``Origin`` header is answered only if that origin is the
  web view's own (same scheme, host and port as the ``Host`` the request names); tools send
  no ``Origin`` and are unaffected.

Everything else gets ``403`` with a text saying why (JSON under ``/api/``, plain text
otherwise, an HTTP denial response for a WebSocket handshake).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterable
from urllib.parse import urlsplit

from starlette.responses import PlainTextResponse, Response
from starlette.types import ASGIApp, Receive, Scope, Send

from fawkes.webview.rest import error

__all__ = ["LOOPBACK_NAMES", "HostGuard", "HostGuardMiddleware"]

_log = logging.getLogger("fawkes.webview")

#: Host names (without port) that always name a web view bound to a loopback or any address.
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")

_WILDCARDS = frozenset({"", "0.0.0.0", "::", "[::]"})
_DEFAULT_PORTS = {"http": 80, "https": 443, "ws": 80, "wss": 443}


def _bracket(host: str) -> str:
    """``host`` as it appears in a Host header (IPv6 literals in brackets), lower case."""
    host = host.strip().lower()
    if ":" in host and not host.startswith("["):
        return f"[{host}]"
    return host


def _split_host(value: str) -> tuple[str, int | None]:
    """A ``host[:port]`` value as (host, port or None); ``ValueError`` if malformed."""
    value = value.strip().lower()
    if value.startswith("["):
        end = value.find("]")
        if end < 0:
            raise ValueError(value)
        host, rest = value[: end + 1], value[end + 1 :]
        if not rest:
            return host, None
        if not rest.startswith(":"):
            raise ValueError(value)
        port_text = rest[1:]
    elif value.count(":") == 1:
        host, port_text = value.split(":")
    elif ":" in value:  # a bare IPv6 literal in the configuration
        return f"[{value}]", None
    else:
        return value, None
    if not port_text.isdigit() or not 0 < int(port_text) <= 65535:
        raise ValueError(value)
    return host, int(port_text)


class HostGuard:
    """Which ``Host`` values the web view answers, and the same-origin rule.

    Args:
        names: Extra host names (``/webview/allowed_hosts``): ``robot.local`` (at the bound
            port) or ``robot.local:443`` (exactly that, e.g. behind a reverse proxy).

    Until :meth:`bind` names the bound address only the ``names`` with a port are allowed.
    """

    def __init__(self, names: Iterable[str] = ()) -> None:
        self._names: list[tuple[str, int | None]] = []
        for name in names:
            try:
                self._names.append(_split_host(name))
            except ValueError:
                raise ValueError(
                    f"/webview/allowed_hosts: {name!r} is not a host name or host:port"
                ) from None
        self._allowed: frozenset[str] = frozenset()
        self._port = 0
        self._lock = threading.Lock()
        self.refused = 0
        self.bind("", 0)

    def bind(self, host: str, port: int) -> None:
        """Allow the names of the address ``host:port`` the server listens on."""
        hosts = list(LOOPBACK_NAMES)
        if _bracket(host) not in _WILDCARDS:
            hosts.append(_bracket(host))
        allowed: set[str] = set()
        if port:
            allowed.update(f"{h}:{port}" for h in hosts)
            if port == 80:
                allowed.update(hosts)
        for name, name_port in self._names:
            if name_port is not None:
                allowed.add(f"{name}:{name_port}")
                if name_port in (80, 443):
                    allowed.add(name)
            elif port:
                allowed.add(f"{name}:{port}")
                if port == 80:
                    allowed.add(name)
        self._port = port
        self._allowed = frozenset(allowed)

    def allowed(self) -> list[str]:
        """The Host values answered, sorted."""
        return sorted(self._allowed)

    def host_problem(self, host: str | None) -> str | None:
        """Why a request with this ``Host`` header is refused, or None if it is answered."""
        if host is None:
            return "the request has no Host header; the web view answers only requests naming it"
        if host.strip().lower() in self._allowed:
            return None
        names = ", ".join(self.allowed()) or "none yet"
        return (
            f"Host {host!r} is not an address of this web view ({names}); to reach it under "
            "another name, add that name to the config value /webview/allowed_hosts"
        )

    @staticmethod
    def origin_problem(origin: str | None, host: str, scheme: str, websocket: bool) -> str | None:
        """Why a request with this ``Origin`` is refused (None: no Origin, or same-origin)."""
        if origin is None:
            return None
        what = "WebSocket" if websocket else "request"
        mine = f"{'https' if scheme in ('https', 'wss') else 'http'}://{host.strip().lower()}"
        try:
            parts = urlsplit(origin.strip().lower())
            port = parts.port
        except ValueError:
            parts, port = None, None
        if parts is not None and parts.scheme in ("http", "https") and parts.hostname:
            default = _DEFAULT_PORTS[parts.scheme]
            theirs = (parts.scheme, _bracket(parts.hostname), port or default)
            try:
                my_host, my_port = _split_host(host)
            except ValueError:
                my_host, my_port = host.strip().lower(), None
            my_scheme = "https" if scheme in ("https", "wss") else "http"
            if theirs == (my_scheme, my_host, my_port or _DEFAULT_PORTS[my_scheme]):
                return None
        return (
            f"{what} from origin {origin!r} refused: only pages of this web view ({mine}) may "
            "use it; tools that send no Origin header are not affected"
        )

    def problem(self, scope: Scope) -> str | None:
        """Why the request ``scope`` is refused, or None."""
        host: str | None = None
        origin: str | None = None
        for key, value in scope.get("headers", []):
            if key == b"host":
                host = value.decode("latin-1")
            elif key == b"origin":
                origin = value.decode("latin-1")
        reason = self.host_problem(host)
        if reason is None and host is not None:
            scheme = str(scope.get("scheme", "http"))
            reason = self.origin_problem(origin, host, scheme, scope["type"] == "websocket")
        if reason is not None:
            with self._lock:
                self.refused += 1
        return reason


class HostGuardMiddleware:
    """ASGI middleware: refuses (403) what :meth:`HostGuard.problem` names."""

    def __init__(self, app: ASGIApp, guard: HostGuard) -> None:
        self.app = app
        self.guard = guard

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        reason = self.guard.problem(scope)
        if reason is None:
            await self.app(scope, receive, send)
            return
        _log.debug("web view: refused %s %s: %s", scope["type"], scope.get("path", ""), reason)
        if scope["type"] == "websocket":
            if "websocket.http.response" in scope.get("extensions", {}):
                deny = PlainTextResponse(f"403 Forbidden: {reason}\n", status_code=403)
                await deny(scope, receive, send)
            else:  # the server answers the handshake with a bare 403
                await send({"type": "websocket.close", "code": 1008})
            return
        response: Response
        if str(scope.get("path", "")).startswith("/api/"):
            response = error(403, reason)
        else:
            response = PlainTextResponse(f"403 Forbidden: {reason}\n", status_code=403)
        await response(scope, receive, send)

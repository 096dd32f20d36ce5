"""``create_app``: the web view's Starlette application (REST API, WebSocket, pages).

Routing order: the built-in API and pages, then the routes other plugins added through
``WebviewAspect`` (read from the registry, rebuilt when it changes), then a 404 (JSON under
``/api/``). The core web view serves no bundled plugin's data: the demo map of the robot view
(``/api/demo/map``) is a route the ``sim`` plugin adds.
"""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import JSONResponse, PlainTextResponse, Response
from starlette.routing import BaseRoute, Match, Route, WebSocketRoute
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from fawkes.webview import api_blackboard, api_system
from fawkes.webview._workers import Workers
from fawkes.webview.guard import HostGuard, HostGuardMiddleware
from fawkes.webview.hub import Hub
from fawkes.webview.openapi import openapi_spec
from fawkes.webview.rest import MAX_BODY, BadRequest, error, ok
from fawkes.webview.services import WebviewServices

__all__ = ["STATIC_DIR", "create_app"]

_log = logging.getLogger("fawkes.webview")

#: The directory of the pages, scripts and styles (inside the package; no CDN).
STATIC_DIR = Path(__file__).resolve().parent / "static"

_SECURITY_HEADERS = [
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (
        b"content-security-policy",
        b"default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'; "
        b"connect-src 'self'; frame-ancestors 'self'",
    ),
]


class _SecurityHeaders:
    """Adds security headers (a strict CSP: everything comes from this server)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                present = {k.lower() for k, _ in headers}
                headers += [(k, v) for k, v in _SECURITY_HEADERS if k not in present]
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, send_with_headers)


class _Extensions:
    """Router default: plugin routes from the registry, then a 404."""

    def __init__(self, services: WebviewServices) -> None:
        self._services = services
        self._version = -1
        self._routes: list[BaseRoute] = []

    def routes(self) -> list[BaseRoute]:
        registry = self._services.registry
        if registry.version != self._version:
            self._version = registry.version
            self._routes = list(registry.routes())
        return self._routes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] in ("http", "websocket"):
            partial: tuple[BaseRoute, Scope] | None = None
            for route in self.routes():
                match, child = route.matches(scope)
                if match is Match.FULL:
                    scope.update(child)
                    await route.handle(scope, receive, send)
                    return
                if match is Match.PARTIAL and partial is None:
                    partial = (route, child)
            if partial is not None:
                scope.update(partial[1])
                await partial[0].handle(scope, receive, send)
                return
        if scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008})
            return
        if scope["type"] != "http":
            return
        path = scope.get("path", "")
        response: Response
        if path.startswith("/api/"):
            response = error(404, f"no API route {path}")
        else:
            response = PlainTextResponse(f"not found: {path}", status_code=404)
        await response(scope, receive, send)


_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".svg": "image/svg+xml",
    ".png": "image/png",
    ".json": "application/json",
}


class _Assets:
    """The files of ``static/``, read once into memory and served with ETags (no threads)."""

    def __init__(self, directory: Path) -> None:
        self.files: dict[str, tuple[bytes, str, str]] = {}
        for path in sorted(directory.iterdir()):
            kind = _TYPES.get(path.suffix)
            if path.is_file() and kind is not None:
                body = path.read_bytes()
                etag = '"' + hashlib.sha1(body).hexdigest()[:16] + '"'
                self.files[path.name] = (body, kind, etag)

    def response(self, request: Request, name: str) -> Response:
        entry = self.files.get(name)
        if entry is None:
            return PlainTextResponse(f"not found: /static/{name}", status_code=404)
        body, kind, etag = entry
        headers = {"ETag": etag, "Cache-Control": "no-cache"}
        if request.headers.get("if-none-match") == etag:
            return Response(status_code=304, headers=headers)
        return Response(body, media_type=kind, headers=headers)


async def _bad_request(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, BadRequest)
    return error(exc.status, exc.message, **exc.extra)


async def _http_exception(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, HTTPException)
    if request.url.path.startswith("/api/"):
        return error(exc.status_code, str(exc.detail))
    return PlainTextResponse(str(exc.detail), status_code=exc.status_code)


async def _internal_error(request: Request, exc: Exception) -> Response:
    _log.error(
        "web view: %s %s failed: %s: %s",
        request.method,
        request.url.path,
        type(exc).__name__,
        exc,
        exc_info=exc,
    )
    return JSONResponse(
        {"error": f"internal error: {type(exc).__name__}: {exc}", "status": 500},
        status_code=500,
    )


def create_app(services: WebviewServices) -> Starlette:
    """The web view as an ASGI application.

    ``app.state`` holds ``services``, ``workers`` (threads of blocking requests; close them
    with ``app.state.workers.close()`` when done), ``hub`` (the WebSocket hub; call
    ``app.state.hub.close()`` when the server stopped) and ``guard`` (the
    :class:`~fawkes.webview.guard.HostGuard`: only requests whose ``Host`` names the bound
    address or ``services.allowed_hosts`` are answered; :class:`WebviewServer` calls
    ``guard.bind(host, port)``, a test client must do it too and use such a base URL).
    """
    hub = Hub(
        services,
        stats=lambda: api_system.stats_dict(services),
        plugins=lambda: api_system.plugin_list(services),
    )
    extensions = _Extensions(services)

    async def openapi(request: Request) -> Response:
        extra = [
            (str(getattr(r, "path", "")), sorted(getattr(r, "methods", None) or ["GET"]))
            for r in extensions.routes()
            if isinstance(getattr(r, "path", None), str)
        ]
        return ok(openapi_spec(extra))

    assets = _Assets(STATIC_DIR)

    async def index(request: Request) -> Response:
        return assets.response(request, "index.html")

    async def docs(request: Request) -> Response:
        return assets.response(request, "docs.html")

    async def static(request: Request) -> Response:
        return assets.response(request, str(request.path_params["name"]))

    routes: list[BaseRoute] = [
        *api_blackboard.routes(),
        *api_system.routes(),
        Route("/api/openapi.json", openapi, methods=["GET"]),
        WebSocketRoute("/api/ws", hub.endpoint),
        Route("/", index, methods=["GET"]),
        Route("/docs", docs, methods=["GET"]),
        Route("/static/{name}", static, methods=["GET", "HEAD"]),
    ]
    handlers: dict[Any, Any] = {
        BadRequest: _bad_request,
        HTTPException: _http_exception,
        Exception: _internal_error,
    }
    app = Starlette(routes=routes, exception_handlers=handlers, max_body_size=MAX_BODY)
    app.router.default = extensions
    guard = HostGuard(services.allowed_hosts)
    app.add_middleware(HostGuardMiddleware, guard=guard)
    app.add_middleware(_SecurityHeaders)
    app.state.services = services
    app.state.workers = Workers()
    app.state.hub = hub
    app.state.guard = guard
    return app

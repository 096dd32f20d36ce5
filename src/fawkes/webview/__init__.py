"""The web view (SPEC §17): REST API, WebSocket streams and pages of a running fawkes.

:class:`WebviewServer` serves :func:`create_app` (Starlette) with uvicorn from a thread of
its own; the bundled ``webview`` plugin (:mod:`fawkes.plugins.webview`) runs one. Pages,
scripts and styles come from the package (``static/``), never from a CDN. Other plugins add
pages and routes through :class:`fawkes.aspect.webview.WebviewAspect`. See
``docs/webview.md``.
"""

from fawkes.webview.asgi import STATIC_DIR, create_app
from fawkes.webview.guard import HostGuard
from fawkes.webview.hub import Hub
from fawkes.webview.openapi import openapi_spec
from fawkes.webview.server import WebviewServer
from fawkes.webview.services import ROBOT_VIEW_DEFAULTS, WebviewServices
from fawkes.webview.token import TokenStore, new_token, token_path

__all__ = [
    "ROBOT_VIEW_DEFAULTS",
    "STATIC_DIR",
    "HostGuard",
    "Hub",
    "TokenStore",
    "WebviewServer",
    "WebviewServices",
    "create_app",
    "new_token",
    "openapi_spec",
    "token_path",
]

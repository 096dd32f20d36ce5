"""Shared pieces of the REST API: JSON errors, the token check, request bodies."""

from __future__ import annotations

import json
import secrets
from typing import TYPE_CHECKING

from starlette.requests import Request
from starlette.responses import JSONResponse

from fawkes.webview._plain import plain

if TYPE_CHECKING:
    from fawkes.webview.services import WebviewServices

__all__ = [
    "WRONG_TOKEN",
    "BadRequest",
    "authorized",
    "check_token",
    "error",
    "json_body",
    "ok",
    "services_of",
]

#: The answer to a wrong (e.g. stale) token: what it means and what to do.
WRONG_TOKEN = (
    "wrong token: this is not the web view's current token (it may have been replaced with "
    "'fawkes webview token --new'); run 'fawkes webview token' on the robot to see the "
    "current one, then enter it at 'token' (top right of the page) or send it as "
    "'Authorization: Bearer <token>'"
)

#: Largest request body the API reads (bytes).
MAX_BODY = 1 << 20


class BadRequest(Exception):
    """A request the API refuses; becomes a JSON error response.

    Args:
        status: The HTTP status code.
        message: What was wrong, naming the bad input.
        extra: More keys for the JSON body.
    """

    def __init__(self, status: int, message: str, **extra: object) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.extra = extra


def error(status: int, message: str, **extra: object) -> JSONResponse:
    """A JSON error response ``{"error": message, "status": status, ...}``."""
    body = {"error": message, "status": status, **plain(extra)}
    headers = {"WWW-Authenticate": "Bearer"} if status == 401 else None
    return JSONResponse(body, status_code=status, headers=headers)


def ok(data: object, status: int = 200, headers: dict[str, str] | None = None) -> JSONResponse:
    """A JSON response with ``data`` made JSON-ready."""
    return JSONResponse(plain(data), status_code=status, headers=headers)


def services_of(request: Request) -> WebviewServices:
    """The services of the app serving ``request``."""
    services: WebviewServices = request.app.state.services
    return services


def authorized(request: Request) -> bool:
    """True if the request carries the right bearer token."""
    header = request.headers.get("authorization", "")
    scheme, _, value = header.partition(" ")
    if scheme.lower() != "bearer" or not value.strip():
        return False
    return _same_token(value, services_of(request))


def _same_token(value: str, services: WebviewServices) -> bool:
    """Constant-time comparison (as bytes: a header may hold any character)."""
    given = value.strip().encode("utf-8", "replace")
    return secrets.compare_digest(given, services.current_token().encode("utf-8"))


def check_token(request: Request) -> None:
    """Refuse a mutating request without the right token.

    Raises:
        BadRequest: 401 without a bearer token, 403 with a wrong one.
    """
    header = request.headers.get("authorization", "")
    scheme, _, value = header.partition(" ")
    if scheme.lower() != "bearer" or not value.strip():
        raise BadRequest(
            401,
            "this request changes the system and needs 'Authorization: Bearer <token>' "
            "(the token is in the URL printed when the web view starts; "
            "'fawkes webview token' shows it)",
        )
    if not _same_token(value, services_of(request)):
        raise BadRequest(403, WRONG_TOKEN)


async def json_body(request: Request) -> object:
    """The request body parsed as JSON (an empty body is ``{}``).

    Raises:
        BadRequest: 413 if it is too large, 400 if it is not JSON.
    """
    raw = await request.body()
    if len(raw) > MAX_BODY:
        raise BadRequest(413, f"request body of {len(raw)} bytes exceeds {MAX_BODY} bytes")
    if not raw.strip():
        return {}
    try:
        return json.loads(raw)
    except (ValueError, RecursionError) as e:
        raise BadRequest(400, f"request body is not valid JSON: {e}") from None


async def json_object(request: Request) -> dict[str, object]:
    """The request body as a JSON object.

    Raises:
        BadRequest: If it is not a JSON object.
    """
    body = await json_body(request)
    if not isinstance(body, dict):
        raise BadRequest(400, f"request body must be a JSON object, got {type(body).__name__}")
    return body

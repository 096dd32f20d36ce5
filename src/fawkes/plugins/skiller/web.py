"""The web view's "Skills" page and its REST routes, added by the skiller thread (WebviewAspect).

- ``GET /skiller/`` (and ``/skiller/skills.js``, ``/skiller/skills.css``): the page, shown in
  the web view's frame under the "Skills" navigation entry;
- ``GET /api/skiller``: the running skill string, status, error, msgid, controller and, per
  call, its state machine graph, active state, sub-skill and transition trace;
- ``GET /api/skiller/skills``: every skill with its doc, parameters and graph;
- ``POST /api/skiller/exec`` ``{"skill_string": "...", "steal": false}`` (token): send an
  ExecSkillMessage (with ``steal``, an AcquireControlMessage(steal) first); 409 if another
  reader controls the skiller exclusively;
- ``POST /api/skiller/stop`` (token): stop the skill string (acquire control, StopExec,
  release — ignored while another reader is in control, 409);
- ``POST /api/skiller/release`` (token): release control the page took.

Messages go through one reader the skiller opened for the web view (owner
``webview-skills``), so they have a source like any other controller's.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from starlette.requests import Request
from starlette.responses import Response
from starlette.routing import Route

from fawkes.webview.rest import BadRequest, check_token, json_object, ok

if TYPE_CHECKING:
    from fawkes.plugins.skiller.thread import SkillerThread

__all__ = ["STATIC", "routes"]

STATIC = Path(__file__).resolve().parent / "static"
"""The page's files."""

_FILES = {
    "": ("skills.html", "text/html; charset=utf-8"),
    "skills.js": ("skills.js", "text/javascript; charset=utf-8"),
    "skills.css": ("skills.css", "text/css; charset=utf-8"),
}


def routes(thread: SkillerThread) -> list[Route]:
    """The routes of the Skills page, bound to ``thread``."""

    async def page(request: Request) -> Response:
        name, kind = _FILES[str(request.path_params.get("name", ""))]
        return Response(
            (STATIC / name).read_bytes(), media_type=kind, headers={"Cache-Control": "no-cache"}
        )

    async def status(request: Request) -> Response:
        return ok(thread.snapshot())

    async def skills(request: Request) -> Response:
        return ok(thread.skills())

    def foreign_controller(steal: bool) -> str:
        controller = str(thread.skiller.exclusive_controller)
        if controller and controller != thread.web_reader_serial() and not steal:
            return controller
        return ""

    async def execute(request: Request) -> Response:
        check_token(request)
        body = await json_object(request)
        text = body.get("skill_string")
        steal = body.get("steal", False)
        if not isinstance(text, str) or not text.strip():
            raise BadRequest(400, "skill_string must be a non-empty string, e.g. wait(seconds=1)")
        if len(text.encode()) > 1023:
            raise BadRequest(400, "skill_string is longer than 1023 bytes")
        if not isinstance(steal, bool):
            raise BadRequest(400, f"steal must be true or false, got {steal!r}")
        other = foreign_controller(steal)
        if other:
            raise BadRequest(
                409,
                f"the skiller is controlled exclusively by {other}: not executed "
                "(tick 'take control' to steal it)",
            )
        if steal:
            thread.send("AcquireControlMessage", steal_control=True)
        msgid = thread.send("ExecSkillMessage", skill_string=text)
        return ok({"msgid": msgid, "skill_string": text})

    async def stop(request: Request) -> Response:
        check_token(request)
        other = foreign_controller(False)
        if other:
            raise BadRequest(409, f"the skiller is controlled exclusively by {other}: not stopped")
        mine = bool(thread.skiller.exclusive_controller)
        if not mine:
            thread.send("AcquireControlMessage", steal_control=False)
        msgid = thread.send("StopExecMessage")
        if not mine:
            thread.send("ReleaseControlMessage")
        return ok({"msgid": msgid})

    async def release(request: Request) -> Response:
        check_token(request)
        msgid = thread.send("ReleaseControlMessage")
        return ok({"msgid": msgid})

    return [
        Route("/skiller/", page, methods=["GET"]),
        Route("/skiller/{name:str}", _guard(page), methods=["GET"]),
        Route("/api/skiller", status, methods=["GET"]),
        Route("/api/skiller/skills", skills, methods=["GET"]),
        Route("/api/skiller/exec", execute, methods=["POST"]),
        Route("/api/skiller/stop", stop, methods=["POST"]),
        Route("/api/skiller/release", release, methods=["POST"]),
    ]


def _guard(fn: Any) -> Any:
    """Only the page's own files under ``/skiller/NAME``; anything else is a 404."""

    async def guarded(request: Request) -> Response:
        if str(request.path_params.get("name", "")) not in _FILES:
            return Response("not found", status_code=404, media_type="text/plain")
        result: Response = await fn(request)
        return result

    return guarded

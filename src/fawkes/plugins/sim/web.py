"""``SimMapWebThread``: the sim serves its world's map to the web view (``GET /api/demo/map``).

The core web view knows no bundled plugin: its robot view asks ``/webview/robot/map_url``
(default ``/api/demo/map``) for the map, and the sim, which owns the world, adds that route
through :class:`~fawkes.aspect.WebviewAspect`. The answer is the map named by ``/demo/map``
as JSON (:meth:`~fawkes.plugins._demo.map.MapData.to_dict`); it is kept per thread for the map
name it was made for, so a second application in the process has its own, and a changed
``/demo/map`` is read again. A map that cannot be read is a JSON 404 naming the reason.

This module imports Starlette (the ``web`` extra); the sim plugin adds the thread only when
Starlette is installed.
"""

from __future__ import annotations

import threading

from starlette.requests import Request
from starlette.responses import JSONResponse
from starlette.routing import Route

from fawkes.aspect import ConfigurableAspect
from fawkes.aspect.webview import WebviewAspect
from fawkes.core import OpMode, Thread
from fawkes.errors import ConfigError
from fawkes.plugins._demo.map import MAP_CONFIG_KEY, map_from_config

__all__ = ["MAP_ROUTE", "SimMapWebThread"]

#: Where the map is served (the robot view's default ``/webview/robot/map_url``).
MAP_ROUTE = "/api/demo/map"


class SimMapWebThread(Thread, ConfigurableAspect, WebviewAspect):
    """Adds ``GET /api/demo/map`` to the web view; never woken (it only serves requests)."""

    def __init__(self) -> None:
        super().__init__("SimMapWebThread", OpMode.WAIT_FOR_WAKEUP)
        self._lock = threading.Lock()
        self._cached: tuple[str, dict[str, object]] | None = None
        self.webview_routes = [Route(MAP_ROUTE, self._serve_map, methods=["GET"])]

    def map_data(self) -> dict[str, object]:
        """The map named by ``/demo/map`` as JSON-ready data (kept for that name).

        Raises:
            OSError: If the map file cannot be read.
            ValueError: If it is not a valid map, or ``/demo/map`` is not a string.
        """
        try:
            spec = str(self.config.get_value(MAP_CONFIG_KEY, ""))
        except ConfigError:
            spec = ""
        with self._lock:
            cached = self._cached
        if cached is not None and cached[0] == spec:
            return cached[1]
        data = map_from_config(self.config).to_dict()
        with self._lock:
            self._cached = (spec, data)
        return data

    async def _serve_map(self, request: Request) -> JSONResponse:
        try:
            data = self.map_data()
        except (OSError, ValueError, ConfigError) as e:
            return JSONResponse({"error": f"no demo map: {e}", "status": 404}, status_code=404)
        return JSONResponse(data)

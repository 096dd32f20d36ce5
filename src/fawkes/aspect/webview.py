"""``WebviewAspect``: a thread adds pages and REST routes to the web view.

The registry of contributions lives in the Application (one :class:`WebviewRegistry` per
``WebviewAspectIniFin``), not in the web server: a thread with ``WebviewAspect`` can be
initialised whether or not the ``webview`` plugin is loaded, and the web server, when it
runs, only reads the registry. Contributions are class attributes of the thread (overridable
per instance before the thread is added)::

    class MapThread(Thread, WebviewAspect):
        webview_routes = [Route("/api/demo/map", map_endpoint)]
        webview_nav = [WebviewNavEntry("Map", "/demo/map.html")]

Routes are Starlette routes (anything with ``matches(scope)`` and ``handle(scope, receive,
send)``); they are registered when the thread is initialised and removed when it is
finalised. This module does not import Starlette, so the aspect works without the ``web``
extra installed.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = [
    "WebviewAspect",
    "WebviewAspectIniFin",
    "WebviewContribution",
    "WebviewNavEntry",
    "WebviewRegistry",
]


@dataclass(frozen=True, slots=True)
class WebviewNavEntry:
    """A page another plugin adds to the web view's navigation.

    Attributes:
        title: The text of the navigation entry.
        url: Where the page is served (usually by one of the thread's ``webview_routes``);
            the web view shows it in a frame below its navigation bar.
    """

    title: str
    url: str


@dataclass(frozen=True, slots=True)
class WebviewContribution:
    """What one thread added: its routes and navigation entries.

    Attributes:
        owner: The thread's name.
        routes: Its Starlette routes.
        nav: Its navigation entries.
    """

    owner: str
    routes: tuple[object, ...]
    nav: tuple[WebviewNavEntry, ...]


class WebviewRegistry:
    """The pages and routes threads added to the web view, and what the view reads.

    Thread-safe. :attr:`version` grows with every change, so the web server can rebuild its
    routing only when something changed.

    Args:
        statistics: Returns the Application's statistics (``app.statistics``), or None.
    """

    def __init__(self, statistics: Callable[[], object] | None = None) -> None:
        self._lock = threading.Lock()
        self._contributions: dict[str, WebviewContribution] = {}
        self._version = 0
        self.statistics = statistics

    @property
    def version(self) -> int:
        """A counter that changes whenever a contribution is added or removed."""
        return self._version

    def add(
        self, owner: str, routes: Sequence[object] = (), nav: Sequence[WebviewNavEntry] = ()
    ) -> None:
        """Register the routes and navigation entries of ``owner``.

        Raises:
            ValueError: If ``owner`` contributed already, or a route or entry is malformed.
        """
        checked_routes = tuple(_check_route(owner, r) for r in routes)
        checked_nav = tuple(_check_nav(owner, n) for n in nav)
        with self._lock:
            if owner in self._contributions:
                raise ValueError(f"web view contribution of {owner!r} is registered already")
            self._contributions[owner] = WebviewContribution(owner, checked_routes, checked_nav)
            self._version += 1

    def remove(self, owner: str) -> None:
        """Remove the contribution of ``owner`` (a no-op if there is none)."""
        with self._lock:
            if self._contributions.pop(owner, None) is not None:
                self._version += 1

    def contributions(self) -> list[WebviewContribution]:
        """Every contribution, in registration order."""
        with self._lock:
            return list(self._contributions.values())

    def routes(self) -> list[Any]:
        """Every contributed route, in registration order."""
        return [r for c in self.contributions() for r in c.routes]

    def nav(self) -> list[tuple[str, WebviewNavEntry]]:
        """Every navigation entry with its owner, in registration order."""
        return [(c.owner, n) for c in self.contributions() for n in c.nav]


def _check_route(owner: str, route: object) -> object:
    if not (callable(getattr(route, "matches", None)) and callable(getattr(route, "handle", None))):
        raise ValueError(
            f"web view route of {owner!r} is not a Starlette route (needs matches() and "
            f"handle()): {route!r}"
        )
    return route


def _check_nav(owner: str, entry: object) -> WebviewNavEntry:
    if isinstance(entry, tuple) and len(entry) == 2:
        entry = WebviewNavEntry(*entry)
    if (
        not isinstance(entry, WebviewNavEntry)
        or not isinstance(entry.title, str)
        or not isinstance(entry.url, str)
        or not entry.title
        or not entry.url.startswith("/")
    ):
        raise ValueError(
            f"web view navigation entry of {owner!r} must be a WebviewNavEntry(title, url) "
            f"with a non-empty title and a url starting with '/', got {entry!r}"
        )
    return entry


class WebviewAspect(Aspect):
    """Thread aspect: add pages and REST routes to the web view.

    Works without the web view loaded: the contributions go to the Application's registry,
    and a web view started later serves them too.

    Attributes:
        webview_routes: Starlette routes to serve (registered at init, removed at finalize).
        webview_nav: Navigation entries for pages the routes serve.
        webview_registry: The registry (given when the aspect is initialised).
    """

    webview_routes: Sequence[object] = ()
    webview_nav: Sequence[WebviewNavEntry] = ()
    webview_registry = AspectResource[WebviewRegistry]("WebviewAspect")


class WebviewAspectIniFin(AspectIniFin):
    """Registers a thread's web view contributions; owns the Application's registry.

    Args:
        statistics: Returns the Application's statistics (for the web view's stats page).
    """

    aspect = WebviewAspect

    def __init__(self, statistics: Callable[[], object] | None = None) -> None:
        self.registry = WebviewRegistry(statistics)
        self._users: list[Thread] = []
        self._lock = threading.Lock()

    def init(self, thread: Thread) -> None:
        """Register the thread's routes and navigation entries; refuse malformed ones."""
        assert isinstance(thread, WebviewAspect)
        self.registry.add(thread.name, list(thread.webview_routes), list(thread.webview_nav))
        thread.webview_registry = self.registry
        with self._lock:
            self._users.append(thread)

    def finalize(self, thread: Thread) -> None:
        """Remove the thread's contributions."""
        assert isinstance(thread, WebviewAspect)
        self.registry.remove(thread.name)
        del thread.webview_registry
        with self._lock:
            self._users = [t for t in self._users if t is not thread]

    def users(self) -> int:
        """Threads whose contributions are registered now."""
        with self._lock:
            return len(self._users)

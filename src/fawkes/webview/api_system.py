"""REST routes of plugins, configuration, log, statistics, and the web view itself."""

from __future__ import annotations

import dataclasses
import logging
from typing import TYPE_CHECKING

from starlette.convertors import Convertor, register_url_convertor
from starlette.requests import Request
from starlette.responses import Response
from starlette.routing import Route

from fawkes.config.values import check_path
from fawkes.errors import (
    ConfigError,
    ConfigTypeMismatchError,
    FawkesError,
    PluginError,
    PluginNotFoundError,
)
from fawkes.logging.level import LogLevel
from fawkes.plugin.loader import check_plugin_name
from fawkes.plugin.manager import META_PREFIX
from fawkes.webview.rest import (
    BadRequest,
    authorized,
    check_token,
    json_object,
    ok,
    services_of,
)
from fawkes.webview.services import ROBOT_VIEW_DEFAULTS

if TYPE_CHECKING:
    from fawkes.config.configuration import Configuration
    from fawkes.config.values import ConfigEntry
    from fawkes.plugin.plugin import PluginInfo
    from fawkes.webview._workers import Workers
    from fawkes.webview.services import WebviewServices

__all__ = ["HIDDEN_CONFIG_PATHS", "routes"]


class _ConfigPathConvertor(Convertor[str]):
    """Like Starlette's ``path`` convertor, but any character (a newline too) matches.

    A config path with odd characters must reach the handler, which answers 400 naming the
    path, instead of falling through to "no API route" (404).
    """

    regex = r"[\s\S]*"

    def convert(self, value: str) -> str:
        return value

    def to_string(self, value: str) -> str:
        return value


register_url_convertor("configpath", _ConfigPathConvertor())
_log = logging.getLogger("fawkes.webview")

#: Config values shown as ``"(hidden)"`` to requests without the token.
HIDDEN_CONFIG_PATHS = frozenset({"/webview/token"})

#: Largest ``n`` of ``GET /api/log``.
MAX_LOG_RECORDS = 10_000


def _workers(request: Request) -> Workers:
    workers: Workers = request.app.state.workers
    return workers


# ---------------------------------------------------------------------- plugins


def meta_members(services: WebviewServices, name: str) -> list[str] | None:
    """The members of meta plugin ``name`` (``/fawkes/meta_plugins/<name>``), or None."""
    try:
        value = services.config.get_value(META_PREFIX + name, None)
    except (FawkesError, TypeError, ValueError):  # an unreadable key: no meta plugin
        return None
    if isinstance(value, str):
        return [p.strip() for p in value.split(",") if p.strip()]
    if isinstance(value, (list, tuple)):
        return [str(p).strip() for p in value if str(p).strip()]
    return None


def plugin_state(services: WebviewServices, name: str) -> dict[str, object]:
    """``loaded`` and ``state`` of a plugin; a meta plugin's are derived from its members.

    A meta plugin is ``loaded`` when all its members are (however they came to be loaded:
    reloading or unloading and loading a member again does not make it look unloaded),
    ``partial`` when some are, ``unloaded`` when none is. ``members`` lists each member.
    """
    pm = services.plugin_manager
    members = meta_members(services, name)
    if not members:
        loaded = bool(pm.is_loaded(name))
        return {"loaded": loaded, "state": "loaded" if loaded else "unloaded"}
    flags = [{"name": m, "loaded": bool(pm.is_loaded(m))} for m in members]
    count = sum(1 for f in flags if f["loaded"])
    loaded = count == len(flags)
    state = "loaded" if loaded else ("partial" if count else "unloaded")
    return {"loaded": loaded, "state": state, "members": flags}


def protected_plugins(services: WebviewServices, infos: list[PluginInfo] | None = None) -> set[str]:
    """Plugins the web view refuses to unload or reload: its own, and meta plugins of them.

    ``infos`` is ``plugin_manager.available()`` if the caller has it already.
    """
    protected = set(services.protected_plugins())
    available = infos if infos is not None else services.plugin_manager.available()
    for info in available:
        if info.meta and protected & set(meta_members(services, info.name) or []):
            protected.add(info.name)
    return protected


def plugin_list(services: WebviewServices) -> list[dict[str, object]]:
    """Every available plugin with its state, threads and last load failure."""
    pm = services.plugin_manager
    infos = pm.available()
    protected = protected_plugins(services, infos)
    out = []
    for info in infos:
        out.append(
            {
                "name": info.name,
                "description": info.description,
                **plugin_state(services, info.name),
                "meta": info.meta,
                "threads": [t.name for t in pm.threads_of(info.name)],
                "last_failure": pm.last_failure(info.name),
                "protected": info.name in protected,
                "isolated": pm.isolation_info(info.name),
            }
        )
    return out


async def get_plugins(request: Request) -> Response:
    """``GET /api/plugins``: every plugin, loaded or not."""
    return ok(plugin_list(services_of(request)))


def _known_plugin(services: WebviewServices, name: str) -> None:
    try:
        check_plugin_name(name)
    except PluginNotFoundError as e:
        raise BadRequest(400, str(e), name=name) from None
    pm = services.plugin_manager
    if pm.is_loaded(name):
        return
    if name not in {p.name for p in pm.available()}:
        raise BadRequest(404, f"no plugin named {name!r}", name=name)


def _refuse_protected(services: WebviewServices, name: str, what: str) -> None:
    if name in protected_plugins(services):
        raise BadRequest(
            409,
            f"the web view cannot {what} {name!r}: that would stop the web view itself "
            "(use 'fawkes plugin' or stop the application)",
            name=name,
        )


def _unload(services: WebviewServices, name: str) -> None:
    """Unload ``name``; a meta plugin the manager no longer counts as loaded (a member was
    unloaded and loaded again) unloads its loaded members, last first."""
    pm = services.plugin_manager
    members = meta_members(services, name)
    if pm.is_loaded(name) or not members:
        pm.unload(name)
        return
    for m in reversed(members):
        if pm.is_loaded(m):
            pm.unload(m)


async def _plugin_op(request: Request, name: str, op: str) -> Response:
    services = services_of(request)
    pm = services.plugin_manager
    ops = {
        "loaded": lambda: pm.load(name),
        "unloaded": lambda: _unload(services, name),
        "reloaded": lambda: pm.reload(name),
    }
    try:
        await _workers(request).run(ops[op])
    except PluginNotFoundError as e:
        raise BadRequest(404, str(e), name=name) from None
    except PluginError as e:
        text = str(e)
        raise BadRequest(
            409,
            text,
            name=name,
            reason=text.splitlines()[0] if text else type(e).__name__,
            **plugin_state(services, name),
        ) from None
    return ok({"name": name, **plugin_state(services, name)})


async def put_plugin(request: Request) -> Response:
    """``PUT /api/plugins/{name}`` with ``{"desired_state": "loaded"|"unloaded"}``."""
    check_token(request)
    services = services_of(request)
    name = str(request.path_params["name"])
    body = await json_object(request)
    desired = body.get("desired_state")
    if desired not in ("loaded", "unloaded"):
        raise BadRequest(
            400, f"desired_state must be 'loaded' or 'unloaded', got {desired!r}", name=name
        )
    _known_plugin(services, name)
    if desired == "unloaded":
        _refuse_protected(services, name, "unload")
    return await _plugin_op(request, name, desired)


async def reload_plugin(request: Request) -> Response:
    """``POST /api/plugins/{name}/reload``: unload, re-import and load again."""
    check_token(request)
    services = services_of(request)
    name = str(request.path_params["name"])
    _known_plugin(services, name)
    _refuse_protected(services, name, "reload")
    return await _plugin_op(request, name, "reloaded")


# ---------------------------------------------------------------------- config


def _entry(
    entry: ConfigEntry, show_hidden: bool, config: Configuration | None = None
) -> dict[str, object]:
    """An entry as JSON; with ``config`` also ``changed`` (a host value that differs from the
    default, or has none) and ``default`` (the default value, None if there is none), for
    the config page's marks of changed values."""
    hidden = entry.path in HIDDEN_CONFIG_PATHS and not show_hidden
    out: dict[str, object] = {
        "path": entry.path,
        "type": entry.type,
        "value": "(hidden)" if hidden else entry.value,
        "is_default": entry.is_default,
    }
    if config is not None and hasattr(config, "is_changed"):
        default = entry if entry.is_default else config.default_entry(entry.path)
        out["changed"] = not entry.is_default and bool(config.is_changed(entry.path))
        out["default"] = None if default is None else ("(hidden)" if hidden else default.value)
    return out


def _config_path(request: Request) -> str:
    path = "/" + str(request.path_params.get("path", "")).strip("/")
    try:
        return check_path(path)
    except ValueError as e:
        raise BadRequest(400, str(e), path=path) from None


async def get_config_all(request: Request) -> Response:
    """``GET /api/config``: every entry (``?prefix=`` to narrow)."""
    config = services_of(request).config
    prefix = request.query_params.get("prefix", "")
    try:
        entries = config.search(prefix)
    except ValueError as e:
        raise BadRequest(400, str(e)) from None
    show = authorized(request)
    return ok([_entry(e, show, config) for e in entries])


async def get_config(request: Request) -> Response:
    """``GET /api/config/{path}``: the entry at the path, or the entries below it."""
    config = services_of(request).config
    path = _config_path(request)
    show = authorized(request)
    if config.exists(path):
        return ok(_entry(config.get_entry(path), show, config))
    below = config.search(path + "/")
    if not below:
        raise BadRequest(404, f"config entry {path} not found", path=path)
    return ok({"path": path, "entries": [_entry(e, show, config) for e in below]})


def _parse_new_value(
    config: Configuration, path: str, body: dict[str, object]
) -> tuple[object, str | None]:
    from fawkes.config.yaml_loader import parse_value

    want = body.get("type")
    if want is not None and not isinstance(want, str):
        raise BadRequest(400, f"type must be a string such as 'uint', got {want!r}", path=path)
    if want is None and config.exists(path):
        want = config.get_type(path)
    if "value" in body:
        return body["value"], want
    text = body.get("text")
    if not isinstance(text, str):
        raise BadRequest(
            400, 'body must be {"value": <JSON value>} or {"text": "<YAML text>"}', path=path
        )
    if want == "string":
        return text, want
    try:
        return parse_value(text), want
    except ConfigError as e:
        raise BadRequest(400, f"config value {path}: {e}", path=path) from None


async def put_config(request: Request) -> Response:
    """``PUT /api/config/{path}``: set a host value, checked against the entry's type.

    Body ``{"value": v}`` (JSON) or ``{"text": "5"}`` (parsed like YAML), optionally with
    ``"type"``; without it an existing entry keeps its type.
    """
    check_token(request)
    config = services_of(request).config
    path = _config_path(request)
    body = await json_object(request)
    value, want = _parse_new_value(config, path, body)

    def store() -> None:
        config.set_value(path, value, want)

    try:
        await _workers(request).run(store)
    except ConfigTypeMismatchError as e:
        raise BadRequest(400, str(e), path=path, type=want) from None
    except (ConfigError, ValueError, TypeError) as e:
        raise BadRequest(400, f"config value {path}: {e}", path=path) from None
    return ok(_entry(config.get_entry(path), True, config))


async def delete_config(request: Request) -> Response:
    """``DELETE /api/config/{path}``: erase the host value (a default shows again)."""
    check_token(request)
    config = services_of(request).config
    path = _config_path(request)
    removed = await _workers(request).run(lambda: config.erase(path))
    entry = _entry(config.get_entry(path), True) if config.exists(path) else None
    return ok({"path": path, "erased": bool(removed), "entry": entry})


# ---------------------------------------------------------------------- log and stats


def log_records(
    services: WebviewServices, level: LogLevel, n: int | None, reveal: bool = False
) -> list[dict[str, object]]:
    """The cached log records, newest first, of at least ``level``.

    The token is redacted from the messages unless ``reveal``.
    """
    logger = services.root_logger()
    cache = getattr(logger, "cache_target", None)
    if cache is None:
        return []
    records = [r.to_dict() for r in cache.records(n, min_level=level)]
    return records if reveal else [services.redact_record(r) for r in records]


async def get_log(request: Request) -> Response:
    """``GET /api/log?level=info&n=100``: cached log records, newest first."""
    params = request.query_params
    try:
        level = LogLevel.parse(params.get("level", "debug"))
    except ValueError as e:
        raise BadRequest(400, str(e)) from None
    n_text = params.get("n", "200")
    try:
        n = int(n_text)
    except ValueError:
        raise BadRequest(400, f"n must be an integer, got {n_text!r}") from None
    if not 1 <= n <= MAX_LOG_RECORDS:
        raise BadRequest(400, f"n must be between 1 and {MAX_LOG_RECORDS}, got {n}")
    return ok(log_records(services_of(request), level, n, authorized(request)))


def stats_dict(services: WebviewServices) -> dict[str, object] | None:
    """The Application's statistics as a dict, or None if there are none."""
    stats = services.app_statistics()
    if stats is None:
        return None
    if dataclasses.is_dataclass(stats) and not isinstance(stats, type):
        return dataclasses.asdict(stats)
    return {"value": stats}


async def get_stats(request: Request) -> Response:
    """``GET /api/stats``: main loop, blackboard, plugin and thread statistics."""
    data = stats_dict(services_of(request))
    if data is None:
        raise BadRequest(404, "no statistics: the web view runs without an Application")
    return ok(data)


# ---------------------------------------------------------------------- the web view itself


def robot_view(services: WebviewServices) -> dict[str, str]:
    """The interfaces the robot view shows (config ``/webview/robot/<key>``)."""
    out = {
        key: services.config_str(f"/webview/robot/{key}", default)
        for key, default in ROBOT_VIEW_DEFAULTS.items()
    }
    out["map_url"] = services.config_str("/webview/robot/map_url", "/api/demo/map")
    return out


async def get_webview(request: Request) -> Response:
    """``GET /api/webview``: pages other plugins added, and the robot view's interfaces."""
    services = services_of(request)
    pages = [
        {"owner": owner, "title": entry.title, "url": entry.url}
        for owner, entry in services.registry.nav()
    ]
    return ok({"pages": pages, "robot": robot_view(services)})


def routes() -> list[Route]:
    """Plugin, config, log, stats and web view routes."""
    return [
        Route("/api/plugins", get_plugins, methods=["GET"]),
        # ``:path`` so that a name with a slash reaches the handler and gets the naming rule
        # (400), not a routing 404/405.
        Route("/api/plugins/{name:path}", put_plugin, methods=["PUT"]),
        Route("/api/plugins/{name:path}/reload", reload_plugin, methods=["POST"]),
        Route("/api/config", get_config_all, methods=["GET"]),
        Route("/api/config/{path:configpath}", get_config, methods=["GET"]),
        Route("/api/config/{path:configpath}", put_config, methods=["PUT"]),
        Route("/api/config/{path:configpath}", delete_config, methods=["DELETE"]),
        Route("/api/log", get_log, methods=["GET"]),
        Route("/api/stats", get_stats, methods=["GET"]),
        Route("/api/webview", get_webview, methods=["GET"]),
    ]

"""The control operations of a running instance, independent of the transport.

:class:`ControlHandlers` answers requests (see :mod:`fawkes.control.protocol`) about one
:class:`ControlTarget`: the services of a running instance (an :class:`~fawkes.app.Application`
is one; the control room does not import the application, which sits above it). The
Unix-socket server (:mod:`fawkes.control.server`) and the network layer (:mod:`fawkes.net`)
only move requests and responses. ``handle`` never raises: a bad request or a
failing operation gives an error response naming the problem, and an unexpected exception is
logged with its traceback and answered with kind ``InternalError``.

Operations (``args`` in parentheses, ``*`` marks streaming operations):

============== ===================================================================
``ping``       instance name, pid, protocol version, operations
``plugin.list`` every available plugin: name, description, loaded, meta, threads, status
``plugin.load`` (``names``: ``"a,b"`` or a list) → the loaded plugins
``plugin.unload`` (``name``) → ``{"name", "was_loaded"}``
``plugin.reload`` (``name``) → ``{"name"}``
``bb.list``    (``type``, ``id``: glob patterns) → interfaces
``bb.show``    (``uid``) → data, writer, readers, message types
``bb.send``    (``uid``, ``message``, ``fields``: name → text or value) → ``{"msgid"}``
``bb.watch`` * (``uid``, ``interval``, ``every_write``) → the data on each change
``config.get`` (``path``) → entry; ``config.list`` (``prefix``, ``changed``) → entries
``config.set`` (``path``, ``text`` or ``value``, ``type``) → the new entry
``config.erase`` (``path``) → ``{"erased", "entry"}``
``config.watch`` * (``prefix``) → changes
``log``        (``n``, ``level``) → cached records, oldest first
``log.follow`` * (``n``, ``level``) → the last ``n`` records, then each new one
``stats``      ``app.statistics()`` as data
============== ===================================================================
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, Protocol

from fawkes import __version__
from fawkes.control import blackboard_ops, config_ops
from fawkes.control.protocol import (
    BAD_REQUEST,
    PROTOCOL_VERSION,
    Request,
    error_response,
    jsonable,
    ok_response,
    parse_request,
)
from fawkes.control.streams import BlackBoardWatch, ConfigWatch, LogFollow, Stream
from fawkes.errors import ControlError, FawkesError, PluginNotFoundError
from fawkes.logging.level import LogLevel
from fawkes.plugin.loader import check_plugin_name

if TYPE_CHECKING:
    from fawkes.blackboard.blackboard import BlackBoard
    from fawkes.config.configuration import Configuration
    from fawkes.logging.logger import Logger
    from fawkes.plugin.manager import PluginManager

__all__ = [
    "OPERATIONS",
    "STREAM_OPERATIONS",
    "ControlHandlers",
    "ControlTarget",
    "handle_request",
]

_log = logging.getLogger("fawkes.control")

#: Streaming operations (answered with a stream of events).
STREAM_OPERATIONS: frozenset[str] = frozenset({"bb.watch", "config.watch", "log.follow"})

#: Every operation, in the order the module documentation lists them.
OPERATIONS: tuple[str, ...] = (
    "ping",
    "plugin.list",
    "plugin.load",
    "plugin.unload",
    "plugin.reload",
    "bb.list",
    "bb.show",
    "bb.send",
    "bb.watch",
    "config.get",
    "config.list",
    "config.set",
    "config.erase",
    "config.watch",
    "log",
    "log.follow",
    "stats",
)

#: Default number of cached log records ``log`` returns.
DEFAULT_LOG_RECORDS = 50

_USER_ERRORS = (ValueError, TypeError, KeyError, IndexError, AttributeError)


def _bad_request(message: str) -> ControlError:
    """The error for unusable request arguments (answered with kind ``BadRequest``)."""
    return ControlError(message, kind=BAD_REQUEST)


def _arg_str(args: Mapping[str, object], name: str, default: str | None = None) -> str:
    value = args.get(name, default)
    if value is None:
        raise _bad_request(f"argument {name!r} is missing")
    if not isinstance(value, str):
        raise _bad_request(f"argument {name!r} must be a string, got {type(value).__name__}")
    return value


def _arg_num(args: Mapping[str, object], name: str, default: float) -> float:
    value = args.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _bad_request(f"argument {name!r} must be a number, got {value!r}")
    return float(value)


def _arg_int(args: Mapping[str, object], name: str, default: int) -> int:
    value = args.get(name, default)
    if isinstance(value, bool) or not isinstance(value, int):
        raise _bad_request(f"argument {name!r} must be an integer, got {value!r}")
    return value


def _arg_level(args: Mapping[str, Any]) -> LogLevel:
    value = args.get("level", "debug")
    try:
        return LogLevel.parse(value)
    except (ValueError, TypeError) as e:
        raise _bad_request(f"argument 'level': {e}") from None


def _kind(e: BaseException) -> str:
    return type(e).__name__


def _message(e: BaseException) -> str:
    if isinstance(e, KeyError) and not isinstance(e, FawkesError) and e.args:
        return str(e.args[0])
    return str(e) or type(e).__name__


class ControlTarget(Protocol):
    """What the control operations act on: the services of one running instance.

    :class:`~fawkes.app.Application` satisfies it; the handlers (and the network hub, which
    serves them) take the services, not the application, so ``fawkes.control`` and
    ``fawkes.net`` sit below ``fawkes.app`` without an import cycle.
    """

    @property
    def config(self) -> Configuration:
        """The configuration (``config.*`` operations read and change it)."""
        ...

    @property
    def blackboard(self) -> BlackBoard:
        """The blackboard (``bb.*`` operations)."""
        ...

    @property
    def logger(self) -> Logger:
        """The logger (``log``, ``log.follow``; unexpected failures are logged here)."""
        ...

    @property
    def plugin_manager(self) -> PluginManager:
        """The plugin manager (``plugin.*`` operations)."""
        ...

    def is_running(self) -> bool:
        """True while the instance's main loop runs (``ping``)."""
        ...

    def statistics(self) -> object:
        """A statistics snapshot (a dataclass, made JSON-ready by ``stats``)."""
        ...


class ControlHandlers:
    """Answers control requests about one application.

    Args:
        app: The services to control (an Application).
        instance: The instance name (reported by ``ping`` and ``stats``).
    """

    def __init__(self, app: ControlTarget, instance: str = "") -> None:
        self.app = app
        self.instance = instance
        self._ops: dict[str, Callable[[dict[str, object]], object]] = {
            "ping": self._ping,
            "plugin.list": self._plugin_list,
            "plugin.load": self._plugin_load,
            "plugin.unload": self._plugin_unload,
            "plugin.reload": self._plugin_reload,
            "bb.list": self._bb_list,
            "bb.show": self._bb_show,
            "bb.send": self._bb_send,
            "config.get": self._config_get,
            "config.set": self._config_set,
            "config.erase": self._config_erase,
            "config.list": self._config_list,
            "log": self._log,
            "stats": self._stats,
        }

    # ------------------------------------------------------------------ entry points

    def operations(self) -> list[str]:
        """Every operation name (streaming ones included)."""
        return list(OPERATIONS)

    def handle(self, request: bytes | str | Mapping[str, object]) -> dict[str, object]:
        """Answer a non-streaming request; never raises.

        A streaming operation asked for here gets an error response (use
        :meth:`open_stream`).
        """
        try:
            req = parse_request(request)
        except ValueError as e:
            return error_response(BAD_REQUEST, str(e))
        if req.op in STREAM_OPERATIONS:
            return error_response(
                BAD_REQUEST, f"operation {req.op!r} streams; open it as a stream", req.id
            )
        fn = self._ops.get(req.op)
        if fn is None:
            return self._unknown(req)
        return self._run(req, lambda: ok_response(jsonable(fn(req.args)), req.id))

    def open_stream(
        self, request: bytes | str | Mapping[str, object]
    ) -> tuple[dict[str, object], Stream | None]:
        """Open a streaming request: the first response and the stream (None on error).

        The caller pulls events with ``stream.next_event(timeout)`` and must ``close()`` the
        stream when the client goes away. A non-streaming request is answered as by
        :meth:`handle` (with no stream).
        """
        try:
            req = parse_request(request)
        except ValueError as e:
            return error_response(BAD_REQUEST, str(e)), None
        if req.op not in STREAM_OPERATIONS:
            return self.handle(request), None
        opened: list[Stream] = []

        def run() -> dict[str, object]:
            result, stream = self._open(req)
            opened.append(stream)
            return ok_response(jsonable(result), req.id, stream=True)

        response = self._run(req, run)
        return response, (opened[0] if opened and response.get("ok") else None)

    @staticmethod
    def is_stream(request: Mapping[str, object]) -> bool:
        """True if the (decoded) request asks for a streaming operation."""
        return request.get("op") in STREAM_OPERATIONS

    # ------------------------------------------------------------------ plumbing

    def _unknown(self, req: Request) -> dict[str, object]:
        return error_response(
            BAD_REQUEST,
            f"unknown operation {req.op!r} (known: {', '.join(self.operations())})",
            req.id,
        )

    def _run(self, req: Request, fn: Callable[[], dict[str, object]]) -> dict[str, object]:
        try:
            return fn()
        except ControlError as e:
            return error_response(e.kind, f"{req.op}: {e}", req.id)
        except FawkesError as e:
            return error_response(_kind(e), _message(e), req.id)
        except _USER_ERRORS as e:
            return error_response(_kind(e), _message(e), req.id)
        except Exception as e:  # noqa: BLE001 - request boundary: logged, answered as InternalError
            # A closed logger ignores the call (Logger.close), so this cannot crash.
            self.app.logger.log_exception(
                "control", e, f"control request {req.op!r} failed unexpectedly"
            )
            return error_response("InternalError", f"{req.op}: {type(e).__name__}: {e}", req.id)

    def _open(self, req: Request) -> tuple[object, Stream]:
        args = req.args
        app = self.app
        if req.op == "bb.watch":
            uid = _arg_str(args, "uid")
            interval = _arg_num(args, "interval", 0.1)
            every = bool(args.get("every_write", False))
            bb_stream = BlackBoardWatch(app.blackboard, uid, interval, every)
            return {"uid": uid}, bb_stream
        if req.op == "config.watch":
            prefix = _arg_str(args, "prefix", "")
            config_ops.config_list(app.config, prefix)  # checks the prefix
            return {"prefix": prefix}, ConfigWatch(app.config, prefix)
        # log.follow
        level = _arg_level(args)
        n = _arg_int(args, "n", DEFAULT_LOG_RECORDS)
        log_stream = LogFollow(app.logger, level)
        return {"records": log_stream.backlog(n)}, log_stream

    # ------------------------------------------------------------------ operations

    def _ping(self, args: dict[str, object]) -> object:
        return {
            "instance": self.instance,
            "pid": os.getpid(),
            "protocol": PROTOCOL_VERSION,
            "version": __version__,
            "running": self.app.is_running(),
            "operations": self.operations(),
        }

    def _plugin_list(self, args: dict[str, object]) -> object:
        pm = self.app.plugin_manager
        threads = {s.name: list(s.threads) for s in pm.statistics().loaded}
        return [
            {
                "name": p.name,
                "description": p.description,
                "loaded": p.loaded,
                "meta": p.meta,
                "threads": threads.get(p.name, []),
                "status": _plugin_status(pm, p.name) if p.loaded else [],
                "isolated": pm.isolation_info(p.name),
                "last_failure": pm.last_failure(p.name),
            }
            for p in pm.available()
        ]

    def _plugin_load(self, args: dict[str, object]) -> object:
        names = args.get("names")
        if isinstance(names, list) and all(isinstance(n, str) for n in names):
            wanted: str | list[str] = names
        elif isinstance(names, str) and names.strip():
            wanted = names
        else:
            raise _bad_request("argument 'names' must be a plugin name, 'a,b' or a list of names")
        self.app.plugin_manager.load(wanted)
        return {"loaded": self.app.plugin_manager.loaded()}

    def _known(self, name: str) -> bool:
        pm = self.app.plugin_manager
        return pm.is_loaded(name) or any(p.name == name for p in pm.available())

    def _plugin_unload(self, args: dict[str, object]) -> object:
        name = check_plugin_name(_arg_str(args, "name"))
        pm = self.app.plugin_manager
        was_loaded = pm.is_loaded(name)
        if not was_loaded and not self._known(name):
            raise PluginNotFoundError(f"unknown plugin {name!r}", plugin=name)
        pm.unload(name)
        return {"name": name, "was_loaded": was_loaded}

    def _plugin_reload(self, args: dict[str, object]) -> object:
        name = check_plugin_name(_arg_str(args, "name"))
        self.app.plugin_manager.reload(name)
        return {"name": name, "loaded": self.app.plugin_manager.is_loaded(name)}

    def _bb_list(self, args: dict[str, object]) -> object:
        return blackboard_ops.list_interfaces(
            self.app.blackboard, _arg_str(args, "type", "*"), _arg_str(args, "id", "*")
        )

    def _bb_show(self, args: dict[str, object]) -> object:
        return blackboard_ops.show_interface(self.app.blackboard, _arg_str(args, "uid"))

    def _bb_send(self, args: dict[str, object]) -> object:
        fields = args.get("fields", {})
        if not isinstance(fields, Mapping):
            raise _bad_request("argument 'fields' must be an object of field values")
        return blackboard_ops.send_message(
            self.app.blackboard, _arg_str(args, "uid"), _arg_str(args, "message"), fields
        )

    def _config_get(self, args: dict[str, object]) -> object:
        return config_ops.config_get(self.app.config, _arg_str(args, "path"))

    def _config_set(self, args: dict[str, object]) -> object:
        path = _arg_str(args, "path")
        type_name = args.get("type")
        if type_name is not None and not isinstance(type_name, str):
            raise _bad_request("argument 'type' must be a type name")
        if "text" in args:
            return config_ops.config_set(
                self.app.config, path, text=_arg_str(args, "text"), value_type=type_name
            )
        if "value" not in args:
            raise _bad_request("argument 'text' or 'value' is missing")
        return config_ops.config_set(
            self.app.config, path, value=args["value"], value_type=type_name
        )

    def _config_erase(self, args: dict[str, object]) -> object:
        return config_ops.config_erase(self.app.config, _arg_str(args, "path"))

    def _config_list(self, args: dict[str, object]) -> object:
        changed = args.get("changed", False)
        if not isinstance(changed, bool):
            raise _bad_request(f"argument 'changed' must be true or false, got {changed!r}")
        return config_ops.config_list(self.app.config, _arg_str(args, "prefix", ""), changed)

    def _cached(self, n: int, level: LogLevel) -> list[dict[str, object]]:
        cache = self.app.logger.cache_target
        if cache is None or n <= 0:
            return []
        records = cache.records(n, min_level=level)
        records.reverse()
        return [r.to_dict() for r in records]

    def _log(self, args: dict[str, object]) -> object:
        level = _arg_level(args)
        n = _arg_int(args, "n", DEFAULT_LOG_RECORDS)
        return {
            "records": self._cached(n, level),
            "cache": self.app.logger.cache_target is not None,
        }

    def _stats(self, args: dict[str, object]) -> object:
        stats = jsonable(self.app.statistics())
        stats["instance"] = self.instance
        return stats


def handle_request(
    app: ControlTarget, request: bytes | str | Mapping[str, object], instance: str = ""
) -> dict[str, object]:
    """Answer one non-streaming request about ``app`` (see :class:`ControlHandlers`)."""
    return ControlHandlers(app, instance).handle(request)


def _plugin_status(pm: PluginManager, name: str) -> list[object]:
    """What the plugin's threads report about themselves (``plugin_status()``, if they have it).

    A thread may offer ``plugin_status() -> dict`` (the ros2 bridge lists its topics with
    rates); one that raises is skipped, so a listing never fails because of a plugin.
    """
    out = []
    for t in pm.threads_of(name):
        fn = getattr(t, "plugin_status", None)
        if callable(fn):
            try:
                out.append(jsonable(fn()))
            except Exception:  # noqa: BLE001 - plugin code: a failing plugin_status() is skipped
                _log.debug("plugin_status() of thread %r raised", t.name, exc_info=True)
    return out

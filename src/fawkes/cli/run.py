"""``fawkes run``: start a fawkes instance and serve its control endpoint until a signal.

``fawkes run [-f LAUNCH.yaml] [-p PLUGIN[,PLUGIN...]] [--plugin-path DIR] [--set /PATH=VALUE]
[--config-dir D] [--config-db F] [--name NAME] [--reload] [--executor threaded|inline]``:

1. builds ``Configuration(defaults_dir=D or default_config_dir(), db_path=F or
   default_db_path())``; the values of the launch file's ``config:`` and then those of
   ``--set`` (repeatable, YAML rules; a value keeps the type of the one it replaces) become
   defaults of this run: nothing is written to the host database, and a host value at the
   same path still wins (a warning names it and ``fawkes config reset``);
2. takes the instance name from ``--name``, else the launch file's ``name``, else
   ``/fawkes/instance_name``, else the host name. If an instance of that name is running,
   an explicit name (``--name``, launch file, host value) is an error with a hint; the host
   name default becomes ``NAME-2``, ``NAME-3``, ... (printed, so the tools can be given
   ``--name``). It binds the control socket ``<runtime dir>/<name>.sock``;
3. starts a worker process for each isolated plugin it is about to load (meta plugins count
   with their members; at most four), so that their interpreters start while this process
   imports the framework; builds ``Application(config, capture_log=True)`` and puts the
   directories of ``--plugin-path`` and the launch file's ``plugin_paths`` before those of
   ``/fawkes/plugins/paths`` (for this run only); the workers then import their plugins
   while the plugins before them load here (``IsolationManager.prepare``);
4. starts the main loop and loads the plugins of ``/fawkes/mainapp/plugins`` (a list or
   ``"a,b"``), then those of the launch file, then those of ``-p``, in order; a plugin that
   fails to load ends the command with a one-line error naming it (status 1);
5. serves the control endpoint (``fawkes plugin``, ``fawkes bb`` ... from other terminals)
   and, with ``--reload``, reloads a plugin when one of its source files changes;
6. on SIGINT (Ctrl-C) or SIGTERM: stops the reloader and the control endpoint, unloads the
   plugins in reverse order, finalises every thread, and exits with status 0. A second signal
   while stopping forces an immediate exit (status 130).
"""

from __future__ import annotations

import argparse
import gc
import os
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

from fawkes.cli._common import fail
from fawkes.errors import ConfigTypeMismatchError

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers
    from fawkes.config.configuration import Configuration
    from fawkes.config.reader import ConfigReader
    from fawkes.isolation.process import WorkerProcess

__all__ = ["add_parser", "apply_run_values", "plugins_to_load"]

#: Config path of the plugins loaded at start (before those given with ``-p``).
PLUGINS_PATH = "/fawkes/mainapp/plugins"
#: Config path of the instance name.
INSTANCE_NAME_PATH = "/fawkes/instance_name"
#: Config path of the executor.
EXECUTOR_PATH = "/fawkes/mainapp/executor"

#: Config prefix of the meta plugins (``fawkes.plugin.manager.META_PREFIX``, not imported
#: from there: that module pulls in the main loop, and the workers start before it).
META_PREFIX = "/fawkes/meta_plugins/"

_PROG = "fawkes run"
#: How often the waiting main thread wakes (seconds): Python runs signal handlers only in the
#: main thread between bytecodes, so an endless wait could delay Ctrl-C on some platforms.
_SIGNAL_POLL = 0.5


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes run``."""
    p = subparsers.add_parser(
        "run",
        help="start a fawkes instance (Ctrl-C stops it)",
        description="Start a fawkes instance: load plugins, run the main loop, serve the "
        "control endpoint for the other tools; SIGINT/SIGTERM stop it cleanly.",
    )
    p.add_argument(
        "-p",
        "--plugins",
        metavar="PLUGIN[,PLUGIN...]",
        action="append",
        default=[],
        help="plugins to load at start, in order (repeatable)",
    )
    p.add_argument(
        "-f",
        "--file",
        metavar="LAUNCH.yaml",
        help="a launch file: instance name, plugins, plugin paths, config values for this run",
    )
    p.add_argument(
        "--plugin-path",
        metavar="DIR",
        action="append",
        default=[],
        help="also look for plugins in DIR, for this run only (repeatable)",
    )
    p.add_argument(
        "--set",
        metavar="/PATH=VALUE",
        action="append",
        default=[],
        dest="set_values",
        help="a config value for this run only, in YAML (repeatable; not stored)",
    )
    p.add_argument(
        "--config-dir", metavar="DIR", help="the defaults (default: the shipped config dir)"
    )
    p.add_argument(
        "--config-db",
        metavar="FILE",
        help="the host database (default: ~/.local/state/fawkes/config.db)",
    )
    p.add_argument(
        "--name", metavar="NAME", help="instance name (default: /fawkes/instance_name, host name)"
    )
    p.add_argument(
        "--reload", action="store_true", help="reload a plugin when its source files change"
    )
    p.add_argument(
        "--isolate",
        metavar="PLUGIN[,PLUGIN...]",
        action="append",
        default=[],
        help="run these plugins in worker processes of their own, for this run only "
        "(as /fawkes/plugins/<name>/isolated: true; repeatable)",
    )
    p.add_argument(
        "--executor",
        choices=("threaded", "inline"),
        help="how hooks run (default: /fawkes/mainapp/executor, threaded)",
    )
    p.set_defaults(handler=_run)


def _split(value: object) -> list[str]:
    if value is None:
        return []
    if isinstance(value, str):
        items = value.split(",")
    elif isinstance(value, list) and all(isinstance(v, str) for v in value):
        items = value
    else:
        raise ConfigTypeMismatchError(
            f"config value {PLUGINS_PATH}: expected a list of plugin names or 'a,b', got {value!r}",
            path=PLUGINS_PATH,
        )
    return [i.strip() for i in items if i.strip()]


def plugins_to_load(
    config: ConfigReader, requested: list[str], launched: Sequence[str] = ()
) -> list[str]:
    """The plugins ``fawkes run`` loads: ``/fawkes/mainapp/plugins``, then those of the
    launch file (``launched``), then ``-p``; no repeats.

    Raises:
        ConfigTypeMismatchError: If ``/fawkes/mainapp/plugins`` is neither a string nor a
            list of strings.
    """
    names: list[str] = []
    configured = _split(config.get_value(PLUGINS_PATH, None))
    for name in [*configured, *launched, *_split(",".join(requested))]:
        if name not in names:
            names.append(name)
    return names


class _Signals:
    """SIGINT/SIGTERM set an event; a second one while stopping exits at once."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.stopping = False
        self._old: dict[int, Any] = {}

    def install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)

    def restore(self) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.stopping and self.event.is_set():
            os.write(2, b"fawkes run: second signal while stopping, exiting at once\n")
            os._exit(130)
        self.event.set()


def _first_line(e: BaseException) -> str:
    lines = str(e).strip().splitlines()
    return lines[0] if lines else type(e).__name__


def apply_run_values(config: Configuration, values: Sequence[tuple[str, Any, str]]) -> None:
    """Make ``(path, value, where)`` defaults of this run (``--set``, launch files).

    A value given as text is read with the YAML rules (``fawkes config set``); a value
    keeps the type of the value it replaces (``--set /x=2`` where a float is stored
    gives 2.0); nothing is written to the host database. A host value at the same path
    still wins: a warning on stderr names it and how to remove it.

    Raises:
        ConfigError: For an invalid path or a value that does not fit the stored type; the
            message names ``where`` (the option or the file and line).
    """
    if not values:
        return  # the common case: without importing the control layer (the plugin manager)
    from fawkes.control.config_ops import value_for
    from fawkes.errors import ConfigError

    for path, raw, where in values:
        try:
            if isinstance(raw, _Text):
                value, vtype = value_for(config, path, text=str(raw))
            else:
                value, vtype = value_for(config, path, value=raw)
        except ConfigError as e:
            raise type(e)(f"{where}: {_first_line(e)}", path=path) from None
        if config.exists(path) and not config.is_default(path):
            print(
                f"{_PROG}: warning: the host value of {path} ({config.origin(path)}) overrides "
                f"{where}; 'fawkes config reset {path}' removes it",
                file=sys.stderr,
            )
        config.set_default_value(path, value, vtype, origin=where)


class _Text(str):
    """A value given as YAML text (``--set``), as opposed to a string value of a file."""


def _set_option_values(items: list[str]) -> list[tuple[str, object, str]]:
    """``--set /PATH=VALUE`` options as values for :func:`apply_run_values`."""
    from fawkes.errors import ConfigError

    out: list[tuple[str, object, str]] = []
    for item in items:
        path, sep, text = item.partition("=")
        if not sep or not path.startswith("/"):
            raise ConfigError(f"--set {item!r}: expected /PATH=VALUE, e.g. /webview/port=8090")
        out.append((path.strip(), _Text(text), f"--set {item}"))
    return out


class _StartupGC:
    """Keeps CPython's cyclic garbage collector off while ``fawkes run`` starts.

    The start-up creates the framework's and the plugins' long-lived objects (modules,
    classes, interface types: ~10^5) and next to no garbage (some hundred unreachable
    objects at the ready line of the demo); collecting as they appear cost the demo ~130
    collections, 50-60 ms of the main process's start. This is the pattern of the :mod:`gc`
    documentation for a process that forks: the collector off early, :func:`gc.freeze`
    before each fork (:meth:`WorkerProcess.fork` does it, the worker turns its collector on
    at once), and here, once every plugin is loaded, the objects made so far are frozen too
    (the permanent generation: never scanned again) and the collector runs as before.
    """

    def __init__(self) -> None:
        self._restore = gc.isenabled()
        gc.disable()

    def started(self) -> None:
        """Everything is loaded: freeze what the start-up made, turn the collector on."""
        if self._restore:
            gc.freeze()
        self.restore()

    def restore(self) -> None:
        """Turn the collector on again if it was on before (idempotent)."""
        if self._restore:
            self._restore = False
            gc.enable()


def _run(args: argparse.Namespace) -> int:
    startup_gc = _StartupGC()
    try:
        return _run_gc(args, startup_gc)
    finally:
        startup_gc.restore()


def _run_gc(args: argparse.Namespace, startup_gc: _StartupGC) -> int:
    from fawkes.config import Configuration, default_config_dir, default_db_path, load_launch_file

    if args.config_dir is not None and not Path(args.config_dir).expanduser().exists():
        return fail(f"--config-dir {args.config_dir}: no such file or directory", _PROG)
    for d in args.plugin_path:
        if not Path(d).expanduser().is_dir():
            return fail(f"--plugin-path {d}: no such directory", _PROG)
    launch = load_launch_file(Path(args.file).expanduser()) if args.file else None
    defaults = Path(args.config_dir).expanduser() if args.config_dir else default_config_dir()
    db = Path(args.config_db).expanduser() if args.config_db else default_db_path()
    config = Configuration(defaults_dir=defaults, db_path=db)
    early: list[WorkerProcess] = []
    try:
        run_values: list[tuple[str, object, str]] = []
        if launch is not None:
            run_values += [
                (p, v.public(), launch.sources.get(p, str(launch.path)))
                for p, v in launch.values.items()
            ]
        run_values += _set_option_values(args.set_values)
        apply_run_values(config, run_values)
        from fawkes.config.launch import ISOLATED_KEY
        from fawkes.errors import PluginNotFoundError

        try:
            isolated = _isolated(args.isolate)
        except PluginNotFoundError as e:
            return fail(f"--isolate: {e}", _PROG)
        for name in isolated:
            config.set_default_bool(ISOLATED_KEY.format(name=name), True)
        to_prepare = _isolated_to_load(config, args.plugins, launch.plugins if launch else [])
        early = _launch_workers(len(to_prepare))
        return _run_with(args, config, launch, (to_prepare, early), startup_gc)
    finally:
        for worker in early:  # not handed to the application (it failed to start)
            worker.kill()
        config.close()


def _isolated(values: list[str]) -> list[str]:
    """The plugin names of ``--isolate`` options (each a name or ``a,b``).

    Raises:
        PluginNotFoundError: For a name that is not a dotted Python identifier.
    """
    from fawkes._names import is_plugin_name

    names = [n.strip() for v in values for n in v.split(",") if n.strip()]
    for n in names:
        if not is_plugin_name(n):
            from fawkes.plugin.loader import check_plugin_name  # the one check's message

            check_plugin_name(n)
    return names


def _expanded(config: ConfigReader, names: list[str]) -> list[str]:
    """``names`` with each meta plugin replaced by its members (recursively), no repeats.

    Only a guess of what the plugin manager will load, for starting workers early: a value
    it would refuse (a bad meta plugin entry, an invalid name) is skipped here, the load
    reports it.
    """
    from fawkes._names import is_plugin_name

    out: list[str] = []
    seen: set[str] = set()

    def visit(name: str, depth: int) -> None:
        if name in seen or depth > 16 or not is_plugin_name(name):
            return
        seen.add(name)
        try:
            members: object = config.get_value(META_PREFIX + name, None)
        except (ConfigTypeMismatchError, TypeError, ValueError, LookupError):
            members = None
        if isinstance(members, str):
            members = members.split(",")
        if isinstance(members, (list, tuple)):
            for m in members:
                visit(str(m).strip(), depth + 1)
        else:
            out.append(name)

    for n in names:
        visit(n, 0)
    return out


def _isolated_to_load(
    config: ConfigReader, requested: list[str], launched: Sequence[str]
) -> list[str]:
    """The isolated plugins among those this run loads (meta plugins by their members), in
    load order; empty if the plugin list is unreadable (the load reports that)."""
    from fawkes.config.launch import ISOLATED_KEY
    from fawkes.errors import FawkesError

    try:
        names = _expanded(config, plugins_to_load(config, requested, launched))
        return [n for n in names if config.get_value(ISOLATED_KEY.format(name=n), False) is True]
    except (FawkesError, TypeError, ValueError):
        return []


def _launch_workers(count: int) -> list[WorkerProcess]:
    """``count`` worker processes (at most ``MAX_SPARES``) started now, before the
    application is built and before this process runs any other thread: forks of this
    process once it imported the framework a worker needs (:meth:`WorkerProcess.fork`;
    the main process needs those modules too), so no worker imports it again; where that
    is not possible, interpreters of their own (:meth:`WorkerProcess.launch`). The
    application's isolation manager takes them over and has each import one plugin
    (``IsolationManager.prepare``) while the plugins before it load here."""
    if count <= 0:
        return []
    from fawkes.isolation.process import MAX_SPARES, WorkerProcess

    workers: list[WorkerProcess] = []
    for _ in range(min(count, MAX_SPARES)):
        worker = WorkerProcess("(spare)", lambda *_: None, lambda _: None)
        try:
            if not worker.fork():
                worker.launch()
        except OSError:  # no process now: the load starts one (and reports a failure)
            break
        workers.append(worker)
    return workers


def _free_name(name: str, directory: Path) -> str | None:
    """``name`` if no instance of it runs, else the first free ``name-2`` ... ``name-9``."""
    from fawkes.control import UnixControlClient, socket_path

    for candidate in [name, *(f"{name}-{n}" for n in range(2, 10))]:
        if UnixControlClient(socket_path(candidate, directory)).ping(timeout=2.0) is None:
            return candidate
    return None


def _run_with(
    args: argparse.Namespace,
    config: Configuration,
    launch: Any = None,
    early: tuple[list[str], list[WorkerProcess]] | None = None,
    startup_gc: _StartupGC | None = None,
) -> int:
    from fawkes._names import check_instance_name, host_name
    from fawkes.app import Application
    from fawkes.control import (
        ControlHandlers,
        UnixControlClient,
        UnixControlServer,
        socket_path,
    )
    from fawkes.control.paths import runtime_dir
    from fawkes.errors import FawkesError, PluginError

    given = args.name or (launch.name if launch is not None else None)
    configured = str(config.get_value(INSTANCE_NAME_PATH, "") or "")
    name = given or configured or host_name()
    explicit = bool(given or configured)
    try:
        check_instance_name(name)
    except ValueError as e:
        return fail(e, _PROG)
    if not explicit:  # the host name default: take a distinct one if an instance has it
        free = _free_name(name, runtime_dir(create=True))
        if free is not None and free != name:
            print(
                f"{_PROG}: an instance named {name!r} is already running; this one is "
                f"{free!r} (give the tools --name {free})",
                flush=True,
            )
            name, given = free, free
    if given:  # the network hub reads the name from the configuration
        config.set_default_string(INSTANCE_NAME_PATH, name)
        effective = str(config.get_value(INSTANCE_NAME_PATH))
        if effective != name:
            print(
                f"{_PROG}: warning: the host value of {INSTANCE_NAME_PATH} ({effective!r}) "
                f"overrides the name {name}",
                file=sys.stderr,
            )
            name = effective
            try:
                check_instance_name(name)
            except ValueError as e:
                return fail(f"{INSTANCE_NAME_PATH}: {e}", _PROG)
    if args.executor:
        config.set_default_string(EXECUTOR_PATH, args.executor)
        if not config.is_default(EXECUTOR_PATH):
            print(
                f"{_PROG}: warning: the host value of {EXECUTOR_PATH} "
                f"({config.get_value(EXECUTOR_PATH)!r}) overrides --executor {args.executor}",
                file=sys.stderr,
            )
    path = socket_path(name, runtime_dir(create=True))
    if UnixControlClient(path).ping(timeout=2.0) is not None:  # before building anything
        return fail(
            f"an instance named {name!r} is already running ({path}); start this one with "
            f"--name OTHER (or stop that one)",
            _PROG,
        )
    try:
        app = Application(config, capture_log=True)
    except FawkesError as e:  # a config value the application cannot work with
        return fail(_first_line(e), _PROG)
    extra_paths = [Path(d).expanduser().resolve() for d in args.plugin_path]
    if launch is not None:
        extra_paths += launch.plugin_paths
    app.plugin_manager.loader.paths[0:0] = extra_paths  # searched first, this run only
    server = UnixControlServer(ControlHandlers(app, name), path)
    signals = _Signals()
    reloader: Any = None
    try:
        server.bind()
        signals.install()
        if early is not None:
            to_prepare, workers = early
            handed = list(workers)
            workers.clear()  # the isolation manager owns them now
            app.isolation.prepare(to_prepare, handed)
        app.start()
        launched = launch.plugins if launch is not None else []
        for plugin in plugins_to_load(config, args.plugins, launched):
            if signals.event.is_set():
                break
            try:
                app.plugin_manager.load(plugin)
            except PluginError as e:
                app.logger.log_debug("fawkes", f"loading plugin {plugin} failed: {e}")
                why = _first_line(e).removeprefix(f"plugin {plugin!r}: ")
                return fail(f"cannot load plugin {plugin!r}: {why}", _PROG)
        server.start()
        if args.reload:
            from fawkes.plugin.reloader import PluginReloader

            reloader = PluginReloader(app.plugin_manager, logger=app.logger)
            reloader.start()
        loaded = ", ".join(app.plugin_manager.loaded()) or "none"
        app.logger.log_info(
            "fawkes", f"instance {name} running (plugins: {loaded}; control socket {path})"
        )
        if startup_gc is not None:
            startup_gc.started()
        while not signals.event.wait(_SIGNAL_POLL):
            pass
        app.logger.log_info("fawkes", f"instance {name} stopping")
        return 0
    except FawkesError as e:
        return fail(_first_line(e), _PROG)
    except ImportError as e:  # --reload without watchfiles
        return fail(e, _PROG)
    finally:
        signals.stopping = True
        signals.event.set()
        if reloader is not None:
            reloader.stop()
        server.stop()
        app.stop()
        signals.restore()

"""The worker process of an isolated plugin (``python -m fawkes.isolation.worker FD``).

The main process starts this module as a subprocess of the same interpreter (never a fork of
the threaded main process) with one end of a socket pair as file descriptor ``FD``. The
conversation on that control channel:

0. optionally ``("prepare", items, config)`` first: the plugin name and the items of the
   ``hello`` its import depends on (``sys.path``, plugin and interface paths, the plugins
   registered by class), and a snapshot of the configuration (the entries of a ``hello``'s
   ``config``, or None). The worker imports the plugin's module right away, while the main
   process is still busy with other plugins, builds its copy of that configuration, and
   runs the plugin class's warm-up (:data:`WARM_UP_HOOK`) on it; an import error is left for
   the load to report, a failed warm-up is ignored. The ``hello`` takes that copy if it
   still holds exactly the ``hello``'s snapshot (else it copies the new snapshot). The
   ``hello`` that follows has the same items (the main process sends a ``hello`` of other
   items to a fresh worker instead).

   The warm-up is internal to the bundled plugins, not an API: a static method
   ``_warm_up(config)`` of the plugin class that computes what its threads' ``init()`` will
   compute from the configuration alone (the demo's map grids) into caches that ``init()``
   reads, and does nothing else (no blackboard, no threads, nothing written). ``init()``
   still runs at the load, in load order, and gets the same result with or without it;
   only its cost moves off the main process's wait.
1. ``("hello", setup)`` from the main process: ``sys.path``, plugin and interface paths, the
   plugins registered by class, a configuration snapshot, the log level, the clock mode, the
   blackboard connection, and the plugin name. The worker loads the plugin by name with the
   same loader rules (:func:`~fawkes.plugin.loader.check_plugin_name`, same plugin paths),
   calls ``threads()``, checks every thread's aspects (:func:`check_aspects`) and answers
   ``("loaded", specs)`` (name, hook, mode of each thread) or ``("error", text)``.
2. ``("attach", index)`` with a socket beside it, once per thread: that thread's own channel,
   served by a driver thread (:class:`_Driver`): ``init``, ``start``, ``w`` (one loop, run
   in the driver: the driver is the thread's execution thread), ``prep``, ``fin``. A hooked
   thread's proxy first sends ``("bell",)`` with the three descriptors of a doorbell
   (:mod:`fawkes.isolation.doorbell`): from then on the driver waits on it, runs a loop per
   loop wake and reads one channel frame per control ring.
3. ``("cfg", path, type, value)`` / ``("cfg_erase", path)``: configuration changes.
4. ``("exit",)``: finalise what is still initialised and exit 0.

The worker sends ``("log", level, component, text)`` records. It exits at once when the
control channel closes: the main process died or gave up on it. (``PR_SET_PDEATHSIG`` is no
use here: it fires when the *thread* that started the worker ends, and the plugin manager
loads in short-lived threads.)
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import os
import signal
import socket
import sys
import threading
import traceback
from pathlib import Path
from typing import Any

from fawkes.aspect.aspect import AspectManager
from fawkes.aspect.blackboard import BlackBoardAspectIniFin
from fawkes.aspect.blocked_timing import BlockedTimingAspect, BlockedTimingAspectIniFin
from fawkes.aspect.clock import ClockAspectIniFin
from fawkes.aspect.configurable import ConfigurableAspectIniFin
from fawkes.aspect.logging import LoggingAspectIniFin
from fawkes.aspect.tf import TransformAspectIniFin
from fawkes.blackboard.shm import SharedMemoryBlackBoard
from fawkes.clock.clock import Clock
from fawkes.config.configuration import Configuration
from fawkes.core.opmode import OpMode
from fawkes.core.thread import Thread
from fawkes.errors import CannotFinalizeThreadError, CannotInitializeThreadError, FawkesError
from fawkes.interface import registry
from fawkes.isolation.channel import Channel, ChannelClosed
from fawkes.isolation.doorbell import WorkerBell
from fawkes.isolation.process import IMPORT_ITEMS
from fawkes.isolation.providers import (
    FollowedTime,
    ForwardingTarget,
    NoHooks,
    check_aspects,
    config_copy,
)
from fawkes.logging.logger import Logger
from fawkes.plugin.loader import PluginLoader, check_plugin_name
from fawkes.plugin.plugin import Plugin

__all__ = ["WARM_UP_HOOK", "ThreadSpec", "main"]

_log = logging.getLogger("fawkes.isolation.worker")

#: (name, hook value or None, True if WAIT_FOR_WAKEUP) of one worker thread.
ThreadSpec = tuple[str, int | None, bool]


def _describe(e: BaseException) -> str:
    text = str(e).splitlines()[0] if str(e) else ""
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


class _Driver:
    """Serves one worker thread's channel; for a hooked thread it also runs its loops."""

    def __init__(self, runtime: _Runtime, thread: Thread, channel: Channel) -> None:
        self.runtime = runtime
        self.thread = thread
        self.channel = channel
        self.initialised = False
        self.bell: WorkerBell | None = None
        self.py = threading.Thread(target=self._serve, name=f"{thread.name}", daemon=True)
        self.py.fawkes_thread_name = thread.name  # type: ignore[attr-defined]

    def _serve(self) -> None:
        t = self.thread
        ch = self.channel
        time_source = self.runtime.followed
        try:
            while True:
                msg = ch.recv()
                assert msg is not None
                kind = msg[0]
                if kind == "w":
                    if time_source is not None and msg[1] is not None:
                        time_source.update(msg[1])
                    t.run_inline()
                    ch.send(("d", *t._failure_counts()))
                elif kind == "bell":
                    self.bell = WorkerBell([ch.take_fd() for _ in range(3)])
                    self._serve_bell(self.bell)
                    return
                elif self._control(msg):
                    return
        except ChannelClosed:
            return
        finally:
            ch.close()  # the doorbell stays: interrupt() may still ring it (closed by _shutdown)

    def _control(self, msg: tuple[Any, ...]) -> bool:
        """Answer one control frame; True if it was the last (``fin``)."""
        kind = msg[0]
        ch = self.channel
        if kind == "init":
            ch.send(self._init())
        elif kind == "start":
            self.thread.start()
        elif kind == "prep":
            ch.send(self._prepare())
        elif kind == "fin":
            ch.send(self._finalize(msg[1]))
            return True
        return False

    def _serve_bell(self, bell: WorkerBell) -> None:
        """Serve the thread over its doorbell: loops rung there, control frames on the channel.

        See :mod:`fawkes.isolation.doorbell`. A failure text (the thread stopped on
        ``SystemExit``) goes on the channel before the answer that flags it.

        Raises:
            ChannelClosed: When the channel closed (the driver ends).
        """
        t = self.thread
        ch = self.channel
        time_source = self.runtime.followed
        reported: str | None = None
        while True:
            loops, controls = bell.wait()
            if loops:
                if time_source is not None:
                    now = bell.followed_time()
                    if now is not None:
                        time_source.update(now)
                t.run_inline()
                exceptions, failure = t._failure_counts()
                sent = failure is not None and failure != reported
                if sent:
                    reported = failure
                    ch.send(("f", failure))
                bell.answer(exceptions, sent)
            for _ in range(controls):
                msg = ch.recv()
                assert msg is not None
                if self._control(msg):
                    return

    def interrupt(self) -> None:
        """Wake the driver waiting on its doorbell (after its channel was closed)."""
        bell = self.bell
        if bell is not None:
            bell.interrupt()

    def _init(self) -> tuple[Any, ...]:
        am = self.runtime.aspects
        t = self.thread
        try:
            am.init_thread(t)
        except CannotInitializeThreadError as e:
            return ("err", str(e), getattr(e, "aspect", None))
        try:
            t._run_init()
        except BaseException as e:  # noqa: BLE001 - SystemExit in init() too: a failed init
            with contextlib.suppress(CannotFinalizeThreadError):
                am.finalize_thread(t)
            return ("err", f"thread {t.name!r}: init() failed: {_describe(e)}", None)
        self.initialised = True
        return ("ok",)

    def _prepare(self) -> tuple[Any, ...]:
        t = self.thread
        try:
            if not t._run_prepare_finalize():
                return ("no", f"thread {t.name!r} refused (prepare_finalize_user() returned False)")
        except Exception as e:  # noqa: BLE001 - plugin code: its error is the answer
            return ("no", f"thread {t.name!r} raised in prepare_finalize_user(): {e}")
        refusing = self.runtime.aspects.prepare_finalize(t)
        if refusing is not None:
            return ("no", f"thread {t.name!r}: aspect {refusing} refused (still in use)")
        return ("ok",)

    def _finalize(self, join_timeout: float) -> tuple[Any, ...]:
        t = self.thread
        if not self.initialised:
            return ("ok",)
        if t.started():
            t.cancel()
            if not t.join(join_timeout):
                return ("err", f"thread {t.name!r} did not stop within {join_timeout:g} s")
        self.initialised = False
        error: str | None = None
        try:
            t._run_finalize()
        except BaseException as e:  # noqa: BLE001 - plugin code (SystemExit too): reported
            error = f"thread {t.name!r}: finalize() failed: {_describe(e)}"
        try:
            self.runtime.aspects.finalize_thread(t)
        except CannotFinalizeThreadError as e:
            error = error or str(e)
        return ("ok",) if error is None else ("err", error)


def _add_paths(setup: dict[str, Any]) -> None:
    """Put the main process's ``sys.path`` and interface directories into this process."""
    for p in reversed(setup.get("sys_path", [])):
        if p not in sys.path:
            sys.path.insert(0, p)
    for d in setup.get("interface_paths", []):
        try:
            registry.add_path(Path(d))
        except (OSError, FawkesError) as e:  # the main process reported it already
            _log.debug("interface path %s: %s", d, e)


def _loader(setup: dict[str, Any]) -> PluginLoader:
    """A plugin loader with the main process's plugin paths and classes registered by module.

    Raises:
        ImportError, AttributeError: If a registered class's module or name is gone.
    """
    loader = PluginLoader()
    loader.paths.extend(Path(p) for p in setup.get("plugin_paths", []))
    for reg_name, (modname, qualname) in setup.get("registered", {}).items():
        obj: Any = importlib.import_module(modname)
        for part in qualname.split("."):
            obj = getattr(obj, part)
        loader.register(reg_name, obj)
    return loader


#: The plugin class's static method a prepared worker runs after the import (module docstring).
WARM_UP_HOOK = "_warm_up"


def _prepare(items: dict[str, Any], config: list[Any] | None = None) -> Configuration | None:
    """Import the plugin ``items`` names ahead of its ``hello`` and, given a configuration
    snapshot, build the worker's copy of it and run the plugin's warm-up on that copy (see
    the module docstring). Returns the copy (None without a snapshot): the ``hello`` takes it
    if its snapshot is the same and the copy still holds exactly that.

    Whatever goes wrong is left for the load: it imports again (a failed module is not kept
    in ``sys.modules``) and reports the error as without ``prepare``; a failed warm-up only
    leaves ``init()`` to compute what it did not.
    """
    _add_paths(items)
    copy: Configuration | None = None
    if config is not None:
        try:
            copy = config_copy(config)
        except (FawkesError, ValueError, TypeError) as e:  # the hello's copy reports it
            _log.debug("preparing the configuration copy: %s", _describe(e))
    try:
        name = check_plugin_name(items["plugin"])
        cls = _loader(items).find(name)
    except Exception as e:  # noqa: BLE001 - reported by the load, which imports again
        _log.debug("preparing %s: %s", items.get("plugin"), _describe(e))
        return copy
    warm_up = getattr(cls, WARM_UP_HOOK, None)
    if copy is None or not callable(warm_up):
        return copy
    try:
        warm_up(copy)
    except Exception as e:  # noqa: BLE001 - init() computes it again and reports its own errors
        _log.debug("warming up %s: %s", name, _describe(e))
    return copy


def _holds(config: Configuration, entries: list[Any]) -> bool:
    """True if ``config`` holds exactly ``entries`` (path, type name, value), in any order."""
    mine = [(e.path, e.type, e.value) for e in config.search("")]
    theirs = [tuple(e) for e in entries]
    return sorted(mine, key=lambda e: e[0]) == sorted(theirs, key=lambda e: e[0])


class _Runtime:
    """Everything one worker process holds: providers, the plugin's threads, their drivers.

    Args:
        control: The control channel.
        setup: The ``hello``.
        prepared: The ``prepare`` items handled before (their paths are in place then).
        config: The configuration copy made while preparing, taken if it holds exactly the
            ``hello``'s snapshot (else a copy of that snapshot is made).
    """

    def __init__(
        self,
        control: Channel,
        setup: dict[str, Any],
        prepared: dict[str, Any] | None = None,
        config: Configuration | None = None,
    ) -> None:
        self.control = control
        self.setup = setup
        if prepared is None or any(prepared.get(k) != setup.get(k) for k in IMPORT_ITEMS):
            _add_paths(setup)
        entries = setup.get("config", [])
        if config is not None and _holds(config, entries):
            self.config = config
        else:
            self.config = config_copy(entries)
        self.clock = Clock()
        self.followed: FollowedTime | None = None
        if setup.get("follow_time") is not None:
            self.followed = FollowedTime()
            self.followed.update(float(setup["follow_time"]))
            self.clock.set_time_source(self.followed)
        self.logger = Logger(
            self.clock,
            level=setup.get("log_level", 20),
            targets=[ForwardingTarget(control)],
            capture_root=True,
            name=f"fawkes.worker.{setup['plugin']}",
        )
        self.aspects = AspectManager()
        self.blackboard = self._connect_blackboard()
        for inifin in (
            BlockedTimingAspectIniFin(NoHooks()),
            ConfigurableAspectIniFin(self.config),
            LoggingAspectIniFin(self.logger.for_component),
            ClockAspectIniFin(self.clock),
        ):
            self.aspects.register_inifin(inifin)
        if self.blackboard is not None:
            self.aspects.register_inifin(BlackBoardAspectIniFin(self.blackboard))
            self.aspects.register_inifin(TransformAspectIniFin(self.blackboard, self.config))
        self.threads: list[Thread] = []
        self.drivers: list[_Driver] = []

    def _connect_blackboard(self) -> SharedMemoryBlackBoard | None:
        """The shared-memory blackboard connected to the main process (None: none offered)."""
        address = self.setup.get("blackboard")
        if address is None:
            return None
        return SharedMemoryBlackBoard.connect(str(address), self.clock)

    def load(self) -> tuple[Any, ...]:
        """Load the plugin and create its threads; the answer to ``hello``."""
        name = self.setup["plugin"]
        try:
            check_plugin_name(name)
            cls = _loader(self.setup).find(name)
            plugin: Plugin = cls()
            plugin.name = name
            plugin.config = self.config
            threads = list(plugin.threads())
        except Exception as e:  # noqa: BLE001 - plugin code: its error is the answer
            return ("error", f"{_describe(e)}\n{traceback.format_exc()}")
        names: set[str] = set()
        specs: list[ThreadSpec] = []
        for t in threads:
            if not isinstance(t, Thread):
                return ("error", f"threads() returned {t!r}, not a fawkes.core.Thread")
            problem = check_aspects(t)
            if problem is not None:
                return ("error", problem)
            if t.name in names:
                return ("error", f"two threads are named {t.name!r}")
            names.add(t.name)
            hook = getattr(t, "wakeup_hook", None) if isinstance(t, BlockedTimingAspect) else None
            if isinstance(t, BlockedTimingAspect) and hook is None:
                return ("error", f"thread {t.name!r}: BlockedTimingAspect needs wakeup_hook")
            waits = isinstance(t, BlockedTimingAspect) or t.resolved_opmode() is (
                OpMode.WAIT_FOR_WAKEUP
            )
            specs.append((t.name, None if hook is None else int(hook), waits))
        self.threads = threads
        return ("loaded", specs)

    def serve(self) -> None:
        """Answer the control channel until ``exit`` (or until it closes)."""
        ch = self.control
        while True:
            try:
                msg = ch.recv()
            except ChannelClosed:
                os._exit(0)  # the main process is gone: nothing left to serve
            assert msg is not None
            kind = msg[0]
            if kind == "attach":
                fd = ch.take_fd()
                t = self.threads[int(msg[1])]
                driver = _Driver(self, t, Channel(socket.socket(fileno=fd), fds=True))
                self.drivers.append(driver)
                driver.py.start()
            elif kind == "cfg":
                try:
                    self.config.set_value(msg[1], msg[3], msg[2])
                except (FawkesError, ValueError, TypeError) as e:
                    self.logger.log_error("isolation", f"config change {msg[1]}: {e}")
            elif kind == "cfg_erase":
                self.config.erase(msg[1])
            elif kind == "exit":
                self._shutdown(float(msg[1]))
                return

    def _shutdown(self, join_timeout: float) -> None:
        """Finalise every thread still initialised (newest first), then close everything."""
        for d in reversed(self.drivers):
            if d.initialised:
                d.channel.close()
                d.interrupt()
                d.py.join(join_timeout)
                if d.bell is not None and not d.py.is_alive():
                    d.bell.close()
                if d.initialised and not d.py.is_alive():  # never while its loop() runs
                    d._finalize(join_timeout)
        if self.blackboard is not None:
            try:
                self.blackboard.shutdown()
            except (FawkesError, OSError) as e:  # the main process may be gone already
                _log.debug("blackboard shutdown: %s", e)
        self.logger.close()
        self.control.send(("bye",))


def main(argv: list[str] | None = None) -> int:
    """Run a worker on the control channel named by ``argv[0]`` (a file descriptor)."""
    args = sys.argv[1:] if argv is None else argv
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's to handle
    control = Channel(socket.socket(fileno=int(args[0])), fds=True)
    prepared: dict[str, Any] | None = None
    config: Configuration | None = None
    try:
        hello = control.recv()
        while hello is not None and hello[0] == "prepare":
            prepared = hello[1]
            config = _prepare(prepared, hello[2] if len(hello) > 2 else None)
            hello = control.recv()
    except ChannelClosed:
        return 0
    if hello is None or hello[0] != "hello":
        return 2
    runtime = _Runtime(control, hello[1], prepared, config)
    control.send(runtime.load())
    runtime.serve()
    control.close()
    os._exit(0)  # a thread hanging in loop() or a plugin's non-daemon thread cannot keep us


if __name__ == "__main__":
    sys.exit(main())

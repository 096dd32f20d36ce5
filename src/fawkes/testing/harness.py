"""``Harness``: run a plugin's threads with real aspects, a fake clock, and stepped hooks.

A :class:`Harness` is a real :class:`~fawkes.app.Application` set up for tests of plugins and
threads (like dora's MockNode): the **inline executor** (every hook's ``loop()``s run in the
test's own thread, in hook and registration order, deterministically), no padding, and a
:class:`~fawkes.testing.FakeClock` as the clock's time source, so interface timestamps and
``self.clock.now()`` only move when the test steps. Threads get every aspect exactly as in
``fawkes run`` (blackboard, config, logger, clock, ...)::

    with Harness(MyPlugin, config={"/my/gain": 2.0}, tick=0.1) as h:
        cmd = h.open_writer(TestInterface, "command")
        h.step()                                # one iteration, the clock moved by 0.1 s
        out = h.read("TestInterface::result")  # a reader, freshly read()
        assert out.result == 42
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TypeVar, overload

from fawkes.app import Application, ApplicationStatistics
from fawkes.aspect.blocked_timing import WakeupHook
from fawkes.blackboard.blackboard import BlackBoard
from fawkes.blackboard.tracking import TrackingBlackBoard
from fawkes.config.configuration import Configuration
from fawkes.core.thread import Thread
from fawkes.interface.interface import Interface
from fawkes.interface.message import Message
from fawkes.plugin.plugin import Plugin
from fawkes.testing.clock import FakeClock

__all__ = ["Harness", "plugin_name_of"]

IfaceT = TypeVar("IfaceT", bound=Interface)

#: The owner name of what the harness itself opens on the blackboard.
HARNESS_OWNER = "harness"

ThreadsOrPlugin = Thread | Sequence[Thread] | type[Plugin] | str


def plugin_name_of(cls: type[Plugin]) -> str:
    """The name :meth:`Harness.load` registers a plugin class under.

    The class name without a trailing ``Plugin``, lower-cased: ``ExamplesPlugin`` →
    ``"examples"`` (the class name lower-cased if nothing is left).
    """
    name = cls.__name__
    if name.endswith("Plugin") and len(name) > len("Plugin"):
        name = name[: -len("Plugin")]
    return name.lower()


def _split_uid(uid: str) -> tuple[str, str]:
    type_name, sep, ident = uid.partition("::")
    if not sep or not type_name or not ident:
        raise ValueError(f"expected an interface uid 'Type::id', got {uid!r}")
    return type_name, ident


class Harness:
    """A real Application with the inline executor, no padding and a fake clock.

    Args:
        threads: What to start with: a thread or a list of threads (added through the
            ``thread_manager``), a plugin class or a plugin name (loaded); None for nothing.
        config: A ``Configuration``, a mapping ``{path: value}`` (host values of a new
            in-memory configuration; types from the Python values), or None.
        blackboard: The blackboard (default: a new ``LocalBlackBoard``).
        clock: The fake clock to install (default: a new :class:`FakeClock`).
        install_clock: False leaves the application on system time (e.g. to test a thread
            with ``TimeSourceAspect`` — there is at most one time source); ``clock`` is then
            still created but not used by the application.
        executor: ``"inline"`` (default) or ``"threaded"``; set as a configuration default, so
            a host value in ``config`` wins.
        tick: Seconds :meth:`step` advances the fake clock per iteration by default.

    Attributes:
        app: The application under test.
        clock: The fake clock.
        tick: The default clock advance per step (seconds).
    """

    def __init__(
        self,
        threads: ThreadsOrPlugin | None = None,
        *,
        config: Configuration | Mapping[str, object] | None = None,
        blackboard: BlackBoard | None = None,
        clock: FakeClock | None = None,
        install_clock: bool = True,
        executor: str = "inline",
        tick: float = 0.0,
    ) -> None:
        if executor not in ("inline", "threaded"):
            raise ValueError(f"executor must be 'inline' or 'threaded', got {executor!r}")
        cfg = self._make_config(config)
        cfg.set_default_string("/fawkes/mainapp/executor", executor)
        cfg.set_default_uint("/fawkes/mainapp/desired_loop_time", 0)
        self.tick = float(tick)
        self.clock = clock if clock is not None else FakeClock()
        self.app = Application(cfg, blackboard)
        if install_clock:
            self.app.clock.set_time_source(self.clock)
        self._bb = TrackingBlackBoard(self.app.blackboard, HARNESS_OWNER)
        self._readers: dict[str, Interface] = {}
        self._closed = False
        if threads is not None:
            try:
                if isinstance(threads, str) or isinstance(threads, type):
                    self.load(threads)
                else:
                    self.add(threads)
            except BaseException:
                self.close()
                raise

    @staticmethod
    def _make_config(config: Configuration | Mapping[str, object] | None) -> Configuration:
        if config is None:
            return Configuration()
        if isinstance(config, Mapping):
            cfg = Configuration()
            for path, value in config.items():
                cfg.set_value(path, value)
            return cfg
        return config

    # ------------------------------------------------------------------ the application

    @property
    def config(self) -> object:
        """The application's configuration."""
        return self.app.config

    @property
    def blackboard(self) -> TrackingBlackBoard:
        """The blackboard, as a view owned by ``"harness"`` (closed again by :meth:`close`)."""
        return self._bb

    def add(self, threads: Thread | Sequence[Thread]) -> None:
        """Initialise (all aspects, ``init()``) and start threads, like ``thread_manager.add``.

        Raises:
            CannotInitializeThreadError: If one fails (none of them is started then).
        """
        self.app.thread_manager.add(threads)

    def remove(self, threads: Thread | Sequence[Thread]) -> None:
        """Stop and finalise threads added with :meth:`add`."""
        self.app.thread_manager.remove(threads)

    def load(self, plugin: type[Plugin] | str, name: str | None = None) -> str:
        """Load a plugin: a registered or findable name, or a ``Plugin`` class.

        A class is registered first under ``name`` (default :func:`plugin_name_of`).

        Returns:
            The plugin's name (for :meth:`unload`).

        Raises:
            PluginLoadError: If a thread fails to initialise (the plugin is not loaded).
            PluginNotFoundError: For an unknown name.
        """
        pm = self.app.plugin_manager
        if isinstance(plugin, str):
            pm.load(plugin)
            return plugin
        pname = name or plugin_name_of(plugin)
        pm.register(pname, plugin)
        pm.load(pname)
        return pname

    def unload(self, name: str) -> None:
        """Unload a plugin (``PluginUnloadError`` if a thread vetoes)."""
        self.app.plugin_manager.unload(name)

    def thread(self, name: str) -> Thread:
        """The managed thread (of a plugin or added directly) called ``name``.

        Raises:
            KeyError: If there is none.
        """
        for t in self.app.thread_manager.threads():
            if t.name == name:
                return t
        raise KeyError(f"no thread named {name!r}")

    # ------------------------------------------------------------------ stepping

    def step(self, n: int = 1, advance: float | None = None) -> None:
        """Run ``n`` main-loop iterations; before each, advance the fake clock.

        Args:
            n: Iterations to run.
            advance: Seconds to advance the clock before each iteration (default
                :attr:`tick`).
        """
        if n < 0:
            raise ValueError(f"step(n): n must be >= 0, got {n}")
        dt = self.tick if advance is None else advance
        for _ in range(n):
            if dt:
                self.clock.advance(dt)
            self.app.step(1)

    def step_hook(self, hook: WakeupHook) -> None:
        """Run the threads of one hook only (no other hook, no gap, no clock change)."""
        ml = self.app.mainloop
        ml.executor().wakeup_and_wait(WakeupHook(hook), ml.max_thread_time)

    @property
    def iterations(self) -> int:
        """Main-loop iterations run so far."""
        return self.app.mainloop.statistics().iterations

    def statistics(self) -> ApplicationStatistics:
        """The application's statistics."""
        return self.app.statistics()

    # ------------------------------------------------------------------ blackboard helpers

    @overload
    def open_reader(self, type: type[IfaceT], id: str) -> IfaceT: ...
    @overload
    def open_reader(self, type: str, id: str) -> Interface: ...
    def open_reader(self, type: type[Interface] | str, id: str) -> Interface:
        """Open a reader of ``type::id`` (owner ``"harness"``), already ``read()``."""
        reader = self._bb.open_for_reading(type, id)
        reader.read()
        return reader

    @overload
    def open_writer(self, type: type[IfaceT], id: str) -> IfaceT: ...
    @overload
    def open_writer(self, type: str, id: str) -> Interface: ...
    def open_writer(self, type: type[Interface] | str, id: str) -> Interface:
        """Open the writer of ``type::id`` (owner ``"harness"``), e.g. to feed a thread."""
        return self._bb.open_for_writing(type, id)

    def reader(self, uid: str) -> Interface:
        """The harness's cached reader of ``uid`` (``"Type::id"``), opened on first use."""
        iface = self._readers.get(uid)
        if iface is None or not iface.is_valid():
            type_name, ident = _split_uid(uid)
            iface = self._bb.open_for_reading(type_name, ident)
            self._readers[uid] = iface
        return iface

    def read(self, uid: str) -> Interface:
        """:meth:`reader` of ``uid`` after ``read()``: the writer's latest data."""
        iface = self.reader(uid)
        iface.read()
        return iface

    def send(self, target: str | Interface, message: Message | str, **fields: object) -> int:
        """Enqueue a message to the writer of ``target`` and return the message id.

        Args:
            target: An interface uid ``"Type::id"`` (through the cached :meth:`reader`) or a
                reader opened by the test.
            message: A message object, or the name of a message type of the interface, made
                with ``fields`` (``send("TestInterface::t", "SetTestIntMessage", test_int=5)``).

        Raises:
            NoWritingInstanceError: If the interface has no writer.
        """
        iface = self.reader(target) if isinstance(target, str) else target
        if isinstance(message, str):
            message = type(iface).create_message(message, **fields)
        elif fields:
            raise TypeError("send(): field values go with a message type name, not an object")
        return iface.msgq_enqueue(message)

    # ------------------------------------------------------------------ clean-up

    def close(self) -> None:
        """Close what the harness opened, then stop the application (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._readers.clear()
        try:
            self._bb.release_all()
        finally:
            self.app.stop()

    def __enter__(self) -> Harness:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

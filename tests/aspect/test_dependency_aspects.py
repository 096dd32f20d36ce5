"""Aspects with dependencies and constraints (SPEC §7): vision master and vision threads,
plugin director, thread producer, aspect provider."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import pytest

from fawkes import Application
from fawkes.aspect import (
    Aspect,
    AspectIniFin,
    AspectProviderAspect,
    AspectResource,
    BlockedTimingAspect,
    PluginDirectorAspect,
    ThreadProducerAspect,
    VisionAspect,
    VisionMasterAspect,
    WakeupHook,
)
from fawkes.core import OpMode, Thread
from fawkes.errors import (
    CannotInitializeThreadError,
    DependencyViolationError,
    PluginLoadError,
    PluginUnloadError,
)
from fawkes.plugin import Plugin
from fawkes.testing import wait_until

MakeApp = Callable[..., Application]


class Idle(Thread):
    """A CONTINUOUS thread that naps until stopped."""

    def loop(self) -> None:
        time.sleep(0.005)


def _plugin(make: Callable[[], list[Thread]], depends: tuple[str, ...] = ()) -> type[Plugin]:
    class P(Plugin):
        def threads(self) -> list[Thread]:
            return make()

    P.depends = depends
    return P


# ---------------------------------------------------------------------- vision


class Camera:
    """What a vision master provides."""

    def frame(self) -> str:
        return "frame"


class Master(Thread, VisionMasterAspect):
    def __init__(self) -> None:
        super().__init__("fvbase")
        self.vision_master = Camera()  # type: ignore[misc]

    def loop(self) -> None:
        time.sleep(0.005)


class Vision(Thread, VisionAspect):
    def __init__(self, name: str = "ball-detector", mode: str = VisionAspect.CYCLIC) -> None:
        super().__init__(name)
        self.vision_thread_mode = mode  # type: ignore[misc]
        self.frames: list[str] = []

    def loop(self) -> None:
        self.frames.append(self.vision_master.frame())
        if self.resolved_opmode() is OpMode.CONTINUOUS:
            time.sleep(0.005)


def test_a_vision_thread_without_master_fails(make_app: MakeApp) -> None:
    app = make_app()
    v = Vision()
    with pytest.raises(CannotInitializeThreadError) as info:
        app.thread_manager.add(v)
    assert isinstance(info.value.__cause__, DependencyViolationError)
    assert info.value.aspect == "VisionAspect"
    assert not v.started()
    # As a plugin: PluginLoadError, with the dependency violation down the chain.
    app.plugin_manager.register("vision", _plugin(lambda: [Vision()]))
    with pytest.raises(PluginLoadError) as pinfo:
        app.plugin_manager.load("vision")
    chain: list[BaseException] = []
    e: BaseException | None = pinfo.value
    while e is not None:
        chain.append(e)
        e = e.__cause__
    assert any(isinstance(x, DependencyViolationError) for x in chain)
    assert not app.plugin_manager.is_loaded("vision")


def test_the_master_cannot_go_while_a_vision_thread_runs(make_app: MakeApp) -> None:
    app = make_app()
    app.plugin_manager.register("fvbase", _plugin(lambda: [Master()]))
    app.plugin_manager.register("vision", _plugin(lambda: [Vision()]))
    app.plugin_manager.load("fvbase")
    app.plugin_manager.load("vision")
    (master,) = app.plugin_manager.threads_of("fvbase")
    (vision,) = app.plugin_manager.threads_of("vision")
    refusal = app.thread_manager.prepare_finalize([master])
    assert refusal is not None and "VisionMasterAspect" in refusal
    with pytest.raises(PluginUnloadError, match="VisionMasterAspect"):
        app.plugin_manager.unload("fvbase")
    assert app.plugin_manager.loaded() == ["fvbase", "vision"]
    assert master.is_running()
    # Once the vision thread is gone, the master may go.
    app.plugin_manager.unload("vision")
    assert app.thread_manager.prepare_finalize([master]) is None
    app.plugin_manager.unload("fvbase")
    assert app.plugin_manager.loaded() == []
    assert not vision.is_running() and not master.is_running()


def test_vision_threads_use_the_masters_provider_in_their_mode(make_app: MakeApp) -> None:
    app = make_app()
    master = Master()
    cyclic = Vision("cyclic")
    continuous = Vision("continuous", VisionAspect.CONTINUOUS)
    assert cyclic.resolved_opmode() is OpMode.WAIT_FOR_WAKEUP
    assert continuous.resolved_opmode() is OpMode.CONTINUOUS
    app.thread_manager.add([master, cyclic, continuous])
    assert cyclic.vision_master is master.vision_master
    assert cyclic.opmode is OpMode.WAIT_FOR_WAKEUP
    assert continuous.opmode is OpMode.CONTINUOUS
    # The master drives a CYCLIC thread per frame; a CONTINUOUS one loops on its own.
    for _ in range(3):
        cyclic.wakeup()
    assert wait_until(lambda: len(cyclic.frames) == 3)
    assert wait_until(lambda: len(continuous.frames) >= 3)


def test_one_vision_master_at_a_time(make_app: MakeApp) -> None:
    app = make_app()
    app.thread_manager.add(Master())

    class Second(Master):
        def __init__(self) -> None:
            super().__init__()
            self.name = "second-master"

    with pytest.raises(CannotInitializeThreadError, match="vision master already"):
        app.thread_manager.add(Second())


def test_a_bad_vision_mode_is_refused(make_app: MakeApp) -> None:
    app = make_app()
    app.thread_manager.add(Master())
    with pytest.raises(CannotInitializeThreadError, match="vision_thread_mode"):
        app.thread_manager.add(Vision("odd", mode="sometimes"))


# ---------------------------------------------------------------------- plugin director


def test_plugin_director_with_blocked_timing_is_refused(make_app: MakeApp) -> None:
    class Director(Thread, PluginDirectorAspect, BlockedTimingAspect):
        wakeup_hook = WakeupHook.THINK

    app = make_app()
    t = Director()
    with pytest.raises(CannotInitializeThreadError) as info:
        app.thread_manager.add(t)
    assert info.value.aspect == "PluginDirectorAspect"
    assert "BlockedTimingAspect" in str(info.value)
    assert app.mainloop.executor().threads(WakeupHook.THINK) == ()


def test_plugin_director_loads_plugins_while_the_loop_runs(make_app: MakeApp) -> None:
    done = threading.Event()

    class Director(Thread, PluginDirectorAspect):
        def loop(self) -> None:
            if not done.is_set():
                self.plugin_manager.load("idle")
                done.set()
            time.sleep(0.005)

    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})
    app.plugin_manager.register("idle", _plugin(lambda: [Idle("idler")]))
    app.start()
    d = Director()
    app.thread_manager.add(d)
    assert d.plugin_manager is app.plugin_manager
    assert done.wait(10.0)
    assert app.plugin_manager.is_loaded("idle")


# ---------------------------------------------------------------------- thread producer


class Producer(Thread, ThreadProducerAspect):
    """Adds two worker threads in init(); may remove one later."""

    def init(self) -> None:
        self.workers = [Worker("worker-1"), Worker("worker-2")]
        self.thread_collector.add(self.workers)

    def loop(self) -> None:
        time.sleep(0.005)


class Worker(Thread, BlockedTimingAspect):
    wakeup_hook = WakeupHook.ACT

    def loop(self) -> None:
        pass


def test_thread_producer_adds_and_removes_threads_with_aspects(make_app: MakeApp) -> None:
    app = make_app()
    p = Producer()
    app.thread_manager.add(p)
    w1, w2 = p.workers
    assert app.thread_manager.names() == {"Producer", "worker-1", "worker-2"}
    assert app.mainloop.executor().threads(WakeupHook.ACT) == (w1, w2)  # aspects initialised
    app.step(2)
    assert w1.statistics().loops == 2
    p.thread_collector.remove(w1)
    assert not w1.is_running()
    assert app.mainloop.executor().threads(WakeupHook.ACT) == (w2,)
    # What the producer did not remove goes with it.
    app.thread_manager.remove(p)
    assert app.thread_manager.threads() == []
    assert not w2.is_running()
    assert app.mainloop.executor().threads(WakeupHook.ACT) == ()


# ---------------------------------------------------------------------- aspect provider


class CounterAspect(Aspect):
    """A new aspect, provided at run time: ``self.counter``."""

    counter = AspectResource[Any]("CounterAspect")


class CounterIniFin(AspectIniFin):
    aspect = CounterAspect

    def __init__(self) -> None:
        self.value = 0

    def init(self, thread: Thread) -> None:
        assert isinstance(thread, CounterAspect)
        thread.counter = self

    def finalize(self, thread: Thread) -> None:
        assert isinstance(thread, CounterAspect)
        del thread.counter


class Provider(Thread, AspectProviderAspect):
    def __init__(self) -> None:
        super().__init__("counter-provider")
        self.aspect_provider_inifins = [CounterIniFin()]  # type: ignore[misc]

    def loop(self) -> None:
        time.sleep(0.005)


class Counting(Thread, CounterAspect, BlockedTimingAspect):
    wakeup_hook = WakeupHook.THINK

    def loop(self) -> None:
        self.counter.value += 1


def test_aspect_provider_adds_an_aspect_at_run_time(make_app: MakeApp) -> None:
    app = make_app()
    with pytest.raises(
        CannotInitializeThreadError, match="no initialiser for aspect CounterAspect"
    ):
        app.thread_manager.add(Counting("too-early"))
    app.plugin_manager.register("counter", _plugin(lambda: [Provider()]))
    app.plugin_manager.register(
        "counting", _plugin(lambda: [Counting("counting")], depends=("counter",))
    )
    app.plugin_manager.load("counting")  # loads the provider first
    (provider,) = app.plugin_manager.threads_of("counter")
    inifin = provider.aspect_provider_inifins[0]
    assert app.aspect_manager.inifin(CounterAspect) is inifin
    app.step(3)
    assert isinstance(inifin, CounterIniFin) and inifin.value == 3


def test_the_provider_cannot_go_while_its_aspect_is_used(make_app: MakeApp) -> None:
    app = make_app()
    provider = Provider()
    app.thread_manager.add(provider)
    user = Counting("user")
    app.thread_manager.add(user)
    refusal = app.thread_manager.prepare_finalize([provider])
    assert refusal is not None and "AspectProviderAspect" in refusal
    app.thread_manager.remove(user)
    assert app.thread_manager.prepare_finalize([provider]) is None
    app.thread_manager.remove(provider)
    assert not app.aspect_manager.has_aspect(CounterAspect)
    with pytest.raises(CannotInitializeThreadError, match="CounterAspect"):
        app.thread_manager.add(Counting("after"))


def test_unloading_a_provider_plugin_in_use_is_refused(make_app: MakeApp) -> None:
    app = make_app()
    app.plugin_manager.register("counter", _plugin(lambda: [Provider()]))
    app.plugin_manager.load("counter")
    app.thread_manager.add(Counting("user"))
    with pytest.raises(PluginUnloadError, match="AspectProviderAspect"):
        app.plugin_manager.unload("counter")
    assert app.plugin_manager.is_loaded("counter")

"""Fixtures of the isolation tests: plugin files in a temporary plugin directory, an
application factory that runs plugins in-process or isolated, and leak checks (child
processes of this process, shared-memory segments in /dev/shm)."""

import os
import textwrap
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.testing import wait_until

PLUGINS = {
    "iso_counter": """
        import os
        from fawkes.core import Thread
        from fawkes.plugin import Plugin
        from fawkes.aspect import (
            BlockedTimingAspect, ClockAspect, ConfigurableAspect, LoggingAspect, WakeupHook,
        )

        class CounterThread(
            Thread, BlockedTimingAspect, LoggingAspect, ConfigurableAspect, ClockAspect
        ):
            wakeup_hook = WakeupHook.THINK

            def init(self):
                self.n = 0
                self.step = self.config.get_int("/test/step", 1)
                self.logger.log_info(self.name, "init pid=%d step=%d" % (os.getpid(), self.step))

            def loop(self):
                self.n += 1
                step = self.config.get_int("/test/step", 1)
                if step != self.step:
                    self.step = step
                    self.logger.log_info(self.name, "step now %d" % step)
                if self.n == 3:
                    raise ValueError("the third loop fails")
                crash = self.config.get_string("/test/crash", "")
                if crash == "exit":
                    os._exit(3)
                if crash == "segv":
                    import ctypes
                    ctypes.string_at(0)
                if crash == "hang":
                    import time
                    time.sleep(30)

            def finalize(self):
                self.logger.log_info(self.name, "finalize after %d loops" % self.n)

        class CounterPlugin(Plugin):
            description = "counts its loops"

            def threads(self):
                return [CounterThread()]
        """,
    "iso_bb": """
        from fawkes.core import Thread
        from fawkes.plugin import Plugin
        from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, WakeupHook
        from fawkes.interfaces import Position3DInterface

        class Echo(Thread, BlockedTimingAspect, BlackBoardAspect):
            # reads IsoCmd (written by the test) and writes IsoPose: history + 1

            wakeup_hook = WakeupHook.WORLDSTATE

            def init(self):
                self.cmd = self.blackboard.open_for_reading(Position3DInterface, "IsoCmd")
                self.pose = self.blackboard.open_for_writing(Position3DInterface, "IsoPose")
                self.pose.frame = "echo"
                self.pose.write()

            def loop(self):
                self.cmd.read()
                self.pose.visibility_history = self.cmd.visibility_history + 1
                self.pose.write()

        class EchoPlugin(Plugin):
            def threads(self):
                return [Echo()]
        """,
    "iso_producer": """
        from fawkes.core import Thread
        from fawkes.plugin import Plugin
        from fawkes.aspect import ThreadProducerAspect

        class Producer(Thread, ThreadProducerAspect):
            pass

        class ProducerPlugin(Plugin):
            def threads(self):
                return [Producer()]
        """,
    "iso_exit": """
        from fawkes.core import Thread
        from fawkes.plugin import Plugin
        from fawkes.aspect import BlockedTimingAspect, WakeupHook

        class Quitter(Thread, BlockedTimingAspect):
            # loops 5 times, then raises SystemExit: the thread is marked failed

            wakeup_hook = WakeupHook.SKILL

            def init(self):
                self.n = 0

            def loop(self):
                self.n += 1
                if self.n == 5:
                    raise SystemExit("enough loops")

        class ExitPlugin(Plugin):
            def threads(self):
                return [Quitter()]
        """,
    "iso_badinit": """
        from fawkes.core import Thread
        from fawkes.plugin import Plugin
        from fawkes.aspect import BlockedTimingAspect, WakeupHook

        class Fine(Thread, BlockedTimingAspect):
            wakeup_hook = WakeupHook.THINK

        class Bad(Thread, BlockedTimingAspect):
            wakeup_hook = WakeupHook.ACT

            def init(self):
                raise RuntimeError("no sensor attached")

        class BadPlugin(Plugin):
            def threads(self):
                return [Fine(), Bad()]
        """,
}


def children() -> list[int]:
    """Pids of this process's child processes (zombies included: an unreaped child leaks)."""
    me = os.getpid()
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if int(fields[1]) == me:
            out.append(int(entry))
    return out


def shm_segments() -> set[str]:
    """Names in /dev/shm (shared-memory segments)."""
    try:
        return {n for n in os.listdir("/dev/shm") if n.startswith(f"fawkes-{os.getpid()}-")}
    except OSError:
        return set()


@pytest.fixture
def plugin_dir(tmp_path: Path) -> Path:
    """A plugin directory with the test plugins."""
    d = tmp_path / "plugins"
    d.mkdir()
    for name, src in PLUGINS.items():
        (d / f"{name}.py").write_text(textwrap.dedent(src))
    return d


@pytest.fixture
def no_leaks() -> Iterator[None]:
    """After the test no child process and no new shared-memory segment is left."""
    kids, segs = set(children()), shm_segments()
    yield
    assert wait_until(lambda: not (set(children()) - kids), 10.0), (
        f"child processes left: {set(children()) - kids}"
    )
    assert wait_until(lambda: not (shm_segments() - segs), 5.0), (
        f"shared-memory segments left: {shm_segments() - segs}"
    )


@pytest.fixture
def iso_app(plugin_dir: Path, no_leaks: None) -> Iterator[Callable[..., Application]]:
    """Makes started applications over ``plugin_dir``; ``isolated`` names the plugins to
    isolate; every app is stopped after the test."""
    apps: list[Application] = []

    def make(isolated: tuple[str, ...] = (), values: dict[str, Any] | None = None) -> Application:
        cfg = Configuration()
        cfg.set_value("/fawkes/plugins/paths", [str(plugin_dir)])
        cfg.set_value("/fawkes/mainapp/desired_loop_time", 5000)
        cfg.set_value("/fawkes/mainapp/max_thread_time", 2_000_000)
        cfg.set_value("/fawkes/plugins/isolation/stop_timeout", 2.0)
        cfg.set_value("/fawkes/plugins/init_timeout", 30.0)  # a loaded machine
        for name in isolated:
            cfg.set_value(f"/fawkes/plugins/{name}/isolated", True)
        for path, value in (values or {}).items():
            cfg.set_value(path, value)
        app = Application(cfg)
        apps.append(app)
        app.start()
        return app

    yield make
    for app in apps:
        app.stop()

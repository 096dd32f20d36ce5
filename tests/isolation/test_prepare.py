"""Workers started ahead of a load import their plugin early (``IsolationManager.prepare``,
what ``fawkes run`` does for the isolated plugins it is about to load), and the load then
takes that worker; a worker prepared under other paths is not used; an import error is
reported by the load as without preparing."""

import os
import textwrap
from pathlib import Path
from typing import Any

import pytest

from fawkes.cli.run import _expanded, _isolated_to_load
from fawkes.config import Configuration
from fawkes.errors import PluginLoadError
from fawkes.isolation.process import MAX_SPARES
from fawkes.testing import wait_until

pytestmark = pytest.mark.multiprocess

MARKER = """
    import os
    from fawkes.core import Thread
    from fawkes.plugin import Plugin
    from fawkes.aspect import BlockedTimingAspect, WakeupHook

    with open(os.environ["ISO_IMPORT_LOG"], "a") as f:  # who imported this module, and when
        f.write(f"{os.getpid()}\\n")

    class Marker(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.THINK

    class MarkerPlugin(Plugin):
        def threads(self):
            return [Marker()]
    """

BROKEN = """
    raise ImportError("the driver library is missing")
    """

# A plugin with a warm-up: it records (pid, the config value it was given) in the module,
# and init() logs what it finds there, so the test sees in which process, on which
# configuration, and whether before init() the warm-up ran.
WARM = """
    import os
    from fawkes.core import Thread
    from fawkes.plugin import Plugin
    from fawkes.aspect import BlockedTimingAspect, ConfigurableAspect, LoggingAspect, WakeupHook

    with open(os.environ["ISO_IMPORT_LOG"], "a") as f:
        f.write(f"{os.getpid()}\\n")

    WARMED = []

    class Warm(Thread, BlockedTimingAspect, LoggingAspect, ConfigurableAspect):
        wakeup_hook = WakeupHook.THINK

        def init(self):
            now = self.config.get_string("/test/warm", "")
            self.logger.log_info(
                self.name, "init pid=%d config=%s warmed=%r" % (os.getpid(), now, WARMED)
            )

    class WarmPlugin(Plugin):
        def threads(self):
            return [Warm()]

        @staticmethod
        def _warm_up(config):
            if config.get_string("/test/warm", "") == "fail":
                raise RuntimeError("the warm-up failed")
            WARMED.append((os.getpid(), config.get_string("/test/warm", "")))
            with open(os.environ["ISO_IMPORT_LOG"], "a") as f:
                f.write(f"{os.getpid()}\\n")
    """


@pytest.fixture
def import_log(plugin_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (plugin_dir / "iso_marker.py").write_text(textwrap.dedent(MARKER))
    (plugin_dir / "iso_broken.py").write_text(textwrap.dedent(BROKEN))
    (plugin_dir / "iso_warm.py").write_text(textwrap.dedent(WARM))
    log = tmp_path / "imports.txt"
    log.write_text("")
    monkeypatch.setenv("ISO_IMPORT_LOG", str(log))  # the workers inherit it
    return log


def _importers(log: Path) -> list[int]:
    return [int(line) for line in log.read_text().split()]


def test_the_load_takes_the_worker_that_imported_the_plugin_ahead(
    iso_app: Any, import_log: Path
) -> None:
    app = iso_app(("iso_marker",))
    app.isolation.prepare(["iso_marker", "iso_counter"])  # iso_counter is not isolated here
    # the worker imports the plugin before anything asked to load it
    assert wait_until(lambda: len(_importers(import_log)) == 1, 30)
    early = _importers(import_log)[0]
    assert early != os.getpid()
    assert not app.plugin_manager.is_loaded("iso_marker")
    app.plugin_manager.load("iso_marker")
    info = app.plugin_manager.isolation_info("iso_marker")
    assert info is not None and info["pid"] == early
    # imported once in that worker (and once here, for the plugin's class)
    assert sorted(_importers(import_log)) == sorted([early, os.getpid()])
    app.plugin_manager.unload("iso_marker")
    assert wait_until(lambda: not os.path.exists(f"/proc/{early}"), 10)


def test_a_worker_prepared_under_other_plugin_paths_is_not_used(
    iso_app: Any, import_log: Path, tmp_path: Path
) -> None:
    app = iso_app(("iso_marker",))
    app.isolation.prepare(["iso_marker"])
    assert wait_until(lambda: len(_importers(import_log)) == 1, 30)
    early = _importers(import_log)[0]
    other = tmp_path / "more-plugins"
    other.mkdir()
    app.plugin_manager.loader.paths.insert(0, other)  # the import could resolve elsewhere now
    app.plugin_manager.load("iso_marker")
    info = app.plugin_manager.isolation_info("iso_marker")
    assert info is not None and info["pid"] != early  # a fresh worker loaded it
    assert wait_until(lambda: not os.path.exists(f"/proc/{early}"), 10)  # the other one ended


def test_an_import_error_while_preparing_is_reported_by_the_load(
    iso_app: Any, import_log: Path
) -> None:
    app = iso_app(("iso_broken",))
    app.isolation.prepare(["iso_broken"])
    with pytest.raises(PluginLoadError, match="the driver library is missing"):
        app.plugin_manager.load("iso_broken")
    assert not app.plugin_manager.is_loaded("iso_broken")
    assert app.statistics().workers == ()


def test_prepared_workers_end_with_the_application(iso_app: Any, import_log: Path) -> None:
    app = iso_app(("iso_marker",))
    app.isolation.prepare(["iso_marker"])
    assert wait_until(lambda: len(_importers(import_log)) == 1, 30)
    early = _importers(import_log)[0]
    app.stop()  # never loaded: the prepared worker is ended all the same (no_leaks checks)
    assert not os.path.exists(f"/proc/{early}")


def test_fawkes_run_prepares_the_isolated_members_in_load_order() -> None:
    cfg = Configuration()
    cfg.set_value("/fawkes/meta_plugins/robot", "base,brain")
    cfg.set_value("/fawkes/meta_plugins/brain", ["planner", "matcher", "robot", "not a name"])
    cfg.set_value("/fawkes/meta_plugins/looped", "looped")
    cfg.set_value("/fawkes/mainapp/plugins", "base")
    for name in ("planner", "matcher", "extra"):
        cfg.set_value(f"/fawkes/plugins/{name}/isolated", True)
    # a meta plugin is its members (recursively, each once; cycles and bad names skipped)
    assert _expanded(cfg, ["robot", "looped", "extra"]) == ["base", "planner", "matcher", "extra"]
    assert _isolated_to_load(cfg, ["robot"], ["extra"]) == ["extra", "planner", "matcher"]
    cfg.set_value("/fawkes/mainapp/plugins", 5)  # unreadable: the load reports it
    assert _isolated_to_load(cfg, ["robot"], []) == []
    assert MAX_SPARES >= 2  # the demo's two isolated plugins both start early


def _records(app: Any) -> list[Any]:
    got: list[Any] = []
    app.logger.add_listener(got.append)
    return got


def _init_lines(records: list[Any]) -> list[str]:
    return [r.message for r in records if "warmed=" in r.message]


def test_a_prepared_worker_warms_the_plugin_up_on_the_configuration_before_init(
    iso_app: Any, import_log: Path
) -> None:
    app = iso_app(("iso_warm",), {"/test/warm": "grid-a"})
    logs = _records(app)
    app.isolation.prepare(["iso_warm"])
    app.plugin_manager.load("iso_warm")
    info = app.plugin_manager.isolation_info("iso_warm")
    assert info is not None
    pid = info["pid"]
    # init() (at the load, in the worker) found the warm-up done there, on the configuration
    assert wait_until(lambda: _init_lines(logs), 10)
    assert _init_lines(logs) == [f"init pid={pid} config=grid-a warmed=[({pid}, 'grid-a')]"]
    app.plugin_manager.unload("iso_warm")


@pytest.mark.parametrize("how", ["unprepared", "failing"])
def test_without_or_with_a_failing_warm_up_the_load_is_the_same(
    iso_app: Any, import_log: Path, how: str
) -> None:
    app = iso_app(("iso_warm",), {"/test/warm": "fail" if how == "failing" else "grid-a"})
    logs = _records(app)
    if how == "failing":
        app.isolation.prepare(["iso_warm"])
    app.plugin_manager.load("iso_warm")  # nothing warmed up, and no error: init() ran as always
    info = app.plugin_manager.isolation_info("iso_warm")
    assert info is not None
    assert wait_until(lambda: _init_lines(logs), 10)
    want = "fail" if how == "failing" else "grid-a"
    assert _init_lines(logs) == [f"init pid={info['pid']} config={want} warmed=[]"]
    assert app.plugin_manager.last_failure("iso_warm") is None
    app.plugin_manager.unload("iso_warm")


def test_a_change_after_the_warm_up_reaches_init(iso_app: Any, import_log: Path) -> None:
    app = iso_app(("iso_warm",), {"/test/warm": "grid-a"})
    logs = _records(app)
    app.isolation.prepare(["iso_warm"])
    # imported and warmed up on grid-a (two lines from the worker) before the change
    assert wait_until(lambda: len(_importers(import_log)) == 2, 30)
    app.config.set_string("/test/warm", "grid-b")
    app.plugin_manager.load("iso_warm")
    info = app.plugin_manager.isolation_info("iso_warm")
    assert info is not None
    pid = info["pid"]
    # the worker's copy made while preparing is not taken: init() reads the value of now
    assert wait_until(lambda: _init_lines(logs), 10)
    assert _init_lines(logs) == [f"init pid={pid} config=grid-b warmed=[({pid}, 'grid-a')]"]
    app.plugin_manager.unload("iso_warm")


def test_the_prepared_copy_is_taken_only_while_it_holds_the_snapshot() -> None:
    from fawkes.isolation.providers import config_copy
    from fawkes.isolation.worker import _holds

    cfg = Configuration()
    cfg.set_value("/a/list", ["x", "y"])
    cfg.set_value("/a/n", 3)
    cfg.set_value("/b", "text")
    entries = [(e.path, e.type, e.value) for e in cfg.search("")]
    copy = config_copy(entries)
    assert _holds(copy, entries)
    assert _holds(copy, list(reversed(entries)))  # the order of the snapshot does not matter
    copy.set_value("/a/n", 4)  # a warm-up that wrote to its copy
    assert not _holds(copy, entries)
    assert not _holds(config_copy(entries[:-1]), entries)

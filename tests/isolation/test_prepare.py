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


@pytest.fixture
def import_log(plugin_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (plugin_dir / "iso_marker.py").write_text(textwrap.dedent(MARKER))
    (plugin_dir / "iso_broken.py").write_text(textwrap.dedent(BROKEN))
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

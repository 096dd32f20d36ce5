"""Isolated plugins behave as in-process ones; crashes, hangs and restarts of workers.

The behavioural tests run once with the plugin in-process and once isolated (parametrized);
every test checks that no child process or shared-memory segment is left behind.
"""

import os
import signal
from typing import Any

import pytest

from fawkes.errors import PluginLoadError
from fawkes.interfaces import Position3DInterface
from fawkes.testing import wait_until

pytestmark = pytest.mark.multiprocess


def _records(app: Any) -> list[Any]:
    got: list[Any] = []
    app.logger.add_listener(got.append)
    return got


def _thread_stats(app: Any, name: str) -> Any:
    return next(t for t in app.statistics().threads if t.name == name)


@pytest.mark.parametrize("isolated", [False, True], ids=["in-process", "isolated"])
def test_same_behaviour_in_process_and_isolated(iso_app: Any, isolated: bool) -> None:
    app = iso_app(("iso_counter",) if isolated else (), {"/test/step": 4})
    logs = _records(app)
    app.plugin_manager.load("iso_counter")
    assert app.plugin_manager.is_loaded("iso_counter")
    pid = os.getpid()
    # init ran with the config value, logged under the thread's name
    assert wait_until(
        lambda: any(r.component == "CounterThread" and "step=4" in r.message for r in logs), 10
    )
    init = next(r for r in logs if r.component == "CounterThread" and "init pid=" in r.message)
    assert (f"pid={pid} " in init.message) is not isolated
    # the thread is woken at its hook every iteration; the exception of loop 3 is counted
    assert wait_until(lambda: _thread_stats(app, "CounterThread").loops >= 10, 10)
    assert _thread_stats(app, "CounterThread").exceptions == 1
    # a config change reaches the thread
    app.config.set_int("/test/step", 9)
    assert wait_until(lambda: any("step now 9" in r.message for r in logs), 10)
    info = app.plugin_manager.isolation_info("iso_counter")
    if isolated:
        assert info is not None and info["pid"] != pid and info["alive"]
        workers = app.statistics().workers
        assert [w.plugin for w in workers] == ["iso_counter"]
        assert workers[0].rss_bytes > 1_000_000 and workers[0].cpu_time >= 0
    else:
        assert info is None and app.statistics().workers == ()
    app.plugin_manager.unload("iso_counter")
    assert any("finalize after" in r.message for r in logs)  # finalised (in the worker)
    assert app.statistics().workers == ()


@pytest.mark.parametrize("isolated", [False, True], ids=["in-process", "isolated"])
def test_blackboard_round_trip_in_process_and_isolated(iso_app: Any, isolated: bool) -> None:
    app = iso_app(("iso_bb",) if isolated else ())
    bb = app.blackboard
    cmd = bb.open_for_writing(Position3DInterface, "IsoCmd", owner="test")
    pose = bb.open_for_reading(Position3DInterface, "IsoPose", owner="test")
    try:
        app.plugin_manager.load("iso_bb")
        assert pose.has_writer() and pose.writer() == "Echo"
        for value in (5, 17, 40):
            cmd.visibility_history = value
            cmd.write()

            def echoed(v: int = value) -> bool:
                pose.read()
                return pose.visibility_history == v + 1

            assert wait_until(echoed, 10)
        assert pose.frame == "echo"
        info = {i.id: i for i in bb.list("Position3DInterface", "Iso*")}
        assert info["IsoPose"].writer == "Echo" and "Echo" in info["IsoCmd"].readers
        app.plugin_manager.unload("iso_bb")
        assert not pose.has_writer()
        assert "Echo" not in bb.list("Position3DInterface", "IsoCmd")[0].readers
    finally:
        bb.close(cmd)
        bb.close(pose)


def test_killed_worker_loses_its_writer(iso_app: Any) -> None:
    app = iso_app(("iso_bb",))
    pose = app.blackboard.open_for_reading(Position3DInterface, "IsoPose", owner="test")
    try:
        app.plugin_manager.load("iso_bb")
        assert pose.has_writer()
        os.kill(app.plugin_manager.isolation_info("iso_bb")["pid"], signal.SIGKILL)
        assert wait_until(lambda: not pose.has_writer(), 10)
        assert wait_until(lambda: not app.plugin_manager.is_loaded("iso_bb"), 10)
        app.plugin_manager.load("iso_bb")
        assert pose.has_writer()
    finally:
        app.blackboard.close(pose)


def test_unsupported_aspect_fails_at_load_naming_it(iso_app: Any) -> None:
    app = iso_app(("iso_producer",))
    with pytest.raises(PluginLoadError, match="ThreadProducerAspect"):
        app.plugin_manager.load("iso_producer")
    assert not app.plugin_manager.is_loaded("iso_producer")
    assert "ThreadProducerAspect" in (app.plugin_manager.last_failure("iso_producer") or "")


def test_failing_init_in_worker_rolls_back_and_names_the_thread(iso_app: Any) -> None:
    app = iso_app(("iso_badinit",))
    with pytest.raises(PluginLoadError, match="no sensor attached") as err:
        app.plugin_manager.load("iso_badinit")
    assert "Bad" in str(err.value)
    assert not app.plugin_manager.is_loaded("iso_badinit")
    assert {t.name for t in app.thread_manager.threads()}.isdisjoint({"Fine", "Bad"})


@pytest.mark.parametrize(
    ("how", "expected"),
    [("kill", "signal SIGKILL"), ("exit", "exit code 3"), ("segv", "signal SIGSEGV")],
)
def test_crashed_worker_is_reported_and_can_be_loaded_again(
    iso_app: Any, how: str, expected: str
) -> None:
    app = iso_app(("iso_counter",))
    logs = _records(app)
    pm = app.plugin_manager
    pm.load("iso_counter")
    assert wait_until(lambda: _thread_stats(app, "CounterThread").loops >= 4, 10)
    pid = pm.isolation_info("iso_counter")["pid"]
    if how == "kill":
        os.kill(pid, signal.SIGKILL)
    else:
        app.config.set_string("/test/crash", how)
    assert wait_until(lambda: not pm.is_loaded("iso_counter"), 10)
    assert expected in (pm.last_failure("iso_counter") or "")
    assert any(
        r.level.name == "ERROR" and expected in r.message and str(pid) in r.message for r in logs
    )
    # the rest keeps running
    before = app.statistics().mainloop.iterations
    assert wait_until(lambda: app.statistics().mainloop.iterations > before + 5, 10)
    # and it starts again
    app.config.set_string("/test/crash", "")
    pm.load("iso_counter")
    assert pm.is_loaded("iso_counter")
    assert pm.isolation_info("iso_counter")["pid"] != pid
    assert pm.last_failure("iso_counter") is None


def test_hanging_worker_thread_is_late_not_blocking_and_killed_at_unload(iso_app: Any) -> None:
    app = iso_app(("iso_counter",), {"/fawkes/mainapp/max_thread_time": 50_000})
    pm = app.plugin_manager
    pm.load("iso_counter")
    assert wait_until(lambda: _thread_stats(app, "CounterThread").loops >= 4, 10)
    app.config.set_string("/test/crash", "hang")
    # the main loop goes on past the late thread (within max_thread_time per iteration)
    before = app.statistics().mainloop.iterations
    assert wait_until(lambda: app.statistics().mainloop.iterations > before + 10, 10)
    pid = pm.isolation_info("iso_counter")["pid"]
    pm.unload("iso_counter")  # the worker does not finalise in time: it is killed
    assert not pm.is_loaded("iso_counter")
    assert wait_until(lambda: not os.path.exists(f"/proc/{pid}"), 10)


def test_application_stop_ends_every_worker(iso_app: Any) -> None:
    app = iso_app(("iso_counter",))
    app.plugin_manager.load("iso_counter")
    pid = app.plugin_manager.isolation_info("iso_counter")["pid"]
    app.stop()
    assert not os.path.exists(f"/proc/{pid}")


@pytest.mark.parametrize("isolated", [False, True], ids=["in-process", "isolated"])
def test_system_exit_in_loop_marks_the_thread_failed(iso_app: Any, isolated: bool) -> None:
    app = iso_app(("iso_exit",) if isolated else (), {"/fawkes/logging/targets": ["cache"]})
    app.plugin_manager.load("iso_exit")
    assert wait_until(lambda: _thread_stats(app, "Quitter").failed is not None, 10)
    st = _thread_stats(app, "Quitter")
    assert st.failed is not None and "SystemExit" in st.failed and "enough loops" in st.failed
    assert st.loops >= 4
    if isolated:  # the loops went through the thread's doorbell: the worker holds it
        info = app.plugin_manager.isolation_info("iso_exit")
        assert info is not None
        fds = f"/proc/{info['pid']}/fd"
        links = [os.readlink(f"{fds}/{fd}") for fd in os.listdir(fds)]
        assert any("eventfd" in link for link in links), links
    app.plugin_manager.unload("iso_exit")

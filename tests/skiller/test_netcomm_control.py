"""A controller over the C++ Fawkes network protocol (``fawkesnet``, as a C++ agent would
connect): it takes control, runs a skill, and loses control when its reader closes."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.interfaces import SkillerInterface
from fawkes.netcomm import FawkesRemoteBlackBoard
from fawkes.plugins.fawkesnet import LISTEN_KEY
from fawkes.testing import wait_until


@pytest.fixture
def served() -> Iterator[tuple[Application, int]]:
    cfg = Configuration()
    cfg.set_string(LISTEN_KEY, "127.0.0.1:0")
    cfg.set_value("/fawkes/mainapp/desired_loop_time", 10000)
    cfg.set_value("/fawkes/logging/targets", ["cache"])
    cfg.set_value("/skiller/reload_interval", 0.0)
    app = Application(cfg)
    try:
        app.start()
        app.plugin_manager.load("fawkesnet,skiller")
        thread: Any = app.plugin_manager.threads_of("fawkesnet")[0]
        yield app, thread.server.port
    finally:
        app.stop()


def test_fawkes_protocol_controller(served: tuple[Application, int]) -> None:
    app, port = served
    local = app.blackboard.open_for_reading(SkillerInterface, "Skiller")
    rbb = FawkesRemoteBlackBoard("127.0.0.1", port)
    try:
        remote = rbb.open_for_reading(SkillerInterface, "Skiller")
        remote.msgq_enqueue(SkillerInterface.AcquireControlMessage(steal_control=False))
        assert wait_until(lambda: (local.read(), local.exclusive_controller != "")[1], 10.0)
        other = app.blackboard.open_for_reading(SkillerInterface, "Skiller")
        other.msgq_enqueue(SkillerInterface.ExecSkillMessage(skill_string="wait(seconds=5)"))
        remote.msgq_enqueue(SkillerInterface.ExecSkillMessage(skill_string="wait(seconds=9)"))
        assert wait_until(lambda: (local.read(), local.skill_string == "wait(seconds=9)")[1], 10.0)
        assert wait_until(lambda: (remote.read(), remote.status == 2)[1], 10.0)
        other.close()
        rbb.close(remote)
        assert wait_until(lambda: (local.read(), local.exclusive_controller == "")[1], 10.0)
    finally:
        rbb.shutdown()
        local.close()


def test_a_dropped_connection_releases_control(served: tuple[Application, int]) -> None:
    app, port = served
    local = app.blackboard.open_for_reading(SkillerInterface, "Skiller")
    try:
        rbb = FawkesRemoteBlackBoard("127.0.0.1", port)
        remote = rbb.open_for_reading(SkillerInterface, "Skiller")
        remote.msgq_enqueue(SkillerInterface.AcquireControlMessage(steal_control=False))
        assert wait_until(lambda: (local.read(), local.exclusive_controller != "")[1], 10.0)
        rbb.shutdown()  # the connection goes away without closing the reader first
        assert wait_until(lambda: (local.read(), local.exclusive_controller == "")[1], 10.0)
    finally:
        local.close()

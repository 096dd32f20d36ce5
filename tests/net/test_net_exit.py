"""Library threads never keep a process alive (SPEC §24; issue 10 item 11).

Each test runs a script in a subprocess that opens a network client (or an application) and
ends without ``close()``/``stop()``. The script prints ``END`` as its last statement; the
process must be gone within 2 s after that line (a bound against hanging for ever in
``threading._shutdown``, not a performance figure).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from collections.abc import Iterator

import pytest

from fawkes.app import Application
from fawkes.config import Configuration
from fawkes.net.hub import local_endpoint

from ._support import REPO, endpoint, free_port, served_app

pytestmark = pytest.mark.multiprocess

#: Seconds a script may take to exit after its last line.
EXIT_BOUND = 2.0


def run_script(body: str) -> None:
    """Run ``body`` (plus a final ``print("END")``); assert it exits within the bound."""
    code = textwrap.dedent(body) + '\nprint("END", flush=True)\n'
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout is not None
        lines: list[str] = []
        for line in proc.stdout:  # bounded by the 60 s test timeout and the script's own
            lines.append(line)
            if line.strip() == "END":
                break
        assert lines and lines[-1].strip() == "END", (lines, proc.stderr and proc.stderr.read())
        try:
            rc = proc.wait(EXIT_BOUND)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the script did not exit within {EXIT_BOUND} s after its last line")
        err = proc.stderr.read() if proc.stderr else ""
        assert rc == 0, err
        assert "Traceback" not in err, err
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(10)
        for f in (proc.stdout, proc.stderr):
            if f is not None:
                f.close()


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[Application, int]]:
    app, port = served_app("exitbot", **{"/fawkes/logging/targets": ["cache"]})
    yield app, port
    app.stop()


def test_a_remote_blackboard_left_open_does_not_keep_the_process(
    served: tuple[Application, int],
) -> None:
    for ep in (endpoint(served[1]), local_endpoint("exitbot")):
        run_script(
            f"""
            from fawkes.interfaces import TestInterface
            from fawkes.net import RemoteBlackBoard
            bb = RemoteBlackBoard({ep!r}, "exitbot", timeout=5.0)
            r = bb.open_for_reading(TestInterface, "Exit")
            w = bb.open_for_writing(TestInterface, "ExitW")
            w.test_int = 3
            w.write()
            r.read()
            """
        )


def test_a_control_client_left_open_does_not_keep_the_process(
    served: tuple[Application, int],
) -> None:
    run_script(
        f"""
        from fawkes.net import ZenohControlClient
        c = ZenohControlClient({local_endpoint("exitbot")!r}, "exitbot", timeout=5.0)
        assert c.call("ping")["instance"] == "exitbot"
        events = c.stream("log.follow")
        next(events)  # a stream open in the instance, never closed here
        """
    )


def test_an_application_never_stopped_does_not_keep_the_process() -> None:
    port = free_port()
    run_script(
        f"""
        from fawkes.app import Application
        from fawkes.config import Configuration
        cfg = Configuration()
        cfg.set_value("/fawkes/instance_name", "exitapp")
        cfg.set_value("/fawkes/network/enable", True)
        cfg.set_value("/fawkes/network/listen", ["local", "tcp/127.0.0.1:{port}"])
        cfg.set_value("/fawkes/logging/targets", ["cache"])
        app = Application(cfg)
        app.start()
        assert app.network is not None and app.network.is_running()
        """
    )


def test_a_fawkes_protocol_remote_blackboard_left_open_does_not_keep_the_process() -> None:
    port = free_port()
    cfg = Configuration()
    cfg.set_value("/fawkes/fawkesnet/listen", f"127.0.0.1:{port}")
    cfg.set_value("/fawkes/logging/targets", ["cache"])
    app = Application(cfg)
    app.start()
    try:
        app.plugin_manager.load("fawkesnet")
        run_script(
            f"""
            from fawkes.interfaces import TestInterface
            from fawkes.netcomm import FawkesRemoteBlackBoard
            bb = FawkesRemoteBlackBoard("127.0.0.1", {port})
            r = bb.open_for_reading(TestInterface, "Exit")
            r.read()
            """
        )
    finally:
        app.stop()

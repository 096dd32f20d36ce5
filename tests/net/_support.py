"""Helpers of the network tests: free ports, bounded waits, served applications, subprocesses.

Everything stays on 127.0.0.1 with multicast scouting off; every wait is bounded; every
subprocess is killed in teardown.
"""

from __future__ import annotations

import json
import os
import queue
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fawkes.app import Application
from fawkes.config import Configuration

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
INSTANCE_SCRIPT = HERE / "_instance.py"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def endpoint(port: int) -> str:
    """The loopback Zenoh endpoint of ``port``."""
    return f"tcp/127.0.0.1:{port}"


def wait_until(pred: Callable[[], object], timeout: float = 3.0, step: float = 0.005) -> bool:
    """Poll ``pred`` until it is true or ``timeout`` passed; the last result as bool."""
    deadline = time.monotonic() + timeout
    while True:
        if pred():
            return True
        if time.monotonic() >= deadline:
            return bool(pred())
        time.sleep(step)


def network_config(name: str, port: int, **values: Any) -> Configuration:
    """An in-memory configuration with the network on: the local socket and TCP ``port``."""
    cfg = Configuration()
    cfg.set_value("/fawkes/instance_name", name)
    cfg.set_value("/fawkes/network/enable", True)
    cfg.set_value("/fawkes/network/listen", ["local", endpoint(port)])
    cfg.set_value("/fawkes/mainapp/desired_loop_time", 10000)
    for path, value in values.items():
        cfg.set_value(path, value)
    return cfg


def served_app(name: str, port: int | None = None, **values: Any) -> tuple[Application, int]:
    """A started application whose hub listens on a free (or the given) port."""
    port = port or free_port()
    app = Application(network_config(name, port, **values))
    app.start()
    assert app.network is not None and app.network.is_running()
    return app, port


class Instance:
    """A fawkes instance in a subprocess (``tests/net/_instance.py``), driven by stdin lines.

    It prints one JSON object per line: ``{"ready": ...}`` once serving, the answer of each
    command, and ``{"received": ...}`` for every message its writers received.
    """

    def __init__(self, name: str, port: int, *args: str) -> None:
        self.name = name
        self.port = port
        self.args = args
        self.lines: queue.Queue[dict[str, Any]] = queue.Queue()
        self.messages: queue.Queue[dict[str, Any]] = queue.Queue()
        env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
        self.proc = subprocess.Popen(
            [sys.executable, str(INSTANCE_SCRIPT), "--name", name, "--port", str(port), *args],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self._err: list[str] = []
        self._err_reader = threading.Thread(target=self._read_err, daemon=True)
        self._err_reader.start()
        try:
            first = self.next_line(15.0)
        except BaseException:
            self.kill()
            raise
        if not first.get("ready"):
            self.kill()
            raise RuntimeError(f"instance {name} did not start: {first} {self.stderr()}")

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            try:
                obj = json.loads(line)
            except ValueError:
                continue
            (self.messages if "received" in obj else self.lines).put(obj)

    def _read_err(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self._err.append(line)

    def stderr(self) -> str:
        """What the instance wrote to stderr so far."""
        return "".join(self._err)

    def next_line(self, timeout: float = 5.0) -> dict[str, Any]:
        """The next answer line."""
        try:
            return self.lines.get(timeout=timeout)
        except queue.Empty:
            raise AssertionError(f"instance {self.name}: no answer; {self.stderr()}") from None

    def next_message(self, timeout: float = 5.0) -> dict[str, Any]:
        """The next message a writer of the instance received."""
        try:
            return self.messages.get(timeout=timeout)["received"]
        except queue.Empty:
            raise AssertionError(f"instance {self.name}: no message; {self.stderr()}") from None

    def command(self, *words: Any, timeout: float = 5.0) -> dict[str, Any]:
        """Send one command line and return its answer."""
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps([str(w) for w in words]) + "\n")
        self.proc.stdin.flush()
        return self.next_line(timeout)

    def kill(self) -> None:
        """Kill the process (SIGKILL) and wait for it."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(10)
        for f in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            if f is not None:
                f.close()

    def stop(self) -> None:
        """Ask the instance to quit; kill it if it does not within 10 s."""
        if self.proc.poll() is None:
            try:
                assert self.proc.stdin is not None
                self.proc.stdin.write('["quit"]\n')
                self.proc.stdin.flush()
                self.proc.wait(10)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self.kill()

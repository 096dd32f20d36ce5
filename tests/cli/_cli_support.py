"""Helpers of the end-to-end CLI tests: ``fawkes run`` as a subprocess and the tools against it.

Every instance runs with a temporary config dir (network off, a plugin dir), a temporary host
database, a private ``XDG_RUNTIME_DIR`` and ``XDG_STATE_HOME``; every subprocess wait has a
timeout, and teardown stops (SIGINT, then SIGKILL) whatever is still running.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

#: A plugin of two threads that each write a marker file when finalised.
MARKER_PLUGIN = """
from pathlib import Path

from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.plugin import Plugin


class _Marker(Thread, BlockedTimingAspect):
    def __init__(self, name, marker_dir):
        super().__init__(name=name)
        self.marker_dir = Path(marker_dir)

    def finalize(self):
        (self.marker_dir / f"{self.name}.finalized").write_text("finalized")


class SenseMarker(_Marker):
    wakeup_hook = WakeupHook.SENSOR_ACQUIRE


class ActMarker(_Marker):
    wakeup_hook = WakeupHook.ACT


class MarkerPlugin(Plugin):
    description = "test: writes a marker file per thread in finalize()"

    def threads(self):
        d = self.config.get_string("/test/marker_dir")
        return [SenseMarker("MarkerSense", d), ActMarker("MarkerAct", d)]
"""

#: A plugin module with a syntax error.
BROKEN_PLUGIN = "from fawkes.plugin import Plugin\n\nclass Broken(Plugin)\n    pass\n"

#: The seconds any single subprocess may take.
TOOL_TIMEOUT = 60.0
#: The seconds an instance may take to answer on its socket.
START_TIMEOUT = 30.0


def wait_until(cond: object, timeout: float = 15.0, interval: float = 0.1) -> bool:
    """Poll ``cond()`` until it is true or ``timeout`` seconds passed."""
    assert callable(cond)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(interval)
    return bool(cond())


@dataclass
class Instance:
    """A running ``fawkes run`` subprocess."""

    proc: subprocess.Popen[str]
    name: str
    socket: Path
    stdout: Path
    stderr: Path

    def log_text(self) -> str:
        return self.stderr.read_text(errors="replace") + self.stdout.read_text(errors="replace")

    def stop(self, sig: int = signal.SIGINT, timeout: float = 30.0) -> int:
        """Send ``sig`` and wait for the exit status (SIGKILL after ``timeout``)."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(10)
            raise


@dataclass
class Env:
    """One test environment: directories, a plugin dir, and how to run ``fawkes``."""

    root: Path
    runtime: Path
    config_dir: Path
    plugin_dir: Path
    marker_dir: Path
    db: Path
    env: dict[str, str]
    instances: list[Instance] = field(default_factory=list)

    def fawkes(
        self, *args: str, env: dict[str, str] | None = None, timeout: float = TOOL_TIMEOUT
    ) -> subprocess.CompletedProcess[str]:
        """Run ``fawkes ARGS...`` to completion."""
        return subprocess.run(
            [sys.executable, "-m", "fawkes.cli.main", *args],
            env=env or self.env,
            capture_output=True,
            text=True,
            timeout=timeout,
            stdin=subprocess.DEVNULL,
        )

    def popen(self, *args: str) -> subprocess.Popen[str]:
        """Start ``fawkes ARGS...`` with piped output (for streaming tools)."""
        return subprocess.Popen(
            [sys.executable, "-m", "fawkes.cli.main", *args],
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            stdin=subprocess.DEVNULL,
        )

    def start(
        self, *args: str, name: str = "robot", wait: bool = True, pass_name: bool = True
    ) -> Instance:
        """Start ``fawkes run --name NAME --config-dir ... --config-db ... ARGS``.

        With ``pass_name=False`` no ``--name`` is given (``name`` is then the name the
        instance is expected to take).
        """
        out = self.root / f"{name}-{len(self.instances)}.out"
        err = self.root / f"{name}-{len(self.instances)}.err"
        with out.open("w") as fo, err.open("w") as fe:
            proc = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "fawkes.cli.main",
                    "run",
                    *(["--name", name] if pass_name else []),
                    "--config-dir",
                    str(self.config_dir),
                    "--config-db",
                    str(self.db),
                    *args,
                ],
                env=self.env,
                stdout=fo,
                stderr=fe,
                text=True,
                stdin=subprocess.DEVNULL,
            )
        inst = Instance(proc, name, self.runtime / "fawkes" / f"{name}.sock", out, err)
        self.instances.append(inst)
        if wait:
            self.wait_ready(inst)
        return inst

    def wait_ready(self, inst: Instance) -> None:
        from fawkes.control import UnixControlClient

        client = UnixControlClient(inst.socket, timeout=2.0)
        deadline = time.monotonic() + START_TIMEOUT
        while time.monotonic() < deadline:
            if inst.proc.poll() is not None:
                pytest.fail(f"fawkes run exited with {inst.proc.returncode}: {inst.log_text()}")
            if inst.socket.exists() and client.ping(timeout=2.0) is not None:
                return
            time.sleep(0.1)
        pytest.fail(f"fawkes run did not answer within {START_TIMEOUT} s: {inst.log_text()}")

    def cleanup(self) -> None:
        for inst in self.instances:
            if inst.proc.poll() is None:
                try:
                    inst.stop(timeout=15.0)
                except subprocess.TimeoutExpired:
                    pass


def make_env(root: Path) -> Env:
    """Directories, a config dir with the network off and a plugin dir, and the environment."""
    runtime = Path(tempfile.mkdtemp(prefix="fxe", dir="/tmp"))  # socket paths must be short
    config_dir = root / "cfg"
    plugin_dir = root / "plugins"
    marker_dir = root / "markers"
    for d in (config_dir, plugin_dir, marker_dir, root / "state"):
        d.mkdir(parents=True, exist_ok=True)
    (plugin_dir / "marker.py").write_text(MARKER_PLUGIN)
    (plugin_dir / "broken.py").write_text(BROKEN_PLUGIN)
    (config_dir / "config.yaml").write_text(
        textwrap.dedent(
            f"""\
            fawkes:
              network:
                enable: false
              mainapp:
                desired_loop_time: 20000
              logging:
                targets: [console, cache]
              plugins:
                paths: ["{plugin_dir}"]
            test:
              marker_dir: "{marker_dir}"
            """
        )
    )
    env = dict(os.environ)
    env.update(
        XDG_RUNTIME_DIR=str(runtime),
        XDG_STATE_HOME=str(root / "state"),
        COLUMNS="200",
        NO_COLOR="1",
        PYTHONUNBUFFERED="1",
    )
    env.pop("FORCE_COLOR", None)
    return Env(root, runtime, config_dir, plugin_dir, marker_dir, root / "host.db", env)


def one_error_line(result: subprocess.CompletedProcess[str]) -> str:
    """The one line a failed command wrote on stderr (asserting there is exactly one)."""
    assert result.returncode != 0, (result.stdout, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    return lines[0]

"""``fawkes run`` starts the workers of the isolated plugins it loads before it builds the
application, as forks of itself once the framework is imported (``WorkerProcess.fork``):
such a worker hosts its plugin like a launched one, its death is reported with the signal,
and it ends with the instance."""

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest

from fawkes.testing import wait_until

pytestmark = pytest.mark.multiprocess


def _children(pid: int) -> list[int]:
    out = []
    for task in os.listdir(f"/proc/{pid}/task"):
        out += [int(c) for c in Path(f"/proc/{pid}/task/{task}/children").read_text().split()]
    return sorted(set(out))


def _start(plugin_dir: Path, tmp_path: Path) -> tuple[subprocess.Popen[bytes], Path, Path]:
    """``fawkes run -p iso_counter`` with iso_counter isolated; waits until it runs."""
    config_dir = tmp_path / "cfg"
    config_dir.mkdir()
    (config_dir / "config.yaml").write_text(
        textwrap.dedent(
            f"""\
            fawkes:
              network: {{enable: false}}
              mainapp: {{desired_loop_time: 20000}}
              plugins:
                paths: ["{plugin_dir}"]
                iso_counter: {{isolated: true}}
            """
        )
    )
    runtime = Path(tempfile.mkdtemp(prefix="fxr", dir="/tmp"))  # a short socket path
    env = dict(os.environ, XDG_RUNTIME_DIR=str(runtime), XDG_STATE_HOME=str(tmp_path / "st"))
    log = tmp_path / "out.txt"
    with log.open("w") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "fawkes.cli.main", "run", "--name", "forktest",
             "--config-dir", str(config_dir), "--config-db", str(tmp_path / "c.db"),
             "-p", "iso_counter"],
            env=env, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
        )  # fmt: skip
    ok = wait_until(lambda: " running (plugins: iso_counter" in log.read_text(), 60)
    if not ok:
        proc.kill()
        proc.wait(10)
    assert ok, log.read_text()
    return proc, log, runtime


def _worker_of(proc: subprocess.Popen[bytes], log: Path) -> int:
    workers = _children(proc.pid)
    assert len(workers) == 1
    worker = workers[0]
    # a fork of `fawkes run` (not a new interpreter), and the plugin's thread runs there
    cmdline = Path(f"/proc/{worker}/cmdline").read_bytes()
    assert b"fawkes.cli.main" in cmdline and b"fawkes.isolation.worker" not in cmdline
    assert f"init pid={worker} " in log.read_text()
    return worker


def _end(proc: subprocess.Popen[bytes], runtime: Path) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.wait(10)
    shutil.rmtree(runtime, ignore_errors=True)


def test_forked_worker_is_finalised_and_ends_with_the_instance(
    plugin_dir: Path, tmp_path: Path
) -> None:
    proc, log, runtime = _start(plugin_dir, tmp_path)
    try:
        worker = _worker_of(proc, log)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0
        assert "finalize after" in log.read_text()  # finalised in the worker, then it exited
        assert not os.path.exists(f"/proc/{worker}")
    finally:
        _end(proc, runtime)


def test_forked_worker_death_is_reported_with_the_signal(plugin_dir: Path, tmp_path: Path) -> None:
    proc, log, runtime = _start(plugin_dir, tmp_path)
    try:
        worker = _worker_of(proc, log)
        os.kill(worker, signal.SIGKILL)
        assert wait_until(
            lambda: f"worker process (pid {worker}) died: signal SIGKILL" in log.read_text(), 30
        ), log.read_text()
        assert wait_until(lambda: not os.path.exists(f"/proc/{worker}"), 10)  # reaped
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0
    finally:
        _end(proc, runtime)

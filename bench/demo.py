"""Demo figures P11 and P11mem (SPEC §23): what `make run` costs.

- **P11** — wall time from spawning ``fawkes run -p demo`` (sim, localization, navigator,
  agent, webview) to the moment it reports the main loop running with every plugin loaded
  (the ``instance ... running`` log line), median of several launches. Baseline, measured in
  the same run: spawning ``python -c "import fawkes.app"`` to its exit — the interpreter and
  import floor any ``fawkes run`` pays before it can do anything.
  Extras ``main_cpu_s`` and ``workers_cpu_s``: the CPU seconds (user + system, medians)
  the main process and its worker processes had used at the ready line, which a loaded
  machine stretches less than the wall time.
- **P11mem** — resident memory (VmRSS, MB) of that process two seconds after it is running.
  No baseline (null): it is an absolute budget.

Each launch uses a fresh config database with the network hub off and the web view on a free
loopback port, so it never collides with a running robot.

The launches (and the baseline) run with a warm bytecode cache, as every start of an installed
fawkes-py after the first does (an install byte-compiles the package; a normal run writes the
cache of what it imports): a temporary ``PYTHONPYCACHEPREFIX`` is filled by one launch that is
not measured (its time is the ``cold`` extra). Without it, an editable checkout on a machine
with ``PYTHONDONTWRITEBYTECODE=1`` (the development VM) compiles every imported module of the
three processes again at each launch, about 0.3 s of the figure.
"""

from __future__ import annotations

import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from bench.harness import Benchmark, Context, Measurement, Target

__all__ = ["BENCHMARKS"]

READY_MARKER = " running (plugins:"
READY_TIMEOUT = 60.0


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _prepare(tmp: Path, pycache: Path) -> dict[str, str]:
    db = tmp / "config.db"
    from fawkes.config import Configuration

    with Configuration(db_path=db) as cfg:
        cfg.set_bool("/fawkes/network/enable", False)
        cfg.set_uint("/webview/port", _free_port())
    env = dict(os.environ)
    env["XDG_RUNTIME_DIR"] = str(tmp / "run")
    env["XDG_STATE_HOME"] = str(tmp / "state")
    env.update(_bytecode_env(pycache))
    (tmp / "run").mkdir(mode=0o700)
    return env


def _bytecode_env(pycache: Path) -> dict[str, str]:
    """Environment of a launch that reads and writes its bytecode cache under ``pycache``."""
    return {"PYTHONPYCACHEPREFIX": str(pycache), "PYTHONDONTWRITEBYTECODE": ""}


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError("P11mem: no VmRSS in /proc status")


_TICK = os.sysconf("SC_CLK_TCK")


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (0.0 if it is gone)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return 0.0
    fields = stat[stat.rindex(")") + 2 :].split()
    return (int(fields[11]) + int(fields[12])) / _TICK


def _children(pid: int) -> list[int]:
    """The child processes of ``pid`` (the instance's workers)."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        if int(stat[stat.rindex(")") + 2 :].split()[1]) == pid:
            out.append(int(entry))
    return out


class _Launch:
    """One measured launch: seconds to the ready line, RSS 2 s later, and the CPU seconds
    the main process and its workers had used at the ready line."""

    def __init__(self, seconds: float, rss: float, main_cpu: float, workers_cpu: float) -> None:
        self.seconds = seconds
        self.rss = rss
        self.main_cpu = main_cpu
        self.workers_cpu = workers_cpu


def _launch_once(pycache: Path) -> _Launch:
    with tempfile.TemporaryDirectory(prefix="fawkes-bench-") as d:
        tmp = Path(d)
        env = _prepare(tmp, pycache)
        cmd = [
            sys.executable, "-m", "fawkes.cli.main", "run", "-p", "demo",
            "--config-db", str(tmp / "config.db"), "--name", "benchdemo",
        ]  # fmt: skip
        start = time.perf_counter()
        proc = subprocess.Popen(
            cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        try:
            assert proc.stdout is not None
            ready_at: float | None = None
            deadline = start + READY_TIMEOUT
            for line in proc.stdout:
                if READY_MARKER in line:
                    ready_at = time.perf_counter()
                    break
                if time.perf_counter() > deadline:
                    break
            if ready_at is None:
                raise RuntimeError("P11: the demo did not report running within the time limit")
            main_cpu = _cpu_s(proc.pid)
            workers_cpu = sum(_cpu_s(child) for child in _children(proc.pid))
            time.sleep(2.0)
            rss = _rss_mb(proc.pid)
            return _Launch(ready_at - start, rss, main_cpu, workers_cpu)
        finally:
            proc.terminate()
            try:
                proc.wait(15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)


def _import_floor(pycache: Path) -> float:
    env = {**os.environ, **_bytecode_env(pycache)}
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import fawkes.app"], check=True, env=env)
    return time.perf_counter() - start


class _Launches:
    """The measured launches, the unmeasured first one (``cold``) and their bytecode cache."""

    def __init__(self, pycache: Path, cold: float, runs: list[_Launch]) -> None:
        self.pycache = pycache
        self.cold = cold
        self.runs = runs


def _launches(ctx: Context) -> _Launches:
    def factory() -> Iterator[_Launches]:
        with tempfile.TemporaryDirectory(prefix="fawkes-bench-pycache-") as d:
            pycache = Path(d)
            cold = _launch_once(pycache).seconds  # fills the cache
            yield _Launches(pycache, cold, [_launch_once(pycache) for _ in range(ctx.scale(3, 1))])

    return ctx.fixture("demo_launches", factory)


def _p11(ctx: Context) -> Measurement:
    launches = _launches(ctx)
    floor = statistics.median(_import_floor(launches.pycache) for _ in range(ctx.scale(3, 1)))
    times = [r.seconds for r in launches.runs]
    return Measurement(
        value=statistics.median(times),
        baseline=floor,
        baseline_name='spawn of python -c "import fawkes.app"',
        extra={
            "best": min(times),
            "launches": len(times),
            "cold": launches.cold,
            "main_cpu_s": statistics.median(r.main_cpu for r in launches.runs),
            "workers_cpu_s": statistics.median(r.workers_cpu for r in launches.runs),
        },
    )


def _p11mem(ctx: Context) -> Measurement:
    mem = [r.rss for r in _launches(ctx).runs]
    return Measurement(value=statistics.median(mem), extra={"max": max(mem)})


BENCHMARKS = [
    Benchmark(
        id="P11",
        figure="fawkes run -p demo: start to running with all plugins loaded",
        unit="s",
        target=Target(max_value=1.0),
        run=_p11,
    ),
    Benchmark(
        id="P11mem",
        figure="fawkes run -p demo: resident memory 2 s after start",
        unit="MB",
        target=Target(max_value=150.0),
        run=_p11mem,
    ),
]

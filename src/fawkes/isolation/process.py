"""``WorkerProcess``: the main process's handle on one isolated plugin's worker process.

It starts the worker as a subprocess of the same interpreter (``python -m
fawkes.isolation.worker``; never a fork of the threaded main process), holds the control
channel, forwards the worker's log records into the application's log, notices the worker's
death at once (the control channel's end of file, then ``waitpid``), and stops it: politely
with ``exit`` (its threads are finalised in the worker), then with SIGKILL after a timeout.
The process is always reaped, so no zombie or orphan outlives an unload, a crash or the
application.
"""

from __future__ import annotations

import gc
import logging
import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from fawkes.isolation.channel import Channel, ChannelClosed

__all__ = [
    "IMPORT_ITEMS",
    "MAX_SPARES",
    "ForkedChild",
    "WorkerProcess",
    "WorkerResources",
    "describe_exit",
    "read_resources",
]

_log = logging.getLogger("fawkes.isolation")

#: The most workers started ahead of isolated plugins' loads, spare or importing a plugin
#: (each one is an interpreter with the framework imported, ~30 MB, until a load takes it).
MAX_SPARES = 4

#: The items of a ``hello`` that the import of its plugin depends on: what
#: :meth:`WorkerProcess.prepare` sends ahead.
IMPORT_ITEMS = ("plugin", "sys_path", "plugin_paths", "interface_paths", "registered")

_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


@dataclass(frozen=True, slots=True)
class WorkerResources:
    """CPU time (user + system, seconds) and resident memory (bytes) of one process."""

    cpu_time: float
    rss_bytes: int


def _single_threaded() -> bool:
    """Whether this process runs one thread, native ones included.

    ``threading.active_count()`` sees only Python threads; a native library (Zenoh's
    runtime, a BLAS pool) may have started threads of its own, and a fork would copy their
    locks in whatever state they are. On Linux ``/proc/self/task`` lists every thread.
    """
    if threading.active_count() != 1:
        return False
    try:
        return len(os.listdir("/proc/self/task")) == 1
    except OSError:
        return True  # no procfs: only Python's own count is known


def _max_fd() -> int:
    """One more than the highest file descriptor this process may have."""
    try:
        return int(os.sysconf("SC_OPEN_MAX"))
    except (ValueError, OSError):
        return 65536


def read_resources(pid: int) -> WorkerResources | None:
    """The CPU time and resident memory of ``pid`` from ``/proc`` (None if it is gone)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            stat = f.read()
        with open(f"/proc/{pid}/statm", encoding="ascii") as f:
            statm = f.read().split()
    except OSError:
        return None
    # the command name may hold spaces and parentheses: fields start after the last ')'
    fields = stat[stat.rindex(")") + 2 :].split()
    utime, stime = int(fields[11]), int(fields[12])
    return WorkerResources((utime + stime) / _CLK_TCK, int(statm[1]) * _PAGE)


class _Child(Protocol):
    """What :class:`WorkerProcess` uses of its process (``subprocess.Popen`` has it)."""

    @property
    def pid(self) -> int: ...

    @property
    def returncode(self) -> int | None: ...

    def wait(self, timeout: float | None = None) -> int: ...

    def kill(self) -> None: ...


class ForkedChild:
    """A child process made by ``os.fork()`` (:meth:`WorkerProcess.fork`), with the part of
    ``subprocess.Popen``'s interface the worker handle uses: ``pid``, ``returncode``
    (negative: the signal), ``wait(timeout)`` (raising ``subprocess.TimeoutExpired``) and
    ``kill()``. It waits on a pidfd where Linux has them, else polls ``waitpid``."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.returncode: int | None = None
        self._lock = threading.Lock()
        self._pidfd: int | None = None
        if hasattr(os, "pidfd_open"):
            try:
                self._pidfd = os.pidfd_open(pid)
            except OSError:
                self._pidfd = None

    def _reap(self) -> bool:
        """True once the child was reaped (here or before)."""
        with self._lock:
            if self.returncode is not None:
                return True
            try:
                done, status = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:  # reaped elsewhere: its status is unknown
                done, status = self.pid, 0
            if done == 0:
                return False
            self.returncode = os.waitstatus_to_exitcode(status)
            if self._pidfd is not None:
                os.close(self._pidfd)
                self._pidfd = None
            return True

    def wait(self, timeout: float | None = None) -> int:
        """Wait until the child ended; its exit code (negative: the signal).

        Raises:
            subprocess.TimeoutExpired: If it still runs after ``timeout`` seconds.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        delay = 0.0005
        while not self._reap():
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                raise subprocess.TimeoutExpired(f"worker {self.pid}", timeout or 0.0)
            pidfd = self._pidfd
            if pidfd is not None:
                try:
                    select.select([pidfd], [], [], left)
                except (OSError, ValueError):  # closed by a concurrent reap
                    continue
            else:
                time.sleep(delay if left is None else min(delay, left))
                delay = min(delay * 2, 0.02)
        assert self.returncode is not None
        return self.returncode

    def kill(self) -> None:
        """SIGKILL the child unless it was reaped."""
        if self.returncode is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def describe_exit(returncode: int | None) -> str:
    """``"exit code 3"`` or ``"signal SIGKILL"`` for a ``Popen.returncode``."""
    if returncode is None:
        return "unknown exit status"
    if returncode < 0:
        try:
            return f"signal {signal.Signals(-returncode).name}"
        except ValueError:
            return f"signal {-returncode}"
    return f"exit code {returncode}"


class WorkerProcess:
    """One worker process and its control channel.

    Args:
        plugin: The plugin it hosts (for names in the log).
        on_log: Called with (level, component, text) for each record the worker sends.
        on_death: Called once with the exit description if the worker dies unasked.
    """

    def __init__(
        self,
        plugin: str,
        on_log: Callable[[int, str, str], None],
        on_death: Callable[[str], None],
    ) -> None:
        self.plugin = plugin
        self._on_log = on_log
        self._on_death = on_death
        self._proc: _Child | None = None
        self._control: Channel | None = None
        self._reader: threading.Thread | None = None
        self._stopping = False
        self._dead = threading.Event()
        self._bye = threading.Event()
        self.exit_description: str | None = None
        self._lock = threading.Lock()
        #: The ``prepare`` message sent (:meth:`prepare`), or None: which plugin the worker
        #: imports ahead, under which paths.
        self.prepared: dict[str, object] | None = None

    def adopt(
        self,
        plugin: str,
        on_log: Callable[[int, str, str], None],
        on_death: Callable[[str], None],
    ) -> None:
        """Give a worker launched ahead (:meth:`launch`) to the plugin it will host."""
        self.plugin = plugin
        self._on_log = on_log
        self._on_death = on_death

    def launched(self) -> bool:
        """True once the process was started (it may be waiting for its ``hello``)."""
        return self._proc is not None

    @property
    def pid(self) -> int | None:
        """The worker's process id (None before :meth:`spawn`)."""
        return self._proc.pid if self._proc is not None else None

    def alive(self) -> bool:
        """True while the worker runs."""
        return self._proc is not None and not self._dead.is_set()

    def launch(self) -> None:
        """Start the process; it imports the framework and waits for its ``hello``.

        Launching ahead of a load (a spare worker) takes the interpreter's start and the
        framework's imports off the load's time.
        """
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            env = dict(os.environ)
            env["PYTHONUNBUFFERED"] = "1"
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "fawkes.isolation.worker", str(theirs.fileno())],
                pass_fds=(theirs.fileno(),),
                stdin=subprocess.DEVNULL,
                env=env,
                close_fds=True,
                # its own session: a terminal's Ctrl-C or a signal to the process group
                # (``timeout``, a shell's job control) reaches the main process only, which
                # then stops the worker in order; a worker ends by itself when the main
                # process's end of the channel closes
                start_new_session=True,
            )
        except BaseException:
            ours.close()
            raise
        finally:
            theirs.close()
        self._control = Channel(ours)

    def prepare(
        self, setup: dict[str, object], config: list[tuple[str, str, object]] | None = None
    ) -> None:
        """Have the launched worker import plugin ``setup["plugin"]`` before its ``hello``.

        ``setup`` holds what the import needs (``plugin``, ``sys_path``, ``plugin_paths``,
        ``interface_paths``, ``registered``: the same items as in the ``hello``). The worker
        imports the plugin's module while the main process does other things (loads the
        plugins before it), so the load itself finds the module imported. With ``config``
        (the entries of a ``hello``'s configuration snapshot), the worker then also runs the
        plugin's warm-up (see :mod:`fawkes.isolation.worker`): what its threads' ``init()``
        will compute from the configuration alone, into the caches ``init()`` reads. A failed
        import or warm-up is not reported here: the load imports again and reports it. Only a
        ``hello`` with the same items may follow (:attr:`prepared` is what was sent).

        Raises:
            ChannelClosed: If the worker is gone.
        """
        assert self._control is not None, "prepare() needs a launched worker"
        self.prepared = dict(setup)
        self._control.send(("prepare", self.prepared, config))

    def fork(self) -> bool:
        """Start the process as a fork of this one, if this process has one thread only.

        The child is a copy of a process that imported the framework already (``fawkes
        run`` imports :mod:`fawkes.isolation.worker` first, before it builds the
        application and starts any thread), so it only imports its plugin: two workers
        share the framework's import with the main process instead of each paying it in
        an interpreter of its own. It keeps only the standard streams and its end of the
        channel (every other inherited descriptor is closed), runs in its own session like
        a launched worker, and runs :func:`fawkes.isolation.worker.main`. The objects of
        this process are frozen first (:func:`gc.freeze`: no collector copies their pages)
        and the child runs with its garbage collector on, whatever this process does with
        its own (``fawkes run`` keeps it off while it starts).

        Returns:
            False (nothing started) if this process has more than one thread or cannot
            fork: then :meth:`launch` starts the worker.
        """
        if not hasattr(os, "fork") or not _single_threaded():
            return False
        from fawkes.isolation import worker

        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        fd = theirs.fileno()
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
        # What exists now is shared with the child: in the permanent generation, neither
        # collector touches (and copies) those pages (see the gc module's advice on fork)
        gc.freeze()
        try:
            pid = os.fork()
        except OSError:
            ours.close()
            theirs.close()
            return False
        if pid == 0:  # the worker: never returns into the caller's code
            code = 1
            try:
                gc.enable()  # whatever the start-up of the main process did with it
                os.setsid()
                devnull = os.open(os.devnull, os.O_RDONLY)
                os.dup2(devnull, 0)
                os.closerange(3, fd)
                os.closerange(fd + 1, _max_fd())
                code = worker.main([str(fd)])
            except BaseException:  # noqa: BLE001 - the child must end here, whatever happened
                import traceback

                traceback.print_exc()
            finally:
                os._exit(code)
        theirs.close()
        self._proc = ForkedChild(pid)
        self._control = Channel(ours)
        return True

    def spawn(self, setup: dict[str, object], timeout: float) -> list[Any]:
        """Start the worker (unless launched ahead), send ``hello``, wait for its threads.

        Returns:
            The thread specs (name, hook, waits) the worker reported.

        Raises:
            RuntimeError: With the worker's message if loading failed, it died, or did not
                answer within ``timeout`` (the worker is stopped then).
        """
        if self._proc is None:
            self.launch()
        assert self._control is not None and self._proc is not None
        try:
            self._control.send(("hello", setup))
            deadline = time.monotonic() + timeout
            while True:
                left = deadline - time.monotonic()
                msg = self._control.recv(max(0.0, left)) if left > 0 else None
                if msg is None:
                    raise RuntimeError(f"the worker did not load the plugin within {timeout:g} s")
                if msg[0] == "log":
                    self._on_log(msg[1], msg[2], msg[3])
                    continue
                if msg[0] == "error":
                    raise RuntimeError(str(msg[1]))
                if msg[0] == "loaded":
                    break
        except ChannelClosed:
            self._reap(1.0)
            self.kill()
            raise RuntimeError(
                f"the worker process exited while loading the plugin "
                f"({describe_exit(self._proc.returncode)})"
            ) from None
        except BaseException:
            self.kill()
            raise
        self._reader = threading.Thread(
            target=self._read, name=f"fawkes-worker-{self.plugin}", daemon=True
        )
        self._reader.start()
        return list(msg[1])

    def attach(self, index: int) -> Channel:
        """A channel of its own for thread ``index`` of the worker.

        Raises:
            ChannelClosed: If the worker is gone.
        """
        assert self._control is not None
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self._control.send_fd(("attach", index), theirs.fileno())
        except BaseException:
            ours.close()
            raise
        finally:
            theirs.close()
        return Channel(ours)

    def send(self, msg: tuple[Any, ...]) -> None:
        """Send a control message (ignored if the worker is gone)."""
        control = self._control
        if control is None or self._dead.is_set():
            return
        try:
            control.send(msg)
        except ChannelClosed:
            pass

    def _read(self) -> None:
        control = self._control
        assert control is not None
        try:
            while True:
                msg = control.recv()
                if msg is None:
                    continue
                if msg[0] == "log":
                    self._on_log(msg[1], msg[2], msg[3])
                elif msg[0] == "bye":
                    self._bye.set()
        except ChannelClosed:
            pass
        except Exception:  # noqa: BLE001 - the reader must reap the worker whatever happened
            _log.exception("reading from the worker of %s failed", self.plugin)
        self._reap(2.0)
        control.close()
        self._dead.set()
        if not self._stopping:
            self.exit_description = describe_exit(
                self._proc.returncode if self._proc is not None else None
            )
            self._on_death(self.exit_description)

    def _reap(self, timeout: float | None) -> None:
        proc = self._proc
        if proc is None:
            return
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()

    def stop(self, timeout: float) -> bool:
        """Ask the worker to finalise its threads and exit; SIGKILL it after ``timeout``.

        Returns:
            True if it exited on its own, False if it had to be killed (or was dead).
        """
        with self._lock:
            if self._stopping:
                self._dead.wait(timeout + 1.0)
                return False
            self._stopping = True
        proc = self._proc
        if proc is None:
            return False
        clean = False
        if not self._dead.is_set():
            self.send(("exit", max(0.1, timeout / 2)))
            try:
                proc.wait(timeout)
                clean = self._bye.is_set()
            except subprocess.TimeoutExpired:
                _log.warning(
                    "worker of plugin %s (pid %d) did not exit within %g s; killing it",
                    self.plugin,
                    proc.pid,
                    timeout,
                )
        self.kill()
        return clean

    def kill(self) -> None:
        """SIGKILL the worker (if still running), reap it and close the channels."""
        self._stopping = True
        proc = self._proc
        if proc is not None and proc.returncode is None:
            try:
                proc.kill()
            except OSError:
                pass
            proc.wait()
        if self._control is not None:
            self._control.close()
        reader = self._reader
        if reader is not None and reader is not threading.current_thread():
            reader.join(5.0)
        self._dead.set()

    def wait_dead(self, timeout: float) -> bool:
        """Wait until the worker's death was noticed; True if it was."""
        return self._dead.wait(timeout)

    def resources(self) -> WorkerResources | None:
        """CPU time and resident memory of the worker now (None if it is gone)."""
        pid = self.pid
        if pid is None or self._dead.is_set():
            return None
        return read_resources(pid)

"""``UnixControlServer``: the control endpoint of a running instance on a Unix socket.

One accept thread and one thread per connection (at most :data:`MAX_CONNECTIONS` at once);
each connection reads request lines and answers them through :class:`ControlHandlers`, or
streams events for a streaming operation until the client closes it. All threads wake up
every :data:`POLL_INTERVAL` seconds to notice ``stop()``, which joins them all and removes the
socket file. The socket is created with mode 0600 in a directory of mode 0700.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import logging
import os
import socket
import threading
import time
from pathlib import Path

from fawkes._service import Service
from fawkes.control.handlers import ControlHandlers
from fawkes.control.protocol import (
    BAD_REQUEST,
    MAX_REQUEST_BYTES,
    LineReader,
    encode,
    error_response,
    parse_request,
)
from fawkes.control.streams import Stream, StreamEnd
from fawkes.errors import NetworkError

__all__ = ["MAX_CONNECTIONS", "POLL_INTERVAL", "UnixControlServer"]

_log = logging.getLogger("fawkes.control")

#: Most connections served at once; more are answered with an error and closed.
MAX_CONNECTIONS = 32
#: How often (seconds) the server's threads look at the stop flag.
POLL_INTERVAL = 0.1
#: How long (seconds) ``stop()`` waits for each thread.
JOIN_TIMEOUT = 10.0
#: How long (seconds) ``stop()`` lets a connection finish on its own before cutting it off.
GRACE_TIMEOUT = 1.0
#: How long (seconds) a reply may take to be written before the client counts as gone.
SEND_TIMEOUT = 10.0
#: How long (seconds) probing a socket file for a live server, or telling a client that
#: the server is busy, may take: a local peer answers in microseconds, a dead one never.
_LOCAL_TIMEOUT = 1.0


def _socket_answers(path: Path) -> bool:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(_LOCAL_TIMEOUT)
    try:
        s.connect(str(path))
    except OSError:
        return False
    finally:
        s.close()
    return True


class UnixControlServer:
    """Serves :class:`ControlHandlers` on the Unix socket ``path``.

    Args:
        handlers: Answers the requests.
        path: The socket file (its directory must exist).
    """

    def __init__(self, handlers: ControlHandlers, path: Path) -> None:
        self.handlers = handlers
        self.path = Path(path)
        self._sock: socket.socket | None = None
        self._stop = threading.Event()
        self._thread: Service | None = None
        self._conns: dict[Service, socket.socket] = {}
        self._lock = threading.Lock()

    # ------------------------------------------------------------------ life cycle

    def bind(self) -> None:
        """Create the socket file (before ``start()``; ``start()`` binds if needed).

        A socket file left by an instance that died is replaced.

        Raises:
            NetworkError: If an instance already answers on the path, or binding fails.
        """
        if self._sock is not None:
            return
        if self.path.exists() or self.path.is_symlink():
            if _socket_answers(self.path):
                raise NetworkError(
                    f"an instance already listens on {self.path} (choose another --name)"
                )
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        old = os.umask(0o177)
        try:
            sock.bind(str(self.path))
        except OSError as e:
            sock.close()
            raise NetworkError(f"cannot listen on {self.path}: {e.strerror}") from e
        finally:
            os.umask(old)
        os.chmod(self.path, 0o600)
        sock.listen(16)
        sock.settimeout(POLL_INTERVAL)
        self._sock = sock

    def start(self) -> None:
        """Listen and serve in a background thread (returns at once)."""
        if self._thread is not None:
            return
        self.bind()
        self._stop.clear()
        self._thread = Service("fawkes-control", self._accept_loop, join_timeout=JOIN_TIMEOUT)
        self._thread.start()

    def stop(self) -> None:
        """Stop serving: close every connection, join every thread, remove the socket file.

        Idempotent.
        """
        self._stop.set()
        t, self._thread = self._thread, None
        if t is not None:
            t.join()
        with self._lock:
            conns = list(self._conns.items())
        # Connections notice the flag within POLL_INTERVAL and end their streams politely;
        # one still busy after that (a long request, a client not reading) is cut off.
        grace_end = time.monotonic() + GRACE_TIMEOUT
        for thread, _conn in conns:
            thread.join(max(0.0, grace_end - time.monotonic()), warn=False)
        for thread, conn in conns:
            if thread.is_alive():
                with contextlib.suppress(OSError):
                    conn.shutdown(socket.SHUT_RDWR)
        for thread, _conn in conns:
            thread.join()
        sock, self._sock = self._sock, None
        if sock is not None:
            sock.close()
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()

    def __enter__(self) -> UnixControlServer:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def is_running(self) -> bool:
        """True while the accept thread runs."""
        t = self._thread
        return t is not None and t.is_alive()

    def connections(self) -> int:
        """Number of open client connections."""
        with self._lock:
            return len(self._conns)

    # ------------------------------------------------------------------ serving

    def _accept_loop(self) -> None:
        sock = self._sock
        assert sock is not None
        n = 0
        while not self._stop.is_set():
            try:
                conn, _addr = sock.accept()
            except TimeoutError:
                continue
            except OSError as e:
                if self._stop.is_set():
                    break
                if e.errno in (errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM):
                    _log.error("control socket: %s", e.strerror)
                    self._stop.wait(POLL_INTERVAL)
                    continue
                _log.error("control socket failed: %s", e)
                break
            n += 1
            with self._lock:
                busy = len(self._conns) >= MAX_CONNECTIONS
            if busy:
                self._refuse(conn)
                continue
            t = Service(
                f"fawkes-control-{n}",
                functools.partial(self._serve, conn),
                join_timeout=JOIN_TIMEOUT,
            )
            with self._lock:
                self._conns[t] = conn
            t.start()

    @staticmethod
    def _refuse(conn: socket.socket) -> None:
        with contextlib.suppress(OSError):
            conn.settimeout(_LOCAL_TIMEOUT)
            conn.sendall(
                encode(error_response("Busy", f"too many connections (at most {MAX_CONNECTIONS})"))
            )
        conn.close()

    def _send(self, conn: socket.socket, obj: dict[str, object]) -> None:
        conn.settimeout(SEND_TIMEOUT)
        try:
            conn.sendall(encode(obj))
        finally:
            conn.settimeout(POLL_INTERVAL)

    def _serve(self, conn: socket.socket) -> None:
        try:
            conn.settimeout(POLL_INTERVAL)
            reader = LineReader(conn, MAX_REQUEST_BYTES)
            while not self._stop.is_set():
                try:
                    line = reader.readline()
                except TimeoutError:
                    continue
                except ValueError as e:  # too long: answer, then drop the connection
                    self._send(conn, error_response(BAD_REQUEST, f"request {e}"))
                    break
                if line is None:
                    break
                if not line.strip():
                    continue
                if not self._answer(conn, line):
                    break
        except OSError:
            pass  # the client went away
        except Exception:  # noqa: BLE001 - connection boundary: logged, the server goes on
            _log.exception("control connection failed")
        finally:
            with contextlib.suppress(OSError):
                conn.close()
            with self._lock:
                for service in [s for s, c in self._conns.items() if c is conn]:
                    del self._conns[service]

    def _answer(self, conn: socket.socket, line: bytes) -> bool:
        """Answer one request line; False if the connection is to be closed."""
        try:
            req = parse_request(line)
        except ValueError as e:
            self._send(conn, error_response(BAD_REQUEST, str(e)))
            return True
        if not self.handlers.is_stream({"op": req.op}):
            self._send(conn, self.handlers.handle({"op": req.op, "args": req.args, "id": req.id}))
            return True
        response, stream = self.handlers.open_stream({"op": req.op, "args": req.args, "id": req.id})
        self._send(conn, response)
        if stream is None:
            return True
        try:
            self._pump(conn, stream)
        finally:
            stream.close()
        return False

    def _pump(self, conn: socket.socket, stream: Stream) -> None:
        """Send a stream's events until it ends, the client closes, or the server stops."""
        while not self._stop.is_set():
            event = stream.next_event(POLL_INTERVAL)
            if isinstance(event, StreamEnd):
                self._send(conn, {"end": True, "reason": event.reason})
                return
            if event is not None:
                self._send(conn, {"event": event})
            elif self._client_closed(conn):
                return
        with contextlib.suppress(OSError):
            self._send(conn, {"end": True, "reason": "the instance is stopping"})

    @staticmethod
    def _client_closed(conn: socket.socket) -> bool:
        """True if the client closed its end (anything it sends during a stream is ignored)."""
        try:
            conn.setblocking(False)
            try:
                data = conn.recv(4096)
            finally:
                conn.settimeout(POLL_INTERVAL)
        except (BlockingIOError, InterruptedError):
            return False
        except OSError:
            return True
        return not data

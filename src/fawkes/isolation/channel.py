"""``Channel``: length-prefixed pickled messages over one Unix stream socket.

The main process and a worker process talk over sockets made by ``socket.socketpair()``
(an anonymous, same-user channel no other process can connect to), so pickle is safe here:
only the two processes that created the pair can write to it. One channel carries the
control conversation (load, configuration changes, log records, exit); each worker thread has
a channel of its own for its life cycle and its wake-ups, so two threads of one hook never
wait for each other's messages.

A frame is a 4-byte big-endian length and the pickled message (a tuple whose first item names
the kind). File descriptors travel beside a frame (``SCM_RIGHTS``, :meth:`send_fd`).
"""

from __future__ import annotations

import os
import pickle
import select
import socket
import struct
import threading
import time
from collections import deque
from typing import Any

__all__ = ["Channel", "ChannelClosed"]

_HEADER = struct.Struct("!I")
#: The largest frame accepted (a configuration snapshot is the biggest message).
MAX_FRAME = 64 * 1024 * 1024


class ChannelClosed(ConnectionError):
    """The other end closed the channel (its process exited or closed it)."""


class Channel:
    """One end of a framed message channel.

    Sending is safe from several threads (one lock); receiving is meant for one thread at a
    time (the owner of this end).

    Args:
        sock: A connected ``AF_UNIX`` stream socket; the channel owns it from now on.
        fds: Accept file descriptors sent beside frames (:meth:`recv_fd`); a channel that
            never carries any reads a little faster without.
    """

    def __init__(self, sock: socket.socket, fds: bool = False) -> None:
        self.sock = sock
        sock.setblocking(True)
        self._send_lock = threading.Lock()
        self._buf = bytearray()
        self._closed = False
        self._with_fds = fds
        self._fds: deque[int] = deque()
        self._os_timeout: float | None = None  # SO_RCVTIMEO of the socket (set_wait_timeout)

    def set_wait_timeout(self, seconds: float) -> None:
        """Make ``recv(seconds)`` one system call per wait instead of ``select`` + ``recv``.

        The socket itself times out a receive after ``seconds`` (``SO_RCVTIMEO``); other
        timeouts still wait with ``select``. For the proxy of a hooked thread, which waits
        for every loop's answer with the same timeout.
        """
        usec = max(1, round(seconds * 1e6))
        self.sock.setsockopt(
            socket.SOL_SOCKET, socket.SO_RCVTIMEO, struct.pack("ll", *divmod(usec, 1_000_000))
        )
        self._os_timeout = seconds

    def fileno(self) -> int:
        """The socket's file descriptor (for ``select``)."""
        return self.sock.fileno()

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._closed

    def send(self, msg: tuple[Any, ...]) -> None:
        """Send one message.

        Raises:
            ChannelClosed: If the other end is gone.
        """
        data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
        frame = _HEADER.pack(len(data)) + data
        try:
            with self._send_lock:
                self.sock.sendall(frame)
        except OSError as e:
            raise ChannelClosed(f"channel closed while sending ({e})") from e

    def send_fd(self, msg: tuple[Any, ...], fd: int) -> None:
        """Send one message with a file descriptor beside it (the receiver: :meth:`take_fd`)."""
        self.send_fds(msg, [fd])

    def send_fds(self, msg: tuple[Any, ...], fds: list[int]) -> None:
        """Send one message with file descriptors beside it (the receiver: :meth:`take_fd`).

        Raises:
            ChannelClosed: If the other end is gone.
        """
        data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
        frame = _HEADER.pack(len(data)) + data
        try:
            with self._send_lock:
                socket.send_fds(self.sock, [frame], fds)
        except OSError as e:
            raise ChannelClosed(f"channel closed while sending ({e})") from e

    def take_fd(self) -> int:
        """The oldest file descriptor that arrived beside a frame (see :meth:`send_fd`).

        Raises:
            ChannelClosed: If none arrived.
        """
        if not self._fds:
            raise ChannelClosed("expected a file descriptor beside the message, got none")
        return self._fds.popleft()

    def _frame(self) -> tuple[Any, ...] | None:
        buf = self._buf
        if len(buf) < 4:
            return None
        (size,) = _HEADER.unpack_from(buf)
        if size > MAX_FRAME:
            raise ChannelClosed(f"frame of {size} bytes is larger than {MAX_FRAME}")
        if len(buf) < 4 + size:
            return None
        msg = pickle.loads(bytes(buf[4 : 4 + size]))
        del buf[: 4 + size]
        if not isinstance(msg, tuple) or not msg:
            raise ChannelClosed(f"malformed message {msg!r}")
        return msg

    def recv(self, timeout: float | None = None) -> tuple[Any, ...] | None:
        """Receive one message; None if ``timeout`` seconds passed without one.

        Raises:
            ChannelClosed: If the other end closed the channel.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            msg = self._frame()
            if msg is not None:
                return msg
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                if timeout != self._os_timeout:
                    try:
                        ready, _, _ = select.select([self.sock], [], [], left)
                    except (OSError, ValueError) as e:
                        raise ChannelClosed(f"channel closed ({e})") from e
                    if not ready:
                        return None
            try:
                if self._with_fds:
                    chunk, fds, _flags, _addr = socket.recv_fds(self.sock, 65536, 4)
                    self._fds.extend(fds)
                else:
                    chunk = self.sock.recv(65536)
            except BlockingIOError:
                continue  # the socket's own timeout (set_wait_timeout): the deadline decides
            except OSError as e:
                raise ChannelClosed(f"channel closed while receiving ({e})") from e
            if not chunk:
                raise ChannelClosed("the other end closed the channel")
            self._buf += chunk

    def close(self) -> None:
        """Close this end (idempotent); the other end's ``recv`` then raises ChannelClosed."""
        if self._closed:
            return
        self._closed = True
        while self._fds:
            os.close(self._fds.popleft())
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self.sock.close()

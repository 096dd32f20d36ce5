"""A scripted stand-in for the recorded C++ Fawkes: it plays the server side of a recording.

Walking the recorded frames in order, it accepts a connection at the first frame of each
recorded connection, reads each client frame from its connection and checks it against the
recording, and sends each recorded server frame verbatim. Client frames may legitimately
differ in some fields (time stamps the fawkes-py client sets itself, hashes of interface
classes made for the test): ``checks`` names a comparison per frame index, with its reason;
by default a client frame must equal the recorded one byte for byte.
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable

from fawkes.netcomm import Frame, FrameDecoder, encode_frame

from ._recordings import RecFrame

#: Compares a recorded client frame (payload) with the one received; raises AssertionError.
Check = Callable[[bytes, bytes], None]


def same_except(start: int, stop: int) -> Check:
    """A check: payloads of equal length, equal except the bytes ``start:stop``."""

    def check(recorded: bytes, got: bytes) -> None:
        assert len(recorded) == len(got)
        assert recorded[:start] == got[:start] and recorded[stop:] == got[stop:]

    return check


class ScriptServer:
    """Plays the server side of ``frames`` on 127.0.0.1 in a thread of its own."""

    def __init__(
        self,
        frames: tuple[RecFrame, ...],
        checks: dict[int, Check] | None = None,
        unanswered: dict[int, list[tuple[int, int]]] | None = None,
    ) -> None:
        # Client frames (cid, msgid) a connection sends first that the recording lacks and
        # the script leaves unanswered (the dialect probe of FawkesRemoteBlackBoard "auto").
        self.unanswered = unanswered or {}
        self.frames = frames
        self.checks = checks or {}
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.listener.settimeout(10)
        self.port = self.listener.getsockname()[1]
        self.conns: dict[int, socket.socket] = {}
        self.decoders: dict[int, FrameDecoder] = {}
        self.inbox: dict[int, list[Frame]] = {}
        self.error: BaseException | None = None
        self.position = -1
        self.finished = threading.Event()
        self._thread = threading.Thread(target=self._run, name="script-server", daemon=True)
        self._thread.start()

    def _conn(self, rec: RecFrame) -> socket.socket:
        s = self.conns.get(rec.conn)
        if s is None:
            s, _addr = self.listener.accept()
            s.settimeout(10)
            self.conns[rec.conn] = s
            self.decoders[rec.conn] = FrameDecoder()
            self.inbox[rec.conn] = []
            for kind in self.unanswered.get(rec.conn, []):
                got = self._read(rec)
                assert (got.cid, got.msgid) == kind, f"expected {kind} first, got {got}"
        return s

    def _read(self, rec: RecFrame) -> Frame:
        s = self._conn(rec)
        box = self.inbox[rec.conn]
        while not box:
            data = s.recv(1 << 20)
            assert data, f"[{rec.index}] client closed connection {rec.conn}"
            box.extend(self.decoders[rec.conn].feed(data))
        return box.pop(0)

    def _run(self) -> None:
        try:
            for rec in self.frames:
                self.position = rec.index
                if rec.dir == "s2c":
                    self._conn(rec).sendall(encode_frame(rec.cid, rec.msgid, rec.payload))
                    continue
                got = self._read(rec)
                where = f"[{rec.index}] {rec.note}"
                assert (got.cid, got.msgid) == (rec.cid, rec.msgid), f"{where}: got {got}"
                check = self.checks.get(rec.index)
                if check is None:
                    assert got.payload == rec.payload, f"{where}: payload differs"
                else:
                    check(rec.payload, got.payload)
        except BaseException as e:
            self.error = e
        finally:
            self.finished.set()

    def join(self, timeout: float = 10.0) -> None:
        """Wait for the script to end; re-raise what went wrong in it."""
        self.finished.wait(timeout)
        if self.error is not None:
            raise AssertionError(
                f"script stopped at [{self.position}]: {self.error}"
            ) from self.error
        assert self.finished.is_set(), f"script still waiting at [{self.position}]"

    def close(self) -> None:
        for s in self.conns.values():
            s.close()
        self.listener.close()
        self._thread.join(15)

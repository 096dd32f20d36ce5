"""``UnixControlClient``: talk to a running instance through its control socket.

``call(op, **args)`` sends one request and returns the result, raising
:class:`~fawkes.errors.ControlError` with the instance's message if it failed there, and
:class:`~fawkes.errors.NetworkError` if the instance cannot be reached. ``stream(op, **args)``
yields the events of a streaming operation. :func:`find_instance` picks the socket of an
instance by name, or the only running one.
"""

from __future__ import annotations

import contextlib
import json
import socket
from collections.abc import Iterator
from pathlib import Path

from fawkes._names import check_instance_name
from fawkes.control.paths import runtime_dir, socket_path, socket_paths
from fawkes.control.protocol import MAX_RESPONSE_BYTES, LineReader, encode, result_of
from fawkes.errors import ControlError, NetworkError

__all__ = ["DEFAULT_TIMEOUT", "UnixControlClient", "find_instance", "running_instances"]

#: Seconds to wait for a response (plugin loads can take a while).
DEFAULT_TIMEOUT = 30.0


class UnixControlClient:
    """A client of one instance's control socket (one connection per request).

    Args:
        path: The socket file.
        timeout: Seconds to wait for connecting and for each response line.
    """

    def __init__(self, path: Path, timeout: float = DEFAULT_TIMEOUT) -> None:
        self.path = Path(path)
        self.timeout = timeout

    def _connect(self, timeout: float | None = None) -> socket.socket:
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.settimeout(self.timeout if timeout is None else timeout)
        try:
            s.connect(str(self.path))
        except FileNotFoundError:
            s.close()
            raise NetworkError(f"no fawkes instance is listening on {self.path}") from None
        except ConnectionRefusedError:
            s.close()
            raise NetworkError(
                f"no fawkes instance is listening on {self.path} (stale socket)"
            ) from None
        except OSError as e:
            s.close()
            raise NetworkError(f"cannot connect to {self.path}: {e.strerror or e}") from e
        return s

    @staticmethod
    def _read(reader: LineReader, what: str) -> dict[str, object]:
        try:
            line = reader.readline()
        except TimeoutError:
            raise NetworkError(f"the instance did not answer {what} in time") from None
        except ValueError as e:
            raise NetworkError(f"the instance sent a response {e}") from None
        except OSError as e:
            raise NetworkError(f"connection to the instance failed: {e.strerror or e}") from e
        if line is None:
            raise NetworkError(f"the instance closed the connection during {what}")
        try:
            obj = json.loads(line)
        except (UnicodeDecodeError, json.JSONDecodeError):
            raise NetworkError(f"the instance sent malformed JSON for {what}") from None
        if not isinstance(obj, dict):
            raise NetworkError(f"the instance sent a non-object response for {what}")
        return obj

    def call(self, op: str, **args: object) -> object:
        """Run one operation and return its result.

        Raises:
            ControlError: If the operation failed in the instance (its message).
            NetworkError: If the instance cannot be reached or answers garbage.
        """
        s = self._connect()
        try:
            try:
                s.sendall(encode({"op": op, "args": args}))
            except OSError as e:
                raise NetworkError(f"sending to the instance failed: {e.strerror or e}") from e
            return result_of(self._read(LineReader(s, MAX_RESPONSE_BYTES), repr(op)))
        finally:
            s.close()

    def stream(self, op: str, **args: object) -> Iterator[dict[str, object]]:
        """Open a streaming operation; yields ``{"result": ...}`` first, then each event.

        Events come as ``{"event": ...}``; the generator returns after ``{"end": true,
        "reason": ...}`` (which it yields too). Closing the generator closes the connection,
        which ends the stream in the instance. Waits for events without a time limit.

        Raises:
            ControlError: If the instance refused the operation.
            NetworkError: If the connection fails.
        """
        s = self._connect()
        try:
            try:
                s.sendall(encode({"op": op, "args": args}))
            except OSError as e:
                raise NetworkError(f"sending to the instance failed: {e.strerror or e}") from e
            reader = LineReader(s, MAX_RESPONSE_BYTES)
            first = result_of(self._read(reader, repr(op)))
            yield {"result": first}
            s.settimeout(1.0)
            while True:
                try:
                    line = reader.readline()
                except TimeoutError:
                    continue
                except ValueError as e:
                    raise NetworkError(f"the instance sent an event {e}") from None
                except OSError as e:
                    raise NetworkError(f"connection to the instance failed: {e}") from e
                if line is None:
                    yield {"end": True, "reason": "the instance closed the connection"}
                    return
                try:
                    obj = json.loads(line)
                except (UnicodeDecodeError, json.JSONDecodeError):
                    raise NetworkError("the instance sent malformed JSON") from None
                if not isinstance(obj, dict):
                    raise NetworkError("the instance sent a non-object event")
                yield obj
                if obj.get("end"):
                    return
        finally:
            with contextlib.suppress(OSError):
                s.close()

    def ping(self, timeout: float = 2.0) -> dict[str, object] | None:
        """The ``ping`` result, or None if the instance does not answer within ``timeout``."""
        client = UnixControlClient(self.path, timeout)
        try:
            result = client.call("ping")
        except (NetworkError, ControlError):
            return None
        return result if isinstance(result, dict) else None


def running_instances(directory: Path | None = None) -> dict[str, Path]:
    """The instances whose control socket answers, by name (sorted)."""
    return {
        name: path
        for name, path in socket_paths(directory).items()
        if UnixControlClient(path).ping(timeout=2.0) is not None
    }


def find_instance(name: str | None = None, directory: Path | None = None) -> Path:
    """The control socket of instance ``name``, or of the only running instance.

    Raises:
        NetworkError: If that instance is not running, none runs, or several run and no
            name was given (the message lists them).
        ValueError: For an invalid instance name.
    """
    d = directory if directory is not None else runtime_dir()
    if name is not None:
        check_instance_name(name)
        path = socket_path(name, d)
        if UnixControlClient(path).ping(timeout=2.0) is None:
            others = ", ".join(running_instances(d)) or "none"
            raise NetworkError(
                f"no fawkes instance named {name!r} is running (running: {others}; "
                f"looked for {path})"
            )
        return path
    found = running_instances(d)
    if not found:
        raise NetworkError(
            f"no fawkes instance is running (start one with 'fawkes run'; looked in {d})"
        )
    if len(found) > 1:
        raise NetworkError(
            f"several fawkes instances are running ({', '.join(found)}); choose one with --name"
        )
    return next(iter(found.values()))

"""What the tools that talk to a running instance share: options, connecting, formatting.

Every such tool takes ``--name NAME`` (the instance; default: the only running one) and
``-r/--remote HOST[:PORT][/INSTANCE]`` (an instance on another machine, through the network
layer; ``fawkes://HOST[:PORT]``: a C++ Fawkes or ``fawkesnet``, through the Fawkes protocol),
and most take ``--json``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from collections.abc import Generator
from typing import Any

from fawkes.errors import ControlError, NetworkError

__all__ = [
    "add_instance_options",
    "add_json_option",
    "call",
    "client",
    "format_time",
    "format_value",
    "print_json_line",
    "stream",
]


def add_instance_options(p: argparse.ArgumentParser) -> None:
    """Add ``--name`` (``args.instance``) and ``-r/--remote``."""
    p.add_argument(
        "--name",
        dest="instance",
        metavar="NAME",
        help="the instance to talk to (default: the only running one)",
    )
    p.add_argument(
        "-r",
        "--remote",
        metavar="HOST[:PORT][/NAME]",
        help="talk to an instance over the network (a host, host:port, Zenoh endpoint, "
        "local/NAME for the owner-only local socket of an instance here, or "
        "fawkes://HOST[:PORT] for a C++ Fawkes over the Fawkes protocol)",
    )


def add_json_option(p: argparse.ArgumentParser) -> None:
    """Add ``--json``."""
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def client(args: argparse.Namespace, timeout: float | None = None) -> Any:
    """A control client for the instance the arguments choose (close it when done).

    Local instances are reached through their Unix socket; ``-r HOST[:PORT][/INSTANCE]`` (or
    a Zenoh endpoint) through the network layer.

    Raises:
        NetworkError: If the instance is not running or not reachable, or ``-r`` is given and
            the network layer is not installed.
        ControlError: For an invalid instance name or ``-r`` spec.
    """
    from fawkes.control.client import DEFAULT_TIMEOUT, UnixControlClient, find_instance

    t = DEFAULT_TIMEOUT if timeout is None else timeout
    instance = getattr(args, "instance", None)
    remote = getattr(args, "remote", None)
    if remote and remote.startswith("fawkes://"):
        from fawkes.netcomm.control import FawkesProtocolControlClient, parse_fawkes_url

        try:
            host, port = parse_fawkes_url(remote)
        except ValueError as e:
            raise ControlError(str(e), kind="BadRequest") from None
        return FawkesProtocolControlClient(host, port, t)
    if remote:
        try:
            from fawkes.net.control import ZenohControlClient, parse_remote
        except ImportError as e:
            raise NetworkError(
                f"-r needs the network layer: pip install 'fawkes-py[net]' ({e})"
            ) from None
        try:
            endpoint, name = parse_remote(remote, instance)
        except ValueError as e:
            raise ControlError(str(e), kind="BadRequest") from None
        return ZenohControlClient(endpoint, name, t)
    try:
        path = find_instance(instance)
    except ValueError as e:
        raise ControlError(str(e), kind="BadRequest") from None
    return UnixControlClient(path, t)


def _close(c: object) -> None:
    close = getattr(c, "close", None)
    if close is not None:
        close()


def call(args: argparse.Namespace, op: str, **kw: object) -> Any:
    """Run one operation on the chosen instance and return its result (see :func:`client`).

    Raises:
        ControlError: If it failed in the instance (its message).
        NetworkError: If the instance cannot be reached.
    """
    c = client(args)
    try:
        return c.call(op, **kw)
    finally:
        _close(c)


def stream(
    args: argparse.Namespace, op: str, **kw: object
) -> Generator[dict[str, Any], None, None]:
    """The items of a streaming operation (``{"result"}``, ``{"event"}``..., ``{"end"}``).

    Connecting happens at the first ``next()``; closing the generator disconnects.
    """
    c = client(args)
    try:
        events = c.stream(op, **kw)
        try:
            yield from events
        finally:
            events.close()
    finally:
        _close(c)


def format_time(seconds: float | None) -> str:
    """A timestamp as local ``YYYY-MM-DD HH:MM:SS.ffffff``; ``-`` for zero (never written)."""
    if not seconds:
        return "-"
    try:
        return datetime.datetime.fromtimestamp(seconds).strftime("%Y-%m-%d %H:%M:%S.%f")
    except (OverflowError, OSError, ValueError):
        return f"{seconds:.6f}"


def format_value(value: object) -> str:
    """A field or config value for a table: strings quoted, lists as ``[a, b]``."""
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def print_json_line(obj: object) -> None:
    """Print ``obj`` as one line of JSON and flush (for streams)."""
    print(json.dumps(obj, ensure_ascii=False), flush=True)
    sys.stdout.flush()

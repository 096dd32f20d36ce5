"""What the tools that talk to a running instance share: options, connecting, formatting.

Every such tool takes ``--name NAME`` (the instance; default: the only running one) and
``-r/--remote HOST[:PORT]`` (reserved for remote instances over the network, which is not
available yet), and most take ``--json``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from typing import Any

from fawkes.errors import ControlError, NetworkError

__all__ = [
    "add_instance_options",
    "add_json_option",
    "client",
    "format_time",
    "format_value",
    "print_json_line",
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
        metavar="HOST[:PORT]",
        help="talk to a remote instance (not available yet)",
    )


def add_json_option(p: argparse.ArgumentParser) -> None:
    """Add ``--json``."""
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def client(args: argparse.Namespace, timeout: float | None = None) -> Any:
    """A control client for the instance the arguments choose.

    Raises:
        NetworkError: For ``-r`` (not available yet), or if the instance is not running.
        ControlError: For an invalid instance name.
    """
    from fawkes.control.client import DEFAULT_TIMEOUT, UnixControlClient, find_instance

    remote = getattr(args, "remote", None)
    if remote:
        raise NetworkError(
            f"remote not available yet (-r {remote}): the network layer is not built; "
            "run the tool on the robot, or use --name for a local instance"
        )
    try:
        path = find_instance(getattr(args, "instance", None))
    except ValueError as e:
        raise ControlError(str(e), kind="BadRequest") from None
    return UnixControlClient(path, DEFAULT_TIMEOUT if timeout is None else timeout)


def format_time(seconds: float | None) -> str:
    """A timestamp as local ``YYYY-MM-DD HH:MM:SS.ffffff``; ``-`` for zero (never written)."""
    if not seconds:
        return "-"
    try:
        return datetime.datetime.fromtimestamp(seconds).strftime("%Y-%m-%d %H:%M:%S.%f")
    except (OverflowError, OSError, ValueError):
        return f"{seconds:.6f}"


def format_value(value: Any) -> str:
    """A field or config value for a table: strings quoted, lists as ``[a, b]``."""
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def print_json_line(obj: Any) -> None:
    """Print ``obj`` as one line of JSON and flush (for streams)."""
    print(json.dumps(obj, ensure_ascii=False), flush=True)
    sys.stdout.flush()

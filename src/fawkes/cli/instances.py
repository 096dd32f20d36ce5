"""``fawkes instances``: the fawkes instances that are up, here or behind a network endpoint.

``fawkes instances [-r HOST[:PORT]] [--json]``: without ``-r`` the instances of this machine
(their control sockets answer); with ``-r`` those whose network hub is reachable through that
endpoint (their liveliness token ``fawkes/<name>/alive`` is seen there, SPEC §15); with
``-r local`` those whose owner-only local Zenoh socket answers.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from fawkes.cli._common import console, print_json
from fawkes.errors import ControlError, NetworkError

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser"]


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes instances``."""
    p = subparsers.add_parser(
        "instances",
        help="list the fawkes instances that are up",
        description="The instances of this machine, or with -r those reachable through a "
        "network endpoint.",
    )
    p.add_argument(
        "-r",
        "--remote",
        metavar="HOST[:PORT]",
        help="list the instances reachable there over the network (a host, host:port or "
        "Zenoh endpoint)",
    )
    p.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for answers (2)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(handler=_instances)


def _found(args: argparse.Namespace) -> list[dict[str, Any]]:
    if not args.remote:
        from fawkes.control.client import running_instances

        return [{"name": n, "via": str(p)} for n, p in running_instances().items()]
    try:
        from fawkes.net.control import list_instances, local_endpoints, parse_remote
    except ImportError as e:
        raise NetworkError(
            f"-r needs the network layer: pip install 'fawkes-py[net]' ({e})"
        ) from None
    if args.remote.strip() == "local":
        out: list[dict[str, object]] = []
        for sock_name, ep in local_endpoints().items():
            try:
                names = list_instances(ep, max(0.1, args.timeout))
            except NetworkError:
                continue  # the socket of an instance that died
            out.extend({"name": n, "via": ep} for n in names if n == sock_name)
        return out
    try:
        endpoint, name = parse_remote(args.remote)
    except ValueError as e:
        raise ControlError(str(e), kind="BadRequest") from None
    names = list_instances(endpoint, max(0.1, args.timeout))
    return [{"name": n, "via": endpoint} for n in names if name is None or n == name]


def _instances(args: argparse.Namespace) -> int:
    found = _found(args)
    if args.json:
        print_json(found)
        return 0
    out = console()
    if not found:
        where = f"at {args.remote}" if args.remote else "on this machine"
        out.print(f"no fawkes instance is up {where}")
        return 0
    width = max(len(f["name"]) for f in found)
    for f in found:
        out.print(f"{f['name']:<{width}}  {f['via']}")
    return 0

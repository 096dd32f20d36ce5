"""``fawkes webview``: the web view's token of an instance.

``fawkes webview token [--name NAME]`` prints the token the instance's web view expects
(``Authorization: Bearer <token>``, or the *token* field of the page); ``--new`` replaces it
with a fresh one: the running web view uses the new token from its next request on, and the
old one is refused with a ``403`` that says what to do. The token lives in
``$XDG_STATE_HOME/fawkes/webview-NAME.token`` (mode 0600); a token configured in
``/webview/token`` takes precedence over the stored one.

Without ``--name`` the instance is the only running one, else the default instance name of
``fawkes run`` (the host name).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from fawkes.cli._common import fail

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser"]

_PROG = "fawkes webview"


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes webview``."""
    p = subparsers.add_parser(
        "webview",
        help="the web view's token of an instance",
        description="Show or replace the token of an instance's web view.",
    )
    sub = p.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    sub.required = True
    t = sub.add_parser(
        "token",
        help="print the web view's token (--new: replace it)",
        description="Print the token the instance's web view expects; --new replaces it "
        "(the running web view uses the new one at once).",
    )
    t.add_argument(
        "--name",
        dest="instance",
        metavar="NAME",
        help="the instance (default: the only running one, else the host name)",
    )
    t.add_argument("--new", action="store_true", help="replace the token with a fresh one")
    t.set_defaults(handler=_token)


def _instance(args: argparse.Namespace) -> str:
    from fawkes._names import check_instance_name, host_name
    from fawkes.control.client import running_instances

    if args.instance:
        return check_instance_name(args.instance)
    running = running_instances()
    if len(running) > 1:
        raise ValueError(
            f"several fawkes instances are running ({', '.join(running)}); choose one with --name"
        )
    return next(iter(running)) if running else check_instance_name(host_name())


def _token(args: argparse.Namespace) -> int:
    try:
        from fawkes.webview.token import TokenStore, token_path
    except ImportError as e:
        return fail(f"the web view is not installed: pip install 'fawkes-py[web]' ({e})", _PROG)
    try:
        name = _instance(args)
    except ValueError as e:
        return fail(e, _PROG)
    store = TokenStore(token_path(name))
    token = store.rotate() if args.new else store.current()
    print(token)
    if args.new:
        print(
            f"{_PROG}: instance {name}: new token stored in {store.path}; a running web view "
            "uses it from its next request (browsers need it entered at 'token')",
            file=sys.stderr,
        )
    return 0

"""``fawkes log``: the log of a running instance.

- ``fawkes log [-n N] [--level LEVEL] [--json]``: the last ``N`` (50) records of the
  instance's log cache, oldest first, as the console prints them.
- ``fawkes log -f``: then keep printing new records until Ctrl-C (``--count N`` stops after N
  new records). Like every streaming tool it exits with status 0 when it stopped on its own
  (Ctrl-C, ``--count``) and with status 1 and one line saying why when the instance ended the
  stream (it stopped).

``--level`` (``debug``, ``info``, ``warn``, ``error``) shows only records of at least that
level. The instance keeps records in its ``cache`` log target (``/fawkes/logging/targets``);
without one only new records can be followed.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

from fawkes.cli._common import fail
from fawkes.cli._instance import add_instance_options, call, print_json_line, stream

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser"]


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes log``."""
    p = subparsers.add_parser(
        "log",
        help="show (and follow) the log of a running instance",
        description="The recent log records of a running instance; -f follows new ones.",
    )
    p.add_argument("-n", type=int, default=50, metavar="N", help="recent records to show (50)")
    p.add_argument("-f", "--follow", action="store_true", help="keep printing new records")
    p.add_argument(
        "--level",
        default="debug",
        metavar="LEVEL",
        help="only records of at least this level: debug, info, warn, error",
    )
    p.add_argument("--count", type=int, metavar="N", help="with -f: stop after N new records")
    add_instance_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object per record")
    p.set_defaults(handler=_log)


def _printer(as_json: bool) -> Any:
    from fawkes.logging.format import format_record
    from fawkes.logging.record import LogRecord

    colour = hasattr(sys.stdout, "isatty") and sys.stdout.isatty()

    def show(d: dict[str, object]) -> None:
        if as_json:
            print_json_line(d)
            return
        try:
            text = format_record(LogRecord.from_dict(d), colour=colour)
        except ValueError:
            text = str(d)
        print(text, flush=True)

    return show


def _log(args: argparse.Namespace) -> int:
    from fawkes.logging.level import LogLevel

    try:
        level = LogLevel.parse(args.level).name.lower()
    except ValueError as e:
        return fail(e)
    if args.n < 0:
        return fail("-n must not be negative")
    if args.count is not None and args.count < 1:
        return fail("--count must be at least 1")
    show = _printer(args.json)
    if not args.follow:
        result = call(args, "log", n=args.n, level=level)
        for d in result["records"]:
            show(d)
        if not result["cache"]:
            print("(the instance has no cache log target; use -f to follow)", file=sys.stderr)
        return 0
    events = stream(args, "log.follow", n=args.n, level=level)
    seen = 0
    try:
        for item in events:
            if "result" in item:
                for d in item["result"]["records"]:
                    show(d)
            elif "event" in item:
                show(item["event"])
                seen += 1
                if args.count is not None and seen >= args.count:
                    break
            elif item.get("end"):
                # the streaming tools' one rule: ended by the instance → status 1
                return fail(f"following the log ended: {item.get('reason', '')}")
    except KeyboardInterrupt:
        pass
    finally:
        events.close()
    return 0

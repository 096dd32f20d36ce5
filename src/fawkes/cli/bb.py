"""``fawkes bb``: look into the blackboard of a running instance and send messages.

- ``fawkes bb list [TYPE::ID] [--json]``: the interfaces (glob patterns, default ``*::*``)
  with writer, readers and the time of the last write.
- ``fawkes bb show TYPE::ID [--json]``: the current data of one interface.
- ``fawkes bb watch TYPE::ID [--every-write] [--interval S] [--count N] [--precision D]
  [--json]``: print the data whenever it changes, until Ctrl-C (or ``N`` updates); floats
  with the digits of their field's type (float32: ``0.1``), or ``D`` digits after the point.
- ``fawkes bb send TYPE::ID MESSAGE [FIELD=VALUE ...]``: send a message to the writer
  (values parsed by the field's type: ``test_int=5``, ``test_bool=true``, ``enum=ITEM``,
  ``array=1,2,3``; the ``Message`` suffix of the type may be left out).

Each request opens a reader for the interface in the instance and closes it again, except
``send``: messages go through one reader per interface that the instance keeps, so message
ids count up over requests and ``(sender id, message id)`` names each message (the output
says both).
"""

from __future__ import annotations

import argparse
import math
import struct
from typing import TYPE_CHECKING, Any

from rich import box
from rich.table import Table
from rich.text import Text

from fawkes.cli._common import console, fail, print_json
from fawkes.cli._instance import (
    add_instance_options,
    add_json_option,
    call,
    format_time,
    format_value,
    print_json_line,
    stream,
)

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser", "format_number", "parse_assignments"]


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes bb`` and its subcommands."""
    parser = subparsers.add_parser(
        "bb",
        help="list, show and watch interfaces of a running instance; send messages",
        description="The blackboard of a running instance: list, show, watch, send.",
    )
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("list", help="list the interfaces on the blackboard")
    p.add_argument(
        "pattern",
        metavar="TYPE::ID",
        nargs="?",
        default="*::*",
        help="glob patterns for type and id (default: *::*)",
    )
    add_instance_options(p)
    add_json_option(p)
    p.set_defaults(handler=_list)

    p = sub.add_parser("show", help="show the data of an interface")
    p.add_argument("uid", metavar="TYPE::ID", help="the interface, e.g. TestInterface::Example")
    add_instance_options(p)
    add_json_option(p)
    p.set_defaults(handler=_show)

    p = sub.add_parser("watch", help="print the data of an interface whenever it changes")
    p.add_argument("uid", metavar="TYPE::ID", help="the interface")
    p.add_argument("--every-write", action="store_true", help="print every write, not only changes")
    p.add_argument(
        "--interval", type=float, default=0.1, metavar="S", help="seconds between reads (0.1)"
    )
    p.add_argument("--count", type=int, metavar="N", help="stop after N updates")
    p.add_argument(
        "--precision",
        type=int,
        metavar="D",
        help="digits after the point for float/double fields (default: as many as the "
        "field's type holds: float32 values as 0.1, not 0.10000000149011612)",
    )
    add_instance_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object per update")
    p.set_defaults(handler=_watch)

    p = sub.add_parser("send", help="send a message to the writer of an interface")
    p.add_argument("uid", metavar="TYPE::ID", help="the interface")
    p.add_argument("message", metavar="MESSAGE", help="the message type, e.g. SetTestIntMessage")
    p.add_argument(
        "fields",
        metavar="FIELD=VALUE",
        nargs="*",
        default=[],  # with a default argparse does not list the optional fields as required
        help="field values (optional; parsed by the field's type)",
    )
    add_instance_options(p)
    add_json_option(p)
    p.set_defaults(handler=_send)


def _split_pattern(pattern: str) -> tuple[str, str]:
    if "::" in pattern:
        t, i = pattern.split("::", 1)
        return t or "*", i or "*"
    return pattern or "*", "*"


def _list(args: argparse.Namespace) -> int:
    type_pattern, id_pattern = _split_pattern(args.pattern)
    rows: list[dict[str, Any]] = call(args, "bb.list", type=type_pattern, id=id_pattern)
    if args.json:
        print_json(rows)
        return 0
    out = console()
    if not rows:
        out.print("no interfaces" + ("" if args.pattern == "*::*" else f" match {args.pattern}"))
        return 0
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    table.add_column("Interface", no_wrap=True)
    table.add_column("Writer", no_wrap=True)
    table.add_column("Readers", overflow="fold")
    table.add_column("Last write", no_wrap=True)
    table.add_column("Hash", no_wrap=True)
    for r in rows:
        readers = ", ".join(r["readers"]) if r["readers"] else "-"
        table.add_row(
            r["uid"],
            r["writer"] or ("(unnamed)" if r["has_writer"] else "-"),
            readers,
            format_time(r["timestamp"]),
            r["hash"][:8],
        )
    out.print(table)
    return 0


def _fields_table(data: dict[str, Any]) -> Table:
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    table.add_column("Field", no_wrap=True)
    table.add_column("Type", no_wrap=True)
    table.add_column("Value", overflow="fold")
    for f in data["fields"]:
        typ = (
            f["type"]
            if f["length"] == 1 or f["type"] == "string"
            else f"{f['type']}[{f['length']}]"
        )
        table.add_row(f["name"], typ, format_number(f["value"], f["type"]))
    return table


def _print_show(data: dict[str, Any]) -> None:
    out = console()
    out.print(Text(f"{data['uid']}  hash {data['hash']}", style="bold"))
    writer = data["writer"] or ("(unnamed)" if data["has_writer"] else "none")
    readers = ", ".join(data["readers"]) or "none"
    out.print(Text(f"writer: {writer}   readers: {readers}"))
    out.print(Text(f"last write: {format_time(data['timestamp'])}"))
    out.print(_fields_table(data))
    if data["messages"]:
        out.print(Text(f"messages: {', '.join(data['messages'])}"))


def _show(args: argparse.Namespace) -> int:
    data = call(args, "bb.show", uid=args.uid)
    if args.json:
        print_json(data)
        return 0
    _print_show(data)
    return 0


def _float32_text(value: float) -> str:
    """The shortest text that reads back as the same float32 (``0.1``, not ``0.100000001``)."""
    for digits in range(6, 10):
        text = f"{value:.{digits}g}"
        if struct.unpack("<f", struct.pack("<f", float(text)))[0] == value:
            return text
    return repr(value)


def format_number(value: object, type_name: str, precision: int | None = None) -> str:
    """A field value as text fit for its type.

    ``float`` fields hold float32, so their values are shown with the digits a float32 has
    (the shortest text that reads back to the same float32); ``double`` fields as Python
    prints them (the shortest round trip). ``precision`` instead gives every floating-point
    value that many digits after the point. Lists are formatted element by element; other
    values as :func:`~fawkes.cli._instance.format_value` does.
    """
    if isinstance(value, list):
        return "[" + ", ".join(format_number(v, type_name, precision) for v in value) + "]"
    if isinstance(value, float) and type_name in ("float", "double") and math.isfinite(value):
        if precision is not None:
            return f"{value:.{precision}f}"
        if type_name == "float":
            try:
                return _float32_text(value)
            except OverflowError:
                return repr(value)
        return repr(value)
    return format_value(value)


def _watch_line(data: dict[str, Any], precision: int | None = None) -> str:
    values = " ".join(
        f"{f['name']}={format_number(f['value'], f['type'], precision)}" for f in data["fields"]
    )
    writer = "" if data["has_writer"] else "  (no writer)"
    return f"{format_time(data['timestamp'])}  {values}{writer}"


def _watch(args: argparse.Namespace) -> int:
    if args.count is not None and args.count < 1:
        return fail("--count must be at least 1")
    if args.interval <= 0:
        return fail("--interval must be positive")
    if args.precision is not None and not 0 <= args.precision <= 17:
        return fail(f"--precision must be 0..17, got {args.precision}")
    events = stream(
        args, "bb.watch", uid=args.uid, interval=args.interval, every_write=args.every_write
    )
    seen = 0
    try:
        for item in events:
            if "event" in item:
                data = item["event"]
                if args.json:
                    print_json_line(data)
                else:
                    print(_watch_line(data, args.precision), flush=True)
                seen += 1
                if args.count is not None and seen >= args.count:
                    break
            elif item.get("end"):
                return fail(f"watch of {args.uid} ended: {item.get('reason', '')}")
    except KeyboardInterrupt:
        pass
    finally:
        events.close()
    return 0


def parse_assignments(items: list[str]) -> dict[str, str]:
    """``["a=1", "b=x"]`` → ``{"a": "1", "b": "x"}``.

    Raises:
        ValueError: For an item without ``=`` or with an empty field name.
    """
    fields: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"expected FIELD=VALUE, got {item!r}")
        fields[name.strip()] = value
    return fields


def _send(args: argparse.Namespace) -> int:
    try:
        fields = parse_assignments(args.fields)
    except ValueError as e:
        return fail(e)
    result = call(args, "bb.send", uid=args.uid, message=args.message, fields=fields)
    if args.json:
        print_json(result)
        return 0
    sender = result.get("sender", "?")
    sender_id = result.get("sender_id", "")
    print(
        f"sent {result['message']} to {result['uid']} "
        f"(message id {result['msgid']}, sender {sender} {sender_id})"
    )
    return 0

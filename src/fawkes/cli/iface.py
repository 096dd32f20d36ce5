"""``fawkes iface``: look at interface types, check XML definitions, generate Python.

- ``fawkes iface list [--json]``: every known type (registered, from XML paths, standard
  library) with hash, data size and where it comes from.
- ``fawkes iface show TYPE [--json]``: fields (with their offsets in the data block), constants,
  enums and message types of a type; TYPE is a type name or the path of an XML file.
- ``fawkes iface check FILE.xml...``: load each file; ``OK`` with type, hash and size, or one
  line naming file, line and problem (exit status 1).
- ``fawkes iface gen FILE.xml [-o OUT] [--comments C.json]``: the Python source of the
  declarative form of an XML definition.

``--path DIR`` (repeatable) adds a directory of XML files to the registry first, as the config
key ``/fawkes/interfaces/paths`` does for an application.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich import box
from rich.console import Console
from rich.table import Table
from rich.text import Text

from fawkes.cli._common import EXIT_ERROR, console, fail, print_json
from fawkes.errors import InterfaceDefinitionError

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers
    from fawkes.interface.definition import FieldDef
    from fawkes.interface.interface import Interface

__all__ = ["add_parser", "describe"]


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes iface`` and its subcommands."""
    parser = subparsers.add_parser(
        "iface",
        help="list, show and check interface types; generate Python from XML",
        description="Interface types: list, show, check XML definitions, generate Python.",
    )
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("list", help="list every known interface type")
    _path_option(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(handler=_list)

    p = sub.add_parser("show", help="show the fields, enums, constants and messages of a type")
    p.add_argument("type", metavar="TYPE", help="a type name (TestInterface) or an XML file")
    _path_option(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    p.set_defaults(handler=_show)

    p = sub.add_parser("check", help="check interface XML files")
    p.add_argument("files", metavar="FILE.xml", nargs="+", help="the XML files to check")
    p.set_defaults(handler=_check)

    p = sub.add_parser("gen", help="print the Python source for an interface XML file")
    p.add_argument("file", metavar="FILE.xml", help="the XML definition")
    p.add_argument("-o", "--output", metavar="FILE", help="write the source to FILE")
    p.add_argument(
        "--comments",
        metavar="FILE.json",
        help='a JSON object of documentation to use instead of the XML comments: keys "@module", '
        '"@interface", a field, constant, enum or message name, "Enum.ITEM", "FooMessage.field"',
    )
    p.set_defaults(handler=_gen)


def _path_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--path",
        metavar="DIR",
        action="append",
        default=[],
        help="also load the XML interface files of DIR (repeatable)",
    )


def _add_paths(args: argparse.Namespace) -> None:
    from fawkes.interface import registry

    for d in args.path:
        if not Path(d).is_dir():
            raise InterfaceDefinitionError(d, "not a directory")
        registry.add_path(d)


# ---------------------------------------------------------------------------- describe


def origin(cls: type[Interface]) -> str:
    """Where a class comes from: ``fawkes.interfaces``, an XML file, or its module."""
    if cls.__module__.split(".")[:2] == ["fawkes", "interfaces"]:
        return "fawkes.interfaces"
    source = cls.definition().source
    return cls.__module__ if source.startswith("<") else source


def _fields_json(fields: tuple[FieldDef, ...], cls: type[Interface]) -> list[dict[str, object]]:
    from fawkes.interface.layout import compute_layout

    layout, _size = compute_layout(fields, cls.definition().enums)
    return [
        {
            "name": fl.field.name,
            "type": fl.field.type,
            "length": fl.field.length,
            "offset": fl.offset,
            "size": fl.size,
            "comment": fl.field.comment,
        }
        for fl in layout
    ]


def describe(cls: type[Interface]) -> dict[str, Any]:
    """Everything ``fawkes iface show`` tells about a type, as JSON-ready data."""
    d = cls.definition()
    messages = []
    for md in d.messages:
        mcls = getattr(cls, md.name)
        messages.append(
            {
                "name": md.name,
                "data_size": mcls.data_size(),
                "comment": md.comment,
                "fields": _fields_json(md.fields, cls),
            }
        )
    return {
        "type": cls.type_name(),
        "hash": cls.hash_printable(),
        "data_size": cls.data_size(),
        "source": origin(cls),
        "comment": d.comment,
        "fields": _fields_json(d.fields, cls),
        "constants": [
            {"name": c.name, "type": c.type, "value": getattr(cls, c.name), "comment": c.comment}
            for c in d.constants
        ],
        "enums": [
            {
                "name": e.name,
                "comment": e.comment,
                "items": [
                    {"name": i.name, "value": i.value, "comment": i.comment} for i in e.items
                ],
            }
            for e in d.enums
        ],
        "messages": messages,
    }


# ---------------------------------------------------------------------------- commands


def _list(args: argparse.Namespace) -> int:
    from fawkes.interface import registry

    _add_paths(args)
    rows: list[dict[str, Any]] = []
    for name in registry.names():
        cls = registry.get(name)
        rows.append(
            {
                "type": name,
                "hash": cls.hash_printable(),
                "data_size": cls.data_size(),
                "messages": len(cls.message_types()),
                "source": origin(cls),
            }
        )
    if args.json:
        print_json(rows)
        return 0
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    table.add_column("Type", no_wrap=True)
    table.add_column("Hash", no_wrap=True)
    table.add_column("Size", justify="right", no_wrap=True)
    table.add_column("Messages", justify="right", no_wrap=True)
    table.add_column("Source", overflow="fold")
    for r in rows:
        table.add_row(r["type"], r["hash"], str(r["data_size"]), str(r["messages"]), r["source"])
    console().print(table)
    return 0


def _resolve(spec: str) -> type[Interface]:
    from fawkes.interface import load_xml, registry

    if spec.endswith(".xml") or Path(spec).is_file():
        return load_xml(spec)
    return registry.get(spec)


def _fields_table(fields: list[dict[str, Any]]) -> Table:
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    table.add_column("Field", no_wrap=True)
    table.add_column("Type", no_wrap=True)
    table.add_column("Length", justify="right", no_wrap=True)
    table.add_column("Offset", justify="right", no_wrap=True)
    table.add_column("Comment", overflow="fold")
    for f in fields:
        table.add_row(f["name"], f["type"], str(f["length"]), str(f["offset"]), f["comment"])
    return table


def _heading(out: Console, title: str, comment: str = "") -> None:
    out.print()
    out.print(Text(title, style="bold"))
    if comment:
        out.print(Text(comment, style="italic"))


def _show(args: argparse.Namespace) -> int:
    _add_paths(args)
    info = describe(_resolve(args.type))
    if args.json:
        print_json(info)
        return 0
    out = console()
    out.print(Text(f"{info['type']}  hash {info['hash']}  {info['data_size']} bytes", "bold"))
    out.print(Text(f"source: {info['source']}"))
    if info["comment"]:
        out.print(Text(info["comment"], style="italic"))
    _heading(out, "Fields")
    out.print(_fields_table(info["fields"]))
    if info["constants"]:
        _heading(out, "Constants")
        table = Table(box=box.SIMPLE_HEAD, show_edge=False)
        for col in ("Constant", "Type", "Value"):
            table.add_column(col, no_wrap=True)
        table.add_column("Comment", overflow="fold")
        for c in info["constants"]:
            table.add_row(c["name"], c["type"], repr(c["value"]), c["comment"])
        out.print(table)
    for e in info["enums"]:
        _heading(out, f"Enum {e['name']}", e["comment"])
        table = Table(box=box.SIMPLE_HEAD, show_edge=False)
        table.add_column("Item", no_wrap=True)
        table.add_column("Value", justify="right", no_wrap=True)
        table.add_column("Comment", overflow="fold")
        for i in e["items"]:
            table.add_row(i["name"], str(i["value"]), i["comment"])
        out.print(table)
    if not info["messages"]:
        _heading(out, "No message types")
    for m in info["messages"]:
        _heading(out, f"Message {m['name']} ({m['data_size']} bytes)", m["comment"])
        if m["fields"]:
            out.print(_fields_table(m["fields"]))
        else:
            out.print(Text("  (no fields)"))
    return 0


def _check(args: argparse.Namespace) -> int:
    from fawkes.interface import load_xml

    status = 0
    for f in args.files:
        try:
            cls = load_xml(f)
        except InterfaceDefinitionError as e:
            status = fail(e)
            continue
        n = len(cls.message_types())
        print(
            f"OK {f}: {cls.type_name()} hash {cls.hash_printable()} "
            f"data size {cls.data_size()} bytes, {n} message type{'' if n == 1 else 's'}"
        )
    return status


def _gen(args: argparse.Namespace) -> int:
    from fawkes.interface.generator import generate_python
    from fawkes.interface.xml_loader import parse_xml

    path = Path(args.file)
    try:
        raw = path.read_bytes()
    except OSError as e:
        return fail(f"{path}: cannot read file: {e.strerror}")
    comments: dict[str, str] | None = None
    if args.comments:
        comments = _read_comments(args.comments)
        if comments is None:
            return EXIT_ERROR
    defn = parse_xml(raw, str(path))
    try:
        source = generate_python(defn, comments)
    except ValueError as e:  # unknown keys in the comments
        return fail(f"{args.comments}: {e}")
    if args.output:
        Path(args.output).write_text(source, encoding="utf-8")
        print(f"wrote {args.output}: {defn.type_name}")
    else:
        print(source, end="")
    return 0


def _read_comments(name: str) -> dict[str, str] | None:
    try:
        data = json.loads(Path(name).read_text(encoding="utf-8"))
    except OSError as e:
        fail(f"{name}: cannot read file: {e.strerror}")
        return None
    except json.JSONDecodeError as e:
        fail(f"{name}:{e.lineno}: not valid JSON: {e.msg}")
        return None
    if not isinstance(data, dict) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in data.items()
    ):
        fail(f"{name}: expected a JSON object of strings")
        return None
    return data

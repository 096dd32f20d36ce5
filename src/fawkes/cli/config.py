"""``fawkes config``: read and change the configuration of a running instance (or a database).

- ``fawkes config get PATH [--json]``: a value with its type and layer (default or host).
- ``fawkes config set PATH VALUE [--type TYPE]``: store a host value. VALUE is read with the
  YAML rules (``5`` uint, ``-5`` int, ``1.5`` float, ``true`` bool, ``abc`` or ``'5'`` string,
  ``[1, 2]`` a list). A path that has a value keeps its type: ``5`` where a string is stored
  is an error naming both types; ``--type`` sets the type explicitly (``--type string``
  takes VALUE verbatim).
- ``fawkes config erase PATH``: remove the host value (the default shows again).
- ``fawkes config list [PREFIX] [--changed] [--json]``: every value below a prefix; with
  ``--changed`` only the host values that differ from the defaults, next to the default.
- ``fawkes config reset PATH | --all``: erase the host value at PATH and every host value
  below it (``--all``: every host value), so the defaults show again.
- ``fawkes config watch [PREFIX] [--count N] [--json]``: print changes as they happen.

Without ``--config-db`` the tools work on the running instance (so its change handlers see
the changes). With ``--config-db FILE`` (and optionally ``--config-dir DIR`` for the defaults,
by default the shipped ones) they work on that database directly, no instance needed.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich import box
from rich.table import Table

from fawkes.cli._common import console, fail, print_json
from fawkes.cli._instance import (
    add_instance_options,
    add_json_option,
    call,
    format_value,
    print_json_line,
    stream,
)
from fawkes.config.values import VALUE_TYPES, check_path
from fawkes.errors import ConfigError

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser"]


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes config`` and its subcommands."""
    parser = subparsers.add_parser(
        "config",
        help="get, set, erase, list and watch configuration values",
        description="The configuration of a running instance (or, with --config-db, of a "
        "database): get, set, erase, list, watch.",
    )
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("get", help="print one value")
    p.add_argument("path", metavar="PATH", help="e.g. /fawkes/mainapp/desired_loop_time")
    _options(p)
    add_json_option(p)
    p.set_defaults(handler=_get)

    p = sub.add_parser("set", help="store a host value")
    p.add_argument("path", metavar="PATH", help="the path")
    p.add_argument("value", metavar="VALUE", help="the value, in YAML (5, 1.5, true, abc, [1, 2])")
    p.add_argument(
        "-t",
        "--type",
        choices=VALUE_TYPES,
        metavar="TYPE",
        help=f"store with this type ({', '.join(VALUE_TYPES)}); string takes VALUE verbatim",
    )
    _options(p)
    add_json_option(p)
    p.set_defaults(handler=_set)

    p = sub.add_parser("erase", help="remove a host value (the default shows again)")
    p.add_argument("path", metavar="PATH", help="the path")
    _options(p)
    add_json_option(p)
    p.set_defaults(handler=_erase)

    p = sub.add_parser("list", help="list the values below a prefix")
    p.add_argument("prefix", metavar="PREFIX", nargs="?", default="", help="e.g. /fawkes/")
    p.add_argument(
        "--changed",
        action="store_true",
        help="only host values that differ from the defaults (with the default they hide)",
    )
    _options(p)
    add_json_option(p)
    p.set_defaults(handler=_list)

    p = sub.add_parser("reset", help="erase host values: PATH and everything below it, or --all")
    p.add_argument("path", metavar="PATH", nargs="?", help="e.g. /webview or /webview/port")
    p.add_argument("--all", action="store_true", help="erase every host value")
    _options(p)
    add_json_option(p)
    p.set_defaults(handler=_reset)

    p = sub.add_parser("watch", help="print changes of values below a prefix as they happen")
    p.add_argument("prefix", metavar="PREFIX", nargs="?", default="", help="e.g. /fawkes/")
    p.add_argument("--count", type=int, metavar="N", help="stop after N changes")
    add_instance_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object per change")
    p.set_defaults(handler=_watch)


def _options(p: argparse.ArgumentParser) -> None:
    add_instance_options(p)
    p.add_argument(
        "--config-db",
        metavar="FILE",
        help="work on this host database directly instead of a running instance",
    )
    p.add_argument(
        "--config-dir",
        metavar="DIR",
        help="the defaults for --config-db (default: the shipped config directory)",
    )


def _direct(args: argparse.Namespace, op: str, kw: dict[str, Any]) -> Any:
    from fawkes.config import Configuration, default_config_dir
    from fawkes.control import config_ops

    db = Path(args.config_db).expanduser()
    if op != "config.set" and not db.exists():
        raise ConfigError(f"no configuration database {str(db)!r} (set a value to create one)")
    defaults = Path(args.config_dir).expanduser() if args.config_dir else default_config_dir()
    with Configuration(defaults_dir=defaults, db_path=db) as cfg:
        if op == "config.get":
            return config_ops.config_get(cfg, kw["path"])
        if op == "config.set":
            return config_ops.config_set(
                cfg, kw["path"], text=kw["text"], value_type=kw.get("type")
            )
        if op == "config.erase":
            return config_ops.config_erase(cfg, kw["path"])
        if op == "config.reset":
            return config_ops.config_reset(cfg, kw["path"])
        return config_ops.config_list(cfg, kw["prefix"], kw.get("changed", False))


def _call(args: argparse.Namespace, op: str, **kw: object) -> Any:
    if args.config_db:
        if args.instance or args.remote:
            raise ConfigError("--config-db works on a database, not an instance: drop --name/-r")
        return _direct(args, op, kw)
    if args.config_dir:
        raise ConfigError("--config-dir is only used together with --config-db")
    return call(args, op, **kw)


def _describe(entry: dict[str, object]) -> str:
    layer = "default" if entry["is_default"] else "host value"
    return f"{entry['path']} = {format_value(entry['value'])}  ({entry['type']}, {layer})"


def _get(args: argparse.Namespace) -> int:
    entry = _call(args, "config.get", path=args.path)
    if args.json:
        print_json(entry)
    else:
        print(_describe(entry))
    return 0


def _set(args: argparse.Namespace) -> int:
    kw: dict[str, object] = {"path": args.path, "text": args.value}
    if args.type:
        kw["type"] = args.type
    entry = _call(args, "config.set", **kw)
    if args.json:
        print_json(entry)
    else:
        print(_describe(entry))
    return 0


def _erase(args: argparse.Namespace) -> int:
    result = _call(args, "config.erase", path=args.path)
    if args.json:
        print_json(result)
        return 0
    entry = result["entry"]
    if not result["erased"]:
        print(f"{args.path} has no host value" + ("" if entry else " (and no default)"))
    elif entry is not None:
        print(f"erased {args.path}; the default shows again: {_describe(entry)}")
    else:
        print(f"erased {args.path}")
    return 0


def _list(args: argparse.Namespace) -> int:
    kw: dict[str, object] = {"prefix": args.prefix}
    if args.changed:
        kw["changed"] = True
    rows: list[dict[str, Any]] = _call(args, "config.list", **kw)
    if args.json:
        print_json(rows)
        return 0
    out = console()
    if not rows:
        what = "no changed values" if args.changed else "no values"
        out.print(what + (f" below {args.prefix}" if args.prefix else ""))
        return 0
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    table.add_column("Path", no_wrap=True)
    table.add_column("Type", no_wrap=True)
    table.add_column("Value", overflow="fold")
    if args.changed:
        table.add_column("Default", overflow="fold")
    else:
        table.add_column("Layer", no_wrap=True)
    for r in rows:
        if args.changed:
            default = "-" if r.get("default") is None else format_value(r["default"])
            table.add_row(r["path"], r["type"], format_value(r["value"]), default)
        else:
            layer = "default" if r["is_default"] else "host"
            table.add_row(r["path"], r["type"], format_value(r["value"]), layer)
    out.print(table)
    return 0


def _under(path: str, root: str) -> bool:
    return path == root or path.startswith(root + "/")


def _reset(args: argparse.Namespace) -> int:
    if args.all == (args.path is not None):
        return fail("give either PATH or --all", "fawkes config reset")
    erased: list[str]
    if args.config_db:
        erased = _call(args, "config.reset", path=args.path)
    else:
        # Through the instance: list the host values, then erase each (its change handlers
        # hear every erase, exactly as for 'fawkes config erase').
        root = "" if args.path is None else args.path
        if root:
            try:
                check_path(root)
            except ValueError as e:
                raise ConfigError(str(e), path=root) from None
        rows: list[dict[str, Any]] = _call(args, "config.list", prefix=root)
        targets = [
            r["path"] for r in rows if not r["is_default"] and (not root or _under(r["path"], root))
        ]
        erased = [p for p in targets if _call(args, "config.erase", path=p)["erased"]]
    if args.json:
        print_json({"erased": erased})
    elif not erased:
        where = "" if args.path is None else f" at or below {args.path}"
        print(f"no host values{where}: nothing to reset")
    else:
        for path in erased:
            print(f"reset {path}")
        print(f"{len(erased)} host value(s) erased; the defaults show again")
    return 0


def _watch(args: argparse.Namespace) -> int:
    if args.count is not None and args.count < 1:
        return fail("--count must be at least 1")
    events = stream(args, "config.watch", prefix=args.prefix)
    seen = 0
    try:
        for item in events:
            if "event" in item:
                ev = item["event"]
                if args.json:
                    print_json_line(ev)
                elif ev.get("change") == "erased":
                    print(f"{ev['path']} erased", flush=True)
                else:
                    typ = f"  ({ev['type']})" if "type" in ev else ""
                    print(f"{ev['path']} = {format_value(ev['value'])}{typ}", flush=True)
                seen += 1
                if args.count is not None and seen >= args.count:
                    break
            elif item.get("end"):
                return fail(f"config watch ended: {item.get('reason', '')}")
    except KeyboardInterrupt:
        pass
    finally:
        events.close()
    return 0

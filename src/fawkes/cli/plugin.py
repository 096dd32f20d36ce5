"""``fawkes plugin``: list, load, unload and reload plugins of a running instance.

- ``fawkes plugin list [--json]``: every available plugin with its description, whether it
  is loaded, and its threads; then the topics (with rates) of plugins that report them (the
  ``ros2`` bridge).
- ``fawkes plugin load NAME[,NAME...]``: load plugins in order (dependencies first).
- ``fawkes plugin unload NAME``: unload a plugin (a thread may veto; plugins depending on it
  must be unloaded first).
- ``fawkes plugin reload NAME``: unload, re-import its code, load again.
- ``fawkes plugin new NAME``: write a plugin package skeleton (:mod:`fawkes.cli.plugin_new`).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from rich import box
from rich.table import Table

from fawkes.cli._common import console, print_json
from fawkes.cli._instance import add_instance_options, add_json_option, call

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser"]


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes plugin`` and its subcommands."""
    parser = subparsers.add_parser(
        "plugin",
        help="list, load, unload and reload plugins of a running instance",
        description="Plugins of a running instance: list, load, unload, reload.",
    )
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("list", help="list the available and loaded plugins")
    p.add_argument("--loaded", action="store_true", help="only the loaded plugins")
    add_instance_options(p)
    add_json_option(p)
    p.set_defaults(handler=_list)

    p = sub.add_parser("load", help="load plugins (a name or a comma-separated list)")
    p.add_argument("names", metavar="NAME[,NAME...]", help="the plugins, loaded in order")
    add_instance_options(p)
    p.set_defaults(handler=_load)

    p = sub.add_parser("unload", help="unload a plugin")
    p.add_argument("name", metavar="NAME", help="the plugin")
    add_instance_options(p)
    p.set_defaults(handler=_unload)

    p = sub.add_parser("reload", help="unload a plugin, re-import its code and load it again")
    p.add_argument("name", metavar="NAME", help="the plugin")
    add_instance_options(p)
    p.set_defaults(handler=_reload)

    from fawkes.cli.plugin_new import add_new_parser

    add_new_parser(sub)


def _list(args: argparse.Namespace) -> int:
    rows: list[dict[str, Any]] = call(args, "plugin.list")
    if args.loaded:
        rows = [r for r in rows if r["loaded"]]
    if args.json:
        print_json(rows)
        return 0
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    table.add_column("Plugin", no_wrap=True)
    table.add_column("Loaded", no_wrap=True)
    table.add_column("Threads", justify="right", no_wrap=True)
    table.add_column("Isolated", no_wrap=True)
    table.add_column("Description", overflow="fold")
    for r in rows:
        loaded = "yes" if r["loaded"] else ("failed" if r.get("last_failure") else "no")
        desc = r["description"] or ("meta plugin" if r["meta"] else "")
        threads = str(len(r["threads"])) if r["loaded"] and not r["meta"] else ""
        iso = r.get("isolated")
        isolated = f"pid {iso['pid']}" if isinstance(iso, dict) and iso.get("pid") else ""
        table.add_row(r["name"], loaded, threads, isolated, desc)
    out = console()
    if rows:
        out.print(table)
    else:
        out.print("no plugins" + (" loaded" if args.loaded else " available"))
    for r in rows:
        _print_topics(out, r)
    for r in rows:
        if r.get("last_failure") and not r["loaded"]:
            out.print(f"{r['name']} failed: {r['last_failure']}", style="red", markup=False)
    return 0


def _print_topics(out: Any, row: dict[str, Any]) -> None:
    """The topics (with rates) a loaded plugin reports in its status, e.g. the ros2 bridge."""
    for status in row.get("status") or []:
        topics = status.get("topics") if isinstance(status, dict) else None
        if not topics:
            continue
        title = f"{row['name']}: {status.get('node', '')}".rstrip(": ")
        t = Table(title=title, box=box.SIMPLE_HEAD, show_edge=False)
        for col in ("Dir", "Topic", "Type", "Interface", "Rate (Hz)", "Count", "Dropped"):
            t.add_column(col, justify="right" if col[0] in "RCD" and col != "Dir" else "left")
        for tp in topics:
            t.add_row(
                str(tp.get("direction", "")),
                str(tp.get("topic", "")),
                str(tp.get("type", "")),
                str(tp.get("interface", "")),
                f"{float(tp.get('rate_hz', 0.0)):.1f}",
                str(tp.get("count", "")),
                str(tp.get("dropped", "")),
            )
        out.print(t)


def _load(args: argparse.Namespace) -> int:
    names = [n.strip() for n in args.names.split(",") if n.strip()]
    result = call(args, "plugin.load", names=names)
    print(f"loaded {', '.join(names)} (now loaded: {', '.join(result['loaded']) or 'none'})")
    return 0


def _unload(args: argparse.Namespace) -> int:
    result = call(args, "plugin.unload", name=args.name)
    if result["was_loaded"]:
        print(f"unloaded {args.name}")
    else:
        print(f"{args.name} was not loaded")
    return 0


def _reload(args: argparse.Namespace) -> int:
    call(args, "plugin.reload", name=args.name)
    print(f"reloaded {args.name}")
    return 0

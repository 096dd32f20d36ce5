"""``fawkes stats``: main loop, hook, thread, plugin and blackboard statistics of an instance.

``fawkes stats [--json]`` prints ``app.statistics()`` of the running instance: the loop's
period, jitter and work time, per-hook and per-thread timing, the loaded plugins (and recent
load failures), and the blackboard's counts. Times are shown in milliseconds; ``--json``
gives the data as it is (seconds).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from rich import box
from rich.table import Table
from rich.text import Text

from fawkes.cli._common import console, print_json
from fawkes.cli._instance import add_instance_options, add_json_option, call

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser"]


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes stats``."""
    p = subparsers.add_parser(
        "stats",
        help="main loop statistics of a running instance",
        description="Main loop, hook, thread, plugin and blackboard statistics.",
    )
    add_instance_options(p)
    add_json_option(p)
    p.set_defaults(handler=_stats)


def _ms(value: object) -> str:
    if isinstance(value, (int, float)):
        return f"{value * 1000:.3f}"
    return str(value)


def _table(*columns: str) -> Table:
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    for i, c in enumerate(columns):
        table.add_column(c, no_wrap=True, justify="left" if i == 0 else "right")
    return table


def _stats(args: argparse.Namespace) -> int:
    s: dict[str, Any] = call(args, "stats")
    if args.json:
        print_json(s)
        return 0
    out = console()
    ml = s["mainloop"]
    state = "running" if ml["running"] else "stopped"
    out.print(
        Text(
            f"instance {s.get('instance', '?')}: main loop {state}, {ml['executor']} executor, "
            f"{ml['iterations']} iterations",
            style="bold",
        )
    )
    loop = _table("Main loop", "last", "mean", "max")
    loop.add_row("period (ms)", _ms(ml["last_period"]), _ms(ml["mean_period"]), "")
    loop.add_row(
        "work time (ms)",
        _ms(ml["last_loop_time"]),
        _ms(ml["mean_loop_time"]),
        _ms(ml["max_loop_time"]),
    )
    loop.add_row("jitter (ms)", "", _ms(ml["jitter_mean"]), _ms(ml["jitter_max"]))
    out.print(loop)
    out.print(
        Text(
            f"desired period {_ms(ml['desired_period'])} ms, max thread time "
            f"{_ms(ml['max_thread_time'])} ms, jitter p99 {_ms(ml['jitter_p99'])} ms, "
            f"{ml['loop_time_overruns']} overruns, {ml['resyncs']} resyncs"
        )
    )
    hooks = _table("Hook", "Threads", "Runs", "Last ms", "Mean ms", "Max ms", "Overruns")
    for h in ml["hooks"]:
        hooks.add_row(
            h["hook"],
            str(h["threads"]),
            str(h["runs"]),
            _ms(h["last_time"]),
            _ms(h["mean_time"]),
            _ms(h["max_time"]),
            str(h["overruns"]),
        )
    out.print()
    out.print(hooks)
    if ml["threads"]:
        threads = _table("Thread", "Hook", "Loops", "Mean ms", "Max ms", "Overruns", "Exceptions")
        for t in ml["threads"]:
            threads.add_row(
                t["name"],
                t["hook"],
                str(t["loops"]),
                _ms(t["mean_time"]),
                _ms(t["max_time"]),
                str(t["overruns"]),
                str(t["exceptions"]) + (" (failed)" if t.get("failed") else ""),
            )
        out.print()
        out.print(threads)
    plugins = s["plugins"]
    out.print()
    if plugins["loaded"]:
        table = _table("Plugin", "Threads")
        for p in plugins["loaded"]:
            what = f"meta: {', '.join(p['members'])}" if p["meta"] else str(len(p["threads"]))
            table.add_row(p["name"], what)
        out.print(table)
    else:
        out.print(Text("no plugins loaded"))
    for name, why in plugins["failures"]:
        out.print(Text(f"last load of {name} failed: {why}", style="red"))
    for a in plugins.get("abandoned", []):
        owner = f" of plugin {a['plugin']}" if a.get("plugin") else ""
        out.print(Text(f"abandoned thread {a['name']}{owner}: {a['reason']}", style="red"))
    workers = s.get("workers") or []
    if workers:
        table = _table("Worker of plugin", "Pid", "CPU s", "RSS MB", "Threads")
        for w in workers:
            cpu = "" if w.get("cpu_time") is None else f"{w['cpu_time']:.2f}"
            rss = "" if w.get("rss_bytes") is None else f"{w['rss_bytes'] / 1e6:.1f}"
            table.add_row(w["plugin"], str(w["pid"]), cpu, rss, str(len(w["threads"])))
        out.print(table)
    bb = s.get("blackboard")
    if bb:
        out.print(
            Text(
                f"blackboard: {bb['interfaces']} interfaces, {bb['writers']} writers, "
                f"{bb['readers']} readers, {bb['listeners']} listeners, "
                f"{bb['observers']} observers"
            )
        )
    net = s.get("network")
    if net:
        out.print(
            Text(
                f"network: {net.get('proxies', 0)} remote instances, "
                f"{net.get('forged', 0)} forged frames dropped, "
                f"{net.get('refused', 0)} requests refused, {net.get('errors', 0)} bad inputs, "
                f"{net.get('local_clients', 0)} same-machine links"
            )
        )
    return 0

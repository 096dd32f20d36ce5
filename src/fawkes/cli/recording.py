"""``fawkes record`` and ``fawkes replay``: recordings without setting config keys by hand.

- ``fawkes record -o FILE [-i TYPE::ID]... [--duration S] [--encoding json|raw]
  [--schemas fawkes|foxglove]``: record the interfaces of a running instance (``--name`` /
  ``-r``) with its ``bblogger`` plugin until ``--duration`` passed or Ctrl-C; then messages
  and bytes per channel. ``FILE`` is written by the instance (on its machine with ``-r``).
- ``fawkes replay FILE [--rate X] [--loop] [--fast]``: replay into a running instance with its
  ``bblogreplay`` plugin (the recorded interfaces must have no writer there), or
  ``--standalone [-p PLUGIN]...`` into a fresh instance in this process (e.g. ``-p webview`` to
  watch it), which ends with the recording (with ``--loop``: at Ctrl-C).

The tools set the ``/fawkes/bblogger/*`` or ``/fawkes/bblogreplay/*`` keys in the instance
for the time of the recording and restore what was there before.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich import box
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from fawkes.cli._common import console, fail
from fawkes.cli._instance import add_instance_options, call
from fawkes.errors import ControlError

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser", "channel_stats"]

_TICK = 0.2


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes record`` and ``fawkes replay``."""
    p = subparsers.add_parser(
        "record",
        help="record interfaces of a running instance to an MCAP file",
        description="Record interfaces of a running instance (its bblogger plugin) until "
        "--duration passed or Ctrl-C.",
    )
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="the MCAP file")
    p.add_argument(
        "-i",
        "--interface",
        action="append",
        default=[],
        metavar="TYPE::ID",
        help="glob patterns of the interfaces (repeatable; default: all)",
    )
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.add_argument("--encoding", choices=("json", "raw"), default="json")
    p.add_argument(
        "--schemas",
        choices=("fawkes", "foxglove"),
        default="fawkes",
        help="foxglove: also typed channels Foxglove's 3D panel draws",
    )
    add_instance_options(p)
    p.set_defaults(handler=_record)

    p = subparsers.add_parser(
        "replay",
        help="replay an MCAP recording into a running or a fresh instance",
        description="Replay a recording (bblogreplay) into a running instance, or with "
        "--standalone into a fresh one in this process.",
    )
    p.add_argument("file", metavar="FILE", help="the MCAP recording")
    p.add_argument("--rate", type=float, default=1.0, metavar="X", help="speed factor (1.0)")
    p.add_argument("--loop", action="store_true", help="start over at the end (until Ctrl-C)")
    p.add_argument(
        "--fast", action="store_true", help="as fast as possible: one recorded step per loop"
    )
    p.add_argument("--standalone", action="store_true", help="replay into a fresh instance")
    p.add_argument(
        "-p",
        "--plugins",
        action="append",
        default=[],
        metavar="PLUGIN[,PLUGIN...]",
        help="with --standalone: more plugins to load (e.g. webview)",
    )
    p.add_argument("--config-dir", metavar="DIR", help="with --standalone: the defaults")
    add_instance_options(p)
    p.set_defaults(handler=_replay)


# ---------------------------------------------------------------------------- helpers


@contextmanager
def _temporary_config(args: argparse.Namespace, values: dict[str, object]) -> Iterator[None]:
    """Set host values in the instance; afterwards restore (or erase) what was there."""
    before: dict[str, dict[str, object] | None] = {}
    try:
        for path, value in values.items():
            try:
                entry = call(args, "config.get", path=path)
                before[path] = None if entry.get("is_default") else entry
            except ControlError:
                before[path] = None
            call(args, "config.set", path=path, value=value)
        yield
    finally:
        for path, entry in before.items():
            try:
                if entry is None:
                    call(args, "config.erase", path=path)
                else:
                    call(args, "config.set", path=path, value=entry["value"], type=entry["type"])
            except ControlError:
                pass


def _loaded(args: argparse.Namespace, plugin: str) -> bool:
    rows = call(args, "plugin.list")
    return any(r["name"] == plugin and r["loaded"] for r in rows)


def channel_stats(path: Path) -> list[tuple[str, str, int, int]]:
    """Per channel of a recording: (topic, schema kind, messages, payload bytes)."""
    from fawkes.plugins._mcap import read_flushed

    stats: dict[str, list[Any]] = {}
    for m in read_flushed(path, views=True):
        row = stats.setdefault(m.topic, [m.encoding, 0, 0])
        row[1] += 1
        row[2] += len(m.data)
    return [(t, enc, n, b) for t, (enc, n, b) in sorted(stats.items())]


def _print_stats(path: Path, verb: str) -> None:
    rows = channel_stats(path)
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    table.add_column("Channel", overflow="fold")
    table.add_column("Encoding", no_wrap=True)
    table.add_column("Messages", justify="right", no_wrap=True)
    table.add_column("Bytes", justify="right", no_wrap=True)
    for topic, enc, n, b in rows:
        table.add_row(topic, enc, str(n), str(b))
    out = console()
    out.print(table)
    total_n = sum(r[2] for r in rows)
    total_b = sum(r[3] for r in rows)
    out.print(
        f"{verb} {total_n} messages ({total_b} bytes) on {len(rows)} channels; file {path} "
        f"({path.stat().st_size} bytes)"
    )


def _progress() -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        console=console(),
        transient=True,
    )


# ---------------------------------------------------------------------------- record


def _record(args: argparse.Namespace) -> int:
    if args.duration is not None and not args.duration > 0:
        return fail("--duration must be positive")
    for spec in args.interface:
        if "::" not in spec:
            return fail(f"-i {spec!r}: expected TYPE::ID glob patterns, e.g. 'Laser*::*'")
    out = Path(args.output).expanduser()
    target = str(out if args.remote else out.resolve())
    if not args.remote:
        out.resolve().parent.mkdir(parents=True, exist_ok=True)
    if _loaded(args, "bblogger"):
        return fail("the instance records already (plugin bblogger is loaded)")
    values: dict[str, object] = {
        "/fawkes/bblogger/file": target,
        "/fawkes/bblogger/interfaces": list(args.interface or ["*::*"]),
        "/fawkes/bblogger/encoding": args.encoding,
        "/fawkes/bblogger/schemas": args.schemas,
    }
    local = None if args.remote else Path(target)
    with _temporary_config(args, values):
        call(args, "plugin.load", names="bblogger")
        start = time.monotonic()
        try:
            with _progress() as bar:
                task = bar.add_task("recording", total=args.duration, info="")
                while args.duration is None or time.monotonic() - start < args.duration:
                    time.sleep(_TICK)
                    size = local.stat().st_size if local is not None and local.exists() else 0
                    bar.update(task, completed=time.monotonic() - start, info=f"{size} bytes")
        except KeyboardInterrupt:
            pass
        finally:
            call(args, "plugin.unload", name="bblogger")
    if local is None:
        console().print(f"recorded to {target} on the remote instance")
        return 0
    _print_stats(local, "recorded")
    return 0


# ---------------------------------------------------------------------------- replay


def _replay(args: argparse.Namespace) -> int:
    if not args.rate > 0:
        return fail("--rate must be positive")
    path = Path(args.file).expanduser()
    if not args.remote and not path.is_file():
        return fail(f"{args.file}: no such file")
    values: dict[str, object] = {
        "/fawkes/bblogreplay/file": str(path if args.remote else path.resolve()),
        "/fawkes/bblogreplay/realtime": not args.fast,
        "/fawkes/bblogreplay/loop": bool(args.loop),
        "/fawkes/bblogreplay/rate": float(args.rate),
    }
    if args.standalone:
        return _replay_standalone(args, path, values)
    if args.plugins:
        return fail("-p is for --standalone (a running instance keeps its plugins)")
    if _loaded(args, "bblogreplay"):
        return fail("the instance replays already (plugin bblogreplay is loaded)")
    span = 0.0
    if not args.remote:
        from fawkes.plugins._mcap import read_flushed

        times = [m.log_time for m in read_flushed(path)]
        if not times:
            return fail(f"{args.file}: the recording holds no message")
        span = (max(times) - min(times)) / 1e9
    wall = span / args.rate + 1.0  # real-time replay plus a margin for the last step
    with _temporary_config(args, values):
        call(args, "plugin.load", names="bblogreplay")
        start = time.monotonic()
        try:
            with _progress() as bar:
                task = bar.add_task("replaying", total=None if args.loop else wall, info="")
                while args.loop or time.monotonic() - start < wall:
                    time.sleep(_TICK)
                    bar.update(task, completed=time.monotonic() - start)
        except KeyboardInterrupt:
            pass
        finally:
            call(args, "plugin.unload", name="bblogreplay")
    if not args.remote:
        _print_stats(path, "replayed (one pass of)")
    return 0


def _replay_standalone(args: argparse.Namespace, path: Path, values: dict[str, object]) -> int:
    from fawkes.app import Application
    from fawkes.config import Configuration, default_config_dir

    defaults = Path(args.config_dir).expanduser() if args.config_dir else default_config_dir()
    if not defaults.exists():
        return fail(f"--config-dir {args.config_dir}: no such file or directory")
    config = Configuration(defaults_dir=defaults)
    for key, value in values.items():
        config.set_value(key, value)
    app = Application(config)
    try:
        app.start()
        app.plugin_manager.load("bblogreplay")
        for spec in args.plugins:
            app.plugin_manager.load(spec)
        thread: Any = app.plugin_manager.threads_of("bblogreplay")[0]
        try:
            with _progress() as bar:
                task = bar.add_task("replaying", total=thread.total, info="")
                while args.loop or not thread.finished:
                    time.sleep(_TICK)
                    done = thread.messages_replayed - thread.passes * thread.total
                    bar.update(task, completed=done, info=f"pass {thread.passes + 1}")
        except KeyboardInterrupt:
            pass
        replayed = thread.messages_replayed
    finally:
        app.stop()
    _print_stats(path, "replayed (one pass of)")
    console().print(f"{replayed} messages written to the blackboard")
    return 0

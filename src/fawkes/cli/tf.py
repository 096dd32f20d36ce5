"""``fawkes tf``: the transform tree of a running instance.

- ``fawkes tf frames [--json]``: every link ``parent -> child`` of the tree (the
  ``TransformInterface`` instances ``/tf/<child>``) with its transform, time and publisher.
- ``fawkes tf echo TARGET SOURCE [--count N] [--interval S] [--json]``: the transform that
  maps ``SOURCE`` coordinates into ``TARGET`` through the tree, printed every ``S`` seconds
  (as ROS' ``tf2_echo``; ``fawkes tf echo map base_link`` is the robot's pose on the map).

Both read the instance's ``/tf/*`` interfaces (``--name``/``-r`` as the other tools) and
compose the tree locally with :class:`fawkes.tf.Transformer`.
"""

from __future__ import annotations

import argparse
import math
import time
from typing import TYPE_CHECKING, Any

from rich import box
from rich.table import Table

from fawkes.cli._common import console, fail, print_json
from fawkes.cli._instance import (
    add_instance_options,
    add_json_option,
    call,
    format_time,
    print_json_line,
)
from fawkes.clock import Time
from fawkes.errors import ControlError
from fawkes.tf import StampedTransform, Transform, Transformer

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser", "fetch_transforms"]


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes tf`` and its subcommands."""
    parser = subparsers.add_parser(
        "tf",
        help="the transform tree of a running instance: frames, echo",
        description="Coordinate frames of a running instance: list the tree, echo a lookup.",
    )
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("frames", help="list every parent -> child link of the tree")
    add_instance_options(p)
    add_json_option(p)
    p.set_defaults(handler=_frames)

    p = sub.add_parser("echo", help="print the transform from SOURCE into TARGET repeatedly")
    p.add_argument("target", metavar="TARGET", help="the frame to express the result in (map)")
    p.add_argument("source", metavar="SOURCE", help="the frame of the data (base_link)")
    p.add_argument("--count", type=int, metavar="N", help="stop after N lookups")
    p.add_argument(
        "--interval", type=float, default=1.0, metavar="S", help="seconds between lookups (1)"
    )
    add_instance_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object per lookup")
    p.set_defaults(handler=_echo)


def _stamped(data: dict[str, Any]) -> tuple[StampedTransform, str] | None:
    values = {f["name"]: f["value"] for f in data["fields"]}
    if not data["timestamp"] or not values.get("frame") or not values.get("child_frame"):
        return None
    try:
        tf = Transform.create(values["translation"], values["rotation"])
    except ValueError:
        return None
    st = StampedTransform(
        values["frame"],
        values["child_frame"],
        Time.from_float(float(data["timestamp"])),
        tf,
        bool(values.get("static_transform")),
    )
    return st, str(data.get("writer", ""))


def fetch_transforms(args: argparse.Namespace) -> list[tuple[StampedTransform, str]]:
    """The transforms of the instance's ``/tf/*`` interfaces, with their publishers."""
    rows = call(args, "bb.list", type="TransformInterface", id="/tf/*")
    out = []
    for row in rows:
        try:
            data = call(args, "bb.show", uid=row["uid"])
        except ControlError:  # gone since the listing
            continue
        got = _stamped(data)
        if got is not None:
            out.append(got)
    return out


def _row(st: StampedTransform) -> dict[str, Any]:
    return {
        "frame": st.frame,
        "child_frame": st.child_frame,
        "static": st.static,
        "time": st.stamp.to_float(),
        "translation": list(st.translation),
        "rotation": list(st.rotation),
        "yaw": st.transform.yaw,
    }


def _frames(args: argparse.Namespace) -> int:
    links = fetch_transforms(args)
    rows = [{**_row(st), "publisher": who} for st, who in links]
    rows.sort(key=lambda r: (r["frame"], r["child_frame"]))
    if args.json:
        print_json(rows)
        return 0
    if not rows:
        console().print("no transforms (no TransformInterface /tf/...)")
        return 0
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    for col in ("Parent", "Child", "Translation", "Yaw", "Time", "Publisher"):
        table.add_column(col, no_wrap=col != "Publisher")
    for r in rows:
        t = r["translation"]
        table.add_row(
            r["frame"],
            r["child_frame"],
            f"[{t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}]",
            f"{r['yaw']:.3f}",
            "static" if r["static"] else format_time(r["time"]),
            r["publisher"],
        )
    console().print(table)
    return 0


def _rpy(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    x, y, z, w = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def _echo(args: argparse.Namespace) -> int:
    if args.count is not None and args.count < 1:
        return fail("--count must be at least 1")
    if not args.interval > 0:
        return fail("--interval must be positive")
    tree = Transformer()
    done = 0
    while args.count is None or done < args.count:
        if done:
            time.sleep(args.interval)
        for st, who in fetch_transforms(args):
            tree.set_transform(st, who)
        result = tree.lookup(args.target, args.source)
        done += 1
        if args.json:
            print_json_line(_row(result))
            continue
        t, q = result.translation, result.rotation
        r, p, y = _rpy(q)
        when = "static" if result.static else format_time(result.stamp.to_float())
        console().print(
            f"{args.target} <- {args.source} at {when}\n"
            f"  translation [{t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}]\n"
            f"  rotation    [{q[0]:.3f}, {q[1]:.3f}, {q[2]:.3f}, {q[3]:.3f}]"
            f"  rpy [{r:.3f}, {p:.3f}, {y:.3f}]"
        )
    return 0

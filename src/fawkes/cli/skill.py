"""``fawkes skill``: run, watch and stop skills of a running instance's skiller (SPEC §19).

- ``fawkes skill exec 'goto(x=3, y=2)' [--no-wait] [--timeout S]``: send an ExecSkillMessage
  to ``SkillerInterface::Skiller`` and (unless ``--no-wait``) wait for the outcome: prints
  ``FINAL`` (exit status 0) or ``FAILED: <error>`` (exit status 1);
- ``fawkes skill status [--json]``: the skill string, status, error, msgid, exclusive
  controller, active states and the last transitions;
- ``fawkes skill stop``: stop the running skill string (refused while a controller, e.g. the
  demo agent, holds exclusive control: only it may stop its skills);
- ``fawkes skill list [--json]``: every skill with its parameters and doc.

All work through the ordinary blackboard operations (``bb.show``, ``bb.send``), locally or with
``-r HOST[:PORT][/NAME]``. Each request uses a reader of its own, so a tool is never the
exclusive controller: ``exec`` is refused while someone holds control, and ``stop`` goes
through ``SkillCatalogInterface::Skiller``'s StopMessage (stop if nobody holds control).
"""

from __future__ import annotations

import argparse
import json
import time
from typing import TYPE_CHECKING, Any, NoReturn

from rich import box
from rich.table import Table

from fawkes.cli._common import EXIT_ERROR, console, print_json
from fawkes.cli._instance import add_instance_options, add_json_option, call
from fawkes.errors import ControlError, InterfaceNotFoundError, SkillError

if TYPE_CHECKING:
    from fawkes.cli._common import Subparsers

__all__ = ["add_parser"]

SKILLER_UID = "SkillerInterface::Skiller"
CATALOG_UID = "SkillCatalogInterface::Skiller"
STATUS_NAMES = {0: "INACTIVE", 1: "FINAL", 2: "RUNNING", 3: "FAILED"}


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fawkes skill`` and its subcommands."""
    parser = subparsers.add_parser(
        "skill",
        help="execute, watch, stop and list skills of a running instance",
        description="The skiller of a running instance: exec, status, stop, list.",
    )
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("exec", help="execute a skill string and wait for its outcome")
    p.add_argument("skill_string", metavar="SKILL_STRING", help="e.g. 'goto(x=3, y=2)'")
    p.add_argument("--no-wait", action="store_true", help="return once the skiller took it")
    p.add_argument(
        "--timeout", type=float, default=0.0, metavar="S", help="give up after S seconds (0: never)"
    )
    add_instance_options(p)
    p.set_defaults(handler=_exec)

    p = sub.add_parser("status", help="show the running skill string and its state")
    add_instance_options(p)
    add_json_option(p)
    p.set_defaults(handler=_status)

    p = sub.add_parser("stop", help="stop the running skill string")
    add_instance_options(p)
    p.set_defaults(handler=_stop)

    p = sub.add_parser("list", help="list the skills with their parameters")
    add_instance_options(p)
    add_json_option(p)
    p.set_defaults(handler=_list)


def _fail(message: str) -> NoReturn:
    raise SkillError(message)


def _fields(args: argparse.Namespace, uid: str) -> dict[str, Any]:
    shown = call(args, "bb.show", uid=uid)
    values = {f["name"]: f["value"] for f in shown["fields"]}
    values["_timestamp"] = shown["timestamp"]
    values["_has_writer"] = shown["has_writer"]
    return values


def _skiller(args: argparse.Namespace) -> dict[str, object]:
    try:
        values = _fields(args, SKILLER_UID)
    except (ControlError, InterfaceNotFoundError) as e:
        if isinstance(e, InterfaceNotFoundError) or e.kind == "InterfaceNotFoundError":
            _fail(
                f"the instance runs no skiller ({SKILLER_UID} does not exist): load the "
                "skiller plugin (fawkes plugin load skiller)"
            )
        raise
    if not values["_has_writer"]:
        _fail(f"{SKILLER_UID} has no writer: the skiller plugin is not running")
    return values


def _status_name(value: Any) -> str:
    if isinstance(value, str):
        return value.removeprefix("S_")
    return STATUS_NAMES.get(int(value), str(value))


def _exec(args: argparse.Namespace) -> int:
    text = args.skill_string
    if not text.strip():
        _fail("the skill string is empty; e.g. fawkes skill exec 'wait(seconds=1)'")
    if args.timeout < 0 or args.timeout != args.timeout:
        _fail(f"--timeout must be a number >= 0, got {args.timeout}")
    before = _skiller(args)
    if before["exclusive_controller"]:
        _fail(
            f"the skiller is controlled exclusively by {before['exclusive_controller']} "
            "(e.g. the demo agent; pause it with: fawkes bb send SwitchInterface::Agent "
            "DisableSwitch): not executed"
        )
    sent = call(
        args, "bb.send", uid=SKILLER_UID, message="ExecSkillMessage", fields={"skill_string": text}
    )
    msgid = int(sent["msgid"])
    deadline = time.monotonic() + args.timeout if args.timeout > 0 else None
    accepted = False
    while True:
        now = _skiller(args)
        mine = (
            now["msgid"] == msgid
            and now["skill_string"] == text[:1023]
            and now["_timestamp"] != before["_timestamp"]
        )
        status = _status_name(now["status"])
        if mine:
            if not accepted:
                accepted = True
                if args.no_wait:
                    print(f"{status}: {text}" + (f": {now['error']}" if now["error"] else ""))
                    return 0 if status != "FAILED" else EXIT_ERROR
            if status == "FINAL":
                print(f"FINAL: {text}")
                return 0
            if status == "FAILED":
                print(f"FAILED: {text}: {now['error'] or 'no error given'}")
                return EXIT_ERROR
        elif accepted:
            print(
                f"replaced: {text} is no longer running (now: {now['skill_string'] or 'nothing'})"
            )
            return EXIT_ERROR
        if deadline is not None and time.monotonic() > deadline:
            print(f"TIMEOUT: {text} still {status if mine else 'not taken'} after {args.timeout} s")
            return EXIT_ERROR
        time.sleep(0.05)


def _state(args: argparse.Namespace) -> dict[str, Any]:
    try:
        raw = _fields(args, CATALOG_UID)
    except ControlError:
        return {}
    try:
        state: dict[str, object] = json.loads(raw["state"] or "{}")
    except ValueError:
        return {}
    return state


def _status(args: argparse.Namespace) -> int:
    sk = _skiller(args)
    state = _state(args)
    out = {
        "skill_string": sk["skill_string"],
        "status": _status_name(sk["status"]),
        "error": sk["error"],
        "msgid": sk["msgid"],
        "exclusive_controller": sk["exclusive_controller"],
        "active": state.get("active", []),
        "trace": state.get("trace", []),
    }
    if args.json:
        print_json(out)
        return 0
    print(f"skill string: {out['skill_string'] or '(none)'}")
    print(f"status:       {out['status']}" + (f" (message {out['msgid']})" if out["msgid"] else ""))
    if out["error"]:
        print(f"error:        {out['error']}")
    print(f"controller:   {out['exclusive_controller'] or '(none)'}")
    for active in out["active"]:
        print(f"active:       {' > '.join(active)}")
    for trace in out["trace"]:
        for t in trace[-5:]:
            print(f"  {t['src']} -> {t['dst']}  ({t['reason']})")
    return 0


def _stop(args: argparse.Namespace) -> int:
    sk = _skiller(args)
    if sk["exclusive_controller"]:
        _fail(
            f"the skiller is controlled exclusively by {sk['exclusive_controller']}: only the "
            "controller may stop its skills (the demo agent pauses with: fawkes bb send "
            "SwitchInterface::Agent DisableSwitch)"
        )
    call(args, "bb.send", uid=CATALOG_UID, message="StopMessage", fields={})
    print(f"stopped {sk['skill_string']}" if sk["skill_string"] else "nothing was running")
    return 0


def _list(args: argparse.Namespace) -> int:
    _skiller(args)
    raw = _fields(args, CATALOG_UID)
    skills: list[dict[str, Any]] = json.loads(raw["catalog"] or "[]")
    if args.json:
        print_json(skills)
        return 0
    table = Table(box=box.SIMPLE_HEAD, show_edge=False)
    table.add_column("Skill", no_wrap=True)
    table.add_column("Parameters", overflow="fold")
    table.add_column("Doc", overflow="fold")
    for s in skills:
        params = ", ".join(
            f"{p['name']}: {p['type'] or 'any'}" + ("" if p["required"] else f" = {p['default']}")
            for p in s["parameters"]
        )
        doc = (s.get("doc") or "").split("\n\n")[0].replace("\n", " ")
        table.add_row(s["name"], params, doc)
    out = console()
    if skills:
        out.print(table)
    else:
        out.print("no skills")
    return 0

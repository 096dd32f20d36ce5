"""A fawkes instance for the network tests, run as ``python tests/net/_instance.py``.

Options: ``--name N --port P`` (the hub listens on tcp/127.0.0.1:P, scouting off),
``--writer TestInterface::ID`` (repeatable: local writers; their messages are answered: a
SetTestIntMessage sets test_int and writes), ``--bbsync "PEER=ENDPOINT/INSTANCE;SPEC,..."``
(loads bbsync reading SPECs from that peer). Commands on stdin, one JSON list per line:

- ``["set", ID, VALUE]``: the writer ID writes test_int = VALUE → ``{"ok": true}``
- ``["read", ID]``: a local reader of TestInterface::ID (kept open) reads →
  ``{"test_int": ..., "writer": ..., "sec": ..., "usec": ...}``
- ``["openw", ID]``: open a local writer of TestInterface::ID → ``{"ok": ...}`` or the error
- ``["list"]``: the uids of the local blackboard → ``{"uids": [...]}``
- ``["quit"]``
"""

from __future__ import annotations

import argparse
import faulthandler
import json
import signal
import sys
import threading
import time
from typing import Any

from fawkes.app import Application
from fawkes.config import Configuration
from fawkes.interfaces import TestInterface

_out = threading.Lock()


def emit(obj: dict[str, Any]) -> None:
    with _out:
        sys.stdout.write(json.dumps(obj) + "\n")
        sys.stdout.flush()


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--name", required=True)
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--writer", action="append", default=[])
    ap.add_argument("--bbsync", action="append", default=[])
    args = ap.parse_args()
    faulthandler.register(signal.SIGUSR1)  # `kill -USR1 <pid>` dumps every thread's stack
    cfg = Configuration()
    cfg.set_value("/fawkes/instance_name", args.name)
    cfg.set_value("/fawkes/network/enable", True)
    cfg.set_value("/fawkes/network/listen", [f"tcp/127.0.0.1:{args.port}"])
    cfg.set_value("/fawkes/logging/targets", ["cache"])
    cfg.set_value("/fawkes/bbsync/interval", 0.1)
    for spec in args.bbsync:
        peer, _, rest = spec.partition("=")
        target, _, reading = rest.partition(";")
        ep, _, inst = target.rpartition("/")
        cfg.set_value(f"/fawkes/bbsync/peers/{peer}/endpoint", ep)
        cfg.set_value(f"/fawkes/bbsync/peers/{peer}/instance", inst)
        cfg.set_value(f"/fawkes/bbsync/peers/{peer}/reading", reading.split(","))
    app = Application(cfg)
    app.start()
    if app.network is None or not app.network.is_running():
        emit({"ready": False})
        return 1
    bb = app.blackboard
    writers: dict[str, Any] = {}
    for uid in args.writer:
        ident = uid.split("::", 1)[1]
        writers[ident] = bb.open_for_writing(TestInterface, ident, owner=f"{args.name}-writer")
    readers: dict[str, Any] = {}
    if args.bbsync:
        app.plugin_manager.load("bbsync")
    stop = threading.Event()

    def serve_messages() -> None:
        while not stop.is_set():
            for ident, w in list(writers.items()):
                for msg in w.messages():
                    emit(
                        {
                            "received": {
                                "iface": ident,
                                "type": msg.type_name(),
                                "id": msg.id(),
                                "hops": msg.hops(),
                                "sender": msg.sender_id().hex if msg.sender_id() else None,
                                "fields": msg.to_dict(),
                            }
                        }
                    )
                    if msg.type_name() == "SetTestIntMessage":
                        w.test_int = msg.test_int
                        w.write()
            time.sleep(0.001)

    server = threading.Thread(target=serve_messages, daemon=True)
    server.start()
    emit({"ready": True, "name": args.name})
    try:
        for line in sys.stdin:
            words = json.loads(line)
            cmd = words[0]
            try:
                if cmd == "quit":
                    break
                if cmd == "set":
                    w = writers[words[1]]
                    w.test_int = int(words[2])
                    w.write()
                    emit({"ok": True})
                elif cmd == "read":
                    r = readers.get(words[1])
                    if r is None:
                        r = readers[words[1]] = bb.open_for_reading(
                            TestInterface, words[1], owner=f"{args.name}-reader"
                        )
                    r.read()
                    t = r.timestamp()
                    emit(
                        {"test_int": r.test_int, "writer": r.writer(), "sec": t.sec, "usec": t.usec}
                    )
                elif cmd == "openw":
                    writers[words[1]] = bb.open_for_writing(
                        TestInterface, words[1], owner=f"{args.name}-writer2"
                    )
                    emit({"ok": True})
                elif cmd == "list":
                    emit({"uids": [i.uid for i in bb.list_all()]})
                else:
                    emit({"error": "UnknownCommand", "message": cmd})
            except Exception as e:
                emit({"error": type(e).__name__, "message": str(e)})
    finally:
        stop.set()
        server.join(5)
        app.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())

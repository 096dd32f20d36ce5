"""The recorded C++ Fawkes conversations of ``../shared/fawkes-wire`` as Python data."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache

import _shared

SHARED = _shared.SHARED
WIRE = _shared.WIRE
INTERFACES = _shared.INTERFACES
SCENARIOS = ("plugins", "config", "logger", "bb_list", "bb_rw", "bb_errors", "bb_events")
#: The release 1.3.0 recordings (older blackboard dialect, PROTOCOL-NOTES §8).
SCENARIOS_13 = ("bb_rw_1.3", "bb_errors_1.3")
#: Why the tests of the recordings are skipped when the shared tree is absent.
MISSING = _shared.MISSING_WIRE


def require_recordings() -> None:
    """Skip the calling test module (at import) if the shared recordings are absent."""
    _shared.require_wire()


@dataclass(frozen=True)
class RecFrame:
    """One recorded frame."""

    index: int
    dir: str
    conn: int
    cid: int
    msgid: int
    payload: bytes
    note: str


@cache
def load(scenario: str) -> tuple[RecFrame, ...]:
    """The frames of one scenario in time order."""
    raw = json.loads((WIRE / f"{scenario}.json").read_text(encoding="utf-8"))
    return tuple(
        RecFrame(
            i,
            f["dir"],
            int(f["conn"]),
            int(f["cid"]),
            int(f["msgid"]),
            bytes.fromhex(f["payload_hex"]),
            f.get("note", ""),
        )
        for i, f in enumerate(raw)
    )

"""The recorded C++ Fawkes conversations of ``../shared/fawkes-wire`` as Python data."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / ".." / "shared"
WIRE = SHARED / "fawkes-wire"
INTERFACES = SHARED / "fawkes-interfaces"
SCENARIOS = ("plugins", "config", "logger", "bb_list", "bb_rw", "bb_errors", "bb_events")
#: The release 1.3.0 recordings (older blackboard dialect, PROTOCOL-NOTES §8).
SCENARIOS_13 = ("bb_rw_1.3", "bb_errors_1.3")
#: Why the tests of the recordings are skipped when the shared tree is absent.
MISSING = (
    "../shared/fawkes-wire and ../shared/fawkes-interfaces (the recorded C++ Fawkes "
    "conversations and the C++ interface XML) are absent: they live next to the repository"
)


def require_recordings() -> None:
    """Skip the calling test module (at import) if the shared recordings are absent."""
    if not (WIRE.is_dir() and INTERFACES.is_dir()):
        pytest.skip(MISSING, allow_module_level=True)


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

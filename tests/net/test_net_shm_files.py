"""Zenoh sessions of fawkes-py leave nothing in /dev/shm, even when a process is cut off.

Zenoh's own shared-memory transport is on by default for payloads of 3 KiB and more; its
segments stay behind when a process ends without closing its session (kill -9, os._exit).
``zenoh_config`` turns it off (same-machine data takes the hub's local link).
"""

from __future__ import annotations

import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

SHM = Path("/dev/shm")

CHILD = textwrap.dedent(
    """
    import os, sys, time
    import zenoh
    from fawkes.net.session import zenoh_config

    port = int(sys.argv[1])
    a = zenoh.open(zenoh_config(mode="peer", listen=[f"tcp/127.0.0.1:{port}"], connect=[]))
    b = zenoh.open(zenoh_config(mode="peer", listen=[], connect=[f"tcp/127.0.0.1:{port}"]))
    got = []
    sub = b.declare_subscriber("t/x", lambda s: got.append(len(s.payload.to_bytes())))
    deadline = time.monotonic() + 10.0
    while not got and time.monotonic() < deadline:
        a.put("t/x", b"x" * 65536)
        time.sleep(0.05)
    print(len(got), flush=True)
    os._exit(0)  # no session close: what a killed process leaves is what stays
    """
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.skipif(not SHM.is_dir(), reason="no /dev/shm on this system")
def test_a_process_cut_off_after_large_puts_leaves_no_zenoh_segment() -> None:
    before = {p.name for p in SHM.glob("*.zenoh")}
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(_free_port())],
        capture_output=True,
        text=True,
        timeout=30,
        check=True,
    )
    assert int(out.stdout.split()[-1]) >= 1  # 64 KiB payloads went through
    left = {p.name for p in SHM.glob("*.zenoh")} - before
    for name in left:  # do not leave them to the next run either
        (SHM / name).unlink(missing_ok=True)
    assert not left

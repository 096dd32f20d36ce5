"""Run a ROS 2 scenario inside a private network namespace (only loopback up).

DDS discovers peers by multicast: a test that starts a DDS participant must never reach the
machine's network. Every scenario runs as ``unshare -n -m`` (root; ``unshare -r -n -m``
otherwise): its own network namespace with only ``lo`` up, and its own ``/dev/shm`` (a
tmpfs of the scenario's mount namespace), so Fast DDS's shared-memory files vanish with it.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
SETUP = "mount -t tmpfs -o size=256m tmpfs /dev/shm && ip link set lo up"


def _prefix() -> list[str]:
    unshare = shutil.which("unshare") or "unshare"
    return [unshare, "-n", "-m"] if os.geteuid() == 0 else [unshare, "-r", "-n", "-m"]


@functools.cache
def netns_unavailable() -> str | None:
    """Why no private network namespace can be made here, or None if it can."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "unshare or ip (util-linux, iproute2) is not installed"
    try:
        r = subprocess.run(
            [*_prefix(), "sh", "-c", SETUP + " && ip -o link show up"],
            capture_output=True, text=True, timeout=20,
        )  # fmt: skip
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"unshare failed: {e}"
    if r.returncode != 0:
        return f"cannot make a private network namespace: {r.stderr.strip()[:200]}"
    return None


@functools.cache
def rclpy_missing() -> str | None:
    """Why rclpy cannot be used (the ros2 extra is not installed), or None."""
    r = subprocess.run(
        [sys.executable, "-c", "import rclpy, sensor_msgs.msg, nav_msgs.msg, rosgraph_msgs.msg"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    return None if r.returncode == 0 else "rclpy is not installed (pip install 'fawkes-py[ros2]')"


def run_in_netns(argv: list[str], timeout: float = 50.0) -> dict[str, Any]:
    """Run ``python argv...`` (cwd: the repository) in a fresh namespace; its last JSON line.

    Raises:
        AssertionError: If it fails or prints no JSON result (with its output).
    """
    cmd = " ".join(["exec", sys.executable, *(f"'{a}'" for a in argv)])
    env = dict(os.environ, PYTHONPATH=f"{REPO / 'src'}:{REPO}", PYTHONUNBUFFERED="1")
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
    r = subprocess.run(
        [*_prefix(), "sh", "-c", f"{SETUP} && {cmd}"],
        capture_output=True, text=True, timeout=timeout, cwd=REPO, env=env,
    )  # fmt: skip
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
    assert r.returncode == 0 and lines, (
        f"scenario {argv} failed (rc {r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    )
    result: dict[str, Any] = json.loads(lines[-1])
    return result

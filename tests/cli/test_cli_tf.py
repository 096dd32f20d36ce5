"""End to end: ``fawkes tf frames`` and ``fawkes tf echo`` against a running instance."""

from __future__ import annotations

import json
import math
import textwrap
from typing import Any

import pytest
from _cli_support import Env, Instance, one_error_line

pytestmark = pytest.mark.multiprocess

TF_PLUGIN = textwrap.dedent(
    """
    from fawkes.aspect import BlockedTimingAspect, TransformAspect, TransformAspectMode
    from fawkes.aspect import WakeupHook
    from fawkes.core import Thread
    from fawkes.plugin import Plugin
    from fawkes.clock import Time
    from fawkes.tf import StampedTransform, Transform


    class TfThread(Thread, BlockedTimingAspect, TransformAspect):
        wakeup_hook = WakeupHook.SENSOR_ACQUIRE
        tf_mode = TransformAspectMode.ONLY_PUBLISHER

        def init(self):
            rot = Transform.create((1.0, 2.0, 0.0), (0, 0, 0.7071067811865476, 0.7071067811865476))
            self.tf_publisher.send_transform(StampedTransform("map", "odom", Time(), rot, True))
            self.x = 0.0

        def loop(self):
            self.x = min(self.x + 0.01, 5.0)
            self.tf_publisher.send("odom", "base_link", (self.x, 0.0, 0.0))


    class TfPlugin(Plugin):
        description = "test: publishes map -> odom -> base_link"

        def threads(self):
            return [TfThread("TfThread")]
    """
)


@pytest.fixture(scope="module")
def robot(menv: Env) -> Instance:
    (menv.plugin_dir / "tfpub.py").write_text(TF_PLUGIN)
    return menv.start("-p", "tfpub", name="tfrobot")


def test_tf_frames_lists_the_tree(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("tf", "frames", "--json")
    assert r.returncode == 0, r.stderr
    rows = {(x["frame"], x["child_frame"]): x for x in json.loads(r.stdout)}
    assert set(rows) == {("map", "odom"), ("odom", "base_link")}
    assert rows[("map", "odom")]["publisher"] == "TfThread"
    assert math.isclose(rows[("map", "odom")]["yaw"], math.pi / 2)
    assert rows[("map", "odom")]["static"] and not rows[("odom", "base_link")]["static"]
    r = menv.fawkes("tf", "frames")
    assert r.returncode == 0, r.stderr
    lines = [line.split() for line in r.stdout.splitlines() if line.strip()]
    [row] = [line for line in lines if line[:2] == ["map", "odom"]]
    assert row[2:7] == ["[1.000,", "2.000,", "0.000]", "1.571", "static"]
    assert row[7] == "TfThread"


def test_tf_echo_composes_the_chain(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("tf", "echo", "map", "base_link", "--count", "2", "--interval", "0.2", "--json")
    assert r.returncode == 0, r.stderr
    results: list[dict[str, Any]] = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(results) == 2
    for res in results:
        x, y, z = res["translation"]
        # base_link at (s, 0) in odom, odom rotated 90° at (1, 2) in map: (1, 2 + s); s stops
        # at 5, where the rotation's rounding may give 7.000000000000001
        assert math.isclose(x, 1.0, abs_tol=1e-6) and 2.0 < y <= 7.0 + 1e-9 and z == 0.0
        assert math.isclose(res["yaw"], math.pi / 2)
    assert results[1]["time"] > results[0]["time"]
    r = menv.fawkes("tf", "echo", "map", "base_link", "--count", "1")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("map <- base_link at ")
    assert "rpy [0.000, 0.000, 1.571]" in r.stdout


def test_tf_echo_unknown_frame_is_one_clear_line(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("tf", "echo", "map", "gripper", "--count", "1")
    line = one_error_line(r)
    assert "unknown frame 'gripper'" in line and "base_link, map, odom" in line

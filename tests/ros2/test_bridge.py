"""The ros2 plugin against real rclpy nodes, each scenario in a private network namespace.

Each test runs one scenario of ``_scenarios.py`` in its own ``unshare -n -m`` process (only
loopback up, a private ``/dev/shm``): the fawkes-py Application with the plugin, and a plain
rclpy node in a child process. They take a few seconds each (DDS discovery, two interpreters
importing rclpy), hence ``slow``.
"""

from __future__ import annotations

import math
from typing import Any

import pytest

from ros2._netns import netns_unavailable, rclpy_missing, run_in_netns

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]


@pytest.fixture(scope="module")
def ready() -> None:
    reason = rclpy_missing() or netns_unavailable()
    if reason:
        pytest.skip(f"needs rclpy and a private network namespace: {reason}")


@pytest.fixture(scope="module")
def demo(ready: None) -> dict[str, Any]:
    result = run_in_netns(["tests/ros2/_scenarios.py", "demo"], timeout=110)
    assert "error" not in result, result.get("error")
    return result


def test_scan_reaches_an_rclpy_subscriber_with_the_interface_values_and_stamp(
    demo: dict[str, Any],
) -> None:
    assert demo["count/scan"] >= 5
    scan, bb = demo["scan"], demo["bb_scan"]
    assert scan["stamp"] == bb["stamp"]  # the write time of the last scan
    assert scan["frame"] == "laser"  # the laser interface's own frame (the demo's tf frame)
    assert len(scan["ranges"]) == 360
    assert scan["ranges"] == pytest.approx(bb["distances"])
    assert any(math.isinf(r) for r in scan["ranges"]) or all(r > 0 for r in scan["ranges"])
    assert scan["angle_increment"] == pytest.approx(math.radians(1.0))


def test_odom_and_amcl_pose_carry_the_interface_poses(demo: dict[str, Any]) -> None:
    odom, bb = demo["odom"], demo["bb_odom"]
    assert odom["stamp"] == bb["stamp"]
    assert (odom["frame"], odom["child_frame"]) == ("odom", "base_link")
    assert odom["pose"]["position"] == pytest.approx(bb["translation"])
    assert odom["pose"]["orientation"] == pytest.approx(bb["rotation"])
    pose, bbp = demo["amcl_pose"], demo["bb_pose"]
    assert pose["stamp"] == bbp["stamp"]
    assert pose["frame"] == "map"
    assert pose["pose"]["position"] == pytest.approx(bbp["translation"])
    assert pose["pose"]["position"][:2] == pytest.approx([2.0, 7.25], abs=0.2)  # the start


def test_map_is_latched_and_clock_follows_the_sim(demo: dict[str, Any]) -> None:
    grid = demo["map"]
    assert grid is not None, "/map (transient-local) never arrived"
    assert grid["frame"] == "map"
    assert grid["cells"] == grid["width"] * grid["height"] > 1000
    assert grid["occupied"] > 0 and grid["free"] > grid["occupied"]
    clock = demo["clock"]["stamp"]
    assert demo["count/clock"] >= 5
    assert clock[0] + clock[1] / 1e9 == pytest.approx(demo["sim_now"], abs=0.01)


def test_cmd_vel_from_rclpy_turns_the_simulated_robot(demo: dict[str, Any]) -> None:
    assert demo["cmd_vel"]["des_omega"] == pytest.approx(0.8, abs=1e-6)
    assert demo["cmd_vel"]["turned"] > 0.3  # radians, counter-clockwise as commanded


def test_goal_pose_drives_the_robot_to_the_goal(demo: dict[str, Any]) -> None:
    goal = demo["goal"]
    assert goal["final"] and goal["error_code"] == 0, goal
    assert goal["dest"] == pytest.approx([5.0, 7.25])
    assert goal["pose"] == pytest.approx([5.0, 7.25], abs=0.35)
    plans = demo["plan"]["recent"]
    assert any(p["points"] and p["points"][-1] == pytest.approx([5.0, 7.25]) for p in plans)
    assert all(p["frame"] == "map" for p in plans)


def test_json_bridge_both_ways_and_status(ready: None) -> None:
    r = run_in_netns(["tests/ros2/_scenarios.py", "json_bridge"], timeout=110)
    got = r["received"]
    assert got is not None, "no JSON update arrived"
    assert (got["type"], got["id"]) == ("TestInterface", "Bridge 1")
    assert got["fields"]["test_int"] == r["written"]["test_int"]
    assert got["fields"]["test_string"] == r["written"]["test_string"]
    assert got["timestamp"] == pytest.approx(r["stamp"])
    assert r["messages"] == [{"type": "SetTestIntMessage", "test_int": 4711}]
    assert r["initial"] == [1, 0]  # bridged with a writer: its current state went out at once
    topics = {t["topic"]: t for t in r["status"]["topics"]}
    out = topics["/fawkes/TestInterface/Bridge_1"]
    assert out["direction"] == "out" and out["count"] >= 1
    back = topics["/fawkes/TestInterface/Bridge_1/messages"]
    assert back["count"] == 2 and back["dropped"] == 1
    assert "NoSuchMessage" in back["last_error"]
    assert r["status"]["discovery_range"] == "LOCALHOST"
    assert r["status"]["domain_id"] == 42
    assert "/fawkes" in r["graph"]["nodes"]
    web = r["web"]  # the web view's ROS 2 page and its data
    assert {t["topic"] for t in web["api"]["topics"]} == set(topics)
    assert web["api"]["node"] == "/fawkes" and web["page_fetches_api"]
    assert web["nav"] == [["ROS 2", "/ros2/"]]


def test_unload_and_reload_leave_no_participant_thread_or_file(ready: None) -> None:
    r = run_in_netns(["tests/ros2/_scenarios.py", "reload"], timeout=110)
    cycles = r["cycles"]
    assert len(cycles) == 3
    for c in cycles:
        assert c["seen"] and c["gone"], c  # the node appears in the graph and leaves it
        assert c["threads_loaded"] > c["threads_after"]
        assert c["thread_names"] == ["MainThread"]
    assert len({c["fds"] for c in cycles}) == 1
    # No participant's files pile up: Fast DDS removes a closed participant's port segments
    # lazily, so one cycle may still list one the next has not, but no cycle adds files and
    # the participant segments stay the same.
    sizes = [len(c["shm"]) for c in cycles]
    assert sizes[-1] <= max(sizes[:-1]), sizes
    participants = [{f for f in c["shm"] if not f.startswith("fastdds_port")} for c in cycles]
    assert all(p == participants[0] for p in participants), participants

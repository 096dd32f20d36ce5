"""End to end: ``fawkes record`` from a running instance, ``fawkes replay`` into another one
and into a fresh (standalone) one; the config keys are restored afterwards."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from _cli_support import Env, Instance, one_error_line

from fawkes.plugins._mcap import read_flushed

pytestmark = pytest.mark.multiprocess

UID = "TestInterface::Example"


@pytest.fixture(scope="module")
def robot(menv: Env) -> Instance:
    return menv.start("-p", "examples", name="recrobot")


@pytest.fixture(scope="module")
def recording(menv: Env, robot: Instance) -> Path:
    out = menv.root / "rec" / "examples.mcap"
    r = menv.fawkes(
        "record",
        "-o",
        str(out),
        "-i",
        "TestInterface::*",
        "--duration",
        "1.5",
        "--name",
        "recrobot",
    )
    assert r.returncode == 0, r.stderr
    assert UID in r.stdout and "recorded " in r.stdout
    return out


def test_record_writes_the_chosen_interfaces(menv: Env, recording: Path) -> None:
    msgs = list(read_flushed(recording))
    assert msgs and {m.topic for m in msgs} == {UID}
    counts = [m.values()["test_uint"] for m in msgs]
    assert counts == sorted(counts) and counts[-1] > counts[0]  # the counter ran on
    # the bblogger keys are gone again, the plugin is unloaded
    r = menv.fawkes("config", "get", "/fawkes/bblogger/file", "--name", "recrobot")
    assert r.returncode != 0
    r = menv.fawkes("plugin", "list", "--loaded", "--json", "--name", "recrobot")
    assert [p["name"] for p in json.loads(r.stdout)] == ["examples"]


def test_replay_into_a_running_instance_needs_free_interfaces(
    menv: Env, robot: Instance, recording: Path
) -> None:
    # the examples plugin writes the recorded interface: replay cannot take it over
    r = menv.fawkes("replay", str(recording), "--name", "recrobot")
    line = one_error_line(r)
    assert "bblogreplay" in line and "writer" in line
    target = menv.start(name="replaytarget")
    r = menv.fawkes("replay", str(recording), "--rate", "4", "--name", "replaytarget")
    assert r.returncode == 0, r.stderr
    assert "replayed (one pass of)" in r.stdout
    n = len(list(read_flushed(recording)))
    r = menv.fawkes("log", "--name", "replaytarget", "--json")
    texts = [json.loads(line)["message"] for line in r.stdout.splitlines()]
    assert any(f"replaying {n} messages of 1 interfaces" in t for t in texts), texts
    r = menv.fawkes("config", "get", "/fawkes/bblogreplay/file", "--name", "replaytarget")
    assert r.returncode != 0
    target.stop()


def test_replay_standalone(menv: Env, recording: Path) -> None:
    r = menv.fawkes("replay", "--standalone", "--fast", str(recording))
    assert r.returncode == 0, r.stderr
    n = len(list(read_flushed(recording)))
    assert f"{n} messages written to the blackboard" in r.stdout


def test_record_and_replay_errors_are_one_line(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("record", "-o", "x.mcap", "-i", "nocolons", "--name", "recrobot")
    assert "TYPE::ID" in one_error_line(r)
    r = menv.fawkes("replay", str(menv.root / "missing.mcap"), "--standalone")
    assert "no such file" in one_error_line(r)
    r = menv.fawkes("replay", str(menv.root / "missing.mcap"), "--rate", "0")
    assert "--rate must be positive" in one_error_line(r)

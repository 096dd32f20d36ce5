"""End to end: ``fawkes run -p examples`` as a subprocess, the tools against it from outside.

One instance (``-p examples,marker``) serves every test of this module; the tests that stop
instances or start broken ones are in ``test_cli_run.py``.
"""

from __future__ import annotations

import json
import signal
from typing import Any

import pytest
from _cli_support import Env, Instance, one_error_line, wait_until

pytestmark = pytest.mark.multiprocess

UID = "TestInterface::Example"


@pytest.fixture(scope="module")
def robot(menv: Env) -> Instance:
    return menv.start("-p", "examples,marker", name="robot")


def _json(menv: Env, *args: str) -> Any:
    r = menv.fawkes(*args, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def _fields(menv: Env) -> dict[str, Any]:
    return {f["name"]: f["value"] for f in _json(menv, "bb", "show", UID)["fields"]}


# ---------------------------------------------------------------------------- plugins


def test_plugin_list(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("plugin", "list")
    assert r.returncode == 0, r.stderr
    lines = {line.split()[0]: line for line in r.stdout.splitlines() if line.strip()}
    assert "Plugin" in lines and "Loaded" in lines["Plugin"]
    assert lines["examples"].split()[1] == "yes"
    assert lines["marker"].split()[1:3] == ["yes", "2"]
    assert "cannot be imported" in lines["broken"]
    rows = {p["name"]: p for p in _json(menv, "plugin", "list")}
    assert rows["examples"]["loaded"] is True
    assert "ExampleWriterThread" in rows["examples"]["threads"]
    assert len(rows["examples"]["threads"]) == 10
    assert rows["broken"]["loaded"] is False
    loaded = [p["name"] for p in _json(menv, "plugin", "list", "--loaded")]
    assert loaded == ["examples", "marker"]


def test_plugin_unload_load_reload(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("plugin", "unload", "marker")
    assert (r.returncode, r.stdout.strip()) == (0, "unloaded marker"), r.stderr
    assert (menv.marker_dir / "MarkerAct.finalized").exists()
    (menv.marker_dir / "MarkerAct.finalized").unlink()
    (menv.marker_dir / "MarkerSense.finalized").unlink()
    r = menv.fawkes("plugin", "unload", "marker")
    assert (r.returncode, r.stdout.strip()) == (0, "marker was not loaded")
    r = menv.fawkes("plugin", "load", "marker")
    assert r.returncode == 0 and r.stdout.startswith("loaded marker"), r.stderr
    r = menv.fawkes("plugin", "reload", "marker")
    assert (r.returncode, r.stdout.strip()) == (0, "reloaded marker"), r.stderr
    assert (menv.marker_dir / "MarkerSense.finalized").exists()  # the old threads went
    loaded = [p["name"] for p in _json(menv, "plugin", "list", "--loaded")]
    assert loaded == ["examples", "marker"]


# ---------------------------------------------------------------------------- blackboard


def test_bb_list(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("bb", "list")
    assert r.returncode == 0, r.stderr
    [row] = [line for line in r.stdout.splitlines() if line.strip().startswith(UID)]
    assert "ExampleWriterThread" in row and "ExampleReaderThread" in row
    rows = _json(menv, "bb", "list")
    [info] = [i for i in rows if i["uid"] == UID]
    assert info["writer"] == "ExampleWriterThread" and info["has_writer"] is True
    assert info["readers"] == ["ExampleReaderThread"]
    assert _json(menv, "bb", "list", "Nope*::*") == []
    assert [i["uid"] for i in _json(menv, "bb", "list", "Test*::Ex*")] == [UID]


def test_bb_send_and_show(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("bb", "send", UID, "SetTestIntMessage", "test_int=5")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"sent SetTestIntMessage to {UID} (message id ")
    assert wait_until(lambda: _fields(menv)["test_int"] == 5)
    r = menv.fawkes("bb", "show", UID)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"{UID}  hash ")
    assert "writer: ExampleWriterThread" in r.stdout
    rows = {line.split()[0]: line.split() for line in r.stdout.splitlines() if line.strip()}
    assert rows["test_int"][1:] == ["int32", "5"]
    assert rows["test_string"][1] == "string"
    assert "SetTestIntMessage" in r.stdout
    data = _json(menv, "bb", "show", UID)
    assert data["readers"] == ["ExampleReaderThread"]  # the tool's reader is gone again
    # the counter keeps counting: the instance runs on
    first = _fields(menv)["test_uint"]
    assert wait_until(lambda: _fields(menv)["test_uint"] > first)


def test_bb_send_string_and_json_output(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("bb", "send", UID, "SetTestString", "test_string=hi there", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["message"] == "SetTestStringMessage"
    assert wait_until(lambda: _fields(menv)["test_string"] == "hi there")


def test_bb_watch(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("bb", "watch", UID, "--count", "2", "--json")
    assert r.returncode == 0, r.stderr
    updates = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(updates) == 2
    counts = [{f["name"]: f["value"] for f in u["fields"]}["test_uint"] for u in updates]
    assert counts[1] > counts[0]
    r = menv.fawkes("bb", "watch", UID, "--count", "1")
    assert r.returncode == 0 and "test_uint=" in r.stdout and "test_int=" in r.stdout


def test_bb_watch_stops_on_ctrl_c(menv: Env, robot: Instance) -> None:
    proc = menv.popen("bb", "watch", UID)
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()
        assert "test_uint=" in first
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
    assert proc.returncode == 0
    assert "Traceback" not in err


# ---------------------------------------------------------------------------- config


def test_config_on_the_instance(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("config", "set", "/test/value", "3")
    assert (r.returncode, r.stdout.strip()) == (0, "/test/value = 3  (uint, host value)")
    r = menv.fawkes("config", "get", "/test/value")
    assert r.stdout.strip() == "/test/value = 3  (uint, host value)"
    assert _json(menv, "config", "get", "/test/marker_dir")["is_default"] is True
    rows = {e["path"]: e for e in _json(menv, "config", "list", "/test/")}
    assert set(rows) == {"/test/marker_dir", "/test/value"}
    r = menv.fawkes("config", "list", "/test/")
    assert "/test/value" in r.stdout and "host" in r.stdout and "Layer" in r.stdout
    r = menv.fawkes("config", "erase", "/test/value")
    assert (r.returncode, r.stdout.strip()) == (0, "erased /test/value")
    r = menv.fawkes("config", "erase", "/test/value")
    assert r.stdout.strip() == "/test/value has no host value (and no default)"
    r = menv.fawkes("config", "set", "/test/marker_dir", "'5'")
    assert r.returncode == 0 and '"5"' in r.stdout
    r = menv.fawkes("config", "erase", "/test/marker_dir")
    assert "the default shows again" in r.stdout and str(menv.marker_dir) in r.stdout


def test_config_watch(menv: Env, robot: Instance) -> None:
    proc = menv.popen("config", "watch", "/test/watched", "--count", "1", "--json")
    try:
        i = 0

        def changed() -> bool:
            nonlocal i
            i += 1
            menv.fawkes("config", "set", "/test/watched", str(i))
            return proc.poll() is not None

        assert wait_until(changed, timeout=30.0, interval=0.2)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    event = json.loads(out)
    assert event["path"] == "/test/watched" and event["change"] == "set"
    assert event["type"] == "uint"


# ---------------------------------------------------------------------------- log, stats


def test_log(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("log", "-n", "200")
    assert r.returncode == 0, r.stderr
    assert "INFO fawkes: instance robot running" in r.stdout
    records = [json.loads(line) for line in menv.fawkes("log", "--json").stdout.splitlines()]
    assert records and all({"time", "level", "component", "message"} <= set(d) for d in records)
    assert [d["time"] for d in records] == sorted(d["time"] for d in records)
    r = menv.fawkes("log", "--level", "error", "--json")
    assert all(json.loads(line)["level"] == "ERROR" for line in r.stdout.splitlines())


def test_log_follow(menv: Env, robot: Instance) -> None:
    # --count 3: a main-loop warning of a loaded machine may come in between
    proc = menv.popen("log", "-f", "-n", "0", "--count", "3", "--level", "info")
    try:
        n = 100

        def logged() -> bool:
            nonlocal n
            n += 1
            menv.fawkes("bb", "send", UID, "SetTestIntMessage", f"test_int={n}")
            return proc.poll() is not None

        assert wait_until(logged, timeout=30.0, interval=0.2)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert "INFO ExampleWriterThread: test_int = " in out


def test_stats(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("stats")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("instance robot: main loop running, threaded executor")
    for word in ("WORLDSTATE", "ExampleWriterThread", "examples", "blackboard:"):
        assert word in r.stdout
    s = _json(menv, "stats")
    assert s["mainloop"]["iterations"] > 0
    assert [p["name"] for p in s["plugins"]["loaded"]] == ["examples", "marker"]


# ---------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["plugin", "load", "nosuch"], ["unknown plugin 'nosuch'"]),
        (["plugin", "load", "broken"], ["plugin 'broken'", "SyntaxError"]),
        (["plugin", "unload", "nosuch"], ["unknown plugin 'nosuch'"]),
        (["config", "set", "/test/marker_dir", "5"], ["/test/marker_dir", "string", "uint"]),
        (["config", "set", "/test/x", "{a: 1}"], ["not a scalar or a list"]),
        (["config", "get", "/no/such"], ["/no/such", "not found"]),
        (["config", "get", "no/slash"], ["'no/slash'", "does not start with '/'"]),
        (["config", "list", "bad"], ["'bad'"]),
        (["bb", "send", UID, "SetTestIntMessage", "test_int=abc"], ["test_int", "'abc'"]),
        (["bb", "send", UID, "SetTestIntMessage", "test_int=1e99"], ["test_int"]),
        (["bb", "send", UID, "SetTestIntMessage", "nofield=1"], ["nofield", "test_int"]),
        (["bb", "send", UID, "SetTestIntMessage", "test_int"], ["FIELD=VALUE"]),
        (["bb", "send", UID, "NoSuchMessage"], ["NoSuchMessage", "SetTestIntMessage"]),
        (["bb", "show", "TestInterface::Nope"], ["no interface TestInterface::Nope"]),
        (["bb", "show", "TestInterface"], ["TYPE::ID", "'TestInterface'"]),
        (["bb", "watch", "TestInterface::Nope", "--count", "1"], ["TestInterface::Nope"]),
        (["plugin", "list", "--name", "other"], ["no fawkes instance named 'other'", "robot"]),
        (["plugin", "list", "--name", "../x"], ["invalid instance name"]),
        (["plugin", "list", "-r", "host:port"], ["remote 'host:port'", "HOST[:PORT]"]),
        (["log", "--level", "loud"], ["unknown log level 'loud'"]),
    ],
)
def test_bad_input_is_one_line_and_the_instance_keeps_running(
    menv: Env, robot: Instance, args: list[str], needles: list[str]
) -> None:
    line = one_error_line(menv.fawkes(*args))
    assert line.startswith("fawkes: error: ")
    for needle in needles:
        assert needle in line
    assert robot.proc.poll() is None
    r = menv.fawkes("plugin", "list", "--loaded", "--json")
    assert r.returncode == 0, r.stderr
    assert "examples" in [p["name"] for p in json.loads(r.stdout)]


def test_usage_errors(menv: Env, robot: Instance) -> None:
    r = menv.fawkes("bb", "show")
    assert r.returncode == 2
    assert "required" in one_error_line(r)
    r = menv.fawkes("config", "set", "/a", "1", "--type", "complex")
    assert r.returncode == 2 and "invalid choice" in one_error_line(r)


def test_config_set_wrong_type_changes_nothing(menv: Env, robot: Instance) -> None:
    one_error_line(menv.fawkes("config", "set", "/test/marker_dir", "5"))
    assert _json(menv, "config", "get", "/test/marker_dir")["value"] == str(menv.marker_dir)


def test_no_instance_running(menv: Env, robot: Instance, tmp_path: Any) -> None:
    env = {**menv.env, "XDG_RUNTIME_DIR": str(tmp_path)}
    for args in (["plugin", "list"], ["bb", "list"], ["log"], ["stats"], ["config", "get", "/a"]):
        line = one_error_line(menv.fawkes(*args, env=env))
        assert "no fawkes instance is running" in line and "fawkes run" in line


def test_two_instances_need_a_name(menv: Env, robot: Instance) -> None:
    other = menv.start("-p", "marker", name="other")
    try:
        line = one_error_line(menv.fawkes("plugin", "list"))
        assert "several fawkes instances are running (other, robot)" in line
        r = menv.fawkes("plugin", "list", "--name", "other", "--loaded", "--json")
        assert [p["name"] for p in json.loads(r.stdout)] == ["marker"]
        # the same name twice is refused, and the first one keeps running
        dup = menv.fawkes(
            "run",
            "--name",
            "other",
            "--config-dir",
            str(menv.config_dir),
            "--config-db",
            str(menv.db),
        )
        line = one_error_line(dup)
        assert "an instance named 'other' is already running" in line and "other.sock" in line
        assert other.proc.poll() is None
    finally:
        assert other.stop() == 0
    r = menv.fawkes("plugin", "list", "--json")
    assert r.returncode == 0, r.stderr


def test_instance_output_has_no_traceback(menv: Env, robot: Instance) -> None:
    assert robot.proc.poll() is None
    assert "Traceback" not in robot.stderr.read_text()


def test_help_lists_every_tool(menv: Env) -> None:
    r = menv.fawkes("--help")
    for tool in ("run", "plugin", "bb", "config", "log", "stats", "iface"):
        assert tool in r.stdout
    assert "fawkes-py" in menv.fawkes("--version").stdout


def test_bb_send_ids_count_up_and_name_the_sender(menv: Env, robot: Instance) -> None:
    ids: list[int] = []
    senders: list[str] = []
    for n in (1, 2):
        r = menv.fawkes("bb", "send", UID, "SetTestInt", f"test_int={n}")
        assert r.returncode == 0, r.stderr
        head, _, tail = r.stdout.strip().partition("(message id ")
        assert head == f"sent SetTestIntMessage to {UID} "
        msgid, _, sender = tail.rstrip(")").partition(", sender ")
        ids.append(int(msgid))
        senders.append(sender)
    assert ids[1] == ids[0] + 1  # one reader kept by the instance: ids count up
    assert senders[0] == senders[1] and senders[0].startswith("fawkes-control ")
    # the kept reader is not counted as a reader of the interface
    [info] = [i for i in _json(menv, "bb", "list") if i["uid"] == UID]
    assert info["readers"] == ["ExampleReaderThread"]


def test_bb_send_without_arguments_names_only_what_is_required(menv: Env) -> None:
    r = menv.fawkes("bb", "send")
    assert r.returncode == 2
    line = one_error_line(r)
    assert "TYPE::ID, MESSAGE" in line and "FIELD=VALUE" not in line

"""Replay of the recorded C++ conversations against the fawkes-py ``fawkesnet`` server.

For every scenario of ``../shared/fawkes-wire`` the recorded client frames go to a fawkes-py
server set up like the recorded Fawkes (same plugin names and behaviour, the corpus XML, the
config values that are read), and every reply must equal the recorded one: same component
and message ids in the same order per connection, same payload layout and values. Fields that
legitimately differ, and frames where fawkes-py deliberately does better than Fawkes 1.3, are
listed per scenario below with the reason.
"""

from __future__ import annotations

from typing import Any

from fawkes.config import Configuration
from fawkes.netcomm import BBMsg, ComponentId
from fawkes.netcomm.bb_messages import (
    InterfaceListMessage,
    InterfaceMessageMessage,
    OpenSuccessMessage,
)
from fawkes.netcomm.config_messages import ConfigListMessage, ConfigValueMessage
from fawkes.netcomm.dialect import Dialect, serial_to_u32
from fawkes.netcomm.log_messages import LogMessage
from fawkes.netcomm.plugin_messages import PluginAvailListMessage, PluginListMessage

from ._fixtures import fawkes_app, fawkesnet_server
from ._recordings import RecFrame, load, require_recordings
from ._replay import Deviation, Extra, Plan, Replay

require_recordings()


def _run(scenario: str, plan: Plan, *plugins: str, config: Configuration | None = None) -> Replay:
    with fawkes_app(*plugins, config=config) as (app, port):
        replay = Replay(port, fawkesnet_server(app), load(scenario))
        replay.run(plan)
    expected = sum(1 for f in load(scenario) if f.dir == "s2c")
    skipped = sum(1 for d in plan.deviations.values() if d.check is None)
    assert replay.compared == expected - skipped
    return replay


# ---------------------------------------------------------------------- plugins


def _avail_list(replay: Replay, rec: RecFrame) -> None:
    # The list holds what is installed: the seven recorded plugins (registered here with the
    # recorded descriptions) plus fawkes-py's bundled plugins (fawkesnet itself among them).
    got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
    assert isinstance(got, PluginAvailListMessage)
    recorded = PluginAvailListMessage.decode(rec.payload)
    assert set(recorded.entries) <= set(got.entries)
    assert any(name == "fawkesnet" for name, _ in got.entries)


def _loaded_list(replay: Replay, rec: RecFrame) -> None:
    # In fawkes-py the network server is itself a plugin (fawkesnet, loaded first); in C++
    # it is part of the main application. The rest is the recorded list.
    got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
    assert isinstance(got, PluginListMessage)
    assert got.names == ("fawkesnet", *PluginListMessage.decode(rec.payload).names)


def test_plugins() -> None:
    loaded = Deviation("fawkesnet is a loaded plugin in fawkes-py", _loaded_list)
    plan = Plan(
        deviations={
            1: loaded,
            3: Deviation("the available plugins are this installation's", _avail_list),
            11: loaded,
            46: loaded,
        }
    )
    _run("plugins", plan)


# ---------------------------------------------------------------------- blackboard


def test_bb_list() -> None:
    _run("bb_list", Plan(), "example")


def test_bb_events() -> None:
    _run("bb_events", Plan())


def _message_to_writer(replay: Replay, rec: RecFrame) -> None:
    # fawkes-py stamps the time of enqueueing into the message (SPEC §4); the C++ proxy
    # leaves the two leading timestamp fields zero. Everything else is as recorded.
    got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
    assert isinstance(got, InterfaceMessageMessage)
    exp = InterfaceMessageMessage.decode(rec.payload)
    assert exp.data[:16] == bytes(16) and got.data[:16] != bytes(16)
    replay.match(exp.serial, got.serial, "serial")
    replay.match(exp.source, got.source, "source")
    assert (got.msg_type, got.msgid, got.hops, got.data[16:]) == (
        exp.msg_type,
        exp.msgid,
        exp.hops,
        exp.data[16:],
    )


def test_bb_rw() -> None:
    stamped = Deviation("time enqueued stamped by fawkes-py", _message_to_writer)
    _run("bb_rw", Plan(deviations={33: stamped, 35: stamped, 37: stamped}), "example")


def _list_without_leaks(ids_and_readers: dict[str, tuple[bool, int]]) -> Any:
    def check(replay: Replay, rec: RecFrame) -> None:
        got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
        assert isinstance(got, InterfaceListMessage)
        assert {e.id: (e.has_writer, e.num_readers) for e in got.entries} == ids_and_readers
        recorded = {e.id: e for e in InterfaceListMessage.decode(rec.payload).entries}
        for e in got.entries:
            assert (e.type, e.hash) == (recorded[e.id].type, recorded[e.id].hash)

    return check


def _open_success_readers(n: int) -> Any:
    def check(replay: Replay, rec: RecFrame) -> None:
        got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
        exp = replay.frames[rec.index]
        from fawkes.netcomm.bb_messages import OpenSuccessMessage

        recorded = OpenSuccessMessage.decode(exp.payload)
        replay.match(recorded.serial, got.serial, "serial")
        assert (got.has_writer, got.num_readers, got.data) == (True, n, recorded.data)

    return check


def test_bb_errors() -> None:
    leak = "fixed upstream leak: a hash mismatch opens nothing"
    plan = Plan(
        deviations={
            13: Deviation(leak + " (no READER_ADDED for a reader that was never opened)"),
            15: Deviation(leak + " (no INTERFACE_CREATED for HashW)"),
            16: Deviation(leak + " (no INTERFACE_CREATED for HashW)"),
            17: Deviation(leak + " (no INTERFACE_CREATED for HashW)"),
            20: Deviation(leak + ": ErrW has 1 reader, not 2", _open_success_readers(1)),
            26: Deviation(
                leak + ": no HashW, ErrW has 1 reader",
                _list_without_leaks({"Test": (True, 1), "ErrW": (True, 1)}),
            ),
            30: Deviation(
                leak + ": ErrW is gone with its last instance, HashW never existed",
                _list_without_leaks({"Test": (True, 1)}),
            ),
        },
        extras={
            28: [
                Extra(
                    0,
                    ComponentId.BLACKBOARD,
                    BBMsg.INTERFACE_DESTROYED,
                    "without the leaked reader ErrW is destroyed when A closes it",
                    lambda m: _is_event(m, "TestInterface", "ErrW"),
                )
            ]
        },
    )
    _run("bb_errors", plan, "example")


def _is_event(msg: Any, type_name: str, ident: str) -> None:
    assert (msg.type, msg.id) == (type_name, ident)


# ---------------------------------------------------------------------- config


def _recorded_config() -> Configuration:
    cfg = Configuration()
    cfg.set_uint("/fawkes/mainapp/blackboard_size", 2097152)
    cfg.set_int("/plugins/execution-time-estimator/static/priority", -1)
    cfg.set_float("/plugins/amcl/resolution", 0.05)
    cfg.set_bool("/network/ipv4/enable", True)
    cfg.set_string("/fawkes/agent/name", "fawkes-robot")
    cfg.set_strings(
        "/clips-agent/clips-dirs", ["@BASEDIR@/src/clips-agents", "@BASEDIR@/testagent"]
    )
    cfg.set_floats(
        "/metrics/internal/metrics_requests/buckets",
        [0.005, 0.05, 0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 5.0],
    )
    return cfg


def _config_list(must_have: dict[str, object]) -> Any:
    def check(replay: Replay, rec: RecFrame) -> None:
        # The listing holds this configuration's values, not the recorded robot's 1146.
        got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
        assert isinstance(got, ConfigListMessage)
        values = {e.path: e.value for e in got.entries}
        for path, value in must_have.items():
            assert values[path] == value, path
        recorded = {e.path: e for e in ConfigListMessage.decode(rec.payload).entries}
        for e in got.entries:
            if e.path in recorded:
                assert (e.type, e.is_list) == (recorded[e.path].type, recorded[e.path].is_list)

    return check


def _value(path: str, type_name: str, value: object) -> Any:
    def check(replay: Replay, rec: RecFrame) -> None:
        msgid = {"bool": 33, "string": 34}[type_name]
        got = replay.expect_kind(rec.conn, ComponentId.CONFIGMANAGER, msgid)
        assert got == ConfigValueMessage(path, type_name, value)

    return check


def test_config() -> None:
    fixed = "fixed upstream bug: SET_BOOL/SET_STRING set the value (Fawkes 1.3: INV_VALUE)"
    bool_set = _value("/wiretest/bool", "bool", True)
    string_set = _value("/wiretest/string", "string", "hello wire")
    plan = Plan(
        deviations={
            17: Deviation(
                "config listing of this configuration",
                _config_list({"/fawkes/agent/name": "fawkes-robot"}),
            ),
            40: Deviation(fixed, bool_set),
            42: Deviation(fixed + " (GET after the set)", bool_set),
            46: Deviation(fixed, string_set),
            48: Deviation(fixed + " (GET after the set)", string_set),
            58: Deviation(fixed + " (GET later)", string_set),
            70: Deviation(
                "config listing of this configuration (with the values set meanwhile)",
                _config_list(
                    {
                        "/wiretest/uint": 7,
                        "/wiretest/float": 1.5,
                        "/wiretest/bool": True,
                        "/wiretest/string": "hello wire",
                    }
                ),
            ),
            85: Deviation(fixed + " (GET in the cleanup)", bool_set),
            87: Deviation(fixed + " (GET in the cleanup)", string_set),
        }
    )
    _run("config", plan, config=_recorded_config())


# ---------------------------------------------------------------------- logger


def _exception_lines(replay: Replay, rec: RecFrame) -> None:
    # An exception goes out as one frame per line with the exception bit, as in C++; the
    # text is fawkes-py's own error (the C++ one names its .so file).
    lines: list[LogMessage] = []
    while not lines or "PluginNotFoundError" not in lines[-1].message:
        got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
        assert isinstance(got, LogMessage)
        lines.append(got)
    for line in lines:
        assert (line.level, line.exception, line.component) == (4, True, "PluginNetworkHandler")
    assert "nosuchplugin" in lines[-1].message


def _log_line(replay: Replay, rec: RecFrame) -> None:
    # Same level, flags, component and text; the log time is this run's.
    got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
    exp = LogMessage.decode(rec.payload)
    assert isinstance(got, LogMessage)
    assert (got.level, got.exception, got.component, got.message) == (
        exp.level,
        exp.exception,
        exp.component,
        exp.message,
    )


def test_logger() -> None:
    timed = Deviation("log time of this run", _log_line)
    plan = Plan(
        deviations={
            2: timed,
            6: Deviation("'Loop time exceeded' depends on the machine's timing"),
            8: timed,
            13: timed,
            15: timed,
            16: Deviation("fawkes-py's exception text", _exception_lines),
            17: Deviation("covered by [16]"),
            18: Deviation("covered by [16]"),
        }
    )
    _run("logger", plan)


# ---------------------------------------------------------------------- release 1.3.0


def _run_13(scenario: str, plan: Plan, *plugins: str) -> Replay:
    # The 1.3 endpoint of an instance listening on two ports, one per dialect.
    with fawkes_app(*plugins, dialect=Dialect.V1_3) as (app, port):
        replay = Replay(port, fawkesnet_server(app), load(scenario), Dialect.V1_3)
        replay.run(plan)
    expected = sum(1 for f in load(scenario) if f.dir == "s2c")
    skipped = sum(1 for d in plan.deviations.values() if d.check is None)
    assert replay.compared == expected - skipped
    return replay


def _message_to_writer_13(replay: Replay, rec: RecFrame) -> None:
    # As _message_to_writer, in the 1.3 layout (no source); the msgid the 1.3 reader chose
    # (its serial << 16 | n) is passed on unchanged.
    got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
    assert isinstance(got, InterfaceMessageMessage)
    exp = InterfaceMessageMessage.decode(rec.payload, Dialect.V1_3)
    assert exp.data[:16] == bytes(16) and got.data[:16] != bytes(16)
    replay.match(exp.serial, got.serial, "serial")
    assert (got.msg_type, got.msgid, got.hops, got.data[16:]) == (
        exp.msg_type,
        exp.msgid,
        exp.hops,
        exp.data[16:],
    )


def test_bb_rw_13() -> None:
    stamped = Deviation("time enqueued stamped by fawkes-py", _message_to_writer_13)
    replay = _run_13(
        "bb_rw_1.3", Plan(deviations={27: stamped, 29: stamped, 31: stamped}), "example"
    )
    # u32 serials: five remote instances, each its own stable number
    assert len(replay.serials) == 5
    assert all(serial_to_u32(s) is not None for s in replay.serials.values())


def test_bb_errors_13() -> None:
    leak = "fixed upstream leak: a hash mismatch opens nothing"
    plan = Plan(
        deviations={
            14: Deviation(leak + " (no READER_ADDED for a reader that was never opened)"),
            17: Deviation(leak + " (no INTERFACE_CREATED for HashW)"),
            18: Deviation(leak + " (no INTERFACE_CREATED for HashW)"),
            20: Deviation(leak + " (no INTERFACE_CREATED for HashW)"),
            23: Deviation(leak + ": ErrW has 1 reader, not 2", _open_success_readers_13(1)),
            28: Deviation(
                leak + ": no HashW, ErrW has 1 reader",
                _list_without_leaks({"Test": (True, 1), "ErrW": (True, 1)}),
            ),
            32: Deviation(
                leak + ": ErrW is gone with its last instance, HashW never existed",
                _list_without_leaks({"Test": (True, 1)}),
            ),
        },
        extras={
            30: [
                Extra(
                    0,
                    ComponentId.BLACKBOARD,
                    15,  # INTERFACE_DESTROYED in the 1.3 numbering
                    "without the leaked reader ErrW is destroyed when A closes it",
                    lambda m: _is_event(m, "TestInterface", "ErrW"),
                )
            ]
        },
    )
    _run_13("bb_errors_1.3", plan, "example")


def _open_success_readers_13(n: int) -> Any:
    def check(replay: Replay, rec: RecFrame) -> None:
        got = replay.expect_kind(rec.conn, rec.cid, rec.msgid)
        recorded = OpenSuccessMessage.decode(rec.payload, Dialect.V1_3)
        replay.match(recorded.serial, got.serial, "serial")
        assert (got.has_writer, got.num_readers, got.data) == (True, n, recorded.data)

    return check

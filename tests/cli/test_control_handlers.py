"""Control handlers without sockets: every operation, errors as responses, streams."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fawkes import Application
from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, WakeupHook
from fawkes.config import Configuration
from fawkes.control import (
    OPERATIONS,
    STREAM_OPERATIONS,
    BlackBoardWatch,
    ControlHandlers,
    StreamEnd,
    handle_request,
    jsonable,
)
from fawkes.control.blackboard_ops import READER_OWNER
from fawkes.control.protocol import encode, parse_request
from fawkes.core import Thread
from fawkes.interfaces import TestInterface as TI
from fawkes.plugin import Plugin


class _Writer(Thread, BlockedTimingAspect, BlackBoardAspect):
    """Writes TestInterface::W; applies SetTestIntMessage; counts test_uint."""

    wakeup_hook = WakeupHook.WORLDSTATE

    def __init__(self) -> None:
        super().__init__(name="WriterThread")

    def init(self) -> None:
        self.iface: Any = self.blackboard.open_for_writing(TI, "W")
        self.iface.write()

    def loop(self) -> None:
        for msg in self.iface.messages():
            if isinstance(msg, TI.SetTestIntMessage):
                self.iface.test_int = msg.test_int
        self.iface.test_uint += 1
        self.iface.write()


class _WriterPlugin(Plugin):
    description = "writes TestInterface::W"

    def threads(self) -> list[Thread]:
        return [_Writer()]


@pytest.fixture
def app() -> Iterator[Application]:
    a = Application(Configuration())
    a.plugin_manager.register("writer", _WriterPlugin)
    yield a
    a.stop()


@pytest.fixture
def h(app: Application) -> ControlHandlers:
    return ControlHandlers(app, "unit")


def ok(resp: dict[str, Any]) -> Any:
    assert resp["ok"] is True, resp
    json.dumps(resp, allow_nan=False)  # every response is strict JSON
    return resp["result"]


def err(resp: dict[str, Any]) -> dict[str, Any]:
    assert resp["ok"] is False, resp
    assert "\n" not in resp["error"]["message"]
    return dict(resp["error"])


def call(h: ControlHandlers, op: str, **args: Any) -> dict[str, Any]:
    return h.handle({"op": op, "args": args})


# ---------------------------------------------------------------------------- requests


def test_ping_names_instance_and_operations(h: ControlHandlers) -> None:
    r = ok(call(h, "ping"))
    assert r["instance"] == "unit"
    assert r["protocol"] == 1
    assert set(r["operations"]) == set(OPERATIONS)
    assert STREAM_OPERATIONS <= set(OPERATIONS)


@pytest.mark.parametrize(
    ("request_", "needle"),
    [
        (b"not json", "not valid JSON"),
        (b"[1, 2]", "must be a JSON object"),
        (b'{"args": {}}', "no 'op'"),
        (b'{"op": 5}', "no 'op'"),
        (b'{"op": "ping", "args": [1]}', "'args' must be an object"),
        (b"\xff\xfe", "not valid JSON"),
        (b"[" * 100_000, "nested too deeply"),
    ],
)
def test_malformed_requests_get_bad_request(
    h: ControlHandlers, request_: bytes, needle: str
) -> None:
    e = err(h.handle(request_))
    assert e["kind"] == "BadRequest"
    assert needle in e["message"]


def test_unknown_operation_lists_known_ones(h: ControlHandlers) -> None:
    e = err(call(h, "frobnicate"))
    assert e["kind"] == "BadRequest"
    assert "frobnicate" in e["message"] and "plugin.list" in e["message"]


def test_stream_operation_through_handle_is_refused(h: ControlHandlers) -> None:
    e = err(call(h, "config.watch"))
    assert "stream" in e["message"]


def test_missing_and_mistyped_arguments(h: ControlHandlers) -> None:
    assert "'uid' is missing" in err(call(h, "bb.show"))["message"]
    assert "must be a string" in err(call(h, "bb.show", uid=5))["message"]
    assert "'names'" in err(call(h, "plugin.load", names=""))["message"]
    assert "'fields'" in err(call(h, "bb.send", uid="A::b", message="M", fields=[1]))["message"]
    assert "level" in err(call(h, "log", level="loud"))["message"]
    assert "integer" in err(call(h, "log", n="many"))["message"]
    assert "'text' or 'value'" in err(call(h, "config.set", path="/a"))["message"]


def test_id_is_echoed(h: ControlHandlers) -> None:
    assert h.handle({"op": "ping", "id": 42})["id"] == 42
    assert h.handle({"op": "nope", "id": "x"})["id"] == "x"


def test_handle_request_function(app: Application) -> None:
    assert ok(handle_request(app, b'{"op": "ping"}', "fn"))["instance"] == "fn"


def test_unexpected_exception_is_an_internal_error_response(
    h: ControlHandlers, app: Application, monkeypatch: pytest.MonkeyPatch
) -> None:
    def boom() -> Any:
        raise RuntimeError("kaputt")

    monkeypatch.setattr(app, "statistics", boom)
    e = err(call(h, "stats"))
    assert e["kind"] == "InternalError" and "kaputt" in e["message"]
    assert ok(call(h, "ping"))  # and the handlers still work


# ---------------------------------------------------------------------------- plugins


def test_plugin_list_load_unload_reload(h: ControlHandlers, app: Application) -> None:
    rows = {r["name"]: r for r in ok(call(h, "plugin.list"))}
    assert rows["writer"]["loaded"] is False
    assert rows["writer"]["description"] == "writes TestInterface::W"
    assert ok(call(h, "plugin.load", names="writer"))["loaded"] == ["writer"]
    rows = {r["name"]: r for r in ok(call(h, "plugin.list"))}
    assert rows["writer"]["loaded"] is True
    assert rows["writer"]["threads"] == ["WriterThread"]
    assert ok(call(h, "plugin.reload", name="writer"))["loaded"] is True
    assert ok(call(h, "plugin.unload", name="writer")) == {"name": "writer", "was_loaded": True}
    assert ok(call(h, "plugin.unload", name="writer"))["was_loaded"] is False
    assert app.plugin_manager.loaded() == []


def test_plugin_errors(h: ControlHandlers) -> None:
    e = err(call(h, "plugin.load", names=["nosuch"]))
    assert e["kind"] == "PluginNotFoundError" and "nosuch" in e["message"]
    e = err(call(h, "plugin.unload", name="nosuch"))
    assert e["kind"] == "PluginNotFoundError"
    assert err(call(h, "plugin.reload", name="nosuch"))["kind"] == "PluginNotFoundError"


def test_plugin_import_failure_has_first_line_and_detail(
    tmp_path: Path, h: ControlHandlers, app: Application
) -> None:
    (tmp_path / "broken.py").write_text("def oops(:\n")
    app.plugin_manager.loader.paths.append(tmp_path)
    e = err(call(h, "plugin.load", names="broken"))
    assert e["kind"] == "PluginLoadError"
    assert "broken" in e["message"] and "SyntaxError" in e["message"]
    assert "Traceback" in e["detail"]


# ---------------------------------------------------------------------------- blackboard


@pytest.fixture
def loaded(h: ControlHandlers, app: Application) -> Application:
    ok(call(h, "plugin.load", names="writer"))
    app.step()
    return app


def test_bb_list_and_show(h: ControlHandlers, loaded: Application) -> None:
    rows = ok(call(h, "bb.list"))
    assert [r["uid"] for r in rows] == ["TestInterface::W"]
    assert rows[0]["writer"] == "WriterThread" and rows[0]["has_writer"] is True
    assert rows[0]["hash"] == TI.hash_printable()
    assert ok(call(h, "bb.list", type="Nope*")) == []
    shown = ok(call(h, "bb.show", uid="TestInterface::W"))
    fields = {f["name"]: f for f in shown["fields"]}
    assert fields["test_int"] == {"name": "test_int", "type": "int32", "length": 1, "value": 0}
    assert fields["test_string"]["length"] == 30
    assert "SetTestIntMessage" in shown["messages"]
    assert shown["timestamp"] > 0
    # the request's reader is closed again and not reported
    assert READER_OWNER not in shown["readers"]
    assert loaded.blackboard.list_all()[0].num_readers == 0


def test_bb_send_round_trip(h: ControlHandlers, loaded: Application) -> None:
    r = ok(
        call(
            h,
            "bb.send",
            uid="TestInterface::W",
            message="SetTestIntMessage",
            fields={"test_int": "5"},
        )
    )
    assert r["message"] == "SetTestIntMessage" and r["msgid"] >= 1
    loaded.step()
    shown = ok(call(h, "bb.show", uid="TestInterface::W"))
    assert {f["name"]: f["value"] for f in shown["fields"]}["test_int"] == 5
    # the suffix may be left out; JSON values go to the setter as they are
    ok(call(h, "bb.send", uid="TestInterface::W", message="SetTestInt", fields={"test_int": -7}))
    loaded.step()
    shown = ok(call(h, "bb.show", uid="TestInterface::W"))
    assert {f["name"]: f["value"] for f in shown["fields"]}["test_int"] == -7


@pytest.mark.parametrize(
    ("args", "kind", "needles"),
    [
        ({"fields": {"test_int": "abc"}}, "ValueError", ["test_int", "abc", "integer"]),
        ({"fields": {"test_int": "99999999999"}}, "ValueError", ["test_int", "out of range"]),
        ({"fields": {"test_int": True}}, "TypeError", ["test_int"]),
        ({"fields": {"nope": "1"}}, "ValueError", ["nope", "test_int"]),
        ({"message": "FooMessage"}, "UnknownTypeError", ["FooMessage", "SetTestIntMessage"]),
        ({"uid": "TestInterface::X"}, "InterfaceNotFoundError", ["TestInterface::X"]),
        ({"uid": "TestInterface"}, "ValueError", ["TYPE::ID"]),
    ],
)
def test_bb_send_errors(
    h: ControlHandlers, loaded: Application, args: dict[str, Any], kind: str, needles: list[str]
) -> None:
    full = {"uid": "TestInterface::W", "message": "SetTestIntMessage", "fields": {}, **args}
    e = err(h.handle({"op": "bb.send", "args": full}))
    assert e["kind"] == kind
    for n in needles:
        assert n in e["message"]
    # no reader is left behind, nothing was queued
    assert loaded.blackboard.list_all()[0].num_readers == 0


def test_bb_send_without_writer(h: ControlHandlers, app: Application) -> None:
    reader = app.blackboard.open_for_reading(TI, "R", owner="someone")
    try:
        e = err(call(h, "bb.send", uid="TestInterface::R", message="SetTestIntMessage"))
        assert e["kind"] == "NoWritingInstanceError"
    finally:
        app.blackboard.close(reader)


def test_bb_show_does_not_create_interfaces(h: ControlHandlers, app: Application) -> None:
    assert err(call(h, "bb.show", uid="TestInterface::Ghost"))["kind"] == "InterfaceNotFoundError"
    assert app.blackboard.list_all() == []


def test_bb_field_parsing_by_type(h: ControlHandlers, app: Application) -> None:
    from fawkes.control.blackboard_ops import parse_field_value
    from fawkes.interface.definition import FieldDef

    assert parse_field_value(FieldDef("b", "bool"), "yes") is True
    assert parse_field_value(FieldDef("b", "bool"), "0") is False
    assert parse_field_value(FieldDef("i", "int32"), "0x10") == 16
    assert parse_field_value(FieldDef("f", "float"), "2.5") == 2.5
    assert parse_field_value(FieldDef("s", "string", 10), "5") == "5"
    assert parse_field_value(FieldDef("a", "int32", 3, is_array=True), "[1, 2,3]") == [1, 2, 3]
    assert parse_field_value(FieldDef("e", "E"), "B", {"A": 0, "B": 1}) == 1
    assert parse_field_value(FieldDef("e", "E"), "1", {"A": 0, "B": 1}) == 1
    for fd, text in [
        (FieldDef("b", "bool"), "maybe"),
        (FieldDef("f", "double"), "x"),
        (FieldDef("e", "E"), "C"),
    ]:
        with pytest.raises(ValueError, match=f"field '{fd.name}'"):
            parse_field_value(fd, text, {"A": 0} if fd.type == "E" else None)


# ---------------------------------------------------------------------------- config


def test_config_get_set_erase_list(h: ControlHandlers, app: Application) -> None:
    app.config.set_default_uint("/c/n", 3)
    assert ok(call(h, "config.get", path="/c/n")) == {
        "path": "/c/n",
        "type": "uint",
        "value": 3,
        "is_default": True,
        "changed": False,
        "default": 3,
    }
    assert ok(call(h, "config.set", path="/c/n", text="4"))["value"] == 4
    assert app.config.get_uint("/c/n") == 4
    assert ok(call(h, "config.set", path="/c/s", text="hello"))["type"] == "string"
    assert ok(call(h, "config.set", path="/c/l", text="[1, 2.5]"))["type"] == "float[]"
    assert ok(call(h, "config.set", path="/c/v", value=True))["type"] == "bool"
    paths = [e["path"] for e in ok(call(h, "config.list", prefix="/c/"))]
    assert paths == ["/c/l", "/c/n", "/c/s", "/c/v"]
    r = ok(call(h, "config.erase", path="/c/n"))
    assert r["erased"] is True and r["entry"]["value"] == 3
    r = ok(call(h, "config.erase", path="/c/s"))
    assert r == {"path": "/c/s", "erased": True, "entry": None}
    assert ok(call(h, "config.erase", path="/c/s"))["erased"] is False


def test_config_list_changed_marks_host_values_that_differ(
    h: ControlHandlers, app: Application
) -> None:
    app.config.set_default_uint("/m/same", 1)
    app.config.set_default_uint("/m/other", 1)
    app.config.set_uint("/m/same", 1)  # a host value equal to its default: no change
    app.config.set_uint("/m/other", 2)
    app.config.set_string("/m/new", "x")
    rows = ok(call(h, "config.list", prefix="/m/", changed=True))
    assert [(r["path"], r["value"], r["default"], r["changed"]) for r in rows] == [
        ("/m/new", "x", None, True),
        ("/m/other", 2, 1, True),
    ]
    every = {r["path"]: r["changed"] for r in ok(call(h, "config.list", prefix="/m/"))}
    assert every == {"/m/new": True, "/m/other": True, "/m/same": False}
    e = err(call(h, "config.list", prefix="/m/", changed="yes"))
    assert "changed" in e["message"]


def test_config_set_keeps_the_stored_type(h: ControlHandlers, app: Application) -> None:
    app.config.set_string("/x/y", "text")
    e = err(call(h, "config.set", path="/x/y", text="5"))
    assert e["kind"] == "ConfigTypeMismatchError"
    assert "/x/y" in e["message"] and "string" in e["message"] and "uint" in e["message"]
    assert app.config.get_string("/x/y") == "text"
    # a quoted value is a string; an explicit type changes it
    assert ok(call(h, "config.set", path="/x/y", text="'5'"))["value"] == "5"
    assert ok(call(h, "config.set", path="/x/y", text="5", type="uint"))["type"] == "uint"
    # integers fit floats and non-negative ints fit int
    app.config.set_float("/x/f", 1.0)
    assert ok(call(h, "config.set", path="/x/f", text="2"))["value"] == 2.0
    app.config.set_int("/x/i", -1)
    assert ok(call(h, "config.set", path="/x/i", text="7")) == {
        "path": "/x/i",
        "type": "int",
        "value": 7,
        "is_default": False,
        "changed": True,
        "default": None,
    }
    app.config.set_uint("/x/u", 1)
    e = err(call(h, "config.set", path="/x/u", text="-1"))
    assert "uint" in e["message"] and "int" in e["message"]
    e = err(call(h, "config.set", path="/x/u", text="x", type="float"))
    assert e["kind"] == "ConfigTypeMismatchError"
    assert err(call(h, "config.set", path="/x/u", text="1", type="quux"))["kind"] == "ConfigError"


def test_config_errors(h: ControlHandlers) -> None:
    e = err(call(h, "config.get", path="/no/such"))
    assert e["kind"] == "ConfigEntryNotFoundError" and "/no/such" in e["message"]
    e = err(call(h, "config.get", path="no/slash"))
    assert e["kind"] == "ConfigError" and "no/slash" in e["message"]
    assert err(call(h, "config.list", prefix="bad"))["kind"] == "ConfigError"
    e = err(call(h, "config.set", path="/a", text="{a: 1}"))
    assert e["kind"] == "ConfigError"


# ---------------------------------------------------------------------------- log, stats


def test_log_returns_cached_records_oldest_first(app: Application, h: ControlHandlers) -> None:
    from fawkes.logging import CacheLogTarget

    app.logger.add_target(CacheLogTarget())
    app.logger.log_info("comp", "first")
    app.logger.log_warn("comp", "second")
    app.logger.log_error("comp", "third")
    r = ok(call(h, "log", n=2))
    assert r["cache"] is True
    assert [d["message"] for d in r["records"]] == ["second", "third"]
    r = ok(call(h, "log", level="error"))
    assert [d["message"] for d in r["records"]] == ["third"]
    assert r["records"][0]["level"] == "ERROR" and r["records"][0]["component"] == "comp"


def test_log_without_cache_target(h: ControlHandlers, app: Application) -> None:
    for t in app.logger.targets():
        app.logger.remove_target(t)
    assert ok(call(h, "log")) == {"records": [], "cache": False}


def test_stats_is_json(h: ControlHandlers, loaded: Application) -> None:
    s = ok(call(h, "stats"))
    assert s["instance"] == "unit"
    assert s["mainloop"]["iterations"] >= 1
    assert [p["name"] for p in s["plugins"]["loaded"]] == ["writer"]
    assert s["blackboard"]["interfaces"] == 1
    assert len(s["mainloop"]["hooks"]) == 10


def test_jsonable_and_encode() -> None:
    from fawkes.clock import Time

    assert jsonable({"t": Time(1, 500000), "b": b"\x01", "n": math.nan, "i": -math.inf}) == {
        "t": 1.5,
        "b": "01",
        "n": "nan",
        "i": "-inf",
    }
    assert jsonable((1, {2})) == [1, [2]]
    line = encode({"x": math.inf})
    assert line.endswith(b"\n") and json.loads(line) == {"x": "inf"}
    assert parse_request(line.replace(b'"x"', b'"op"')).op == "inf"


# ---------------------------------------------------------------------------- streams


def _events(stream: Any, n: int, timeout: float = 5.0) -> list[Any]:
    out: list[Any] = []
    deadline = time.monotonic() + timeout
    while len(out) < n and time.monotonic() < deadline:
        ev = stream.next_event(0.05)
        if ev is not None:
            out.append(ev)
    return out


def test_bb_watch_reports_first_state_then_changes(h: ControlHandlers, loaded: Application) -> None:
    first, stream = h.open_stream(
        {"op": "bb.watch", "args": {"uid": "TestInterface::W", "interval": 0.01}}
    )
    assert ok(first) == {"uid": "TestInterface::W"} and first["stream"] is True
    assert stream is not None
    try:
        [ev] = _events(stream, 1)
        assert ev["uid"] == "TestInterface::W"
        assert stream.next_event(0.1) is None  # no change, no event (writes of equal data)
        ok(
            call(
                h, "bb.send", uid="TestInterface::W", message="SetTestInt", fields={"test_int": "9"}
            )
        )
        loaded.step()
        [ev] = _events(stream, 1)
        assert {f["name"]: f["value"] for f in ev["fields"]}["test_int"] == 9
        assert loaded.blackboard.list_all()[0].num_readers == 1
    finally:
        stream.close()
    assert loaded.blackboard.list_all()[0].num_readers == 0


def test_bb_watch_every_write_and_end(h: ControlHandlers, app: Application) -> None:
    writer = app.blackboard.open_for_writing(TI, "E", owner="w")
    writer.write()
    stream = BlackBoardWatch(app.blackboard, "TestInterface::E", 0.01, every_write=True)
    try:
        assert len(_events(stream, 1)) == 1
        writer.test_int = 0  # the same value: a write (new timestamp), no change
        writer.write()
        assert len(_events(stream, 1)) == 1
        writer.close()
        [ev] = _events(stream, 1)  # the writer went away
        assert ev["has_writer"] is False
    finally:
        stream.close()


def test_bb_watch_of_missing_interface_is_an_error(h: ControlHandlers) -> None:
    resp, stream = h.open_stream({"op": "bb.watch", "args": {"uid": "TestInterface::None"}})
    assert stream is None
    assert err(resp)["kind"] == "InterfaceNotFoundError"


def test_config_watch(h: ControlHandlers, app: Application) -> None:
    first, stream = h.open_stream({"op": "config.watch", "args": {"prefix": "/w/"}})
    assert ok(first) == {"prefix": "/w/"}
    assert stream is not None
    try:
        app.config.set_uint("/w/a", 1)
        app.config.set_uint("/other", 1)
        app.config.erase("/w/a")
        evs = _events(stream, 2)
        assert evs == [
            {"path": "/w/a", "change": "set", "value": 1, "type": "uint", "is_default": False},
            {"path": "/w/a", "change": "erased"},
        ]
    finally:
        stream.close()
    app.config.set_uint("/w/b", 1)
    assert stream.next_event(0.05) is None  # the handler is gone
    assert err(h.open_stream({"op": "config.watch", "args": {"prefix": "x"}})[0])


def test_log_follow(h: ControlHandlers, app: Application) -> None:
    app.logger.log_info("c", "old")
    first, stream = h.open_stream({"op": "log.follow", "args": {"level": "warn", "n": 0}})
    assert ok(first) == {"records": []}
    assert stream is not None
    try:
        app.logger.log_info("c", "quiet")
        app.logger.log_warn("c", "loud")
        [ev] = _events(stream, 1)
        assert ev["message"] == "loud" and ev["level"] == "WARN"
        assert stream.next_event(0.05) is None
    finally:
        stream.close()


def test_log_follow_backlog_then_new_records_without_repeats(
    h: ControlHandlers, app: Application
) -> None:
    from fawkes.logging import CacheLogTarget

    app.logger.add_target(CacheLogTarget())
    app.logger.log_info("c", "one")
    app.logger.log_info("c", "two")
    first, stream = h.open_stream({"op": "log.follow", "args": {"n": 5, "level": "info"}})
    assert [d["message"] for d in ok(first)["records"]] == ["one", "two"]
    assert stream is not None
    try:
        assert stream.next_event(0.05) is None
        app.logger.log_info("c", "three")
        assert [e["message"] for e in _events(stream, 1)] == ["three"]
        assert stream.next_event(0.05) is None
    finally:
        stream.close()


def test_stream_end_type() -> None:
    assert StreamEnd("gone").reason == "gone"


def test_non_stream_request_through_open_stream(h: ControlHandlers) -> None:
    resp, stream = h.open_stream({"op": "ping"})
    assert stream is None and ok(resp)["instance"] == "unit"
    resp, stream = h.open_stream(b"}")
    assert stream is None and err(resp)["kind"] == "BadRequest"


# ---------------------------------------------------------------------------- fuzzing

_json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner),
    max_leaves=12,
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.binary(max_size=200))
def test_fuzz_raw_bytes_never_raise(data: bytes) -> None:
    with Application(Configuration()) as app:
        resp = ControlHandlers(app).handle(data)
        assert isinstance(resp, dict) and isinstance(resp["ok"], bool)
        json.dumps(resp, allow_nan=False)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    op=st.sampled_from(OPERATIONS) | st.text(max_size=10),
    args=st.dictionaries(
        st.sampled_from(
            [
                "uid",
                "message",
                "fields",
                "names",
                "name",
                "path",
                "text",
                "value",
                "type",
                "prefix",
                "n",
                "level",
                "type",
                "id",
                "interval",
            ]
        )
        | st.text(max_size=6),
        _json_values,
        max_size=5,
    ),
)
def test_fuzz_requests_get_a_response(op: str, args: dict[str, Any]) -> None:
    with Application(Configuration()) as app:
        w = app.blackboard.open_for_writing(TI, "F", owner="w")
        h = ControlHandlers(app, "fuzz")
        resp = h.handle({"op": op, "args": args})
        assert isinstance(resp["ok"], bool)
        if not resp["ok"]:
            assert resp["error"]["kind"] != "InternalError", resp
        json.dumps(resp, allow_nan=False)
        first, stream = h.open_stream({"op": op, "args": args})
        json.dumps(first, allow_nan=False)
        if stream is not None:
            stream.next_event(0.0)
            stream.close()
        w.close()

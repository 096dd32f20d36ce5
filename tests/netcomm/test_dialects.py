"""Both blackboard dialects between fawkes-py server and client (issue 16, item 1).

One fawkes-py instance listens on two ports, one per dialect (``/fawkes/fawkesnet/listen``
entries ``host:port`` and ``host:port/1.3``); ``FawkesRemoteBlackBoard`` clients of each
dialect share its blackboard: data, messages and events cross between them, a 1.3 client sees
``u32`` serials, and ``dialect="auto"`` finds out which endpoint it talks to.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from fawkes.netcomm import FawkesRemoteBlackBoard
from fawkes.netcomm.dialect import Dialect, serial_to_u32
from fawkes.plugins.fawkesnet import listen_endpoints

from ._fixtures import fawkes_app, fawkesnet_server
from ._recordings import require_recordings
from .test_remote_blackboard import Recorder, observing, wait_for

require_recordings()


@pytest.fixture
def ports() -> Iterator[dict[Dialect, int]]:
    with fawkes_app("example", dialect=Dialect.V1_3) as (app, _port):
        server = fawkesnet_server(app)
        yield {ep.dialect: ep.port for ep in server.endpoints()}


@pytest.mark.parametrize("dialect", list(Dialect))
def test_auto_detects_the_endpoints_dialect(ports: dict[Dialect, int], dialect: Dialect) -> None:
    with FawkesRemoteBlackBoard("127.0.0.1", ports[dialect]) as rbb:
        wait_for(lambda: rbb.dialect is dialect)  # by the probe: the blackboard is not empty
        assert [i.uid for i in rbb.list("Test*", "T*")] == ["TestInterface::Test"]
        r: Any = rbb.open_for_reading("TestInterface", "Test")
        assert (serial_to_u32(r.serial()) is not None) is (dialect is Dialect.V1_3)
        rbb.close(r)


def test_writer_on_one_dialect_reader_on_the_other(ports: dict[Dialect, int]) -> None:
    new = FawkesRemoteBlackBoard("127.0.0.1", ports[Dialect.MASTER], dialect="master")
    old = FawkesRemoteBlackBoard("127.0.0.1", ports[Dialect.V1_3], dialect="1.3")
    try:
        obs = observing(old, "old")
        w: Any = new.open_for_writing("TestInterface", "Cross")
        obs.wait("created", "TestInterface", "Cross")
        r: Any = old.open_for_reading("TestInterface", "Cross")
        n = serial_to_u32(r.serial())
        assert n is not None and (r.has_writer(), r.num_readers()) == (True, 1)
        rec = Recorder("old")
        rec.bbil_add_data_interface(r)
        rec.bbil_add_writer_interface(r)
        old.register_listener(rec)
        w.test_int, w.test_string = 17, "cross"
        w.write()
        w.write()  # unchanged: the 1.3 reader hears refreshed only
        wait_for(lambda: len(rec.events) == 3)
        assert rec.take() == [("refreshed", "Cross"), ("changed", "Cross"), ("refreshed", "Cross")]
        r.read()
        assert (r.test_int, r.test_string) == (17, "cross")
        # messages: the 1.3 reader numbers them serial << 16 | n; the writer gets that id
        msgid = r.msgq_enqueue(r.SetTestIntMessage(test_int=5))
        assert msgid == (n << 16) | 1
        wait_for(lambda: w.msgq_size() == 1)
        (m,) = w.msgq_list()
        assert (m.test_int, m.id(), m.hops()) == (5, msgid, 1)
        # the other way round: a 1.3 writer, a master reader
        w2: Any = old.open_for_writing("TestInterface", "Back")
        r2: Any = new.open_for_reading("TestInterface", "Back")
        assert serial_to_u32(w2.serial()) is not None and serial_to_u32(r2.serial()) is None
        w2.test_uint = 99
        w2.write()
        wait_for(lambda: (r2.read(), r2.test_uint)[1] == 99)
        r2.msgq_enqueue(r2.CalculateMessage(summand=1, addend=2))
        wait_for(lambda: w2.msgq_size() == 1)
        assert w2.msgq_first().summand == 1
        # a 1.3 client sees the same number for the same instance in every event
        new.close(w)
        wait_for(lambda: not r.has_writer())
    finally:
        new.shutdown()
        old.shutdown()


def test_event_serials_are_stable_u32_numbers(ports: dict[Dialect, int]) -> None:
    new = FawkesRemoteBlackBoard("127.0.0.1", ports[Dialect.MASTER], dialect="master")
    old = FawkesRemoteBlackBoard("127.0.0.1", ports[Dialect.V1_3], dialect="1.3")
    try:
        w: Any = old.open_for_writing("TestInterface", "Ev")
        rec = Recorder("w")
        rec.bbil_add_reader_interface(w)
        old.register_listener(rec)
        r: Any = new.open_for_reading("TestInterface", "Ev")
        wait_for(lambda: len(rec.events) == 1)
        new.close(r)
        wait_for(lambda: len(rec.events) == 2)
        (added, a), (removed, b) = [(e[0], e[2]) for e in rec.events]
        assert (added, removed) == ("reader+", "reader-")
        assert a == b and serial_to_u32(a) is not None  # one number for the master reader
    finally:
        new.shutdown()
        old.shutdown()


def test_listen_entries_name_their_dialect() -> None:
    eps = listen_endpoints(["127.0.0.1:1910", "127.0.0.1:1911/1.3", 1912, "[::1]:1913/master"])
    assert [(e.host, e.port, e.dialect) for e in eps] == [
        ("127.0.0.1", 1910, Dialect.MASTER),
        ("127.0.0.1", 1911, Dialect.V1_3),
        ("127.0.0.1", 1912, Dialect.MASTER),
        ("::1", 1913, Dialect.MASTER),
    ]
    with pytest.raises(ValueError, match=r"listen.*expected '1\.3' or 'master'"):
        listen_endpoints("127.0.0.1:1910/2.0")
    with pytest.raises(ValueError, match="empty list"):
        listen_endpoints([])


def test_unknown_dialect_for_the_client_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match=r"dialect '1\.4'"):
        FawkesRemoteBlackBoard("127.0.0.1", 1, dialect="1.4")

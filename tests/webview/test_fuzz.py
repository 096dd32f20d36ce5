"""Bad input never crashes the web view (SPEC §24): fuzzed message bodies, paths and requests."""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any
from urllib.parse import quote

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from starlette.testclient import TestClient

from .conftest import Running, start_app

JSON = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**70), max_value=2**70)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=20),
    lambda children: (
        st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8), children, max_size=5)
    ),
    max_leaves=12,
)
FIELDS = st.sampled_from(["x", "y", "orientation", "drive_mode", "max_velocity", "msgid", "bogus"])
MESSAGES = st.sampled_from(
    ["CartesianGotoMessage", "SetDriveModeMessage", "SetMaxVelocityMessage", "StopMessage", "Nope"]
)
SEGMENT = st.text(alphabet=st.characters(codec="utf-8"), min_size=1, max_size=12).map(
    lambda s: quote(s, safe="")
)


@pytest.fixture(scope="module")
def fuzz_app() -> Iterator[tuple[Running, TestClient]]:
    r = start_app("fakedemo,webview")
    try:
        with TestClient(r.thread.server.app, base_url=r.url, raise_server_exceptions=False) as c:
            yield r, c
    finally:
        r.app.stop()


@pytest.fixture(autouse=True)
def _no_thread_left() -> Iterator[None]:
    """The app lives for the module; its threads are stopped in ``fuzz_app``."""
    yield


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(message=MESSAGES, body=st.dictionaries(FIELDS, JSON, max_size=4))
def test_fuzzed_message_bodies(
    fuzz_app: tuple[Running, TestClient], message: str, body: Any
) -> None:
    r, c = fuzz_app
    path = f"/api/blackboard/interfaces/NavigatorInterface/Navigator/messages/{message}"
    resp = c.post(
        path, content=json.dumps(body), headers={**r.auth, "Content-Type": "application/json"}
    )
    assert resp.status_code in (200, 400, 404), resp.text
    assert "error" in resp.json() or "msgid" in resp.json()


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(type_name=SEGMENT, ident=SEGMENT, tail=st.sampled_from(["", "/data"]))
def test_fuzzed_interface_paths(
    fuzz_app: tuple[Running, TestClient], type_name: str, ident: str, tail: str
) -> None:
    _, c = fuzz_app
    resp = c.get(f"/api/blackboard/interfaces/{type_name}/{ident}{tail}")
    assert resp.status_code in (200, 400, 404), resp.text


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(path=SEGMENT, body=JSON)
@example(path="%0A0", body=None)  # a newline in a config path: 400 from the handler, not 404
@example(path="%2F", body={"desired_state": "loaded"})  # a slash: the naming rule, not a 405
def test_fuzzed_config_and_plugin_requests(
    fuzz_app: tuple[Running, TestClient], path: str, body: Any
) -> None:
    r, c = fuzz_app
    headers = {**r.auth, "Content-Type": "application/json"}
    resp = c.put(f"/api/config/fuzz/{path}", content=json.dumps(body), headers=headers)
    assert resp.status_code in (200, 400), resp.text
    resp = c.put(f"/api/plugins/{path}", content=json.dumps(body), headers=headers)
    assert resp.status_code in (400, 404), resp.text
    assert c.get("/api/plugins").status_code == 200

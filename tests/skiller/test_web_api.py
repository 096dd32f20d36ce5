"""The Skills page's REST routes: token, refusals, and what they report."""

from __future__ import annotations

from collections.abc import Iterator

import httpx2 as httpx
import pytest

from fawkes.interfaces import SkillerInterface
from fawkes.testing import wait_until
from webview.conftest import Running, start_app


@pytest.fixture
def robot() -> Iterator[Running]:
    r = start_app("skiller,webview")
    try:
        yield r
    finally:
        r.app.stop()


def status(r: Running) -> dict[str, object]:
    data: dict[str, object] = httpx.get(r.url + "/api/skiller", timeout=10).json()
    return data


def test_exec_needs_the_token_and_a_skill_string(robot: Running) -> None:
    url = robot.url + "/api/skiller/exec"
    assert httpx.post(url, json={"skill_string": "wait(seconds=1)"}, timeout=10).status_code == 401
    bad = httpx.post(url, json={"skill_string": 5}, headers=robot.auth, timeout=10)
    assert bad.status_code == 400 and "skill_string" in bad.json()["error"]
    ok = httpx.post(url, json={"skill_string": "wait(seconds=30)"}, headers=robot.auth, timeout=10)
    assert ok.status_code == 200
    assert wait_until(lambda: status(robot)["status"] == "S_RUNNING", 10.0)
    st = status(robot)
    assert st["skill_string"] == "wait(seconds=30)"
    ex = st["execution"]
    assert isinstance(ex, dict) and ex["calls"][0]["state"] == "WAITING"
    assert ex["calls"][0]["graph"]["start"] == "WAITING"
    stop = httpx.post(robot.url + "/api/skiller/stop", headers=robot.auth, timeout=10)
    assert stop.status_code == 200
    assert wait_until(lambda: status(robot)["status"] == "S_INACTIVE", 10.0)
    assert status(robot)["exclusive_controller"] == ""


def test_a_foreign_controller_is_respected_unless_stealing(robot: Running) -> None:
    other = robot.app.blackboard.open_for_reading(SkillerInterface, "Skiller", owner="other")
    try:
        other.msgq_enqueue(SkillerInterface.AcquireControlMessage(steal_control=False))
        assert wait_until(lambda: status(robot)["exclusive_controller"] == str(other.serial()))
        url = robot.url + "/api/skiller/exec"
        body = {"skill_string": "wait(seconds=30)"}
        refused = httpx.post(url, json=body, headers=robot.auth, timeout=10)
        assert refused.status_code == 409 and "exclusively" in refused.json()["error"]
        assert (
            httpx.post(robot.url + "/api/skiller/stop", headers=robot.auth, timeout=10).status_code
            == 409
        )
        stolen = httpx.post(url, json={**body, "steal": True}, headers=robot.auth, timeout=10)
        assert stolen.status_code == 200
        assert wait_until(lambda: status(robot)["status"] == "S_RUNNING", 10.0)
        assert status(robot)["exclusive_controller"] not in ("", str(other.serial()))
        assert (
            httpx.post(
                robot.url + "/api/skiller/release", headers=robot.auth, timeout=10
            ).status_code
            == 200
        )
        assert wait_until(lambda: status(robot)["exclusive_controller"] == "", 10.0)
    finally:
        other.close()


def test_skills_list_and_page_files(robot: Running) -> None:
    skills = httpx.get(robot.url + "/api/skiller/skills", timeout=10).json()
    assert {"wait", "say", "goto", "relgoto", "stop"} <= {s["name"] for s in skills}
    page = httpx.get(robot.url + "/skiller/", timeout=10)
    assert page.status_code == 200 and "<h1>Skills</h1>" in page.text
    assert httpx.get(robot.url + "/skiller/skills.js", timeout=10).status_code == 200
    assert httpx.get(robot.url + "/skiller/../secret", timeout=10).status_code == 404
    assert httpx.get(robot.url + "/skiller/other.txt", timeout=10).status_code == 404
    nav = httpx.get(robot.url + "/api/webview", timeout=10).json()
    assert any(p["title"] == "Skills" and p["url"] == "/skiller/" for p in nav["pages"])

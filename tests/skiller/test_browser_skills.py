"""The web view's Skills page in a real headless Chromium (the web view suite's harness):
execute a skill string, watch the active state change, see FINAL."""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from typing import Any

import pytest

from fawkes.testing import wait_until
from webview.conftest import Running, start_app
from webview.test_browser import CHROMIUM, CHROMIUM_ARGS

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def robot() -> Iterator[Running]:
    before = set(threading.enumerate())
    r = start_app("skiller,speech,webview")
    try:
        yield r
    finally:
        r.app.stop()

    def leftovers() -> list[str]:
        return [t.name for t in threading.enumerate() if t not in before and t.is_alive()]

    assert wait_until(lambda: not leftovers(), 10.0), f"threads left running: {leftovers()}"


@pytest.fixture(scope="module")
def browser(robot: Running) -> Iterator[Any]:
    if not os.access(CHROMIUM, os.X_OK):
        pytest.fail(f"{CHROMIUM} is missing: the browser tests need Debian's chromium (make test)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture
def skills(browser: Any, robot: Running) -> Iterator[Any]:
    """The Skills page inside the web view (its frame), token handed over."""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    page.set_default_timeout(20_000)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(f"{robot.url}/#token={robot.token}")
    page.locator("#ext-nav a", has_text="Skills").click()
    frame = page.frame_locator("#ext-frame")
    frame.locator("#catalog tr[data-skill=wait]").wait_for()
    try:
        yield frame
    finally:
        context.close()
    assert errors == [], f"JavaScript errors: {errors}"


def status_is(frame: Any, text: str) -> None:
    frame.locator(f"#skill-status.S_{text}").wait_for()


def test_execute_watch_the_state_and_see_final(skills: Any) -> None:
    skills.locator("#exec-input").fill("say(text='hello from the browser'); wait(seconds=1.5)")
    skills.locator("#exec-button").click()
    result = skills.locator("#exec-result")
    result.locator("text=sent").wait_for()
    status_is(skills, "RUNNING")
    skills.locator("svg[data-skill=wait] g.node.active[data-state=WAITING]").wait_for()
    skills.locator("svg[data-skill=say] g.node[data-state=SPEAKING]").wait_for()
    status_is(skills, "FINAL")
    skills.locator("svg[data-skill=wait] g.node.active[data-state=FINAL]").wait_for()
    skills.locator("svg[data-skill=say] g.node.active[data-state=FINAL]").wait_for()
    assert skills.locator("#skill-string").text_content().startswith("say(text=")
    rows = skills.locator("#trace tbody tr")
    texts = [rows.nth(i).text_content() for i in range(rows.count())]
    assert any("WAITING" in t and "FINAL" in t and "time is up" in t for t in texts), texts
    assert skills.locator("svg[data-skill=wait] g.edge.taken").count() >= 1


def test_a_bad_skill_string_shows_failed_and_the_error(skills: Any) -> None:
    skills.locator("#exec-input").fill("wait(seconds=open('/etc/passwd'))")
    skills.locator("#exec-button").click()
    status_is(skills, "FAILED")
    assert "not a literal" in skills.locator("#skill-error").text_content()


def test_stop_button_stops_a_running_skill(skills: Any) -> None:
    skills.locator("#exec-input").fill("wait(seconds=60)")
    skills.locator("#exec-button").click()
    status_is(skills, "RUNNING")
    skills.locator("#stop-button").click()
    status_is(skills, "INACTIVE")
    assert skills.locator("#skill-string").text_content() == "—"

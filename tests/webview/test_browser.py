"""The web view in a real headless Chromium (Debian's, via Playwright) against the demo robot.

The application runs the demo plugins (sim, localization, navigator, agent) and the web view;
a browser with a fresh profile opens the pages as a person would. ``make test`` installs
``/usr/bin/chromium`` when it is missing; without it these tests fail (they never skip).
"""

from __future__ import annotations

import http.server
import math
import os
import re
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx2 as httpx
import pytest

from fawkes.testing import wait_until

from ._png import read_png
from .conftest import Running, start_app

pytestmark = pytest.mark.browser

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # evil.example (any port) reaches this machine, as after a DNS rebinding
    "--host-resolver-rules=MAP evil.example 127.0.0.1",
]
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"
DEMO = "sim,localization,navigator,agent,webview"
NAV = "/api/blackboard/interfaces/NavigatorInterface/Navigator/data"


@pytest.fixture(autouse=True)
def _no_thread_left() -> Iterator[None]:
    """The demo runs for the whole module: threads are checked once, after the module."""
    yield


@pytest.fixture(scope="module", autouse=True)
def _no_thread_left_after_module() -> Iterator[None]:
    """Set up before (torn down after) the demo and the browser: nothing of them is left."""
    before = set(threading.enumerate())
    yield

    def leftovers() -> list[str]:
        return [t.name for t in threading.enumerate() if t not in before and t.is_alive()]

    assert wait_until(lambda: not leftovers(), 10.0), f"threads left running: {leftovers()}"


@pytest.fixture(scope="module")
def demo() -> Iterator[Running]:
    """The demo robot with the web view (and the test plugins registered)."""
    r = start_app(DEMO)
    try:
        yield r
    finally:
        r.app.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """Debian's Chromium, headless, driven by Playwright (fresh profile)."""
    if not os.access(CHROMIUM, os.X_OK):
        pytest.fail(
            f"{CHROMIUM} is missing: the browser tests need Debian's chromium; run `make test`, "
            "which installs it (apt-get install chromium) when it is missing"
        )
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture
def page(browser: Any, demo: Running) -> Iterator[Any]:
    """A page of a new context (no storage shared between tests), token handed over."""
    context = browser.new_context(viewport={"width": 1280, "height": 860})
    pg = context.new_page()
    pg.set_default_timeout(20_000)
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(f"{demo.url}/#token={demo.token}")
    pg.wait_for_selector("#ws-state.on")
    try:
        yield pg
    finally:
        context.close()
    assert errors == [], f"JavaScript errors: {errors}"


def api(demo: Running, path: str) -> Any:
    r = httpx.get(demo.url + path, timeout=10)
    r.raise_for_status()
    return r.json()


def test_blackboard_page_shows_the_pose_changing(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/blackboard/Position3DInterface::Pose")
    cell = page.locator('td.value[data-field="translation"]')
    page.wait_for_function(
        "() => { const c = document.querySelector('td.value[data-field=translation]');"
        " return c && c.textContent.startsWith('['); }"
    )
    first = cell.text_content()
    assert page.locator("#bb-list tr[data-uid='Position3DInterface::Pose']").count() == 1
    assert wait_until(lambda: cell.text_content() != first, 20.0), f"pose stayed at {first}"
    assert page.locator('td.value[data-field="frame"]').text_content() == "map"


def test_goto_form_sets_the_navigators_destination(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/blackboard/NavigatorInterface::Navigator")
    form = page.locator('form.msgform[data-message="CartesianGotoMessage"]')
    form.locator('input[name="x"]').fill("3.25")
    form.locator('input[name="y"]').fill("7.5")
    form.locator('input[name="orientation"]').fill("0")
    form.locator('button[type="submit"]').click()
    page.wait_for_function(
        "() => document.querySelector('form.msgform[data-message=CartesianGotoMessage] .result')"
        ".textContent.startsWith('sent')"
    )
    assert wait_until(lambda: math.isclose(api(demo, NAV)["dest_x"], 3.25, abs_tol=1e-5), 10.0)
    page.wait_for_function(
        "() => document.querySelector('td.value[data-field=dest_x]').textContent === '3.25'"
    )


def test_goto_form_shows_a_bad_value(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/blackboard/NavigatorInterface::Navigator")
    form = page.locator('form.msgform[data-message="CartesianGotoMessage"]')
    form.locator('input[name="x"]').fill("far away")
    form.locator('button[type="submit"]').click()
    result = form.locator(".result.error")
    result.wait_for()
    assert "x" in (result.text_content() or "")


def test_plugins_page_unloads_and_loads(page: Any, demo: Running) -> None:
    pm = demo.app.plugin_manager
    page.goto(f"{demo.url}/#/plugins")
    row = page.locator('tr[data-plugin="agent"]')
    row.locator('button[data-action="unload"]').click()
    page.wait_for_function(
        "() => document.querySelector('tr[data-plugin=agent] td.state').textContent === 'unloaded'"
    )
    assert not pm.is_loaded("agent")
    row.locator('button[data-action="load"]').click()
    page.wait_for_function(
        "() => document.querySelector('tr[data-plugin=agent] td.state').textContent === 'loaded'"
    )
    assert pm.is_loaded("agent")
    # a failing load shows its reason
    page.locator('tr[data-plugin="broken"] button[data-action="load"]').click()
    page.locator("#plugin-status pre.error").wait_for()
    assert "flux capacitor" in (page.locator("#plugin-status").text_content() or "")
    page.wait_for_function(
        "() => document.querySelector('tr[data-plugin=broken] td.failure')"
        ".textContent.includes('flux capacitor')"
    )
    # the web view's own plugin cannot be unloaded from the page
    assert page.locator('tr[data-plugin="webview"] button[data-action="unload"]').is_disabled()


def test_log_page_shows_messages_of_plugins(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/log")
    page.wait_for_function(
        "() => [...document.querySelectorAll('#log-table td')]"
        ".some(td => td.textContent === 'AgentThread')"
    )
    demo.app.plugin_manager.load("quiet")  # logs while the page is open: the live stream
    try:
        page.wait_for_function(
            "() => [...document.querySelectorAll('#log-table td.message')]"
            ".some(td => td.textContent === 'quiet plugin says hello')"
        )
    finally:
        demo.app.plugin_manager.unload("quiet")
    page.select_option("#log-level", "error")
    page.wait_for_function(
        "() => ![...document.querySelectorAll('#log-table td.message')]"
        ".some(td => td.textContent === 'quiet plugin says hello')"
    )


def test_config_editor_checks_types(page: Any, demo: Running) -> None:
    cfg = demo.app.config
    cfg.set_value("/test/browser/count", 3, "uint")
    page.goto(f"{demo.url}/#/config")
    page.fill("#config-prefix", "/test/browser")
    page.press("#config-prefix", "Enter")
    page.wait_for_function("() => document.querySelectorAll('#config-table tbody tr').length === 1")
    row = page.locator('tr[data-path="/test/browser/count"]')
    row.locator("button", has_text="edit").click()
    row.locator("input.cfg-edit").fill("-4")
    row.locator("button", has_text="save").click()
    row.locator("div.error").wait_for()
    assert "uint" in (row.locator("div.error").text_content() or "")
    assert cfg.get_uint("/test/browser/count") == 3
    row.locator("input.cfg-edit").fill("5")
    row.locator("button", has_text="save").click()
    page.wait_for_function(
        "() => document.querySelector('#config-status').textContent.includes('/test/browser/count')"
    )
    assert cfg.get_uint("/test/browser/count") == 5


def test_stats_page_charts_the_main_loop(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/stats")
    page.wait_for_function(
        "() => [...document.querySelectorAll('#stats-hooks td')]"
        ".some(td => td.textContent === 'ACT')"
    )
    assert page.locator("#stats-cards .card").count() >= 5


def test_robot_view_shows_the_map_and_takes_goals(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/robot")
    page.wait_for_function(
        "() => document.querySelector('#robot-status').textContent.includes('pose')"
    )
    page.wait_for_timeout(500)  # a few laser scans and path updates
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "robot_view.png"
    page.locator("#robot-canvas").screenshot(path=str(shot))
    width, height, pixels = read_png(shot)
    assert width > 300 and height > 200
    walls = sum(1 for r, g, b in pixels if r < 90 and g < 90 and b < 90)
    laser = sum(1 for r, g, b in pixels if r > 200 and 60 < g < 120 and b < 80)
    assert walls > 0.03 * len(pixels), f"only {walls} wall pixels of {len(pixels)}"
    assert laser > 20, f"only {laser} laser pixels"
    # a click on the map sends a CartesianGotoMessage to the navigator
    target = (10.0, 7.5)
    xy = page.evaluate(
        "([x, y]) => { const v = Robot.view; return [v.ox + (x - v.x0) * v.scale,"
        " v.oy + (v.y1 - y) * v.scale]; }",
        list(target),
    )
    page.locator("#robot-canvas").click(position={"x": xy[0], "y": xy[1]})
    page.wait_for_function(
        "() => document.querySelector('#robot-goal').textContent.includes('sent,')"
    )
    assert wait_until(lambda: abs(api(demo, NAV)["dest_x"] - target[0]) < 0.05, 10.0)


# ---------------------------------------------------------------------- Host and Origin (§24)

ATTACK_PAGE = """<!DOCTYPE html><title>another site</title><script>
window.result = new Promise((done) => {
  const out = {};
  let pending = 2;
  const finish = () => { if (--pending === 0) done(out); };
  const ws = new WebSocket("ws://127.0.0.1:%(port)d/api/ws");
  ws.onopen = () => { out.ws = "open"; ws.send(JSON.stringify({op: "log", level: "debug",
    backlog: 10})); };
  ws.onmessage = (e) => { out.data = String(e.data).slice(0, 200); ws.close(); };
  setTimeout(() => done(out), 8000);  // bounded, whatever happens
  ws.onclose = (e) => { out.ws = (out.ws || "refused") + " closed " + e.code; finish(); };
  fetch("http://127.0.0.1:%(port)d/api/plugins").then(
    (r) => r.text().then((t) => { out.fetch = "read " + t.slice(0, 80); finish(); }),
    (e) => { out.fetch = "failed: " + e; finish(); });
});
</script>"""


@pytest.fixture
def other_site(demo: Running) -> Iterator[str]:
    """A page on another origin (another port of this machine) that attacks the web view."""
    port = int(demo.url.rsplit(":", 1)[1])
    body = (ATTACK_PAGE % {"port": port}).encode()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            page = self.path == "/"
            self.send_response(200 if page else 404)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(body) if page else 0))
            self.end_headers()
            if page:
                try:
                    self.wfile.write(body)
                except OSError:  # the browser may leave early
                    pass

        def log_message(self, format: str, *args: Any) -> None:
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, name="other-site", daemon=True)
    thread.start()
    try:
        yield f"http://evil.example:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(10)


def test_a_page_of_another_site_cannot_use_the_web_view(
    browser: Any, demo: Running, other_site: str
) -> None:
    guard = demo.thread.server.app.state.guard
    hub = demo.thread.server.app.state.hub
    before = guard.refused
    context = browser.new_context()
    try:
        pg = context.new_page()
        pg.goto(other_site)
        out = pg.evaluate("() => window.result")
    finally:
        context.close()
    print("the other site saw:", out)
    assert "open" not in out["ws"] and "data" not in out, out  # no cross-site WebSocket
    assert out["fetch"].startswith("failed"), out  # and nothing read over fetch
    assert guard.refused >= before + 2, "the server itself refused both (not only the browser)"
    assert wait_until(lambda: hub.clients() == 0, 5.0)


def test_a_rebound_host_gets_the_refusal_not_the_pages(browser: Any, demo: Running) -> None:
    port = int(demo.url.rsplit(":", 1)[1])
    context = browser.new_context()
    try:
        pg = context.new_page()
        response = pg.goto(f"http://evil.example:{port}/")
        assert response is not None and response.status == 403
        text = pg.locator("body").text_content() or ""
        assert f"Host 'evil.example:{port}' is not an address of this web view" in text
        assert "/webview/allowed_hosts" in text
        api_status = pg.evaluate("() => fetch('/api/blackboard/interfaces').then(r => r.status)")
        assert api_status == 403
    finally:
        context.close()


def test_the_web_view_works_under_localhost_too(browser: Any, demo: Running) -> None:
    """The same pages under another of its names: same-origin there, so the WebSocket opens."""
    port = int(demo.url.rsplit(":", 1)[1])
    context = browser.new_context()
    try:
        pg = context.new_page()
        pg.goto(f"http://localhost:{port}/#/log")
        pg.wait_for_selector("#ws-state.on")
        pg.wait_for_function("() => document.querySelectorAll('#log-table tbody tr').length > 0")
    finally:
        context.close()


# ---------------------------------------------------------------------- issue 17: the pages


def test_meta_plugin_row_follows_its_members(page: Any, demo: Running) -> None:
    cfg = demo.app.config
    cfg.set_value("/fawkes/meta_plugins/demo", DEMO, "string")
    state = "() => (document.querySelector('tr[data-plugin=demo] td.state') || {}).textContent"
    try:
        page.goto(f"{demo.url}/#/plugins")
        page.wait_for_function(f"{state} === 'loaded'")
        row = page.locator('tr[data-plugin="demo"]')
        assert row.locator("td").first.text_content() == "demo (meta)"
        assert row.locator('button[data-action="unload"]').is_disabled()  # holds the web view
        page.locator('tr[data-plugin="agent"] button[data-action="unload"]').click()
        page.wait_for_function(f"{state} === 'partial'")
        assert "not loaded: agent" in (row.text_content() or "")
        page.locator('tr[data-plugin="agent"] button[data-action="load"]').click()
        page.wait_for_function(f"{state} === 'loaded'")
        page.locator('tr[data-plugin="agent"] button[data-action="reload"]').click()
        page.wait_for_function(
            "() => document.querySelector('#plugin-status').textContent === 'agent: loaded'"
        )
        page.wait_for_function(f"{state} === 'loaded'")
        assert row.locator('button[data-action="load"]').count() == 0
    finally:
        cfg.erase("/fawkes/meta_plugins/demo")
    assert demo.app.plugin_manager.is_loaded("agent")


def test_reader_counts_agree_between_list_and_detail(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/blackboard/Position3DInterface::Pose")
    page.wait_for_function(
        "() => { const c = document.querySelector('td.value[data-field=translation]');"
        " return c && c.textContent.startsWith('['); }"
    )
    hub = demo.thread.server.app.state.hub
    assert wait_until(lambda: hub.open_readers() >= 1, 5.0)  # the page's own subscription
    listed = page.locator("#bb-list tr[data-uid='Position3DInterface::Pose'] td").nth(2)
    header = page.locator("#bb-num-readers")
    wanted = str(api(demo, "/api/blackboard/interfaces/Position3DInterface/Pose")["num_readers"])
    raw = demo.app.blackboard.list("Position3DInterface", "Pose")[0]
    assert int(wanted) == sum(1 for r in raw.readers if r != "webview")
    assert wait_until(lambda: listed.text_content() == header.text_content() == wanted, 10.0), (
        listed.text_content(),
        header.text_content(),
        wanted,
    )


def test_log_times_are_24_hour_with_milliseconds(browser: Any, demo: Running) -> None:
    context = browser.new_context(locale="en-US", timezone_id="America/New_York")
    try:
        pg = context.new_page()
        pg.goto(f"{demo.url}/#/log")
        pg.wait_for_function("() => document.querySelectorAll('#log-table td.time').length > 0")
        times = pg.eval_on_selector_all(
            "#log-table td.time", "cells => cells.map(c => c.textContent)"
        )
        stamp = pg.locator("#log-table td.time").first.text_content() or ""
    finally:
        context.close()
    assert all(re.fullmatch(r"\d\d:\d\d:\d\d\.\d{3}", t) for t in times), times[:5]
    assert "M" not in stamp  # no AM/PM in an en-US browser either


def test_plugin_error_text_wraps(page: Any, demo: Running) -> None:
    page.set_viewport_size({"width": 420, "height": 800})
    page.goto(f"{demo.url}/#/plugins")
    page.locator('tr[data-plugin="broken"] button[data-action="load"]').click()
    pre = page.locator("#plugin-status pre.error")
    pre.wait_for()
    style = pre.evaluate("p => getComputedStyle(p).whiteSpace")
    widths = pre.evaluate("p => [p.scrollWidth, p.clientWidth, p.textContent.length]")
    assert style == "pre-wrap"
    assert widths[2] > 60, "the error is long enough to need wrapping at this width"
    assert widths[0] <= widths[1] + 1, f"clipped: scrollWidth {widths[0]} > {widths[1]}"


def test_laser_page_draws_a_polar_chart(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/blackboard/Laser360Interface::Laser")
    page.locator("#bb-polar").wait_for()
    page.wait_for_function("() => Blackboard.polar && Blackboard.polar.ranges.length === 360")
    page.wait_for_timeout(300)  # a few live updates
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "laser_polar.png"
    page.locator("#bb-polar").screenshot(path=str(shot))
    width, height, pixels = read_png(shot)
    returns = sum(1 for r, g, b in pixels if r > 200 and 60 < g < 120 and b < 80)
    assert width > 200 and height > 200
    assert returns > 200, f"only {returns} laser pixels"
    # beam 0 points forward (up), beam 90 to the left (counter-clockwise)
    front, left, centre = page.evaluate(
        "() => { const p = Blackboard.polar;"
        " return [p.point(0, 1), p.point(90, 1), [p.cx, p.cy]]; }"
    )
    assert abs(front[0] - centre[0]) < 1e-6 and front[1] < centre[1]
    assert left[0] < centre[0] and abs(left[1] - centre[1]) < 1e-6


def test_docs_page_lists_and_runs_operations(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/docs")
    op = page.locator('details.op[data-path="/api/blackboard/interfaces"][data-method="get"]')
    op.wait_for()
    assert page.locator("details.op").count() >= 15
    op.locator("summary").click()
    op.locator("button.execute").click()
    status = op.locator(".answer-status")
    page.wait_for_function(
        '() => document.querySelector(\'details.op[data-path="/api/blackboard/interfaces"]'
        " .answer-status').dataset.status === '200'"
    )
    assert "Position3DInterface::Pose" in (op.locator("pre.answer").text_content() or "")
    assert "200" in (status.text_content() or "")
    # a change, with the token the main page stored: set a config value through the form
    put = page.locator('details.op[data-path="/api/config/{path}"][data-method="put"]')
    put.locator("summary").click()
    put.locator('input[name="path"]').fill("test/docs/value")
    put.locator("textarea.body").fill('{"value": 42}')
    put.locator("button.execute").click()
    page.wait_for_function(
        '() => document.querySelector(\'details.op[data-path="/api/config/{path}"]'
        "[data-method=put] .answer-status').dataset.status === '200'"
    )
    assert demo.app.config.get_value("/test/docs/value") == 42
    # a missing path parameter is named, nothing is sent
    detail = page.locator('details.op[data-path="/api/blackboard/interfaces/{type}/{id}"]').first
    detail.locator("summary").click()
    detail.locator("button.execute").click()
    assert "parameter 'type' is required" in (detail.locator(".answer-status").text_content() or "")


def test_a_stale_token_is_told_what_to_do(page: Any, demo: Running) -> None:
    page.goto(f"{demo.url}/#/blackboard/NavigatorInterface::Navigator")
    page.fill("#token-input", "an-old-token-from-last-week")
    page.click("#token-form button[type=submit]")
    form = page.locator('form.msgform[data-message="CartesianGotoMessage"]')
    form.locator('button[type="submit"]').click()
    result = form.locator(".result.error")
    result.wait_for()
    text = result.text_content() or ""
    assert "wrong token" in text and "fawkes webview token" in text, text
    assert "enter it at 'token'" in text


def test_robot_view_set_pose_tool_sends_an_initial_pose(page: Any, demo: Running) -> None:
    """Issue 17 item 5: "set pose" (as RViz' 2D Pose Estimate): press, drag the heading."""
    page.goto(f"{demo.url}/#/robot")
    page.wait_for_function(
        "() => document.querySelector('#robot-status').textContent.includes('pose')"
    )
    truth = api(demo, "/api/blackboard/interfaces/Position3DInterface/SimPose/data")
    # near the true pose, so the robot is not lost for the tests after this one
    target = (round(truth["translation"][0] + 0.3, 1), round(truth["translation"][1], 1))

    def to_page(x: float, y: float) -> tuple[float, float]:
        box = page.locator("#robot-canvas").bounding_box()
        cx, cy = page.evaluate(
            "([x, y]) => { const v = Robot.view; return [v.ox + (x - v.x0) * v.scale,"
            " v.oy + (v.y1 - y) * v.scale]; }",
            [x, y],
        )
        return box["x"] + cx, box["y"] + cy

    page.click("#robot-setpose")
    assert page.get_attribute("#robot-setpose", "aria-pressed") == "true"
    start = to_page(*target)
    heading = to_page(target[0], target[1] + 1.0)  # dragged "up": yaw +90°
    page.mouse.move(*start)
    page.mouse.down()
    page.mouse.move(*heading, steps=5)
    page.mouse.up()
    page.wait_for_function(
        "() => document.querySelector('#robot-goal').textContent.includes(') set, message id')"
    )
    shown = page.text_content("#robot-goal") or ""
    m = re.search(r"pose \((-?[\d.]+), (-?[\d.]+), (-?[\d.]+)\) set", shown)
    assert m, shown
    sent = tuple(float(v) for v in m.groups())
    # where the mouse went, to a pixel
    assert abs(sent[0] - target[0]) < 0.1 and abs(sent[1] - target[1]) < 0.1, shown
    assert sent[2] == 1.57, shown
    assert page.get_attribute("#robot-setpose", "aria-pressed") == "false"  # one shot
    expected = f"re-initialised at ({sent[0]:.2f}, {sent[1]:.2f}, 1.57): initial pose from"

    def reinitialised() -> bool:
        records = api(demo, "/api/log?level=info&n=200")
        return any(expected in r["message"] for r in records)

    assert wait_until(reinitialised, 10.0)


def test_config_page_marks_changed_values(page: Any, demo: Running) -> None:
    """Issue 17 item 13: host values that differ from the defaults are marked (and filtered)."""
    cfg = demo.app.config
    cfg.set_default_uint("/test/mark/a", 1)
    cfg.set_uint("/test/mark/a", 2)  # differs from its default: changed
    cfg.set_default_uint("/test/mark/b", 1)
    cfg.set_uint("/test/mark/b", 1)  # equal to its default: not changed
    cfg.set_uint("/test/mark/c", 7)  # no default at all: changed
    page.goto(f"{demo.url}/#/config")
    page.fill("#config-prefix", "/test/mark")
    page.press("#config-prefix", "Enter")
    page.wait_for_function("() => document.querySelectorAll('#config-table tbody tr').length === 3")
    marked = page.eval_on_selector_all(
        "#config-table tbody tr.cfg-changed", "rows => rows.map(r => r.dataset.path)"
    )
    assert marked == ["/test/mark/a", "/test/mark/c"]
    mark = page.locator('tr[data-path="/test/mark/a"] .cfg-changed-mark')
    assert mark.text_content() == "changed" and mark.get_attribute("title") == "default: 1"
    assert (
        page.locator('tr[data-path="/test/mark/c"] .cfg-changed-mark').get_attribute("title")
        == "no default"
    )
    page.check("#config-changed")
    page.wait_for_function("() => document.querySelectorAll('#config-table tbody tr').length === 2")
    # resetting the value takes the mark away
    page.locator('tr[data-path="/test/mark/a"]').locator("button", has_text="reset").click()
    page.wait_for_function("() => document.querySelectorAll('#config-table tbody tr').length === 1")
    assert cfg.get_uint("/test/mark/a") == 1
    page.uncheck("#config-changed")
    page.wait_for_function("() => document.querySelectorAll('#config-table tbody tr').length === 3")
    assert page.locator('tr[data-path="/test/mark/a"] .cfg-changed-mark').count() == 0

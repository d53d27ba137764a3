"""The Section 5.6 GUI in a real browser: Playwright driving Debian's Chromium
(``executable_path``; browsers cannot be downloaded here) against ``python -m gui.app`` on a
free 127.0.0.1 port.

Checked: the demo, an LQR and a PID design, linear and nonlinear runs, the animation advancing
and the plots filling in step with it (the Bokeh data source of the animated run grows), pause,
the time slider, two runs overlaid, the System view with its rendered maths, CSV export, a
saved session loaded again, bad values (M = -1, a non-numeric Q) answered by a message in the
box and under the field, and that the page never asks any host but 127.0.0.1.

Chromium missing: the tests fail under CI (``.ci/run`` installs it) and are skipped locally
with the reason.  ``PIDKIT_GUI_SCREENSHOT=path.png`` also saves a screenshot of the main view
(how ``docs/gui-main.png`` was made).
"""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from playwright.sync_api import expect

#: one worker runs them all under ``pytest -n`` (``--dist loadgroup``): one GUI server, one
#: Chromium, instead of one per worker on two cores; ``make test-fast`` leaves them out.
pytestmark = [pytest.mark.xdist_group("browser"), pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
START_TIMEOUT = 120.0
WAIT = 60_000  # ms: the first clicks may have to build the symbolic models


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_server():
    """``(proc, port, output lines, started)``: ``python -m gui.app`` on a free port, waited for
    until it says it serves (``started``) or exits."""
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "gui.app", "--port", str(port), "--no-browser"], cwd=ROOT,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
    lines: list[str] = []
    ready = threading.Event()

    def drain():
        for line in proc.stdout:
            lines.append(line)
            if "serving on" in line:
                ready.set()

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    end = time.monotonic() + START_TIMEOUT
    while not ready.wait(0.2) and proc.poll() is None and time.monotonic() < end:
        pass
    if proc.poll() is not None:
        reader.join(5)
    return proc, port, lines, ready.is_set()


@pytest.fixture(scope="module")
def server():
    # The port is free when chosen; another process (a parallel test worker) may take it before
    # the server binds it: then the server exits saying it cannot listen, and we try another.
    for _ in range(3):
        proc, port, lines, started = _start_server()
        if started or proc.poll() is None or "cannot listen" not in "".join(lines):
            break
    if not started:
        proc.kill()
        raise RuntimeError("the GUI server did not start:\n" + "".join(lines[-30:]))
    url = f"http://127.0.0.1:{port}/"
    assert url in "".join(lines)  # it prints its address
    yield url
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:  # pragma: no cover
        proc.kill()
        proc.wait()


@pytest.fixture
def page(browser, server):
    ctx = browser.new_context(accept_downloads=True, viewport={"width": 1500, "height": 1100})
    pg = ctx.new_page()
    pg.set_default_timeout(WAIT)
    requests: list[str] = []
    pg.on("request", lambda r: requests.append(r.url))
    pg.goto(server, wait_until="networkidle")
    pg.locator(".pk-run button").wait_for()
    yield pg
    outside = [u for u in requests
               if not re.match(r"^(https?|wss?)://127\.0\.0\.1:\d+/|^blob:http://127\.0\.0\.1",
                               u) and not u.startswith("data:")]
    ctx.close()
    assert not outside, f"the page fetched from outside 127.0.0.1: {outside[:5]}"


# ------------------------------------------------------------------------------ helpers
def messages(pg) -> list[str]:
    return pg.locator(".pk-msgbox .pk-msg").all_inner_texts()


def wait_message(pg, pattern: str, timeout: float = 60.0) -> str:
    rx = re.compile(pattern)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for m in messages(pg):
            if rx.search(m):
                return m
        pg.wait_for_timeout(200)
    raise AssertionError(f"no message matching {pattern!r}; got {messages(pg)[:5]}")


def source_length(pg, name: str) -> int:
    return pg.evaluate("(n) => { const s = Bokeh.documents[0].get_model_by_name(n);"
                       " return s ? s.data.t.length : -1 }", name)


def anim_bob_x(pg) -> float:
    return pg.evaluate("() => { const s = Bokeh.documents[0].get_model_by_name('anim_points');"
                       " const x = s.data.x; return x.length ? x[x.length - 1] : NaN }")


def time_label(pg) -> float:
    """The animation's time, from the drawing's title ('... t = 1.25 s')."""
    txt = pg.evaluate("() => Bokeh.documents[0].get_model_by_name('anim_fig').title.text")
    return float(re.search(r"t = ([0-9.]+) s", txt).group(1))


def last_time(pg, name: str) -> float:
    return pg.evaluate("(n) => { const s = Bokeh.documents[0].get_model_by_name(n);"
                       " return s.data.t[s.data.t.length - 1] }", name)


def wait_until(pg, predicate, what: str, timeout: float = 60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = predicate()
        if v:
            return v
        pg.wait_for_timeout(200)
    raise AssertionError(f"timed out waiting for {what}")


def fill(pg, cls: str, value: str) -> None:
    box = pg.locator(f".{cls} input")
    box.fill(value)
    box.press("Enter")


def click(pg, cls: str) -> None:
    pg.locator(f".{cls} button").first.click()


def choose(pg, group: str, label: str) -> None:
    pg.locator(f".{group} button").filter(has_text=re.compile(rf"^{re.escape(label)}$")).click()


def open_section(pg, title: str) -> None:
    pg.get_by_text(title, exact=True).click()


def run_and_wait(pg, run_id: int) -> None:
    n = len(messages(pg))
    click(pg, "pk-run")
    pg.wait_for_function(f"() => {{ const s = Bokeh.documents[0].get_model_by_name('run_{run_id}');"
                         " return s !== null && s !== undefined }", timeout=WAIT)
    end = time.monotonic() + 60
    while len(messages(pg)) <= n and time.monotonic() < end:
        pg.wait_for_timeout(100)


# -------------------------------------------------------------------------------- tests
def test_demo_lqr_pid_linear_nonlinear_animation_and_overlay(page):
    pg = page
    click(pg, "pk-demo")
    wait_message(pg, r"Demo loaded")
    wait_message(pg, r"LQR: K = ")
    # LQR on the nonlinear model (the demo's choice)
    run_and_wait(pg, 1)
    wait_message(pg, r"#1 LQR \(nonlinear\): simulated 10 s")
    # the animation advances, the pendulum moves and the plots are drawn in step with it
    wait_until(pg, lambda: time_label(pg) > 0, "the animation to start")
    n1, t1, x1 = source_length(pg, "run_1"), time_label(pg), anim_bob_x(pg)
    wait_until(pg, lambda: time_label(pg) > t1 + 0.2, "the animation to advance")
    n2, x2 = source_length(pg, "run_1"), anim_bob_x(pg)
    assert n2 > n1 > 0 and x2 != x1, (n1, n2, x1, x2)
    assert last_time(pg, "run_1") <= time_label(pg) + 1e-9
    # pause
    pg.locator(".pk-player button.pause").click()
    pg.wait_for_timeout(500)
    tp = time_label(pg)
    pg.wait_for_timeout(1000)
    assert time_label(pg) == tp and tp < 10
    # the time slider jumps the animation (frame 150 = 7.5 s) and the plots with it
    pg.locator(".pk-player input[type=range]").fill("150")
    wait_until(pg, lambda: abs(time_label(pg) - 7.5) < 1e-6, "the slider to move the time")
    assert abs(last_time(pg, "run_1") - 7.5) < 1e-6
    assert source_length(pg, "run_1") == 751
    # play on at 4x, then jump to the end
    pg.locator(".pk-speed select").select_option("4x")
    pg.locator(".pk-player button.play").click()
    wait_until(pg, lambda: time_label(pg) > 7.6, "the animation to play on")
    pg.locator(".pk-player button.last").click()
    wait_until(pg, lambda: source_length(pg, "run_1") == 1001, "the end of the run")
    assert time_label(pg) == 10.0
    # a PID: the SBL/Kharitonov one-click design, on the linear model
    open_section(pg, "PID (two loops, [1])")
    click(pg, "pk-b-sbl")
    wait_message(pg, r"SBL-PID \(5\.18\): Kharitonov ±20 %: cart loop robustly stable")
    wait_message(pg, r"cart-mass|closed-loop poles \(linear model\)")
    expect(pg.locator(".pk-mass div").first).to_contain_text("stable for 0 < M <")
    choose(pg, "pk-controller", "PID")
    choose(pg, "pk-model", "linear")
    run_and_wait(pg, 2)
    wait_message(pg, r"#2 SBL-PID \(5\.18\) \(linear\): simulated 10 s")
    wait_until(pg, lambda: source_length(pg, "run_2") > 1, "the second run to be drawn")
    assert source_length(pg, "run_1") == 1001  # the earlier run stays, drawn in full
    assert pg.locator(".pk-anim-run select option").count() == 2  # two runs overlaid
    shot = os.environ.get("PIDKIT_GUI_SCREENSHOT")
    if shot:
        pg.locator(".pk-player input[type=range]").fill("200")
        wait_until(pg, lambda: source_length(pg, "run_2") == 1001, "the end of run 2")
        pg.evaluate("() => { window.scrollTo(0, 0); for (const e of document.querySelectorAll"
                    "('*')) if (e.scrollTop) e.scrollTop = 0 }")
        pg.set_viewport_size({"width": 1500, "height": 960})
        pg.wait_for_timeout(1500)
        pg.screenshot(path=shot)


def test_system_view_shows_rendered_maths_and_the_free_body_diagram(page):
    pg = page
    click(pg, "pk-system-info")
    pg.wait_for_function("() => Bokeh.documents[0].get_model_by_name('fbd_fig') !== null")
    expect(pg.locator(".pk-system-tab mjx-container svg").first).to_be_visible()
    assert pg.locator(".pk-system-tab mjx-container").count() >= 4  # rendered maths (SVG)
    labels = pg.evaluate("() => { for (const m of Bokeh.documents[0]._all_models.values())"
                         " if (m.data && m.data.label && m.data.x0) return m.data.label;"
                         " return [] }")
    assert any(lab.startswith("m g = 2.26 N") for lab in labels)


def test_csv_export_and_saved_session_loads_again(page, browser, server, tmp_path):
    pg = page
    click(pg, "pk-demo")
    wait_message(pg, r"Demo loaded")
    run_and_wait(pg, 1)
    with pg.expect_download() as d:
        click(pg, "pk-csv")
    path = tmp_path / "run.csv"
    d.value.save_as(path)
    rows = list(csv.reader(path.open()))
    assert rows[0][:4] == ["t", "x", "xdot", "theta"]
    assert len(rows) == 1002 and float(rows[1][3]) == pytest.approx(0.1)
    with pg.expect_download() as d:
        click(pg, "pk-json")
    spath = tmp_path / "session.json"
    d.value.save_as(spath)
    saved = json.loads(spath.read_text())
    assert saved["format"] == "pidkit-gui-session" and len(saved["runs"]) == 1
    # a fresh page (a new session) loads it
    ctx = browser.new_context(viewport={"width": 1500, "height": 1100})
    pg2 = ctx.new_page()
    pg2.set_default_timeout(WAIT)
    pg2.goto(server, wait_until="networkidle")
    pg2.locator(".pk-run button").wait_for()
    pg2.locator(".pk-load input[type=file]").set_input_files(str(spath))
    wait_message(pg2, r"session loaded: 1 run\(s\)")
    pg2.wait_for_function("() => Bokeh.documents[0].get_model_by_name('run_1') !== null")
    assert pg2.locator(".pk-anim-run select option").count() == 1
    ctx.close()


def test_bad_values_give_messages_not_tracebacks(page):
    pg = page
    fill(pg, "pk-f-CIPS-system-M", "-1")
    click(pg, "pk-run")
    msg = wait_message(pg, r"cart mass M must be positive")
    assert msg.startswith("[error]") and "Traceback" not in msg
    expect(pg.locator(".pk-e-CIPS-system-M div").first).to_contain_text("must be positive")
    fill(pg, "pk-f-CIPS-system-M", "2.4")
    fill(pg, "pk-f-CIPS-controller-Q", "abc")
    choose(pg, "pk-controller", "LQR")
    click(pg, "pk-run")
    msg = wait_message(pg, r"Q: 'abc'")
    assert msg.startswith("[error]")
    expect(pg.locator(".pk-e-CIPS-controller-Q div").first).to_contain_text("abc")
    expect(pg.locator(".pk-e-CIPS-system-M")).to_be_hidden()
    # the page is not frozen: fix the value and run
    fill(pg, "pk-f-CIPS-controller-Q", "1, 1, 1, 1")
    run_and_wait(pg, 1)
    wait_message(pg, r"#1 LQR \(nonlinear\): simulated")
    assert not any("Traceback" in m for m in messages(pg))

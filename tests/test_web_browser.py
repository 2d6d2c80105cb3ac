"""The web page in a real browser: Playwright driving Debian's Chromium, headless,
against ``robopt serve``'s app on loopback (uvicorn in a thread, a temporary store).

Covers: drawing on the sketchpad with mouse events (snapping, rubber band, the
cursor change, a new polyline after a pause), saving the sketch; the design
form's field validation; a synthesis of the thesis design on the thesis ellipse
with live progress, the animation's clock running, the structural error shown;
an exact plan; the pick & place slide.  Screenshots go to docs/screenshots/ with ROBOPT_SCREENSHOTS=1.

If Chromium cannot be launched these tests FAIL with a message saying how to
install it (``apt-get install -y chromium``, which `make test` does on a fresh
machine) — they never skip.
"""

import os
import tempfile
import socket
import threading
import time
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("ROBOPT_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
# Screenshots are taken on every run (and their size checked); they replace the ones
# in docs/screenshots/ only when ROBOPT_SCREENSHOTS=1, so a test run leaves the tree clean.
DOC_SHOTS = Path(__file__).resolve().parents[1] / "docs" / "screenshots"
SHOTS = DOC_SHOTS if os.environ.get("ROBOPT_SCREENSHOTS") == "1" else \
    Path(tempfile.gettempdir()) / "robopt-screenshots"
TIMEOUT = 30_000  # ms, every wait is bounded


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    import uvicorn

    from robopt.web import create_app
    port = _free_port()
    app = create_app(tmp_path_factory.mktemp("browser") / "store.db")
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    t0 = time.time()
    while not srv.started:
        if time.time() - t0 > 20 or not th.is_alive():
            pytest.fail("the web server did not start within 20 s")
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    srv.should_exit = True
    th.join(10)


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("the Python package 'playwright' is missing: pip install -e '.[test]'")
    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM}: install Debian's chromium "
                    "(apt-get update && apt-get install -y chromium; `make test` does it as root)")
    pw = sync_playwright().start()
    try:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True, timeout=TIMEOUT)
    except Exception as exc:  # noqa: BLE001 - the message says what to do
        pw.stop()
        pytest.fail(f"Chromium at {CHROMIUM} could not be launched: {exc}")
    yield b
    b.close()
    pw.stop()


@pytest.fixture
def page(browser, server):
    ctx = browser.new_context(viewport={"width": 1400, "height": 900})
    pg = ctx.new_page()
    pg.set_default_timeout(TIMEOUT)
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    external = []
    pg.on("request", lambda r: None if r.url.startswith(server) else external.append(r.url))
    pg.goto(server + "/")
    pg.wait_for_function("window.robopt && window.robopt.ready && window.robopt.design")
    yield pg
    assert not errors, errors
    assert not external, f"the page fetched from elsewhere: {external}"
    ctx.close()


def _shot(pg, name, selector="main"):
    SHOTS.mkdir(parents=True, exist_ok=True)
    f = SHOTS / f"{name}.png"
    pg.locator(selector).screenshot(path=str(f))
    assert f.stat().st_size < 300_000, f"{f} is {f.stat().st_size} bytes"


def _canvas_point(pg, x, y):
    """Page coordinates of the world point (x, y) on the sketchpad."""
    return pg.evaluate("""([x, y]) => {
        const c = document.querySelector('#sketch'), g = window.robopt.sketch.grid;
        const r = c.getBoundingClientRect(), k = (Math.min(c.width, c.height) - 48) / (2 * g.R);
        return [r.left + (c.width / 2 + x * k) * r.width / c.width,
                r.top + (c.height / 2 - y * k) * r.height / c.height];
    }""", [x, y])


def test_sketchpad_draw_snap_rubber_band_save(page):
    pg = page
    g = pg.evaluate("window.robopt.sketch.grid")
    assert g["lines"] == 41 and g["R"] == 4.0 and abs(g["cell"] - 0.2) < 1e-12
    assert "1 cell = 0.2 ft" in pg.inner_text("#sk-scale")
    # a polyline of clicks slightly off the grid: each snaps to the nearest intersection
    for x, y in [(3.47, 0.04), (3.02, 0.61), (2.38, 0.83)]:
        pg.mouse.click(*_canvas_point(pg, x, y))
        assert pg.evaluate("window.robopt.sketch.cursor") == "copy"  # the cursor changed shape
    pts = pg.evaluate("window.robopt.sketch.polylines")
    assert pts == [[[3.4, 0.0], [3.0, 0.6], [2.4, 0.8]]]
    pg.wait_for_function("window.robopt.sketch.cursor === 'crosshair'", timeout=2000)
    # the rubber band follows the cursor from the last fixed point
    pg.mouse.move(*_canvas_point(pg, 1.81, 0.39))
    rb = pg.evaluate("window.robopt.sketch.rubber")
    assert rb == {"from": [2.4, 0.8], "to": [1.8, 0.4]}
    pg.mouse.move(*_canvas_point(pg, 2.0, -0.2))
    assert pg.evaluate("window.robopt.sketch.rubber.to") == [2.0, -0.2]
    # a double-click ends the polyline; the next clicks start a new one
    pg.mouse.dblclick(*_canvas_point(pg, 1.8, 0.4))
    assert pg.evaluate("window.robopt.sketch.current") is None
    assert pg.evaluate("window.robopt.sketch.rubber") is None
    pg.mouse.click(*_canvas_point(pg, 1.6, 0.0))
    pg.mouse.click(*_canvas_point(pg, 1.6, -0.6))
    # a drag stroke, then the pen lifted for > 400 ms: a third polyline
    pg.mouse.move(*_canvas_point(pg, 2.2, -0.6))
    pg.mouse.down()
    pg.mouse.move(*_canvas_point(pg, 2.6, -0.6), steps=4)
    pg.mouse.up()
    pg.wait_for_timeout(500)
    pg.mouse.click(*_canvas_point(pg, 3.0, -1.0))
    lines = pg.evaluate("window.robopt.sketch.polylines")
    assert len(lines) == 3, lines
    assert lines[0][-1] == [1.8, 0.4] and lines[1][:2] == [[1.6, 0.0], [1.6, -0.6]]
    assert lines[2][-1] == [3.0, -1.0]
    pg.click("#sk-delete")
    assert len(pg.evaluate("window.robopt.sketch.polylines")) == 2
    # coarser grid: 21 lines, every fifth brighter, snapping to 0.4
    pg.fill("#sk-lines", "21")
    assert abs(pg.evaluate("window.robopt.sketch.grid.cell") - 0.4) < 1e-12
    pg.fill("#sk-lines", "41")
    pg.mouse.click(*_canvas_point(pg, 2.0, -1.4))
    pg.mouse.move(*_canvas_point(pg, 2.79, -1.21))
    assert pg.evaluate("window.robopt.sketch.rubber") == {"from": [2.0, -1.4], "to": [2.8, -1.2]}
    _shot(pg, "sketchpad")
    pg.fill("#sk-name", "browser sketch")
    pg.click("#sk-save")
    pg.wait_for_function("document.querySelector('#sk-status').textContent.includes('saved as path')")
    assert "polylines" in pg.evaluate("window.robopt.path")
    rec = pg.evaluate("fetch('/api/paths/' + window.robopt.pathId).then(r => r.json())")
    assert rec["data"]["polylines"][0][:3] == [[3.4, 0.0], [3.0, 0.6], [2.4, 0.8]]
    assert "1 cell = 0.2 ft" in rec["data"]["scale"]
    pg.click("#sk-clear")
    assert pg.evaluate("window.robopt.sketch.polylines") == []


def test_design_form_field_validation(page):
    pg = page
    pg.click("#tabs button[data-tab=design]")
    pg.fill('[data-field="link[1].cg"]', "5")
    pg.wait_for_selector('[data-field="link[1].cg"].invalid')
    assert pg.inner_text('[data-err="link[1].cg"]') == "must lie on the link, in [0, length = 1.17]"
    pg.fill('[data-field="link[1].cg"]', "0.76")
    pg.wait_for_function("!document.querySelector('[data-field=\"link[1].cg\"]').classList.contains('invalid')")
    pg.fill('[data-field="link[0].mass"]', "-1")
    pg.wait_for_selector('[data-field="link[0].mass"].invalid')
    assert pg.inner_text('[data-err="link[0].mass"]') == "must be > 0"
    _shot(pg, "design-form")
    pg.fill('[data-field="link[0].mass"]', "0.25")
    pg.wait_for_function("document.querySelector('#de-status').textContent.startsWith('valid')")
    # the parametric path editor previews live and refuses code
    pg.click("#tabs button[data-tab=path]")
    pg.select_option("#pa-type", "expression")
    pg.wait_for_function("document.querySelector('#pa-status').textContent.startsWith('length')")
    pg.fill('#pa-fields [name="x"]', "__import__('os').getcwd()")
    pg.wait_for_selector('#pa-fields [name="x"].invalid')
    pg.select_option("#pa-preset", "ellipse")
    pg.wait_for_function("document.querySelector('#pa-status').textContent.startsWith('length 4.8')")
    _shot(pg, "path-editor")


def test_synthesis_thesis_ellipse_progress_animation_error(page):
    pg = page
    pg.click("#tabs button[data-tab=runs]")
    assert pg.evaluate("window.robopt.path.type") == "ellipse"
    assert pg.evaluate("window.robopt.design.name") == "thesis fig. 19"
    pg.select_option("#ru-kind", "synthesize")
    pg.click("#ru-start")
    # live progress: iterations and errors arrive while the job runs (or in its history)
    pg.wait_for_function("window.robopt.job && window.robopt.job.history.length > 3")
    assert pg.evaluate("window.robopt.job.history[0].iteration") >= 1
    pg.wait_for_function("window.robopt.job.status === 'done'")
    assert "iteration" in pg.inner_text("#ru-progress")
    # progress came by server-sent events (not polling): the job snapshot, pushes, the end
    assert pg.evaluate("window.robopt.job.transport") == "sse"
    assert pg.evaluate("window.robopt.job.events") >= 2
    _shot(pg, "runs")
    # the slides open on the animation: the clock runs
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'synthesis'")  # the CLI's run kind
    c1 = pg.inner_text("#clock")
    pg.wait_for_timeout(400)
    c2 = pg.inner_text("#clock")
    assert c1 != c2 and c2.startswith("t = ")
    _shot(pg, "slide-animation")
    pg.click("#an-play")
    c3 = pg.inner_text("#clock")
    pg.wait_for_timeout(300)
    assert pg.inner_text("#clock") == c3  # paused
    pg.click("#slide-nav button[data-slide='3']")
    err = float(pg.inner_text("#structural-error"))
    assert 0 < err < 0.000771  # better than the thesis's 0.000771
    _shot(pg, "slide-error")
    pg.click("#slide-nav button[data-slide='1']")
    assert pg.locator("#ch-torque path").count() == 3
    assert pg.locator("#ch-theta path").count() == 3
    _shot(pg, "slide-design")


def test_plan_and_pickplace_slides(page):
    pg = page
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "plan-topt")
    pg.click("#ru-start")
    pg.wait_for_function("window.robopt.job && window.robopt.job.status === 'done'")
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'plan'")
    assert "time-optimal" in pg.evaluate("window.robopt.run.result.method").lower() or \
        pg.evaluate("window.robopt.run.result.lap_time") > 0
    pg.click("#tabs button[data-tab=design]")
    pg.select_option("#de-preset", "pickplace-arm")
    pg.wait_for_function("window.robopt.design && window.robopt.design.link[1].length === 1.33")
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "pickplace")
    pg.click("#ru-start")
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'pickplace'")
    assert "caught" in pg.inner_text("#pp-summary")
    c1 = pg.inner_text("#pp-clock")
    pg.wait_for_timeout(1500)
    assert pg.inner_text("#pp-clock") != c1
    _shot(pg, "slide-pickplace")


def test_sse_progress_and_cancel_from_the_page(page):
    """A long synthesis (100 segments, automatic guesses, 10 starts, polish) followed by events
    and cancelled from the page's button: the job ends `cancelled` within 1 s of the click."""
    pg = page
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "synthesize")
    pg.fill("#ru-segments", "100")
    pg.select_option("#ru-guess", "auto")
    pg.fill("#ru-starts", "10")
    pg.click("#ru-start")
    pg.wait_for_function("window.robopt.job && window.robopt.job.status === 'running' && "
                         "window.robopt.job.events >= 1")
    assert pg.evaluate("window.robopt.job.transport") == "sse"
    t0 = time.time()
    pg.click("#ru-cancel")
    pg.wait_for_function("window.robopt.job.status === 'cancelled'", timeout=5000)
    assert time.time() - t0 <= 1.5  # 1 s for the cancel plus the event's trip to the page
    assert "cancelled" in pg.inner_text("#ru-status")


def _design_cell(pg, field):
    return pg.locator(f'#tab-design [data-field="{field}"]')


def test_start_disabled_while_invalid_and_the_run_uses_the_screen(page):
    """Issue #15.2: Start is disabled while any field is invalid, every error is listed at once,
    and the run is made of exactly what is on screen (the request carries it, the record shows it)."""
    pg = page
    pg.click("#tabs button[data-tab=design]")
    _design_cell(pg, "link[1].cg").fill("5")            # off the 1.17 ft link: the package refuses it
    pg.wait_for_function("window.robopt.forms.design && window.robopt.forms.design.includes('cg')")
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "maxspeed")
    pg.fill("#ru-tmax", "20, 0")                          # two bad values in the run form as well
    pg.wait_for_function("document.querySelector('#ru-start').disabled")
    errors = pg.locator("#ru-errors li").all_inner_texts()
    assert any(e.startswith("design:") and "cg" in e for e in errors), errors
    assert any(e.startswith("torque_max") for e in errors), errors  # both shown at once
    assert pg.locator("#ru-tmax.invalid").count() == 1
    pg.fill("#ru-tmax", "20")
    pg.wait_for_function("window.robopt.blocked.length === 1")  # only the design is left
    assert pg.is_disabled("#ru-start")
    pg.click("#tabs button[data-tab=design]")
    _design_cell(pg, "link[1].cg").fill("0.6")
    _design_cell(pg, "link[0].mass").fill("0.125")        # what is on screen now
    pg.wait_for_function("window.robopt.forms.design === null")
    pg.click("#tabs button[data-tab=runs]")
    pg.wait_for_function("!document.querySelector('#ru-start').disabled")
    pg.click("#ru-start")
    pg.wait_for_function("window.robopt.job && window.robopt.job.status === 'done'")
    req = pg.evaluate("window.robopt.job.request")
    assert req["design"]["link"][0]["mass"] == 0.125 and req["design"]["link"][1]["cg"] == 0.6
    assert req["params"]["torque_max"] == [20]
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'maxspeed'")
    design = pg.evaluate("window.robopt.run.result.design")
    assert design["link"][0]["mass"] == 0.125 and design["link"][1]["cg"] == 0.6
    assert pg.evaluate("window.robopt.run.result.torque_max") == [20, 20, 20]  # the one bound typed, per motor


def test_state_survives_reload_names_typed_open_saved(page, server):
    """Issue #15.1: the page's design, path, run form and tab survive a reload; a path's name is
    what the user typed (else its type), never the preset left selected; saved designs and
    paths reopen from the store."""
    pg = page
    pg.click("#tabs button[data-tab=path]")
    assert pg.input_value("#pa-preset") == "ellipse"
    pg.select_option("#pa-type", "expression")            # a figure-eight, the ellipse preset was selected
    pg.fill('#pa-fields [name="x"]', "2.6 + 0.6*sin(2*pi*u)")
    pg.fill('#pa-fields [name="y"]', "0.4*sin(4*pi*u)")
    pg.fill("#pa-name", "figure eight")
    pg.wait_for_function("window.robopt.forms.path === null")
    pg.click("#pa-save")
    pg.wait_for_function("document.querySelector('#pa-status').textContent.includes('saved')")
    pg.fill("#pa-name", "")
    pg.click("#pa-save")
    pg.wait_for_function("document.querySelector('#pa-status').textContent.includes('expression path')")
    names = [p["name"] for p in pg.evaluate("fetch('/api/paths').then(r => r.json())")]
    assert "figure eight" in names and "expression path" in names and "ellipse" not in names
    pg.fill("#pa-name", "figure eight")
    pg.click("#pa-use")
    pg.click("#tabs button[data-tab=design]")
    pg.fill("#de-name", "my arm")
    _design_cell(pg, "link[0].length").fill("1.25")
    pg.wait_for_function("window.robopt.forms.design === null && window.robopt.design.name === 'my arm'")
    pg.click("#de-save")
    pg.wait_for_function("document.querySelector('#de-status').textContent.includes('my arm')")
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "plan-speed")
    pg.fill("#ru-speed", "0.75")
    pg.click("#tabs button[data-tab=design]")
    pg.wait_for_timeout(400)                              # past the 200 ms save of the page state
    pg.reload()
    pg.wait_for_function("window.robopt && window.robopt.ready && window.robopt.design")
    assert pg.evaluate("window.robopt.tab") == "design"
    assert pg.input_value("#de-name") == "my arm" and _design_cell(pg, "link[0].length").input_value() == "1.25"
    assert pg.input_value("#pa-type") == "expression" and pg.input_value("#pa-name") == "figure eight"
    assert pg.input_value('#pa-fields [name="x"]') == "2.6 + 0.6*sin(2*pi*u)"
    assert pg.evaluate("window.robopt.path.x") == "2.6 + 0.6*sin(2*pi*u)"
    assert pg.evaluate("window.robopt.pathName") == "figure eight"
    assert pg.input_value("#ru-kind") == "plan-speed" and pg.input_value("#ru-speed") == "0.75"
    # open a saved design: the thesis preset first, then "my arm" from the store
    pg.select_option("#de-preset", "thesis-1984")
    pg.wait_for_function("document.querySelector('#de-name').value !== 'my arm'")
    pg.wait_for_function("document.querySelectorAll('#de-open option').length > 1")
    pg.select_option("#de-open", label="my arm (v1)")
    pg.wait_for_function("document.querySelector('#de-name').value === 'my arm'")
    assert _design_cell(pg, "link[0].length").input_value() == "1.25"
    # and a saved path
    pg.click("#tabs button[data-tab=path]")
    pg.wait_for_function("document.querySelectorAll('#pa-open option').length > 2")
    pg.select_option("#pa-open", label="figure eight (v1)")
    pg.wait_for_function("window.robopt.pathName.startsWith('figure eight v1')")

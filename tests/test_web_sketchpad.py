"""The sketchpad and the plots as a CAD tool (issue #15 items 3 and 4), in a real browser
(Playwright + Debian's Chromium, headless; the fixtures of tests/test_web_browser.py).

Covers: undo/redo by keys and buttons (Clear undone too) reaching the saved path; wheel zoom
about the cursor, middle-button and Space+drag pan, zoom buttons and Fit, checked through the
canvas -> model mapping of real clicks; the arm drawn at its start pose (against
robopt.kinematics.joint_positions), its reach, the web band and its direction; the frame
(absolute / on the web) of sketches and CSV imports carried into the saved path record; the
torque-limit lines and round ticks of the plots.
"""

import math

import numpy as np
import pytest

from test_web_browser import browser, page, server  # noqa: F401 - the shared fixtures

K0_MARGIN = 24  # px: the sketchpad's margin at zoom 1 (viewport() in app.js)


def _geom(pg):
    """Canvas size, its page rectangle and the grid's half span R."""
    return pg.evaluate("""() => { const c = document.querySelector('#sketch'), r = c.getBoundingClientRect();
        return {w: c.width, h: c.height, left: r.left, top: r.top, rw: r.width, rh: r.height,
                R: window.robopt.sketch.grid.R}; }""")


def _page_xy(g, x, y, zoom=1.0, cx=0.0, cy=0.0):
    """Page coordinates of the model point (x, y) for a view (zoom, centre): computed here,
    independently of the page's code (k = (min(W, H) - 2 margin) / (2 R) pixels per unit at zoom 1)."""
    k = (min(g["w"], g["h"]) - 2 * K0_MARGIN) / (2 * g["R"]) * zoom
    px, py = g["w"] / 2 + (x - cx) * k, g["h"] / 2 - (y - cy) * k
    return g["left"] + px * g["rw"] / g["w"], g["top"] + py * g["rh"] / g["h"]


def _lines(pg):
    return pg.evaluate("window.robopt.sketch.polylines")


def _saved(pg, name):
    pg.fill("#sk-name", name)
    pg.click("#sk-save")
    pg.wait_for_function(f"document.querySelector('#sk-status').textContent.includes('{name}')")
    return pg.evaluate("fetch('/api/paths/' + window.robopt.pathId).then(r => r.json())")


def test_undo_redo_keys_buttons_and_clear(page):
    pg = page
    g = _geom(pg)
    pts = [(3.4, 0.0), (3.0, 0.6), (2.4, 0.8)]
    for x, y in pts:
        pg.mouse.click(*_page_xy(g, x, y))
    assert _lines(pg) == [[list(p) for p in pts]]
    assert pg.is_disabled("#sk-redo") and not pg.is_disabled("#sk-undo")
    pg.keyboard.press("Control+z")
    assert _lines(pg) == [[[3.4, 0.0], [3.0, 0.6]]]
    rec = _saved(pg, "undone sketch")            # the saved path has the 2 points left
    assert rec["data"]["polylines"] == [[[3.4, 0.0], [3.0, 0.6]]]
    pg.focus("#sketch")
    pg.keyboard.press("Control+Shift+z")         # redo
    assert _lines(pg) == [[list(p) for p in pts]]
    pg.click("#sk-undo")
    pg.click("#sk-undo")
    assert _lines(pg) == [[[3.4, 0.0]]]
    pg.click("#sk-redo")
    assert _lines(pg) == [[[3.4, 0.0], [3.0, 0.6]]]
    # a new point after an undo continues the polyline and drops the redo history
    pg.mouse.click(*_page_xy(g, 2.0, -0.4))
    assert _lines(pg) == [[[3.4, 0.0], [3.0, 0.6], [2.0, -0.4]]]
    assert pg.is_disabled("#sk-redo")
    # Delete last and Clear are undone like any other change
    pg.click("#sk-delete")
    assert _lines(pg) == [[[3.4, 0.0], [3.0, 0.6]]]
    pg.click("#sk-clear")
    assert _lines(pg) == []
    pg.focus("#sketch")
    pg.keyboard.press("Control+z")
    assert _lines(pg) == [[[3.4, 0.0], [3.0, 0.6]]]
    pg.keyboard.press("Control+y")               # the other redo spelling: Clear again
    assert _lines(pg) == []
    pg.keyboard.press("Control+z")
    pg.keyboard.press("Control+z")
    assert _lines(pg) == [[[3.4, 0.0], [3.0, 0.6], [2.0, -0.4]]]
    # in a text field Ctrl+Z belongs to the field, not to the drawing
    pg.click("#sk-name")
    pg.keyboard.press("Control+z")
    assert len(_lines(pg)[0]) == 3
    # the shortcuts are listed on the page
    keys = pg.inner_text("#sk-keys")
    for k in ("Ctrl", "Z", "Shift", "redo", "zoom", "pan", "fit"):
        assert k in keys, k


def test_zoom_about_cursor_pan_fit(page):
    pg = page
    g = _geom(pg)
    assert pg.evaluate("window.robopt.sketch.view") == {"zoom": 1, "cx": 0, "cy": 0}
    # wheel up by 3 x 100 px about the model point (2.0, 1.0): zoom e^(0.002 * 300) (app.js)
    anchor = _page_xy(g, 2.0, 1.0)
    pg.mouse.move(*anchor)
    for _ in range(3):
        pg.mouse.wheel(0, -100)
    pg.wait_for_function("Math.abs(window.robopt.sketch.view.zoom - Math.exp(0.6)) < 1e-9")
    v = pg.evaluate("window.robopt.sketch.view")
    z = math.exp(0.6)
    # the point under the cursor stays put: centre c = p - (p - c0) / z, with c0 = 0; mouse
    # events carry whole pixels, so p is within half a pixel (0.5 / k0 ft) of (2.0, 1.0)
    half_px = 0.5 * g["rw"] / g["w"] / ((min(g["w"], g["h"]) - 2 * K0_MARGIN) / (2 * g["R"]))
    assert v["cx"] == pytest.approx(2.0 * (1 - 1 / z), abs=half_px)
    assert v["cy"] == pytest.approx(1.0 * (1 - 1 / z), abs=half_px)
    assert pg.evaluate("window.robopt.sketch.grid.cell") == pytest.approx(0.2)  # still ft cells
    pg.mouse.click(*anchor)
    # one cell (0.2 ft) to the right at this zoom is 0.2 k z pixels; at zoom 1 the same pixel
    # offset would be 0.2 z = 0.36 ft and snap to 2.4, so 2.2 proves the mapping changed
    pg.mouse.click(*_page_xy(g, 2.2, 1.0, z, v["cx"], v["cy"]))
    assert _lines(pg) == [[[2.0, 1.0], [2.2, 1.0]]]
    # pan with the middle button: the drawing follows the mouse; no point is drawn
    a = _page_xy(g, 2.2, 1.0, z, v["cx"], v["cy"])
    pg.mouse.move(*a)
    pg.mouse.down(button="middle")
    pg.mouse.move(a[0] - 90, a[1] + 60, steps=5)
    pg.mouse.up(button="middle")
    v2 = pg.evaluate("window.robopt.sketch.view")
    k = (min(g["w"], g["h"]) - 2 * K0_MARGIN) / (2 * g["R"]) * z * g["rw"] / g["w"]
    assert v2["zoom"] == pytest.approx(z)
    assert v2["cx"] == pytest.approx(v["cx"] + 90 / k, abs=1 / k)   # whole pixels, as above
    assert v2["cy"] == pytest.approx(v["cy"] + 60 / k, abs=1 / k)
    assert len(_lines(pg)[0]) == 2
    pg.mouse.click(*_page_xy(g, 2.4, 0.8, z, v2["cx"], v2["cy"]))
    assert _lines(pg)[0][-1] == [2.4, 0.8]
    # Space + drag pans as well
    pg.focus("#sketch")
    b = _page_xy(g, 0.0, 0.0, z, v2["cx"], v2["cy"])
    pg.keyboard.down(" ")
    pg.mouse.move(*b)
    pg.mouse.down()
    pg.mouse.move(b[0] + 40, b[1], steps=4)
    pg.mouse.up()
    pg.keyboard.up(" ")
    v3 = pg.evaluate("window.robopt.sketch.view")
    assert v3["cx"] == pytest.approx(v2["cx"] - 40 / k, abs=1 / k)
    assert v3["cy"] == pytest.approx(v2["cy"], abs=1 / k)
    assert len(_lines(pg)[0]) == 3
    # the zoom buttons zoom about the canvas centre: the centre stays
    pg.click("#sk-zoomin")
    v4 = pg.evaluate("window.robopt.sketch.view")
    assert v4["zoom"] == pytest.approx(z * 1.25)
    assert (v4["cx"], v4["cy"]) == (pytest.approx(v3["cx"]), pytest.approx(v3["cy"]))
    # Fit: the whole grid again, and clicks map as at the start
    pg.click("#sk-fit")
    assert pg.evaluate("window.robopt.sketch.view") == {"zoom": 1, "cx": 0, "cy": 0}
    pg.mouse.click(*_page_xy(g, -1.0, -2.0))
    assert _lines(pg)[0][-1] == [-1.0, -2.0]
    rec = _saved(pg, "zoomed sketch")
    assert rec["data"]["polylines"] == [[[2.0, 1.0], [2.2, 1.0], [2.4, 0.8], [-1.0, -2.0]]]
    assert "1 cell = 0.2 ft" in rec["data"]["scale"]


def _pixel_alpha(pg, x, y):
    """Alpha of the sketch canvas's pixel at the model point (x, y) (zoom 1): 0 where nothing is drawn."""
    return pg.evaluate("""([x, y]) => { const [px, py] = window.robopt.sketch.toCanvas(x, y);
        return document.querySelector('#sketch').getContext('2d')
            .getImageData(Math.round(px), Math.round(py), 1, 1).data[3]; }""", [x, y])


def _set_design_cell(pg, field, value):
    pg.fill(f'#tab-design [data-field="{field}"]', str(value))


def test_arm_start_pose_reach_web_band_and_frame(page):
    from robopt.kinematics import joint_positions
    from robopt.model import arm_from_dict
    pg = page
    theta = [30.0, -45.0, 100.0]
    pg.click("#tabs button[data-tab=design]")
    for i, t in enumerate(theta):
        _set_design_cell(pg, f"initial.theta_deg[{i}]", t)
    pg.wait_for_function("window.robopt.forms.design === null && "
                         "window.robopt.design.initial.theta_deg[2] === 100")
    pg.click("#tabs button[data-tab=sketch]")
    design = pg.evaluate("window.robopt.design")
    ref = joint_positions(arm_from_dict(design), np.radians(theta))[0]   # the package's kinematics
    drawn = np.array(pg.evaluate("window.robopt.sketch.arm"))
    assert drawn.shape == (4, 2)
    assert np.allclose(drawn, ref, atol=1e-12), (drawn, ref)
    # the arm is on the canvas: the middle of every link is painted
    for i in range(3):
        m = (ref[i] + ref[i + 1]) / 2
        assert _pixel_alpha(pg, *m) > 0, i
    # its reach: sum of the lengths 1.5 + 1.17 + 0.833 (examples/thesis-1984.toml)
    assert pg.evaluate("window.robopt.arm.reach") == pytest.approx(3.503)
    # the web band without web.x: from 0.3 reach to the grid's edge; empty canvas elsewhere
    band = pg.evaluate("window.robopt.sketch.band")
    assert band["x0"] == pytest.approx(0.3 * 3.503) and band["x1"] == 4.0 and band["tr"] is None
    assert _pixel_alpha(pg, 1.3, -2.3) > 0          # in the band, between grid lines
    assert _pixel_alpha(pg, -1.1, -2.3) == 0        # off the band, between grid lines
    # with the conveyor line x = TR = 2.5 in the design: the band centred there, ± 0.25 reach
    pg.click("#tabs button[data-tab=design]")
    pg.fill("#de-webx", "2.5")
    pg.wait_for_function("window.robopt.forms.design === null && window.robopt.design.web.x === 2.5")
    pg.click("#tabs button[data-tab=sketch]")
    band = pg.evaluate("window.robopt.sketch.band")
    assert band["tr"] == 2.5 and band["x0"] == pytest.approx(2.5 - 0.25 * 3.503)
    assert _pixel_alpha(pg, 1.3, -2.3) == 0         # now outside the band
    assert _pixel_alpha(pg, 2.1, -2.3) > 0
    # the frame of the sketch: shown and stored
    assert "absolute" in pg.inner_text("#sk-frame-shown")
    g = _geom(pg)
    for x, y in [(3.0, 0.0), (2.6, 0.4), (2.2, 0.0)]:
        pg.mouse.click(*_page_xy(g, x, y))
    rec = _saved(pg, "absolute sketch")
    assert rec["data"]["frame"] == "absolute"
    pg.select_option("#sk-frame", "web")
    assert "on the web" in pg.inner_text("#sk-frame-shown")
    assert "on the web" in pg.inner_text("#sk-info")
    rec = _saved(pg, "web sketch")
    assert rec["data"]["frame"] == "web" and rec["name"] == "web sketch"
    assert "(on the web)" in pg.inner_text("#cur-path")
    assert pg.evaluate("window.robopt.path.frame") == "web"
    # a CSV import keeps the frame chosen on the Desired path tab
    pg.click("#tabs button[data-tab=path]")
    pg.select_option("#pa-type", "csv")
    pg.select_option("#pa-frame", "web")
    pg.wait_for_function("window.robopt.forms.path === null")
    pg.fill("#pa-name", "csv on the web")
    pg.click("#pa-save")
    pg.wait_for_function("document.querySelector('#pa-status').textContent.includes('saved as path')")
    pid = pg.evaluate("document.querySelector('#pa-status').textContent.match(/path (\\d+)/)[1]")
    rec = pg.evaluate(f"fetch('/api/paths/{pid}').then(r => r.json())")
    assert rec["data"]["frame"] == "web" and rec["data"]["type"] in ("spline", "polyline")
    pg.select_option("#pa-frame", "absolute")
    pg.wait_for_function("window.robopt.forms.path === null")
    pg.fill("#pa-name", "csv absolute")
    pg.click("#pa-save")
    pg.wait_for_function("document.querySelector('#pa-status').textContent.includes('csv absolute')")
    pid = pg.evaluate("document.querySelector('#pa-status').textContent.match(/path (\\d+)/)[1]")
    rec = pg.evaluate(f"fetch('/api/paths/{pid}').then(r => r.json())")
    assert rec["data"].get("frame", "absolute") == "absolute"


def _is_round_step(step):
    """1, 2 or 5 times a power of ten (to the printed 12 digits)."""
    e = math.floor(math.log10(step))
    return any(abs(step - f * 10 ** e) <= 1e-9 * step for f in (1, 2, 5, 10))


def _check_ticks(pg, svg):
    ticks = pg.evaluate(f"""Array.from(document.querySelectorAll('{svg} text.ytick')).map(t =>
        [Number(t.dataset.value), Number(t.getAttribute('y')), t.textContent])""")
    assert len(ticks) >= 3, ticks
    vals = [v for v, _, _ in ticks]
    steps = np.diff(vals)
    assert np.allclose(steps, steps[0], rtol=1e-9) and _is_round_step(steps[0]), vals
    for v, _, text in ticks:   # every label is a whole multiple of the step, printed short
        assert abs(v / steps[0] - round(v / steps[0])) < 1e-9 and len(text) <= 8, (v, text)
    xt = pg.evaluate(f"Array.from(document.querySelectorAll('{svg} text.xtick')).map(t => Number(t.dataset.value))")
    assert len(xt) >= 3 and _is_round_step(xt[1] - xt[0]), xt
    return ticks


def test_plot_torque_limit_lines_and_round_ticks(page):
    pg = page
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "plan-topt")
    pg.fill("#ru-tmax", "20, 15, 10")              # per motor T12, T23, T34 (lb·ft)
    pg.wait_for_function("!document.querySelector('#ru-start').disabled")
    pg.click("#ru-start")
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'plan'", timeout=60_000)
    assert pg.evaluate("window.robopt.run.result.torque_max") == [20, 15, 10]
    pg.click("#slide-nav button[data-slide='1']")
    lines = pg.evaluate("""Array.from(document.querySelectorAll('#ch-torque line.limit')).map(l =>
        [Number(l.dataset.value), Number(l.getAttribute('y1')), l.getAttribute('stroke'), l.dataset.name])""")
    assert sorted(v for v, *_ in lines) == [-20, -15, -10, 10, 15, 20]
    # each motor's limit lines have its curve's colour and name
    curves = pg.evaluate("Array.from(document.querySelectorAll('#ch-torque path')).map(p => p.getAttribute('stroke'))")
    for v, _, color, name in lines:
        i = {20: 0, 15: 1, 10: 2}[abs(v)]
        assert color == curves[i] and ["T12", "T23", "T34"][i] in name, (v, color, name)
    ticks = _check_ticks(pg, "#ch-torque")
    # the limit lines sit where the tick scale puts their values (linear through two ticks)
    (v0, y0, _), (v1, y1, _) = ticks[0], ticks[-1]
    for v, y, *_ in lines:
        assert y + 4 == pytest.approx(y0 + (v - v0) / (v1 - v0) * (y1 - y0), abs=0.02)
    # the data and the limits are inside the ticks' range (to 1e-9 of a step: the plan touches
    # ±20 to rounding, -20.000000000000025)
    T = np.array(pg.evaluate("window.robopt.run.result.torque"))
    eps = 1e-9 * (ticks[1][0] - ticks[0][0])
    assert ticks[0][0] <= min(T.min(), -20) + eps and ticks[-1][0] >= max(T.max(), 20) - eps
    _check_ticks(pg, "#ch-theta")
    assert pg.locator("#ch-theta line.limit").count() == 0   # angles: no torque limits


def test_preview_of_the_curve_save_will_create(page):
    pg = page
    g = _geom(pg)
    pg.select_option("#sk-curve", "polyline")
    pts = [(3.4, 0.0), (3.0, 0.6), (2.4, 0.8), (2.0, -0.4)]
    for x, y in pts:
        pg.mouse.click(*_page_xy(g, x, y))
    # a polyline's length in closed form: the sum of its segments
    length = sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))
    pg.wait_for_function(f"window.robopt.sketch.preview && window.robopt.sketch.preview.points.length > 0 && "
                         f"Math.abs(window.robopt.sketch.preview.length - {length}) < 1e-9")
    prev = pg.evaluate("window.robopt.sketch.preview")
    assert prev["start"] == pytest.approx(list(pts[0])) and prev["end"] == pytest.approx(list(pts[-1]))
    assert "polyline, length" in pg.inner_text("#sk-preview")
    # every sampled point lies on one of the segments (distance to the polyline ~ 0)
    P = np.array(prev["points"])
    A, B = np.array(pts[:-1]), np.array(pts[1:])
    d = B - A
    u = np.clip(((P[:, None, :] - A) * d).sum(-1) / (d * d).sum(-1), 0, 1)
    dist = np.linalg.norm(P[:, None, :] - (A + u[..., None] * d), axis=-1).min(axis=1)
    assert dist.max() < 1e-9
    # undo updates the preview: three points left
    pg.keyboard.press("Control+z")
    length3 = sum(math.dist(a, b) for a, b in zip(pts[:3], pts[1:3]))
    pg.wait_for_function(f"Math.abs(window.robopt.sketch.preview.length - {length3}) < 1e-9")
    # the spline through the same points is longer than the chords and passes through their ends
    pg.select_option("#sk-curve", "spline")
    pg.wait_for_function(f"window.robopt.sketch.preview.length > {length3} + 1e-6")
    prev = pg.evaluate("window.robopt.sketch.preview")
    assert prev["end"] == pytest.approx(list(pts[2]))
    rec = _saved(pg, "previewed")
    assert rec["data"]["curve"] == "spline"
    # the stored path, sampled again by the server, is the curve that was previewed
    again = pg.evaluate("(d) => fetch('/api/paths/preview', {method: 'POST', headers: {'content-type': "
                        "'application/json'}, body: JSON.stringify({path: d})}).then(r => r.json())", rec["data"])
    assert again["length"] == pytest.approx(prev["length"], rel=1e-12)
    assert np.allclose(again["points"], prev["points"], atol=1e-12)


def test_desired_vs_generated_error_magnified(page):
    pg = page
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "synthesize")
    pg.fill("#ru-segments", "10")
    pg.fill("#ru-starts", "0")
    pg.wait_for_function("!document.querySelector('#ru-start').disabled")
    pg.click("#ru-start")
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'synthesis'", timeout=90_000)
    pg.click("#slide-nav button[data-slide='3']")
    syn = pg.evaluate("window.robopt.run.result.synthesis")
    D, G = np.array(syn["desired"]), np.array(syn["generated"])
    assert np.allclose(pg.evaluate("window.robopt.cmp.drawn"), G, atol=0)   # ×1: true scale
    px1 = np.array(pg.evaluate("window.robopt.cmp.px"))
    pg.select_option("#cmp-mag", "1000")
    assert pg.evaluate("window.robopt.cmp.mag") == 1000
    drawn = np.array(pg.evaluate("window.robopt.cmp.drawn"))
    assert np.allclose(drawn, D + 1000 * (G - D), atol=1e-9)
    # on the canvas the drawn error is 1000 times the true one (pixels per unit k = (520 - 48) / (2 R))
    R = math.ceil(pg.evaluate("window.robopt.run.result.anim.reach") * 2) / 2
    k = (520 - 2 * K0_MARGIN) / (2 * R)
    pxD = np.array([[260 + x * k, 260 - y * k] for x, y in D])
    px = np.array(pg.evaluate("window.robopt.cmp.px"))
    err = np.linalg.norm(G - D, axis=1)
    assert np.allclose(np.linalg.norm(px - pxD, axis=1), 1000 * err * k, rtol=1e-9, atol=1e-9)
    assert np.allclose(np.linalg.norm(px1 - pxD, axis=1), err * k, rtol=1e-9, atol=1e-9)
    assert np.allclose(err, syn["point_errors"], rtol=1e-9, atol=1e-12)


def test_design_form_columns_carry_units(page):
    """Issue #10: the web form's columns carry their units and follow the unit system."""
    pg = page
    pg.click("#tabs button[data-tab=design]")
    head = lambda: pg.inner_text("#de-links thead")  # noqa: E731
    assert "length (ft)" in head() and "mass (slug)" in head() and "(lb·ft)" in head()
    assert "speed_max (rad/s)" in head() and "ω0 (rad/s)" in head()
    pg.select_option("#de-units", "m-kg-s")
    # the values are converted first (POST /api/designs/convert), then the columns say m, kg, N·m
    pg.wait_for_function("document.querySelector('#de-links thead').innerText.includes('length (m)')")
    assert "length (m)" in head() and "mass (kg)" in head() and "inertia (kg·m²)" in head()
    assert "torque_max (N·m)" in head()

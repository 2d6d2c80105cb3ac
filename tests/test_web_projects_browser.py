"""Projects, comparisons, unit changes, the scenario editor and the web-frame animation in a
real browser (issue #15 items 1-4, #11 item 5; Playwright + Debian's Chromium, the fixtures of
tests/test_web_browser.py).
"""

import math

import pytest

from test_web_browser import browser, page, server  # noqa: F401 - the shared fixtures

FT = 0.3048  # m per ft, exact


def _cell(pg, field):
    return pg.locator(f'#tab-design [data-field="{field}"]')


def _status(pg, sel, text):
    pg.wait_for_function(f"document.querySelector('{sel}').textContent.includes({text!r})")


def _api(pg, url):
    return pg.evaluate(f"fetch('{url}').then(r => r.json())")


def _names(pg, kind):
    return sorted(d["name"] for d in _api(pg, f"/api/{kind}"))


def test_designs_rename_duplicate_delete_and_units(page):
    pg = page
    pg.click("#tabs button[data-tab=design]")
    pg.fill("#de-name", "arm one")
    pg.wait_for_function("window.robopt.forms.design === null && window.robopt.design.name === 'arm one'")
    pg.click("#de-save")
    _status(pg, "#de-status", "arm one")
    pg.wait_for_function("Array.from(document.querySelectorAll('#de-open option')).some(o => o.dataset.name === 'arm one')")
    pg.select_option("#de-open", label="arm one (v1)")
    box = "#tab-design .saved-ops"
    pg.click(f"{box} [data-op=rename]")                           # no new name typed: refused, marked
    _status(pg, "#de-ops-status", "new name")
    assert pg.locator(f"{box} .newname.invalid").count() == 1
    pg.fill(f"{box} .newname", "arm two")
    pg.click(f"{box} [data-op=rename]")
    _status(pg, "#de-ops-status", "renamed")
    assert _names(pg, "designs") == ["arm two"]
    pg.wait_for_function("document.querySelector('#de-name').value === 'arm two'")   # the open design follows its name
    pg.fill(f"{box} .newname", "arm three")
    pg.click(f"{box} [data-op=duplicate]")
    _status(pg, "#de-ops-status", "duplicated")
    assert _names(pg, "designs") == ["arm three", "arm two"]
    pg.fill(f"{box} .newname", "arm two")                          # a taken name: the API's 409 shown
    pg.click(f"{box} [data-op=duplicate]")
    _status(pg, "#de-ops-status", "exists already")
    assert pg.locator(f"{box} .newname.invalid").count() == 1
    pg.select_option("#de-open", label="arm three (v1)")
    # opened under its store name (a copy of "arm two", whose tables still say "arm one")
    pg.wait_for_function("document.querySelector('#de-name').value === 'arm three' && window.robopt.forms.design === null")
    pg.click(f"{box} [data-op=delete]")
    _status(pg, "#de-ops-status", "deleted")
    assert _names(pg, "designs") == ["arm two"]
    # unit change: the values are converted (1 ft = 0.3048 m, 1 slug = 14.5939 kg), not relabelled
    L0 = float(_cell(pg, "link[0].length").input_value())
    m1 = float(_cell(pg, "link[1].mass").input_value())
    pg.select_option("#de-units", "m-kg-s")
    _status(pg, "#de-units-status", "converted")
    pg.wait_for_function("window.robopt.forms.design === null && window.robopt.arm.units.length === 'm'")
    assert float(_cell(pg, "link[0].length").input_value()) == pytest.approx(L0 * FT, rel=1e-11)
    assert float(_cell(pg, "link[1].mass").input_value()) == pytest.approx(m1 * 4.4482216152605 / FT, rel=1e-11)
    assert pg.inner_text('#de-links thead .u[data-u="length"]') == "(m)"
    reach_m = pg.evaluate("window.robopt.arm.reach")
    pg.select_option("#de-units", "ft-slug-s")
    _status(pg, "#de-units-status", "converted from m-kg-s")
    pg.wait_for_function("window.robopt.forms.design === null && window.robopt.arm.units.length === 'ft'")
    assert float(_cell(pg, "link[0].length").input_value()) == pytest.approx(L0, rel=1e-11)
    assert pg.evaluate("window.robopt.arm.reach") == pytest.approx(reach_m / FT, rel=1e-10)
    # an invalid design is not converted: the units stay and the page says why
    _cell(pg, "link[1].cg").fill("9")
    pg.wait_for_function("window.robopt.forms.design && window.robopt.forms.design.includes('cg')")
    pg.select_option("#de-units", "m-kg-s")
    _status(pg, "#de-units-status", "units not changed")
    assert pg.input_value("#de-units") == "ft-slug-s"


def test_scenario_editor_validates_and_runs_to_a_bin(page):
    pg = page
    pg.click("#tabs button[data-tab=design]")
    pg.select_option("#de-preset", "pickplace-arm")
    pg.wait_for_function("window.robopt.design && window.robopt.design.link[1].length === 1.33")
    pg.click("#tabs button[data-tab=scenario]")
    pg.wait_for_function("window.robopt.forms.scenario === null")
    speed = '#sc-form [data-field="belt.speed"]'
    pg.fill(speed, "-1")                                          # the loader refuses it at once
    pg.wait_for_function("window.robopt.forms.scenario && window.robopt.forms.scenario.includes('belt.speed')")
    assert pg.locator(f"{speed}.invalid").count() == 1
    assert "> 0" in pg.inner_text('#sc-form [data-err="belt.speed"]')
    pg.fill('#sc-form [data-field="stream.rate"]', "fast")       # and a non-number, listed at the same time
    pg.wait_for_function("window.robopt.forms.scenario.includes('stream.rate')")
    assert pg.locator("#sc-form .invalid").count() == 1 or pg.locator("#sc-form input.invalid").count() >= 1
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "pickplace")
    pg.wait_for_function("document.querySelector('#ru-start').disabled")
    assert any(e.startswith("pick & place scenario") for e in pg.locator("#ru-errors li").all_inner_texts())
    pg.click("#tabs button[data-tab=scenario]")
    pg.fill('#sc-form [data-field="stream.rate"]', "2")
    pg.fill(speed, "0.8")
    pg.select_option('#sc-form [data-field="place"]', "bin")
    assert pg.is_visible('#sc-form [data-field="bin.position"]') and not pg.is_visible('#sc-form [data-field="conveyor2.speed"]')
    pg.fill('#sc-form [data-field="bin.position"]', "1.9, 1.7")
    pg.fill('#sc-form [data-field="stream.reject_probability"]', "0.3")
    pg.select_option('#sc-form [data-field="belt.policy"]', "none")
    pg.fill("#sc-name", "slow belt to a bin")
    pg.wait_for_function("window.robopt.forms.scenario === null")
    pg.click("#sc-save")
    _status(pg, "#sc-status", "saved as scenario")
    saved = _api(pg, "/api/scenarios")
    assert [s["name"] for s in saved] == ["slow belt to a bin"]
    data = _api(pg, f"/api/scenarios/{saved[0]['id']}")["data"]
    assert data["bin"] == {"position": [1.9, 1.7]} and "conveyor2" not in data
    assert data["belt"]["speed"] == 0.8 and data["belt"]["policy"] == "none"
    assert data["stream"]["reject_probability"] == 0.3
    pg.click("#tabs button[data-tab=runs]")
    pg.fill("#ru-products", "20")
    pg.wait_for_function("!document.querySelector('#ru-start').disabled")
    pg.click("#ru-start")
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'pickplace'")
    rec = pg.evaluate("window.robopt.run")
    assert rec["scenario"]["name"] == "slow belt to a bin"
    assert rec["result"]["place"]["kind"] == "bin" and rec["result"]["belt"]["speed"] == 0.8
    assert rec["result"]["scenario"]["belt"]["policy"] == "none"
    assert "place: bin" in pg.inner_text("#pp-summary")
    # the scenario editor's state survives a reload; reopened from the store
    pg.wait_for_timeout(400)
    pg.reload()
    pg.wait_for_function("window.robopt && window.robopt.ready")
    assert pg.input_value(speed) == "0.8" and pg.input_value('#sc-form [data-field="place"]') == "bin"
    pg.click("#tabs button[data-tab=scenario]")
    pg.select_option("#sc-preset", "pickplace")
    pg.wait_for_function("document.querySelector('#sc-form [data-field=\"belt.speed\"]').value === '1'")
    pg.wait_for_function("document.querySelectorAll('#sc-open option').length > 1")
    pg.select_option("#sc-open", label="slow belt to a bin (v1)")
    pg.wait_for_function("document.querySelector('#sc-form [data-field=\"belt.speed\"]').value === '0.8'")
    # deleting a scenario a run used is refused with the API's reason
    pg.click("#tab-scenario .saved-ops [data-op=delete]")
    _status(pg, "#sc-ops-status", "delete those runs first")


def _plan(pg, tmax):
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "plan-topt")
    pg.fill("#ru-tmax", tmax)
    pg.wait_for_function("!document.querySelector('#ru-start').disabled")
    n = pg.evaluate("window.robopt.job ? window.robopt.job.id : 0")
    pg.click("#ru-start")
    pg.wait_for_function(f"window.robopt.job && window.robopt.job.id > {n} && window.robopt.job.status === 'done'")
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'plan' && "
                         "window.robopt.run.id === window.robopt.lastRunId")
    return pg.evaluate("window.robopt.run")


def test_compare_two_runs_and_delete_one(page):
    pg = page
    r1, r2 = _plan(pg, "20"), _plan(pg, "10")
    pg.click("#tabs button[data-tab=runs]")
    for r in (r1, r2):
        pg.locator(f'#runs tr[data-run="{r["id"]}"] .rs-pick').check()
    pg.click("#rs-compare")
    pg.wait_for_function("window.robopt.compare && document.querySelector('#compare').style.display === ''")
    heads = pg.locator("#cp-figures thead th").all_inner_texts()
    assert len(heads) == 3 and f"run {r1['id']}" in heads[1] and f"run {r2['id']}" in heads[2]
    row = pg.locator('#cp-figures tr[data-key="lap_time"] td').all_inner_texts()
    assert row[0] == "lap time (s)"
    assert float(row[1]) == pytest.approx(r1["result"]["lap_time"], rel=1e-5)   # 6 digits shown
    assert float(row[2]) == pytest.approx(r2["result"]["lap_time"], rel=1e-5)
    peak = pg.locator('#cp-figures tr[data-key="peak_torque.T23"] td').all_inner_texts()
    assert peak[0] == "peak |T23| (lb*ft)" and float(peak[2]) == pytest.approx(r2["result"]["peak_torque"][1], rel=1e-5)
    # six torque curves overlaid: run colour, motor dash; both runs' paths drawn
    paths = pg.locator("#cp-torque path.series")
    assert paths.count() == 6
    names = [paths.nth(i).get_attribute("data-name") for i in range(6)]
    assert names == [f"{r1['id']}:T12", f"{r1['id']}:T23", f"{r1['id']}:T34",
                     f"{r2['id']}:T12", f"{r2['id']}:T23", f"{r2['id']}:T34"]
    assert paths.nth(0).get_attribute("stroke") == paths.nth(1).get_attribute("stroke") != paths.nth(3).get_attribute("stroke")
    assert paths.nth(1).get_attribute("stroke-dasharray") == "6 4"
    assert "params.torque_max" in pg.text_content("#cp-differ")  # inside a closed <details>
    # delete run 1 from the page (confirmed)
    pg.once("dialog", lambda d: d.accept())
    pg.locator(f'#runs tr[data-run="{r1["id"]}"] .rs-delete').click()
    _status(pg, "#rs-status", f"deleted run {r1['id']}")
    pg.wait_for_function(f"!document.querySelector('#runs tr[data-run=\"{r1['id']}\"]')")
    assert pg.evaluate(f"fetch('/api/runs/{r1['id']}').then(r => r.status)") == 422
    assert pg.is_disabled("#rs-compare")                          # one run left selected


def test_web_frame_animation_fabric_and_robot_and_mp4(page):
    """A time-optimal plan on the moving web: in the robot frame the base stays at the origin and
    the desired curve rides on the fabric (its t = 0 points + (0, v0 t)); relative to the fabric the
    curve stays and the robot's base is at (0, -v0 t).  Then its MP4 from the slide's button."""
    pg = page
    v0 = 0.5
    pg.click("#tabs button[data-tab=design]")
    pg.fill("#de-web", str(v0))
    pg.wait_for_function(f"window.robopt.forms.design === null && window.robopt.design.web.speed === {v0}")
    pg.click("#tabs button[data-tab=path]")
    pg.select_option("#pa-type", "ellipse")
    pg.fill('#pa-fields [name="center"]', "2.5, 0")
    pg.select_option("#pa-frame", "web")
    pg.wait_for_function("window.robopt.forms.path === null")
    pg.click("#pa-use")
    pg.wait_for_function("window.robopt.path && window.robopt.path.frame === 'web'")
    rec = _plan(pg, "20")
    assert rec["result"]["frame"] == "web" and rec["result"]["anim"]["desired_on_web"] is True
    pg.click("#an-play")                                          # pause, then scrub to the middle
    pg.locator("#an-scrub").fill("500")
    T = rec["result"]["anim"]["t"][-1]
    d0 = rec["result"]["anim"]["desired"]
    view = pg.evaluate("window.robopt.anim.view")
    t = view["t"]
    assert t == pytest.approx(T / 2, rel=1e-9) and view["frame"] == "robot"
    assert view["joints"][0] == [0, 0]
    assert view["desired"][7] == pytest.approx([d0[7][0], d0[7][1] + v0 * t], abs=1e-12)
    # the ink on the fabric: the tip's points relative to the web, carried by v0 t; its last point is
    # the tip now, on the desired curve (the plan puts the tip on the moving path)
    tip = view["joints"][-1]
    assert view["trace"][-1] == pytest.approx(tip, abs=0.02)
    pg.select_option("#an-frame", "fabric")
    view = pg.evaluate("window.robopt.anim.view")
    assert view["frame"] == "fabric" and view["t"] == pytest.approx(t)
    assert view["joints"][0] == pytest.approx([0, -v0 * t], abs=1e-12)
    assert view["desired"][7] == pytest.approx(d0[7], abs=1e-12)
    assert view["joints"][-1] == pytest.approx([tip[0], tip[1] - v0 * t], abs=1e-12)
    # the tip relative to the fabric lies on the desired curve (distance to its 201 samples)
    tx, ty = view["joints"][-1]
    assert min(math.hypot(tx - x, ty - y) for x, y in d0) < 0.03

    # the MP4 of this run (a job in a worker process), offered as a download link
    pg.click("#an-mp4")
    pg.wait_for_selector("#an-mp4-link", timeout=120_000)
    href = pg.get_attribute("#an-mp4-link", "href")
    assert href == f"/api/runs/{rec['id']}/animation.mp4"
    head = pg.evaluate(f"fetch('{href}').then(r => r.arrayBuffer()).then(b => Array.from(new Uint8Array(b.slice(4, 8))))")
    assert bytes(head) == b"ftyp"


SMALL_STUDY = '''name = "page-study"
design = "the design on screen"
objectives = ["vmax_tool", "moving_mass"]
select = "vmax_tool"
[catalogue]
file = "motors.toml"
[job]
path = "the path on screen"
hold_deg = 0.0
samples = 201
grid = 200
[[variable]]
name = "link[0].length"
min = 1.5
max = 1.7
[[variable]]
name = "motor"
choices = ["S-10", "M-20", "L-40"]
[method]
kind = "grid"
steps = 2
'''


def test_study_from_the_page_pareto_and_chosen_design(page):
    """A study started from the Runs tab: progress pushed by SSE, the Pareto slide (front points
    = the run's pareto list, the chosen one marked), and the chosen design opened in the form."""
    pg = page
    pg.click("#tabs button[data-tab=runs]")
    pg.select_option("#ru-kind", "study")
    assert "fig19-ellipse" in pg.input_value("#ru-study")            # the example study as a start
    pg.fill("#ru-study", "")
    pg.wait_for_function("document.querySelector('#ru-start').disabled")
    pg.fill("#ru-study", SMALL_STUDY)
    pg.wait_for_function("!document.querySelector('#ru-start').disabled")
    pg.click("#ru-start")
    pg.wait_for_function("window.robopt.run && window.robopt.run.kind === 'study'", timeout=120_000)
    assert pg.evaluate("window.robopt.job.transport") == "sse"
    assert len(pg.evaluate("window.robopt.job.history")) == 6       # one point per design (2 x 3)
    rec = pg.evaluate("window.robopt.run")
    res = rec["result"]
    assert pg.is_visible("#slide-5")
    front = sorted(p["key"] for p in res["pareto"])
    drawn = sorted(pg.eval_on_selector_all("#st-pareto circle.pareto", "cs => cs.map(c => c.dataset.key)"))
    assert drawn == front
    best = pg.eval_on_selector_all("#st-pareto circle.best", "cs => cs.map(c => c.dataset.key)")
    assert len(best) == 1
    bk = next(p for p in res["pareto"] if p["key"] == best[0])
    assert bk["design"] == res["best"]["design"]
    assert "vmax_tool" in pg.inner_text("#st-summary")
    pg.click("#st-open")
    pg.wait_for_function("window.robopt.tab === 'design'")
    pg.wait_for_function("window.robopt.forms.design === null")
    assert float(_cell(pg, "link[0].length").input_value()) == pytest.approx(res["best"]["design"]["link[0].length"])
    assert pg.input_value("#de-name").startswith("page-study: best by vmax_tool")

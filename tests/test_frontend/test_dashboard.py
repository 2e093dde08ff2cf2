"""The browser dashboard in a real browser: Playwright driving Debian's Chromium, headless,
against a live ``dualrotor serve`` (API + a real Celery worker, embedded SQLite broker and
store).  Nothing is mocked: the page talks to the API over a socket, the worker computes.

The tests read what Plotly drew from the page (``document.getElementById(id).data``: trace
types, x/y lengths, axis titles), not only that a plot div exists.  Each view is saved as a
screenshot under ``tests/artifacts/`` (git-ignored) for a person to look at; the README's
``docs/images/compare.png`` is a copy of the compare view, made by hand.
"""

from __future__ import annotations

import csv
import io
import math
import time
from pathlib import Path

import httpx
import pytest

from browser import ARTIFACTS, SHORT, Page, browser, needs_chromium, server, submit, tab, wait_succeeded  # noqa: F401
from deployments import ApiServer, embedded_env

TOKEN = "dash-token-0123456789"
ORBITS = ["LP_compressor_disc", "LP_turbine_disc", "HP_compressor_disc", "HP_turbine_disc", "inner_casing",
          "outer_casing"]

pytestmark = needs_chromium


def fill_short_run(page, preset: str) -> None:
    page.select_option("#preset", preset)
    page.wait_for_function("p => document.querySelector('#f-name').value === p", arg=preset)
    page.fill("#f-simulation-duration", str(SHORT["simulation.duration"]))
    page.fill("#f-simulation-discard", str(SHORT["simulation.discard"]))


def read_download(download) -> str:
    path = download.path()
    return Path(path).read_text()


# ------------------------------------------------------------------ tests
def test_paper_run_from_the_form_shows_progress_orbits_spectra_and_fingerprint(tab, server):
    page = tab.page
    tab.goto("#/scenario")
    page.wait_for_selector("#run-simulation")
    # units and bounds come from the OpenAPI schema and sit next to their field; the duration's
    # bound is this server's DUALROTOR_MAX_DURATION (30 s by default), not the format's 600 s
    duration = page.locator('[data-field="simulation.duration"]')
    assert duration.locator(".unit").inner_text() == "s"
    assert duration.locator(".hint").inner_text() == "0 < value ≤ 30"
    assert page.locator('[data-field="operating.omega_L"] .unit').inner_text() == "rad/s"
    assert page.locator('[data-field="faults.rub.gap_L"] .unit').inner_text() == "m"
    # the time integration is chosen from the format's own values, the preset's shown
    method = page.locator('[data-field="simulation.method"] select')
    assert method.locator("option").all_inner_texts() == ["rk4", "generalized_alpha"]
    assert method.input_value() == "rk4"
    fill_short_run(page, "paper")
    tab.shot("scenario")

    # progress as the page shows it, sampled until it reaches 100 %
    page.click("#run-simulation")
    page.wait_for_url("**/#/result/*")
    job_id = page.url.rsplit("/", 1)[-1]
    seen = []
    end = time.monotonic() + 180
    while time.monotonic() < end:
        now = page.get_attribute("#job-progress", "aria-valuenow")
        if not seen or seen[-1] != now:
            seen.append(now)
        if now == "100":
            break
        page.wait_for_timeout(100)
    assert seen[-1] == "100", seen
    assert [int(v) for v in seen] == sorted(int(v) for v in seen), f"progress went backwards: {seen}"
    assert page.locator("#job-progress .progress-label").inner_text() == "100 %"
    assert page.locator("#job-status").inner_text() == "succeeded"

    # orbits of the four discs and both casings, with data
    for station in ORBITS:
        orbit = tab.wait_plot(f"orbit-{station}", "gd.data[0].x.length > 100")
        assert orbit["traces"][0]["nx"] == orbit["traces"][0]["ny"] > 100
        # analysts' convention: x (vertical) up, y (lateral) across, in the default unit (µm)
        assert orbit["x"] == "y, lateral [µm]" and orbit["y"] == "x, vertical [µm]"
    drawn = page.evaluate("() => document.getElementById('orbit-LP_turbine_disc').data[0]")
    orbit = httpx.get(f"{server.url}/api/v1/simulations/{job_id}/orbit?station=LP_turbine_disc", timeout=30).json()
    assert drawn["x"][:50] == pytest.approx([1e6 * v for v in orbit["y"][:50]], rel=1e-12)
    assert drawn["y"][:50] == pytest.approx([1e6 * v for v in orbit["x"][:50]], rel=1e-12)
    # the 1X filter redraws the orbits with the filtered data
    page.select_option("#orbit-filter", "1X_L")
    tab.wait_plot("orbit-LP_turbine_disc", "gd.data[0].name.includes('1X_L') && gd.data[0].x.length > 100")

    spectrum = tab.wait_plot("plot-spectrum", "gd.data[0].x.length > 20 && gd.data[1].x.length > 0")
    line, peaks, labels = spectrum["traces"][:3]
    assert line["nx"] == line["ny"] > 20 and line["finite"] == line["ny"]
    assert peaks["nx"] > 0 and "1X_H" in peaks["text"], peaks["text"]
    assert spectrum["x"] == "frequency [Hz]" and spectrum["y"] == "amplitude [µm pk-pk]"
    reference = page.evaluate("() => document.getElementById('plot-spectrum').layout.annotations.map(a => a.text)")
    assert {"ω_L", "ω_H", "ω_H−ω_L"} <= set(reference), reference

    full = tab.wait_plot("plot-full-spectrum", "gd.data[0].x.length > 20")
    assert full["traces"][0]["nx"] > 20
    assert min(page.evaluate("() => document.getElementById('plot-full-spectrum').data[0].x")) < 0   # backward side

    time_plot = tab.wait_plot("plot-time", "gd.data.length >= 2 && gd.data[0].x.length > 100")
    assert time_plot["x"] == "t [s]" and time_plot["y"] == "displacement [µm]"
    # the waveforms, and the keyphasor dots of both rotors on them
    assert {t["name"] for t in time_plot["traces"]} == {"LP_turbine_disc.x", "HP_turbine_disc.x", "keyphasor LP",
                                                        "keyphasor HP"}

    rows = page.locator("#fingerprint-table tbody tr")
    assert rows.count() > 100
    omega = page.locator('#fingerprint-table tr[data-key="omega_L"] td')
    assert [omega.nth(i).inner_text() for i in range(3)] == ["omega_L", "1910", "rpm"]     # 200 rad/s
    # rub is off in the paper preset: the rub-force plot (blades of both rotors) is in the rub test
    tab.shot("result")

    # the plot's CSV button and the result's CSV download
    with page.expect_download() as info:
        page.click('[data-csv-for="plot-spectrum"]')
    table = list(csv.reader(io.StringIO(read_download(info.value))))
    assert table[0] == ["trace", "frequency [Hz]", "amplitude [µm pk-pk]", "label"], table[0]
    assert len(table) > line["nx"] and float(table[1][1]) == 0.0
    with page.expect_download() as info:
        page.click("#download-csv")
    assert info.value.suggested_filename == f"dualrotor-{job_id}.csv"
    header = read_download(info.value).splitlines()[0].split(",")
    assert header[0] == "t [s]" and "LP_turbine_disc.x [m]" in header and header[-1] == "omega_H [rad/s]"


def test_validation_errors_are_shown_next_to_their_field(tab, server):
    page = tab.page
    tab.goto("#/scenario")
    page.wait_for_selector("#run-simulation")
    fill_short_run(page, "paper")
    page.fill("#f-simulation-duration", "-0.4")
    page.click("#run-simulation")
    error = page.locator('[data-field="simulation.duration"] .field-error')
    error.wait_for(state="visible")
    assert "greater than 0" in error.inner_text()
    assert "invalid" in page.locator('[data-field="simulation.duration"]').get_attribute("class")
    assert "#/scenario" in page.url                    # nothing was submitted
    # a field the API names through a cross-field rule: discard must stay below duration
    page.fill("#f-simulation-duration", "0.2")
    page.fill("#f-simulation-discard", "0.3")
    page.click("#run-simulation")
    error = page.locator('[data-field="simulation.discard"] .field-error')
    error.wait_for(state="visible")
    assert "must be < simulation.duration" in error.inner_text()
    assert page.locator('[data-field="simulation.duration"] .field-error').inner_text() == ""
    # every problem at once: a bound, a value that is no number, the cross-field rule and the
    # server's duration limit, all from one answer of the API
    page.fill("#f-operating-omega_L", "9000")
    page.fill("#f-imbalance-e_L", "abc")
    page.fill("#f-simulation-duration", "40")
    page.fill("#f-simulation-discard", "50")
    page.click("#run-simulation")
    page.locator('[data-field="simulation.duration"] .field-error').wait_for(state="visible")
    shown = {path: page.locator(f'[data-field="{path}"] .field-error').inner_text()
             for path in ("operating.omega_L", "imbalance.e_L", "simulation.duration", "simulation.discard")}
    assert "less than or equal to 5000" in shown["operating.omega_L"], shown
    assert "valid number" in shown["imbalance.e_L"], shown
    assert "DUALROTOR_MAX_DURATION" in shown["simulation.duration"], shown
    assert "must be < simulation.duration = 40.0 s" in shown["simulation.discard"], shown
    assert "#/scenario" in page.url
    tab.shot("validation")
    # a sweep value out of bounds: the error sits at that axis' values
    page.fill("#f-operating-omega_L", "200")
    page.fill("#f-imbalance-e_L", "1e-5")
    page.fill("#f-simulation-duration", "0.4")
    page.fill("#f-simulation-discard", "0.1")
    page.fill("#axis-0-values", "150, 9000")
    page.click("#run-sweep")
    sweep_error = page.locator('[data-error-for="axes.0.values"]')
    sweep_error.wait_for(state="visible")
    assert "less than or equal to 5000" in sweep_error.inner_text(), sweep_error.inner_text()


def test_jobs_list_then_compare_three_results(tab, server):
    ids = {preset: submit(server, preset) for preset in ("paper", "loose", "rub")}
    for job_id in ids.values():
        wait_succeeded(server, job_id)
    page = tab.page
    tab.goto("#/jobs")
    for job_id in ids.values():
        bar = page.locator(f'#jobs-simulations [data-job="{job_id}"]')
        bar.wait_for()
        page.wait_for_function("id => document.querySelector(`[data-job='${id}']`).getAttribute('aria-valuenow') === '100'",
                               arg=job_id)
    tab.shot("jobs")
    for job_id in ids.values():
        page.check(f'#jobs-simulations input[data-id="{job_id}"]')
    page.click("#compare-selected")
    page.wait_for_url("**/#/compare?ids=*")
    orbit = tab.wait_plot("compare-orbit", "gd.data.length === 3 && gd.data.every(t => t.x.length > 100)")
    assert sorted(t["name"].split(" ")[0] for t in orbit["traces"]) == ["loose", "paper", "rub"]
    spectrum = tab.wait_plot("compare-spectrum", "gd.data.length === 3 && gd.data.every(t => t.x.length > 20)")
    assert spectrum["y"] == "amplitude [µm pk-pk]"
    table = page.locator("#compare-table")
    assert table.locator("thead th").count() == 2 + 3            # key, unit, one column per result
    differing = table.locator("tbody tr.differs")
    assert differing.count() > 10
    assert table.locator('tbody tr[data-key="omega_L"]').get_attribute("class") == ""   # same speed: not flagged
    assert table.locator('tr[data-key="rub_H.peak_force"]').get_attribute("class") == "differs"
    tab.shot("compare")      # docs/images/compare.png (README) is a copy of this artifact
    # "only differing" hides the equal keys and keeps every differing one
    page.check("#only-differing")
    assert table.locator('tbody tr[data-key="omega_L"]').is_hidden()
    assert table.locator('tbody tr[data-key="rub_H.peak_force"]').is_visible()
    visible = table.locator("tbody tr:not([hidden])")
    assert visible.count() == differing.count() > 10
    assert visible.count() == table.locator('tbody tr[data-differs="true"]').count()
    tab.shot("compare-only-differing")
    assert orbit["x"] == "y, lateral [µm]" and orbit["y"] == "x, vertical [µm]"

    # the rub run: force and blades in contact of both rotors, whole-blade ticks
    tab.goto(f"#/result/{ids['rub']}")
    force = tab.wait_plot("plot-force", "gd.data.length === 4 && gd.data[3].x.length > 100")
    assert [t["name"] for t in force["traces"]] == ["rub_L.force [N]", "rub_H.force [N]", "rub_L.contacts [-]",
                                                     "rub_H.contacts [-]"]
    blades = page.evaluate("""() => { const gd = document.getElementById('plot-force');
        return {title: gd.layout.yaxis2.title.text, ticks: gd._fullLayout.yaxis2._vals.map(v => v.x),
                hp: Math.max(...gd.data[3].y)}; }""")
    assert blades["title"] == "blades in contact [-]"
    assert blades["hp"] >= 1, "the HP blades rub in the rub preset"
    assert blades["ticks"] and all(v == int(v) for v in blades["ticks"]), blades["ticks"]
    # the health badge counts pool processes (this server's worker runs one)
    assert page.locator("#health").inner_text() == "API ok · 1 worker process"
    page.locator("#plot-force").scroll_into_view_if_needed()
    tab.shot("result-rub")


def test_sweep_shows_impact_force_per_point_while_the_page_stays_responsive(tab, server):
    page = tab.page
    tab.goto("#/scenario")
    page.wait_for_selector("#run-sweep")
    fill_short_run(page, "rub")
    page.fill("#axis-0-path", "operating.omega_L")
    page.fill("#axis-0-values", "150:250:3")
    assert page.locator('[data-preview="0"]').inner_text() == "3 values"
    # the longest gap between 50 ms timer ticks while the sweep runs and its plots update
    page.evaluate("""() => { window.__gap = 0; let last = performance.now();
        window.__ticker = setInterval(() => { const now = performance.now();
            window.__gap = Math.max(window.__gap, now - last); last = now; }, 50); }""")
    page.click("#run-sweep")
    page.wait_for_url("**/#/sweep/*")
    impact = tab.wait_plot("sweep-impact", "gd.data.length >= 2 && gd.data[0].x.length === 3 && gd.data[1].x.length === 3",
                           timeout=180_000)
    assert impact["x"] == "operating.omega_L [rpm]" and impact["y"] == "RMS normal force [N]"
    for trace in impact["traces"][:2]:
        assert trace["nx"] == trace["ny"] == 3
        assert set(trace["text"]) <= {"none", "partial", "full_annular"}
    colours = page.evaluate("() => document.getElementById('sweep-impact').data.map(t => t.marker.color)")
    assert all(len(c) == 3 for c in colours[:2])
    page.wait_for_function("document.querySelector('#sweep-progress').getAttribute('aria-valuenow') === '100'")
    assert page.locator("#sweep-points .point.status-succeeded").count() == 3
    maxdisp = tab.wait_plot("sweep-maxdisp", "gd.data.length > 4 && gd.data[0].x.length === 3")
    assert maxdisp["y"] == "max |x| [µm]"
    gap = page.evaluate("() => { clearInterval(window.__ticker); return window.__gap; }")
    assert gap < 1000, f"the page froze for {gap:.0f} ms while the sweep ran"
    # the 3-D waterfall (WebGL) is drawn once it is on screen
    page.locator("#sweep-waterfall").scroll_into_view_if_needed()
    waterfall = tab.wait_plot("sweep-waterfall", "gd.data[0].z && gd.data[0].z.length === 3")
    assert waterfall["traces"][0]["type"] == "surface"
    assert waterfall["scene"] == ["frequency [Hz]", "operating.omega_L [rpm]", "amplitude [µm pk-pk]"]
    tab.shot("sweep")
    with page.expect_download() as info:
        page.click('[data-csv-for="sweep-impact"]')
    rows = list(csv.reader(io.StringIO(read_download(info.value))))
    assert rows[0] == ["trace", "operating.omega_L [rpm]", "RMS normal force [N]", "label"]
    assert [float(r[1]) for r in rows[1:4]] == pytest.approx([w * 30 / math.pi for w in (150.0, 200.0, 250.0)])


def test_campbell_diagram_with_excitation_lines_and_critical_speeds(tab, server):
    page = tab.page
    tab.goto("#/campbell?preset=paper&n_speeds=30")
    plot = tab.wait_plot("campbell-plot", "gd.data.some(t => t.name === 'critical speeds')")
    names = [t["name"] for t in plot["traces"]]
    assert {"1X_L excitation", "1X_H excitation", "critical speeds"} <= set(names)
    modes = [t for t in plot["traces"] if t["name"].startswith("mode ")]
    assert len(modes) >= 4 and all(t["nx"] == 30 for t in modes)
    critical = next(t for t in plot["traces"] if t["name"] == "critical speeds")
    assert critical["nx"] > 0
    assert page.locator("#critical-speeds tbody tr").count() == critical["nx"]
    assert plot["x"] == "LP speed ω_L [rpm]" and plot["y"] == "natural frequency [Hz]"
    tab.shot("campbell")
    # a bad value: the API's error next to the field
    page.fill("#f-n_speeds", "1")
    page.click("#run-campbell")
    error = page.locator('[data-error-for="n_speeds"]')
    error.wait_for(state="visible")
    assert "greater than or equal to 2" in error.inner_text()


def test_not_found_and_token_prompt_and_api_down(browser, server, tmp_path):
    # 404: an unknown result
    tab = Page(browser, server.url)
    try:
        tab.goto("#/result/0123456789abcdef")
        box = tab.page.locator(".state-error")
        box.wait_for()
        assert "Not found" in box.inner_text() and "no simulation" in box.inner_text()
    finally:
        tab.close()
    assert not tab.errors, tab.errors

    secured = ApiServer(embedded_env(tmp_path), DUALROTOR_API_TOKENS=TOKEN).wait_ready()
    tab = Page(browser, secured.url)
    try:
        page = tab.page
        tab.goto("#/jobs")
        dialog = page.locator("#token-dialog")
        dialog.wait_for()
        page.fill("#token-input", "wrong-token")
        page.click("#token-ok")
        dialog.wait_for()                                       # refused: asked again
        assert "refused" in dialog.inner_text()
        tab.shot("token")
        page.fill("#token-input", TOKEN)
        page.click("#token-ok")
        page.locator("#jobs-simulations .state-empty").wait_for()
        assert page.evaluate("() => sessionStorage.getItem('dualrotor.token')") == TOKEN
        page.reload()                                           # kept for the tab: no second prompt
        page.locator("#jobs-simulations .state-empty").wait_for()
        assert page.locator("#token-dialog").count() == 0
        # the API goes away: the page says so instead of freezing or going blank
        secured.stop()
        banner = page.locator("#banner")
        banner.wait_for(state="visible", timeout=30_000)
        assert "not reachable" in banner.inner_text()
        tab.goto("#/scenario")
        page.locator(".state-error").wait_for()
        assert "API down" in page.locator(".state-error").inner_text()
    finally:
        tab.close()
        secured.stop()
    assert not [e for e in tab.errors if "ERR_CONNECTION_REFUSED" not in e], tab.errors


@pytest.mark.parametrize(("path", "operation"), [("/docs", ".opblock"), ("/redoc", "[data-section-id*='/operation/']")])
def test_api_docs_render_with_outside_requests_blocked(browser, server, path, operation):
    """Swagger UI and ReDoc come from the server: every operation listed, nothing fetched
    elsewhere.  ReDoc's 'by Redocly' logo (an image on its vendor's CDN) is refused by the
    page's Content-Security-Policy before any request goes out."""
    n_operations = sum(len(ops) for ops in httpx.get(f"{server.url}/openapi.json", timeout=10).json()["paths"].values())
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    outside, problems, refused = [], [], []

    def only_this_server(route):
        if route.request.url.startswith((server.url, "data:", "blob:")):
            return route.continue_()
        outside.append(route.request.url)
        return route.abort()

    page.route("**/*", only_this_server)
    page.on("pageerror", lambda e: problems.append(f"pageerror: {e}"))
    page.on("console", lambda m: m.type == "error" and (refused if "Content Security Policy" in m.text
                                                         else problems).append(m.text))
    try:
        page.goto(f"{server.url}{path}")
        page.wait_for_function("([sel, n]) => document.querySelectorAll(sel).length === n", arg=[operation, n_operations],
                               timeout=30_000)
        assert page.locator(operation).first.is_visible()
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / f"api{path.replace('/', '-')}.png"))
    finally:
        context.close()
    assert not outside, outside
    assert not problems, problems
    assert all("https://" in m and server.url not in m for m in refused), refused    # only other hosts refused

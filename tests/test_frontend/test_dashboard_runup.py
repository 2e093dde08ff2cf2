"""The analyst's units and the run-up views (issue 17) in a real browser (the live dashboard of
tests/browser.py: ``dualrotor serve`` with a real worker, Debian's Chromium, every outside
request reported).  Values drawn are checked against the API's SI answers converted by hand:
um pk-pk = 2e6 x m peak, mils pk-pk = 2 x m peak / 25.4e-6, rpm = 30 / pi x rad/s."""

from __future__ import annotations

import math

import httpx
import pytest

from browser import Page, browser, needs_chromium, server, submit, tab, wait_succeeded  # noqa: F401

pytestmark = needs_chromium

RPM_PER_RAD_S = 30 / math.pi
MILS_PK_PK_PER_M_PEAK = 2 / 25.4e-6


def spectrum_peak(tab: Page) -> float:
    return tab.page.evaluate("() => Math.max(...document.getElementById('plot-spectrum').data[0].y)")


def test_unit_choice_changes_labels_and_values_everywhere_and_survives_a_reload(tab, server):
    page = tab.page
    job = submit(server, "paper")
    wait_succeeded(server, job)
    si = httpx.get(f"{server.url}/api/v1/simulations/{job}/spectrum?channel=LP_turbine_disc.x", timeout=30).json()
    assert si["unit"] == "m"
    tab.goto(f"#/result/{job}")
    # the defaults: um pk-pk and rpm
    assert page.input_value("#unit-displacement") == "um_pk_pk" and page.input_value("#unit-speed") == "rpm"
    spectrum = tab.wait_plot("plot-spectrum", "gd.data[0].x.length > 20")
    assert spectrum["y"] == "amplitude [µm pk-pk]"
    assert spectrum_peak(tab) == pytest.approx(2e6 * max(si["amplitude"]), rel=1e-12)
    omega = page.locator('#fingerprint-table tr[data-key="omega_L"] td')
    assert [omega.nth(i).inner_text() for i in range(3)] == ["omega_L", "1910", "rpm"]

    # mils pk-pk and rad/s: every label and value follows, frequencies stay Hz and forces N
    page.select_option("#unit-displacement", "mils_pk_pk")
    page.select_option("#unit-speed", "rad_s")
    spectrum = tab.wait_plot("plot-spectrum", "gd.layout.yaxis.title.text === 'amplitude [mils pk-pk]'")
    assert spectrum["x"] == "frequency [Hz]"
    assert spectrum_peak(tab) == pytest.approx(MILS_PK_PK_PER_M_PEAK * max(si["amplitude"]), rel=1e-12)
    orbit = tab.wait_plot("orbit-LP_turbine_disc", "gd.layout.xaxis.title.text === 'y, lateral [mils]'")
    assert orbit["y"] == "x, vertical [mils]"
    time_plot = tab.wait_plot("plot-time", "gd.data.length >= 2")
    assert time_plot["y"] == "displacement [mils]"
    assert "samples" in page.inner_text('[data-for="plot-time"]')         # the status line, not an error
    page.wait_for_selector('#fingerprint-table tr[data-key="omega_L"]')
    assert [omega.nth(i).inner_text() for i in range(3)] == ["omega_L", "200", "rad/s"]
    major = page.locator('#fingerprint-table tr[data-key="LP_turbine_disc.orbit.major"] td')
    assert major.nth(2).inner_text() == "mils pk-pk"
    assert page.locator('#fingerprint-table tr[data-key="LP_turbine_disc.x.rms"] td').nth(2).inner_text() == "mils"
    assert page.locator('#fingerprint-table tr[data-key="rub_H.peak_force"] td').nth(2).inner_text() == "N"
    tab.shot("units-mils")

    # remembered by the browser: a reload keeps the choice
    page.reload()
    spectrum = tab.wait_plot("plot-spectrum", "gd.data[0].x.length > 20")
    assert spectrum["y"] == "amplitude [mils pk-pk]"
    assert page.input_value("#unit-displacement") == "mils_pk_pk" and page.input_value("#unit-speed") == "rad_s"
    assert page.evaluate("() => JSON.parse(localStorage.getItem('dualrotor.units'))") == {
        "displacement": "mils_pk_pk", "speed": "rad_s"}

    # m peak and Hz on the Campbell diagram: the API's own numbers, speeds as frequencies
    page.select_option("#unit-displacement", "m_peak")
    page.select_option("#unit-speed", "hz")
    tab.goto("#/campbell?preset=paper&n_speeds=12")
    plot = tab.wait_plot("campbell-plot", "gd.data.some(t => t.name === 'critical speeds')")
    assert plot["x"] == "LP speed ω_L [Hz]"
    drawn = page.evaluate("() => document.getElementById('campbell-plot').data[0].x")
    assert len(drawn) == 12 and drawn[-1] == pytest.approx(float(page.input_value("#f-max_speed")) / (2 * math.pi))
    assert page.locator("#critical-speeds thead th").first.inner_text() == "ω_L [Hz]"


#: a constant-speed run long enough for several cascade windows (about 29 LP revolutions)
STEADY = {"simulation.duration": 1.1, "simulation.discard": 0.2}


def layout(tab: Page, plot_id: str) -> dict:
    """Axis titles of every axis of a plot (cartesian, polar, colour bar) and its annotations."""
    return tab.page.evaluate("""id => { const gd = document.getElementById(id), L = gd.layout;
        const t = (a) => a && a.title ? a.title.text : null;
        return {x: t(L.xaxis), y: t(L.yaxis), y2: t(L.yaxis2), radial: L.polar ? t(L.polar.radialaxis) : null,
                direction: L.polar ? L.polar.angularaxis.direction : null,
                colorbar: gd.data[0].colorbar ? gd.data[0].colorbar.title.text : null,
                annotations: (L.annotations || []).map(a => a.text)}; }""", plot_id)


def test_run_up_views_of_a_result_draw_its_vectors_spectra_and_centreline(tab, server):
    page = tab.page
    job = submit(server, "paper", STEADY)
    wait_succeeded(server, job)
    api = f"{server.url}/api/v1/simulations/{job}"
    tab.goto(f"#/result/{job}")

    # Bode: amplitude over phase lag, the API's vectors in um pk-pk against rpm
    tab.wait_plot("plot-bode", "gd.data.length === 2 && gd.data[0].y.length > 0")
    axes = layout(tab, "plot-bode")
    assert axes["x"] == "LP speed [rpm]" and axes["y"] == "1X amplitude [µm pk-pk]" and axes["y2"] == "1X phase lag [deg]"
    # 5 revolutions per vector by default: (1.2 - 1) x 5 is whole, the HP 1X does not leak into the LP 1X
    assert page.input_value("#runup-revolutions") == "5"
    bode = httpx.get(f"{api}/bode?channel=LP_turbine_disc.x&rotor=LP&order=1&revolutions=5", timeout=60).json()
    assert bode["revolutions_per_window"] == 5
    drawn = page.evaluate("() => document.getElementById('plot-bode').data.map(t => [t.x, t.y])")
    assert drawn[0][1] == pytest.approx([2e6 * a for a in bode["amplitude"]], rel=1e-12)
    assert drawn[0][0] == pytest.approx([RPM_PER_RAD_S * w for w in bode["speed_rad_s"]], rel=1e-12)
    assert drawn[1][1] == pytest.approx(bode["phase_lag_deg"])
    assert all(a > 0 for a in drawn[0][1]) and all(0 <= p < 360 for p in drawn[1][1])
    # a simulated result carries its speed and keyphasor channels, constant speed or not
    assert "keyphasor: speed channel" in page.inner_text('[data-for="plot-bode"]')

    # polar: the same vectors, the convention written on the plot, lag against (clockwise) rotation
    tab.wait_plot("plot-polar", "gd.data.length === 1 && gd.data[0].r.length > 0")
    axes = layout(tab, "plot-polar")
    assert axes["radial"] == "1X amplitude [µm pk-pk]" and axes["direction"] == "counterclockwise"
    assert any("increasing against rotation" in a for a in axes["annotations"]), axes["annotations"]
    assert page.evaluate("() => document.getElementById('plot-polar').data[0].theta") == pytest.approx(bode["phase_lag_deg"])

    # cascade in Hz with the order lines, then in orders; full cascade two-sided
    cascade = tab.wait_plot("plot-cascade", "gd.data[0].type === 'heatmap' && gd.data[0].z.length > 0")
    # a constant-speed record: its windows stand at one speed, so they are drawn against time
    assert cascade["x"] == "frequency [Hz]" and cascade["y"] == "t [s] (constant speed)"
    assert max(page.evaluate("() => document.getElementById('plot-cascade').data[0].x")) <= 300   # 6 x 38 Hz
    assert layout(tab, "plot-cascade")["colorbar"] == "amplitude [µm pk-pk]"
    assert [t["name"] for t in cascade["traces"][1:]] == ["0.5X LP", "1X LP", "2X LP"]
    full = tab.wait_plot("plot-full-cascade", "gd.data[0].z.length > 0")
    assert full["x"] == "frequency [Hz] (negative = backward whirl)"
    assert page.evaluate("() => Math.min(...document.getElementById('plot-full-cascade').data[0].x)") < 0
    page.select_option("#runup-axis", "order")
    cascade = tab.wait_plot("plot-cascade", "gd.layout.xaxis.title.text.startsWith('order')")
    assert cascade["x"] == "order of the LP rotor [-]"
    peak_order = page.evaluate("""() => { const t = document.getElementById('plot-cascade').data[0];
        const row = t.z[t.z.length - 1]; return t.x[row.indexOf(Math.max(...row))]; }""")
    assert peak_order == pytest.approx(1.0, abs=0.15) or peak_order == pytest.approx(1.2, abs=0.15)  # 1X_L or 1X_H

    # shaft centreline: mean positions in um, gravity off said in the status line
    centre = tab.wait_plot("plot-centerline", "gd.data[0].x.length > 0")
    assert centre["x"] == "y, lateral [µm]" and centre["y"] == "x, vertical [µm]"
    assert "gravity is off" in page.inner_text('[data-for="plot-centerline"]')

    # keyphasor dots on the orbits and the timebase, for both rotors
    orbit = tab.wait_plot("orbit-LP_turbine_disc", "gd.data.some(t => t.name === 'keyphasor LP')")
    dots = {t["name"]: t["nx"] for t in orbit["traces"] if t["name"].startswith("keyphasor")}
    assert dots["keyphasor LP"] > 0 and dots["keyphasor HP"] > 0
    timebase = tab.wait_plot("plot-time", "gd.data.some(t => t.name === 'keyphasor HP')")
    assert {"keyphasor LP", "keyphasor HP"} <= {t["name"] for t in timebase["traces"]}
    assert "error" not in page.get_attribute('[data-for="plot-time"]', "class")

    # the HP keyphasor and 2X: every run-up plot follows the choice
    page.select_option("#runup-rotor", "HP")
    page.select_option("#runup-order", "2")
    assert page.input_value("#runup-revolutions") == "6"          # (1 / 1.2 - 2) x 6 = -7
    axes_ready = "gd.layout.yaxis.title.text === '2X amplitude [µm pk-pk]' && gd.layout.xaxis.title.text === 'HP speed [rpm]'"
    tab.wait_plot("plot-bode", axes_ready)
    tab.wait_plot("plot-cascade", "gd.data[1].name === '0.5X HP'")
    page.locator("#runup").scroll_into_view_if_needed()
    tab.shot("runup-views")


def test_compare_overlays_the_bode_and_polar_of_two_results(tab, server):
    healthy, rubbing = submit(server, "paper", STEADY), submit(server, "rub", STEADY)
    for job in (healthy, rubbing):
        wait_succeeded(server, job)
    tab.goto(f"#/compare?ids={healthy},{rubbing}")
    bode = tab.wait_plot("compare-bode", "gd.data.length === 4 && gd.data.every(t => t.y.length > 0)")
    assert [t["name"].split(" ")[0] for t in bode["traces"]] == ["paper", "paper", "rub", "rub"]
    assert bode["x"] == "LP speed [rpm]" and bode["y"] == "1X amplitude [µm pk-pk]"
    polar = tab.wait_plot("compare-polar", "gd.data.length === 2 && gd.data.every(t => t.r.length > 0)")
    assert [t["type"] for t in polar["traces"]] == ["scatterpolar"] * 2
    # the two records differ: rub changes the 1X vector of the LP turbine disc
    means = tab.page.evaluate("""() => document.getElementById('compare-polar').data
        .map(t => t.r.reduce((a, b) => a + b, 0) / t.r.length)""")
    assert means[0] != pytest.approx(means[1], rel=1e-3)
    tab.page.locator("#compare-vectors").scroll_into_view_if_needed()
    tab.shot("compare-runup")


def test_a_measurement_gets_the_same_run_up_views(tab, server):
    """A record uploaded as a measurement (the LP turbine disc probes of a paper run, at its
    constant speeds) is read with the result's views: orbit and timebase with keyphasor dots,
    Bode, polar, cascade, full cascade and centreline from /measurements/{id}/..."""
    job = submit(server, "paper", STEADY)
    wait_succeeded(server, job)
    names = ["LP_turbine_disc.x", "LP_turbine_disc.y"]
    r = httpx.get(f"{server.url}/api/v1/simulations/{job}/channels?names={','.join(names)}&max_points=10000", timeout=60)
    assert r.status_code == 200, r.text
    data = r.json()
    assert not data["downsampled"]            # every sample (0.9 s at 10 kHz)
    r = httpx.post(f"{server.url}/api/v1/measurements", timeout=60, json={
        "name": "probe record", "omega_L": 200.0, "omega_H": 240.0, "t": data["t"],
        "channels": {n: data["channels"][n]["values"] for n in names}})
    assert r.status_code in (200, 201), r.text
    measurement = r.json()["id"]
    page = tab.page
    tab.goto("#/diagnosis")
    page.click(f'[data-measurement="{measurement}"]')
    page.wait_for_url(f"**/#/measurement/{measurement}")
    bode = tab.wait_plot("plot-bode", "gd.data.length === 2 && gd.data[0].y.length > 0")
    assert bode["x"] == "LP speed [rpm]" and bode["y"] == "1X amplitude [µm pk-pk]"
    assert page.input_value("#runup-revolutions") == "5"           # from the measurement's 240 / 200 rad/s
    expected = httpx.get(f"{server.url}/api/v1/measurements/{measurement}/bode?channel=LP_turbine_disc.x&rotor=LP"
                         "&order=1&revolutions=5", timeout=60).json()
    assert page.evaluate("() => document.getElementById('plot-bode').data[0].y") == pytest.approx(
        [2e6 * a for a in expected["amplitude"]], rel=1e-12)
    tab.wait_plot("plot-polar", "gd.data[0].r.length > 0")
    tab.wait_plot("plot-cascade", "gd.data[0].z.length > 0")
    tab.wait_plot("plot-full-cascade", "gd.data[0].z.length > 0")
    tab.wait_plot("plot-centerline", "gd.data[0].x.length > 0")
    orbit = tab.wait_plot("orbit-LP_turbine_disc", "gd.data.some(t => t.name === 'keyphasor LP')")
    assert orbit["x"] == "y, lateral [µm]"
    timebase = tab.wait_plot("plot-time", "gd.data.some(t => t.name === 'keyphasor LP')")
    assert "LP_turbine_disc.x" in {t["name"] for t in timebase["traces"]}
    assert "error" not in page.get_attribute('[data-for="plot-time"]', "class")
    tab.shot("measurement-runup")


#: the issue-17 run-up (LP 150 to 350 rad/s, HP 180 to 420 rad/s) over 2 s, and its coast-down
RAMP = {"operating.omega_L": 150.0, "operating.omega_H": 180.0, "operating.profile.kind": "ramp",
        "operating.profile.omega_L_end": 350.0, "operating.profile.omega_H_end": 420.0,
        "simulation.duration": 2.0, "simulation.discard": 0.1}
COAST = {**RAMP, "operating.omega_L": 350.0, "operating.omega_H": 420.0, "operating.profile.omega_L_end": 150.0,
         "operating.profile.omega_H_end": 180.0}


def test_a_run_up_is_drawn_against_speed_and_overlaid_on_its_coast_down(tab, server):
    page = tab.page
    up, down = submit(server, "rub", RAMP), submit(server, "rub", COAST)
    for job in (up, down):
        wait_succeeded(server, job, timeout=400)
    tab.goto(f"#/result/{up}")
    tab.wait_plot("plot-bode", "gd.data.length === 2 && gd.data[0].y.length > 10")  # 5-revolution vectors of 80 LP revolutions
    speeds = page.evaluate("() => document.getElementById('plot-bode').data[0].x")
    # the speed channel's keyphasor: vectors of 5 revolutions from about 1600 to 3200 rpm (the ramp
    # runs 1432-3342 rpm; the first 0.1 s are discarded), rising
    assert speeds[0] < 1700 and speeds[-1] > 3100 and speeds == sorted(speeds)
    assert "speed channel" in page.inner_text('[data-for="plot-bode"]')
    cascade = tab.wait_plot("plot-cascade", "gd.data[0].z.length > 2")
    assert cascade["y"] == "LP speed [rpm]"
    rows = page.evaluate("() => document.getElementById('plot-cascade').data[0].y")
    assert rows[0] < rows[-1] and rows[-1] - rows[0] > 1000
    tab.wait_plot("plot-full-cascade", "gd.data[0].z.length > 2")
    tab.wait_plot("plot-centerline", "gd.data[0].x.length > 20")
    page.locator("#runup").scroll_into_view_if_needed()
    tab.shot("runup-rub")

    tab.goto(f"#/compare?ids={up},{down}")
    tab.wait_plot("compare-bode", "gd.data.length === 4 && gd.data.every(t => t.y.length > 10)")
    drawn = page.evaluate("() => document.getElementById('compare-bode').data.map(t => t.x)")
    assert drawn[0][0] < drawn[0][-1] and drawn[2][0] > drawn[2][-1]          # up, then down the same range
    assert abs(min(drawn[0]) - min(drawn[2])) < 150 and abs(max(drawn[0]) - max(drawn[2])) < 150
    tab.wait_plot("compare-polar", "gd.data.length === 2 && gd.data.every(t => t.r.length > 10)")
    page.locator("#compare-vectors").scroll_into_view_if_needed()
    tab.shot("compare-runup-coastdown")

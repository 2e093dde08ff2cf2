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

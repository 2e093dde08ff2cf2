"""Validity warnings and robust statistics in a real browser (the setup of test_dashboard.py):
the badge on a flagged result, flagged sweep points marked in the plots, the log toggles and
the full spectrum's frequency range, and the ensemble spread drawn as error bars in the sweep
plots.  ``loose_rub`` at omega_L = omega_H = 275 rad/s is
flagged (dry whirl, contact law exceeded, not stationary) even in a 0.4 s run; at 200 rad/s
it is not."""

from __future__ import annotations

import math

import httpx
import pytest

from browser import SHORT, Page, browser, needs_chromium, server, submit, tab, wait_succeeded  # noqa: F401

pytestmark = needs_chromium

#: the flagged sweep point's speed as the dashboard shows it by default (275 rad/s in rpm)
RPM_275 = 275.0 * 30 / math.pi
# the dry-whirl attractor is reached from the linear steady orbit (docs/validation.md: two attractors)
FLAGGED = {"operating.omega_L": 275.0, "operating.eta": 1.0, "simulation.initial_state": "linear_steady"}


def _flagged_traces(tab: Page, plot_id: str) -> list[dict]:
    return tab.page.evaluate("""id => document.getElementById(id).data.filter(t => t.meta && t.meta.flagged)
        .map(t => ({x: t.x, y: t.y, text: t.text}))""", plot_id)


def test_flagged_result_shows_its_badge_a_log_force_axis_and_a_wide_full_spectrum(tab, server):
    page = tab.page
    clean, flagged = submit(server, "paper"), submit(server, "loose_rub", FLAGGED)
    wait_succeeded(server, flagged)
    tab.goto(f"#/result/{flagged}")
    badge = page.wait_for_selector("#result-warning-badge", timeout=60_000)
    assert {"dry_whirl", "contact_law_exceeded"} <= set(badge.inner_text().lstrip("⚠ ").split(", "))
    codes = page.eval_on_selector_all("#result-warnings li", "els => els.map(e => e.dataset.code)")
    assert "dry_whirl" in codes and "contact_law_exceeded" in codes
    # the rub table leads with the robust numbers
    assert page.eval_on_selector_all("#rub-summary th", "els => els.map(e => e.textContent)") == [
        "rub", "RMS force [N]", "contact fraction [-]", "peak force [N]"]
    tab.wait_plot("plot-force", "gd.data.length >= 2 && gd.layout.yaxis.type === 'linear'")
    page.select_option("#force-scale", "log")
    tab.wait_plot("plot-force", "gd.layout.yaxis.type === 'log'")
    # the full spectrum's range is the user's: 600 Hz shows lines far above the shafts' 44 Hz
    tab.wait_plot("plot-full-spectrum", "gd.data[0].x.length > 0")
    page.fill("#full-spectrum-max-f", "600")
    page.dispatch_event("#full-spectrum-max-f", "change")
    tab.wait_plot("plot-full-spectrum", "Math.max(...gd.data[0].x) > 590 && Math.min(...gd.data[0].x) < -590")
    tab.shot("result-flagged")
    wait_succeeded(server, clean)
    tab.goto(f"#/result/{clean}")
    page.wait_for_selector("#rub-summary")
    assert page.locator("#result-warnings").count() == 0


def test_flagged_sweep_point_is_marked_in_every_plot_and_the_axes_have_a_log_option(tab, server):
    page = tab.page
    r = httpx.post(f"{server.url}/api/v1/sweeps", timeout=30, json={
        "preset": "loose_rub", "overrides": {**SHORT, "operating.eta": 1.0, "simulation.initial_state": "linear_steady"},
        "axes": [{"path": "operating.omega_L", "values": [200.0, 275.0]}]})
    assert r.status_code in (200, 202), r.text
    tab.goto(f"#/sweep/{r.json()['id']}")
    impact = tab.wait_plot("sweep-impact", "gd.data[0].x.length === 2 && gd.data.some(t => t.meta && t.meta.flagged)",
                           timeout=180_000)
    assert impact["y"] == "RMS normal force [N]"
    flags = _flagged_traces(tab, "sweep-impact")
    assert [f["x"] for f in flags] == [[pytest.approx(RPM_275)]] * 2          # one marker per rotor
    assert "dry_whirl" in flags[0]["text"][0]
    page.select_option("#impact-scale", "log")
    tab.wait_plot("sweep-impact", "gd.layout.yaxis.type === 'log'")
    page.select_option("#impact-quantity", "contact_fraction")
    assert tab.wait_plot("sweep-impact", "gd.layout.yaxis.title.text.startsWith('contact')")["y"] == \
        "contact fraction [-]"
    tab.wait_plot("sweep-maxdisp", "gd.data.some(t => t.meta && t.meta.flagged)")
    assert [f["x"] for f in _flagged_traces(tab, "sweep-maxdisp")] == [[pytest.approx(RPM_275)]]
    page.select_option("#maxdisp-scale", "log")
    tab.wait_plot("sweep-maxdisp", "gd.layout.yaxis.type === 'log'")
    page.locator("#sweep-waterfall").scroll_into_view_if_needed()
    page.select_option("#waterfall-scale", "log")
    waterfall = tab.wait_plot("sweep-waterfall", "gd.data.length === 2 && gd.data[1].meta.flagged")
    assert waterfall["scene"][2] == "log10 amplitude [µm pk-pk]"
    tab.shot("sweep-flagged")


def _spread_bars(tab: Page, plot_id: str) -> list[dict]:
    """The traces drawn with error bars: their x, y and the bars' upper and lower lengths."""
    return tab.page.evaluate("""id => document.getElementById(id).data.filter(t => t.error_y && t.error_y.visible)
        .map(t => ({name: t.name, x: t.x, y: t.y, plus: t.error_y.array, minus: t.error_y.arrayminus}))""", plot_id)


def test_ensemble_sweep_draws_the_members_spread_as_error_bars(tab, server):
    """A 2-point rub sweep of 3-member ensembles: the impact plot and the max-displacement plot
    draw min..max error bars at every point, equal to the spread the API answers; the log
    option still works with them."""
    page = tab.page
    r = httpx.post(f"{server.url}/api/v1/sweeps", timeout=30, json={
        "preset": "rub", "overrides": {**SHORT, "simulation.ensemble.size": 3, "simulation.ensemble.spread": 2e-6},
        "axes": [{"path": "operating.omega_L", "values": [200.0, 250.0]}]})
    assert r.status_code in (200, 202), r.text
    sweep_id = r.json()["id"]
    tab.goto(f"#/sweep/{sweep_id}")
    tab.wait_plot("sweep-impact", "gd.data[0].x.length === 2 && gd.data.some(t => t.error_y && t.error_y.visible)",
                  timeout=180_000)
    impact = httpx.get(f"{server.url}/api/v1/sweeps/{sweep_id}/impact-map", timeout=30).json()
    bars = {b["name"]: b for b in _spread_bars(tab, "sweep-impact")}
    assert set(bars) == {"LP rotor (L)", "HP rotor (H)"}
    for rotor, name in (("L", "LP rotor (L)"), ("H", "HP rotor (H)")):
        for i, spread in enumerate(impact["spread"]["rms_force_N"][rotor]):
            y = impact["rms_force_N"][rotor][i]
            assert bars[name]["y"][i] == pytest.approx(y)
            assert bars[name]["plus"][i] == pytest.approx(spread["max"] - y, abs=1e-12)
            assert bars[name]["minus"][i] == pytest.approx(y - spread["min"], abs=1e-12)
    page.wait_for_function("""() => document.querySelector('.plot-status[data-for="sweep-impact"]')
        .textContent.includes('bars: min–max over 3 ensemble members')""")
    page.select_option("#impact-scale", "log")
    tab.wait_plot("sweep-impact", "gd.layout.yaxis.type === 'log' && gd.data.some(t => t.error_y && t.error_y.visible)")
    md = tab.wait_plot("sweep-maxdisp", "gd.data.filter(t => t.error_y && t.error_y.visible).length >= 8")
    assert md["y"].startswith("max |x| [µm]")
    md_bars = _spread_bars(tab, "sweep-maxdisp")
    assert all(len(b["plus"]) == 2 and min(b["plus"] + b["minus"]) >= 0.0 for b in md_bars)
    assert max(max(b["plus"] + b["minus"]) for b in md_bars) > 0.0      # the members' orbits differ
    tab.shot("sweep-ensemble-spread")

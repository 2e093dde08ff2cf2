"""The dashboard's diagnosis view in a real browser (Playwright, Debian's Chromium, headless)
against a live ``dualrotor serve`` with its worker: upload a synthetic hold-out CSV through
the page's form, start the quick diagnosis, and read the verdict, the ranking table and the
overlaid orbit and spectrum that Plotly drew."""

from __future__ import annotations

import re
import sys

import httpx
import pytest
from deployments import ROOT, ApiServer, embedded_env

sys.path.insert(0, str(ROOT / "bench"))

from diagnosis_accuracy import holdout_csv  # noqa: E402

sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is in the dev extra")

from browser import ARGS, ARTIFACTS, CHROMIUM, needs_chromium  # noqa: E402

pytestmark = needs_chromium


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("dashboard-diagnosis")), with_worker=True,
                    DUALROTOR_MAX_BODY_BYTES="3000000").wait_ready(timeout=120)
    yield api
    api.stop_checked(forbidden=("internal error",))


def test_upload_and_diagnose_in_the_browser(server, tmp_path):
    csv_path = tmp_path / "rig-run-7.csv"
    csv_path.write_text(holdout_csv("rub", {"gap": 1.7e-5}, (1.2e-5, 1.05e-5), drift=0.005, offset=8e-7, seed=3,
                                    speed_columns=True))
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        page = browser.new_context(viewport={"width": 1400, "height": 1000}).new_page()
        page.set_default_timeout(30_000)
        page.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))
        page.on("console", lambda m: m.type == "error" and "Failed to load resource" not in m.text
                and errors.append(f"console: {m.text}"))
        page.goto(f"{server.url}/#/diagnosis")
        assert page.locator("#nav a[data-view=diagnosis]").get_attribute("class") == "active"

        # a refused upload shows the reason (no speeds: the file has none... it has rpm columns; drop them)
        bad = tmp_path / "no-unit.csv"
        bad.write_text(csv_path.read_text().replace(" [um]", "", 1))
        page.set_input_files("#measurement-file", str(bad))
        page.click("#upload-submit")
        page.wait_for_selector("#upload-errors .state-error")
        assert "no unit" in page.inner_text("#upload-errors")

        # the good file: speeds from its rpm columns
        page.set_input_files("#measurement-file", str(csv_path))
        page.fill("#measurement-name", "rig run 7")
        page.click("#upload-submit")
        page.wait_for_selector("#upload-result .measurement")
        assert "rig run 7" in page.inner_text("#upload-result")
        # each label sits over its value, as typed (no uppercase style: ω_L, not Ω_L)
        facts = page.evaluate("""() => [...document.querySelectorAll('#upload-result .fact')].map(f => {
            const [dt, dd] = [f.querySelector('dt'), f.querySelector('dd')].map(e => e.getBoundingClientRect());
            return {label: f.querySelector('dt').innerText, over: dt.bottom <= dd.top + 0.5 && Math.abs(dt.left - dd.left) < 1};
        })""")
        assert [f["label"] for f in facts[:2]] == ["ω_L", "ω_H"], facts
        assert all(f["over"] for f in facts), facts
        page.screenshot(path=str(ARTIFACTS / "dashboard-diagnosis-upload.png"), full_page=True)
        page.wait_for_selector("#measurement-list button[data-diagnose-quick]")
        page.click("#measurement-list button[data-diagnose-quick]")

        page.wait_for_url("**/#/diagnosis/*")
        diagnosis_url = f"{server.url}/api/v1/diagnoses/{page.url.rsplit('/', 1)[-1]}"
        # while it runs: the count, and a verdict only once every family has a finished simulation
        counts, early_verdicts = set(), 0
        while page.evaluate("() => document.querySelector('#diagnosis-status .badge')?.dataset.status") != "succeeded":
            # read in one evaluation: a re-render between a count and a read would remove the element
            waiting = page.evaluate("() => document.querySelector('#verdict-waiting')?.innerText ?? null")
            if waiting is not None:
                counts.add(re.match(r"(\d+) of 10 hypotheses computed", waiting).group(1))
            elif page.locator("#verdict-family").count():
                # the page shows what the API said before; the API's state now is as new or newer
                d = httpx.get(diagnosis_url, timeout=10).json()
                assert d["ranking"]["families_waiting"] == [], d["ranking"]
                early_verdicts += 1
            page.wait_for_timeout(250)
        assert counts, "the page never showed how many hypotheses were computed"
        page.wait_for_selector("#verdict-family")
        assert page.get_attribute("#verdict-family", "data-family") == "rub", page.inner_text("#diagnosis-verdict")
        rows = page.locator("#ranking-table tbody tr")
        assert rows.count() >= 3 and rows.first.get_attribute("data-family") == "rub"
        assert page.locator("#features-table tbody tr").count() >= 1
        page.wait_for_function("() => { const gd = document.getElementById('diagnosis-orbit');"
                               " return gd && gd.data && gd.data.length === 2 && gd.data[1].x.length > 10; }")
        page.wait_for_function("() => { const gd = document.getElementById('diagnosis-spectrum');"
                               " return gd && gd.data && gd.data.length === 2 && gd.data[0].x.length > 10; }")
        names = page.evaluate("() => document.getElementById('diagnosis-orbit').data.map(t => t.name)")
        assert names[0] == "measured" and names[1].startswith("rub(")
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.evaluate("() => window.scrollTo(0, 0)")
        page.wait_for_timeout(400)
        page.screenshot(path=str(ARTIFACTS / "dashboard-diagnosis.png"), full_page=True)

        # the measurement in the compare view beside its best match, like a result
        page.click("#compare-with-best")
        page.wait_for_url("**/#/compare?ids=*")
        page.wait_for_function("() => { const gd = document.getElementById('compare-orbit');"
                               " return gd && gd.data && gd.data.length === 2"
                               " && gd.data.every(t => t.x.length > 10); }")
        page.wait_for_function("() => { const gd = document.getElementById('compare-spectrum');"
                               " return gd && gd.data && gd.data.length === 2"
                               " && gd.data.every(t => t.x.length > 10); }")
        assert "measured" in page.inner_text(".legend-list")
        assert page.locator('#compare-table tr[data-key="rub_L.peak_force"]').count() == 1
        page.screenshot(path=str(ARTIFACTS / "dashboard-compare-measured.png"), full_page=True)
        browser.close()
    assert not errors, errors

"""The dashboard's study view in a real browser (Playwright, Debian's Chromium, headless, every
outside request refused) against a live API (embedded deployment, no worker; the study's rows
are written to its store first): the table of points (sorted, filtered, paged), the scatter
of a feature against a parameter coloured by fault family and by rub class, a click on a
point opening its result, and the CSV and Parquet downloads."""

from __future__ import annotations

import io

import pyarrow.parquet as pq
import pytest
from deployments import ROOT
from table_helpers import GAPS, served_study

sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is in the dev extra")

from browser import ARGS, ARTIFACTS, CHROMIUM, needs_chromium  # noqa: E402

pytestmark = needs_chromium


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    yield from served_study(tmp_path_factory.mktemp("dashboard-study"))


def scatter(page) -> dict:
    return page.evaluate("""() => {
        const gd = document.getElementById('points-scatter');
        return {names: gd.data.map(t => t.name), n: gd.data.map(t => t.x.length),
                colors: gd.data.map(t => t.marker.color), x: gd.layout.xaxis.title.text,
                y: gd.layout.yaxis.title.text};
    }""")


def test_study_table_scatter_and_downloads(served):
    base, study = served
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        context = browser.new_context(viewport={"width": 1400, "height": 1000}, accept_downloads=True)
        page = context.new_page()
        page.set_default_timeout(30_000)
        page.route("**/*", lambda route: route.continue_() if route.request.url.startswith((base, "data:", "blob:"))
                   else (errors.append(f"outside request: {route.request.url}"), route.abort()))
        page.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))
        page.on("console", lambda m: m.type == "error" and errors.append(f"console: {m.text}"))
        page.goto(f"{base}/#/study/{study['id']}")
        page.wait_for_selector("#points-table tbody tr")
        assert page.inner_text("#table-status") == "5 rows."

        # headers carry units, the analyst's by default (the downloads stay SI); every row links to its result
        headers = page.locator("#points-table th").all_inner_texts()
        assert "faults.rub.gap_H [µm]" in headers and "operating.omega_H [rpm]" in headers
        assert "rub_H.peak_force [N]" in headers
        links = page.locator("#points-table tbody a").evaluate_all("as => as.map(a => a.getAttribute('href'))")
        assert links == [f"#/result/{j}" for j in study["jobs"]]

        # sort by the gap, descending (a second click); missing values stay last
        gap = page.locator("#points-table th[data-column='faults.rub.gap_H']")
        gap.click()
        gap.click()
        assert gap.get_attribute("aria-sort") == "descending"
        column = headers.index("faults.rub.gap_H [µm]")
        cells = page.locator(f"#points-table tbody tr td:nth-child({column + 1})").all_inner_texts()
        assert [float(c) for c in cells] == pytest.approx(sorted([20.0, 20.0, *(1e6 * g for g in GAPS)], reverse=True))

        # filter: by status, then by text
        page.select_option("#table-status-filter", "queued")
        assert page.locator("#points-table tbody tr").count() == 1
        assert "of 1 (filtered from 5)" in page.inner_text("#table-page-info")
        page.select_option("#table-status-filter", "")
        page.fill("#table-filter", "healthy")
        assert page.locator("#points-table tbody tr").count() == 1
        page.fill("#table-filter", "")
        assert page.inner_text("#table-page-info") == "rows 1–5 of 5"
        assert page.locator("#table-next").is_disabled() and page.locator("#table-prev").is_disabled()

        # the scatter: a feature against a parameter, units on both axes, one trace per family
        page.wait_for_function("() => document.getElementById('points-scatter')?.data")
        page.select_option("#scatter-x", "faults.rub.gap_H")
        page.select_option("#scatter-y", "rub_H.peak_force")
        plot = scatter(page)
        assert (plot["x"], plot["y"]) == ("faults.rub.gap_H [µm]", "rub_H.peak_force [N]")
        # the queued point has no fingerprint: 4 finished points, healthy 1 and rub 3
        assert dict(zip(plot["names"], plot["n"])) == {"fault_family = healthy": 1, "fault_family = rub": 3}
        page.select_option("#scatter-color", "rub_H.class")
        assert sum(scatter(page)["n"]) == 4 and all(n.startswith("rub_H.class = ") for n in scatter(page)["names"])

        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.evaluate("() => window.scrollTo(0, 0)")
        page.wait_for_timeout(400)
        page.screenshot(path=str(ARTIFACTS / "dashboard-study.png"), full_page=True)

        # downloads: the whole table as CSV and as Parquet
        with page.expect_download() as csv_download:
            page.click("#table-csv")
        text = open(csv_download.value.path()).read()
        assert text.splitlines()[0].startswith("item [-],sweep_id [-],point [-],job_id [-]")
        assert len(text.splitlines()) == 6
        with page.expect_download() as parquet_download:
            page.click("#table-parquet")
        table = pq.read_table(io.BytesIO(open(parquet_download.value.path(), "rb").read()))
        assert table.column("job_id").to_pylist() == study["jobs"]

        # a click on a point of the scatter opens its result
        page.evaluate("""() => {
            const gd = document.getElementById('points-scatter');
            gd.emit('plotly_click', {points: [{customdata: gd.data[0].customdata[0]}]});
        }""")
        page.wait_for_function("() => location.hash.startsWith('#/result/')")
        assert page.evaluate("() => location.hash").removeprefix("#/result/") in study["jobs"]
        browser.close()
    assert not [e for e in errors if "Failed to load resource" not in e], errors

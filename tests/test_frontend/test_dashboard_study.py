"""The dashboard's study view in a real browser (Playwright, Debian's Chromium, headless, every
outside request refused) against a live API (embedded deployment, no worker; the study's rows
are written to its store first): the table of points (sorted, filtered, paged), the scatter
of a feature against a parameter coloured by fault family and by rub class, a click on a
point opening its result, and the CSV and Parquet downloads; the members' spread of the points
run as ensembles drawn as error bars in the analyst's units, and flagged points marked, as in
the sweep plots."""

from __future__ import annotations

import io
from contextlib import contextmanager

import pyarrow.parquet as pq
import pytest
from deployments import ROOT
from table_helpers import GAPS, served_study, synthetic_fingerprint, synthetic_spread

sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is in the dev extra")

from browser import ARGS, ARTIFACTS, CHROMIUM, needs_chromium  # noqa: E402

pytestmark = needs_chromium


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    yield from served_study(tmp_path_factory.mktemp("dashboard-study"))


def scatter(page, y_title: str | None = None) -> dict:
    """The scatter's point traces (the flagged markers apart), once its y axis reads ``y_title``."""
    if y_title is not None:
        page.wait_for_function("""title => {
            const gd = document.getElementById('points-scatter');
            return !!(gd && gd.data && gd.layout && gd.layout.yaxis.title.text === title);
        }""", arg=y_title)
    return page.evaluate("""() => {
        const gd = document.getElementById('points-scatter');
        const points = gd.data.filter(t => !(t.meta && t.meta.flagged));
        return {names: points.map(t => t.name), n: points.map(t => t.x.length),
                colors: points.map(t => t.marker.color), x: gd.layout.xaxis.title.text,
                y: gd.layout.yaxis.title.text};
    }""")


@contextmanager
def study_page(base: str, study: dict):
    """A headless tab on the study's view (every outside request refused); yields (page, errors)."""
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
        yield page, errors
        browser.close()


def test_study_table_scatter_and_downloads(served):
    base, study = served
    with study_page(base, study) as (page, errors):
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
        page.wait_for_function("""() => document.getElementById('points-scatter').layout.xaxis.title.text
            === 'faults.rub.gap_H [µm]'""")
        plot = scatter(page, "rub_H.peak_force [N]")
        assert (plot["x"], plot["y"]) == ("faults.rub.gap_H [µm]", "rub_H.peak_force [N]")
        # the queued point has no fingerprint: 4 finished points, healthy 1 and rub 3
        assert dict(zip(plot["names"], plot["n"])) == {"fault_family = healthy": 1, "fault_family = rub": 3}
        page.select_option("#scatter-color", "rub_H.class")
        page.wait_for_function("""() => document.getElementById('points-scatter').data[0].name
            .startsWith('rub_H.class = ')""")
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
    assert not [e for e in errors if "Failed to load resource" not in e], errors


def _bars(page) -> dict:
    """Per trace drawn with error bars: its y and the bars' upper and lower lengths."""
    return page.evaluate("""() => Object.fromEntries(document.getElementById('points-scatter').data
        .filter(t => t.error_y && t.error_y.visible)
        .map(t => [t.name, {y: t.y, plus: t.error_y.array, minus: t.error_y.arrayminus}]))""")


def test_study_scatter_draws_the_members_spread_and_marks_flagged_points(served):
    """The sweep's first two points ran as 3-member ensembles (members from 0.8 to 1.3 of the
    plotted member-1 value): their markers carry min..max error bars, in N and, for a length, in
    the analyst's µm; the one-member points have none.  The three flagged points (a warning
    each; the sweep's last point has none) are marked at their positions, and a click on a mark
    opens the result."""
    base, study = served
    with study_page(base, study) as (page, errors):
        page.wait_for_function("() => document.getElementById('points-scatter')?.data")
        page.select_option("#scatter-x", "faults.rub.gap_H")
        page.select_option("#scatter-y", "rub_H.rms_force")
        scatter(page, "rub_H.rms_force [N]")
        page.wait_for_function("""() => document.getElementById('points-scatter').data
            .some(t => t.error_y && t.error_y.visible)""")
        bars = _bars(page)
        assert list(bars) == ["fault_family = rub"]       # the healthy simulation ran one member
        v = [synthetic_fingerprint(10.0 + i)["rub_H.rms_force"] for i in range(3)]
        spread = [synthetic_spread(synthetic_fingerprint(10.0 + i))["rub_H.rms_force"] for i in range(2)]
        rub = bars["fault_family = rub"]
        assert rub["y"] == pytest.approx(v)
        assert rub["plus"][:2] == pytest.approx([s["max"] - y for s, y in zip(spread, v)], rel=1e-9)
        assert rub["minus"][:2] == pytest.approx([y - s["min"] for s, y in zip(spread, v)], rel=1e-9)
        assert rub["plus"][2] is None and rub["minus"][2] is None
        page.wait_for_function("""() => document.querySelector('.plot-status[data-for="points-scatter"]')
            .textContent.includes('bars: min–max over the ensemble members · 3 flagged (✕)')""")

        flagged = page.evaluate("""() => document.getElementById('points-scatter').data
            .filter(t => t.meta && t.meta.flagged).map(t => ({x: t.x, y: t.y, text: t.text, ids: t.customdata}))""")
        healthy = synthetic_fingerprint(1.0)["rub_H.rms_force"]
        assert flagged == [{"x": pytest.approx([20.0, 10.0, 20.0]), "y": pytest.approx([healthy, v[0], v[1]]),
                            "text": ["short_window", "few_revolutions", "few_revolutions"],
                            "ids": [study["jobs"][0], *study["jobs"][2:4]]}]

        # a length: the bars in the analyst's unit (µm by default), like the values
        page.select_option("#scatter-y", "HP_turbine_disc.x.max_abs")
        scatter(page, "HP_turbine_disc.x.max_abs [µm]")
        page.wait_for_function("""() => document.getElementById('points-scatter').data
            .some(t => t.error_y && t.error_y.visible)""")
        rub = _bars(page)["fault_family = rub"]
        metres = [synthetic_fingerprint(10.0 + i)["HP_turbine_disc.x.max_abs"] for i in range(2)]
        assert rub["plus"][:2] == pytest.approx([0.3e6 * m for m in metres], rel=1e-9)
        assert rub["minus"][:2] == pytest.approx([0.2e6 * m for m in metres], rel=1e-9)
        page.evaluate("() => window.scrollTo(0, 0)")
        page.wait_for_timeout(400)
        page.screenshot(path=str(ARTIFACTS / "dashboard-study-spread.png"), full_page=True)

        # a flagged mark opens its result too
        page.evaluate("""() => {
            const gd = document.getElementById('points-scatter');
            const marks = gd.data.find(t => t.meta && t.meta.flagged);
            gd.emit('plotly_click', {points: [{customdata: marks.customdata[1]}]});
        }""")
        page.wait_for_function(f"() => location.hash === '#/result/{study['jobs'][2]}'")
    assert not [e for e in errors if "Failed to load resource" not in e], errors

"""The measurement view of a measured run-up in a real browser (tests/browser.py's tab against
a live ``dualrotor serve`` with its worker): the "Simulated run-up of a diagnosis" control
submits the best candidate of a finished constant-speed diagnosis through the record's speeds,
shows the job's progress, then draws its Bode and polar over the record's."""

from __future__ import annotations

import httpx
import pytest
from deployments import ApiServer, embedded_env
from measured_runups import MAX_BODY_BYTES, finished_diagnosis, upload_measured_runup, upload_steady

from browser import browser, needs_chromium, tab  # noqa: F401

pytestmark = needs_chromium


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("dashboard-runup-overlay")), with_worker=True,
                    DUALROTOR_MAX_BODY_BYTES=MAX_BODY_BYTES).wait_ready(timeout=120)
    yield api
    api.stop_checked(forbidden=("internal error",))


def test_a_simulated_run_up_of_a_diagnosis_is_drawn_over_the_measured_one(tab, server):
    with httpx.Client(base_url=f"{server.url}/api/v1", timeout=60) as client:
        measured = upload_measured_runup(client)
        diagnosis = finished_diagnosis(client, upload_steady(client)["id"])
    page = tab.page
    tab.goto(f"#/measurement/{measured['id']}")
    tab.wait_plot("plot-bode", "gd.data.length === 2 && gd.data[0].y.length > 0")
    assert page.input_value("#runup-diagnosis") == diagnosis["id"]
    page.click("#runup-simulate")
    page.wait_for_selector("#runup-job [role=progressbar]")
    page.wait_for_function("() => document.querySelector('#runup-job [role=progressbar]')?.dataset.status "
                           "=== 'succeeded'", timeout=300_000)
    # two records: amplitude and phase traces of each on the Bode, one trace of each on the polar
    bode = tab.wait_plot("plot-bode", "gd.data.length === 4 && gd.data.every(t => t.y.length > 0)")
    names = [t["name"] for t in bode["traces"]]
    assert names[0] == "run-up of the test rig amplitude" and names[2].startswith("simulated: run-up of")
    # 25 LP revolutions in vectors of 5 (the field's default at this speed ratio)
    assert all(t["finite"] >= 3 for t in bode["traces"]), bode["traces"]
    polar = tab.wait_plot("plot-polar", "gd.data.length === 2 && gd.data.every(t => t.r.length > 0)")
    assert polar["traces"][1]["name"].startswith("simulated: run-up of")
    tab.shot("measurement-runup-overlay")

"""What the Chromium tests share: Debian's browser, its start flags (no network of its own on
this closed machine), where the screenshots go, and the live dashboard of the result views
(a ``dualrotor serve`` with a real worker, a tab that collects the page's errors and reads
what Plotly drew, short simulations submitted through the API)."""

from __future__ import annotations

import os
from pathlib import Path

import httpx
import pytest

from deployments import ROOT, ApiServer, embedded_env, wait_until

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--no-first-run", "--disable-sync"]
ARTIFACTS = ROOT / "tests" / "artifacts"

needs_chromium = pytest.mark.skipif(not os.access(CHROMIUM, os.X_OK),
                                    reason=f"{CHROMIUM} is missing (apt-get install chromium; .ci/run does)")
#: a short run: long enough for spectra and orbits, short enough for a browser test
SHORT = {"simulation.duration": 0.4, "simulation.discard": 0.1}


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def server(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("dashboard")), with_worker=True).wait_ready()
    yield api
    api.stop_checked(forbidden=("internal error",))


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is in the dev extra")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        yield b
        b.close()


class Page:
    """A browser tab with helpers; collects JavaScript errors (a test fails on any)."""

    def __init__(self, browser, base: str):
        self.context = browser.new_context(viewport={"width": 1400, "height": 1000}, accept_downloads=True)
        self.page = self.context.new_page()
        self.page.set_default_timeout(30_000)
        self.base = base
        self.errors: list[str] = []
        # everything the page loads comes from the server itself (plotly.js too: no CDN)
        self.page.on("request", lambda r: r.url.startswith((base, "data:", "blob:"))
                     or self.errors.append(f"outside request: {r.url}"))
        self.page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))
        # the browser logs every non-2xx answer as a console error; the API's 401/404/422 are expected
        self.page.on("console", lambda m: m.type == "error" and "Failed to load resource" not in m.text
                     and self.errors.append(f"console: {m.text}"))

    def goto(self, hash_path: str) -> None:
        if self.page.url.startswith(self.base):
            self.page.evaluate("h => { location.hash = h; }", hash_path)
        else:
            self.page.goto(f"{self.base}/{hash_path}")

    def plot(self, plot_id: str) -> dict:
        """What Plotly holds for a plot: traces (type, name, len x/y/z) and axis titles."""
        return self.page.evaluate("""id => {
            const gd = document.getElementById(id);
            if (!gd || !gd.data) return null;
            const title = (ax) => ax && ax.title ? ax.title.text : null;
            const L = gd.layout || {};
            return {traces: gd.data.map(t => ({type: t.type || 'scatter', name: t.name || '',
                        nx: t.x ? t.x.length : 0, ny: t.y ? t.y.length : 0, nz: t.z ? t.z.length : 0,
                        finite: (t.y || []).filter(v => typeof v === 'number' && isFinite(v)).length,
                        text: Array.isArray(t.text) ? t.text : null})),
                    x: title(L.xaxis), y: title(L.yaxis),
                    scene: L.scene ? [title(L.scene.xaxis), title(L.scene.yaxis), title(L.scene.zaxis)] : null,
                    drawn: !!gd._fullLayout};
        }""", plot_id)

    def wait_plot(self, plot_id: str, condition: str, timeout: float = 60_000) -> dict:
        """Wait until the JS ``condition`` (on ``gd``, the plot div) holds; return plot()."""
        self.page.wait_for_function(f"""() => {{
            const gd = document.getElementById({plot_id!r});
            try {{ return !!(gd && gd.data && gd._fullLayout && ({condition})); }} catch (e) {{ return false; }}
        }}""", timeout=timeout)
        return self.plot(plot_id)

    def shot(self, name: str) -> Path:
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        path = ARTIFACTS / f"dashboard-{name}.png"
        self.page.evaluate("() => window.scrollTo(0, 0)")   # else the sticky header lands mid-page
        self.page.wait_for_timeout(400)       # let Plotly finish its transitions
        self.page.screenshot(path=str(path), full_page=True)
        return path

    def close(self) -> None:
        self.context.close()


@pytest.fixture
def tab(browser, server):
    t = Page(browser, server.url)
    yield t
    t.close()
    assert not t.errors, t.errors


def submit(server, preset: str, overrides: dict | None = None) -> str:
    """Submit a short simulation through the API (a scenario computed before returns its job)."""
    r = httpx.post(f"{server.url}/api/v1/simulations", json={"preset": preset, "overrides": {**SHORT, **(overrides or {})}},
                   timeout=30)
    assert r.status_code in (200, 202), r.text
    return r.json()["id"]


def wait_succeeded(server, job_id: str, timeout: float = 180) -> None:
    def done():
        job = httpx.get(f"{server.url}/api/v1/simulations/{job_id}", timeout=10).json()
        assert job["status"] != "failed", job["error"]
        return job["status"] == "succeeded"

    wait_until(done, timeout, 0.3, what=f"simulation {job_id}")

"""Health that cannot be used against the service: the route answers
from a background check (never waiting on a Celery broadcast), so a flood of health calls
leaves other requests' latency alone; without a token, when tokens are set, it tells the
status only.  Real API and worker processes on both deployments."""

from __future__ import annotations

import statistics
import threading
import time

import httpx

from deployments import ApiServer, Worker, wait_until

TOKEN = "tok-health-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def test_health_calls_are_cached_brief_without_a_token_and_do_not_slow_the_api(service_env, tmp_path):
    api = ApiServer(service_env, DUALROTOR_API_TOKENS=TOKEN).wait_ready()
    worker = Worker(service_env, "h").wait_ready()
    try:
        full = wait_until(lambda: (h := httpx.get(f"{api.url}/api/v1/health", headers=AUTH, timeout=10).json())
                          ["workers"]["status"] == "ok" and h, 30, what="the monitor to see the worker")
        assert full["workers"]["count"] == 1 and full["workers"]["names"] and full["checked_s_ago"] < 10
        brief = httpx.get(f"{api.url}/api/v1/health", timeout=10).json()
        assert brief == {"status": full["status"], "auth": True}
        wrong = httpx.get(f"{api.url}/api/v1/health", headers={"Authorization": "Bearer nope"}, timeout=10).json()
        assert set(wrong) == {"status", "auth"}

        def presets_ms(n: int) -> list[float]:
            out = []
            with httpx.Client(headers=AUTH, timeout=10) as client:
                for _ in range(n):
                    t0 = time.perf_counter()
                    assert client.get(f"{api.url}/api/v1/presets").status_code == 200
                    out.append(1000 * (time.perf_counter() - t0))
            return out

        quiet = statistics.median(presets_ms(20))
        health_ms: list[float] = []

        def flood() -> None:
            with httpx.Client(timeout=10) as client:
                for _ in range(120):
                    t0 = time.perf_counter()
                    client.get(f"{api.url}/api/v1/health")
                    health_ms.append(1000 * (time.perf_counter() - t0))

        floods = [threading.Thread(target=flood) for _ in range(2)]
        for t in floods:
            t.start()
        loaded = statistics.median(presets_ms(20))
        for t in floods:
            t.join()
        # before: each health call waited ~1 s for a Celery ping and presets went 35 -> 972 ms;
        # bounds generous for a shared 2-core machine running the test's own flood
        assert statistics.median(health_ms) < 100, statistics.median(health_ms)
        assert loaded < max(10 * quiet, 150), (quiet, loaded)
    finally:
        worker.stop()
        api.stop_checked()

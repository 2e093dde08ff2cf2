"""Memory on the largest accepted result (issue 18, finding 1), on a real API and worker of
each deployment (embedded; Redis + PostgreSQL), read from /proc: the worker's pool process peaks under 1 GB, one
``GET .../channels`` of every channel takes the API under 300 MB above its warmed idle, four
concurrent ``GET .../spectrum`` under 600 MB.

To keep the test short the record is half the largest accepted one: the same sample rate
(the one at which ``DUALROTOR_MAX_DURATION`` x rate x arrays = ``DUALROTOR_MAX_RESULT_VALUES``)
over half the longest duration, through the same code paths, against half of each bound
(for the worker: half of 1 GB minus its idle memory).  The memory of an answer is a fixed
part c >= 0 plus a part proportional to the samples, so c + v N / 2 < B / 2 gives
c + v N < B - c <= B at the full record.  Measured here (load average ~12, half the record,
111 s): worker peak 395 MB over 182 MB idle, channels +49 MB, four spectra +140 MB (at a
quarter: 290 MB, +53 MB, +121 MB: most of an answer's memory is the fixed part); ``bench/memory.py`` measures the full record (worker
peak 505 MB, channels +69 MB, four spectra +148 MB).
"""

from __future__ import annotations

import concurrent.futures

import httpx

from deployments import ApiServer, Worker, memory_bytes, pool_children, reset_peak_memory, wait_until
from app.schemas import CHANNELS
from services.settings import Settings
from services.submission import RESULT_ARRAYS

MB = 2**20
FRACTION = 2          # the record is 1/FRACTION of the largest accepted one
SPECTRA = ["LP_turbine_disc.x", "LP_turbine_disc.y", "HP_turbine_disc.x", "HP_turbine_disc.y"]


def finished(client: httpx.Client, job_id: str) -> dict:
    body = wait_until(lambda: (b := client.get(f"/simulations/{job_id}").json())["status"] in ("succeeded", "failed")
                      and b, 600, interval=0.5, what=f"job {job_id}")
    assert body["status"] == "succeeded", body
    return body


def test_memory_of_the_largest_accepted_result_stays_within_the_bounds(service_env):
    settings = Settings()
    rate = int(settings.max_result_values / RESULT_ARRAYS / settings.max_duration)
    duration = settings.max_duration / FRACTION
    senv = service_env
    worker = Worker(senv, "memory").wait_ready()
    api = ApiServer(senv).wait_ready()
    client = httpx.Client(base_url=f"{api.url}/api/v1", timeout=300)
    try:
        pool = wait_until(lambda: pool_children(worker.pid), 60, what="the pool process")[0]
        # idle means warm: a small run read through every answer first (imports, kernels, caches)
        warm = client.post("/simulations", json={"preset": "loose_rub", "overrides": {
            "simulation.duration": 0.1, "simulation.discard": 0.0}}).json()["id"]
        finished(client, warm)
        for answer in ("channels", "spectrum", "full-spectrum", "orbit"):
            assert client.get(f"/simulations/{warm}/{answer}").status_code == 200, answer
        worker_idle = memory_bytes(pool, "VmRSS")

        r = client.post("/simulations", json={"preset": "loose_rub", "overrides": {
            "simulation.duration": duration, "simulation.discard": 0.0, "simulation.sample_rate": rate}})
        assert r.status_code == 202, r.text
        job_id = r.json()["id"]
        finished(client, job_id)
        assert pool_children(worker.pid) == [pool]            # the same pool process ran it
        n = client.get(f"/simulations/{job_id}/channels", params={"names": "rub_L.force", "max_points": 10})
        samples = n.json()["n_samples"]
        assert abs(samples * RESULT_ARRAYS * FRACTION - settings.max_result_values) < 0.01 * settings.max_result_values
        worker_peak = memory_bytes(pool, "VmHWM")
        print(f"\nworker pool process: idle {worker_idle / MB:.0f} MB, peak {worker_peak / MB:.0f} MB")
        assert worker_peak - worker_idle < (1024 * MB - worker_idle) / FRACTION

        api_idle = memory_bytes(api.pid, "VmRSS")
        reset_peak_memory(api.pid)
        r = client.get(f"/simulations/{job_id}/channels", params={"max_points": settings.max_channel_points})
        # every probe and rub channel (the speed and keyphasor channels are read for its keyphasor marks)
        assert r.status_code == 200 and len(r.json()["channels"]) == len(CHANNELS)
        one = memory_bytes(api.pid, "VmHWM") - api_idle

        reset_peak_memory(api.pid)
        with concurrent.futures.ThreadPoolExecutor(len(SPECTRA)) as threads:
            answers = list(threads.map(lambda name: client.get(f"/simulations/{job_id}/spectrum",
                                                               params={"channel": name}), SPECTRA))
        assert all(a.status_code == 200 for a in answers), [a.text[:200] for a in answers]
        four = memory_bytes(api.pid, "VmHWM") - api_idle
        print(f"API: idle {api_idle / MB:.0f} MB; all channels +{one / MB:.0f} MB, "
              f"four spectra +{four / MB:.0f} MB ({samples:,} samples)")
        assert one < 300 * MB / FRACTION
        assert four < 600 * MB / FRACTION
    finally:
        client.close()
        api.stop_checked()
        worker.stop()

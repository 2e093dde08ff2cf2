"""The streamed CSV download reads each stored array once per request
(``app.common.ChannelSpans``), however many blocks it writes, and writes the same file as a
writer given the whole arrays.  In process, on an SQLite store and a directory artifact store."""

from __future__ import annotations

from collections import Counter

import numpy as np

from app import common
from services import ingest
from services.artifacts import DirectoryArtifacts
from services.results import save_result
from services.store import RUNNING, Job, Store, new_id, now
from sim_core.resampling import RateChange
from sim_core.result import SimulationResult

RATE = 8000.0
SPEEDS = {"omega_L": 314.0, "omega_H": 400.0}


class CountingArtifacts(DirectoryArtifacts):
    """A directory artifact store that counts the reads of each array."""

    def __init__(self, root):
        super().__init__(root)
        self.reads: Counter[str] = Counter()

    def get(self, result_id: str, channel: str) -> bytes:
        self.reads[channel] += 1
        return super().get(result_id, channel)


def test_a_csv_download_decodes_each_array_once(tmp_path, monkeypatch):
    store = Store(f"sqlite:///{tmp_path / 'store.sqlite'}")
    store.create_schema()
    artifacts = CountingArtifacts(tmp_path / "artifacts")
    monkeypatch.setattr(common, "get_artifacts", lambda: artifacts)
    t = 0.5 + np.arange(20_000) / RATE
    channels = {"LP_turbine_disc.x": 1e-5 * np.sin(2 * np.pi * 50.0 * t),
                "LP_turbine_disc.y": 1e-5 * np.cos(2 * np.pi * 50.0 * t)}
    scenario = {"name": "sine", "operating": SPEEDS,
                "simulation": {"sample_rate": RATE, "discard": 0.5, "duration": 3.0}}
    job = Job(id=new_id(), scenario_hash=new_id(), name="sine", scenario=scenario, status=RUNNING, queue="batch",
              task_id="task", heartbeat_at=now())
    with store.session() as s:
        s.add(job)
    assert save_result(store, artifacts, job, "task", SimulationResult(t=t, channels=channels, scenario=scenario,
                                                                        info={}), {}, {}, 0.1)
    artifacts.reads.clear()
    change = RateChange.between(RATE, 2000.0)
    names = list(channels)

    spans = common.ChannelSpans(store, job, store.get_result(job.id, with_arrays=False), names)
    streamed = list(ingest.result_csv(spans, t.size, RATE, names, SPEEDS, change, block_rows=1000))
    assert len(streamed) > 5                     # five blocks of 1,000 rows at least, plus the header
    assert artifacts.reads == {"t": 1, "LP_turbine_disc.x": 1, "LP_turbine_disc.y": 1}

    def whole(name: str, a: int, b: int) -> np.ndarray:
        return (t if name == "t" else channels[name])[a:b]

    expected = "".join(ingest.result_csv(whole, t.size, RATE, names, SPEEDS, change, block_rows=1000))
    assert "".join(streamed) == expected
    store.engine.dispose()

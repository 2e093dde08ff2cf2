"""The artifact store (a directory, and S3 through a real S3-protocol server on loopback), the
storage policies, reading one channel, the schema 2 -> 3 migration on SQLite and PostgreSQL,
retention (deleting with the arrays) and the embedded broker dropping delivered messages."""

from __future__ import annotations

import numpy as np
import pytest
from deployments import add_calibration_diagnosis
from services.artifacts import DirectoryArtifacts, S3Artifacts, decode_array, encode_array
from services.results import ArraysNotStored, kept_arrays, read_result, save_result, storage_errors
from services.retention import InUse, delete_simulation, delete_study, delete_sweep, store_stats
from services.store import QUEUED, RUNNING, SCHEMA_VERSION, SUCCEEDED, Job, Meta, Result, Store, new_id, now
from sim_core.result import SimulationResult
from sqlalchemy import select, text, update

RATE = 8000.0
LINE_HZ = 50.0      # a line well below the Nyquist rate of every decimation below


@pytest.fixture
def s3(s3_server, monkeypatch):
    import boto3

    for key, value in {"AWS_ACCESS_KEY_ID": "test", "AWS_SECRET_ACCESS_KEY": "test",
                       "AWS_DEFAULT_REGION": "us-east-1"}.items():
        monkeypatch.setenv(key, value)
    bucket = f"b{new_id()[:20]}"
    boto3.client("s3", endpoint_url=s3_server).create_bucket(Bucket=bucket)
    return S3Artifacts(f"s3://{bucket}/results", endpoint_url=s3_server)


@pytest.fixture(params=["directory", "s3"])
def artifacts(request, tmp_path):
    if request.param == "directory":
        return DirectoryArtifacts(tmp_path / "artifacts")
    return request.getfixturevalue("s3")


def sine_result(seconds: float = 1.0) -> SimulationResult:
    t = 0.5 + np.arange(int(seconds * RATE)) / RATE
    channels = {"LP_turbine_disc.x": 1e-5 * np.sin(2 * np.pi * LINE_HZ * t),
                "LP_turbine_disc.y": 1e-5 * np.cos(2 * np.pi * LINE_HZ * t),
                "rub_L.contacts": (np.arange(t.size) % 7 == 0).astype(float)}
    scenario = {"name": "sine", "operating": {"omega_L": 2 * np.pi * LINE_HZ, "omega_H": 400.0},
                "simulation": {"sample_rate": RATE, "discard": 0.5, "duration": 0.5 + seconds}}
    return SimulationResult(t=t, channels=channels, scenario=scenario, info={"steps": 10})


def add_job(store: Store, status: str = RUNNING, storage=None, scenario=None) -> Job:
    job = Job(id=new_id(), scenario_hash=new_id(), name="t", scenario=scenario or sine_result(0.01).scenario,
              status=status, queue="batch", task_id="task", storage=storage, heartbeat_at=now())
    with store.session() as s:
        s.add(job)
    return job


def stored(store, artifacts, storage=None) -> tuple[Job, Result, SimulationResult]:
    job, result = add_job(store, storage=storage), sine_result()
    assert save_result(store, artifacts, job, "task", result, {"f": 1.0}, {"s": 2.0}, 0.1)
    return job, store.get_result(job.id, with_arrays=False), result


# ------------------------------------------------------------------ the artifact store
def test_artifact_store_interface(artifacts):
    data = encode_array(np.linspace(0.0, 1.0, 1000))
    assert not artifacts.exists("r1", "t")
    with pytest.raises(KeyError):
        artifacts.get("r1", "t")
    with pytest.raises(KeyError):
        artifacts.size("r1", "t")
    artifacts.put("r1", "t", data)
    artifacts.put("r1", "LP_turbine_disc.x", b"x" * 10)
    assert artifacts.exists("r1", "t") and artifacts.size("r1", "t") == len(data)
    np.testing.assert_array_equal(decode_array(artifacts.get("r1", "t")), np.linspace(0.0, 1.0, 1000))
    assert artifacts.usage() == (2, len(data) + 10)
    artifacts.delete("r1", "t")
    artifacts.delete("r1", "t")            # deleting what is gone is no error
    assert not artifacts.exists("r1", "t") and artifacts.usage() == (1, 10)
    with pytest.raises(ValueError):
        artifacts.put("../etc", "t", b"")


def test_a_bad_s3_url_is_named():
    from services.artifacts import ArtifactError

    with pytest.raises(ArtifactError, match="DUALROTOR_ARTIFACTS_URL"):
        S3Artifacts("s3://")


# ------------------------------------------------------------------ storage policies
def test_full_storage_reads_one_channel_exactly_and_a_window(store, artifacts):
    job, row, result = stored(store, artifacts)
    assert row.npz == b"" and row.artifacts["storage"] == {"policy": "full"}
    assert row.size_bytes == sum(row.artifacts["bytes"].values()) == artifacts.usage()[1]
    back = read_result(store, artifacts, job, row, ["LP_turbine_disc.x"])
    assert list(back.channels) == ["LP_turbine_disc.x"] and back.sample_rate == RATE
    np.testing.assert_array_equal(back.t, result.t)
    np.testing.assert_array_equal(back.channels["LP_turbine_disc.x"], result.channels["LP_turbine_disc.x"])
    part = read_result(store, artifacts, job, row, ["LP_turbine_disc.y"], window=(0.6, 0.7))
    # 0.6 .. 0.7 s inclusive at 8 kHz: 801 samples (float rounding may drop an end sample)
    assert 799 <= part.t.size <= 801 and part.t[0] >= 0.6 and part.t[-1] <= 0.7
    with pytest.raises(KeyError):
        read_result(store, artifacts, job, row, ["HP_turbine_disc.x"])


def test_decimated_storage_keeps_the_line_at_the_lower_rate_in_the_window(store, artifacts):
    storage = {"policy": "decimated", "sample_rate": 1000.0, "window": [0.7, 1.3]}
    job, row, result = stored(store, artifacts, storage)
    back = read_result(store, artifacts, job, row)
    assert back.sample_rate == 1000.0 and row.artifacts["sample_rate"] == 1000.0
    assert back.t[0] >= 0.7 and back.t[-1] <= 1.3 and abs(back.t.size - 600) <= 1
    # the anti-aliasing filter passes a line far below the new Nyquist rate (500 Hz) unchanged:
    # within 1 % of its amplitude away from the ends (the FIR's edge transient is outside)
    inner = (back.t > 0.8) & (back.t < 1.2)
    expected = 1e-5 * np.sin(2 * np.pi * LINE_HZ * back.t[inner])
    np.testing.assert_allclose(back.channels["LP_turbine_disc.x"][inner], expected, atol=1e-7)
    # contact counts are counts: taken every 8th sample, never filtered into fractions
    assert set(np.unique(back.channels["rub_L.contacts"])) <= {0.0, 1.0}


def test_decimated_speed_and_keyphasor_channels_keep_every_turn():
    """A speed is taken at the kept instants (exact), a keyphasor pulse moves to the first
    kept sample at or after it (a filtered or picked pulse would shrink or vanish)."""
    result = sine_result(0.1)
    speed = 200.0 + 1000.0 * (result.t - 0.5)
    events = np.arange(0.5, 0.6, 2 * np.pi / 250.0)
    result.channels.update(speed_L=speed, keyphasor_L=np.zeros(result.t.size))
    result.channels["keyphasor_L"][np.searchsorted(result.t, events)] = 1.0
    rate, kept = kept_arrays(result, {"policy": "decimated", "sample_rate": 1000.0})
    np.testing.assert_array_equal(kept["speed_L"], speed[::8])
    pulses = np.flatnonzero(kept["keyphasor_L"])
    inside = result.t[result.channels["keyphasor_L"] > 0]
    inside = inside[inside <= kept["t"][-1]]
    assert pulses.size == inside.size and set(np.unique(kept["keyphasor_L"])) == {0.0, 1.0}
    np.testing.assert_array_equal(kept["t"][pulses], kept["t"][np.searchsorted(kept["t"], inside)])


def test_decimation_factor_is_whole(store):
    rate, kept = kept_arrays(sine_result(0.1), {"policy": "decimated", "sample_rate": 3000.0})
    assert rate == RATE / 2 and kept["t"].size == 400


def test_fingerprint_storage_keeps_no_arrays(store, artifacts):
    job, row, _ = stored(store, artifacts, {"policy": "fingerprint"})
    assert artifacts.usage() == (0, 0) and row.size_bytes == 0 and row.fingerprint == {"f": 1.0}
    with pytest.raises(ArraysNotStored, match="storage=fingerprint"):
        read_result(store, artifacts, job, row, ["LP_turbine_disc.x"])


def test_storage_options_are_checked_against_the_run():
    simulation = {"sample_rate": 1000.0, "discard": 0.5, "duration": 2.0}
    errors = dict(storage_errors({"policy": "decimated", "sample_rate": 2000.0, "window": [0.1, 1.0]}, simulation))
    assert "simulation.sample_rate" in errors["storage.sample_rate"]
    assert "[0.5, 2.0]" in errors["storage.window"]
    assert storage_errors({"policy": "decimated", "sample_rate": 500.0, "window": [0.5, 2.0]}, simulation) == []
    assert storage_errors({"policy": "fingerprint"}, simulation) == []


# ------------------------------------------------------------------ migration
def test_schema_2_database_gains_the_columns_and_its_results_stay_readable(store, tmp_path):
    """A database as schema version 2 left it (no artifact columns, arrays as NPZ in the row)."""
    result = sine_result(0.1)
    job = add_job(store, SUCCEEDED)
    npz = result.to_npz_bytes(compressed=False)
    with store.engine.begin() as conn:
        conn.execute(Result.__table__.insert().values(job_id=job.id, npz=npz, fingerprint={}, summary={},
                                                      size_bytes=len(npz), created_at=now(), artifacts=None))
        for table, column in Store.ADDED_COLUMNS:
            conn.execute(text(f"ALTER TABLE {table} DROP COLUMN {column}"))
        conn.execute(update(Meta).where(Meta.key == "schema_version").values(value="2"))
    store.create_schema()
    with store.session() as s:
        assert s.scalar(select(Meta.value).where(Meta.key == "schema_version")) == str(SCHEMA_VERSION) == "3"
    job = store.get_job(job.id)
    row = store.get_result(job.id, with_arrays=False)
    assert job.storage is None and row.artifacts is None
    back = read_result(store, DirectoryArtifacts(tmp_path / "none"), job, row, ["LP_turbine_disc.x"])
    np.testing.assert_array_equal(back.channels["LP_turbine_disc.x"], result.channels["LP_turbine_disc.x"])
    store.create_schema()       # idempotent: a second start adds nothing


# ------------------------------------------------------------------ retention
def _point(store, sweep_id, index, job_id):
    from services.store import SweepPoint

    with store.session() as s:
        s.add(SweepPoint(sweep_id=sweep_id, index=index, values=[index], job_id=job_id))


def test_deleting_a_sweep_deletes_the_jobs_only_it_holds_with_their_arrays(store, tmp_path):
    artifacts = DirectoryArtifacts(tmp_path / "artifacts")
    only, shared = stored(store, artifacts)[0], stored(store, artifacts)[0]
    running = add_job(store, RUNNING)
    one = store.add_sweep("one", {}, [{"path": "a", "values": [0, 1, 2]}], "batch")
    other = store.add_sweep("other", {}, [{"path": "a", "values": [0]}], "batch")
    for i, job in enumerate((only, shared, running)):
        _point(store, one.id, i, job.id)
    _point(store, other.id, 0, shared.id)
    with pytest.raises(InUse, match=f"sweep {one.id}"):
        delete_simulation(store, artifacts, only.id)
    assert delete_sweep(store, artifacts, one.id) == 1
    assert store.get_sweep(one.id) is None and store.get_job(only.id) is None
    assert store.get_job(shared.id) is not None and store.get_job(running.id).status == RUNNING
    assert artifacts.usage()[0] == len(store.get_result(shared.id, with_arrays=False).artifacts["bytes"])
    assert delete_sweep(store, artifacts, one.id) is None
    assert delete_sweep(store, artifacts, other.id) == 1 and artifacts.usage() == (0, 0)
    with pytest.raises(InUse, match="running"):
        delete_simulation(store, artifacts, running.id)


def test_deleting_a_study_deletes_its_sweeps_and_jobs(store, tmp_path):
    artifacts = DirectoryArtifacts(tmp_path / "artifacts")
    study = store.add_study("s", {"items": []}, 2)
    direct, swept = stored(store, artifacts)[0], stored(store, artifacts)[0]
    store.add_study_jobs(study.id, [(0, direct.id)])
    sweep = store.add_sweep("s #1", {}, [{"path": "a", "values": [0]}], "batch", study_id=study.id, study_index=1)
    _point(store, sweep.id, 0, swept.id)
    with pytest.raises(InUse, match="delete the study"):
        delete_sweep(store, artifacts, sweep.id)
    stats = store_stats(store, artifacts)
    assert stats["database"]["tables"]["jobs"]["rows"] == 2 and stats["artifacts"]["objects"] == 8
    assert stats["results_by_storage"]["full"]["results"] == 2
    assert delete_study(store, artifacts, study.id) == 2
    assert store.get_study(study.id) is None and store.get_sweep(sweep.id) is None
    assert store_stats(store, artifacts)["database"]["tables"]["jobs"]["rows"] == 0
    assert artifacts.usage() == (0, 0)
    queued = add_job(store, QUEUED)
    assert delete_simulation(store, artifacts, queued.id) == 1 and delete_simulation(store, artifacts, queued.id) is None


def test_a_diagnosis_calibration_run_is_kept(store, tmp_path):
    """Deleting it names the diagnosis; a sweep holding it as a point leaves it in place."""
    artifacts = DirectoryArtifacts(tmp_path / "artifacts")
    calibration, other = stored(store, artifacts)[0], stored(store, artifacts)[0]
    diagnosis = add_calibration_diagnosis(store, calibration.id)
    with pytest.raises(InUse, match=f"simulation {calibration.id} is a calibration run of diagnosis {diagnosis.id}"):
        delete_simulation(store, artifacts, calibration.id)
    sweep = store.add_sweep("s", {}, [{"path": "a", "values": [0, 1]}], "batch")
    _point(store, sweep.id, 0, calibration.id)
    _point(store, sweep.id, 1, other.id)
    assert delete_sweep(store, artifacts, sweep.id) == 1
    assert store.get_job(other.id) is None and store.get_job(calibration.id) is not None
    assert store.get_result(calibration.id, with_arrays=False) is not None
    assert artifacts.usage()[0] == len(store.get_result(calibration.id, with_arrays=False).artifacts["bytes"])


# ------------------------------------------------------------------ the embedded broker
def test_embedded_broker_deletes_delivered_messages(tmp_path):
    import sqlite3

    from kombu import Connection

    url = f"sqlite:///{tmp_path / 'broker.sqlite'}"
    with Connection(url, transport="services.embedded_broker:Transport") as conn:
        queue = conn.SimpleQueue("q")
        for i in range(5):
            queue.put({"n": i})
        got = [queue.get(timeout=5) for _ in range(5)]
        for message in got:
            message.ack()
        assert [m.payload["n"] for m in got] == list(range(5))
        queue.close()
    rows = sqlite3.connect(tmp_path / "broker.sqlite").execute("SELECT COUNT(*) FROM kombu_message").fetchone()[0]
    assert rows == 0


def test_result_values_limit_names_its_setting_and_the_field():
    from services.settings import Settings
    from services.submission import RESULT_ARRAYS, limit_errors
    from sim_core.presets import preset_dict
    from sim_core.scenario import parse_scenario

    settings = Settings(max_result_values=33 * 100_000)
    data = preset_dict("paper")
    data["simulation"].update(duration=1.1, discard=0.1, sample_rate=100_001.0)
    [(path, message)] = limit_errors(parse_scenario(data), settings)
    assert path == "scenario.simulation.sample_rate" and "DUALROTOR_MAX_RESULT_VALUES" in message
    assert f"x {RESULT_ARRAYS} arrays" in message and RESULT_ARRAYS == 33   # t, 26 stations, 4 rub, 4 speed and keyphasor
    data["simulation"]["sample_rate"] = 100_000.0
    assert limit_errors(parse_scenario(data), settings) == []

"""The services layer on its own (an SQLite store in a temporary folder, no broker): reads of a
diagnosis never send or write, the recovery loop re-sends a stalled one, the stored ranking is
what a read returns, and the one scenario builder is strict."""

from __future__ import annotations

import datetime as dt

import pytest
from sqlalchemy import update

from services import diagnosis as service_diagnosis
from services import dispatch
from services.store import Diagnosis, Store, now
from sim_core import diagnosis as dg
from sim_core.presets import build_scenario, preset_dict
from sim_core.scenario import ScenarioError, parse_scenario, parse_set_options


@pytest.fixture
def store(tmp_path):
    st = Store(f"sqlite:///{tmp_path / 'store.sqlite'}")
    st.create_schema()
    yield st
    st.engine.dispose()


@pytest.fixture
def sent(monkeypatch):
    """The messages the services send (name, id, queue), instead of a broker."""
    messages: list[tuple[str, str, str]] = []
    monkeypatch.setattr(dispatch, "send", lambda name, arg, queue, *a, **k: messages.append((name, arg, queue)))
    return messages


def add_diagnosis(store: Store, state: dict, minutes_ago: float) -> Diagnosis:
    m = store.add_measurement("rig", b"", {}, 200.0, 240.0, 5000.0, 4096, ["HP_turbine_disc.x"], {})
    d = store.add_diagnosis(m.id, {"grid": dg.parse_grid(None), "simulation": {}}, state)
    with store.session() as s:
        s.execute(update(Diagnosis).where(Diagnosis.id == d.id)
                  .values(updated_at=now() - dt.timedelta(minutes=minutes_ago)))
    return store.get_diagnosis(d.id)


CALIBRATING = {"stage": "calibrating", "calibration": [{"e_L": 1e-5, "e_H": 1e-5, "job_id": "gone"}],
               "n_hypotheses": 3}


def test_reading_a_stalled_diagnosis_neither_sends_nor_writes(store, sent):
    d = add_diagnosis(store, CALIBRATING, minutes_ago=10)
    state = service_diagnosis.diagnosis_state(store, d)
    after = store.get_diagnosis(d.id)
    assert state["stage"] == "calibrating" and state["ranking"] is None
    assert sent == [] and (after.version, after.updated_at) == (d.version, d.updated_at)


def test_the_recovery_loop_sends_a_stalled_diagnosis_once(store, sent):
    stalled = add_diagnosis(store, CALIBRATING, minutes_ago=10)
    add_diagnosis(store, CALIBRATING, minutes_ago=0)                         # moving: left alone
    add_diagnosis(store, dict(CALIBRATING, stage="failed"), minutes_ago=10)  # final: left alone
    assert service_diagnosis.stale_diagnoses(store) == 1
    assert sent == [("diagnose", stalled.id, dispatch.BATCH)]
    assert service_diagnosis.stale_diagnoses(store) == 0                    # its heartbeat was written


def test_a_read_returns_the_stored_ranking_without_ranking_again(store, sent, monkeypatch):
    ranking = {"n_finished": 2, "ranking": [{"label": "healthy", "job_id": None}], "best": None}
    library = {"study_status": "running", "status": "running", "progress": 0.5, "ranking": ranking,
               "failed_hypotheses": []}
    d = add_diagnosis(store, dict(CALIBRATING, stage="library", library=library), minutes_ago=0)
    monkeypatch.setattr(dg, "rank", lambda *a, **k: pytest.fail("a read ranked the hypotheses"))
    state = service_diagnosis.diagnosis_state(store, d)
    assert (state["status"], state["progress"], state["ranking"]) == ("running", 0.5, ranking)


def test_the_scenario_builder_is_strict_everywhere():
    data = preset_dict("paper")
    with pytest.raises(ScenarioError, match="operating.omega_L"):
        parse_scenario(data, {"operating.omega_L": "250"})
    with pytest.raises(ScenarioError, match="operating.omega_L"):
        build_scenario(preset="paper", overrides={"operating.omega_L": "250"})
    # an integer is a number; the CLI's text is typed before building
    assert parse_scenario(data, {"operating.omega_L": 250}).operating.omega_L == 250.0
    assert build_scenario(preset="paper", overrides=parse_set_options(["operating.omega_L=250"])).operating.omega_L \
        == 250.0
    with pytest.raises(ScenarioError, match="faults.rub.enabled"):
        parse_scenario(data, {"faults.rub.enabled": 1})

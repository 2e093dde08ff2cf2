"""The API's recovery loop through a broker outage (tests/test_services/test_self_healing.py runs
the whole deployment through one)."""

from __future__ import annotations

import logging
import socket
import threading

from app import main
from services.recovery import recover
from services.settings import Settings
from services.store import Store


def test_the_recovery_loop_meets_a_broker_outage_with_one_line_and_goes_on(tmp_path, monkeypatch, caplog):
    """A Redis nobody listens on (a closed port): each round logs one warning naming the outage,
    no traceback (an outage is not a defect), and the loop keeps its rounds."""
    with socket.socket() as s:                  # a port that was free a moment ago: nothing listens
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    settings = Settings(REDIS_URL=f"redis://127.0.0.1:{port}/0", data_dir=tmp_path, recovery_interval=0.05)
    store = Store(f"sqlite:///{tmp_path / 'store.sqlite'}")
    store.create_schema()
    monkeypatch.setattr(main, "get_store", lambda: store)
    stop = threading.Event()
    rounds = []

    def round_(*args, **kwargs):
        rounds.append(1)
        if len(rounds) == 3:
            stop.set()
        return recover(*args, **kwargs)

    monkeypatch.setattr(main, "recover", round_)
    with caplog.at_level(logging.WARNING, logger=main.__name__):
        main._recovery_loop(settings, stop)
    outages = [r for r in caplog.records if "met an outage" in r.getMessage()]
    assert len(rounds) == 3 and len(outages) == 3, caplog.text
    assert all(r.exc_info is None and "ConnectionError" in r.getMessage() for r in outages)
    store.engine.dispose()

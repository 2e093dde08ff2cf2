"""The embedded broker: kombu's SQLAlchemy transport on an SQLite file in the data directory.

Used when ``REDIS_URL`` is not set, so ``dualrotor serve`` needs no server.  kombu hands every
transport option to ``create_engine``; this subclass keeps the engine's own options apart
(a busy timeout for the file lock) and polls every 0.1 s instead of 1 s, so a queued task
starts without a noticeable wait.  The poll is the price of needing no server: a worker
process waits half a poll on average for its next task (``bench/sweep.py --embedded``: about
60 ms per task, against 12 ms with Redis), and polling faster costs an idle worker more
(measured: 3 % of a core at 0.1 s, 11 % at 0.02 s).  Messages a killed worker had taken are re-sent from the
store by ``services.recovery.recover`` (this transport has no visibility timeout).
"""

from __future__ import annotations

from kombu.transport import sqlalchemy as kombu_sqla
from sqlalchemy import create_engine

POLLING_INTERVAL_S = 0.1


class Channel(kombu_sqla.Channel):
    def _engine_from_config(self):
        return create_engine(self.connection.client.hostname, connect_args={"timeout": 30})


class Transport(kombu_sqla.Transport):
    Channel = Channel
    polling_interval = POLLING_INTERVAL_S

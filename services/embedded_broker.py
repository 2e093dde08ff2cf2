"""The embedded broker: kombu's SQLAlchemy transport on an SQLite file in the data directory.

Used when ``REDIS_URL`` is not set, so ``dualrotor serve`` needs no server.  kombu hands every
transport option to ``create_engine``; this subclass keeps the engine's own options apart
(a busy timeout for the file lock) and polls every 0.1 s instead of 1 s, so a queued task
starts without a noticeable wait.  The poll is the price of needing no server: a worker
process waits half a poll on average for its next task (``bench/sweep.py --embedded``: about
60 ms per task, against 12 ms with Redis), and polling faster costs an idle worker more
(measured: 3 % of a core at 0.1 s, 11 % at 0.02 s).  Messages a killed worker had taken are re-sent from the
store by ``services.recovery.recover`` (this transport has no visibility timeout), so a
delivered message is deleted, not kept invisible as kombu does: the broker file holds only
the messages waiting, instead of growing by one row per task for good.
"""

from __future__ import annotations

from queue import Empty

from kombu.transport import sqlalchemy as kombu_sqla
from kombu.utils.encoding import bytes_to_str
from kombu.utils.json import loads
from sqlalchemy import create_engine, delete, text

POLLING_INTERVAL_S = 0.1


class Channel(kombu_sqla.Channel):
    #: whether this channel removed the delivered rows an older transport left
    _swept = False

    def _engine_from_config(self):
        return create_engine(self.connection.client.hostname, connect_args={"timeout": 30})

    def _get(self, queue):
        """The oldest waiting message of ``queue``, deleted as it is taken."""
        obj = self._get_or_create(queue)
        self.session.execute(text("BEGIN IMMEDIATE TRANSACTION"))   # one taker at a time
        try:
            if not self._swept:     # rows kombu kept delivered (invisible) before this transport
                self.session.execute(delete(self.message_cls).where(self.message_cls.visible.is_(False)))
                self._swept = True
            msg = (self.session.query(self.message_cls).filter(self.message_cls.queue_id == obj.id)
                   .order_by(self.message_cls.sent_at, self.message_cls.id).limit(1).first())
            if msg is None:
                raise Empty()
            payload = msg.payload
            self.session.delete(msg)
            return loads(bytes_to_str(payload))
        finally:
            self.session.commit()


class Transport(kombu_sqla.Transport):
    Channel = Channel
    polling_interval = POLLING_INTERVAL_S

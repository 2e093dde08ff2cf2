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

A wiped broker file (deleted or replaced while the service runs) is followed and detected.
Followed: every channel checks the file's identity (device, inode) before it uses its session,
and opens the new file when it changed; pooled connections would otherwise go on using the
old, unlinked file, so a process started later (a restarted worker) would never see what the
running ones send.  Detected: the file holds a marker row (:func:`mark_broker_file`, the same
idea as the Redis marker key in :mod:`services.recovery`); a new file lacks it, and recovery
then sends every queued job again.
"""

from __future__ import annotations

import os
import sqlite3
from queue import Empty

from kombu.transport import sqlalchemy as kombu_sqla
from kombu.utils.encoding import bytes_to_str
from kombu.utils.json import loads
from sqlalchemy import create_engine, delete, text
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import sessionmaker

POLLING_INTERVAL_S = 0.1
#: the table of the marker row whose absence tells that the broker file was wiped
MARKER_TABLE = "dualrotor_broker_marker"
#: (device, inode) of the file each cached engine (kombu keeps one per URL) was opened on
_ENGINE_FILES: dict[str, tuple[int, int] | None] = {}


def file_identity(path: str) -> tuple[int, int] | None:
    """(device, inode) of the file at ``path``; None when there is none."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    return st.st_dev, st.st_ino


def mark_broker_file(path: str) -> bool:
    """Set the marker row in the broker file; True when it was missing (a new or wiped file:
    its queue is gone).  Reads only, unless the marker must be written."""
    conn = sqlite3.connect(path, timeout=10)
    try:
        with conn:
            if conn.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?",
                            (MARKER_TABLE,)).fetchone():
                if conn.execute(f"SELECT 1 FROM {MARKER_TABLE}").fetchone():
                    return False
            conn.execute(f"CREATE TABLE IF NOT EXISTS {MARKER_TABLE} (id INTEGER PRIMARY KEY)")
            return conn.execute(f"INSERT OR IGNORE INTO {MARKER_TABLE} VALUES (1)").rowcount == 1
    finally:
        conn.close()


class Channel(kombu_sqla.Channel):
    #: whether this channel removed the delivered rows an older transport left
    _swept = False
    #: identity of the file this channel's session was opened on
    _session_file: tuple[int, int] | None = None

    def __init__(self, connection, **kwargs):
        # Kept, not read from ``self.connection`` at each use: kombu's retry of a failed queue
        # declaration closes this channel (``connection`` becomes None), and the publish that
        # declared it then goes on with it.
        self._url = connection.client.hostname
        super().__init__(connection, **kwargs)

    @property
    def _path(self) -> str:
        return self._url.removeprefix("sqlite:///")

    def _engine_from_config(self):
        return create_engine(self._url, connect_args={"timeout": 30})

    def _open(self):
        """kombu's cached engine, opened again when the broker file was deleted or replaced."""
        url = self._url
        with kombu_sqla._MUTEX:
            cached = self._engines.get(url)
            if cached is not None and _ENGINE_FILES.get(url) != file_identity(self._path):
                del self._engines[url]
                cached[0].dispose()
            if url not in self._engines:
                engine = self._engine_from_config()
                kombu_sqla.metadata.create_all(engine)      # creates the file and kombu's tables
                self._engines[url] = engine, sessionmaker(bind=engine)
                _ENGINE_FILES[url] = file_identity(self._path)
            return self._engines[url]

    @property
    def session(self):
        self._open()
        current = _ENGINE_FILES.get(self._url)
        if self._session is not None and self._session_file != current:
            self._session.close()           # bound to the old file's engine
            self._session = None
        if self._session is None:
            self._session = self._open()[1]()
            self._session_file = current
        return self._session

    def _get_or_create(self, queue):
        """kombu's, also when another process inserts the same queue row at the same moment
        (the API and a worker starting on a new broker file): kombu catches only
        OperationalError, and the worker died of the UNIQUE constraint at start."""
        try:
            return super()._get_or_create(queue)
        except IntegrityError:
            self.session.rollback()
            return self.session.query(self.queue_cls).filter(self.queue_cls.name == queue).one()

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

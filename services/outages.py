"""The errors of a store or broker outage: they pass, so whoever meets one tries again later
(a task with exponential backoff, the recovery loop at its next round) instead of recording
a defect."""

from __future__ import annotations

from kombu.exceptions import OperationalError as BrokerError
from redis.exceptions import ConnectionError as RedisConnectionError
from sqlalchemy.exc import DBAPIError, OperationalError

TRANSIENT = (OperationalError, DBAPIError, BrokerError, RedisConnectionError, ConnectionError)

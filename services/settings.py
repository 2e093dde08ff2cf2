"""Service settings, read from the environment once (pydantic-settings).

Every variable the service reads is here, with its default and unit.  With nothing set the
service runs on one machine with nothing installed: an SQLite store and an SQLite broker
(kombu's SQLAlchemy transport) in ``DUALROTOR_DATA_DIR``.  Set ``REDIS_URL`` to use Redis as
the broker and ``DATABASE_URL`` (any SQLAlchemy URL, e.g. PostgreSQL) for the store; several
machines then share one broker and one database.
"""

from __future__ import annotations

import functools
import os
import pathlib

from pydantic import AliasChoices, Field, ValidationError, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict


def _default_data_dir() -> pathlib.Path:
    base = os.environ.get("XDG_DATA_HOME") or os.path.expanduser("~/.local/share")
    return pathlib.Path(base) / "dualrotor"


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="DUALROTOR_", extra="ignore", populate_by_name=True)

    redis_url: str | None = Field(None, validation_alias=AliasChoices("REDIS_URL", "DUALROTOR_REDIS_URL"),
                                  description="Redis broker URL; unset = embedded SQLite broker")
    database_url: str | None = Field(None, validation_alias=AliasChoices("DATABASE_URL", "DUALROTOR_DATABASE_URL"),
                                     description="SQLAlchemy URL of the store; unset = SQLite in the data dir")
    data_dir: pathlib.Path = Field(default_factory=_default_data_dir,
                                   description="embedded database, embedded broker, numba cache")
    concurrency: int = Field(max(1, os.cpu_count() or 1), ge=1, le=256,
                             description="worker processes started by `serve` / `worker`")
    task_time_limit: float = Field(3600.0, gt=0, description="hard time limit of one task [s]")
    task_soft_time_limit: float = Field(3300.0, gt=0, description="soft time limit of one task [s]")
    visibility_timeout: float = Field(7200.0, gt=0,
                                      description="Redis redelivers an unacknowledged task after this [s]")
    # a lost worker's job shows `running` for at most stale_after + recovery_interval = 5 s; a
    # live job beats 8 times in stale_after (tests/test_worker/test_work_bounds.py runs long
    # jobs at these values and checks that none is taken for dead)
    stale_after: float = Field(4.0, gt=0,
                               description="a running job without a heartbeat for this long is re-queued "
                               "(a live run writes one every DUALROTOR_PROGRESS_INTERVAL) [s]")
    recovery_interval: float = Field(1.0, gt=0, description="how often the API looks for stale jobs [s]")
    requeue_after: float = Field(60.0, gt=0,
                                 description="a job queued this long while no job runs is sent again "
                                 "(its message was lost) [s]")
    progress_interval: float = Field(0.5, gt=0, le=2.0, description="progress written at most this often [s]")
    # request limits (the API names the limit in its 422)
    max_duration: float = Field(30.0, gt=0, description="longest simulated time per scenario [s]")
    max_samples: int = Field(2_000_000, gt=0, description="most samples kept per channel [-]")
    max_result_values: int = Field(20_000_000, gt=0, description="most values of one result, samples per channel x "
                                   "arrays (t and every channel); bounds the worker's memory and what a result can store "
                                   "[-]")
    max_steps: int = Field(10_000_000, gt=0, description="most integration steps of one simulation, "
                           "duration / step (~4 min of one core) [-]")
    max_sweep_points: int = Field(2000, gt=0, description="most points in one sweep [-]")
    max_study_items: int = Field(1000, gt=0, description="most scenarios and sweep points in one study [-]")
    max_body_bytes: int = Field(1_000_000, gt=0, description="largest request body [bytes]")
    max_channel_points: int = Field(20_000, ge=10, description="most points per channel in one API answer "
                                    "(time series, spectra, orbits) [-]")
    max_array_answers: int = Field(2, ge=1, le=64, description="answers computed from stored arrays at once per "
                                   "API process (channels, spectra, orbits, downloads); more wait their turn, so "
                                   "the API's memory is bounded by this times one answer's [-]")
    max_compare_ids: int = Field(50, ge=2, description="most results compared side by side [-]")
    max_linear_elements: int = Field(100, ge=2, description="most shaft elements (LP + HP) of a synchronous "
                                     "modal or Campbell analysis [-]")
    max_campbell_speeds: int = Field(200, ge=2, description="most speed points of a synchronous Campbell "
                                     "diagram [-]")
    artifacts_url: str | None = Field(None, description="where result arrays go: s3://bucket/prefix of an "
                                      "S3-compatible store (extra `s3`); unset = the folder artifacts/ in the data dir")
    s3_endpoint_url: str | None = Field(None, description="endpoint of the S3-compatible store (MinIO: "
                                        "http://minio:9000); unset = AWS. Credentials: AWS_ACCESS_KEY_ID, "
                                        "AWS_SECRET_ACCESS_KEY")
    api_tokens: str = Field("", description="comma-separated bearer tokens; empty = no auth")
    cors_origins: str = Field("", description="comma-separated origins allowed by CORS; empty = CORS off")

    @model_validator(mode="after")
    def _limits_in_order(self) -> "Settings":
        if self.task_soft_time_limit >= self.task_time_limit:
            raise ValueError("DUALROTOR_TASK_SOFT_TIME_LIMIT must be below DUALROTOR_TASK_TIME_LIMIT")
        if self.stale_after <= 3 * self.progress_interval:
            raise ValueError("DUALROTOR_STALE_AFTER must exceed 3 x DUALROTOR_PROGRESS_INTERVAL "
                             "(else live jobs are taken for dead ones)")
        if self.visibility_timeout <= self.task_time_limit:
            raise ValueError("DUALROTOR_VISIBILITY_TIMEOUT must exceed DUALROTOR_TASK_TIME_LIMIT "
                             "(else Redis redelivers running jobs)")
        return self

    @property
    def store_url(self) -> str:
        return self.database_url or f"sqlite:///{self.data_dir / 'dualrotor.sqlite'}"

    @property
    def broker_url(self) -> str:
        return self.redis_url or f"sqlite:///{self.data_dir / 'broker.sqlite'}"

    @property
    def artifacts_location(self) -> str:
        return self.artifacts_url or str(self.data_dir / "artifacts")

    @property
    def tokens(self) -> list[str]:
        return [t.strip() for t in self.api_tokens.split(",") if t.strip()]

    @property
    def embedded(self) -> bool:
        return self.redis_url is None


class SettingsError(RuntimeError):
    """The environment holds a setting that cannot be used (one line for the user)."""


@functools.lru_cache(maxsize=1)
def get_settings() -> Settings:
    try:
        return Settings()
    except ValidationError as exc:
        first = exc.errors()[0]
        message = first["msg"].removeprefix("Value error, ")
        if first["loc"]:
            field = str(first["loc"][0])
            env = field.upper() if field.upper() in ("REDIS_URL", "DATABASE_URL") else f"DUALROTOR_{field.upper()}"
            message = f"{env}={first.get('input')!r}: {message}"
        raise SettingsError(message) from None

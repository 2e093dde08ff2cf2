"""``/simulations``: submit one scenario, follow its job, read and download its result."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter, Body, Query, Request, Response
from fastapi.responses import StreamingResponse

from services.store import FINAL
from services.submission import submit_simulation
from sim_core.signatures import FINGERPRINT_KEYS

from .. import examples as ex
from ..common import (API, Limit, Offset, StatusFilter, StoreDep, channel_points, job_or_404, job_out, jsonable,
                      load_result, result_or_409, scenario_from, settings_of)
from ..errors import validation_error
from ..schemas import (CHANNEL_LIST_PATTERN, CHANNELS, Channel, ChannelsOut, FullSpectrumOut, JobDetail, JobId,
                       JobList, OrbitOut, ResultOut, SimulationRequest, SpectrumOut, Station, SubmittedJob)
from .answers import (SERIES_POINTS, SPECTRUM_POINTS, FilterQuery, MaxFrequency, MaxPoints, Window, WindowQuery,
                      channels_answer, full_spectrum_answer, orbit_answer, spectrum_answer)
from .responses import NOT_FOUND, NOT_READY

router = APIRouter(prefix="/simulations", tags=["simulations"])

RESULT_ERRORS = {**NOT_FOUND, **NOT_READY}
STATION = "LP_turbine_disc"


@router.post("", status_code=202, response_model=SubmittedJob, summary="Submit a simulation",
             responses={202: ex.answer(ex.SUBMITTED, "Job created (or found unfinished)"),
                        200: ex.answer({**ex.JOB_DETAIL, "cached": True}, "This scenario is already computed")})
def submit(st: StoreDep, request: Request, response: Response,
           body: Annotated[SimulationRequest, Body(openapi_examples=ex.SIMULATION_REQUEST)]) -> dict:
    """Queue the simulation of a scenario (given in full, or as a preset plus dotted-path
    overrides).  The same scenario is computed once: asking again returns its job with
    `cached: true` (status 200 once it is finished, 202 while it is not).  The answer's
    `Location` is the job's URL; poll it until `status` is `succeeded` or `failed`."""

    scenario = scenario_from(body, settings_of(request))
    job, created = submit_simulation(st, scenario, body.queue)
    response.headers["Location"] = f"{API}/simulations/{job.id}"
    if not created and job.status in FINAL:
        response.status_code = 200
    return {**job_out(job, detail=True), "cached": not created}


@router.get("", response_model=JobList, summary="List simulations", responses={200: ex.answer(ex.JOB_LIST)})
def list_simulations(st: StoreDep, status: StatusFilter = None, limit: Limit = 50, offset: Offset = 0) -> dict:
    """Jobs, newest first, a page at a time."""
    jobs, total = st.list_jobs(status, limit, offset)
    return {"items": [job_out(j) for j in jobs], "total": total, "limit": limit, "offset": offset}


@router.get("/{job_id}", response_model=JobDetail, summary="A simulation's job",
            responses={200: ex.answer(ex.JOB_DETAIL), **NOT_FOUND})
def get_simulation(st: StoreDep, job_id: JobId) -> dict:
    """Status (`queued`, `running`, `succeeded`, `failed`), progress, timings, worker, error
    and the validated scenario."""
    return job_out(job_or_404(st, job_id), detail=True)


@router.get("/{job_id}/result", response_model=ResultOut, summary="Summary and fingerprint",
            responses={200: ex.answer(ex.RESULT), **RESULT_ERRORS})
def get_result(st: StoreDep, job_id: JobId) -> dict:
    """Peak and RMS of every channel, rub facts, run facts, and the fingerprint: every
    signature with its unit and meaning."""
    job, row = result_or_409(st, job_id, with_arrays=False)
    fingerprint = {key: {"value": row.fingerprint.get(key), "unit": unit, "description": description}
                   for key, (unit, description) in FINGERPRINT_KEYS.items()}
    return jsonable({"id": job.id, "status": job.status, "size_bytes": row.size_bytes, "summary": row.summary,
                     "fingerprint": fingerprint})


def _channel_names(names: str | None) -> list[str]:
    """The channels asked for (exactly CHANNEL_LIST_PATTERN, with a readable refusal)."""
    if names is None:
        return list(CHANNELS)
    wanted = names.split(",")
    unknown = [repr(n) for n in wanted if n not in CHANNELS]
    if unknown:
        raise validation_error([(("query", "names"), f"unknown channel(s) {', '.join(unknown)}; "
                                 f"known: {', '.join(CHANNELS)}", "value_error")])
    return list(dict.fromkeys(wanted))


@router.get("/{job_id}/channels", response_model=ChannelsOut, summary="Time series",
            responses={200: ex.answer(ex.CHANNELS), **RESULT_ERRORS})
def get_channels(st: StoreDep, request: Request, job_id: JobId,
                 names: Annotated[str | None, Query(
                     max_length=2000, json_schema_extra={"pattern": CHANNEL_LIST_PATTERN},
                     description="comma-separated channel names (default: all)",
                     examples=["LP_turbine_disc.x,rub_H.force"])] = None,
                 max_points: MaxPoints = None) -> dict:
    """Channels over time.  Longer series are shrunk to `max_points` by min/max per bucket,
    so that every peak survives; `t` is shared by all channels returned."""
    channels = _channel_names(names)
    max_points = channel_points(max_points, settings_of(request), SERIES_POINTS)
    _, row = result_or_409(st, job_id)
    return channels_answer(job_id, load_result(row, channels), max_points)


@router.get("/{job_id}/spectrum", response_model=SpectrumOut, summary="Amplitude spectrum with labelled peaks",
            responses={200: ex.answer(ex.SPECTRUM), **RESULT_ERRORS})
def get_spectrum(st: StoreDep, request: Request, job_id: JobId,
                 channel: Annotated[Channel, Query(description="channel name")] = "LP_turbine_disc.x",
                 window: WindowQuery = "hann", max_frequency_hz: MaxFrequency = None,
                 max_points: MaxPoints = None) -> dict:
    """Single-sided peak-amplitude spectrum of one channel; its peaks are labelled with the
    speed combinations (`1X_L`, `X_H-X_L`, ...) and bearing lines they match."""
    max_points = channel_points(max_points, settings_of(request), SPECTRUM_POINTS)
    _, row = result_or_409(st, job_id)
    return spectrum_answer(job_id, load_result(row, [channel]), channel, window, max_frequency_hz, max_points)


@router.get("/{job_id}/full-spectrum", response_model=FullSpectrumOut, summary="Full (two-sided) spectrum",
            responses={200: ex.answer(ex.FULL_SPECTRUM), **RESULT_ERRORS})
def get_full_spectrum(st: StoreDep, request: Request, job_id: JobId,
                      station: Annotated[Station, Query(description="station of the orbit x + i y")] = STATION,
                      window: Annotated[Window, Query()] = "hann", max_frequency_hz: MaxFrequency = None,
                      max_points: MaxPoints = None) -> dict:
    """Spectrum of `x + i y` of one station: positive frequencies whirl forward, negative
    backward; `forward_share`/`backward_share` split the non-DC energy."""
    max_points = channel_points(max_points, settings_of(request), SPECTRUM_POINTS)
    _, row = result_or_409(st, job_id)
    result = load_result(row, [f"{station}.x", f"{station}.y"])
    return full_spectrum_answer(job_id, result, station, window, max_frequency_hz, max_points)


@router.get("/{job_id}/orbit", response_model=OrbitOut, summary="Orbit of a station",
            responses={200: ex.answer(ex.ORBIT), **RESULT_ERRORS})
def get_orbit(st: StoreDep, request: Request, job_id: JobId,
              station: Annotated[Station, Query(description="station")] = STATION,
              filter: FilterQuery = "raw", max_points: MaxPoints = None) -> dict:
    """The (x, y) orbit of a station, raw or filtered to one rotor's 1X, with its shape:
    semi-axes, inclination, whirl direction.  The latest `max_points` samples are returned."""
    max_points = channel_points(max_points, settings_of(request), SERIES_POINTS)
    _, row = result_or_409(st, job_id)
    return orbit_answer(job_id, load_result(row, [f"{station}.x", f"{station}.y"]), station, filter, max_points)


def _csv_rows(t: np.ndarray, columns: list[np.ndarray], names: list[str], chunk: int = 5000):
    yield ",".join(["t", *names]) + "\n"
    table = np.column_stack([t, *columns])
    for start in range(0, table.shape[0], chunk):
        yield "".join(",".join(map(repr, row)) + "\n" for row in table[start:start + chunk].tolist())


@router.get("/{job_id}/download", summary="Download the whole result", response_class=Response,
            responses={200: {"description": "NPZ (numpy) or CSV file of t and every channel",
                             "content": {"application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
                                         "text/csv": {"schema": {"type": "string"},
                                                      "example": "t,LP_compressor_disc.x,...\n0.3,1.2e-05,...\n"}}},
                       **RESULT_ERRORS})
def download(st: StoreDep, job_id: JobId,
             format: Annotated[Literal["npz", "csv"], Query(description="file format")] = "npz") -> Response:
    """`npz`: the stored file (`t`, every channel, `scenario` and `info` as JSON strings;
    `SimulationResult.from_npz` reads it).  `csv`: a header `t,<channels>` then one row per
    sample, exact floats, SI units (channel units: `.x`/`.y` m, `.force` N, `.contacts` -)."""
    _, row = result_or_409(st, job_id)
    if format == "npz":
        return Response(row.npz, media_type="application/octet-stream",
                        headers={"Content-Disposition": f'attachment; filename="dualrotor-{job_id}.npz"'})
    result = load_result(row)
    names = list(result.channels)
    return StreamingResponse(_csv_rows(result.t, [result.channels[n] for n in names], names),
                             media_type="text/csv; charset=utf-8",
                             headers={"Content-Disposition": f'attachment; filename="dualrotor-{job_id}.csv"'})

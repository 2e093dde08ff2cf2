"""``/simulations``: submit one scenario, follow its job, read and download its result."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter, Body, Query, Request, Response
from fastapi.responses import StreamingResponse

from services import dispatch, ingest
from services.results import arrays_stored, stored_names
from services.retention import delete_simulation
from services.store import FINAL
from services.submission import submit_simulation
from sim_core.resampling import RateChange
from sim_core.scenario import parse_scenario
from sim_core.signatures import FINGERPRINT_KEYS
from sim_core.speed_profile import scenario_profiles

from .. import examples as ex
from ..common import (API, DELETE_RESPONSES, ArraySlot, Limit, Offset, StatusFilter, StoreDep, channel_points,
                      ChannelSpans, deleted, job_links, job_or_404, job_out, jsonable, load_result, result_or_409,
                      scenario_from, settings_of, storage_of)
from ..errors import validation_error
from ..schemas import (CHANNEL_LIST_PATTERN, CHANNELS, Channel, ChannelsOut, FullSpectrumOut, JobDetail, JobId,
                       JobList, OrbitOut, RecomputeRequest, ResultOut, SimulationRequest, SpectrumOut, Station,
                       SubmittedJob)
from ..schemas_runup import BodeOut, CascadeOut, CenterlineOut
from .answers import (CASCADE_WINDOWS, SERIES_POINTS, SPECTRUM_POINTS, CascadeAxis, FilterQuery, MaxFrequency,
                      MaxPoints, MaxWindows, OrderQuery, RevolutionsQuery, RotorQuery, Window, WindowQuery,
                      NO_GRAVITY, WindowSeconds, bode_answer, cascade_answer, cascade_points, centerline_answer,
                      channels_answer, full_spectrum_answer, keyphasor_names, orbit_answer, spectrum_answer)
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
    job, created = submit_simulation(st, scenario, body.queue, storage_of(body.storage, [scenario]))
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
    job, row = result_or_409(st, job_id)
    ensemble = (row.summary or {}).get("ensemble_fingerprint") or {}
    fingerprint = {key: {"value": row.fingerprint.get(key), "unit": unit, "description": description,
                         "spread": ensemble.get(key)}
                   for key, (unit, description) in FINGERPRINT_KEYS.items()}
    kept = {"policy": "full"} if row.artifacts is None else \
        {**row.artifacts["storage"], "kept_sample_rate": row.artifacts["sample_rate"]}
    return jsonable({"id": job.id, "status": job.status, "size_bytes": row.size_bytes, "summary": row.summary,
                     "fingerprint": fingerprint, "storage": {**kept, "arrays": arrays_stored(row)}})


def _channel_names(names: str | None, param: str = "names") -> list[str]:
    """The channels asked for (exactly CHANNEL_LIST_PATTERN, with a readable refusal)."""
    if names is None:
        return list(CHANNELS)
    wanted = names.split(",")
    unknown = [repr(n) for n in wanted if n not in CHANNELS]
    if unknown:
        raise validation_error([(("query", param), f"unknown channel(s) {', '.join(unknown)}; "
                                 f"known: {', '.join(CHANNELS)}", "value_error")])
    return list(dict.fromkeys(wanted))


@router.get("/{job_id}/channels", response_model=ChannelsOut, dependencies=[ArraySlot], summary="Time series",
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
    job, row = result_or_409(st, job_id)
    return channels_answer(job_id, _with_keyphasor(st, job, row, channels), max_points, channels)


@router.get("/{job_id}/spectrum", response_model=SpectrumOut, dependencies=[ArraySlot], summary="Amplitude spectrum with labelled peaks",
            responses={200: ex.answer(ex.SPECTRUM), **RESULT_ERRORS})
def get_spectrum(st: StoreDep, request: Request, job_id: JobId,
                 channel: Annotated[Channel, Query(description="channel name")] = "LP_turbine_disc.x",
                 window: WindowQuery = "hann", max_frequency_hz: MaxFrequency = None,
                 max_points: MaxPoints = None) -> dict:
    """Single-sided peak-amplitude spectrum of one channel; its peaks are labelled with the
    speed combinations (`1X_L`, `X_H-X_L`, ...) and bearing lines they match."""
    max_points = channel_points(max_points, settings_of(request), SPECTRUM_POINTS)
    job, row = result_or_409(st, job_id)
    return spectrum_answer(job_id, load_result(st, job, row, [channel]), channel, window, max_frequency_hz, max_points)


@router.get("/{job_id}/full-spectrum", response_model=FullSpectrumOut, dependencies=[ArraySlot], summary="Full (two-sided) spectrum",
            responses={200: ex.answer(ex.FULL_SPECTRUM), **RESULT_ERRORS})
def get_full_spectrum(st: StoreDep, request: Request, job_id: JobId,
                      station: Annotated[Station, Query(description="station of the orbit x + i y")] = STATION,
                      window: Annotated[Window, Query()] = "hann", max_frequency_hz: MaxFrequency = None,
                      max_points: MaxPoints = None) -> dict:
    """Spectrum of `x + i y` of one station: positive frequencies whirl forward, negative
    backward; `forward_share`/`backward_share` split the non-DC energy."""
    max_points = channel_points(max_points, settings_of(request), SPECTRUM_POINTS)
    job, row = result_or_409(st, job_id)
    result = load_result(st, job, row, [f"{station}.x", f"{station}.y"])
    return full_spectrum_answer(job_id, result, station, window, max_frequency_hz, max_points)


@router.get("/{job_id}/orbit", response_model=OrbitOut, dependencies=[ArraySlot], summary="Orbit of a station",
            responses={200: ex.answer(ex.ORBIT), **RESULT_ERRORS})
def get_orbit(st: StoreDep, request: Request, job_id: JobId,
              station: Annotated[Station, Query(description="station")] = STATION,
              filter: FilterQuery = "raw", max_points: MaxPoints = None) -> dict:
    """The (x, y) orbit of a station, raw or filtered to one rotor's 1X, with its shape:
    semi-axes, inclination, whirl direction.  The latest `max_points` samples are returned,
    with the keyphasor events of each rotor among them and the orbit at each (the dots)."""
    max_points = channel_points(max_points, settings_of(request), SERIES_POINTS)
    job, row = result_or_409(st, job_id)
    result = _with_keyphasor(st, job, row, [f"{station}.x", f"{station}.y"])
    return orbit_answer(job_id, result, station, filter, max_points)


def _with_keyphasor(st, job, row, channels: list[str], rotors: tuple[str, ...] = ("LP", "HP")):
    """The result with ``channels`` and the speed and keyphasor channels of ``rotors`` it keeps."""
    extra = [n for n in keyphasor_names(stored_names(row), rotors) if n not in channels]
    return load_result(st, job, row, [*channels, *extra])


@router.get("/{job_id}/bode", response_model=BodeOut, dependencies=[ArraySlot], summary="Bode data: an order's "
            "amplitude and phase against speed", responses={200: ex.answer(ex.BODE), **RESULT_ERRORS})
def get_bode(st: StoreDep, request: Request, job_id: JobId,
             channel: Annotated[Channel, Query(description="channel name")] = "LP_turbine_disc.x",
             rotor: RotorQuery = "LP", order: OrderQuery = 1.0, revolutions: RevolutionsQuery = None,
             max_points: MaxPoints = None) -> dict:
    """Per window of whole revolutions of the rotor: the order's amplitude (m peak, um and
    mils pk-pk) and phase lag (degrees, the keyphasor convention in `phase_convention`)
    against the window's mean speed (rad/s and rpm).  The rotor's keyphasor comes from its
    `speed_L`/`speed_H` channel (integrated; the `keyphasor_L`/`keyphasor_H` pulses fix its
    phase), else its keyphasor pulses, else the scenario's constant speed: `keyphasor.source`
    says which.  `/polar` answers the same payload."""
    return _bode(st, request, job_id, channel, rotor, order, revolutions, max_points, "bode")


@router.get("/{job_id}/polar", response_model=BodeOut, dependencies=[ArraySlot], summary="Polar data: the "
            "Bode vectors", responses={200: ex.answer({**ex.BODE, "plot": "polar"}), **RESULT_ERRORS})
def get_polar(st: StoreDep, request: Request, job_id: JobId,
              channel: Annotated[Channel, Query(description="channel name")] = "LP_turbine_disc.x",
              rotor: RotorQuery = "LP", order: OrderQuery = 1.0, revolutions: RevolutionsQuery = None,
              max_points: MaxPoints = None) -> dict:
    """The vectors of `/bode`, the same payload with `plot: polar`: plot `amplitude` at the
    angle `phase_lag_deg`, labelled by speed."""
    return _bode(st, request, job_id, channel, rotor, order, revolutions, max_points, "polar")


def _bode(st, request, job_id, channel, rotor, order, revolutions, max_points, plot) -> dict:
    max_points = channel_points(max_points, settings_of(request), SERIES_POINTS)
    job, row = result_or_409(st, job_id)
    result = _with_keyphasor(st, job, row, [channel], (rotor,))
    return bode_answer(job_id, result, channel, rotor, order, revolutions, max_points, plot)


@router.get("/{job_id}/cascade", response_model=CascadeOut, dependencies=[ArraySlot], summary="Cascade: spectra "
            "against speed", responses={200: ex.answer(ex.CASCADE), **RESULT_ERRORS})
def get_cascade(st: StoreDep, request: Request, job_id: JobId,
                channel: Annotated[Channel, Query(description="channel name")] = "LP_turbine_disc.x",
                rotor: RotorQuery = "LP", axis: CascadeAxis = "hz", window_s: WindowSeconds = None,
                window: WindowQuery = "hann", max_frequency_hz: MaxFrequency = None,
                max_windows: MaxWindows = CASCADE_WINDOWS, max_points: MaxPoints = None) -> dict:
    """Peak-amplitude spectra of successive windows of one channel, each with the rotor's
    mean speed over it (keyphasor as in `/bode`); bins in Hz or in orders of the rotor,
    at most `max_points` per row (peak hold, default 500), fewer when `max_windows` rows
    would exceed 10 x DUALROTOR_MAX_CHANNEL_POINTS values."""
    max_points = cascade_points(max_windows, max_points, settings_of(request))
    job, row = result_or_409(st, job_id)
    result = _with_keyphasor(st, job, row, [channel], (rotor,))
    return cascade_answer(job_id, result, rotor, axis, window_s, window, max_frequency_hz, max_windows, max_points,
                          channel=channel)


@router.get("/{job_id}/full-cascade", response_model=CascadeOut, dependencies=[ArraySlot], summary="Full cascade: "
            "forward and backward whirl against speed", responses={200: ex.answer(ex.FULL_CASCADE), **RESULT_ERRORS})
def get_full_cascade(st: StoreDep, request: Request, job_id: JobId,
                     station: Annotated[Station, Query(description="station of the orbit x + i y")] = STATION,
                     rotor: RotorQuery = "LP", axis: CascadeAxis = "hz", window_s: WindowSeconds = None,
                     window: WindowQuery = "hann", max_frequency_hz: MaxFrequency = None,
                     max_windows: MaxWindows = CASCADE_WINDOWS, max_points: MaxPoints = None) -> dict:
    """Full spectra of `x + i y` of successive windows (> 0 forward whirl, < 0 backward),
    with each window's forward and backward energy shares; options as `/cascade`."""
    max_points = cascade_points(max_windows, max_points, settings_of(request))
    job, row = result_or_409(st, job_id)
    result = _with_keyphasor(st, job, row, [f"{station}.x", f"{station}.y"], (rotor,))
    return cascade_answer(job_id, result, rotor, axis, window_s, window, max_frequency_hz, max_windows, max_points,
                          station=station)


@router.get("/{job_id}/centerline", response_model=CenterlineOut, dependencies=[ArraySlot], summary="Shaft "
            "centreline: mean position against speed", responses={200: ex.answer(ex.CENTERLINE), **RESULT_ERRORS})
def get_centerline(st: StoreDep, request: Request, job_id: JobId,
                   station: Annotated[Station, Query(description="station")] = STATION, rotor: RotorQuery = "LP",
                   revolutions: RevolutionsQuery = None, max_points: MaxPoints = None) -> dict:
    """Mean x and y of a station over each group of whole revolutions of the rotor (m, um,
    mils) against the group's mean speed (keyphasor as in `/bode`).  It moves with the
    static load: meaningful with gravity on (`structure.gravity.enabled`); `note` says so
    when it is off."""
    max_points = channel_points(max_points, settings_of(request), SERIES_POINTS)
    job, row = result_or_409(st, job_id)
    result = _with_keyphasor(st, job, row, [f"{station}.x", f"{station}.y"], (rotor,))
    gravity = bool(job.scenario["structure"]["gravity"]["enabled"])
    return centerline_answer(job_id, result, station, rotor, revolutions, max_points, gravity,
                             None if gravity else NO_GRAVITY)


#: the query options of a CSV download (an NPZ download is the stored file)
CSV_OPTIONS = ("channels", "sample_rate", "t_start", "t_end")


def _csv_columns(names: str | None) -> list[str]:
    if names is None:
        return list(ingest.PROBE_CHANNELS)
    return list(CHANNELS) if names == "all" else _channel_names(names, "channels")


def _rate_change(stored_rate: float, sample_rate: float | None, scenario: dict) -> RateChange:
    if sample_rate is None:
        # the fastest speed of the run sets the 2X line the default rate keeps
        fastest = {rotor: float(np.abs(p.w).max()) for rotor, p in scenario_profiles(scenario).items()}
        sample_rate = ingest.default_csv_rate(stored_rate, fastest["L"], fastest["H"])
    try:
        return RateChange.between(stored_rate, sample_rate)
    except ValueError as exc:
        raise validation_error([(("query", "sample_rate"), str(exc), "value_error")]) from None


def _window(t: np.ndarray, t_start: float | None, t_end: float | None) -> tuple[int, int]:
    """[start, stop) of the stored samples within t_start .. t_end (both included)."""
    start = 0 if t_start is None else int(np.searchsorted(t, t_start, side="left"))
    stop = t.size if t_end is None else int(np.searchsorted(t, t_end, side="right"))
    if stop - start < 2:
        param = "t_end" if t_end is not None and (t_start is None or t_end <= t_start) else "t_start"
        raise validation_error([(("query", param), f"the window {t_start if t_start is not None else t[0]:g} .. "
                                 f"{t_end if t_end is not None else t[-1]:g} s holds {max(stop - start, 0)} "
                                 f"samples; the result runs from {t[0]:g} to {t[-1]:g} s", "value_error")])
    return start, stop


TimeQuery = Annotated[float | None, Query(ge=0.0, le=1e6, allow_inf_nan=False,
                                          description="CSV: window on the result's time axis [s]")]


@router.get("/{job_id}/download", summary="Download a result (NPZ, or CSV with units)", response_class=Response,
            dependencies=[ArraySlot],
            responses={200: {"description": "NPZ (numpy) file of the stored result, or CSV of the chosen "
                                            "channels, rate and window (units in the header)",
                             "content": {"application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
                                         "text/csv": {"schema": {"type": "string"},
                                                      "example": "t [s],LP_turbine_disc.x [m],...,omega_L [rad/s],"
                                                                 "omega_H [rad/s]\n0.3,1.2e-05,...,200.0,240.0\n"}}},
                       **RESULT_ERRORS})
def download(st: StoreDep, request: Request, job_id: JobId,
             format: Annotated[Literal["npz", "csv"], Query(description="file format")] = "npz",
             channels: Annotated[str | None, Query(
                 max_length=2000, json_schema_extra={"pattern": f"^(?:all|{CHANNEL_LIST_PATTERN[1:-1]})$"},
                 description="CSV: comma-separated channel names, or `all` (default: the probe channels, "
                             + ", ".join(ingest.PROBE_CHANNELS) + ")",
                 examples=["LP_turbine_disc.x,LP_turbine_disc.y"])] = None,
             sample_rate: Annotated[float | None, Query(
                 gt=0.0, le=1e6, allow_inf_nan=False,
                 description="CSV: rate of the file, at most the stored rate, as p/q x the stored rate "
                             "(integers p <= q <= 1000); anti-alias filtered (default: the stored rate divided "
                             "by the largest integer keeping it >= 2000 Hz and >= 10 x the 2X line of the faster "
                             "shaft) [Hz]")] = None,
             t_start: TimeQuery = None, t_end: TimeQuery = None) -> Response:
    """`npz`: the stored file (`t`, every channel, `scenario` and `info` as JSON strings;
    `SimulationResult.from_npz` reads it); the CSV options are refused with it.

    `csv`: the measurement reader's format, so that `POST /api/v1/measurements` takes the file
    as it is.  A header of `name [unit]` cells (`t [s]`, `LP_turbine_disc.x [m]`,
    `rub_L.force [N]`, `rub_L.contacts [-]`), then the speeds `omega_L [rad/s]`,
    `omega_H [rad/s]` (constant, or a run-up's speed channels); one row per sample, floats written exactly.  The defaults (the probe
    channels at about 2 kHz) keep a default-length run (0.7 s kept) at about 0.32 MB, within
    the upload's DUALROTOR_MAX_BODY_BYTES (1 MB by default); for longer runs choose fewer
    channels, a lower rate or a window.  The reader refuses the rub channels (not probe
    channels): upload a file holding them with `channel_map` mapping them to null.  `sample_rate` below the stored rate is reached by a linear-phase FIR
    anti-alias filter (Kaiser window): flat within 1e-4 up to 0.8 x the new Nyquist frequency,
    at least 80 dB down from the new Nyquist frequency on; no delay; the record's ends are
    continued by odd reflection.  `t_start`/`t_end` keep the samples between them (on the
    result's time axis, which starts at `simulation.discard`).  The file is streamed in
    blocks of 65,536 rows."""
    job, row = result_or_409(st, job_id)
    if format == "npz":
        given = [name for name in CSV_OPTIONS if name in request.query_params]
        if given:
            raise validation_error([(("query", name), "applies to format=csv only (the NPZ download is the stored "
                                     "file)", "value_error") for name in given])
        return Response(load_result(st, job, row).to_npz_bytes(compressed=False), media_type="application/octet-stream",
                        headers={"Content-Disposition": f'attachment; filename="dualrotor-{job_id}.npz"'})
    columns = _csv_columns(channels)
    stored_rate = float(job.scenario["simulation"]["sample_rate"])
    change = _rate_change(stored_rate, sample_rate, job.scenario)
    operating = job.scenario["operating"]
    varying = operating.get("profile", {}).get("kind", "constant") != "constant"
    # a run-up's speeds are its speed channels; a constant run's (or an old result's) its scenario's
    speeds = ({"omega_L": "speed_L", "omega_H": "speed_H"} if varying
              else {"omega_L": operating["omega_L"], "omega_H": operating["omega_H"]})
    spans = ChannelSpans(st, job, row, columns + (list(speeds.values()) if varying else []))
    t = spans("t")
    start, stop = _window(t, t_start, t_end)
    text = ingest.result_csv(spans, t.size, stored_rate, columns, speeds, change, start, stop)
    return StreamingResponse(text, media_type="text/csv; charset=utf-8",
                             headers={"Content-Disposition": f'attachment; filename="dualrotor-{job_id}.csv"'})


@router.post("/{job_id}/arrays", status_code=202, summary="Recompute a result's arrays",
             responses={202: ex.answer({"id": ex.JOB_ID, "storage": {"policy": "full"}, "links": {}},
                                       "Recomputation queued"), **RESULT_ERRORS})
def recompute_arrays(st: StoreDep, job_id: JobId,
                     body: Annotated[RecomputeRequest | None, Body()] = None) -> dict:
    """Run a stored result's scenario again (runs are reproducible) and keep its arrays under
    `storage` (default `full`): for a result stored with `storage=fingerprint` (or decimated)
    whose arrays are wanted.  The channels answer once the batch job has stored them."""
    job, _ = result_or_409(st, job_id)
    storage = storage_of((body or RecomputeRequest()).storage, [parse_scenario(job.scenario)])
    st.set_job_storage(job_id, storage)
    dispatch.send("recompute_arrays", job_id, dispatch.BATCH)
    return {"id": job_id, "storage": storage, "links": job_links(job_id)}


@router.delete("/{job_id}", status_code=204, summary="Delete a simulation", response_class=Response,
               responses=DELETE_RESPONSES)
def delete(job_id: JobId) -> Response:
    """Delete a simulation with its result and stored arrays.  A sweep's or study's point is
    deleted with its sweep or study; a running one once it has finished; a diagnosis'
    calibration run stays with its diagnosis (409 naming it)."""
    return deleted("simulation", job_id, delete_simulation)

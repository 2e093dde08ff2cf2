"""``/measurements`` (upload measured vibration, read it like a result) and ``/diagnoses``
(rank fault hypotheses simulated at the measured operating point).

Uploads (``POST /measurements``), any of:

* ``multipart/form-data``: a ``file`` part (CSV or NPZ) and the options of
  :class:`~app.schemas_diagnosis.MeasurementOptions` as form fields (``units`` and
  ``channel_map`` as JSON objects);
* a raw body (``text/csv``, or ``application/octet-stream`` for NPZ) with the options as query
  parameters (``units``/``channel_map`` as JSON);
* ``application/json``: :class:`~app.schemas_diagnosis.MeasurementJson` (arrays, or the text of
  a CSV file).

The format and validation rules are those of :mod:`sim_core.measurement`; a refused upload is
a 422 whose ``loc`` names the field (``["body", "omega_L"]``) or the place in the file
(``["body", "file", "csv.row 1203"]``, ``["body", "file", "channels.LP_turbine_disc.x"]``), and
a size limit a 413.  Multipart is parsed here (stdlib only: no python-multipart dependency).
"""

from __future__ import annotations

import json
import math
from typing import Annotated, Any, Literal

import numpy as np
from fastapi import APIRouter, Body, Query, Request, Response
from pydantic import ValidationError

from services.store import Diagnosis, Measurement
from sim_core import measurement as ms
from sim_core.result import SimulationResult
from sim_core.scenario import ScenarioError
from sim_core.signatures import (FINGERPRINT_KEYS, SPECTRAL_CHANNELS, amplitude_spectrum, find_peaks_labelled,
                                 full_spectrum)

from ..common import API, Limit, channel_points, orbit_answer, Offset, StoreDep, jsonable, load_result, settings_of, utc
from ..errors import ApiError, not_found, validation_error
from ..resample import minmax, peak_hold
from ..schemas import ChannelsOut, FullSpectrumOut, OrbitOut, SpectrumOut
from ..schemas_diagnosis import (DiagnosisId, DiagnosisList, DiagnosisOut, DiagnosisRequest, MeasurementId,
                                 MeasurementJson, MeasurementList, MeasurementOptions, MeasurementOut)
from .responses import NOT_FOUND

router = APIRouter(tags=["diagnosis"])

OPTION_FIELDS = ("name", "omega_L", "omega_H", "units", "channel_map", "gaps", "offsets")
JSON_OPTIONS = ("units", "channel_map")
FLOAT_OPTIONS = ("omega_L", "omega_H")
UPLOAD = {413: {"description": "The upload exceeds a size limit (bytes, rows, columns)"},
          422: {"description": "The upload was refused: `loc` names the field or the place in the file"}}


# ------------------------------------------------------------------ upload parsing
def _multipart(body: bytes, content_type: str) -> dict[str, tuple[str | None, bytes]]:
    """name -> (filename, content) of a multipart/form-data body."""
    boundary = None
    for part in content_type.split(";")[1:]:
        key, _, value = part.strip().partition("=")
        if key.lower() == "boundary":
            boundary = value.strip().strip('"')
    if not boundary:
        raise validation_error([(("body",), "multipart body without a boundary", "value_error")])
    out: dict[str, tuple[str | None, bytes]] = {}
    delimiter = b"--" + boundary.encode()
    for chunk in body.split(delimiter)[1:]:
        if chunk.startswith(b"--"):
            break
        head, sep, content = chunk.removeprefix(b"\r\n").partition(b"\r\n\r\n")
        if not sep:
            raise validation_error([(("body",), "malformed multipart part (no header end)", "value_error")])
        content = content.removesuffix(b"\r\n")
        name = filename = None
        for line in head.decode("utf-8", "replace").split("\r\n"):
            key, _, value = line.partition(":")
            if key.strip().lower() != "content-disposition":
                continue
            for item in value.split(";")[1:]:
                k, _, v = item.strip().partition("=")
                if k.lower() == "name":
                    name = v.strip('"')
                elif k.lower() == "filename":
                    filename = v.strip('"')
        if name is None:
            raise validation_error([(("body",), "multipart part without a name", "value_error")])
        out[name] = (filename, content)
    return out


def _options(raw: dict[str, str], where: str) -> MeasurementOptions:
    """Form fields or query parameters (strings) as validated options."""
    unknown = sorted(set(raw) - set(OPTION_FIELDS))
    if unknown:
        raise validation_error([((where, k), f"unknown field (known: file, {', '.join(OPTION_FIELDS)})",
                                 "extra_forbidden") for k in unknown])
    values: dict[str, Any] = {}
    errors = []
    for key, text in raw.items():
        if key in JSON_OPTIONS:
            try:
                values[key] = json.loads(text)
            except json.JSONDecodeError:
                errors.append(((where, key), "must be a JSON object, e.g. {\"probe 1\": \"um\"}", "json_invalid"))
        elif key in FLOAT_OPTIONS:
            try:
                values[key] = float(text)
            except ValueError:
                errors.append(((where, key), f"'{text[:40]}' is not a number [rad/s]", "float_parsing"))
                continue
            if not math.isfinite(values[key]):
                errors.append(((where, key), "must be finite", "finite_number"))
        else:
            values[key] = text
    if errors:
        raise validation_error(errors)
    try:
        return MeasurementOptions.model_validate(values)
    except ValidationError as exc:
        raise validation_error([((where, *e["loc"]), e["msg"], e["type"]) for e in exc.errors()]) from None


def _loc(path: str, where: str) -> tuple[str | int, ...]:
    """Request location of a sim_core.measurement error path; ``where`` is ``body`` (form
    fields), ``query`` (raw upload) or ``json`` (arrays in a JSON body)."""
    head, _, rest = path.partition(".")
    if where == "json":
        if path in ("channels.t", "t") or path.startswith("t["):
            return ("body", "t")
        return ("body", head, rest) if rest else ("body", head)
    if path.startswith("operating."):
        return (where, rest)
    if head in ("units", "channel_map") and rest:
        return (where, head, rest)
    if path in ("gaps", "offsets"):
        return (where, path)
    return ("body", "file", path)


def _parse(request_body: bytes, content_type: str, query: dict[str, str], settings
           ) -> tuple[ms.Measurement, str]:
    limits = ms.Limits(max_bytes=settings.max_body_bytes, max_samples=settings.max_samples)
    kind = content_type.split(";")[0].strip().lower()
    if kind == "multipart/form-data":
        parts = _multipart(request_body, content_type)
        if "file" not in parts:
            raise validation_error([(("body", "file"), "missing: add the CSV or NPZ file as the 'file' part",
                                     "missing")])
        filename, data = parts.pop("file")
        options = _options({k: v.decode("utf-8", "replace") for k, (_, v) in parts.items()}, "body")
        where = "body"
    elif kind == "application/json":
        try:
            body = MeasurementJson.model_validate_json(request_body)
        except ValidationError as exc:
            raise validation_error([(("body", *e["loc"]), e["msg"], e["type"]) for e in exc.errors()]) from None
        options, where, filename = body, "body", None
        if (body.csv is None) == (body.channels is None):
            raise validation_error([(("body",), "give exactly one of 'csv' (the file's text) or 't' with "
                                     "'channels' (arrays)", "value_error")])
        if body.csv is not None:
            data = body.csv.encode()
        else:
            if body.t is None:
                raise validation_error([(("body", "t"), "missing: the sample times [s]", "missing")])
            arrays = {"t": body.t, **{k: [math.nan if v is None else v for v in vals]
                                      for k, vals in body.channels.items()}}
            return _run(lambda **kw: ms.from_arrays(arrays, path="channels", **kw), options, limits, "json",
                        source={"format": "json"}), "json"
    elif kind in ("text/csv", "text/plain", "application/octet-stream", "application/x-npz", ""):
        options = _options(query, "query")
        data, where, filename = request_body, "query", None
    else:
        raise ApiError(415, f"unsupported Content-Type '{kind}': send multipart/form-data, text/csv, "
                            "application/octet-stream (NPZ) or application/json")
    if not data:
        raise validation_error([(("body", "file"), "empty file", "value_error")])
    measurement = _run(lambda **kw: ms.parse(data, filename=filename, **kw), options, limits, where)
    return measurement, measurement.source.get("format", "csv")


def _run(parse, options: MeasurementOptions, limits: ms.Limits, where: str, source: dict | None = None
         ) -> ms.Measurement:
    try:
        kwargs = dict(name=options.name, units=options.units, channel_map=options.channel_map,
                      omega_L=options.omega_L, omega_H=options.omega_H, gaps=options.gaps, offsets=options.offsets,
                      limits=limits)
        if source is not None:
            kwargs["source"] = source
        return parse(**kwargs)
    except ms.MeasurementTooLarge as exc:
        raise ApiError(413, str(exc), errors=[{"loc": list(_loc(p, where)), "msg": m} for p, m in exc.errors])
    except ScenarioError as exc:
        raise validation_error([(_loc(p, where), m, "measurement_invalid") for p, m in exc.errors]) from None


# ------------------------------------------------------------------ conversions
def measurement_links(mid: str) -> dict[str, str]:
    base = f"{API}/measurements/{mid}"
    return {"self": base, "channels": f"{base}/channels", "spectrum": f"{base}/spectrum",
            "full_spectrum": f"{base}/full-spectrum", "orbit": f"{base}/orbit", "download_npz": f"{base}/download",
            "diagnoses": f"{API}/diagnoses?measurement_id={mid}"}


def measurement_out(row: Measurement, detail: bool) -> dict[str, Any]:
    out = {"id": row.id, "name": row.name, "created_at": utc(row.created_at), "omega_L": row.omega_L,
           "omega_H": row.omega_H, "sample_rate": row.sample_rate, "n_samples": row.n_samples,
           "duration_s": row.n_samples / row.sample_rate, "channels": row.channels, "size_bytes": row.size_bytes,
           "source": row.source, "links": measurement_links(row.id)}
    if detail:
        out["warnings"] = row.source.get("warnings", [])
        out["fingerprint"] = {key: {"value": row.fingerprint.get(key), "unit": unit, "description": description}
                              for key, (unit, description) in FINGERPRINT_KEYS.items()}
    return jsonable(out)


def measurement_or_404(st, mid: str, with_arrays: bool = True) -> Measurement:
    row = st.get_measurement(mid, with_arrays=with_arrays)
    if row is None:
        raise not_found("measurement", mid)
    return row


def _measured(row: Measurement, names: list[str], param: str) -> SimulationResult:
    missing = [n for n in names if n not in row.channels]
    if missing:
        raise validation_error([(("query", param), f"not measured: {', '.join(missing)}; this measurement has "
                                 f"{', '.join(row.channels)}", "value_error")])
    return load_result(row, names)


MaxPoints = Annotated[int | None, Query(ge=10, le=1_000_000, description="most points per channel returned")]


# ------------------------------------------------------------------ measurements
@router.post("/measurements", status_code=201, response_model=MeasurementOut, summary="Upload a measurement",
             responses=UPLOAD,
             openapi_extra={"requestBody": {"content": {
                 "multipart/form-data": {"schema": {"type": "object", "properties": {
                     "file": {"type": "string", "format": "binary"}, **{k: {"type": "string"} for k in OPTION_FIELDS}},
                     "required": ["file"]}},
                 "text/csv": {"schema": {"type": "string"}, "example": "t [s],HP_turbine_disc.x [um],"
                                                                       "HP_turbine_disc.y [um]\n0.0,12.1,-3.4\n"},
                 "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
                 "application/json": {"schema": MeasurementJson.model_json_schema()}}}})
async def upload(request: Request, response: Response, st: StoreDep) -> dict:
    """Parse and validate probe data (CSV or NPZ, or JSON arrays), cut the longest
    constant-speed segment when speed channels are given, compute its fingerprint (the
    simulations' own code) and store it.  Channels must map to model stations
    (`{station}.x`/`.y`, `channel_map` renames); displacement units (m, mm, um) must be stated."""
    body = await request.body()
    measurement, fmt = _parse(body, request.headers.get("content-type", ""), dict(request.query_params),
                              settings_of(request))
    fp = measurement.fingerprint()
    source = dict(measurement.source, warnings=measurement.warnings)
    row = st.add_measurement(measurement.name, measurement.to_npz_bytes(), jsonable(fp), measurement.omega_L,
                             measurement.omega_H, measurement.sample_rate, int(measurement.result.t.size),
                             measurement.channels, jsonable(source))
    response.headers["Location"] = f"{API}/measurements/{row.id}"
    return measurement_out(row, detail=True)


@router.get("/measurements", response_model=MeasurementList, summary="List measurements")
def list_measurements(st: StoreDep, limit: Limit = 50, offset: Offset = 0) -> dict:
    """Measurements, newest first, without fingerprints."""
    rows, total = st.list_measurements(limit, offset)
    return {"items": [measurement_out(r, detail=False) for r in rows], "total": total, "limit": limit,
            "offset": offset}


@router.get("/measurements/{measurement_id}", response_model=MeasurementOut, summary="A measurement",
            responses=NOT_FOUND)
def get_measurement(st: StoreDep, measurement_id: MeasurementId) -> dict:
    """Facts, parsing warnings and the fingerprint (None for what was not measured)."""
    return measurement_out(measurement_or_404(st, measurement_id, with_arrays=False), detail=True)


@router.get("/measurements/{measurement_id}/channels", response_model=ChannelsOut, summary="Measured time series",
            responses=NOT_FOUND)
def get_measurement_channels(st: StoreDep, request: Request, measurement_id: MeasurementId,
                             names: Annotated[str | None, Query(max_length=2000, description="comma-separated "
                                                                "channels (default: all measured)")] = None,
                             max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/channels`: min/max per bucket beyond `max_points`; SI units."""
    row = measurement_or_404(st, measurement_id)
    wanted = list(dict.fromkeys(names.split(","))) if names else list(row.channels)
    result = _measured(row, wanted, "names")
    t, values, bucket = minmax(result.t, result.channels, channel_points(max_points, settings_of(request), 2000))
    return jsonable({"id": measurement_id, "sample_rate": row.sample_rate, "n_samples": int(result.t.size),
                     "downsampled": bucket > 1, "bucket_size": bucket, "t": t,
                     "channels": {n: {"unit": "m", "values": v} for n, v in values.items()}})


@router.get("/measurements/{measurement_id}/spectrum", response_model=SpectrumOut,
            summary="Measured amplitude spectrum", responses=NOT_FOUND)
def get_measurement_spectrum(st: StoreDep, request: Request, measurement_id: MeasurementId,
                             channel: Annotated[str | None, Query(
                                 max_length=100, description="a measured channel (default: the first measured "
                                                             "turbine disc x)")] = None,
                             window: Annotated[Literal["hann", "flattop"], Query()] = "hann",
                             max_frequency_hz: Annotated[float | None, Query(gt=0.0, le=1e6)] = None,
                             max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/spectrum`, with the peaks labelled by the measured speeds."""
    row = measurement_or_404(st, measurement_id)
    channel = channel or next((c for c in SPECTRAL_CHANNELS if c in row.channels), row.channels[0])
    result = _measured(row, [channel], "channel")
    spectrum = amplitude_spectrum(result.channels[channel], result.sample_rate, window)
    table = find_peaks_labelled(spectrum, result.omega_L, result.omega_H)
    keep = spectrum.frequency_hz <= (max_frequency_hz if max_frequency_hz is not None else np.inf)
    frequency, amplitude, shrunk = peak_hold(spectrum.frequency_hz[keep], spectrum.amplitude[keep],
                                             channel_points(max_points, settings_of(request), 5000))
    peaks = [p.to_dict() for p in table.peaks if max_frequency_hz is None or p.frequency_hz <= max_frequency_hz]
    return jsonable({"id": measurement_id, "channel": channel, "unit": "m", "window": window,
                     "sample_rate": spectrum.sample_rate, "n_samples": spectrum.n_samples, "mean": spectrum.mean,
                     "omega_L": result.omega_L, "omega_H": result.omega_H, "downsampled": shrunk,
                     "frequency_hz": frequency, "amplitude": amplitude, "peaks": peaks,
                     "noise_floor": table.noise_floor, "amplitude_threshold": table.amplitude_threshold})


def _station(row: Measurement, station: str | None) -> str:
    """The asked station, else a measured orbit: a turbine disc first."""
    if station:
        return station
    pairs = sorted({c[:-2] for c in row.channels if c.endswith(".x") and c[:-2] + ".y" in row.channels},
                   key=lambda s: (s not in ("HP_turbine_disc", "LP_turbine_disc"), s))
    return pairs[0]


@router.get("/measurements/{measurement_id}/full-spectrum", response_model=FullSpectrumOut,
            summary="Measured full spectrum", responses=NOT_FOUND)
def get_measurement_full_spectrum(st: StoreDep, request: Request, measurement_id: MeasurementId,
                                  station: Annotated[str | None, Query(max_length=100)] = None,
                                  max_points: MaxPoints = None) -> dict:
    row = measurement_or_404(st, measurement_id)
    station = _station(row, station)
    result = _measured(row, [f"{station}.x", f"{station}.y"], "station")
    fs = full_spectrum(result.channels[f"{station}.x"], result.channels[f"{station}.y"], result.sample_rate)
    frequency, amplitude, shrunk = peak_hold(fs.frequency_hz, fs.amplitude, channel_points(max_points, settings_of(request),
                                                                                    5000))
    return jsonable({"id": measurement_id, "station": station, "unit": "m", "window": "hann",
                     "sample_rate": fs.sample_rate, "n_samples": fs.n_samples, "downsampled": shrunk,
                     "frequency_hz": frequency, "amplitude": amplitude, "mean_x": fs.mean_x, "mean_y": fs.mean_y,
                     "forward_share": fs.forward_share, "backward_share": fs.backward_share})


@router.get("/measurements/{measurement_id}/orbit", response_model=OrbitOut, summary="Measured orbit",
            responses=NOT_FOUND)
def get_measurement_orbit(st: StoreDep, request: Request, measurement_id: MeasurementId,
                          station: Annotated[str | None, Query(max_length=100)] = None,
                          filter: Annotated[Literal["raw", "1X_L", "1X_H"], Query()] = "raw",
                          max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/orbit` (default station: a measured turbine disc)."""
    row = measurement_or_404(st, measurement_id)
    station = _station(row, station)
    result = _measured(row, [f"{station}.x", f"{station}.y"], "station")
    return orbit_answer(measurement_id, result, station, filter,
                        channel_points(max_points, settings_of(request), 2000))


@router.get("/measurements/{measurement_id}/download", summary="The parsed measurement (NPZ, SI units)",
            response_class=Response, responses=NOT_FOUND)
def download_measurement(st: StoreDep, measurement_id: MeasurementId) -> Response:
    row = measurement_or_404(st, measurement_id)
    return Response(row.npz, media_type="application/octet-stream",
                    headers={"Content-Disposition": f'attachment; filename="measurement-{measurement_id}.npz"'})


# ------------------------------------------------------------------ diagnoses
def diagnosis_links(did: str) -> dict[str, str]:
    return {"self": f"{API}/diagnoses/{did}"}


def diagnosis_out(st, d: Diagnosis) -> dict[str, Any]:
    from services.diagnosis import diagnosis_state

    state = diagnosis_state(st, d)
    measurement = st.get_measurement(d.measurement_id, with_arrays=False)
    overlay = None
    ranking = state.get("ranking")
    if ranking and ranking.get("ranking"):
        for entry in ranking["ranking"]:
            if entry.get("job_id"):
                sim = f"{API}/simulations/{entry['job_id']}"
                entry["links"] = {"result": f"{sim}/result", "orbit": f"{sim}/orbit", "spectrum": f"{sim}/spectrum"}
        ranking["ranking"] = ranking["ranking"][:state.get("top", 5)]
        for key in ("best", "runner_up"):
            if ranking.get(key) and ranking[key].get("job_id"):
                sim = f"{API}/simulations/{ranking[key]['job_id']}"
                ranking[key]["links"] = {"result": f"{sim}/result", "orbit": f"{sim}/orbit",
                                         "spectrum": f"{sim}/spectrum"}
        best = ranking.get("best") or {}
        station = _station(measurement, None)
        channel = next((c for c in SPECTRAL_CHANNELS if c in measurement.channels), f"{station}.x")
        mbase = f"{API}/measurements/{d.measurement_id}"
        overlay = {"station": station, "channel": channel,
                   "measured": {"orbit": f"{mbase}/orbit?station={station}",
                                "spectrum": f"{mbase}/spectrum?channel={channel}"}}
        if best.get("job_id"):
            sim = f"{API}/simulations/{best['job_id']}"
            overlay["best"] = {"job_id": best["job_id"], "label": best["label"],
                               "orbit": f"{sim}/orbit?station={station}",
                               "spectrum": f"{sim}/spectrum?channel={channel}"}
    state.pop("top", None)
    state.update(created_at=utc(d.created_at), updated_at=utc(d.updated_at), overlay=overlay,
                 links=dict(diagnosis_links(d.id), measurement=f"{API}/measurements/{d.measurement_id}",
                            **({"study": f"{API}/studies/{d.study_id}"} if d.study_id else {})))
    state.setdefault("failed_hypotheses", [])
    return jsonable(state)


SIMULATION_KEYS = ("duration", "discard", "sample_rate")


def _diagnosis_loc(path: str) -> tuple[str | int, ...]:
    head, _, rest = path.partition(".")
    if head == "grid":
        return ("body", "grid", *rest.split(".")) if rest else ("body", "grid")
    if head == "simulation":
        return ("body", "simulation", rest) if rest else ("body", "simulation")
    if head == "channels":
        return ("body", "measurement_id")
    return ("body",)


@router.post("/diagnoses", status_code=202, response_model=DiagnosisOut, summary="Diagnose a measurement",
             responses={**NOT_FOUND, 422: {"description": "Invalid grid or simulation settings"}})
def submit_diagnosis(st: StoreDep, request: Request, response: Response,
                     body: Annotated[DiagnosisRequest, Body(openapi_examples={"small": {
                         "summary": "a small library", "value": {"measurement_id": "5e1d" * 8, "grid": {
                             "loose": {"k_p1_ratio": [0.0, 0.1], "delta_1": [3e-5, 5e-5]},
                             "rub": {"gap": [1.2e-5, 2e-5, 3e-5]}}}}})]) -> dict:
    """Fit the imbalance to the measured 1X lines (healthy runs on the batch queue), then
    simulate the hypothesis library at the measured speeds as a study on the batch queue
    (equal scenarios are cached jobs).  Poll the diagnosis: its ranking fills in as the
    library runs."""
    from services.submission import limit_errors
    from services.diagnosis import submit_diagnosis as submit

    measurement = measurement_or_404(st, body.measurement_id, with_arrays=False)
    unknown = sorted(set(body.simulation or {}) - set(SIMULATION_KEYS))
    if unknown:
        raise validation_error([(("body", "simulation", k), f"unknown setting (known: {', '.join(SIMULATION_KEYS)})",
                                 "extra_forbidden") for k in unknown])
    try:
        from sim_core import diagnosis as dg
        from sim_core.scenario import parse_scenario

        grid = dg.parse_grid(body.grid)
        base = parse_scenario(dg.base_scenario(measurement.omega_L, measurement.omega_H, body.simulation))
        limits = limit_errors(base, settings_of(request), prefix="simulation")
        if limits:
            raise validation_error([(("body", "simulation"), m, "limit_exceeded") for _, m in limits])
        n = len(dg.hypotheses(grid)) + dg.CALIBRATION_RUNS
        if n > settings_of(request).max_study_items:
            raise validation_error([(("body", "grid"), f"{n} simulations; must be <= "
                                     f"{settings_of(request).max_study_items} (limit DUALROTOR_MAX_STUDY_ITEMS)",
                                     "limit_exceeded")])
        d = submit(st, measurement, grid, body.simulation)
    except ScenarioError as exc:
        raise validation_error([(_diagnosis_loc(p), m, "value_error") for p, m in exc.errors]) from None
    response.headers["Location"] = f"{API}/diagnoses/{d.id}"
    return diagnosis_out(st, d)


@router.get("/diagnoses", response_model=DiagnosisList, summary="List diagnoses")
def list_diagnoses(st: StoreDep, limit: Limit = 50, offset: Offset = 0,
                   measurement_id: Annotated[str | None, Query(max_length=64)] = None) -> dict:
    rows, total = st.list_diagnoses(limit, offset, measurement_id)
    return {"items": [diagnosis_out(st, d) for d in rows], "total": total, "limit": limit, "offset": offset}


@router.get("/diagnoses/{diagnosis_id}", response_model=DiagnosisOut, summary="A diagnosis", responses=NOT_FOUND)
def get_diagnosis(st: StoreDep, diagnosis_id: DiagnosisId) -> dict:
    """Status and progress; once the library runs, the ranking of the finished hypotheses:
    family, parameters, distance, confidence, whether the best two families can be told
    apart, the deciding features, the recovered severity, and overlay URLs (measured and
    best-matching simulated orbit and spectrum)."""
    d = st.get_diagnosis(diagnosis_id)
    if d is None:
        raise not_found("diagnosis", diagnosis_id)
    return diagnosis_out(st, d)

"""``/measurements``: upload measured vibration, read it like a simulation's result.

Uploads (``POST /measurements``), any of:

* ``multipart/form-data``: a ``file`` part (CSV or NPZ) and the options of
  :class:`~app.schemas_diagnosis.MeasurementOptions` as form fields (``units`` and
  ``channel_map`` as JSON objects);
* a raw body (``text/csv``, or ``application/octet-stream`` for NPZ) with the options as query
  parameters (``units``/``channel_map`` as JSON);
* ``application/json``: :class:`~app.schemas_diagnosis.MeasurementJson` (arrays, or the text of
  a CSV file).

The format and validation rules are those of :mod:`services.ingest`; a refused upload is
a 422 whose ``loc`` names the field (``["body", "omega_L"]``) or the place in the file
(``["body", "file", "csv.row 1203"]``, ``["body", "file", "channels.LP_turbine_disc.x"]``), and
a size limit a 413.  Multipart bodies are parsed by the framework (python-multipart).  The
channels, spectrum, full spectrum and orbit answers are a simulation's (:mod:`.answers`).
"""

from __future__ import annotations

import json
import math
from typing import Annotated, Any

from fastapi import APIRouter, Query, Request, Response
from pydantic import ValidationError
from starlette.datastructures import UploadFile

from services import ingest
from services.measurements import record_of, store_measurement
from services.store import Measurement
from sim_core.signatures import FINGERPRINT_KEYS, SPECTRAL_CHANNELS

from .. import examples as ex
from ..common import API, Limit, Offset, StoreDep, channel_points, jsonable, settings_of, utc
from ..errors import ApiError, not_found, validation_error
from ..storable import MESSAGE, TYPE, unstorable
from ..schemas import ChannelsOut, FullSpectrumOut, OrbitOut, SpectrumOut
from ..schemas_diagnosis import MeasurementId, MeasurementJson, MeasurementList, MeasurementOptions, MeasurementOut
from ..schemas_runup import BodeOut, CascadeOut, CenterlineOut
from .answers import (CASCADE_WINDOWS, SERIES_POINTS, SPECTRUM_POINTS, CascadeAxis, FilterQuery, MaxFrequency,
                      MaxPoints, MaxWindows, OrderQuery, RevolutionsQuery, RotorQuery, Window, WindowQuery,
                      WindowSeconds, bode_answer, cascade_answer, cascade_points, centerline_answer,
                      channels_answer, full_spectrum_answer, keyphasor_names, orbit_answer, spectrum_answer)
from .responses import NOT_FOUND

router = APIRouter(tags=["diagnosis"])

OPTION_FIELDS = ("name", "omega_L", "omega_H", "units", "channel_map", "gaps", "offsets", "speed")
JSON_OPTIONS = ("units", "channel_map")
FLOAT_OPTIONS = ("omega_L", "omega_H")
UPLOAD = {413: {"description": "The upload exceeds a size limit (bytes, rows, columns)"},
          422: {"description": "The upload was refused: `loc` names the field or the place in the file"}}


# ------------------------------------------------------------------ upload parsing
def _options(raw: dict[str, str], where: str) -> MeasurementOptions:
    """Form fields or query parameters (strings) as validated options."""
    unknown = sorted(set(raw) - set(OPTION_FIELDS))
    unkept = [((where, k), MESSAGE, TYPE) for k, text in raw.items() if k in OPTION_FIELDS and unstorable(text)]
    if unkept:
        raise validation_error(unkept)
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
    """Request location of a services.ingest error path; ``where`` is ``body`` (form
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
    if path in ("gaps", "offsets", "speed"):
        return (where, path)
    return ("body", "file", path)


async def _parse(request: Request, settings) -> ingest.MeasuredRecord:
    limits = ingest.Limits(max_bytes=settings.max_body_bytes, max_samples=settings.max_samples)
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind == "multipart/form-data":
        form = await request.form()
        upload = form.get("file")
        if not isinstance(upload, UploadFile):
            raise validation_error([(("body", "file"), "missing: add the CSV or NPZ file as the 'file' part",
                                     "missing")])
        filename, data = upload.filename, await upload.read()
        fields = {k: v if isinstance(v, str) else (await v.read()).decode("utf-8", "replace")
                  for k, v in form.multi_items() if k != "file"}
        options = _options(fields, "body")
        where = "body"
    elif kind == "application/json":
        try:
            body = MeasurementJson.model_validate_json(await request.body())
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
            return _run(lambda **kw: ingest.read_arrays(arrays, path="channels", source={"format": "json"}, **kw),
                        options, limits, "json")
    elif kind in ("text/csv", "text/plain", "application/octet-stream", "application/x-npz", ""):
        options = _options(dict(request.query_params), "query")
        data, where, filename = await request.body(), "query", None
    else:
        raise ApiError(415, f"unsupported Content-Type '{kind}': send multipart/form-data, text/csv, "
                            "application/octet-stream (NPZ) or application/json")
    if not data:
        raise validation_error([(("body", "file"), "empty file", "value_error")])
    return _run(lambda **kw: ingest.read_file(data, filename=filename, **kw), options, limits, where)


def _run(read, options: MeasurementOptions, limits: ingest.Limits, where: str) -> ingest.MeasuredRecord:
    try:
        return read(name=options.name, units=options.units, channel_map=options.channel_map, omega_L=options.omega_L,
                    omega_H=options.omega_H, gaps=options.gaps, offsets=options.offsets, speed=options.speed,
                    limits=limits)
    except ingest.MeasurementTooLarge as exc:
        raise ApiError(413, str(exc), errors=[{"loc": list(_loc(p, where)), "msg": m} for p, m in exc.errors])
    except ingest.MeasurementError as exc:
        raise validation_error([(_loc(p, where), m, "measurement_invalid") for p, m in exc.errors]) from None


# ------------------------------------------------------------------ conversions
def measurement_links(mid: str) -> dict[str, str]:
    base = f"{API}/measurements/{mid}"
    return {"self": base, "channels": f"{base}/channels", "spectrum": f"{base}/spectrum",
            "full_spectrum": f"{base}/full-spectrum", "orbit": f"{base}/orbit", "bode": f"{base}/bode",
            "polar": f"{base}/polar", "cascade": f"{base}/cascade", "full_cascade": f"{base}/full-cascade",
            "centerline": f"{base}/centerline", "download_npz": f"{base}/download",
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


def _measured(row: Measurement, names: list[str], param: str) -> ingest.MeasuredRecord:
    missing = [n for n in names if n not in row.channels]
    if missing:
        raise validation_error([(("query", param), f"not measured: {', '.join(missing)}; this measurement has "
                                 f"{', '.join(row.channels)}", "value_error")])
    return record_of(row, names)


def measured_station(row: Measurement, station: str | None) -> str:
    """The asked station, else a measured orbit: a turbine disc first."""
    if station:
        return station
    pairs = sorted({c[:-2] for c in row.channels if c.endswith(".x") and c[:-2] + ".y" in row.channels},
                   key=lambda s: (s not in ("HP_turbine_disc", "LP_turbine_disc"), s))
    return pairs[0]


def spectral_channel(row: Measurement, default: str) -> str:
    """The first measured channel of the spectra's list (a turbine disc x first), else ``default``."""
    return next((c for c in SPECTRAL_CHANNELS if c in row.channels), default)


# ------------------------------------------------------------------ measurements
@router.post("/measurements", status_code=201, response_model=MeasurementOut, summary="Upload a measurement",
             responses=UPLOAD,
             openapi_extra={"requestBody": {"content": {
                 "multipart/form-data": {"schema": {"type": "object", "properties": {
                     "file": {"type": "string", "format": "binary"}, **{k: {"type": "string"} for k in OPTION_FIELDS}},
                     "required": ["file"]}},
                 "text/csv": {"schema": {"type": "string"}, "example": ex.MEASURED_CSV},
                 "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
                 "application/json": {"schema": MeasurementJson.model_json_schema(),
                                      "example": {"name": "HP probes, bench run 3", "csv": ex.MEASURED_CSV}}}}})
async def upload(request: Request, response: Response, st: StoreDep) -> dict:
    """Parse and validate probe data (CSV or NPZ, or JSON arrays), cut the longest
    constant-speed segment when speed channels are given (unless `speed=varying`: a run-up
    or coast-down is kept whole, its speed columns as channels `speed_L`/`speed_H` [rad/s]
    and its once-per-turn pulse columns `keyphasor_L`/`keyphasor_H`, for the Bode, polar and
    cascade answers), compute its fingerprint (the simulations' own code) and store it.
    Channels must map to model stations (`{station}.x`/`.y`, `channel_map` renames);
    displacement units (m, mm, um) must be stated."""
    record = await _parse(request, settings_of(request))
    row = store_measurement(st, record)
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
    return channels_answer(measurement_id, _with_keyphasor(row, wanted, "names"),
                           channel_points(max_points, settings_of(request), SERIES_POINTS), wanted)


@router.get("/measurements/{measurement_id}/spectrum", response_model=SpectrumOut,
            summary="Measured amplitude spectrum", responses=NOT_FOUND)
def get_measurement_spectrum(st: StoreDep, request: Request, measurement_id: MeasurementId,
                             channel: Annotated[str | None, Query(
                                 max_length=100, description="a measured channel (default: the first measured "
                                                             "turbine disc x)")] = None,
                             window: WindowQuery = "hann", max_frequency_hz: MaxFrequency = None,
                             max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/spectrum`, with the peaks labelled by the measured speeds."""
    row = measurement_or_404(st, measurement_id)
    channel = channel or spectral_channel(row, row.channels[0])
    return spectrum_answer(measurement_id, _measured(row, [channel], "channel"), channel, window, max_frequency_hz,
                           channel_points(max_points, settings_of(request), SPECTRUM_POINTS))


@router.get("/measurements/{measurement_id}/full-spectrum", response_model=FullSpectrumOut,
            summary="Measured full spectrum", responses=NOT_FOUND)
def get_measurement_full_spectrum(st: StoreDep, request: Request, measurement_id: MeasurementId,
                                  station: Annotated[str | None, Query(max_length=100)] = None,
                                  window: Annotated[Window, Query()] = "hann", max_frequency_hz: MaxFrequency = None,
                                  max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/full-spectrum` (default station: a measured turbine disc)."""
    row = measurement_or_404(st, measurement_id)
    station = measured_station(row, station)
    record = _measured(row, [f"{station}.x", f"{station}.y"], "station")
    return full_spectrum_answer(measurement_id, record, station, window, max_frequency_hz,
                                channel_points(max_points, settings_of(request), SPECTRUM_POINTS))


@router.get("/measurements/{measurement_id}/orbit", response_model=OrbitOut, summary="Measured orbit",
            responses=NOT_FOUND)
def get_measurement_orbit(st: StoreDep, request: Request, measurement_id: MeasurementId,
                          station: Annotated[str | None, Query(max_length=100)] = None,
                          filter: FilterQuery = "raw", max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/orbit` (default station: a measured turbine disc)."""
    row = measurement_or_404(st, measurement_id)
    station = measured_station(row, station)
    record = _with_keyphasor(row, [f"{station}.x", f"{station}.y"], "station")
    return orbit_answer(measurement_id, record, station, filter,
                        channel_points(max_points, settings_of(request), SERIES_POINTS))


# ------------------------------------------------------------------ run-up answers
def _with_keyphasor(row: Measurement, names: list[str], param: str,
                    rotors: tuple[str, ...] = ("LP", "HP")) -> ingest.MeasuredRecord:
    """The record with ``names`` and the speed and keyphasor channels of ``rotors`` measured."""
    extra = [n for n in keyphasor_names(row.channels, rotors) if n not in names]
    return _measured(row, [*names, *extra], param)


def _ac_note(row: Measurement) -> str | None:
    if row.source.get("offsets") == "ac":
        return "offsets=ac: the probes' means are not positions, so this centreline shows no static position"
    return "a measurement: the centreline is the probes' mean position (DC-coupled probes, gap voltage removed)"


@router.get("/measurements/{measurement_id}/bode", response_model=BodeOut, summary="Measured Bode data",
            responses=NOT_FOUND)
def get_measurement_bode(st: StoreDep, request: Request, measurement_id: MeasurementId,
                         channel: Annotated[str | None, Query(max_length=100, description="a measured channel "
                                                              "(default: the first measured turbine disc x)")] = None,
                         rotor: RotorQuery = "LP", order: OrderQuery = 1.0, revolutions: RevolutionsQuery = None,
                         max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/bode`; the keyphasor from the measured `speed_*` or
    `keyphasor_*` channel (upload with `speed=varying`), else the constant speed (phase from
    the first sample)."""
    return _bode(st, request, measurement_id, channel, rotor, order, revolutions, max_points, "bode")


@router.get("/measurements/{measurement_id}/polar", response_model=BodeOut, summary="Measured polar data",
            responses=NOT_FOUND)
def get_measurement_polar(st: StoreDep, request: Request, measurement_id: MeasurementId,
                          channel: Annotated[str | None, Query(max_length=100,
                                                               description="a measured channel")] = None,
                          rotor: RotorQuery = "LP", order: OrderQuery = 1.0, revolutions: RevolutionsQuery = None,
                          max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/polar`: the vectors of `/bode`, `plot: polar`."""
    return _bode(st, request, measurement_id, channel, rotor, order, revolutions, max_points, "polar")


def _bode(st, request, measurement_id, channel, rotor, order, revolutions, max_points, plot) -> dict:
    row = measurement_or_404(st, measurement_id)
    channel = channel or spectral_channel(row, row.channels[0])
    return bode_answer(measurement_id, _with_keyphasor(row, [channel], "channel", (rotor,)), channel, rotor, order,
                       revolutions, channel_points(max_points, settings_of(request), SERIES_POINTS), plot)


@router.get("/measurements/{measurement_id}/cascade", response_model=CascadeOut, summary="Measured cascade",
            responses=NOT_FOUND)
def get_measurement_cascade(st: StoreDep, request: Request, measurement_id: MeasurementId,
                            channel: Annotated[str | None, Query(max_length=100, description="a measured "
                                                                 "channel")] = None,
                            rotor: RotorQuery = "LP", axis: CascadeAxis = "hz", window_s: WindowSeconds = None,
                            window: WindowQuery = "hann", max_frequency_hz: MaxFrequency = None,
                            max_windows: MaxWindows = CASCADE_WINDOWS, max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/cascade`."""
    bins = cascade_points(max_windows, max_points, settings_of(request))
    row = measurement_or_404(st, measurement_id)
    channel = channel or spectral_channel(row, row.channels[0])
    return cascade_answer(measurement_id, _with_keyphasor(row, [channel], "channel", (rotor,)), rotor, axis, window_s,
                          window, max_frequency_hz, max_windows, bins, channel=channel)


@router.get("/measurements/{measurement_id}/full-cascade", response_model=CascadeOut,
            summary="Measured full cascade", responses=NOT_FOUND)
def get_measurement_full_cascade(st: StoreDep, request: Request, measurement_id: MeasurementId,
                                 station: Annotated[str | None, Query(max_length=100)] = None,
                                 rotor: RotorQuery = "LP", axis: CascadeAxis = "hz", window_s: WindowSeconds = None,
                                 window: WindowQuery = "hann", max_frequency_hz: MaxFrequency = None,
                                 max_windows: MaxWindows = CASCADE_WINDOWS, max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/full-cascade` (default station: a measured turbine disc)."""
    bins = cascade_points(max_windows, max_points, settings_of(request))
    row = measurement_or_404(st, measurement_id)
    station = measured_station(row, station)
    record = _with_keyphasor(row, [f"{station}.x", f"{station}.y"], "station", (rotor,))
    return cascade_answer(measurement_id, record, rotor, axis, window_s, window, max_frequency_hz, max_windows, bins,
                          station=station)


@router.get("/measurements/{measurement_id}/centerline", response_model=CenterlineOut,
            summary="Measured shaft centreline", responses=NOT_FOUND)
def get_measurement_centerline(st: StoreDep, request: Request, measurement_id: MeasurementId,
                               station: Annotated[str | None, Query(max_length=100)] = None,
                               rotor: RotorQuery = "LP", revolutions: RevolutionsQuery = None,
                               max_points: MaxPoints = None) -> dict:
    """As `GET /simulations/{id}/centerline`; `gravity` is null (not known of a machine) and
    `note` says what the probes' means are."""
    row = measurement_or_404(st, measurement_id)
    station = measured_station(row, station)
    record = _with_keyphasor(row, [f"{station}.x", f"{station}.y"], "station", (rotor,))
    return centerline_answer(measurement_id, record, station, rotor, revolutions,
                             channel_points(max_points, settings_of(request), SERIES_POINTS), None, _ac_note(row))


@router.get("/measurements/{measurement_id}/download", summary="The parsed measurement (NPZ, SI units)",
            response_class=Response, responses=NOT_FOUND)
def download_measurement(st: StoreDep, measurement_id: MeasurementId) -> Response:
    """`t`, every measured channel [m] and `measurement` (the facts, a JSON string);
    `MeasuredRecord.from_npz_bytes` reads it."""
    row = measurement_or_404(st, measurement_id)
    return Response(row.npz, media_type="application/octet-stream",
                    headers={"Content-Disposition": f'attachment; filename="measurement-{measurement_id}.npz"'})

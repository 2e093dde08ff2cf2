"""Measured vibration in: read probe data (CSV, NPZ or arrays from a JSON body) and validate
it, step by step (:mod:`.validate`), into a :class:`MeasuredRecord` that
:func:`sim_core.signatures.fingerprint` reads exactly like a simulation (shared code, not a copy).

Input
-----
* **CSV**: UTF-8 text, one header line, then one row per sample.  Lines starting with ``#``
  and empty lines are skipped; the delimiter is ``,`` (or ``;`` / tab when the header has no
  comma).  Columns: a time column ``t`` (or ``time``) in s (``t [ms]`` is accepted), named
  channels, and optionally the speed channels ``omega_L`` / ``omega_H`` and the once-per-turn
  pulse channels ``keyphasor_L`` / ``keyphasor_H`` (any unit: rising edges are the events).  Units go in the
  header (``LP_turbine_disc.x [um]``, ``omega_H [rpm]``) or in the ``units`` mapping of the
  caller (column name -> unit; a header unit and a different mapping unit is an error).
  Rows in error messages are **lines of the file** (1 = first line), as an editor or a
  spreadsheet numbers them: ``csv.row 1203``.
* **NPZ**: arrays ``t`` and one per channel (1-D, as long as ``t``), in SI units (m, s, rad/s)
  unless ``units`` says otherwise (argument, or a 0-d ``units`` entry holding a JSON object).
  0-d ``omega_L`` / ``omega_H`` entries are constant speeds.  No pickles.
* **arrays** (:func:`read_arrays`, the JSON upload): the same as NPZ, from Python or JSON lists.

Units: displacements ``m``, ``mm``, ``um`` (also ``µm``, ``micron``) - a displacement
channel **must** state its unit (a wrong guess would be a silent factor of 1000);
speeds ``rad/s`` (default), ``rpm``, ``Hz``; time ``s`` (default), ``ms``.

Channel names must be model channels ``{station}.{x|y}`` with ``station`` in
:data:`sim_core.signatures.STATIONS`, or ``omega_L`` / ``omega_H``.  ``channel_map`` renames
user columns (``{"probe_3X": "LP_turbine_disc.x"}``); mapping a column to ``None`` ignores it.
Any other column is refused.  At least one station needs both x and y.

Rules (every failure raises :class:`MeasurementError` with (path, reason) pairs, or
:class:`MeasurementTooLarge` for size limits; paths: ``file``, ``csv.header``, ``csv.row N``, ``npz.NAME``, ``channels.NAME``, ``channel_map.NAME``, ``units.NAME``,
``t``, ``operating.omega_L``, ``sample_rate``, ``segment``):

* time strictly increasing; sampling uniform: every interval within ``uniform_tolerance``
  (1 %) of the median interval (resample irregular data first);
* gaps (empty, ``nan`` or infinite cells): ``gaps="refuse"`` (default) refuses the upload and
  lists the first rows; ``gaps="drop"`` drops each displacement channel that has any gap and
  reports it in ``warnings``.  Gaps are never interpolated (that would invent signal).  The
  time and speed columns may have no gap in either mode;
* speeds: constants (``omega_L``, ``omega_H`` arguments) or speed channels, one source per
  shaft.  From speed channels (smoothed by a moving mean over one revolution of the slower
  shaft), the **longest segment** in which each shaft's peak-to-peak speed stays within
  ``speed_tolerance`` (1 %) of its smallest magnitude is kept; every channel is cut to it and
  its mean speeds are the operating point.  ``speed="varying"`` (a run-up or coast-down) keeps
  the whole record instead, its speed columns as channels ``speed_L`` / ``speed_H`` [rad/s] and
  its keyphasor columns as they are; a shaft may then be known by its keyphasor column alone
  (its speed from the pulse periods), and its mean speed is the operating point.  Speeds
  must lie in ``min_speed`` .. ``max_speed`` rad/s in magnitude (10 .. 5000; a varying speed's
  mean, and its largest at most ``max_speed``);
* sampling rate: above ``sample_rate_factor`` (5) x the highest line of interest, the 2X of
  the faster shaft at its highest speed (``2 max|omega| / 2 pi``), and at most ``max_sample_rate`` (1 MHz);
* length (of the kept segment): at least ``min_samples`` (1024) samples and
  ``min_revolutions`` (20) revolutions of the slower shaft; at most ``max_samples`` rows
  and ``max_bytes`` of file (:class:`MeasurementTooLarge`);
* values: no displacement beyond ``max_displacement`` (10 mm: a unit mistake), no constant
  channel (a dead probe).

Means are read as static offsets from the at-rest position, as in the model (a proximity
probe's gap voltage must be removed first); ``offsets="ac"`` declares them unknown (AC-coupled
probes): the fingerprint's ``.mean`` and ``.max_abs`` keys of every channel are then None.
"""

from __future__ import annotations

from .read_arrays import read_arrays, read_npz
from .read_csv import read_csv
from .records import Limits, MeasuredRecord, MeasurementError, MeasurementTooLarge, Options
from .writing import PROBE_CHANNELS, default_csv_rate, result_csv, synthetic_recording, to_csv

__all__ = ["Limits", "MeasuredRecord", "MeasurementError", "MeasurementTooLarge", "Options", "PROBE_CHANNELS",
           "default_csv_rate", "read_arrays", "read_csv", "read_file", "read_npz", "result_csv",
           "synthetic_recording", "to_csv"]


def read_file(data: bytes, filename: str | None = None, **options) -> MeasuredRecord:
    """CSV or NPZ by content (an NPZ is a zip file: ``PK`` magic), whatever the file name."""
    record = read_npz(data, **options) if data[:2] == b"PK" else read_csv(data, **options)
    if filename:
        record.source["filename"] = filename
    return record

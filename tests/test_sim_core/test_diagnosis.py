"""Diagnosis: measured data in (parsed and validated as a user uploads it), ranked fault
hypotheses out.

Part 1 checks every validation rule of ``services.ingest`` on small synthetic records
(sines; no simulation).  Part 2 runs the real diagnosis: hold-out synthetic measurements are
simulations with parameters off the library grid, an imbalance away from the nominal one,
true speeds 0.5 % off the stated ones, another initial state and 2 % white sensor noise,
written to CSV in um and parsed back; the right family must rank first and the severity lie
within the diagnosis' severity range.  Simulations are shared through one cached runner (the
rub families' library runs at the same imbalance for every case).
"""

from __future__ import annotations

import io
import json
import math
import statistics
import sys
from pathlib import Path

import numpy as np
import pytest

from sim_core import diagnosis as dg
from sim_core import diagnosis_driver as driver
from services import ingest as ms
from sim_core.scenario import ScenarioError
from sim_core.signatures import FINGERPRINT_KEYS

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

from diagnosis_accuracy import SENSORS, STATED, TEST_GRID, holdout_csv, parse_upload, within_severity_range  # noqa: E402

FS = 4000.0
WL, WH = 200.0, 240.0


def sine_record(n: int = 4000, fs: float = FS, channels=("HP_turbine_disc.x", "HP_turbine_disc.y"),
                amplitude_um: float = 50.0) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    t = 0.25 + np.arange(n) / fs
    out = {}
    for k, name in enumerate(channels):
        phase = 0.0 if name.endswith(".x") else -math.pi / 2
        out[name] = amplitude_um * np.cos(WH * t + phase + 0.1 * k) + 2.0 * np.cos(WL * t + phase)
    return t, out


def csv_text(t, channels, units: dict[str, str] | None = None, extra: dict[str, np.ndarray] | None = None,
             unit: str = "um", time_header: str = "t [s]") -> str:
    """CSV with every channel in ``unit`` (values as given) and unit-less extra columns."""
    names = list(channels)
    header = [time_header] + [f"{n} [{(units or {}).get(n, unit)}]" if unit else n for n in names]
    cols = [t] + [channels[n] for n in names]
    for k, v in (extra or {}).items():
        header.append(k)
        cols.append(v)
    lines = [",".join(header)]
    for row in zip(*cols):
        lines.append(",".join(f"{v:.9f}" if j == 0 else f"{v:.7g}" for j, v in enumerate(row)))
    return "\n".join(lines) + "\n"


def errors_of(exc: ScenarioError | ms.MeasurementError) -> dict[str, str]:
    return {path: msg for path, msg in exc.errors}


def refused(text_or_bytes, exc_type=ms.MeasurementError, **kwargs) -> dict[str, str]:
    data = text_or_bytes.encode() if isinstance(text_or_bytes, str) else text_or_bytes
    kwargs.setdefault("omega_L", WL)
    kwargs.setdefault("omega_H", WH)
    with pytest.raises(exc_type) as info:
        ms.read_file(data, **kwargs)
    return errors_of(info.value)


# =============================================================================== parsing
def test_csv_round_trip_units_and_fingerprint_of_a_partial_record():
    t, ch = sine_record()
    m = ms.read_csv(csv_text(t, ch).encode(), omega_L=WL, omega_H=WH, name="rig 1")
    assert m.channel_names == ["HP_turbine_disc.x", "HP_turbine_disc.y"]
    assert m.sample_rate == pytest.approx(FS, rel=1e-9)
    assert m.omega_L == WL and m.omega_H == WH
    assert np.max(np.abs(m.channels["HP_turbine_disc.x"])) == pytest.approx(52e-6, rel=0.01)  # um -> m
    fp = m.fingerprint()
    assert list(fp) == list(FINGERPRINT_KEYS)
    json.dumps(fp, allow_nan=False)
    assert fp["HP_turbine_disc.x.1X_H_amp"] == pytest.approx(50e-6, rel=0.01)
    assert fp["HP_turbine_disc.orbit.major"] > 4e-5
    for key in ("LP_turbine_disc.x.1X_L_amp", "bearing3_pedestal.x.mean", "LP_turbine_disc.x.beat_period",
                "LP_turbine_disc.orbit.major", "inner_casing.x.kurtosis", "bearing3_pedestal.x.ratio_2X",
                "rub_L.class", "rub_H.peak_force", "inner_casing.x.ref_omega"):
        assert fp[key] is None, key


@pytest.mark.parametrize("unit,factor", [("m", 1.0), ("mm", 1e-3), ("um", 1e-6), ("µm", 1e-6)])
def test_displacement_units_in_header_or_mapping(unit, factor):
    t, ch = sine_record()
    values = {k: v * 1e-6 / factor for k, v in ch.items()}          # the same motion in that unit
    from_header = ms.read_csv(csv_text(t, values, unit=unit).encode(), omega_L=WL, omega_H=WH)
    from_mapping = ms.read_csv(csv_text(t, values, unit="").encode(), omega_L=WL, omega_H=WH,
                                units={n: unit for n in ch})
    for m in (from_header, from_mapping):
        assert m.channels["HP_turbine_disc.y"][0] == pytest.approx(ch["HP_turbine_disc.y"][0] * 1e-6, rel=1e-6)


def test_unit_errors():
    t, ch = sine_record()
    assert "no unit" in refused(csv_text(t, ch, unit=""))["channels.HP_turbine_disc.x"]
    assert "not one of m, mm, um" in refused(csv_text(t, ch, unit="in"))["units.HP_turbine_disc.x"]
    errs = refused(csv_text(t, ch), units={"HP_turbine_disc.x": "mm"})
    assert "contradicts the header" in errs["units.HP_turbine_disc.x"]
    assert "names no column" in refused(csv_text(t, ch), units={"nope": "um"})["units.nope"]
    assert "time unit" in refused(csv_text(t, ch, time_header="t [h]"))["units.t"]


def test_time_in_ms_and_semicolons():
    t, ch = sine_record()
    text = csv_text(t * 1000.0, ch, time_header="t [ms]").replace(",", ";")
    m = ms.read_csv(text.encode(), omega_L=WL, omega_H=WH)
    assert m.sample_rate == pytest.approx(FS, rel=1e-6)


def test_channel_map_renames_ignores_and_refuses():
    t, ch = sine_record()
    user = {"probe A": ch["HP_turbine_disc.x"], "probe B": ch["HP_turbine_disc.y"], "temperature": t * 0 + 300}
    text = csv_text(t, user, units={"temperature": "um"})
    m = ms.read_csv(text.encode(), omega_L=WL, omega_H=WH,
                     channel_map={"probe A": "HP_turbine_disc.x", "probe B": "HP_turbine_disc.y", "temperature": None})
    assert m.channel_names == ["HP_turbine_disc.x", "HP_turbine_disc.y"]
    errs = refused(text, channel_map={"probe A": "HP_turbine_disc.x", "probe B": "HP_turbine_disc.y"})
    assert "not a model channel" in errs["channels.temperature"] and "channel_map" in errs["channels.temperature"]
    errs = refused(text, channel_map={"probe A": "HP_turbine_disc.x", "probe B": "HP_turbine_disc.x",
                                      "temperature": None})
    assert "already is" in errs["channels.probe B"]
    errs = refused(text, channel_map={"probe Z": "HP_turbine_disc.x"})
    assert "no column 'probe Z'" in errs["channel_map.probe Z"]
    errs = refused(text, channel_map={"probe A": "HP_turbine_disc.z", "probe B": "HP_turbine_disc.y",
                                      "temperature": None})
    assert "not a model channel" in errs["channels.probe A"]


def test_needs_an_orbit_pair():
    t, ch = sine_record(channels=("HP_turbine_disc.x", "LP_turbine_disc.y"))
    assert "both x and y" in refused(csv_text(t, ch))["channels"]


def test_time_must_increase():
    t, ch = sine_record()
    t = t.copy()
    t[1200], t[1201] = t[1201], t[1200]
    errs = refused(csv_text(t, ch))
    # file line = data index + 2 (the header is line 1)
    assert "csv.row 1203" in errs and "must increase" in errs["csv.row 1203"]


def test_sampling_must_be_uniform():
    t, ch = sine_record()
    t = t.copy()
    t[2000:] += 0.3 / FS
    errs = refused(csv_text(t, ch))
    assert "csv.row 2002" in errs and "uniform sampling" in errs["csv.row 2002"]


def test_gaps_refused_or_channel_dropped():
    t, ch = sine_record(channels=("HP_turbine_disc.x", "HP_turbine_disc.y", "LP_turbine_disc.x"))
    text = csv_text(t, ch).splitlines()
    cells = text[101].split(",")
    cells[3] = ""                                 # LP_turbine_disc.x, line 102
    text[101] = ",".join(cells)
    text[301] = text[301].rsplit(",", 1)[0] + ",nan"
    text = "\n".join(text)
    errs = refused(text)
    assert "2 empty or non-finite cells" in errs["channels.LP_turbine_disc.x"]
    assert "csv.row 102" in errs["channels.LP_turbine_disc.x"] and "gaps=drop" in errs["channels.LP_turbine_disc.x"]
    m = ms.read_csv(text.encode(), omega_L=WL, omega_H=WH, gaps="drop")
    assert m.channel_names == ["HP_turbine_disc.x", "HP_turbine_disc.y"]
    assert any("LP_turbine_disc.x" in w and "dropped" in w for w in m.warnings)
    no_time = text.replace(text.splitlines()[50].split(",")[0] + ",", ",", 1)
    assert "time column may have no gaps" in refused(no_time)["t"]
    assert "must be one of" in refused(text, gaps="interpolate")["gaps"]


def test_malformed_rows_named():
    t, ch = sine_record()
    lines = csv_text(t, ch).splitlines()
    lines[10] = lines[10] + ",7"
    assert "4 fields; the header has 3" in refused("\n".join(lines))["csv.row 11"]
    lines = csv_text(t, ch).splitlines()
    lines[20] = lines[20].replace(lines[20].split(",")[1], "abc", 1)
    assert "'abc' is not a number" in refused("\n".join(lines))["csv.row 21"]


def test_header_errors():
    t, ch = sine_record()
    text = csv_text(t, ch)
    assert "no time column" in refused(text.replace("t [s]", "when [s]", 1))["csv.header"]
    dup = text.replace("HP_turbine_disc.y [um]", "HP_turbine_disc.x [um]", 1)
    assert "appears twice" in refused(dup)["csv.header"]
    assert "no header" in refused("# only a comment\n\n")["file"]
    assert "no data rows" in refused(text.splitlines()[0] + "\n")["file"]
    assert "UTF-8" in refused(b"t [s],x\n\xff\xfe1,2\n")["file"]


def test_sample_rate_bounds():
    t, ch = sine_record(n=4000, fs=300.0)            # 2X of 240 rad/s = 76 Hz; 5 x = 382 Hz
    errs = refused(csv_text(t, ch))
    assert "too low" in errs["sample_rate"] and "382" in errs["sample_rate"]
    t, ch = sine_record(n=2000, fs=2e6)
    assert "exceeds the limit" in refused(csv_text(t, ch))["sample_rate"]


def test_record_length_bounds():
    t, ch = sine_record(n=500)
    assert "at least 1024" in refused(csv_text(t, ch))["t"]
    t, ch = sine_record(n=1100, fs=FS)               # 0.275 s = 8.8 revolutions at 200 rad/s
    assert "revolutions" in refused(csv_text(t, ch))["t"]


def test_speed_rules():
    t, ch = sine_record()
    text = csv_text(t, ch)
    assert "missing" in refused(text, omega_L=None)["operating.omega_L"]
    assert "outside" in refused(text, omega_H=0.0)["operating.omega_H"]
    assert "outside" in refused(text, omega_H=24000.0)["operating.omega_H"]
    with_speed = csv_text(t, ch, extra={"omega_L [rpm]": np.full(t.size, WL * 60 / (2 * math.pi))})
    assert "give it once" in refused(with_speed)["operating.omega_L"]
    assert "rad/s, rpm" in refused(with_speed.replace("[rpm]", "[deg/s]"), omega_L=None)["units.omega_L"]


def test_speed_channels_cut_the_longest_constant_segment():
    t, ch = sine_record(n=8000)
    rpm_H = np.full(t.size, WH * 60 / (2 * math.pi))
    rpm_H[:1500] *= np.linspace(0.8, 1.0, 1500)          # run-up, then steady
    rpm_H[7000:] *= 1.03                                 # a step at the end
    rng = np.random.default_rng(0)
    extra = {"omega_L [rpm]": WL * 60 / (2 * math.pi) * (1 + 5e-4 * rng.standard_normal(t.size)),
             "omega_H [rpm]": rpm_H}
    m = ms.read_csv(csv_text(t, ch, extra=extra).encode())
    segment = m.source["segment"]
    assert 1300 <= int(segment["first_row"].split()[-1]) - 2 <= 1700     # within 1 % (block means)
    assert 6900 <= int(segment["last_row"].split()[-1]) - 2 <= 7000
    assert m.omega_H == pytest.approx(WH, rel=2e-3) and m.omega_L == pytest.approx(WL, rel=1e-3)
    assert m.t.size == segment["samples"] and any("constant-speed" in w for w in m.warnings)
    # in rad/s, without a unit (rad/s is the default)
    m2 = ms.read_csv(csv_text(t, ch, extra={"omega_L": np.full(t.size, WL), "omega_H": np.full(t.size, WH)}).encode())
    assert m2.omega_H == pytest.approx(WH) and m2.t.size == t.size
    # no segment long enough: a steady ramp of 10 % over the record
    ramp = {"omega_L": np.full(t.size, WL), "omega_H": WH * np.linspace(0.95, 1.05, t.size)}
    assert "constant speed" in refused(csv_text(t, ch, extra=ramp), omega_L=None, omega_H=None)["segment"]
    gap = {"omega_L": np.full(t.size, WL), "omega_H": np.where(np.arange(t.size) == 9, np.nan, WH)}
    assert "may have no gaps" in refused(csv_text(t, ch, extra=gap), omega_L=None, omega_H=None)["channels.omega_H"]


def test_value_rules():
    t, ch = sine_record()
    assert "check the unit" in refused(csv_text(t, ch, unit="mm"))["channels.HP_turbine_disc.x"]
    ch["HP_turbine_disc.y"] = np.full(t.size, 3.0)
    assert "dead or disconnected" in refused(csv_text(t, ch))["channels.HP_turbine_disc.y"]


def test_size_limits_are_their_own_error():
    t, ch = sine_record()
    text = csv_text(t, ch)
    small = ms.Limits(max_bytes=1000)
    with pytest.raises(ms.MeasurementTooLarge, match="bytes"):
        ms.read_csv(text.encode(), omega_L=WL, omega_H=WH, limits=small)
    with pytest.raises(ms.MeasurementTooLarge, match="data rows"):
        ms.read_csv(text.encode(), omega_L=WL, omega_H=WH, limits=ms.Limits(max_samples=3000))
    with pytest.raises(ms.MeasurementTooLarge, match="columns"):
        ms.read_csv(text.encode(), omega_L=WL, omega_H=WH, limits=ms.Limits(max_channels=2))


def test_offsets_ac_blank_the_means():
    t, ch = sine_record()
    fp = ms.read_csv(csv_text(t, ch).encode(), omega_L=WL, omega_H=WH, offsets="ac").fingerprint()
    assert fp["HP_turbine_disc.x.mean"] is None and fp["HP_turbine_disc.x.rms"] > 0


def npz_bytes(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def test_npz_round_trip_and_errors():
    t, ch = sine_record()
    si = {k: v * 1e-6 for k, v in ch.items()}
    m = ms.read_file(npz_bytes(t=t, **si, omega_L=np.array(WL), omega_H=np.array(WH)), filename="rig.npz")
    assert m.source["format"] == "npz" and m.source["filename"] == "rig.npz"
    assert m.fingerprint()["HP_turbine_disc.x.1X_H_amp"] == pytest.approx(50e-6, rel=0.01)
    with_units = ms.read_file(npz_bytes(t=t, **ch, units=np.array(json.dumps({k: "um" for k in ch}))),
                          omega_L=WL, omega_H=WH)
    x = "HP_turbine_disc.x"
    assert with_units.channels[x][0] == pytest.approx(m.channels[x][0])
    assert "16 samples" in refused(npz_bytes(t=t, **dict(si, **{"HP_turbine_disc.y": np.zeros(16)})))[
        "npz.HP_turbine_disc.y"]
    assert "1-D" in refused(npz_bytes(t=t, **dict(si, **{"HP_turbine_disc.y": np.zeros((2, t.size))})))[
        "npz.HP_turbine_disc.y"]
    assert "object arrays" in refused(_pickled_npz(t, si))["file"]
    assert "not a valid NPZ" in refused(b"PK\x03\x04 broken")["file"]
    assert "given both" in refused(npz_bytes(t=t, **si, omega_L=np.array(WL)))["npz.omega_L"]


def _pickled_npz(t, si) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, t=t, **si, meta=np.array([{"a": 1}], dtype=object))
    return buf.getvalue()


# =============================================================================== library and distance
def test_grid_validation():
    assert len(dg.hypotheses(dg.parse_grid(None))) == 1 + 16 + 5 + 20
    assert len(dg.hypotheses(dg.parse_grid(TEST_GRID))) == 1 + 9 + 3 + 6
    for grid, path in [({"rub": {"gap": []}}, "grid.rub.gap"), ({"rub": {"gap": [-1.0]}}, "grid.rub.gap"),
                       ({"rub": {"k_p1_ratio": [0.0]}}, "grid.rub.k_p1_ratio"),
                       ({"families": ["worn"]}, "grid.families"),
                       ({"pedestal": "bearing2"}, "grid.pedestal"), ({"speed": 1}, "grid.speed"),
                       ({"loose": {"k_p1_ratio": list(np.linspace(0, 1, 20)),
                                   "delta_1": list(np.linspace(1e-5, 1e-4, 20))}}, "grid")]:
        with pytest.raises(ScenarioError) as info:
            dg.parse_grid(grid)
        assert path in errors_of(info.value), grid


def test_hypothesis_scenarios_and_imbalance_rule():
    base = dg.base_scenario(WL, WH)
    rub = dg.hypothesis_scenario(base, dg.Hypothesis("rub", (("gap", 1.7e-5),)), (6e-6, 1.3e-5))
    assert rub["faults"]["rub"]["gap_L"] == rub["faults"]["rub"]["gap_H"] == 1.7e-5
    assert rub["imbalance"]["e_L"] >= dg.NOMINAL_E and rub["imbalance"]["e_H"] >= 1.3e-5
    loose = dg.hypothesis_scenario(base, dg.Hypothesis("loose", (("k_p1_ratio", 0.1), ("delta_1", 3e-5))),
                                   (6e-6, 1.3e-5), pedestal="bearing1")
    assert loose["faults"]["looseness"]["k_p1"] == pytest.approx(0.1 * 250e6)
    assert loose["faults"]["looseness"]["pedestal"] == "bearing1"
    assert loose["imbalance"]["e_L"] == pytest.approx(6e-6, rel=0.03)


def test_imbalance_step_is_exact_for_a_linear_response():
    measured = {"omega_L": WL, "omega_H": WH, "HP_turbine_disc.x.1X_H_amp": 3.0e-5,
                "LP_turbine_disc.x.1X_L_amp": 1.0e-6}

    def linear(e):   # amplitude proportional to e
        return {"HP_turbine_disc.x.1X_H_amp": 2.0 * e[1], "LP_turbine_disc.x.1X_L_amp": 0.25 * e[0]}

    e0 = dg.imbalance_step(measured, [])
    e1 = dg.imbalance_step(measured, [(e0, linear(e0))])
    assert e1[1] == pytest.approx(1.5e-5, rel=0.012) and e1[0] == pytest.approx(4e-6, rel=0.012)
    e2 = dg.imbalance_step(measured, [(e0, linear(e0)), (e1, linear(e1))])
    assert e2 == pytest.approx(e1, rel=0.012)
    with pytest.raises(ScenarioError, match="imbalance fit needs"):
        dg.imbalance_step({"omega_L": WL, "omega_H": WH}, [(e0, linear(e0))])


def test_distance_is_normalised_and_uses_shared_features_only():
    t, ch = sine_record()
    fp = ms.read_csv(csv_text(t, ch).encode(), omega_L=WL, omega_H=WH).fingerprint()
    assert dg.distance(fp, fp) == 0.0
    other = dict(fp, **{"HP_turbine_disc.x.rms": fp["HP_turbine_disc.x.rms"] * 1e3,
                        "HP_turbine_disc.x.mean": 1.0})
    d = dg.distance(fp, other)
    assert 0.0 < d <= dg.RHO_CAP
    assert {t.key for t in dg.feature_terms(fp, other)} <= {k for k, v in fp.items() if v is not None}
    assert dg.distance({"omega_L": WL}, fp) == math.inf


def test_a_hypothesis_ranks_by_its_members_mean_distance_and_its_severity_range_spans_the_ties():
    """An ensemble's D is its members' mean with their spread; one lucky member does not win.
    The severity range runs from the grid neighbour below the least tied value to the one above
    the largest (the grid's ends where there is none)."""
    t, ch = sine_record()
    fp = ms.read_csv(csv_text(t, ch).encode(), omega_L=WL, omega_H=WH).fingerprint()

    def off(factor):    # the measured fingerprint with every line amplitude scaled
        return dict(fp, **{k: v * factor for k, v in fp.items() if k.endswith("_amp") and v is not None})

    grid = dg.parse_grid({"loose": {"k_p1_ratio": [0.0], "delta_1": [2e-5, 3e-5, 5e-5, 7e-5]}})
    loose = [dg.Hypothesis("loose", (("k_p1_ratio", 0.0), ("delta_1", d))) for d in (2e-5, 3e-5, 5e-5, 7e-5)]
    # D: lucky 0, 0.57, 0.57 (mean 0.38); steady 0.07; tied 0.11 (within the margin); far 0.38
    lucky, steady, tied, far = [fp, off(8.0), off(8.0)], [off(1.3)] * 3, [off(1.5)] * 3, [off(4.0)] * 3
    out = dg.rank(fp, list(zip(loose, (lucky, steady, tied, far))), grid)
    by_label = {e["label"]: e for e in out["ranking"]}
    d_lucky = [dg.distance(fp, m) for m in lucky]
    assert by_label[loose[0].label]["distance"] == pytest.approx(sum(d_lucky) / 3)
    assert by_label[loose[0].label]["distance_sd"] == pytest.approx(statistics.stdev(d_lucky))
    assert by_label[loose[0].label]["members"] == 3 and by_label[loose[1].label]["distance_sd"] == 0.0
    assert out["best"]["label"] == loose[1].label            # not the member at distance 0
    delta = out["severity"]["params"]["delta_1"]
    assert delta["within_margin"] == [3e-5, 5e-5] and delta["range"] == [2e-5, 7e-5] and delta["identified"]
    assert out["severity"]["params"]["k_p1_ratio"]["range"] == [0.0, 0.0]
    # no shared feature: D is infinite, and its spread 0 rather than undefined
    speeds_only = {"omega_L": WL, "omega_H": WH}
    nothing = dg.rank(speeds_only, [(loose[1], steady)], grid)["best"]
    assert nothing["distance"] == math.inf and nothing["distance_sd"] == 0.0
    # a single fingerprint is a one-member ensemble
    single = dg.rank(fp, [(loose[1], off(1.3))], grid)["best"]
    assert (single["members"], single["distance_sd"]) == (1, 0.0)
    assert single["distance"] == pytest.approx(by_label[loose[1].label]["distance"])


def test_library_hypotheses_run_as_ensembles():
    base = dg.base_scenario(WL, WH)
    for h in dg.hypotheses(dg.parse_grid(TEST_GRID)):
        assert dg.hypothesis_scenario(base, h, (1e-5, 1e-5))["simulation"]["ensemble"]["size"] == dg.LIBRARY_MEMBERS
    wide = dg.base_scenario(WL, WH, {"ensemble": {"size": 6}})
    assert dg.hypothesis_scenario(wide, dg.Hypothesis("healthy"), (1e-5, 1e-5))["simulation"]["ensemble"]["size"] == 6


def test_ranking_names_the_families_still_without_a_finished_simulation():
    """After 1 of 4 hypotheses the first family is only the first computed: the ranking says
    which families of the library wait, and none once each has a finished simulation."""
    t, ch = sine_record()
    fp = ms.read_csv(csv_text(t, ch).encode(), omega_L=WL, omega_H=WH).fingerprint()
    library = [dg.Hypothesis("healthy"), dg.Hypothesis("rub", (("gap", 2e-5),)),
               dg.Hypothesis("rub", (("gap", 3e-5),)), dg.Hypothesis("loose", (("k_p1_ratio", 0.0), ("delta_1", 5e-5)))]
    grid = dg.parse_grid(None)
    first = dg.rank(fp, [(h, fp if i == 0 else None) for i, h in enumerate(library)], grid)
    assert (first["n_finished"], first["families_waiting"]) == (1, ["rub", "loose"])
    one_each = dg.rank(fp, [(h, fp if i in (0, 1, 3) else None) for i, h in enumerate(library)], grid)
    assert (one_each["n_finished"], one_each["families_waiting"]) == (3, [])


# =============================================================================== hold-out diagnosis
RUNNER = driver.cached_runner()
GRID = dg.parse_grid(TEST_GRID)

#: family -> (severity, (e_L, e_H), speed drift, initial offset [m], noise seed, speed columns)
HOLDOUTS = {
    "healthy": ({}, (1.1e-5, 0.95e-5), +0.005, 5e-7, 1, False),
    "loose": ({"k_p1_ratio": 0.0, "delta_1": 4.2e-5}, (0.95e-5, 1.15e-5), -0.005, -7e-7, 2, True),
    "rub": ({"gap": 1.7e-5}, (1.2e-5, 1.05e-5), +0.005, 8e-7, 3, False),
    "loose_rub": ({"k_p1_ratio": 0.0, "delta_1": 3.8e-5, "gap": 2.4e-5}, (1.0e-5, 1.1e-5), -0.005, -3e-7, 4, True),
}
_csv: dict[str, str] = {}


def holdout(family: str) -> str:
    if family not in _csv:
        params, e, drift, offset, seed, columns = HOLDOUTS[family]
        _csv[family] = holdout_csv(family, params, e, drift, offset, seed, columns)
    return _csv[family]


@pytest.mark.slow
@pytest.mark.parametrize("family", list(HOLDOUTS))
def test_holdout_ranks_the_right_family_first(family):
    params, _, _, _, _, columns = HOLDOUTS[family]
    text = holdout(family)
    assert text.startswith("t [s],LP_turbine_disc.x [um]")
    measurement = parse_upload(text, columns)
    assert measurement.channel_names == sorted(SENSORS)
    assert measurement.omega_L == pytest.approx(STATED[0], rel=1e-3)
    result = driver.diagnose(measurement.fingerprint(), GRID, RUNNER)
    ranked = [(e["label"], round(e["distance"], 3)) for e in result["ranking"][:5]]
    assert result["family"] == family, ranked
    assert result["best"]["effective_family"] == family
    assert within_severity_range(result, params), (result["severity"], ranked)
    assert result["distinguishable"], (result["indistinguishable_from"], ranked)
    assert result["confidence"] > 0.5
    assert result["deciding_features"] and result["deciding_features"][0]["contribution"] > 0
    json.dumps(result["ranking"], allow_nan=False)


def test_without_the_pedestal_and_casing_looseness_cannot_be_told_apart():
    """Only the disc probes: the loose pedestal's markers are not measured."""
    params, _, _, _, _, columns = HOLDOUTS["loose"]
    measurement = parse_upload(holdout("loose"), columns)
    discs = ms.read_arrays({"t": measurement.t,
                            **{k: v for k, v in measurement.channels.items() if "disc" in k}},
                           omega_L=measurement.omega_L, omega_H=measurement.omega_H)
    result = driver.diagnose(discs.fingerprint(), GRID, RUNNER)
    assert not result["distinguishable"]
    assert {result["family"], *result["indistinguishable_from"]} >= {"healthy", "loose"}

"""`dualrotor bode RESULT.npz`: the /bode payload of a saved result, in process (main()), on
saved results with known vectors: a constant-speed result (keyphasor from the scenario) and a
run-up result with the speed and keyphasor channels every new result stores."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dualrotor.cli import main
from signal_helpers import ResonanceRunup
from sim_core.presets import preset_dict
from sim_core.result import SimulationResult

CHANNEL = "LP_turbine_disc.x"


def _phase_error(measured, expected):
    return np.abs((np.asarray(measured) - expected + 180.0) % 360.0 - 180.0)


@pytest.fixture
def steady_npz(tmp_path):
    scenario = preset_dict("paper")
    omega = scenario["operating"]["omega_L"]
    t = scenario["simulation"]["discard"] + np.arange(5000) / scenario["simulation"]["sample_rate"]
    result = SimulationResult(t=t, channels={CHANNEL: 20e-6 * np.cos(omega * t - np.radians(70.0))},
                              scenario=scenario)
    path = tmp_path / "steady.npz"
    path.write_bytes(result.to_npz_bytes())
    return path


@pytest.fixture
def runup_npz(tmp_path):
    ramp = ResonanceRunup(duration=4.0, sample_rate=5000.0, angle0=0.4)
    scenario = preset_dict("paper")
    result = SimulationResult(t=ramp.t, channels={CHANNEL: ramp.x, "speed_L": ramp.speed, "keyphasor_L": ramp.pulse},
                              scenario=scenario)
    path = tmp_path / "runup.npz"
    path.write_bytes(result.to_npz_bytes())
    return path, ramp


# a constant-speed sinusoid: the angle-domain DFT of whole cycles is exact (1e-6, 1e-3 deg)
def test_bode_json_of_a_constant_speed_result(steady_npz, capsys):
    assert main(["bode", str(steady_npz), "--channel", CHANNEL, "--rotor", "LP", "--order", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["rotor"] == "LP" and data["keyphasor"]["source"] == "constant speed"
    np.testing.assert_allclose(data["amplitude"], 20e-6, rtol=1e-6)
    np.testing.assert_allclose(data["amplitude_um_pk_pk"], 40.0, rtol=1e-6)
    assert _phase_error(data["phase_lag_deg"], 70.0).max() < 1e-3
    assert data["units"]["phase_lag_deg"] == "deg" and "phase lag" in data["phase_convention"]


# the run-up's speed channel integrated, its pulses fixing the phase (as the API test, 2 % / 1 deg)
def test_bode_table_and_json_of_a_runup_result(runup_npz, capsys):
    path, ramp = runup_npz
    assert main(["bode", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["keyphasor"]["source"] == "speed channel"
    speed = np.interp(data["time_s"], ramp.t, ramp.speed)
    np.testing.assert_allclose(data["amplitude"], ramp.amplitude(speed), rtol=0.02)
    assert _phase_error(data["phase_lag_deg"], ramp.phase_lag_deg(speed)).max() < 1.0
    assert main(["bode", str(path)]) == 0
    table = capsys.readouterr().out.splitlines()
    assert "speed [rpm]" in table[1] and "um pk-pk" in table[1] and len(table) == 2 + data["n_points"] + 1


@pytest.mark.parametrize("flags, named", [
    (["--order", "0.37"], "--order"),
    (["--channel", "HP_turbine_disc.x"], "--channel"),
    (["--revolutions", "0"], "--revolutions"),
])
def test_bad_options_exit_2_naming_the_option(steady_npz, capsys, flags, named):
    status = main(["bode", str(steady_npz), *flags])
    assert status == 2 and capsys.readouterr().err.startswith(f"error: {named}")


def test_an_unreadable_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    assert main(["bode", str(bad)]) == 2 and "FILE" in capsys.readouterr().err

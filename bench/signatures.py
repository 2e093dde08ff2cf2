"""Time sim_core.signatures on a 2 s, 10 kHz result (target: fingerprint well under 50 ms).

    python bench/signatures.py                 # synthetic result with every channel
    python bench/signatures.py result.npz      # a stored SimulationResult

Prints the best and median wall time of amplitude_spectrum (one channel) and fingerprint.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim_core import signatures as sg  # noqa: E402
from sim_core.result import SimulationResult  # noqa: E402

SAMPLE_RATE = 10_000.0   # [Hz]
DURATION = 2.0           # [s]
REPEATS = 30


def synthetic_result(omega_L: float = 200.0, omega_H: float = 240.0) -> SimulationResult:
    rng = np.random.default_rng(0)
    t = np.arange(int(SAMPLE_RATE * DURATION)) / SAMPLE_RATE
    channels = {}
    for station in sg.STATIONS:
        z = 2e-5 * np.exp(1j * omega_L * t) + 8e-6 * np.exp(1j * (omega_H * t + 1.0))
        channels[f"{station}.x"] = z.real + 1e-8 * rng.standard_normal(t.size)
        channels[f"{station}.y"] = z.imag + 1e-8 * rng.standard_normal(t.size)
    contacts = (np.mod(omega_L * t, 2 * math.pi) < 0.6).astype(float)
    for rotor in sg.ROTORS:
        channels[f"rub_{rotor}.contacts"] = contacts
        channels[f"rub_{rotor}.force"] = 50.0 * contacts
    blades = {"blades": {"count": 8}}
    scenario = {"operating": {"omega_L": omega_L, "omega_H": omega_H},
                "simulation": {"sample_rate": SAMPLE_RATE},
                "structure": {"LP": {"turbine_disc": blades}, "HP": {"turbine_disc": blades},
                              "bearings": {"balls": {"n_balls": 8}}}}
    return SimulationResult(t=t, channels=channels, scenario=scenario)


def wall_times_ms(action, repeats: int = REPEATS) -> tuple[float, float]:
    action()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        times.append(1e3 * (time.perf_counter() - start))
    return min(times), float(np.median(times))


def main() -> None:
    result = SimulationResult.from_npz(sys.argv[1]) if len(sys.argv) > 1 else synthetic_result()
    signal = result.channels["LP_turbine_disc.x"]
    print(f"{signal.size} samples at {result.sample_rate:g} Hz")
    for name, action in (("amplitude_spectrum", lambda: sg.amplitude_spectrum(signal, result.sample_rate)),
                         ("fingerprint", lambda: sg.fingerprint(result))):
        best, median = wall_times_ms(action)
        print(f"{name:20s} best {best:7.2f} ms   median {median:7.2f} ms")


if __name__ == "__main__":
    main()

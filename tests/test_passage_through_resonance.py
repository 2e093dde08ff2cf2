"""Passage through a critical speed at constant angular acceleration: the single-mode
(Jeffcott) reference that a run-up simulation is judged against.

Classical result: F. M. Lewis, "Vibration during acceleration through a critical speed",
Trans. ASME 54 (1932) 253-261.  A rotor accelerated through its critical does not reach
the steady resonance amplitude, and its peak comes later (at a higher speed) the faster
the ramp.  Since Lewis the passage is described by the non-dimensional acceleration
``lambda = alpha / omega_n^2`` and the damping ratio ``zeta``, which combine into
``kappa = zeta / sqrt(lambda)`` (e.g. R. Markert, M. Seidler, "Analytically based estimation
of the maximum amplitude during passage through resonance", Int. J. Solids Struct. 38
(2001) 1975-1992).  For small ``lambda`` the resonant envelope obeys, with the detuning
``lambda s`` (``s`` the time from the critical)::

    b' = -(zeta + i lambda s) b - i / 2,     |z| ~ |b|   (in units of the eccentricity e)

whose peak scales as ``sqrt(lambda) |b|max = G(kappa)``, ``(Omega_peak - 1) / sqrt(lambda) =
H(kappa)``: without damping Lewis's Fresnel-integral result ``G(0) = sqrt(pi) / 2 * 1.6556``
(the largest distance on the Cornu spiral from its start) and ``H(0) = 1.2172 sqrt(pi)``; with
strong damping ``G -> 1 / (2 kappa)``, the steady peak 1 / (2 zeta).

Here the Jeffcott rotor itself, in time ``tau = omega_n t`` and ``z = (x + i y) / e``::

    z'' + 2 zeta z' + z = (theta'^2 - i theta'') exp(i theta),   theta' = Omega_0 + lambda tau

(the imbalance force with its angular-acceleration term), is integrated directly by RK4 with
64 steps per natural period from the steady response at Omega_0 = 0.7 to Omega = 1.5, and its
peak is compared with that envelope theory.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from scipy.special import fresnel

START_SPEED, END_SPEED = 0.7, 1.5          # [omega_n]
STEPS_PER_PERIOD = 64
LAMBDAS = (1e-4, 3e-4, 1e-3, 3e-3, 1e-2)   # alpha / omega_n^2 [-]
ZETAS = (0.0, 0.01)
#: the envelope keeps only the resonant forward term; the off-resonant rest of the steady
#: response at Omega = 1, Omega^2 / (1 - Omega^2) - 1 / (2 (1 - Omega)) -> -3/4, bounds what
#: it drops [e]; the next order grows like sqrt(lambda) (measured <= 0.25 sqrt(lambda) [e])
NON_RESONANT = 0.75
NEXT_ORDER = 0.5
#: the delay of the peak (Omega_peak - 1) agrees to 3 % (measured: 0.3 % undamped, 2 % at
#: zeta = 1 %, where the steady peak itself sits at 1 / sqrt(1 - 2 zeta^2), not at 1)
DELAY_RTOL = 0.03


def jeffcott_peak(lam: float, zeta: float, steps_per_period: int = STEPS_PER_PERIOD) -> tuple[float, float]:
    """(max |z| [e], speed at that maximum [omega_n]) of the direct RK4 integration."""
    dt = 2.0 * math.pi / steps_per_period
    w0 = START_SPEED
    H = w0**2 / (1.0 - w0**2 + 2j * zeta * w0)        # steady response at the start speed
    z, v, t = H, 1j * w0 * H, 0.0

    def acc(t: float, z: complex, v: complex) -> complex:
        speed = w0 + lam * t
        return (speed * speed - 1j * lam) * cmath.exp(1j * (w0 * t + 0.5 * lam * t * t)) - 2 * zeta * v - z

    best, t_best = abs(z), 0.0
    for _ in range(math.ceil((END_SPEED - w0) / lam / dt)):
        a1 = acc(t, z, v)
        z2, v2 = z + 0.5 * dt * v, v + 0.5 * dt * a1
        a2 = acc(t + 0.5 * dt, z2, v2)
        z3, v3 = z + 0.5 * dt * v2, v + 0.5 * dt * a2
        a3 = acc(t + 0.5 * dt, z3, v3)
        z4, v4 = z + dt * v3, v + dt * a3
        a4 = acc(t + dt, z4, v4)
        z += dt / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
        v += dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        t += dt
        if abs(z) > best:
            best, t_best = abs(z), t
    return best, w0 + lam * t_best


def envelope_peak(lam: float, zeta: float, start_speed: float = START_SPEED) -> tuple[float, float]:
    """(max |b| [e], speed at it [omega_n]) of the classical envelope equation, solved in
    closed form, in the scaled time sigma = s sqrt(lambda) (beta = sqrt(lambda) b,
    beta' = -(kappa + i sigma) beta - i/2, Phi(u) = kappa u + i u^2 / 2)::

        beta(sigma) = exp(-Phi(sigma)) [beta_0 exp(Phi(sigma_0)) - i/2 int_sigma_0^sigma exp(Phi(u)) du]

    by the trapezoidal rule on a 0.002 grid (integrand frequency |u| <= 60: error < 1e-5),
    from the quasi-steady beta_0 = -i / (2 (kappa + i sigma_0)) at ``start_speed``."""
    root = math.sqrt(lam)
    kappa = zeta / root
    sigma0, sigma1 = (start_speed - 1.0) / root, (END_SPEED - 1.0) / root
    sigma = np.arange(sigma0, sigma1, 0.002)
    phi = kappa * (sigma - sigma1) + 0.5j * sigma**2          # shifted by kappa sigma_1: no overflow
    e = np.exp(phi)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (e[1:] + e[:-1]) * np.diff(sigma))])
    beta = (-0.5j / (kappa + 1j * sigma0) * e[0] - 0.5j * integral) / e
    k = int(np.argmax(np.abs(beta)))
    return float(abs(beta[k]) / root), float(1.0 + root * sigma[k])


@pytest.fixture(scope="module")
def peaks() -> dict[tuple[float, float], tuple[float, float]]:
    return {(zeta, lam): jeffcott_peak(lam, zeta) for zeta in ZETAS for lam in LAMBDAS}


@pytest.mark.parametrize("zeta", ZETAS)
def test_faster_ramps_lower_and_delay_the_peak(peaks, zeta):
    amplitude, speed = np.array([peaks[zeta, lam] for lam in LAMBDAS]).T
    assert np.all(np.diff(amplitude) < 0)
    assert np.all(np.diff(speed) > 0)
    assert np.all(speed > 1.0)
    if zeta > 0:
        assert np.all(amplitude < 1.0 / (2 * zeta))      # never the steady resonance peak


@pytest.mark.parametrize("zeta", ZETAS)
@pytest.mark.parametrize("lam", LAMBDAS)
def test_peak_follows_the_classical_envelope_theory(peaks, zeta, lam):
    amplitude, speed = peaks[zeta, lam]
    env_amplitude, env_speed = envelope_peak(lam, zeta)
    assert abs(amplitude - env_amplitude) <= NON_RESONANT + NEXT_ORDER * math.sqrt(lam)
    assert (speed - 1.0) / (env_speed - 1.0) == pytest.approx(1.0, rel=DELAY_RTOL)


def test_undamped_envelope_is_lewis_fresnel_result():
    """The reference itself: without damping, sqrt(lambda) max|b| and the delay of the peak
    over sqrt(lambda) are the Fresnel constants, for any lambda, when the passage starts far
    below the critical (sigma_0 = -400: the start's 1 / sigma_0 tail is < 1e-3)."""
    v = np.linspace(-10.0, 10.0, 200_001)
    S, C = fresnel(v)
    cornu = np.abs((C + 0.5) + 1j * (S + 0.5))
    g0, h0 = 0.5 * math.sqrt(math.pi) * cornu.max(), math.sqrt(math.pi) * v[np.argmax(cornu)]
    assert g0 == pytest.approx(1.467, abs=1e-3) and h0 == pytest.approx(2.157, abs=1e-3)
    for lam in (1e-4, 1e-2):
        # a notional start speed: the envelope depends on it only through sigma_0
        amplitude, speed = envelope_peak(lam, 0.0, start_speed=1.0 - 400.0 * math.sqrt(lam))
        assert amplitude * math.sqrt(lam) == pytest.approx(g0, rel=1e-3)
        assert (speed - 1.0) / math.sqrt(lam) == pytest.approx(h0, rel=1e-3)


def test_slow_ramp_with_strong_damping_reaches_the_steady_peak():
    """kappa = 5 (zeta = 5 %, lambda = 1e-4): the passage is quasi-steady, the peak is the
    steady 1 / (2 zeta sqrt(1 - zeta^2)) = 10.01 within 2 % (the envelope theory's
    G(kappa) 2 kappa -> 1 as kappa -> oo; at kappa = 5 the lag costs ~1 %)."""
    amplitude, speed = jeffcott_peak(1e-4, 0.05)
    assert amplitude == pytest.approx(1.0 / (2 * 0.05 * math.sqrt(1 - 0.05**2)), rel=0.02)
    assert speed == pytest.approx(1.0, abs=0.02)


def test_rk4_step_is_converged():
    """Halving the step moves the peak by < 1e-4 relative (RK4's amplitude error per step
    ~ (omega dt)^6 / 144 ~ 6e-9 over 8000 steps), so the comparisons above test the
    physics, not the step."""
    coarse, fine = jeffcott_peak(1e-3, 0.01), jeffcott_peak(1e-3, 0.01, 2 * STEPS_PER_PERIOD)
    assert coarse[0] == pytest.approx(fine[0], rel=1e-4)
    assert coarse[1] == pytest.approx(fine[1], abs=1e-3)

"""Rotor speeds and rotation angles of a scenario's speed profile, in closed form
(docs/model.md section 17).

A profile is knots ``t_k`` with speeds ``w_k`` per rotor, linear in between and constant after
the last knot (``operating.profile``: constant, ramp or table, :meth:`Operating.profile_speeds`).
A piecewise-linear speed has a piecewise-quadratic angle::

    theta(t) = theta_k + w_k (t - t_k) + alpha_k (t - t_k)^2 / 2,   alpha_k = (w_{k+1} - w_k) / (t_{k+1} - t_k)

with ``theta(0) = 0`` (the keyphasor mark: a phase-0 imbalance points along +x) and
``theta_{k+1} = theta_k + (w_k + w_{k+1}) (t_{k+1} - t_k) / 2`` exactly.  Every rotating angle of
the model (bearing cages, first blades, imbalances) has a speed linear in the two rotor
speeds, so it is a piecewise-quadratic of the same knots: :func:`angle_table` gives the
kernel each angle's value, speed and acceleration at every knot.  The keyphasor events
(:func:`keyphasor_events`) are the instants a rotor's angle passes a whole turn, from the
quadratic's roots: exact, whatever the sample rate.
"""

from __future__ import annotations

import math

import numpy as np

from .scenario import Operating

#: the rotors of a profile, in the order of :meth:`Operating.profile_speeds`
PROFILE_ROTORS = ("L", "H")


class RotorProfile:
    """One rotor's speed against time: knots ``t`` [s] and speeds ``w`` [rad/s]."""

    def __init__(self, t, w):
        self.t = np.asarray(t, float)
        self.w = np.asarray(w, float)
        dt = np.diff(self.t)
        # acceleration of each segment; 0 after the last knot (the speed holds) [rad/s^2]
        self.alpha = np.append(np.diff(self.w) / dt, 0.0) if dt.size else np.zeros(1)
        self.theta = np.concatenate([[0.0], np.cumsum(0.5 * (self.w[1:] + self.w[:-1]) * dt)])

    def segment(self, t: np.ndarray) -> np.ndarray:
        """Index of the knot that starts the segment holding each time (the last knot after it)."""
        return np.clip(np.searchsorted(self.t, np.asarray(t, float), side="right") - 1, 0, self.t.size - 1)

    def speed(self, t) -> np.ndarray:
        """Speed [rad/s] at times t (>= 0)."""
        k = self.segment(t)
        return self.w[k] + self.alpha[k] * (np.asarray(t, float) - self.t[k])

    def angle(self, t) -> np.ndarray:
        """Rotation angle [rad] at times t, 0 at t = 0."""
        k = self.segment(t)
        tau = np.asarray(t, float) - self.t[k]
        return self.theta[k] + self.w[k] * tau + 0.5 * self.alpha[k] * tau * tau

    def events(self, t_end: float) -> np.ndarray:
        """Times [s] in [0, t_end] at which the angle passes a whole turn in the rotor's sense
        (t = 0 is the first); empty for a rotor that never turns."""
        moving = self.w[self.w != 0.0]
        if moving.size == 0:
            return np.zeros(0)
        sense = math.copysign(1.0, moving[0])
        ends = np.append(self.t[1:], max(t_end, self.t[-1]))
        out = [np.zeros(1)]
        for k in range(self.t.size):
            start, stop = self.t[k], min(ends[k], t_end)
            if start > t_end:
                break
            u0 = sense * self.theta[k]
            b, a = sense * self.w[k], sense * self.alpha[k]
            u1 = u0 + b * (stop - start) + 0.5 * a * (stop - start) ** 2
            turns = np.arange(math.floor(u0 / (2 * math.pi)) + 1, math.floor(u1 / (2 * math.pi)) + 1)
            d = 2 * math.pi * turns - u0                    # angle still to go [rad], > 0
            # the root of a tau^2 / 2 + b tau = d in the cancellation-free form
            out.append(start + 2.0 * d / (b + np.sqrt(np.maximum(b * b + 2.0 * a * d, 0.0))))
        return np.concatenate(out)


def rotor_profiles(operating, duration: float) -> dict[str, RotorProfile]:
    """:class:`RotorProfile` of rotor ``'L'`` and ``'H'`` of a validated ``Operating``."""
    t, w_L, w_H = operating.profile_speeds(duration)
    return {"L": RotorProfile(t, w_L), "H": RotorProfile(t, w_H)}


def scenario_profiles(scenario: dict) -> dict[str, RotorProfile]:
    """The rotor profiles of a result's scenario (JSON form; one stored before profiles
    existed is constant at its speeds)."""
    return rotor_profiles(Operating.model_validate(scenario["operating"]), float(scenario["simulation"]["duration"]))


def angle_table(knot_t, speeds: np.ndarray, phases: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value [rad], speed [rad/s] and acceleration [rad/s^2] of every angle at every knot.

    ``speeds[k, a]`` is angle a's speed at knot k (a linear combination of the rotor speeds
    there, so the angle is quadratic in each segment), ``phases[a]`` its value at t = 0.
    The acceleration of the last knot is 0: the speeds hold after it.
    """
    t = np.asarray(knot_t, float)
    speeds = np.asarray(speeds, float).reshape(t.size, -1)
    dt = np.diff(t)[:, None]
    angle = np.empty_like(speeds)
    angle[0] = phases
    if t.size > 1:
        angle[1:] = phases + np.cumsum(0.5 * (speeds[1:] + speeds[:-1]) * dt, axis=0)
    accel = np.zeros_like(speeds)
    accel[:-1] = np.diff(speeds, axis=0) / dt
    return angle, speeds, accel


def keyphasor_pulses(t: np.ndarray, events: np.ndarray, sample_rate: float) -> np.ndarray:
    """Once-per-turn pulse channel [-]: 1.0 on the first sample at or after each event (as a
    sampled keyphasor probe shows it), 0 elsewhere; ``t`` the sample times."""
    pulse = np.zeros(t.size)
    inside = events[(events > t[0] - 1.0 / sample_rate) & (events <= t[-1])]
    pulse[np.searchsorted(t, inside, side="left")] = 1.0
    return pulse


def profile_channels(scenario: dict, t: np.ndarray) -> dict[str, np.ndarray]:
    """``speed_L``, ``speed_H`` [rad/s] and ``keyphasor_L``, ``keyphasor_H`` [-] at sample times t."""
    fs = float(scenario["simulation"]["sample_rate"])
    out = {}
    for rotor, prof in scenario_profiles(scenario).items():
        out[f"speed_{rotor}"] = prof.speed(t)
        out[f"keyphasor_{rotor}"] = keyphasor_pulses(t, prof.events(float(t[-1])), fs)
    return out

"""Synthetic flights for the sensor and estimator tests: exact true states without JSBSim.

The aircraft flies at constant airspeed with zero sideslip and a fixed angle of attack,
level, with a scripted yaw rate (coordinated bank) through a scripted wind; the pitch
that keeps the flight level is ``atan(cos(bank) tan(alpha))``, so in banked flight the
air-velocity heading differs slightly from the body yaw, as on a real aircraft.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np

from harness.frames import G_MPS2, wrap_pi
from harness.plant.state import AircraftState

ALPHA_RAD = 0.08


def gauss_markov_wind(sigma_mps: float, tau_s: float, dt_s: float, n: int, seed: int) -> np.ndarray:
    """``(n, 3)`` first-order Gauss-Markov turbulence (m/s, NED) started stationary.

    Horizontal standard deviation ``sigma_mps`` with time constant ``tau_s``; the vertical
    axis has 0.7 of the standard deviation and a third of the time constant (a rough
    low-altitude Dryden proportion).
    """
    rng = np.random.default_rng(seed)
    sig = np.array([sigma_mps, sigma_mps, 0.7 * sigma_mps])
    a = np.exp(-dt_s / np.array([tau_s, tau_s, tau_s / 3.0]))
    out = np.empty((n, 3))
    x = rng.standard_normal(3) * sig
    for k in range(n):
        out[k] = x
        x = a * x + np.sqrt(1.0 - a * a) * sig * rng.standard_normal(3)
    return out


def fly(duration_s: float, dt_s: float = 0.05, airspeed_mps: float = 14.0,
        yaw_rate: Callable[[float], float] = lambda t: 0.0,
        wind: Callable[[float], tuple[float, float, float]] = lambda t: (0.0, 0.0, 0.0),
        yaw0_rad: float = 0.0, alt_m: float = 100.0) -> Iterator[AircraftState]:
    """True states at ``k * dt_s`` for ``k = 0 .. duration_s / dt_s``.

    ``yaw_rate(t)`` in rad/s, ``wind(t)`` the air-mass velocity (NED, blowing toward, m/s).
    Position is integrated with the trapezoidal rule of the ground velocity.
    """
    n = round(duration_s / dt_s)
    yaw = yaw0_rad
    north = east = 0.0
    prev_v = None
    prev_bank = None
    for k in range(n + 1):
        t = k * dt_s
        r = yaw_rate(t)
        bank = math.atan(airspeed_mps * r / G_MPS2)
        pitch = math.atan(math.cos(bank) * math.tan(ALPHA_RAD))
        cr, sr, cp, sp = math.cos(bank), math.sin(bank), math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
        ub, wb = airspeed_mps * math.cos(ALPHA_RAD), airspeed_mps * math.sin(ALPHA_RAD)
        air_n = cp * cy * ub + (cr * sp * cy + sr * sy) * wb
        air_e = cp * sy * ub + (cr * sp * sy - sr * cy) * wb
        air_d = -sp * ub + cr * cp * wb
        wn, we, wd = wind(t)
        v = (air_n + wn, air_e + we, air_d + wd)
        if prev_v is not None:
            north += 0.5 * (prev_v[0] + v[0]) * dt_s
            east += 0.5 * (prev_v[1] + v[1]) * dt_s
            alt_m -= 0.5 * (prev_v[2] + v[2]) * dt_s
        bank_rate = 0.0 if prev_bank is None else (bank - prev_bank) / dt_s
        yield AircraftState(
            t_s=t, north_m=north, east_m=east, alt_m=alt_m, airspeed_mps=airspeed_mps,
            groundspeed_mps=math.hypot(v[0], v[1]), vn_mps=v[0], ve_mps=v[1], vd_mps=v[2],
            heading_air_rad=wrap_pi(math.atan2(air_e, air_n)), course_rad=wrap_pi(math.atan2(v[1], v[0])),
            bank_rad=bank, bank_rate_rps=bank_rate, p_rps=0.0, q_rps=0.0, r_rps=r,
            pitch_rad=pitch, yaw_rad=wrap_pi(yaw), alpha_rad=ALPHA_RAD, beta_rad=0.0, throttle=0.5,
            wind_n_mps=wn, wind_e_mps=we, wind_d_mps=wd)
        prev_v, prev_bank = v, bank
        yaw += r * dt_s

"""Units, constants and angle conventions shared by the whole project (``docs/conventions.md``).

Local frame NED with origin at the scenario's home point; altitude positive up.
Headings and courses are clockwise from north; bank positive = right wing down.
"""

from __future__ import annotations

import math

import numpy as np

G_MPS2: float = 9.80665
FT_PER_M: float = 1.0 / 0.3048
M_PER_FT: float = 0.3048
KTS_PER_MPS: float = 1.0 / 0.514444


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    wrapped = (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
    # just below -pi the modulo rounds up to 2 pi and the result to +pi: fold it back
    return wrapped if wrapped < math.pi else -math.pi


def wrap_pi_array(angle_rad: np.ndarray) -> np.ndarray:
    """Vectorised :func:`wrap_pi`."""
    wrapped = (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi
    return np.where(wrapped < np.pi, wrapped, -np.pi)


def cross2(a_n: float, a_e: float, b_n: float, b_e: float) -> float:
    """2-D cross product ``a x b = a_n b_e - a_e b_n`` (``docs/conventions.md``)."""
    return a_n * b_e - a_e * b_n


def wind_from_speed_dir(speed_mps: float, from_deg: float) -> tuple[float, float]:
    """Meteorological wind (speed, direction it blows *from*) to NED ``(n, e)`` toward.

    A wind "from 90 deg" (from the east) blows toward the west: ``(0, -speed)``.
    """
    to_rad = math.radians(from_deg) + math.pi
    # rounded so that e.g. "10 m/s from 90 deg" is exactly (0, -10), like the vector form
    return round(speed_mps * math.cos(to_rad), 12) + 0.0, round(speed_mps * math.sin(to_rad), 12) + 0.0


def min_turn_radius_m(airspeed_mps: float, bank_limit_rad: float) -> float:
    """Air-relative minimum turn radius ``V^2 / (g tan(mu_max))`` in metres."""
    return airspeed_mps**2 / (G_MPS2 * math.tan(bank_limit_rad))

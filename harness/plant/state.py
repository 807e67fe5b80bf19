"""Typed plant state, SI units, local NED frame."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Fields a plant may leave NaN when it does not model them (the kinematic plant's throttle).
NOT_MODELLED: frozenset[str] = frozenset({"throttle"})


@dataclass(frozen=True)
class AircraftState:
    """Aircraft state in SI units and the local NED frame of ``docs/conventions.md``.

    Angles in radians; headings clockwise from north in [-pi, pi); bank positive right
    wing down. ``heading_air_rad`` (xi) is the direction of the air-relative velocity,
    ``course_rad`` (chi) the direction of the ground velocity. ``bank_rate_rps`` is the
    Euler bank rate (the roll model's ``q_mu``), ``p/q/r`` are body rates.
    ``wind_*_mps`` is the true air-mass velocity at the aircraft (blowing toward),
    turbulence included. ``throttle`` is the throttle command in [0, 1], NaN on a plant
    without an engine model (the kinematic plant): "not modelled", not a divergence.
    """

    t_s: float
    north_m: float
    east_m: float
    alt_m: float
    airspeed_mps: float
    groundspeed_mps: float
    vn_mps: float
    ve_mps: float
    vd_mps: float
    heading_air_rad: float
    course_rad: float
    bank_rad: float
    bank_rate_rps: float
    p_rps: float
    q_rps: float
    r_rps: float
    pitch_rad: float
    yaw_rad: float
    alpha_rad: float
    beta_rad: float
    throttle: float
    wind_n_mps: float = 0.0
    wind_e_mps: float = 0.0
    wind_d_mps: float = 0.0
    climb_rate_mps: float = 0.0
    lateral_accel_mps2: float = 0.0

    @classmethod
    def of(cls, **fields: float) -> AircraftState:
        """The state from every field by keyword (a per-step fast path; all fields required).

        Equal to ``AircraftState(**fields)`` at about a third of its cost: the frozen
        dataclass's ``__init__`` sets each of the 26 fields through ``object.__setattr__``
        (about 4 us a state), here they go into the instance dictionary at once.

        Raises
        ------
        TypeError : a field missing or unknown
        """
        if fields.keys() != _FIELD_SET:
            missing, unknown = _FIELD_SET - fields.keys(), fields.keys() - _FIELD_SET
            raise TypeError(f"AircraftState.of: missing {sorted(missing)}, unknown {sorted(unknown)}")
        state = object.__new__(cls)
        state.__dict__.update(fields)
        return state

    @property
    def position_ne(self) -> np.ndarray:
        """Horizontal position ``[north_m, east_m]``."""
        return np.array([self.north_m, self.east_m])

    @property
    def ground_velocity_ne(self) -> np.ndarray:
        """Horizontal ground velocity ``[vn, ve]`` in m/s."""
        return np.array([self.vn_mps, self.ve_mps])

    @property
    def wind_ne(self) -> np.ndarray:
        """Horizontal wind ``[w_n, w_e]`` in m/s (blowing toward)."""
        return np.array([self.wind_n_mps, self.wind_e_mps])

    def is_finite(self) -> bool:
        """True when every numeric field is finite (used to detect divergence).

        ``throttle`` may be NaN (:data:`NOT_MODELLED` fields), never infinite.
        """
        d = self.__dict__  # plain floats: math.isfinite is ~20x cheaper than a numpy array check
        for f in _CHECKED_FIELDS:
            if not math.isfinite(d[f]):
                return False
        return not any(math.isinf(d[f]) for f in NOT_MODELLED)


_FIELD_SET: frozenset[str] = frozenset(AircraftState.__dataclass_fields__)
_CHECKED_FIELDS: tuple[str, ...] = tuple(f for f in AircraftState.__dataclass_fields__ if f not in NOT_MODELLED)
"""Fields :meth:`AircraftState.is_finite` requires to be finite."""

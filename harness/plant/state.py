"""Typed plant state, SI units, local NED frame."""

from __future__ import annotations

import math
import operator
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
        """The state from every field by keyword (all fields required).

        Equal to ``AircraftState(**fields)``; see :meth:`from_dict` for the per-step path.

        Raises
        ------
        TypeError : a field missing or unknown
        """
        return cls.from_dict(fields)

    @classmethod
    def from_dict(cls, fields: dict[str, float], *, checked: bool = True) -> AircraftState:
        """The state from a dictionary of every field (the per-step fast path).

        Equal to ``AircraftState(**fields)`` at a fraction of its cost: the frozen
        dataclass's ``__init__`` sets each of the 26 fields through ``object.__setattr__``,
        and a call with 26 keyword arguments alone costs about as much as building the
        dictionary; here a dictionary display at the call site becomes the instance
        dictionary as it is. The state takes the dictionary over: the caller must not
        change it afterwards.

        Parameters
        ----------
        fields : every field of the state by name (SI units, NED)
        checked : compare the keys with the fields (about a third of the cost). Pass
            False only for a dictionary display that names every field, at a call site
            whose tests check the keys of the states it builds.

        Raises
        ------
        TypeError : a field missing or unknown (``checked`` only)
        """
        if checked and fields.keys() != _FIELD_SET:
            missing, unknown = _FIELD_SET - fields.keys(), fields.keys() - _FIELD_SET
            raise TypeError(f"AircraftState: missing {sorted(missing)}, unknown {sorted(unknown)}")
        state = object.__new__(cls)
        object.__setattr__(state, "__dict__", fields)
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
        # a finite sum means every term is finite (a NaN or an infinity cannot add up to a
        # finite number); only a sum that is not finite needs the field-by-field check
        if not math.isfinite(sum(_checked_values(d))):
            for f in _CHECKED_FIELDS:
                if not math.isfinite(d[f]):
                    return False
        # a loop, not all() of a generator: this runs every guidance step
        for f in NOT_MODELLED:  # noqa: SIM110
            if math.isinf(d[f]):
                return False
        return True


_FIELD_SET: frozenset[str] = frozenset(AircraftState.__dataclass_fields__)
_CHECKED_FIELDS: tuple[str, ...] = tuple(f for f in AircraftState.__dataclass_fields__ if f not in NOT_MODELLED)
"""Fields :meth:`AircraftState.is_finite` requires to be finite."""
_checked_values = operator.itemgetter(*_CHECKED_FIELDS)

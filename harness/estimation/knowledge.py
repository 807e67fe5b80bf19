"""What guidance is given at each call: the truth, or an estimate from simulated sensors.

The run loop owns one :class:`Knowledge` per run and asks it, at every guidance call, for
the aircraft state and the wind that guidance receives (docs/sensors-and-estimation.md):

- ``knowledge: truth``: the plant's true state and the true air-mass velocity at the
  aircraft (turbulence included), as the paper's simulation study ran it;
- ``knowledge: estimated``: the :class:`~harness.sensors.suite.SensorSuite` samples the
  true state, the :class:`~harness.estimation.navigation.NavigationFilter` turns the GNSS
  and IMU samples into position and ground velocity, and the
  :class:`~harness.estimation.wind.WindEstimator` gives the wind and the airspeed scale.

In both modes ``estimation.wind_error_ne_mps`` is added to the wind guidance receives.
Guidance never imports this module; it only receives the :class:`Observation`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from harness.frames import wrap_pi
from harness.plant.state import AircraftState
from harness.runlog import RunResult
from harness.scenario import Scenario


class Observation(NamedTuple):
    """What guidance receives at one call (an immutable record).

    Attributes
    ----------
    state : the state guidance is given (SI, NED). Under ``estimated`` the fields
        ``north_m, east_m, alt_m, vn/ve/vd_mps, groundspeed_mps, course_rad`` come from
        the navigation filter, ``airspeed_mps`` is the measured airspeed divided by the
        estimated scale, ``bank_rad, pitch_rad, yaw_rad, bank_rate_rps`` are the attitude
        measurements, ``heading_air_rad`` is the measured yaw (the zero-sideslip
        assumption every fixed-wing guidance makes) and ``wind_*_mps`` the wind below.
        ``alpha_rad`` and ``beta_rad`` are NaN (not measured); body rates, throttle and
        lateral acceleration are the plant's (gyros and accelerometers are good).
    wind_ned_mps : wind guidance is given, NED, blowing toward, m/s (injected error included)
    """

    state: AircraftState
    wind_ned_mps: np.ndarray


class Knowledge:
    """Turns the true state into what guidance is given (see the module docstring).

    Under ``estimated`` the sensors and estimators are stepped by
    :class:`~harness.estimation.pipeline.Pipeline`: one compiled call per guidance step of
    the functions that define them (numba; interpreted under ``NUMBA_DISABLE_JIT=1``).

    Parameters
    ----------
    scn : validated scenario; uses ``knowledge``, ``sensors``, ``estimation`` and ``seed``
    """

    def __init__(self, scn: Scenario) -> None:
        self.mode: str = scn.knowledge or "truth"
        e_n, e_e = scn.estimation.wind_error_ne_mps
        self._wind_error: tuple[float, float, float] = (float(e_n), float(e_e), 0.0)
        self.airspeed_scale: float = 1.0
        #: What runs the sensors and estimators: ``"none"`` (truth), ``"numba"`` or
        #: ``"python (interpreted)"`` (``metrics.json``'s ``code_paths.estimation``).
        self.implementation: str = "none"
        if self.mode == "estimated":
            from harness.estimation.navigation import NavigationFilter
            from harness.estimation.pipeline import IMPLEMENTATION, Pipeline
            from harness.estimation.wind import WindEstimator
            from harness.sensors.suite import SensorSuite

            self._sensors = SensorSuite(scn.sensors, scn.seed)
            self._nav = NavigationFilter(scn.estimation.navigation, scn.sensors.gnss)
            self._wind = WindEstimator(scn.estimation.wind)
            self._pipeline = Pipeline(self._sensors, self._nav, self._wind)
            self.implementation = IMPLEMENTATION

    def observe(self, state: AircraftState) -> Observation:
        """The state and wind guidance is given for the true ``state`` (call once per guidance step)."""
        e_n, e_e, e_d = self._wind_error
        if self.mode == "truth":
            wind = np.array((state.wind_n_mps + e_n, state.wind_e_mps + e_e, state.wind_d_mps + e_d))
            if e_n or e_e:
                state = dataclasses.replace(state, wind_n_mps=float(wind[0]), wind_e_mps=float(wind[1]))
            return Observation(state, wind)
        # plain floats from here on (numpy costs about a microsecond per small-array operation)
        (north, east, down, vn, ve, vd, w_n, w_e, scale, airspeed, roll, pitch, yaw,
         roll_rate) = self._pipeline.step(state)
        w_n, w_e, w_d = w_n + e_n, w_e + e_e, 0.0 + e_d
        self.airspeed_scale = scale
        if not scale > 0.0:
            scale = 1.0
        yaw = wrap_pi(yaw)
        # a dictionary display into the fast constructor (dataclasses.replace, or keyword
        # arguments, cost more than the rest of this method), unchecked: the tests check
        # that it names every field
        est = AircraftState.from_dict({
            "t_s": state.t_s, "north_m": north, "east_m": east, "alt_m": -down,
            "airspeed_mps": airspeed / scale, "groundspeed_mps": math.hypot(vn, ve),
            "vn_mps": vn, "ve_mps": ve, "vd_mps": vd, "heading_air_rad": yaw,
            "course_rad": wrap_pi(math.atan2(ve, vn)), "bank_rad": roll,
            "bank_rate_rps": roll_rate, "p_rps": state.p_rps, "q_rps": state.q_rps,
            "r_rps": state.r_rps, "pitch_rad": pitch, "yaw_rad": yaw, "alpha_rad": math.nan,
            "beta_rad": math.nan, "throttle": state.throttle, "wind_n_mps": w_n, "wind_e_mps": w_e,
            "wind_d_mps": 0.0, "climb_rate_mps": -vd, "lateral_accel_mps2": state.lateral_accel_mps2,
        }, checked=False)
        return Observation(est, np.array((w_n, w_e, w_d)))


def describe_knowledge(knowledge: str, sensors: str = "none", wind_error_ne_mps: Sequence[float] = (0.0, 0.0),
                       latency_ms: str | float = 0.0) -> str:
    """Short label of what guidance knew, for tables, plots and recordings.

    ``truth`` or ``estimated (typical)``, plus ``, wind error 2.0 m/s`` when a wind error
    was injected and ``, latency 25 ms`` (or ``measured``) when the command was delayed.
    """
    text = str(knowledge)
    if text == "estimated":
        text = f"estimated ({sensors})"
    if any(wind_error_ne_mps):
        text += f", wind error {math.hypot(*wind_error_ne_mps):.1f} m/s"
    if str(latency_ms) == "measured":
        text += ", latency measured"
    elif float(latency_ms) > 0.0:
        text += f", latency {float(latency_ms):g} ms"
    return text


def run_knowledge(result: RunResult) -> str:
    """:func:`describe_knowledge` of a finished run."""
    return describe_knowledge(result.knowledge, str(result.extras.get("sensors", "none")),
                              result.extras.get("wind_error_ne_mps", (0.0, 0.0)),
                              result.extras.get("latency_setting_ms", 0.0))


def knowledge_label(result: RunResult) -> str:
    """One line naming the controller and what it knew (the recording's ``info/knowledge``)."""
    return f"{result.controller}: guidance knew: {run_knowledge(result)}"

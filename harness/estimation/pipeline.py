"""The sensors, the navigation filter and the wind EKF of one run in one compiled call per
guidance step.

:func:`step` does what :meth:`SensorSuite.sample <harness.sensors.suite.SensorSuite.sample>`,
:meth:`NavigationFilter.update <harness.estimation.navigation.NavigationFilter.update>` and
:meth:`WindEstimator.update <harness.estimation.wind.WindEstimator.update>` do in turn, by
calling the same compiled functions on the same objects' records
(:func:`harness.sensors.suite.measure`, :func:`harness.estimation.navigation.update`,
:func:`harness.estimation.wind.update`), so a run pays one call from Python per guidance
step (numba's dispatch, about a microsecond) instead of three plus the Python between them.
The objects stay the state: after a step they hold what their own methods would have left.

When a buffer row of normals runs low, or the fix queue or the navigation history is full,
:func:`step` changes nothing and returns what it lacks; :meth:`Pipeline.step` provides it
(Python draws the next normals of the streams, or doubles the ring) and calls again.
"""

from __future__ import annotations

import numpy as np

from harness import frames
from harness.estimation import navigation, wind
from harness.estimation.navigation import NavigationFilter
from harness.estimation.wind import WindEstimator
from harness.jit import IMPLEMENTATION, entry_point, jit
from harness.plant.state import AircraftState
from harness.sensors import suite
from harness.sensors.suite import SensorSuite

__all__ = ["IMPLEMENTATION", "N_OUT", "Pipeline", "step"]

N_OUT = 14
"""Outputs per step: navigation ``north, east, down, vn, ve, vd`` (m, m/s, NED); wind
``w_n, w_e`` (m/s, NED, blowing toward) and the airspeed scale; the sample's measured
airspeed (m/s), roll, pitch, yaw (wrapped) and roll rate (rad, rad/s)."""


@jit(calls=(suite, navigation, wind, frames))
def step(s_params, s_state, queue, z, z_pos, fixes, meas, n_params, n_state, hist, w_params, w_state,
         t, north, east, alt, vn, ve, vd, airspeed, bank, bank_rate, pitch, yaw, out):
    """Sensors, navigation filter and wind EKF at the true state (s, m, m/s, rad, rad/s; NED,
    altitude up) at ``t``; the estimates into ``out`` (:data:`N_OUT`).

    Returns 0; or the bits of what the sensors and the filter lack (nothing changed, see
    :func:`harness.sensors.suite.needs`, :func:`harness.estimation.navigation.needs`); or a
    negative status: :data:`harness.sensors.suite.TIME_BACKWARDS` (nothing changed),
    :data:`harness.estimation.navigation.NO_FIRST_FIX`.
    """
    lacking = suite.needs(s_params, s_state, queue, z, z_pos, t) | navigation.needs(n_state, hist)
    if lacking:
        return lacking
    status = suite.measure(s_params, s_state, queue, z, z_pos, fixes, meas, t, north, east, alt, vn, ve, vd,
                           airspeed, bank, bank_rate, pitch, yaw)
    if status:
        return status
    m = meas[0]
    dv = m["delta_vel_ned_mps"]
    status = navigation.update(n_params, n_state, hist, t, dv[0], dv[1], dv[2], fixes, m["n_fixes"])
    if status:
        return status
    ns = n_state[0]
    cur = hist[(ns["head"] + ns["count"] - 1) % hist.shape[0]]
    pos, vel = cur["pos_ned_m"], cur["vel_ned_mps"]
    wind.update(w_params, w_state, m["dt_s"], vel[0], vel[1], vel[2], m["airspeed_mps"], m["roll_rad"],
                m["pitch_rad"], m["yaw_rad"])
    x = w_state[0]["x"]
    out[0], out[1], out[2], out[3], out[4], out[5] = pos[0], pos[1], pos[2], vel[0], vel[1], vel[2]
    out[6], out[7], out[8] = x[0], x[1], x[2]
    out[9], out[10], out[11] = m["airspeed_mps"], m["roll_rad"], m["pitch_rad"]
    out[12], out[13] = m["yaw_rad"], m["roll_rate_rps"]
    return 0


class Pipeline:
    """The three estimation objects of one run stepped by :func:`step` (module docstring).

    Parameters
    ----------
    sensors, nav, west : freshly built objects; they keep the state
    """

    def __init__(self, sensors: SensorSuite, nav: NavigationFilter, west: WindEstimator) -> None:
        self.sensors, self.nav, self.wind = sensors, nav, west
        self.out = np.zeros(N_OUT)
        self._gather()
        # compiled (or loaded from the cache) here, before a run's loop starts timing; then
        # called straight into the compiled code: the arguments keep their types
        self._call = entry_point(step, *self._arrays, *[0.0] * 12, self.out)

    def _gather(self) -> None:
        """The arrays :func:`step` works on, in its order (again after a ring has grown)."""
        s, n, w = self.sensors, self.nav, self.wind
        self._arrays = (s.params, s.state, s.queue, s.z, s.z_pos, s.fixes, s.out, n.params, n.state, n.hist,
                        w.params, w.state)

    def step(self, state: AircraftState) -> list[float]:
        """One guidance step at the true ``state``; the :data:`N_OUT` outputs as floats.

        Raises
        ------
        ValueError : the sample time went backwards, or the first sample had no GNSS fix
        """
        st = state
        while True:
            code = self._call(*self._arrays, st.t_s, st.north_m, st.east_m, st.alt_m, st.vn_mps, st.ve_mps,
                              st.vd_mps, st.airspeed_mps, st.bank_rad, st.bank_rate_rps, st.pitch_rad, st.yaw_rad,
                              self.out)
            if code <= 0:
                break
            self.sensors.provide(code)
            self.nav.provide(code)
            self._gather()
        if code == suite.TIME_BACKWARDS:
            raise ValueError(f"sensor sample times must increase: {st.t_s} after "
                             f"{float(self.sensors.state[0]['t_prev_s'])}")
        if code == navigation.NO_FIRST_FIX:
            raise ValueError(f"navigation filter needs a GNSS fix in its first sample (t = {st.t_s} s)")
        return self.out.tolist()

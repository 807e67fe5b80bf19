"""Total Energy Control System for airspeed and altitude (PX4 TECS form, ``src/lib/tecs/TECS.cpp``).

Specific energy rates: potential ``SPE_dot = g h_dot``, kinetic ``SKE_dot = V V_dot``.
The total rate ``STE_dot = SPE_dot + SKE_dot`` drives throttle; the balance rate
``SEB_dot = w_p SPE_dot - w_k SKE_dot`` drives the pitch setpoint.
"""

from __future__ import annotations

import math

from controllers.autopilot.gains import TecsGains
from harness.frames import G_MPS2

#: Time constant of the airspeed-derivative filter, s.
V_DOT_FILTER_TAU_S: float = 0.2


class Tecs:
    """TECS producing ``(throttle, pitch_sp_rad)`` from airspeed/altitude setpoints.

    The gains are read once, at construction (the controller runs every plant step).

    Parameters
    ----------
    gains : TECS gains of the aircraft
    dt_s : step, s
    throttle_trim : throttle feed-forward in [0, 1] until :meth:`reset` sets the trim
    """

    def __init__(self, gains: TecsGains, dt_s: float, throttle_trim: float) -> None:
        self.g = gains
        self.dt_s = dt_s
        self.throttle_trim = throttle_trim
        self.pitch_min_rad = math.radians(gains.pitch_min_deg)
        self.pitch_max_rad = math.radians(gains.pitch_max_deg)
        w = gains.speed_weight
        self.w_spe = min(1.0, 2.0 - w)
        self.w_ske = min(1.0, w)
        # per-step constants (each the value the step formula would compute every time)
        self._v_dot_alpha = min(1.0, dt_s / V_DOT_FILTER_TAU_S)
        self._k_thr = 1.0 / gains.ste_rate_per_throttle
        self._thr_alpha = min(1.0, dt_s / gains.throttle_time_constant_s)
        self.reset(throttle_trim, 0.0, math.nan)

    def reset(self, throttle_trim: float, pitch_trim_rad: float, airspeed_mps: float) -> None:
        """Start from trim: integrators zero, throttle and pitch setpoint at their trim values.

        Parameters
        ----------
        throttle_trim : trimmed throttle in [0, 1]
        pitch_trim_rad : trimmed pitch, rad
        airspeed_mps : current true airspeed, m/s (NaN: unknown, the first step does not
            differentiate)
        """
        self.throttle_trim = throttle_trim
        self.pitch_trim_rad = pitch_trim_rad
        self.thr_integ = 0.0
        self.pitch_integ = 0.0
        self._v_prev = airspeed_mps
        self._v_dot = 0.0
        self.throttle = throttle_trim
        self.pitch_sp_rad = pitch_trim_rad

    def update(self, airspeed_mps: float, alt_m: float, climb_rate_mps: float,
               airspeed_sp_mps: float, alt_sp_m: float, bank_rad: float) -> tuple[float, float]:
        """One step; returns ``(throttle in [0, 1], pitch setpoint rad)``.

        Parameters
        ----------
        airspeed_mps : true airspeed, m/s
        alt_m : altitude, m
        climb_rate_mps : climb rate, m/s (positive up)
        airspeed_sp_mps, alt_sp_m : setpoints, m/s and m
        bank_rad : bank angle, rad (throttle compensation in turns)
        """
        # clamps are written as comparisons (``x if x < hi else hi`` is ``min(hi, x)``
        # exactly, NaN included) at a fraction of a builtin call's cost
        g, dt = self.g, self.dt_s
        v_min = g.airspeed_min_mps
        v = v_min if v_min > airspeed_mps else airspeed_mps
        # airspeed derivative: first-order filtered difference (tau V_DOT_FILTER_TAU_S)
        if math.isfinite(self._v_prev):
            raw = (airspeed_mps - self._v_prev) / dt
            self._v_dot += (raw - self._v_dot) * self._v_dot_alpha
        self._v_prev = airspeed_mps
        v_dot = self._v_dot

        climb_max, sink_max = g.climb_max_mps, g.sink_max_mps
        h_dot_sp = (alt_sp_m - alt_m) / g.alt_time_constant_s
        h_dot_sp = h_dot_sp if h_dot_sp < climb_max else climb_max
        h_dot_sp = h_dot_sp if h_dot_sp > -sink_max else -sink_max
        v_sp = v_min if v_min > airspeed_sp_mps else airspeed_sp_mps
        v_dot_sp = (v_sp - airspeed_mps) / g.speed_time_constant_s

        spe_dot_sp, spe_dot = G_MPS2 * h_dot_sp, G_MPS2 * climb_rate_mps
        ske_dot_sp, ske_dot = v * v_dot_sp, v * v_dot

        # ---- throttle from total energy rate
        cos_b = math.cos(bank_rad)
        cos_b = 0.3 if cos_b < 0.3 else cos_b
        ste_dot_sp = spe_dot_sp + ske_dot_sp + g.roll_throttle_comp * (1.0 / cos_b - 1.0)
        ste_err = ste_dot_sp - (spe_dot + ske_dot)
        k_thr = self._k_thr
        thr = self.throttle_trim + (ste_dot_sp + g.throttle_damping * ste_err) * k_thr + self.thr_integ
        thr_min, thr_max = g.throttle_min, g.throttle_max
        if g.throttle_integrator > 0:
            d_i = ste_err * g.throttle_integrator * dt * k_thr
            if not ((thr >= thr_max and d_i > 0) or (thr <= thr_min and d_i < 0)):
                integ = self.thr_integ + d_i
                integ = integ if integ < 0.5 else 0.5
                self.thr_integ = integ if integ > -0.5 else -0.5
        thr = thr if thr < thr_max else thr_max
        thr = thr if thr > thr_min else thr_min
        # slew like PX4's throttle time constant
        self.throttle += (thr - self.throttle) * self._thr_alpha

        # ---- pitch from energy balance
        w_spe, w_ske = self.w_spe, self.w_ske
        seb_dot_sp = w_spe * spe_dot_sp - w_ske * ske_dot_sp
        seb_dot = w_spe * spe_dot - w_ske * ske_dot
        seb_err = seb_dot_sp - seb_dot
        gv = G_MPS2 * v
        pitch = (self.pitch_trim_rad + (g.pitch_ff * seb_dot_sp + g.pitch_damping * seb_err) / gv
                 + self.pitch_integ)
        pitch_min, pitch_max = self.pitch_min_rad, self.pitch_max_rad
        if g.pitch_integrator > 0:
            d_i = seb_err * g.pitch_integrator * dt / gv
            if not ((pitch >= pitch_max and d_i > 0) or (pitch <= pitch_min and d_i < 0)):
                integ = self.pitch_integ + d_i
                integ = integ if integ < 0.5 else 0.5
                self.pitch_integ = integ if integ > -0.5 else -0.5
        pitch = pitch if pitch < pitch_max else pitch_max
        self.pitch_sp_rad = pitch = pitch if pitch > pitch_min else pitch_min
        return self.throttle, pitch

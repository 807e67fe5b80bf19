"""Total Energy Control System for airspeed and altitude (PX4 TECS form, ``src/lib/tecs/TECS.cpp``).

Specific energy rates: potential ``SPE_dot = g h_dot``, kinetic ``SKE_dot = V V_dot``.
The total rate ``STE_dot = SPE_dot + SKE_dot`` drives throttle; the balance rate
``SEB_dot = w_p SPE_dot - w_k SKE_dot`` drives the pitch setpoint.
"""

from __future__ import annotations

import math

from controllers.autopilot.gains import TecsGains
from harness.frames import G_MPS2


class Tecs:
    """TECS producing ``(throttle, pitch_sp_rad)`` from airspeed/altitude setpoints."""

    def __init__(self, gains: TecsGains, dt_s: float, throttle_trim: float) -> None:
        self.g = gains
        self.dt_s = dt_s
        self.throttle_trim = throttle_trim
        self.pitch_min_rad = math.radians(gains.pitch_min_deg)
        self.pitch_max_rad = math.radians(gains.pitch_max_deg)
        w = gains.speed_weight
        self.w_spe = min(1.0, 2.0 - w)
        self.w_ske = min(1.0, w)
        self.reset(throttle_trim, 0.0, math.nan)

    def reset(self, throttle_trim: float, pitch_trim_rad: float, airspeed_mps: float) -> None:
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
        """One step; returns ``(throttle in [0, 1], pitch setpoint rad)``."""
        g, dt = self.g, self.dt_s
        v = max(airspeed_mps, g.airspeed_min_mps)
        # airspeed derivative: first-order filtered difference (tau 0.2 s)
        if math.isfinite(self._v_prev):
            raw = (airspeed_mps - self._v_prev) / dt
            self._v_dot += (raw - self._v_dot) * min(1.0, dt / 0.2)
        self._v_prev = airspeed_mps

        h_dot_sp = max(-g.sink_max_mps, min(g.climb_max_mps, (alt_sp_m - alt_m) / g.alt_time_constant_s))
        v_sp = max(airspeed_sp_mps, g.airspeed_min_mps)
        v_dot_sp = (v_sp - airspeed_mps) / g.speed_time_constant_s

        spe_dot_sp, spe_dot = G_MPS2 * h_dot_sp, G_MPS2 * climb_rate_mps
        ske_dot_sp, ske_dot = v * v_dot_sp, v * self._v_dot

        # ---- throttle from total energy rate
        cos_b = max(math.cos(bank_rad), 0.3)
        ste_dot_sp = spe_dot_sp + ske_dot_sp + g.roll_throttle_comp * (1.0 / cos_b - 1.0)
        ste_err = ste_dot_sp - (spe_dot + ske_dot)
        k_thr = 1.0 / g.ste_rate_per_throttle
        thr = self.throttle_trim + (ste_dot_sp + g.throttle_damping * ste_err) * k_thr + self.thr_integ
        if g.throttle_integrator > 0:
            d_i = ste_err * g.throttle_integrator * dt * k_thr
            if not ((thr >= g.throttle_max and d_i > 0) or (thr <= g.throttle_min and d_i < 0)):
                self.thr_integ = max(-0.5, min(0.5, self.thr_integ + d_i))
        thr = max(g.throttle_min, min(g.throttle_max, thr))
        # slew like PX4's throttle time constant
        self.throttle += (thr - self.throttle) * min(1.0, dt / g.throttle_time_constant_s)

        # ---- pitch from energy balance
        seb_dot_sp = self.w_spe * spe_dot_sp - self.w_ske * ske_dot_sp
        seb_dot = self.w_spe * spe_dot - self.w_ske * ske_dot
        seb_err = seb_dot_sp - seb_dot
        gv = G_MPS2 * v
        pitch = (self.pitch_trim_rad + (g.pitch_ff * seb_dot_sp + g.pitch_damping * seb_err) / gv
                 + self.pitch_integ)
        if g.pitch_integrator > 0:
            d_i = seb_err * g.pitch_integrator * dt / gv
            if not ((pitch >= self.pitch_max_rad and d_i > 0) or (pitch <= self.pitch_min_rad and d_i < 0)):
                self.pitch_integ = max(-0.5, min(0.5, self.pitch_integ + d_i))
        self.pitch_sp_rad = max(self.pitch_min_rad, min(self.pitch_max_rad, pitch))
        return self.throttle, self.pitch_sp_rad

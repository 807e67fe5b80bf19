"""PX4-style body-rate PI + feed-forward loop with airspeed scaling and anti-windup."""

from __future__ import annotations

import math

from controllers.autopilot.gains import RateLoopGains


class RateLoop:
    """``u = sp FF s + (sp - rate) P s^2 + I``, ``I += (sp - rate) dt s^2 I_gain``.

    ``s = V_trim / max(V, V_stall)`` is the airspeed scaler (PX4 ``fw_rate_control``). The
    integrator is clamped to ``+-i_max`` and frozen in the direction of a saturated
    output. Output in [-1, 1] (normalised surface, positive = positive body moment).
    """

    def __init__(self, gains: RateLoopGains, dt_s: float) -> None:
        self.g = gains
        self.dt_s = dt_s
        self.rate_max_rps = math.radians(gains.rate_max_dps)
        self.integ = 0.0
        self._sat = 0.0  # sign of the last saturation

    def reset(self) -> None:
        self.integ = 0.0
        self._sat = 0.0

    def update(self, rate_sp_rps: float, rate_rps: float, scaler: float) -> float:
        """One step; returns the normalised command."""
        g = self.g
        sp = max(-self.rate_max_rps, min(self.rate_max_rps, rate_sp_rps))
        err = sp - rate_rps
        s2 = scaler * scaler
        if g.i > 0.0 and not (self._sat * err > 0.0):
            self.integ = max(-g.i_max, min(g.i_max, self.integ + err * self.dt_s * s2 * g.i))
        u = sp * g.ff * scaler + err * g.p * s2 + self.integ
        if u > 1.0:
            self._sat = 1.0
            return 1.0
        if u < -1.0:
            self._sat = -1.0
            return -1.0
        self._sat = 0.0
        return u

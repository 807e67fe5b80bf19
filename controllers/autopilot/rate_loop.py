"""PX4-style body-rate PI + feed-forward loop with airspeed scaling and anti-windup."""

from __future__ import annotations

import math

from controllers.autopilot.gains import RateLoopGains


class RateLoop:
    """``u = sp FF s + (sp - rate) P s^2 + I``, ``I += (sp - rate) dt s^2 I_gain``.

    ``s = V_trim / max(V, V_stall)`` is the airspeed scaler (PX4 ``fw_rate_control``). The
    integrator is clamped to ``+-i_max`` and frozen in the direction of a saturated
    output. Output in [-1, 1] (normalised surface, positive = positive body moment).

    The gains are read once, at construction (the loop runs every plant step).

    Parameters
    ----------
    gains : the axis's rate-loop gains
    dt_s : step, s
    """

    def __init__(self, gains: RateLoopGains, dt_s: float) -> None:
        self.g = gains
        self.dt_s = dt_s
        self.rate_max_rps = math.radians(gains.rate_max_dps)
        # the gains as plain floats on the instance (read every plant step)
        self._p, self._i, self._ff, self._i_max = gains.p, gains.i, gains.ff, gains.i_max
        self.integ = 0.0
        self._sat = 0.0  # sign of the last saturation

    def reset(self) -> None:
        """Zero the integrator and forget the last saturation."""
        self.integ = 0.0
        self._sat = 0.0

    def update(self, rate_sp_rps: float, rate_rps: float, scaler: float) -> float:
        """One step; returns the normalised command.

        Parameters
        ----------
        rate_sp_rps : body-rate setpoint, rad/s (clamped to ``+-rate_max_dps``)
        rate_rps : measured body rate, rad/s
        scaler : airspeed scaler ``s`` (dimensionless)
        """
        # clamps written as comparisons: the same results as max(lo, min(hi, x)), at a
        # fraction of the cost of two builtin calls
        rmax = self.rate_max_rps
        sp = rate_sp_rps if rate_sp_rps < rmax else rmax
        sp = sp if sp > -rmax else -rmax
        err = sp - rate_rps
        s2 = scaler * scaler
        i_gain = self._i
        if i_gain > 0.0 and not (self._sat * err > 0.0):
            i_max = self._i_max
            integ = self.integ + err * self.dt_s * s2 * i_gain
            integ = integ if integ < i_max else i_max
            self.integ = integ if integ > -i_max else -i_max
        u = sp * self._ff * scaler + err * self._p * s2 + self.integ
        if u > 1.0:
            self._sat = 1.0
            return 1.0
        if u < -1.0:
            self._sat = -1.0
            return -1.0
        self._sat = 0.0
        return u

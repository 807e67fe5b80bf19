"""Wind fields: ``wind(t, position) -> (n, e, d)`` air-mass velocity, NED, blowing toward.

The deterministic part (steady wind, scheduled changes, 1-cosine gusts) is computed
here and handed to the plant every step; JSBSim adds its seeded Dryden/Tustin
turbulence on top, and the plant reports the total true wind at the aircraft.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from harness.scenario import Wind


@dataclass(frozen=True)
class OneMinusCosineGust:
    """``v(t) = v_peak (1 - cos(2 pi (t - t0) / T)) / 2`` for ``t0 <= t <= t0 + T``."""

    start_s: float
    duration_s: float
    peak_ned_mps: tuple[float, float, float]

    def at(self, t_s: float) -> tuple[float, float, float]:
        tau = t_s - self.start_s
        if tau < 0.0 or tau > self.duration_s:
            return (0.0, 0.0, 0.0)
        f = 0.5 * (1.0 - math.cos(2.0 * math.pi * tau / self.duration_s))
        return (f * self.peak_ned_mps[0], f * self.peak_ned_mps[1], f * self.peak_ned_mps[2])


class WindField:
    """Steady wind with a schedule of step changes and 1-cosine gusts.

    Parameters
    ----------
    wind : the scenario's ``wind`` section (turbulence is applied by the plant)
    """

    def __init__(self, wind: Wind) -> None:
        self._change_t = [0.0] + [c.at_s for c in wind.schedule]
        self._change_v = [wind.steady.ned_mps()] + [c.steady.ned_mps() for c in wind.schedule]
        self._gusts = [OneMinusCosineGust(g.start_s, g.duration_s, (g.north_mps, g.east_mps, g.down_mps))
                       for g in wind.gusts]
        self.turbulence = wind.turbulence
        #: The wind at every time when there is no schedule and no gust (the field is asked
        #: every plant step), else None.
        self.constant: tuple[float, float, float] | None = (
            tuple(self._change_v[0]) if not wind.schedule and not self._gusts else None)

    def phases(self, duration_s: float) -> tuple[tuple[float, float, float], ...]:
        """The steady wind's phases flown in a run of ``duration_s``: ``(t_start_s, north,
        east)`` (m/s, blowing toward) for the start and each scheduled change up to the end."""
        return tuple((float(t), float(v[0]), float(v[1]))
                     for t, v in zip(self._change_t, self._change_v) if t <= duration_s)

    def event_times(self, duration_s: float) -> tuple[float, ...]:
        """Times of the scheduled changes and gust starts within ``duration_s``, s, sorted."""
        times = self._change_t[1:] + [g.start_s for g in self._gusts]
        return tuple(sorted(float(t) for t in times if t <= duration_s))

    def steady_at(self, t_s: float) -> tuple[float, float, float]:
        """The scheduled steady wind in force at ``t_s``."""
        i = bisect.bisect_right(self._change_t, t_s) - 1
        return self._change_v[max(i, 0)]

    def __call__(self, t_s: float, position_ne: tuple[float, float] | None = None) -> tuple[float, float, float]:
        """Mean air-mass velocity at time ``t_s`` (uniform in space), m/s NED."""
        if self.constant is not None:
            return self.constant
        n, e, d = self.steady_at(t_s)
        for g in self._gusts:
            gn, ge, gd = g.at(t_s)
            n, e, d = n + gn, e + ge, d + gd
        return (n, e, d)

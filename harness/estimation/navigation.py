"""Navigation filter: position and ground velocity from the IMU and delayed GNSS fixes.

A linear Kalman filter with the state ``[position, velocity]`` on each NED axis. It is
propagated at every sensor sample with the IMU's change of ground velocity
(``p += v dt + dv dt / 2``, ``v += dv``; process noise: an acceleration error of
standard deviation ``accel_noise_mps2`` over the interval, see
:meth:`NavigationFilter._propagate_cov`) and updated with the GNSS position and velocity
of every fix that arrived (measurement noise: the receiver's white position noise plus
its drift, and its velocity noise, never below :data:`SIGMA_FLOOR` so that an ideal
receiver does not make the filter singular).

Fixes arrive ``latency_s`` after the time they refer to, so the filter fuses them where
they belong (delayed fusion): it keeps the estimates of the last
:data:`HISTORY_MARGIN_S` plus one latency, forms the innovation of a fix against the
estimate at its validity time, and carries the correction forward to every later stored
estimate and to the current one (for this constant-velocity model: position correction
plus velocity correction times the elapsed time; the covariance is re-propagated). Since
fixes arrive in the order of their validity times this is exactly the filter that fuses
each fix on time, seen ``latency_s`` later.

The three axes have the same noise and the same measurement times, so they share one
2x2 covariance. The filter works in plain Python floats (a few microseconds per sample, about
twice that at a fix). See docs/sensors-and-estimation.md.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from harness.scenario import GnssSensor, NavigationSettings
from harness.sensors.suite import GnssFix, SensorSample

#: Lower bound of the GNSS measurement standard deviations (m, m/s) the filter assumes.
SIGMA_FLOOR: float = 1e-7

#: Stored history beyond the receiver latency (s).
HISTORY_MARGIN_S: float = 1.0


@dataclass(eq=False, slots=True)
class NavEstimate:
    """Navigation estimate at one sample.

    Attributes
    ----------
    t_s : time (s)
    pos_ned : position ``(north, east, down)`` as floats (m, NED; down = -altitude)
    vel_ned : ground velocity ``(v_n, v_e, v_d)`` as floats (m/s, NED)
    pos_var_m2 : position variance per axis (m^2)
    vel_var_m2ps2 : velocity variance per axis (m^2/s^2)
    """

    t_s: float
    pos_ned: tuple[float, float, float]
    vel_ned: tuple[float, float, float]
    pos_var_m2: float
    vel_var_m2ps2: float

    @property
    def pos_sigma_m(self) -> float:
        """1-sigma position uncertainty per horizontal axis (m)."""
        return math.sqrt(self.pos_var_m2)

    @property
    def vel_sigma_mps(self) -> float:
        """1-sigma velocity uncertainty per horizontal axis (m/s)."""
        return math.sqrt(self.vel_var_m2ps2)


class _Entry:
    """One stored estimate: time, state per axis and the shared covariance."""

    __slots__ = ("dt", "pos", "ppp", "ppv", "pvv", "t", "vel")

    def __init__(self, t: float, dt: float, pos: tuple[float, float, float], vel: tuple[float, float, float],
                 ppp: float, ppv: float, pvv: float) -> None:
        self.t, self.dt, self.pos, self.vel = t, dt, pos, vel
        self.ppp, self.ppv, self.pvv = ppp, ppv, pvv


class NavigationFilter:
    """Position/velocity Kalman filter with delayed GNSS fusion (see the module docstring).

    Parameters
    ----------
    settings : filter tuning (``accel_noise_mps2``, m/s^2)
    gnss : the receiver model; its sigmas set the measurement noise (the latency comes
        with each fix as :attr:`~harness.sensors.suite.GnssFix.t_valid_s`)
    """

    def __init__(self, settings: NavigationSettings, gnss: GnssSensor) -> None:
        self.settings = settings
        self._q2 = settings.accel_noise_mps2 ** 2
        self._r_pos = gnss.pos_sigma_m ** 2 + gnss.pos_drift_sigma_m ** 2 + SIGMA_FLOOR ** 2
        self._r_vel = gnss.vel_sigma_mps ** 2 + SIGMA_FLOOR ** 2
        self._keep_s = gnss.latency_s + HISTORY_MARGIN_S
        self._hist: deque[_Entry] = deque()

    @property
    def initialised(self) -> bool:
        """True once the first fix has been received."""
        return bool(self._hist)

    # ------------------------------------------------------------------ internals
    def _propagate_cov(self, ppp: float, ppv: float, pvv: float, dt: float) -> tuple[float, float, float]:
        """``Phi P Phi' + Q`` over ``dt`` for the constant-velocity model.

        ``Q = s^2 [[dt^4/3, dt^3/2], [dt^3/2, dt^2]]`` with ``s = accel_noise_mps2``: the
        velocity variance of a mean-acceleration error ``s`` per interval, with the
        acceleration free to vary inside the interval (white acceleration of PSD
        ``s^2 dt``). This ``Q`` has full rank, so the filter keeps trusting a fix even when
        the receiver is ideal.
        """
        q2 = self._q2
        dt2 = dt * dt
        return (ppp + 2.0 * dt * ppv + dt2 * pvv + q2 * dt2 * dt2 / 3.0,
                ppv + dt * pvv + 0.5 * q2 * dt2 * dt,
                pvv + q2 * dt2)

    def _fuse(self, fix: GnssFix) -> None:
        """Fuse one fix against the stored estimate nearest its validity time."""
        hist = self._hist
        t_valid = fix.t_valid_s
        j = len(hist) - 1
        while j > 0 and abs(hist[j - 1].t - t_valid) <= abs(hist[j].t - t_valid):
            j -= 1
        e = hist[j]
        shift = e.t - t_valid  # carry the fix to the stored time (constant velocity)
        ppp, ppv, pvv = e.ppp, e.ppv, e.pvv
        s11, s12, s22 = ppp + self._r_pos, ppv, pvv + self._r_vel
        det = s11 * s22 - s12 * s12
        i11, i12, i22 = s22 / det, -s12 / det, s11 / det
        # K = P S^-1 (P, S symmetric 2x2)
        k11 = ppp * i11 + ppv * i12
        k12 = ppp * i12 + ppv * i22
        k21 = ppv * i11 + pvv * i12
        k22 = ppv * i12 + pvv * i22
        zp0, zp1, zp2 = fix.pos_ned
        zv0, zv1, zv2 = fix.vel_ned
        ep0, ep1, ep2 = e.pos
        ev0, ev1, ev2 = e.vel
        yp0, yv0 = zp0 + zv0 * shift - ep0, zv0 - ev0  # innovations per axis
        yp1, yv1 = zp1 + zv1 * shift - ep1, zv1 - ev1
        yp2, yv2 = zp2 + zv2 * shift - ep2, zv2 - ev2
        dp0, dv0 = k11 * yp0 + k12 * yv0, k21 * yp0 + k22 * yv0  # corrections per axis
        dp1, dv1 = k11 * yp1 + k12 * yv1, k21 * yp1 + k22 * yv1
        dp2, dv2 = k11 * yp2 + k12 * yv2, k21 * yp2 + k22 * yv2
        # (I - K) P
        n_ppp = (1.0 - k11) * ppp - k12 * ppv
        n_ppv = (1.0 - k11) * ppv - k12 * pvv
        n_pvv = -k21 * ppv + (1.0 - k22) * pvv
        cov = (n_ppp, n_ppv, n_pvv)
        t_j = e.t
        for i in range(j, len(hist)):
            h = hist[i]
            el = h.t - t_j
            if i > j:
                cov = self._propagate_cov(*cov, h.dt)
            p0, p1, p2 = h.pos
            v0, v1, v2 = h.vel
            h.pos = (p0 + dp0 + dv0 * el, p1 + dp1 + dv1 * el, p2 + dp2 + dv2 * el)
            h.vel = (v0 + dv0, v1 + dv1, v2 + dv2)
            h.ppp, h.ppv, h.pvv = cov

    def _start(self, sample: SensorSample) -> None:
        """Initialise from the sample's first fix."""
        if not sample.gnss:
            raise ValueError(f"navigation filter needs a GNSS fix in its first sample (t = {sample.t_s} s)")
        fix = sample.gnss[0]
        age = sample.t_s - fix.t_valid_s
        vel = tuple(float(v) for v in fix.vel_ned)
        pos = tuple(float(p) + v * age for p, v in zip(fix.pos_ned, vel))
        self._hist.append(_Entry(sample.t_s, 0.0, pos, vel, self._r_pos, 0.0, self._r_vel))
        for extra in sample.gnss[1:]:
            self._fuse(extra)

    # ------------------------------------------------------------------ public
    def update(self, sample: SensorSample) -> NavEstimate:
        """Propagate to ``sample.t_s`` with the IMU, fuse the arrived fixes, return the estimate.

        Parameters
        ----------
        sample : the sensors' sample (the first one must carry a fix)

        Returns
        -------
        NavEstimate
            estimate at ``sample.t_s`` (NED, SI)
        """
        hist = self._hist
        if not hist:
            self._start(sample)
        else:
            last = hist[-1]
            t = sample.t_s
            dt = t - last.t
            d0, d1, d2 = sample.delta_vel_ned
            p0, p1, p2 = last.pos
            v0, v1, v2 = last.vel
            pos = (p0 + (v0 + 0.5 * d0) * dt, p1 + (v1 + 0.5 * d1) * dt, p2 + (v2 + 0.5 * d2) * dt)
            vel = (v0 + d0, v1 + d1, v2 + d2)
            hist.append(_Entry(t, dt, pos, vel, *self._propagate_cov(last.ppp, last.ppv, last.pvv, dt)))
            keep_after = t - self._keep_s
            while len(hist) > 2 and hist[1].t < keep_after:
                hist.popleft()
            for fix in sample.gnss:
                self._fuse(fix)
        cur = hist[-1]
        return NavEstimate(cur.t, cur.pos, cur.vel, cur.ppp, cur.pvv)

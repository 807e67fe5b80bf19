"""Wind estimator: the airspeed selector's 3-state EKF of PX4 (``src/lib/wind_estimator``).

States ``x = [w_n, w_e, k]``: the horizontal wind (m/s, NED, blowing toward; no vertical
wind is assumed) and the airspeed scale ``k`` (measured / true airspeed). Two
measurements are fused at every call:

- the measured airspeed, predicted as ``k * |v_g - w|`` with the 3-D air-relative
  velocity ``v_g - w = (v_n - w_n, v_e - w_e, v_d)`` (m/s);
- a zero-sideslip pseudo-measurement: the air-relative velocity rotated into the body
  frame (roll, pitch, yaw as ZYX Euler angles) has no body-y component; the filter fuses
  ``beta = v_y / v_x = 0`` (the small-angle sideslip).

The wind and the scale are random walks (process noise ``wind_nsd_mps2`` in
m/s^2/sqrt(Hz), ``scale_nsd`` in 1/sqrt(Hz)); the measurement noises are
``airspeed_noise_mps`` (m/s) and ``sideslip_noise_rad`` (rad). Airspeed alone cannot tell
wind from a scale error on a straight line; the sideslip measurement observes the wind
across the body axis, and turns rotate the geometry so that the scale becomes observable.

As in PX4, every innovation passes a gate (:data:`AIRSPEED_GATE_SD`,
:data:`SIDESLIP_GATE_SD` standard deviations) so that a single bad sample is ignored, and a
measurement rejected without a break for :data:`REINIT_AFTER_S` (a real change of the wind
larger than the filter believes possible) re-initialises the wind from the wind triangle,
keeping the scale estimate. The filter starts from the wind triangle of its first call:
``w = v_g - (V_meas / k) * (horizontal body-x direction)``, ``k = 1``.

Where this differs from PX4: by default the filter runs at every call (the guidance
rate), with the noises tuned for that, where PX4's airspeed selector runs every 100 ms
(``estimation.wind.rate_hz: 10`` gives that schedule, the estimate held in between); the sideslip gate is
3 standard deviations (PX4: 1, with a larger sideslip noise); and the scale is corrected
only while banked (:data:`SCALE_LEARN_MIN_BANK_RAD`), since on a straight line
turbulence would otherwise walk it along the scale/along-track-wind ambiguity. A real
sideslip (an imperfectly coordinated turn) and turbulence bias the scale by a few tenths
to a few percent. See docs/sensors-and-estimation.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from harness.scenario import WindEstimatorSettings

#: Tolerance (s) of the schedule of :attr:`WindEstimatorSettings.rate_hz`, so that call
#: intervals that add up to the period (in floating point, a hair short) still reach it.
SCHEDULE_EPS_S: float = 1e-6
#: Gate of the airspeed innovation (standard deviations of its predicted spread).
AIRSPEED_GATE_SD: float = 3.0
#: Gate of the sideslip innovation (standard deviations).
SIDESLIP_GATE_SD: float = 3.0
#: A measurement rejected without a break for this long re-initialises the wind (s).
REINIT_AFTER_S: float = 1.0
#: Initial uncertainty of the wind triangle: ground velocity (m/s), heading and sideslip (rad).
INIT_GROUND_VEL_SIGMA_MPS: float = 0.3
INIT_HEADING_SIGMA_RAD: float = math.radians(5.0)
INIT_SIDESLIP_SIGMA_RAD: float = math.radians(5.0)
#: Initial 1-sigma of the airspeed scale.
INIT_SCALE_SIGMA: float = 0.03
#: Covariance limits (PX4's sanity checks): wind variance (m^2/s^2), scale variance.
MAX_WIND_VAR: float = 25.0
MAX_SCALE_VAR: float = 0.1
#: Range the airspeed scale estimate is kept in.
SCALE_LIMITS: tuple[float, float] = (0.5, 1.5)
#: Below this body-x air-relative speed (m/s) the sideslip is not fused.
MIN_BODY_X_SPEED_MPS: float = 1.0
#: The scale is corrected only while banked at least this much (rad): on a straight line
#: a scale error and the along-track wind cannot be told apart, and turbulence would walk
#: the scale along that ambiguity. Below it the scale is a "consider" state (its
#: uncertainty is kept in the covariance, its value left alone).
SCALE_LEARN_MIN_BANK_RAD: float = math.radians(10.0)


@dataclass(eq=False, slots=True)
class WindEstimate:
    """Wind estimator output.

    Attributes
    ----------
    wind_ne : horizontal wind ``(w_n, w_e)`` as floats (m/s, NED, blowing toward)
    airspeed_scale : estimated airspeed scale, measured / true airspeed
    wind_var_ne : variances of ``(w_n, w_e)`` as floats (m^2/s^2)
    """

    wind_ne: tuple[float, float]
    airspeed_scale: float
    wind_var_ne: tuple[float, float]

    @property
    def wind_sigma_ne(self) -> tuple[float, float]:
        """1-sigma of ``(w_n, w_e)`` as floats (m/s; 0 for a negative variance)."""
        v_n, v_e = self.wind_var_ne
        return math.sqrt(max(v_n, 0.0)), math.sqrt(max(v_e, 0.0))

    @property
    def wind_ne_mps(self) -> np.ndarray:
        """Horizontal wind ``(w_n, w_e)`` as a new array (m/s, NED, blowing toward)."""
        return np.array(self.wind_ne)

    @property
    def wind_sigma_ne_mps(self) -> np.ndarray:
        """1-sigma of ``(w_n, w_e)`` as a new array (m/s)."""
        return np.array(self.wind_sigma_ne)


class WindEstimator:
    """Wind and airspeed-scale EKF (see the module docstring).

    Parameters
    ----------
    settings : process and measurement noise of the filter
    """

    def __init__(self, settings: WindEstimatorSettings) -> None:
        self.settings = settings
        self._qw = settings.wind_nsd_mps2 ** 2
        self._qk = settings.scale_nsd ** 2
        self._r_tas = settings.airspeed_noise_mps ** 2
        self._r_beta = settings.sideslip_noise_rad ** 2
        self._x: list[float] | None = None
        #: Covariance, the 3x3 matrix row by row as 9 floats (kept in full, not as a
        #: triangle, so that its rounding is that of the full matrix update).
        self._p: list[float] = [0.0] * 9
        self._tas_rejected_s = 0.0
        self._beta_rejected_s = 0.0
        #: The filter's period (s; 0: every call), the time since it last ran and its last
        #: estimate, returned unchanged until a period has passed.
        self._period_s = 1.0 / settings.rate_hz if settings.rate_hz else 0.0
        self._since_s = 0.0
        self._held: WindEstimate | None = None
        #: Number of re-initialisations after persistent rejection (diagnostics).
        self.resets: int = 0
        #: Last innovations (airspeed m/s, sideslip rad) and whether they were fused.
        self.last_innovations: tuple[float, float] = (0.0, 0.0)
        self.last_fused: tuple[bool, bool] = (False, False)

    @property
    def initialised(self) -> bool:
        """True after the first call."""
        return self._x is not None

    # ------------------------------------------------------------------ internals
    def _initialise(self, vel: tuple[float, float, float], airspeed: float, yaw: float,
                    scale: float, scale_var: float) -> None:
        """Wind triangle with zero sideslip, and its covariance (linearised)."""
        vn, ve, vd = vel
        tas = airspeed / scale
        v_h = math.sqrt(max(tas * tas - vd * vd, 0.0))
        c, s = math.cos(yaw), math.sin(yaw)
        self._x = [vn - v_h * c, ve - v_h * s, scale]
        lat = v_h * v_h * (INIT_HEADING_SIGMA_RAD ** 2 + INIT_SIDESLIP_SIGMA_RAD ** 2)
        dw_dk = tas / scale  # d(wind)/dk along (c, s): w = v - (V_meas / k) d
        lon = self._r_tas / (scale * scale) + dw_dk * dw_dk * scale_var
        gv = INIT_GROUND_VEL_SIGMA_MPS ** 2
        p01 = (lon - lat) * c * s
        p02 = dw_dk * scale_var * c
        p12 = dw_dk * scale_var * s
        self._p = [gv + lon * c * c + lat * s * s, p01, p02,
                   p01, gv + lon * s * s + lat * c * c, p12,
                   p02, p12, scale_var]
        self._tas_rejected_s = self._beta_rejected_s = 0.0

    def _fuse(self, h0: float, h1: float, h2: float, innov: float, r: float, gate: float,
              learn_scale: bool) -> bool:
        """Scalar EKF update with Jacobian ``(h0, h1, h2)``; False (and no change) if gated out.

        With ``learn_scale`` False the scale's gain is zeroed (Schmidt "consider" update:
        Joseph form, valid for that sub-optimal gain). Written out element by element in
        plain floats (a few hundred nanoseconds instead of microseconds with numpy).
        """
        p00, p01, p02, p10, p11, p12, p20, p21, p22 = self._p
        ph0 = p00 * h0 + p01 * h1 + p02 * h2  # P h
        ph1 = p10 * h0 + p11 * h1 + p12 * h2
        ph2 = p20 * h0 + p21 * h1 + p22 * h2
        s = h0 * ph0 + h1 * ph1 + h2 * ph2 + r
        if not s > 0.0 or innov * innov > gate * gate * s:
            return False
        x = self._x
        k0, k1 = ph0 / s, ph1 / s
        x[0] += k0 * innov
        x[1] += k1 * innov
        if learn_scale:  # K = P h / s;  P <- P - K (P h)'
            k2 = ph2 / s
            x[2] += k2 * innov
            self._p = [p00 - k0 * ph0, p01 - k0 * ph1, p02 - k0 * ph2,
                       p10 - k1 * ph0, p11 - k1 * ph1, p12 - k1 * ph2,
                       p20 - k2 * ph0, p21 - k2 * ph1, p22 - k2 * ph2]
            return True
        # K = (ph0, ph1, 0) / s;  P <- P - K ph' - ph K' + K K' s  (Joseph form with this K;
        # the terms of K's zero third element are left out)
        self._p = [p00 + (-k0 * ph0 - ph0 * k0 + k0 * k0 * s), p01 + (-k0 * ph1 - ph0 * k1 + k0 * k1 * s),
                   p02 - k0 * ph2,
                   p10 + (-k1 * ph0 - ph1 * k0 + k1 * k0 * s), p11 + (-k1 * ph1 - ph1 * k1 + k1 * k1 * s),
                   p12 - k1 * ph2,
                   p20 - ph2 * k0, p21 - ph2 * k1, p22]
        return True

    def _sanity(self) -> None:
        """PX4's limits: bounded variances, scale in range, finite state."""
        p, x = self._p, self._x
        if p[0] > MAX_WIND_VAR:
            p[0] = MAX_WIND_VAR
        if p[4] > MAX_WIND_VAR:
            p[4] = MAX_WIND_VAR
        if p[8] > MAX_SCALE_VAR:
            p[8] = MAX_SCALE_VAR
        if x[2] < SCALE_LIMITS[0]:
            x[2] = SCALE_LIMITS[0]
        if x[2] > SCALE_LIMITS[1]:
            x[2] = SCALE_LIMITS[1]

    def _estimate(self) -> WindEstimate:
        x, p = self._x, self._p
        return WindEstimate((x[0], x[1]), x[2], (p[0], p[4]))

    # ------------------------------------------------------------------ public
    def update(self, dt_s: float, vel_ned_mps: Sequence[float] | np.ndarray, airspeed_meas_mps: float,
               roll_rad: float, pitch_rad: float, yaw_rad: float) -> WindEstimate:
        """Propagate over ``dt_s`` and fuse one airspeed and one zero-sideslip measurement
        (on the schedule of ``rate_hz``, when set: the filter runs once a period has passed
        since it last ran, over that whole time; in between the last estimate is returned).

        Parameters
        ----------
        dt_s : time since the previous call (s)
        vel_ned_mps : ground velocity ``(v_n, v_e, v_d)`` (m/s, NED; any sequence of three
            numbers), e.g. the navigation filter's
            :attr:`~harness.estimation.navigation.NavEstimate.vel_ned`
        airspeed_meas_mps : measured airspeed (m/s, before any scale correction)
        roll_rad, pitch_rad, yaw_rad : attitude, ZYX Euler angles (rad; yaw clockwise from
            north)

        Returns
        -------
        WindEstimate
            wind (NED, blowing toward) and airspeed scale after this call
        """
        if self._period_s:
            return self._update_on_schedule(dt_s, vel_ned_mps, airspeed_meas_mps, roll_rad, pitch_rad, yaw_rad)
        return self._run(dt_s, vel_ned_mps, airspeed_meas_mps, roll_rad, pitch_rad, yaw_rad)

    def _run(self, dt_s: float, vel_ned_mps: Sequence[float] | np.ndarray, airspeed_meas_mps: float,
             roll_rad: float, pitch_rad: float, yaw_rad: float) -> WindEstimate:
        """One filter step (:meth:`update` without the schedule)."""
        vn, ve, vd = vel_ned_mps
        if self._x is None:
            self._initialise((vn, ve, vd), airspeed_meas_mps, yaw_rad, 1.0, INIT_SCALE_SIGMA ** 2)
            return self._estimate()
        p, x = self._p, self._x
        q_wind = self._qw * dt_s
        p[0] += q_wind
        p[4] += q_wind
        p[8] += self._qk * dt_s
        # airspeed: k |v - w|
        rn, re = vn - x[0], ve - x[1]
        a = math.sqrt(rn * rn + re * re + vd * vd)
        tas_innov, beta_innov = 0.0, 0.0
        learn = abs(roll_rad) >= SCALE_LEARN_MIN_BANK_RAD
        tas_ok = beta_ok = False
        if a > 1e-6:
            k = x[2]
            tas_innov = airspeed_meas_mps - k * a
            neg_k = -k
            tas_ok = self._fuse(neg_k * rn / a, neg_k * re / a, a, tas_innov, self._r_tas, AIRSPEED_GATE_SD,
                                learn)
        # sideslip: body-y / body-x of the air-relative velocity
        cos, sin = math.cos, math.sin
        cr, sr = cos(roll_rad), sin(roll_rad)
        cp, sp = cos(pitch_rad), sin(pitch_rad)
        cy, sy = cos(yaw_rad), sin(yaw_rad)
        r00, r10, r20 = cp * cy, cp * sy, -sp
        sr_sp = sr * sp
        r01, r11, r21 = sr_sp * cy - cr * sy, sr_sp * sy + cr * cy, sr * cp
        rn, re = vn - x[0], ve - x[1]
        bx = r00 * rn + r10 * re + r20 * vd
        by = r01 * rn + r11 * re + r21 * vd
        if bx > MIN_BODY_X_SPEED_MPS:
            beta = by / bx
            inv = 1.0 / bx
            beta_innov = -beta
            beta_ok = self._fuse((-r01 + beta * r00) * inv, (-r11 + beta * r10) * inv, 0.0, beta_innov,
                                 self._r_beta, SIDESLIP_GATE_SD, learn)
        tas_rejected = self._tas_rejected_s = 0.0 if tas_ok else self._tas_rejected_s + dt_s
        beta_rejected = self._beta_rejected_s = 0.0 if beta_ok else self._beta_rejected_s + dt_s
        self.last_innovations = (tas_innov, beta_innov)
        self.last_fused = (tas_ok, beta_ok)
        if tas_rejected > REINIT_AFTER_S or beta_rejected > REINIT_AFTER_S:
            self._initialise((vn, ve, vd), airspeed_meas_mps, yaw_rad, x[2], self._p[8])
            self.resets += 1
        self._sanity()
        return self._estimate()

    def _update_on_schedule(self, dt_s: float, vel_ned_mps: Sequence[float] | np.ndarray,
                            airspeed_meas_mps: float, roll_rad: float, pitch_rad: float,
                            yaw_rad: float) -> WindEstimate:
        """:meth:`_run` at most every ``1 / rate_hz`` s: the filter runs over the time since it
        last ran once that reaches the period; in between the last estimate is returned."""
        self._since_s += dt_s
        if self._held is not None and self._since_s < self._period_s - SCHEDULE_EPS_S:
            return self._held
        dt_s, self._since_s = self._since_s, 0.0
        self._held = self._run(dt_s, vel_ned_mps, airspeed_meas_mps, roll_rad, pitch_rad, yaw_rad)
        return self._held

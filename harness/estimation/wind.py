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
to a few percent.

The filter as implemented (:func:`run`, :func:`fuse`), over a call interval ``dt``::

    predict:  x <- F x = x,   P <- F P F' + Q dt,   F = I,   Q = diag(q_w, q_w, q_k)
    each measurement (scalar), innovation y = z - h(x), Jacobian H = dh/dx:
        S = H P H' + R
        gate: reject when y^2 / S > gate^2 (the normalised innovation)
        K = P H' / S                 (K_k = 0 unless banked: the consider update)
        x <- x + K y
        P <- (I - K H) P             (the standard form, the optimal gain)
        P <- (I - K H) P (I - K H)' + K R K'   (Joseph form, the consider gain; computed
                                                expanded: P - K (P H')' - (P H') K' + K S K')

with ``q_w = wind_nsd_mps2^2``, ``q_k = scale_nsd^2``; for the airspeed
``h = k |v_g - w|``, ``H = [-k (v_n - w_n) / |.|, -k (v_e - w_e) / |.|, |v_g - w|]``,
``R = airspeed_noise_mps^2``; for the sideslip ``h = v_y / v_x`` (the air-relative
velocity in the body frame, ``v_b = C' (v_g - w)`` with ``C`` the body-to-NED rotation),
``H = [(-C_n,y + beta C_n,x) / v_x, (-C_e,y + beta C_e,x) / v_x, 0]``,
``R = sideslip_noise_rad^2``.

The filter is written once, as these functions over its parameters and state (numpy
structured records, :data:`PARAMS` and :data:`STATE`: ``x``, ``P`` and the gate timers),
compiled by numba (:func:`harness.jit.jit`); :class:`WindEstimator` wraps them. See
docs/sensors-and-estimation.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from harness.jit import jit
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

#: Filter tuning: the process noise ``diag(Q)`` per second (``q_w, q_w, q_k``; m^2/s^3,
#: 1/s), the measurement noise variances (m^2/s^2, rad^2), the period of the schedule (s;
#: 0: every call).
PARAMS = np.dtype([("q_per_s", "f8", 3), ("r_airspeed_m2ps2", "f8"), ("r_sideslip_rad2", "f8"),
                   ("period_s", "f8")])
#: The filter's state: ``x = [w_n, w_e, k]`` (m/s, NED, blowing toward; measured / true
#: airspeed) and its covariance ``P``; how long each measurement (airspeed, sideslip) has
#: been rejected without a break (s), its last innovation (m/s, rad) and whether it was
#: fused; the time since the filter last ran (s, on a schedule); the re-initialisations.
STATE = np.dtype([("initialised", "?"), ("x", "f8", 3), ("P", "f8", (3, 3)), ("rejected_s", "f8", 2),
                  ("innovation", "f8", 2),
                  ("fused_airspeed", "?"), ("fused_sideslip", "?"), ("since_s", "f8"), ("resets", "i8")])


@jit()
def _dot(a, b):
    """``a . b``, summed in index order."""
    c = a[0] * b[0]
    for i in range(1, a.shape[0]):
        c += a[i] * b[i]
    return c


@jit()
def _mat_vec(A, v):
    """``A v``, each element summed in index order."""
    out = np.empty(A.shape[0])
    for i in range(A.shape[0]):
        out[i] = _dot(A[i], v)
    return out


@jit()
def body_to_ned(roll, pitch, yaw):
    """The rotation ``C`` from body to NED axes of ZYX Euler angles (rad): its columns are the
    body x, y, z axes in NED."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    sr_sp, cr_sp = sr * sp, cr * sp
    C = np.empty((3, 3))
    C[0, 0], C[0, 1], C[0, 2] = cp * cy, sr_sp * cy - cr * sy, cr_sp * cy + sr * sy
    C[1, 0], C[1, 1], C[1, 2] = cp * sy, sr_sp * sy + cr * cy, cr_sp * sy - sr * cy
    C[2, 0], C[2, 1], C[2, 2] = -sp, sr * cp, cr * cp
    return C


@jit()
def initialise(params, state, vn, ve, vd, airspeed_meas, yaw, scale, scale_var):
    """Wind triangle with zero sideslip at ``scale``, and its covariance (linearised):
    ``w = v_g - (V_meas / k) [cos yaw, sin yaw]`` (horizontal part of the air-relative speed)."""
    p, s = params[0], state[0]
    x, P = s["x"], s["P"]
    tas = airspeed_meas / scale
    v_h2 = tas * tas - vd * vd
    v_h = math.sqrt(0.0 if v_h2 < 0.0 else v_h2)
    c, sn = math.cos(yaw), math.sin(yaw)
    x[0], x[1], x[2] = vn - v_h * c, ve - v_h * sn, scale
    lat = v_h * v_h * (INIT_HEADING_SIGMA_RAD ** 2 + INIT_SIDESLIP_SIGMA_RAD ** 2)
    dw_dk = tas / scale  # d(wind)/dk along (c, s): w = v - (V_meas / k) d
    lon = p["r_airspeed_m2ps2"] / (scale * scale) + dw_dk * dw_dk * scale_var
    gv = INIT_GROUND_VEL_SIGMA_MPS ** 2
    P[0, 0], P[0, 1], P[0, 2] = gv + lon * c * c + lat * sn * sn, (lon - lat) * c * sn, dw_dk * scale_var * c
    P[1, 0], P[1, 1], P[1, 2] = P[0, 1], gv + lon * sn * sn + lat * c * c, dw_dk * scale_var * sn
    P[2, 0], P[2, 1], P[2, 2] = P[0, 2], P[1, 2], scale_var
    s["rejected_s"][0] = s["rejected_s"][1] = 0.0
    s["initialised"] = True


@jit()
def fuse(x, P, H, y, R, gate_sd, learn_scale):
    """Scalar EKF update of ``x``, ``P`` in place with innovation ``y``, Jacobian ``H`` and
    noise variance ``R``; False (and no change) when gated out.

    With ``learn_scale`` False the scale's gain is zeroed (Schmidt "consider" update), for
    which the Joseph form is the valid covariance update.
    """
    PHt = _mat_vec(P, H)
    S = _dot(H, PHt) + R
    if not S > 0.0 or y * y > gate_sd * gate_sd * S:
        return False
    K = PHt / S
    if not learn_scale:
        K[2] = 0.0
    n = x.shape[0]
    for i in range(n):
        x[i] += K[i] * y
    if learn_scale:  # P <- (I - K H) P = P - K (P H')'
        for i in range(n):
            for j in range(n):
                P[i, j] -= K[i] * PHt[j]
    else:  # P <- (I - K H) P (I - K H)' + K R K' = P - K (P H')' - (P H') K' + K S K'
        for i in range(n):
            for j in range(n):
                P[i, j] += -K[i] * PHt[j] - PHt[i] * K[j] + K[i] * K[j] * S
    return True


@jit()
def run(params, state, dt, vn, ve, vd, airspeed_meas, roll, pitch, yaw):
    """One filter step over ``dt`` (s): predict, fuse the airspeed and the zero sideslip
    (ground velocity m/s NED, measured airspeed m/s, ZYX Euler angles rad), re-initialise
    after a persistent rejection, apply the limits. The first call initialises."""
    p, s = params[0], state[0]
    if not s["initialised"]:
        initialise(params, state, vn, ve, vd, airspeed_meas, yaw, 1.0, INIT_SCALE_SIGMA ** 2)
        return
    x, P = s["x"], s["P"]
    Q = p["q_per_s"]
    for i in range(3):  # F = I
        P[i, i] += Q[i] * dt
    learn = abs(roll) >= SCALE_LEARN_MIN_BANK_RAD
    # airspeed: h = k |v_g - w|
    rn, re = vn - x[0], ve - x[1]
    a = math.sqrt(rn * rn + re * re + vd * vd)
    tas_innov, beta_innov = 0.0, 0.0
    tas_ok = beta_ok = False
    if a > 1e-6:
        k = x[2]
        tas_innov = airspeed_meas - k * a
        H = np.array((-k * rn / a, -k * re / a, a))
        tas_ok = fuse(x, P, H, tas_innov, p["r_airspeed_m2ps2"], AIRSPEED_GATE_SD, learn)
    # sideslip: h = v_y / v_x of the air-relative velocity in body axes, v_b = C' (v_g - w)
    C = body_to_ned(roll, pitch, yaw)
    rn, re = vn - x[0], ve - x[1]
    bx = C[0, 0] * rn + C[1, 0] * re + C[2, 0] * vd
    by = C[0, 1] * rn + C[1, 1] * re + C[2, 1] * vd
    if bx > MIN_BODY_X_SPEED_MPS:
        beta = by / bx
        inv = 1.0 / bx
        beta_innov = -beta
        H = np.array(((-C[0, 1] + beta * C[0, 0]) * inv, (-C[1, 1] + beta * C[1, 0]) * inv, 0.0))
        beta_ok = fuse(x, P, H, beta_innov, p["r_sideslip_rad2"], SIDESLIP_GATE_SD, learn)
    rejected = s["rejected_s"]
    rejected[0] = 0.0 if tas_ok else rejected[0] + dt
    rejected[1] = 0.0 if beta_ok else rejected[1] + dt
    s["innovation"][0], s["innovation"][1] = tas_innov, beta_innov
    s["fused_airspeed"], s["fused_sideslip"] = tas_ok, beta_ok
    if rejected[0] > REINIT_AFTER_S or rejected[1] > REINIT_AFTER_S:
        initialise(params, state, vn, ve, vd, airspeed_meas, yaw, x[2], P[2, 2])
        s["resets"] += 1
    # PX4's limits: bounded variances, scale in range
    if P[0, 0] > MAX_WIND_VAR:
        P[0, 0] = MAX_WIND_VAR
    if P[1, 1] > MAX_WIND_VAR:
        P[1, 1] = MAX_WIND_VAR
    if P[2, 2] > MAX_SCALE_VAR:
        P[2, 2] = MAX_SCALE_VAR
    if x[2] < SCALE_LIMITS[0]:
        x[2] = SCALE_LIMITS[0]
    if x[2] > SCALE_LIMITS[1]:
        x[2] = SCALE_LIMITS[1]


@jit()
def update(params, state, dt, vn, ve, vd, airspeed_meas, roll, pitch, yaw):
    """:func:`run` on the schedule of ``period_s`` (every call when 0): once a period has
    passed since the filter last ran, over that whole time. True when it ran."""
    p, s = params[0], state[0]
    if p["period_s"] != 0.0:
        s["since_s"] += dt
        if s["initialised"] and s["since_s"] < p["period_s"] - SCHEDULE_EPS_S:
            return False
        dt = s["since_s"]
        s["since_s"] = 0.0
    run(params, state, dt, vn, ve, vd, airspeed_meas, roll, pitch, yaw)
    return True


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

    Attributes
    ----------
    params, state : the tuning (:data:`PARAMS`) and the filter's state (:data:`STATE`),
        each a one-record array
    """

    def __init__(self, settings: WindEstimatorSettings) -> None:
        self.settings = settings
        p = self.params = np.zeros(1, PARAMS)
        p["q_per_s"] = (settings.wind_nsd_mps2 ** 2, settings.wind_nsd_mps2 ** 2, settings.scale_nsd ** 2)
        p["r_airspeed_m2ps2"] = settings.airspeed_noise_mps ** 2
        p["r_sideslip_rad2"] = settings.sideslip_noise_rad ** 2
        p["period_s"] = 1.0 / settings.rate_hz if settings.rate_hz else 0.0
        self.state = np.zeros(1, STATE)

    @property
    def initialised(self) -> bool:
        """True after the first call."""
        return bool(self.state[0]["initialised"])

    @property
    def resets(self) -> int:
        """Number of re-initialisations after persistent rejection (diagnostics)."""
        return int(self.state[0]["resets"])

    @property
    def last_innovations(self) -> tuple[float, float]:
        """Last innovations (airspeed m/s, sideslip rad)."""
        return tuple(self.state[0]["innovation"].tolist())

    @property
    def last_fused(self) -> tuple[bool, bool]:
        """Whether the last airspeed and sideslip measurements were fused."""
        s = self.state[0]
        return bool(s["fused_airspeed"]), bool(s["fused_sideslip"])

    def estimate(self) -> WindEstimate:
        """The current estimate (held between the runs of a schedule)."""
        s = self.state[0]
        w_n, w_e, k = s["x"].tolist()
        return WindEstimate((w_n, w_e), k, (float(s["P"][0, 0]), float(s["P"][1, 1])))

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
        vn, ve, vd = (float(v) for v in vel_ned_mps)
        update(self.params, self.state, float(dt_s), vn, ve, vd, float(airspeed_meas_mps), float(roll_rad),
               float(pitch_rad), float(yaw_rad))
        return self.estimate()

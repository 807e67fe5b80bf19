"""Navigation filter: position and ground velocity from the IMU and delayed GNSS fixes.

A linear Kalman filter with the state ``x = [position, velocity]`` on each NED axis. The
three axes have the same noise and the same measurement times, so they share one 2x2
covariance ``P``. Between samples, over ``dt``, with the IMU's change of ground velocity
``dv``::

    x <- F x + [dt / 2, 1] dv,    F = [[1, dt], [0, 1]]
    P <- F P F' + Q,              Q = s^2 [[dt^4 / 3, dt^3 / 2], [dt^3 / 2, dt^2]]

(``s = accel_noise_mps2``, :func:`propagate_cov`). A GNSS fix measures position and
velocity, ``H = I``, with ``R = diag(pos_sigma^2 + drift_sigma^2, vel_sigma^2)`` (never
below :data:`SIGMA_FLOOR` squared, so that an ideal receiver does not make the filter
singular)::

    S = H P H' + R,    K = P H' S^-1,    x <- x + K (z - H x),    P <- (I - K H) P

(:func:`fuse`; ``P`` is kept symmetric, its lower element the upper one).

Fixes arrive ``latency_s`` after the time they refer to, so the filter fuses them where
they belong (delayed fusion): it keeps the estimates of the last
:data:`HISTORY_MARGIN_S` plus one latency, forms the innovation of a fix against the
estimate at its validity time, and carries the correction forward to every later stored
estimate and to the current one (for this constant-velocity model: position correction
plus velocity correction times the elapsed time; the covariance is re-propagated). Since
fixes arrive in the order of their validity times this is exactly the filter that fuses
each fix on time, seen ``latency_s`` later.

The filter is written once, as the functions :func:`update`, :func:`fuse` and
:func:`propagate_cov` over its parameters, state and stored estimates (numpy structured
records, :data:`PARAMS`, :data:`STATE`, :data:`ENTRY`), compiled by numba
(:func:`harness.jit.jit`); :class:`NavigationFilter` wraps them. See
docs/sensors-and-estimation.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.jit import jit
from harness.scenario import GnssSensor, NavigationSettings
from harness.sensors.suite import FIX, SensorSample

#: Lower bound of the GNSS measurement standard deviations (m, m/s) the filter assumes.
SIGMA_FLOOR: float = 1e-7

#: Stored history beyond the receiver latency (s).
HISTORY_MARGIN_S: float = 1.0

#: :func:`needs` bit: the history is full.
GROW_HISTORY: int = 1 << 5
#: :func:`update` status: the filter has not started and the sample carries no fix.
NO_FIRST_FIX: int = -2

#: Filter tuning: acceleration noise variance ``s^2`` (m^2/s^4), ``R``'s diagonal (m^2,
#: m^2/s^2), the history kept (s).
PARAMS = np.dtype([("accel_var_m2ps4", "f8"), ("r_pos_m2", "f8"), ("r_vel_m2ps2", "f8"), ("keep_s", "f8")])
#: The stored estimates: a ring of ``count`` entries from ``head``.
STATE = np.dtype([("head", "i8"), ("count", "i8")])
#: One stored estimate: its time (s), the interval since the previous (s), position (m,
#: NED) and ground velocity (m/s, NED), the covariance of each axis' ``[p, v]``.
ENTRY = np.dtype([("t_s", "f8"), ("dt_s", "f8"), ("pos_ned_m", "f8", 3), ("vel_ned_mps", "f8", 3),
                  ("P", "f8", (2, 2))])


@jit()
def propagate_cov(P, dt, accel_var):
    """``P <- F P F' + Q`` over ``dt`` (s), in place, for the constant-velocity model.

    ``F = [[1, dt], [0, 1]]``, ``Q = s^2 [[dt^4/3, dt^3/2], [dt^3/2, dt^2]]`` with
    ``s^2 = accel_var``: the velocity variance of a mean-acceleration error ``s`` per
    interval, with the acceleration free to vary inside the interval (white acceleration of
    PSD ``s^2 dt``). This ``Q`` has full rank, so the filter keeps trusting a fix even when
    the receiver is ideal. Written out for the symmetric ``P``.
    """
    p_pp, p_pv, p_vv = P[0, 0], P[0, 1], P[1, 1]
    dt2 = dt * dt
    P[0, 0] = p_pp + 2.0 * dt * p_pv + dt2 * p_vv + accel_var * dt2 * dt2 / 3.0
    P[0, 1] = P[1, 0] = p_pv + dt * p_vv + 0.5 * accel_var * dt2 * dt
    P[1, 1] = p_vv + accel_var * dt2


@jit()
def _mat_mul(A, B):
    """``A B`` of 2-D arrays, each element summed in index order."""
    C = np.empty((A.shape[0], B.shape[1]))
    for i in range(A.shape[0]):
        for j in range(B.shape[1]):
            c = A[i, 0] * B[0, j]
            for k in range(1, A.shape[1]):
                c += A[i, k] * B[k, j]
            C[i, j] = c
    return C


@jit()
def _inv2(S):
    """Inverse of a 2x2 matrix (adjugate over determinant)."""
    det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    inv = np.empty((2, 2))
    inv[0, 0], inv[0, 1] = S[1, 1] / det, -S[0, 1] / det
    inv[1, 0], inv[1, 1] = -S[1, 0] / det, S[0, 0] / det
    return inv


@jit()
def _at(hist, state, i):
    """The ``i``-th stored estimate, oldest first."""
    return hist[(state["head"] + i) % hist.shape[0]]


@jit()
def fuse(params, state, hist, fix):
    """Fuse one fix (a :data:`~harness.sensors.suite.FIX`) against the stored estimate
    nearest its validity time and carry the correction to every later one."""
    p, s = params[0], state[0]
    t_valid = fix["t_valid_s"]
    j = s["count"] - 1
    while j > 0 and abs(_at(hist, s, j - 1)["t_s"] - t_valid) <= abs(_at(hist, s, j)["t_s"] - t_valid):
        j -= 1
    e = _at(hist, s, j)
    shift = e["t_s"] - t_valid  # carry the fix to the stored time (constant velocity)
    P = e["P"]
    R = np.zeros((2, 2))
    R[0, 0], R[1, 1] = p["r_pos_m2"], p["r_vel_m2ps2"]
    S = P + R  # H = I
    K = _mat_mul(P, _inv2(S))
    # per axis: y = [z_p + z_v shift - p, z_v - v],  dx = K y
    dp, dv = np.empty(3), np.empty(3)
    z_pos, z_vel, pos, vel = fix["pos_ned_m"], fix["vel_ned_mps"], e["pos_ned_m"], e["vel_ned_mps"]
    for a in range(3):
        y_p, y_v = z_pos[a] + z_vel[a] * shift - pos[a], z_vel[a] - vel[a]
        dp[a] = K[0, 0] * y_p + K[0, 1] * y_v
        dv[a] = K[1, 0] * y_p + K[1, 1] * y_v
    I_K = -K
    I_K[0, 0] += 1.0
    I_K[1, 1] += 1.0
    cov = _mat_mul(I_K, P)  # (I - K H) P
    cov[1, 0] = cov[0, 1]
    t_j = e["t_s"]
    for i in range(j, s["count"]):
        h = _at(hist, s, i)
        el = h["t_s"] - t_j
        if i > j:
            propagate_cov(cov, h["dt_s"], p["accel_var_m2ps4"])
        pos, vel = h["pos_ned_m"], h["vel_ned_mps"]
        for a in range(3):
            pos[a] = pos[a] + dp[a] + dv[a] * el
            vel[a] = vel[a] + dv[a]
        h["P"][:, :] = cov


@jit()
def needs(state, hist):
    """0, or :data:`GROW_HISTORY` when the next :func:`update` has no room. Changes nothing."""
    return GROW_HISTORY if state[0]["count"] == hist.shape[0] else 0


@jit()
def update(params, state, hist, t, dv_n, dv_e, dv_d, fixes, n_fixes):
    """Propagate to ``t`` (s) with the IMU's change of ground velocity ``dv`` (m/s, NED),
    fuse ``fixes[:n_fixes]`` (oldest first), drop the estimates older than needed.

    Call after :func:`needs` returned 0. Returns 0, or :data:`NO_FIRST_FIX` (the first
    sample must carry a fix; nothing changed). The estimate at ``t`` is the newest entry.
    """
    p, s = params[0], state[0]
    first = 0
    if s["count"] == 0:  # start from the first fix, carried to t
        if n_fixes == 0:
            return NO_FIRST_FIX
        f = fixes[0]
        e = hist[s["head"]]
        age = t - f["t_valid_s"]
        e["t_s"], e["dt_s"] = t, 0.0
        for a in range(3):
            e["vel_ned_mps"][a] = f["vel_ned_mps"][a]
            e["pos_ned_m"][a] = f["pos_ned_m"][a] + f["vel_ned_mps"][a] * age
        e["P"][0, 0], e["P"][0, 1], e["P"][1, 0], e["P"][1, 1] = p["r_pos_m2"], 0.0, 0.0, p["r_vel_m2ps2"]
        s["count"] = 1
        first = 1
    else:
        last = _at(hist, s, s["count"] - 1)
        e = _at(hist, s, s["count"])
        dt = t - last["t_s"]
        e["t_s"], e["dt_s"] = t, dt
        dv = (dv_n, dv_e, dv_d)
        for a in range(3):  # x <- F x + [dt / 2, 1] dv
            v = last["vel_ned_mps"][a]
            e["pos_ned_m"][a] = last["pos_ned_m"][a] + (v + 0.5 * dv[a]) * dt
            e["vel_ned_mps"][a] = v + dv[a]
        e["P"][:, :] = last["P"]
        propagate_cov(e["P"], dt, p["accel_var_m2ps4"])
        s["count"] += 1
        keep_after = t - p["keep_s"]
        while s["count"] > 2 and _at(hist, s, 1)["t_s"] < keep_after:
            s["head"] = (s["head"] + 1) % hist.shape[0]
            s["count"] -= 1
    for k in range(first, n_fixes):
        fuse(params, state, hist, fixes[k])
    return 0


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


class NavigationFilter:
    """Position/velocity Kalman filter with delayed GNSS fusion (see the module docstring).

    Parameters
    ----------
    settings : filter tuning (``accel_noise_mps2``, m/s^2)
    gnss : the receiver model; its sigmas set the measurement noise (the latency comes
        with each fix as :attr:`~harness.sensors.suite.GnssFix.t_valid_s`)

    Attributes
    ----------
    params, state : the tuning (:data:`PARAMS`) and the ring's position (:data:`STATE`),
        each a one-record array
    hist : the stored estimates (:data:`ENTRY` records; doubled when full)
    """

    def __init__(self, settings: NavigationSettings, gnss: GnssSensor) -> None:
        self.settings = settings
        p = self.params = np.zeros(1, PARAMS)
        p["accel_var_m2ps4"] = settings.accel_noise_mps2 ** 2
        p["r_pos_m2"] = gnss.pos_sigma_m ** 2 + gnss.pos_drift_sigma_m ** 2 + SIGMA_FLOOR ** 2
        p["r_vel_m2ps2"] = gnss.vel_sigma_mps ** 2 + SIGMA_FLOOR ** 2
        p["keep_s"] = gnss.latency_s + HISTORY_MARGIN_S
        self.state = np.zeros(1, STATE)
        self.hist = np.zeros(64, ENTRY)
        self._fixes = np.zeros(16, FIX)

    @property
    def initialised(self) -> bool:
        """True once the first fix has been received."""
        return bool(self.state[0]["count"])

    def provide(self, mask: int) -> None:
        """Grow the history when :func:`needs` asked for it (``mask``)."""
        if mask & GROW_HISTORY:
            s, h = self.state[0], self.hist
            order = (s["head"] + np.arange(s["count"])) % len(h)
            self.hist = np.zeros(2 * len(h), ENTRY)
            self.hist[:len(order)] = h[order]
            s["head"] = 0

    def estimate(self) -> NavEstimate:
        """The newest estimate."""
        s = self.state[0]
        e = self.hist[(s["head"] + s["count"] - 1) % len(self.hist)]
        return NavEstimate(float(e["t_s"]), tuple(e["pos_ned_m"].tolist()), tuple(e["vel_ned_mps"].tolist()),
                           float(e["P"][0, 0]), float(e["P"][1, 1]))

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
        n = len(sample.gnss)
        if n > len(self._fixes):
            self._fixes = np.zeros(2 * n, FIX)
        for f, fix in zip(self._fixes, sample.gnss):
            f["t_valid_s"], f["pos_ned_m"], f["vel_ned_mps"] = fix.t_valid_s, fix.pos_ned, fix.vel_ned
        self.provide(needs(self.state, self.hist))
        if update(self.params, self.state, self.hist, sample.t_s, *sample.delta_vel_ned, self._fixes, n) \
                == NO_FIRST_FIX:
            raise ValueError(f"navigation filter needs a GNSS fix in its first sample (t = {sample.t_s} s)")
        return self.estimate()

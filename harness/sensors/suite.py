"""Seeded simulated sensors: what an autopilot measures of the true state.

One :class:`SensorSuite` per run samples the plant's true
:class:`~harness.plant.state.AircraftState` once per guidance step and returns a
:class:`SensorSample`: the GNSS fixes that arrived since the previous sample (delivered
``latency_s`` after the time they refer to), the measured airspeed, the attitude, heading
and Euler roll rate with their errors (attitude errors are slowly varying Gauss-Markov
processes, as the error of an attitude estimate is), and the IMU's change of ground
velocity over the interval.
The noise models are those of :mod:`harness.scenario` (``GnssSensor``, ``AirspeedSensor``,
``AttitudeSensor``, ``ImuSensor``); docs/sensors-and-estimation.md gives the numbers and
their sources.

Frames and units: SI, local NED (north, east, down = -altitude); angles in radians,
headings clockwise from north in [-pi, pi).

Every sensor draws from its own random stream, spawned from ``SeedSequence(seed)``, and
each draws the same count of numbers per call whatever its sigmas are, so changing one
sensor's noise never changes another's draws, and zero sigmas (the ``ideal`` preset) give
the truth exactly.

The models are written once, as the functions :func:`needs` and :func:`measure` over the
suite's parameters and state (numpy structured records, :data:`PARAMS` and :data:`STATE`)
and compiled by numba (:func:`harness.jit.jit`); :class:`SensorSuite` wraps them, and
:mod:`harness.estimation.pipeline` calls them with the estimators in one compiled call per
guidance step. The standard normals are drawn by numpy from each stream in blocks (the
numbers one draw at a time would give, in the same order) into the rows of a buffer the
compiled code reads, refilled by Python when a row runs low (:func:`needs`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness import frames
from harness.frames import wrap_pi
from harness.jit import jit
from harness.plant.state import AircraftState
from harness.scenario import SensorSettings

#: Tolerance (s) when comparing sample times with fix schedule and arrival times, so that
#: times built by summing the guidance period still hit their slot.
TIME_EPS_S: float = 1e-6

#: Order of the spawned streams of ``SeedSequence(seed)`` (one per sensor), the rows of the
#: normals buffer.
_STREAMS: tuple[str, ...] = ("gnss", "airspeed", "attitude", "imu")
GNSS, AIRSPEED, ATTITUDE, IMU = range(4)
#: Normals one sample draws per stream at most: a fix 9 (position, velocity, drift), the
#: airspeed 1, the attitude 4 (three errors and the roll rate), the IMU 3.
DRAWS: tuple[int, ...] = (9, 1, 4, 3)
#: Length of a row of the normals buffer.
BUFFER: int = 4096
#: :func:`needs` bit: the queue of fixes in flight is full.
GROW_QUEUE: int = 1 << 4
#: :func:`measure` status: the sample time is before the previous one.
TIME_BACKWARDS: int = -1

#: The noise models (one record, SI; see :class:`SensorSuite`).
PARAMS = np.dtype([
    ("gnss_rate_hz", "f8"), ("gnss_latency_s", "f8"), ("pos_sigma_m", "f8"), ("vel_sigma_mps", "f8"),
    ("drift_sigma_m", "f8"), ("drift_tau_s", "f8"), ("airspeed_scale", "f8"), ("airspeed_sigma_mps", "f8"),
    ("att_tau_s", "f8"), ("att_sigma_rad", "f8", 3), ("rate_sigma_rps", "f8"), ("accel_sigma_mps2", "f8"),
])
#: The suite's state between samples (one record): the previous sample, the GNSS schedule,
#: the drift of the receiver (m, NED), the attitude errors (roll, pitch, yaw; rad) with the
#: factors of their last step (reused while the interval repeats), the queue of fixes.
STATE = np.dtype([
    ("started", "?"), ("t_prev_s", "f8"), ("vel_prev_ned_mps", "f8", 3),
    ("next_slot", "i8"), ("has_fix", "?"), ("t_last_fix_s", "f8"), ("drift_ned_m", "f8", 3),
    ("att_err_rad", "f8", 3), ("att_dt_s", "f8"), ("att_decay", "f8"), ("att_gain_rad", "f8", 3),
    ("queue_head", "i8"), ("queue_len", "i8"),
])
#: A GNSS fix (measured position, m NED, and ground velocity, m/s NED), valid at
#: ``t_valid_s`` and arriving at ``t_arrive_s``.
FIX = np.dtype([("t_arrive_s", "f8"), ("t_valid_s", "f8"), ("pos_ned_m", "f8", 3), ("vel_ned_mps", "f8", 3)])
#: One sample's measurements besides the fixes (see :class:`SensorSample`).
MEASUREMENT = np.dtype([
    ("t_s", "f8"), ("dt_s", "f8"), ("airspeed_mps", "f8"), ("roll_rad", "f8"), ("pitch_rad", "f8"),
    ("yaw_rad", "f8"), ("roll_rate_rps", "f8"), ("delta_vel_ned_mps", "f8", 3), ("n_fixes", "i8"),
])

_wrap_pi = jit()(wrap_pi)


@jit()
def _nonneg(a):
    """``max(a, 0.0)`` as Python evaluates it."""
    return 0.0 if a < 0.0 else a


@jit()
def _draw(z, z_pos, stream, n):
    """The next ``n`` standard normals of ``stream`` (a view of its buffer row)."""
    k = z_pos[stream]
    z_pos[stream] = k + n
    return z[stream, k:k + n]


@jit()
def needs(params, state, queue, z, z_pos, t):
    """What the next :func:`measure` at ``t`` (s) lacks: 0, or the bits ``1 << stream`` of
    the buffer rows to refill and :data:`GROW_QUEUE`. Changes nothing."""
    p, s = params[0], state[0]
    due = s["next_slot"] / p["gnss_rate_hz"] <= t + TIME_EPS_S
    mask = 0
    for k in range(4):
        if (k != GNSS or due) and z_pos[k] + DRAWS[k] > z.shape[1]:
            mask |= 1 << k
    if due and s["queue_len"] == queue.shape[0]:
        mask |= GROW_QUEUE
    return mask


@jit()
def _take_fix(p, s, z, z_pos, t, north, east, alt, vn, ve, vd, fix):
    """A fix of the true state at ``t`` into ``fix``: white position noise plus the
    Gauss-Markov drift (exact discretisation since the last fix), white velocity noise."""
    zg = _draw(z, z_pos, GNSS, 9)
    drift = s["drift_ned_m"]
    if s["has_fix"] and p["drift_sigma_m"] > 0.0:
        a = math.exp(-(t - s["t_last_fix_s"]) / p["drift_tau_s"])
        c = math.sqrt(_nonneg(1.0 - a * a)) * p["drift_sigma_m"]
        for i in range(3):
            drift[i] = a * drift[i] + c * zg[6 + i]
    s["t_last_fix_s"] = t
    s["has_fix"] = True
    ps, vs = p["pos_sigma_m"], p["vel_sigma_mps"]
    fix["t_valid_s"] = t
    pos, vel = fix["pos_ned_m"], fix["vel_ned_mps"]
    pos[0] = north + ps * zg[0] + drift[0]
    pos[1] = east + ps * zg[1] + drift[1]
    pos[2] = -alt + ps * zg[2] + drift[2]
    vel[0] = vn + vs * zg[3]
    vel[1] = ve + vs * zg[4]
    vel[2] = vd + vs * zg[5]


@jit(calls=(frames,))
def measure(params, state, queue, z, z_pos, fixes, out, t, north, east, alt, vn, ve, vd, airspeed, bank,
            bank_rate, pitch, yaw):
    """Sample the true state (s, m, m/s, rad, rad/s; NED, altitude up) at ``t``.

    Writes the measurements into ``out[0]`` (a :data:`MEASUREMENT`) and the fixes that
    arrived into ``fixes[:out[0]["n_fixes"]]``, oldest first. Call after :func:`needs`
    returned 0. Returns 0, or :data:`TIME_BACKWARDS` (and changes nothing).
    """
    p, s, m = params[0], state[0], out[0]
    first = not s["started"]
    dt = 0.0 if first else t - s["t_prev_s"]
    if dt < 0.0:
        return TIME_BACKWARDS
    # GNSS: a fix at the first sample at or after each slot k / rate; the first sample's is
    # delivered at once, the others queue for their latency
    n_fix = 0
    due = False
    while s["next_slot"] / p["gnss_rate_hz"] <= t + TIME_EPS_S:
        s["next_slot"] += 1
        due = True
    if due:
        if first:
            _take_fix(p, s, z, z_pos, t, north, east, alt, vn, ve, vd, fixes[0])
            n_fix = 1
        else:
            cap = queue.shape[0]
            fix = queue[(s["queue_head"] + s["queue_len"]) % cap]
            _take_fix(p, s, z, z_pos, t, north, east, alt, vn, ve, vd, fix)
            fix["t_arrive_s"] = t + p["gnss_latency_s"]
            s["queue_len"] += 1
    while s["queue_len"] > 0 and queue[s["queue_head"]]["t_arrive_s"] <= t + TIME_EPS_S:
        fixes[n_fix] = queue[s["queue_head"]]
        n_fix += 1
        s["queue_head"] = (s["queue_head"] + 1) % queue.shape[0]
        s["queue_len"] -= 1
    # airspeed: scale * true airspeed + white noise
    m["airspeed_mps"] = p["airspeed_scale"] * airspeed + p["airspeed_sigma_mps"] * _draw(z, z_pos, AIRSPEED, 1)[0]
    # attitude: Gauss-Markov errors e <- a e + sigma sqrt(1 - a^2) w, a = exp(-dt / tau)
    za = _draw(z, z_pos, ATTITUDE, 4)
    err = s["att_err_rad"]
    if not first:
        if dt != s["att_dt_s"]:  # the same interval: the same factors
            tau = p["att_tau_s"]
            a = math.exp(-dt / tau) if tau > 0.0 else 0.0
            c = math.sqrt(_nonneg(1.0 - a * a))
            s["att_dt_s"], s["att_decay"] = dt, a
            for i in range(3):
                s["att_gain_rad"][i] = c * p["att_sigma_rad"][i]
        for i in range(3):
            err[i] = s["att_decay"] * err[i] + s["att_gain_rad"][i] * za[i]
    m["roll_rate_rps"] = bank_rate + p["rate_sigma_rps"] * za[3]
    # IMU: the change of ground velocity plus white noise on the mean acceleration
    zi = _draw(z, z_pos, IMU, 3)
    dv = m["delta_vel_ned_mps"]
    v_prev = s["vel_prev_ned_mps"]
    if first:
        dv[0] = dv[1] = dv[2] = 0.0
    else:
        c = p["accel_sigma_mps2"] * dt
        dv[0] = vn - v_prev[0] + c * zi[0]
        dv[1] = ve - v_prev[1] + c * zi[1]
        dv[2] = vd - v_prev[2] + c * zi[2]
    s["started"] = True
    s["t_prev_s"] = t
    v_prev[0], v_prev[1], v_prev[2] = vn, ve, vd
    m["t_s"], m["dt_s"], m["n_fixes"] = t, dt, n_fix
    m["roll_rad"] = bank + err[0]
    m["pitch_rad"] = pitch + err[1]
    m["yaw_rad"] = _wrap_pi(yaw + err[2])
    return 0


@dataclass(eq=False, slots=True)
class GnssFix:
    """One GNSS fix.

    Attributes
    ----------
    t_valid_s : time the fix refers to (s); it arrives ``latency_s`` later
    pos_ned : measured position ``(north, east, down)`` as floats (m, NED; down = -altitude)
    vel_ned : measured ground velocity ``(v_n, v_e, v_d)`` as floats (m/s, NED)
    """

    t_valid_s: float
    pos_ned: tuple[float, float, float]
    vel_ned: tuple[float, float, float]


@dataclass(eq=False, slots=True)
class SensorSample:
    """Everything the sensors deliver at one guidance step.

    Attributes
    ----------
    t_s : sample time (s)
    dt_s : time since the previous sample (s); 0 at the first sample
    gnss : fixes that arrived in ``(t_prev, t_s]``, oldest first (each may refer to an
        earlier time, see :attr:`GnssFix.t_valid_s`)
    airspeed_mps : measured airspeed, ``scale * true airspeed + noise`` (m/s)
    roll_rad, pitch_rad : measured Euler roll (bank) and pitch (rad)
    yaw_rad : measured body heading, wrapped to [-pi, pi) (rad, clockwise from north)
    roll_rate_rps : measured Euler roll rate (rad/s)
    delta_vel_ned : IMU change of ground velocity since the previous sample as floats
        (m/s, NED): the true change plus ``accel_sigma_mps2 * dt_s`` times a standard
        normal per axis (white noise on the mean acceleration over the interval); zero at
        the first sample
    """

    t_s: float
    dt_s: float
    gnss: tuple[GnssFix, ...]
    airspeed_mps: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    roll_rate_rps: float
    delta_vel_ned: tuple[float, float, float]


class SensorSuite:
    """Seeded sensors sampling the true state once per guidance step.

    GNSS fixes are scheduled at ``k / rate_hz`` (k = 0, 1, ...): each is taken at the
    first sample at or after its slot (with a rate at or above the call rate, one fix per
    call) and refers to that sample's time. Its position error is white noise
    (``pos_sigma_m``) plus a first-order Gauss-Markov drift (stationary standard deviation
    ``pos_drift_sigma_m``, time constant ``pos_drift_tau_s``, discretised exactly between
    fixes and started from its stationary distribution), the same model on all three
    axes; its velocity error is white noise (``vel_sigma_mps``). A fix is delivered
    ``latency_s`` after the time it refers to, at the first sample at or after its arrival.

    The first call delivers a fix valid at that call's time at once: the aircraft has been
    navigating before the scenario starts, so the estimators start from a fix instead of
    waiting one latency.

    Parameters
    ----------
    settings : sensor models and noise levels
    seed : run seed; the per-sensor streams are spawned from ``SeedSequence(seed)``

    Attributes
    ----------
    params, state : the noise models (:data:`PARAMS`) and the state (:data:`STATE`), each a
        one-record array
    queue : the fixes in flight (:data:`FIX` records, a ring of ``state.queue_len`` from
        ``state.queue_head``; doubled when full)
    z, z_pos : the normals buffer, one row per stream, and the next unread index per row
    fixes, out : the last sample's arrived fixes and measurements (written by :func:`measure`)
    """

    def __init__(self, settings: SensorSettings, seed: int) -> None:
        self.settings = settings
        children = np.random.SeedSequence(int(seed)).spawn(len(_STREAMS))
        self._gen = [np.random.Generator(np.random.PCG64(ss)) for ss in children]
        g, a = settings.gnss, settings.attitude
        p = self.params = np.zeros(1, PARAMS)
        p["gnss_rate_hz"], p["gnss_latency_s"] = g.rate_hz, g.latency_s
        p["pos_sigma_m"], p["vel_sigma_mps"] = g.pos_sigma_m, g.vel_sigma_mps
        p["drift_sigma_m"], p["drift_tau_s"] = g.pos_drift_sigma_m, g.pos_drift_tau_s
        p["airspeed_scale"], p["airspeed_sigma_mps"] = settings.airspeed.scale, settings.airspeed.sigma_mps
        p["att_tau_s"] = a.error_tau_s
        att_sigma = np.radians([a.sigma_deg, a.sigma_deg, a.heading_sigma_deg])
        p["att_sigma_rad"] = att_sigma
        p["rate_sigma_rps"] = math.radians(a.rate_sigma_dps)
        p["accel_sigma_mps2"] = settings.imu.accel_sigma_mps2
        s = self.state = np.zeros(1, STATE)
        # the stationary starts: the drift (the GNSS stream's first 3 normals) and the
        # attitude errors (the attitude stream's first 3)
        s["drift_ned_m"] = self._gen[GNSS].standard_normal(3) * g.pos_drift_sigma_m
        s["att_err_rad"] = self._gen[ATTITUDE].standard_normal(3) * att_sigma
        s["att_dt_s"] = math.nan
        self.queue = np.zeros(16, FIX)
        self.fixes = np.zeros(17, FIX)
        self.out = np.zeros(1, MEASUREMENT)
        self.z = np.zeros((len(_STREAMS), BUFFER))
        self.z_pos = np.full(len(_STREAMS), BUFFER, dtype=np.int64)  # empty: filled at the first call

    def provide(self, mask: int) -> None:
        """Refill the buffer rows and grow the queue :func:`needs` asked for (``mask``)."""
        z, pos = self.z, self.z_pos
        for k, gen in enumerate(self._gen):
            if mask & (1 << k):
                left = z.shape[1] - pos[k]
                z[k, :left] = z[k, pos[k]:]
                z[k, left:] = gen.standard_normal(z.shape[1] - left)
                pos[k] = 0
        if mask & GROW_QUEUE:
            s, q = self.state[0], self.queue
            order = (s["queue_head"] + np.arange(s["queue_len"])) % len(q)
            self.queue = np.zeros(2 * len(q), FIX)
            self.queue[:len(order)] = q[order]
            self.fixes = np.zeros(2 * len(q) + 1, FIX)
            s["queue_head"] = 0

    # ------------------------------------------------------------------ public
    def sample(self, state: AircraftState) -> SensorSample:
        """Sample the true ``state`` (call once per guidance step, times increasing).

        Parameters
        ----------
        state : true aircraft state at ``state.t_s`` (SI, NED)

        Returns
        -------
        SensorSample
            the measurements at ``state.t_s`` (see :class:`SensorSample`)
        """
        t = state.t_s
        while mask := needs(self.params, self.state, self.queue, self.z, self.z_pos, t):
            self.provide(mask)
        if measure(self.params, self.state, self.queue, self.z, self.z_pos, self.fixes, self.out, t,
                   state.north_m, state.east_m, state.alt_m, state.vn_mps, state.ve_mps, state.vd_mps,
                   state.airspeed_mps, state.bank_rad, state.bank_rate_rps, state.pitch_rad,
                   state.yaw_rad) == TIME_BACKWARDS:
            raise ValueError(f"sensor sample times must increase: {t} after {float(self.state[0]['t_prev_s'])}")
        m = self.out[0]
        fixes = tuple(GnssFix(float(f["t_valid_s"]), tuple(f["pos_ned_m"].tolist()), tuple(f["vel_ned_mps"].tolist()))
                      for f in self.fixes[:int(m["n_fixes"])])
        return SensorSample(float(m["t_s"]), float(m["dt_s"]), fixes, float(m["airspeed_mps"]),
                            float(m["roll_rad"]), float(m["pitch_rad"]), float(m["yaw_rad"]),
                            float(m["roll_rate_rps"]), tuple(m["delta_vel_ned_mps"].tolist()))

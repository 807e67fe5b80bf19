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
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from harness.frames import wrap_pi
from harness.plant.state import AircraftState
from harness.scenario import SensorSettings

#: Tolerance (s) when comparing sample times with fix schedule and arrival times, so that
#: times built by summing the guidance period still hit their slot.
TIME_EPS_S: float = 1e-6

#: Order of the spawned streams of ``SeedSequence(seed)`` (one per sensor).
_STREAMS: tuple[str, ...] = ("gnss", "airspeed", "attitude", "imu")
#: Normals drawn ahead per stream (one call into numpy per block instead of per sample).
_BLOCK: int = 4096


def _normal_tuples(gen: np.random.Generator, n: int) -> Iterator[tuple[float, ...]]:
    """Successive ``n``-tuples of one stream's standard normals, as Python floats.

    Each ``next()`` gives exactly the numbers one ``standard_normal(n)`` call of the
    generator would (numpy's normals come off the stream in sequence); they are drawn in
    blocks of about :data:`_BLOCK`, so a sample costs one ``next()`` instead of a call into
    numpy."""
    size = n * max(1, _BLOCK // n)
    while True:
        yield from zip(*[iter(gen.standard_normal(size).tolist())] * n)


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
    """

    def __init__(self, settings: SensorSettings, seed: int) -> None:
        self.settings = settings
        children = np.random.SeedSequence(int(seed)).spawn(len(_STREAMS))
        gen = {name: np.random.Generator(np.random.PCG64(ss)) for name, ss in zip(_STREAMS, children)}
        # normals per draw: GNSS 3 (the drift start, then three draws per fix), airspeed 1,
        # attitude 4 per sample (three errors and the roll rate; the start below draws 3), IMU 3
        self._z_gnss, self._z_air = _normal_tuples(gen["gnss"], 3), _normal_tuples(gen["airspeed"], 1)
        self._z_imu = _normal_tuples(gen["imu"], 3)
        g = settings.gnss
        # the noise models as plain floats (read once; the hot path works without numpy)
        self._gnss_rate_hz, self._gnss_latency_s = g.rate_hz, g.latency_s
        self._pos_sigma, self._vel_sigma = g.pos_sigma_m, g.vel_sigma_mps
        self._drift_sigma, self._drift_tau = g.pos_drift_sigma_m, g.pos_drift_tau_s
        self._as_scale, self._as_sigma = settings.airspeed.scale, settings.airspeed.sigma_mps
        a = settings.attitude
        self._att_tau = a.error_tau_s
        self._rate_sigma_rad = math.radians(a.rate_sigma_dps)
        self._accel_sigma = settings.imu.accel_sigma_mps2
        self._drift = tuple(z * self._drift_sigma for z in next(self._z_gnss))
        self._att_sigma = tuple(np.radians([a.sigma_deg, a.sigma_deg, a.heading_sigma_deg]).tolist())
        att_start = gen["attitude"].standard_normal(3).tolist()
        self._att_err = tuple(z * sd for z, sd in zip(att_start, self._att_sigma))  # stationary start
        self._z_att = _normal_tuples(gen["attitude"], 4)  # the stream after the start's draws
        self._t_last_fix: float | None = None
        self._next_slot = 0
        self._pending: deque[tuple[float, GnssFix]] = deque()
        self._prev: AircraftState | None = None
        #: The interval of the last attitude-error step (s) and its factors (decay, then
        #: the noise gains per axis), reused while the interval repeats.
        self._att_dt = math.nan
        self._att_factors = (0.0, 0.0, 0.0, 0.0)

    # ------------------------------------------------------------------ internals
    def _take_fix(self, state: AircraftState) -> GnssFix:
        """A fix of ``state`` at ``state.t_s`` (draws 9 normals from the GNSS stream)."""
        z_gnss = self._z_gnss
        (z0, z1, z2), (z3, z4, z5), (z6, z7, z8) = next(z_gnss), next(z_gnss), next(z_gnss)
        d0, d1, d2 = self._drift
        if self._t_last_fix is not None and self._drift_sigma > 0.0:
            a = math.exp(-(state.t_s - self._t_last_fix) / self._drift_tau)
            c = math.sqrt(max(1.0 - a * a, 0.0)) * self._drift_sigma
            d0, d1, d2 = a * d0 + c * z6, a * d1 + c * z7, a * d2 + c * z8
            self._drift = (d0, d1, d2)
        self._t_last_fix = state.t_s
        ps, vs = self._pos_sigma, self._vel_sigma
        pos = (state.north_m + ps * z0 + d0, state.east_m + ps * z1 + d1, -state.alt_m + ps * z2 + d2)
        vel = (state.vn_mps + vs * z3, state.ve_mps + vs * z4, state.vd_mps + vs * z5)
        return GnssFix(float(state.t_s), pos, vel)

    def _gnss(self, state: AircraftState) -> tuple[GnssFix, ...]:
        """Schedule, take and deliver fixes for the sample at ``state.t_s``."""
        t = state.t_s
        first = self._prev is None
        due = False
        while self._next_slot / self._gnss_rate_hz <= t + TIME_EPS_S:
            self._next_slot += 1
            due = True
        if due:
            fix = self._take_fix(state)
            if first:
                return (fix,)
            self._pending.append((t + self._gnss_latency_s, fix))
        pending = self._pending
        if not pending or pending[0][0] > t + TIME_EPS_S:
            return ()
        out = []
        while pending and pending[0][0] <= t + TIME_EPS_S:
            out.append(pending.popleft()[1])
        return tuple(out)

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
        prev = self._prev
        dt = 0.0 if prev is None else state.t_s - prev.t_s
        if dt < 0.0:
            raise ValueError(f"sensor sample times must increase: {state.t_s} after {prev.t_s}")
        fixes = self._gnss(state)
        airspeed = self._as_scale * state.airspeed_mps + self._as_sigma * next(self._z_air)[0]
        z0, z1, z2, z3 = next(self._z_att)
        e0, e1, e2 = self._att_err
        if prev is not None:
            if dt != self._att_dt:  # Gauss-Markov, exact discretisation (the same dt: the same factors)
                tau = self._att_tau
                a = math.exp(-dt / tau) if tau > 0.0 else 0.0
                c = math.sqrt(max(1.0 - a * a, 0.0))
                s0, s1, s2 = self._att_sigma
                self._att_dt, self._att_factors = dt, (a, c * s0, c * s1, c * s2)
            a, cs0, cs1, cs2 = self._att_factors
            e0, e1, e2 = a * e0 + cs0 * z0, a * e1 + cs1 * z1, a * e2 + cs2 * z2
            self._att_err = (e0, e1, e2)
        roll_rate = state.bank_rate_rps + self._rate_sigma_rad * z3
        i0, i1, i2 = next(self._z_imu)
        if prev is None:
            dvel = (0.0, 0.0, 0.0)
        else:
            c = self._accel_sigma * dt
            dvel = (state.vn_mps - prev.vn_mps + c * i0, state.ve_mps - prev.ve_mps + c * i1,
                    state.vd_mps - prev.vd_mps + c * i2)
        self._prev = state
        # the measurements are sums with Python floats, floats already
        return SensorSample(float(state.t_s), float(dt), fixes, airspeed, state.bank_rad + e0, state.pitch_rad + e1,
                            wrap_pi(state.yaw_rad + e2), roll_rate, dvel)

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


class _Normals:
    """Standard normals of one stream, drawn in blocks and handed out in order.

    ``take(n)`` returns exactly the numbers ``n`` successive ``standard_normal`` calls of the
    generator would (numpy's normals come off the stream in sequence), at a fraction of
    the per-call cost."""

    def __init__(self, gen: np.random.Generator) -> None:
        self._gen = gen
        self._buf = np.empty(0)
        self._i = 0

    def take(self, n: int) -> np.ndarray:
        if self._i + n > self._buf.size:
            rest = self._buf[self._i:]
            self._buf = np.concatenate([rest, self._gen.standard_normal(max(_BLOCK, n))])
            self._i = 0
        out = self._buf[self._i:self._i + n]
        self._i += n
        return out


@dataclass(frozen=True, eq=False)
class GnssFix:
    """One GNSS fix.

    Attributes
    ----------
    t_valid_s : time the fix refers to (s); it arrives ``latency_s`` later
    pos_ned_m : measured position ``(north, east, down)`` (m, NED; down = -altitude)
    vel_ned_mps : measured ground velocity ``(v_n, v_e, v_d)`` (m/s, NED)
    """

    t_valid_s: float
    pos_ned_m: np.ndarray
    vel_ned_mps: np.ndarray


@dataclass(frozen=True, eq=False)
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
    delta_vel_ned_mps : IMU change of ground velocity since the previous sample (m/s,
        NED): the true change plus ``accel_sigma_mps2 * dt_s`` times a standard normal
        per axis (white noise on the mean acceleration over the interval); zero at the
        first sample
    """

    t_s: float
    dt_s: float
    gnss: tuple[GnssFix, ...]
    airspeed_mps: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    roll_rate_rps: float
    delta_vel_ned_mps: np.ndarray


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
        self._rng = {name: _Normals(np.random.Generator(np.random.PCG64(ss))) for name, ss in zip(_STREAMS, children)}
        g = settings.gnss
        self._drift = self._rng["gnss"].take(3) * g.pos_drift_sigma_m
        a = settings.attitude
        self._att_sigma = np.radians([a.sigma_deg, a.sigma_deg, a.heading_sigma_deg])
        self._att_err = self._rng["attitude"].take(3) * self._att_sigma  # stationary start
        self._t_last_fix: float | None = None
        self._next_slot = 0
        self._pending: deque[tuple[float, GnssFix]] = deque()
        self._prev: AircraftState | None = None

    # ------------------------------------------------------------------ internals
    def _take_fix(self, state: AircraftState) -> GnssFix:
        """A fix of ``state`` at ``state.t_s`` (draws 9 normals from the GNSS stream)."""
        g = self.settings.gnss
        z = self._rng["gnss"].take(9)
        if self._t_last_fix is not None and g.pos_drift_sigma_m > 0.0:
            a = math.exp(-(state.t_s - self._t_last_fix) / g.pos_drift_tau_s)
            self._drift = a * self._drift + math.sqrt(max(1.0 - a * a, 0.0)) * g.pos_drift_sigma_m * z[6:9]
        self._t_last_fix = state.t_s
        pos = np.array([state.north_m, state.east_m, -state.alt_m]) + g.pos_sigma_m * z[0:3] + self._drift
        vel = np.array([state.vn_mps, state.ve_mps, state.vd_mps]) + g.vel_sigma_mps * z[3:6]
        return GnssFix(float(state.t_s), pos, vel)

    def _gnss(self, state: AircraftState) -> tuple[GnssFix, ...]:
        """Schedule, take and deliver fixes for the sample at ``state.t_s``."""
        g = self.settings.gnss
        t = state.t_s
        first = self._prev is None
        due = False
        while self._next_slot / g.rate_hz <= t + TIME_EPS_S:
            self._next_slot += 1
            due = True
        if due:
            fix = self._take_fix(state)
            if first:
                return (fix,)
            self._pending.append((t + g.latency_s, fix))
        out = []
        while self._pending and self._pending[0][0] <= t + TIME_EPS_S:
            out.append(self._pending.popleft()[1])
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
        s = self.settings
        prev = self._prev
        dt = 0.0 if prev is None else state.t_s - prev.t_s
        if dt < 0.0:
            raise ValueError(f"sensor sample times must increase: {state.t_s} after {prev.t_s}")
        fixes = self._gnss(state)
        airspeed = s.airspeed.scale * state.airspeed_mps + s.airspeed.sigma_mps * float(
            self._rng["airspeed"].take(1)[0])
        za = self._rng["attitude"].take(4)
        tau = s.attitude.error_tau_s
        a = math.exp(-dt / tau) if tau > 0.0 else 0.0  # Gauss-Markov, exact discretisation
        if prev is not None:
            self._att_err = a * self._att_err + math.sqrt(max(1.0 - a * a, 0.0)) * self._att_sigma * za[:3]
        err = self._att_err
        roll = state.bank_rad + float(err[0])
        pitch = state.pitch_rad + float(err[1])
        yaw = wrap_pi(state.yaw_rad + float(err[2]))
        roll_rate = state.bank_rate_rps + math.radians(s.attitude.rate_sigma_dps) * float(za[3])
        zi = self._rng["imu"].take(3)
        if prev is None:
            dvel = np.zeros(3)
        else:
            dvel = np.array([state.vn_mps - prev.vn_mps, state.ve_mps - prev.ve_mps, state.vd_mps - prev.vd_mps])
            dvel = dvel + (s.imu.accel_sigma_mps2 * dt) * zi
        self._prev = state
        return SensorSample(t_s=float(state.t_s), dt_s=float(dt), gnss=fixes, airspeed_mps=float(airspeed),
                            roll_rad=float(roll), pitch_rad=float(pitch), yaw_rad=float(yaw),
                            roll_rate_rps=float(roll_rate), delta_vel_ned_mps=dvel)

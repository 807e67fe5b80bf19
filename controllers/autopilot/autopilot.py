"""The inner loop that stands in for the Pixhawk, run every plant step (PX4 structure: TECS,
``fw_att_control``, ``fw_rate_control``).

Roll angle -> roll rate -> aileron, pitch angle -> pitch rate -> elevator, TECS for
airspeed and altitude (throttle and the pitch setpoint), and turn coordination on the
rudder (yaw-rate feed-forward plus lateral-acceleration centring).

Surface signs (the Techpod FCS): aileron + rolls right, elevator + is trailing edge
down (nose down), rudder + yaws left. Bank reference positive = right turn.

One definition, compiled: :func:`rate_loop`, :func:`tecs` and :func:`autopilot_step` are
the equations, written once as numba ``nopython`` functions (``numba.njit(cache=True)``,
no ``fastmath``: IEEE double arithmetic in the order written, no fused multiply-adds, the C
library's ``sin``, ``cos``, ``tan`` as Python's ``math`` calls them). They read the gains
and carry the state by name on a :func:`~controllers.autopilot.record.record` built from the
gains dataclass (:class:`~controllers.autopilot.gains.AutopilotGains`, so a new gain is
one edit there and its use here). With ``NUMBA_DISABLE_JIT=1`` the same functions run
interpreted on a namespace tree of the same names, with the same numbers.
:class:`Autopilot` holds one aircraft's data and steps it; the run loop calls
:func:`autopilot_step` directly (``harness/inner_loop.py``), one compiled call per plant step.

The equations live in this one file on purpose: numba's on-disk cache of a function is
invalidated by a change of the file that defines it, not of the files of the functions it
calls.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from controllers.autopilot.gains import AutopilotGains
from controllers.autopilot.record import IMPLEMENTATION, Data, flatten, get_field, record, set_field
from harness.frames import G_MPS2
from harness.jit import jit as _harness_jit

#: How every equation here is compiled: ``numba.njit(cache=True)``, once, then loaded from
#: numba's cache (:func:`harness.jit.jit`; every callee is in this file, so no ``calls``).
jit = _harness_jit()


V_DOT_FILTER_TAU_S: float = 0.2
"""Time constant of TECS's airspeed-derivative filter, s."""
TECS_INTEGRATOR_LIMIT: float = 0.5
"""TECS's throttle and pitch integrators are clamped to +-this (throttle fraction, rad)."""
COS_BANK_MIN: float = 0.3
"""Floor of ``cos(bank)`` in TECS's turn throttle compensation ``1/cos(bank) - 1``."""
BANK_FF_LIMIT_RAD: float = 1.2
"""Bank beyond which the coordinated-turn yaw rate ``g tan(bank) / V`` is not increased, rad."""
THROTTLE_TRIM_DEFAULT: float = 0.3
"""Throttle feed-forward until :meth:`Autopilot.reset` sets the trim."""

RATE_LOOP_STATE: dict[str, float] = {"integ": 0.0, "sat": 0.0}
"""A rate loop's state: integrator (normalised surface) and the sign of its last saturation."""
TECS_STATE: dict[str, float] = {
    "throttle_trim": 0.0, "pitch_trim_rad": 0.0, "thr_integ": 0.0, "pitch_integ": 0.0,
    "v_prev": math.nan, "v_dot": 0.0, "throttle": 0.0, "pitch_sp_rad": 0.0}
"""TECS's state: trims, integrators, the last airspeed (NaN: none yet, m/s) and its filtered
derivative (m/s^2), the slewed throttle and the pitch setpoint (rad)."""


class AutopilotCommand(NamedTuple):
    """Normalised actuator commands plus the internal setpoints (for logging)."""

    aileron: float
    elevator: float
    rudder: float
    throttle: float
    bank_sp_rad: float
    pitch_sp_rad: float


@jit
def clamp(x: float, lo: float, hi: float) -> float:
    """``x`` limited to ``[lo, hi]``: first ``x < hi``, then ``> lo`` (NaN gives ``hi``)."""
    y = x if x < hi else hi
    return y if y > lo else lo


@jit
def rate_loop(g, s, rate_sp_rps: float, rate_rps: float, scaler: float, dt_s: float) -> float:
    """One step of a PX4 body-rate controller (``fw_rate_control``): P, I with anti-windup, FF.

    ``u = FF s sp + P s^2 e + I`` with ``e = sp - rate`` and ``I += I_gain s^2 e dt``;
    ``s = V_trim / max(V, V_stall)`` is the airspeed scaler. The setpoint is clamped to
    ``+-rate_max_dps``; the integrator to ``+-i_max``, and it is frozen while the output
    saturates in the error's direction.

    Parameters
    ----------
    g : the axis's rate-loop gains (:class:`~controllers.autopilot.gains.RateLoopGains` fields)
    s : the axis's state (:data:`RATE_LOOP_STATE` fields), updated
    rate_sp_rps : body-rate setpoint, rad/s
    rate_rps : measured body rate, rad/s
    scaler : airspeed scaler ``s`` (dimensionless)
    dt_s : step, s

    Returns
    -------
    float
        normalised command in [-1, 1] (positive = positive body moment)
    """
    rate_max_rps = math.radians(g.rate_max_dps)
    sp = clamp(rate_sp_rps, -rate_max_rps, rate_max_rps)
    err = sp - rate_rps
    s2 = scaler * scaler
    if g.i > 0.0 and not (s.sat * err > 0.0):
        s.integ = clamp(s.integ + err * dt_s * s2 * g.i, -g.i_max, g.i_max)
    u = sp * g.ff * scaler + err * g.p * s2 + s.integ
    if u > 1.0:
        s.sat = 1.0
        return 1.0
    if u < -1.0:
        s.sat = -1.0
        return -1.0
    s.sat = 0.0
    return u


@jit
def tecs(g, s, airspeed_mps: float, alt_m: float, climb_rate_mps: float, airspeed_sp_mps: float,
         alt_sp_m: float, bank_rad: float, dt_s: float) -> tuple[float, float]:
    """One step of the Total Energy Control System (PX4 ``src/lib/tecs/TECS.cpp`` form).

    Specific energy rates (m^2/s^3): potential ``SPE_dot = g h_dot``, kinetic
    ``SKE_dot = V V_dot``. Their setpoints follow first-order laws toward the altitude and
    airspeed setpoints (``h_dot_sp`` clamped to the climb and sink limits). The total rate
    ``STE_dot = SPE_dot + SKE_dot`` drives throttle (feed-forward, damping and integrator,
    plus a turn compensation ``1/cos(bank) - 1``), slewed by the throttle time constant; the
    balance rate ``SEB_dot = w_p SPE_dot - w_k SKE_dot`` drives the pitch setpoint. Both
    integrators stop winding into a saturated output and are clamped to
    +-:data:`TECS_INTEGRATOR_LIMIT`.

    Parameters
    ----------
    g : TECS gains (:class:`~controllers.autopilot.gains.TecsGains` fields)
    s : TECS state (:data:`TECS_STATE` fields), updated
    airspeed_mps : true airspeed, m/s
    alt_m : altitude, m
    climb_rate_mps : climb rate, m/s (positive up)
    airspeed_sp_mps, alt_sp_m : setpoints, m/s and m
    bank_rad : bank angle, rad (throttle compensation in turns)
    dt_s : step, s

    Returns
    -------
    (throttle, pitch_sp_rad) : throttle in [0, 1], pitch setpoint in rad
    """
    v_min = g.airspeed_min_mps
    v = v_min if v_min > airspeed_mps else airspeed_mps
    # airspeed derivative: first-order filtered difference (time constant V_DOT_FILTER_TAU_S)
    if math.isfinite(s.v_prev):
        raw = (airspeed_mps - s.v_prev) / dt_s
        s.v_dot += (raw - s.v_dot) * min(1.0, dt_s / V_DOT_FILTER_TAU_S)
    s.v_prev = airspeed_mps
    v_dot = s.v_dot

    h_dot_sp = clamp((alt_sp_m - alt_m) / g.alt_time_constant_s, -g.sink_max_mps, g.climb_max_mps)
    v_sp = v_min if v_min > airspeed_sp_mps else airspeed_sp_mps
    v_dot_sp = (v_sp - airspeed_mps) / g.speed_time_constant_s

    spe_dot_sp, spe_dot = G_MPS2 * h_dot_sp, G_MPS2 * climb_rate_mps
    ske_dot_sp, ske_dot = v * v_dot_sp, v * v_dot

    # ---- throttle from the total energy rate
    cos_b = math.cos(bank_rad)
    cos_b = COS_BANK_MIN if cos_b < COS_BANK_MIN else cos_b
    ste_dot_sp = spe_dot_sp + ske_dot_sp + g.roll_throttle_comp * (1.0 / cos_b - 1.0)
    ste_err = ste_dot_sp - (spe_dot + ske_dot)
    k_thr = 1.0 / g.ste_rate_per_throttle  # throttle per STE rate
    thr = s.throttle_trim + (ste_dot_sp + g.throttle_damping * ste_err) * k_thr + s.thr_integ
    thr_min, thr_max = g.throttle_min, g.throttle_max
    if g.throttle_integrator > 0:
        d_i = ste_err * g.throttle_integrator * dt_s * k_thr
        if not ((thr >= thr_max and d_i > 0) or (thr <= thr_min and d_i < 0)):
            s.thr_integ = clamp(s.thr_integ + d_i, -TECS_INTEGRATOR_LIMIT, TECS_INTEGRATOR_LIMIT)
    thr = clamp(thr, thr_min, thr_max)
    s.throttle += (thr - s.throttle) * min(1.0, dt_s / g.throttle_time_constant_s)

    # ---- pitch from the energy balance rate
    w_spe, w_ske = min(1.0, 2.0 - g.speed_weight), min(1.0, g.speed_weight)
    seb_dot_sp = w_spe * spe_dot_sp - w_ske * ske_dot_sp
    seb_dot = w_spe * spe_dot - w_ske * ske_dot
    seb_err = seb_dot_sp - seb_dot
    gv = G_MPS2 * v
    pitch = s.pitch_trim_rad + (g.pitch_ff * seb_dot_sp + g.pitch_damping * seb_err) / gv + s.pitch_integ
    pitch_min, pitch_max = math.radians(g.pitch_min_deg), math.radians(g.pitch_max_deg)
    if g.pitch_integrator > 0:
        d_i = seb_err * g.pitch_integrator * dt_s / gv
        if not ((pitch >= pitch_max and d_i > 0) or (pitch <= pitch_min and d_i < 0)):
            s.pitch_integ = clamp(s.pitch_integ + d_i, -TECS_INTEGRATOR_LIMIT, TECS_INTEGRATOR_LIMIT)
    s.pitch_sp_rad = clamp(pitch, pitch_min, pitch_max)
    return s.throttle, s.pitch_sp_rad


@jit
def autopilot_step(ap, bank_ref_rad: float, airspeed_sp_mps: float, alt_sp_m: float,
                   bank_rad: float, pitch_rad: float, p_rps: float, q_rps: float, r_rps: float,
                   airspeed_mps: float, alt_m: float, climb_rate_mps: float,
                   lateral_accel_mps2: float) -> tuple[float, float, float, float, float, float]:
    """One 120 Hz step from the measurements (SI, body rates) to surface commands.

    The bank reference is clamped to +-``bank_limit_rad`` and rate-limited to
    ``bank_rate_limit_dps``; TECS gives throttle and the pitch setpoint (a throttle
    override, when set, replaces TECS's throttle); the angle errors over the time constants
    are Euler-rate setpoints, with the coordinated-turn yaw rate ``g tan(bank) / V``, turned
    into body-rate setpoints (PX4 ``fw_att_control``) for the three rate loops. The rudder
    adds lateral-acceleration centring (P and a clamped I on the body-y specific force,
    scaled by ``s^2``) and an aileron-to-rudder mix.

    Parameters
    ----------
    ap : an :class:`Autopilot`'s data (:attr:`Autopilot.data`), its ``state`` updated
    bank_ref_rad : bank reference, rad (positive right)
    airspeed_sp_mps, alt_sp_m : TECS setpoints, m/s (true airspeed) and m
    bank_rad, pitch_rad : Euler bank and pitch, rad
    p_rps, q_rps, r_rps : body rates, rad/s
    airspeed_mps : true airspeed, m/s
    alt_m : altitude, m
    climb_rate_mps : climb rate, m/s (positive up)
    lateral_accel_mps2 : body-y specific force, m/s^2

    Returns
    -------
    (aileron, elevator, rudder, throttle, bank_sp_rad, pitch_sp_rad)
        surfaces in [-1, 1], throttle in [0, 1], the bank and pitch setpoints (rad):
        :class:`AutopilotCommand`'s fields
    """
    a = ap[0]
    g, s, dt = a.gains, a.state, a.dt_s
    # bank reference: clamp, then rate-limit
    ref = clamp(bank_ref_rad, -a.bank_limit_rad, a.bank_limit_rad)
    max_step = math.radians(g.bank_rate_limit_dps) * dt
    s.bank_sp_rad += clamp(ref - s.bank_sp_rad, -max_step, max_step)
    bank_sp = s.bank_sp_rad

    throttle, pitch_sp = tecs(g.tecs, s.tecs, airspeed_mps, alt_m, climb_rate_mps, airspeed_sp_mps, alt_sp_m,
                              bank_rad, dt)
    if not math.isnan(a.throttle_override):
        throttle = a.throttle_override
    v_stall = g.stall_airspeed_mps
    v = v_stall if v_stall > airspeed_mps else airspeed_mps
    scaler = g.trim_airspeed_mps / v

    # Euler-rate setpoints, then body rates (PX4 fw_att_control)
    sphi, cphi = math.sin(bank_rad), math.cos(bank_rad)
    sth, cth = math.sin(pitch_rad), math.cos(pitch_rad)
    roll_rate_sp = (bank_sp - bank_rad) / g.roll.time_constant_s
    pitch_rate_sp = (pitch_sp - pitch_rad) / g.pitch.time_constant_s
    yaw_rate_sp = math.tan(clamp(bank_rad, -BANK_FF_LIMIT_RAD, BANK_FF_LIMIT_RAD)) * cth * G_MPS2 / v
    p_sp = roll_rate_sp - sth * yaw_rate_sp
    q_sp = cphi * pitch_rate_sp + cth * sphi * yaw_rate_sp
    r_sp = -sphi * pitch_rate_sp + cphi * cth * yaw_rate_sp

    aileron = rate_loop(g.roll.rate, s.roll, p_sp, p_rps, scaler, dt)
    elevator = -rate_loop(g.pitch.rate, s.pitch, q_sp, q_rps, scaler, dt)  # elevator + is nose down
    # rudder (+ yaws left, hence the yaw loop's output negated): yaw-rate loop, centring on
    # the lateral specific force, aileron-to-rudder mix
    yg = g.yaw
    if yg.lat_accel_i > 0:
        s.ay_integ = clamp(s.ay_integ + lateral_accel_mps2 * yg.lat_accel_i * dt, -yg.lat_accel_i_max,
                           yg.lat_accel_i_max)
    rudder = (-rate_loop(yg.rate, s.yaw, r_sp, r_rps, scaler, dt)
              + (yg.lat_accel_p * lateral_accel_mps2 + s.ay_integ) * scaler * scaler
              + yg.aileron_to_rudder * aileron)
    return aileron, elevator, clamp(rudder, -1.0, 1.0), throttle, bank_sp, pitch_sp


@jit
def autopilot_reset(ap, throttle_trim: float, pitch_trim_rad: float, airspeed_mps: float,
                    bank_rad: float) -> None:
    """Start ``ap`` (:attr:`Autopilot.data`) from a trimmed state: integrators and
    saturations zero, setpoints at trim.

    Parameters
    ----------
    throttle_trim : trimmed throttle in [0, 1]
    pitch_trim_rad : trimmed pitch, rad
    airspeed_mps : current true airspeed, m/s (NaN: unknown, the first step does not
        differentiate)
    bank_rad : the bank setpoint to start from, rad
    """
    s = ap[0].state
    for loop in (s.roll, s.pitch, s.yaw):
        loop.integ = 0.0
        loop.sat = 0.0
    t = s.tecs
    t.throttle_trim = throttle_trim
    t.pitch_trim_rad = pitch_trim_rad
    t.thr_integ = 0.0
    t.pitch_integ = 0.0
    t.v_prev = airspeed_mps
    t.v_dot = 0.0
    t.throttle = throttle_trim
    t.pitch_sp_rad = pitch_trim_rad
    s.bank_sp_rad = bank_rad
    s.ay_integ = 0.0


def initial_state() -> dict:
    """The state of an :class:`Autopilot` as a nested mapping (values before any reset)."""
    return {"bank_sp_rad": 0.0, "ay_integ": 0.0, "roll": dict(RATE_LOOP_STATE), "pitch": dict(RATE_LOOP_STATE),
            "yaw": dict(RATE_LOOP_STATE), "tecs": dict(TECS_STATE)}


class Autopilot:
    """Pixhawk-like inner loop: one aircraft's gains and state, stepped by :func:`autopilot_step`.

    Parameters
    ----------
    gains : the aircraft's autopilot gains (``aircraft/<name>/autopilot.yaml``), copied into
        :attr:`data` here (a later change of the dataclass needs a new ``Autopilot``)
    dt_s : plant step, s (1/120)
    bank_limit_rad : bank references are clamped to +-this

    Attributes
    ----------
    data : the named data the equations read (:func:`~controllers.autopilot.record.record`):
        ``gains`` (the dataclass's fields by name), ``dt_s``, ``bank_limit_rad``,
        ``throttle_override`` (NaN: none) and ``state``
    implementation : ``"numba"`` or ``"python (interpreted)"`` (``NUMBA_DISABLE_JIT=1``)
    """

    implementation: str = IMPLEMENTATION

    def __init__(self, gains: AutopilotGains, dt_s: float, bank_limit_rad: float) -> None:
        self.gains = gains
        self.dt_s = dt_s
        self.bank_limit_rad = bank_limit_rad
        self.data: Data = record({"gains": gains.model_dump(), "dt_s": dt_s, "bank_limit_rad": bank_limit_rad,
                                  "throttle_override": math.nan, "state": initial_state()})
        autopilot_reset(self.data, THROTTLE_TRIM_DEFAULT, 0.0, math.nan, 0.0)

    @property
    def throttle_override(self) -> float | None:
        """Fixed throttle in place of TECS's (stall tests), or None."""
        value = get_field(self.data, "throttle_override")
        return None if math.isnan(value) else value

    @throttle_override.setter
    def throttle_override(self, value: float | None) -> None:
        set_field(self.data, "throttle_override", math.nan if value is None else value)

    def reset(self, throttle_trim: float, pitch_trim_rad: float, airspeed_mps: float,
              bank_rad: float = 0.0) -> None:
        """Start from a trimmed state (:func:`autopilot_reset`)."""
        autopilot_reset(self.data, throttle_trim, pitch_trim_rad, airspeed_mps, bank_rad)

    def step(self, bank_ref_rad: float, airspeed_sp_mps: float, alt_sp_m: float,
             bank_rad: float, pitch_rad: float, p_rps: float, q_rps: float, r_rps: float,
             airspeed_mps: float, alt_m: float, climb_rate_mps: float,
             lateral_accel_mps2: float) -> AutopilotCommand:
        """One 120 Hz step (:func:`autopilot_step`, the same arguments after the data)."""
        return AutopilotCommand(*autopilot_step(self.data, bank_ref_rad, airspeed_sp_mps, alt_sp_m, bank_rad,
                                                pitch_rad, p_rps, q_rps, r_rps, airspeed_mps, alt_m,
                                                climb_rate_mps, lateral_accel_mps2))

    def state(self) -> dict[str, float]:
        """The carried state by dotted name (``"tecs.thr_integ"``, ``"roll.sat"`` ...)."""
        return flatten(self.data, "state")

"""The inner loop that stands in for the Pixhawk, run every plant step (PX4 structure: TECS,
``fw_att_control``, ``fw_rate_control``).

Roll angle -> roll rate -> aileron, pitch angle -> pitch rate -> elevator, TECS for
airspeed and altitude (throttle and the pitch setpoint), and turn coordination on the
rudder (yaw-rate feed-forward plus lateral-acceleration centring).

Surface signs (the Techpod FCS): aileron + rolls right, elevator + is trailing edge
down (nose down), rudder + yaws left. Bank reference positive = right turn.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from controllers.autopilot.gains import AutopilotGains
from controllers.autopilot.rate_loop import RateLoop
from controllers.autopilot.tecs import Tecs
from harness.frames import G_MPS2


class AutopilotCommand(NamedTuple):
    """Normalised actuator commands plus the internal setpoints (for logging)."""

    aileron: float
    elevator: float
    rudder: float
    throttle: float
    bank_sp_rad: float
    pitch_sp_rad: float


class Autopilot:
    """Pixhawk-like inner loop.

    Parameters
    ----------
    gains : the aircraft's autopilot gains (``aircraft/<name>/autopilot.yaml``)
    dt_s : plant step, s (1/120)
    bank_limit_rad : bank references are clamped to +-this
    """

    def __init__(self, gains: AutopilotGains, dt_s: float, bank_limit_rad: float) -> None:
        self.gains = gains
        self.dt_s = dt_s
        self.bank_limit_rad = bank_limit_rad
        self.bank_rate_limit_rps = math.radians(gains.bank_rate_limit_dps)
        self.roll = RateLoop(gains.roll.rate, dt_s)
        self.pitch = RateLoop(gains.pitch.rate, dt_s)
        self.yaw = RateLoop(gains.yaw.rate, dt_s)
        self.tecs = Tecs(gains.tecs, dt_s, throttle_trim=0.3)
        self.bank_sp_rad = 0.0
        self._ay_integ = 0.0
        self.throttle_override: float | None = None
        # per-step constants, each the value the step formula would compute every time
        self._max_bank_step = self.bank_rate_limit_rps * dt_s

    def reset(self, throttle_trim: float, pitch_trim_rad: float, airspeed_mps: float,
              bank_rad: float = 0.0) -> None:
        """Start from a trimmed state (integrators zero, setpoints at trim)."""
        self.roll.reset()
        self.pitch.reset()
        self.yaw.reset()
        self.tecs.reset(throttle_trim, pitch_trim_rad, airspeed_mps)
        self.bank_sp_rad = bank_rad
        self._ay_integ = 0.0

    def step(self, bank_ref_rad: float, airspeed_sp_mps: float, alt_sp_m: float,
             bank_rad: float, pitch_rad: float, p_rps: float, q_rps: float, r_rps: float,
             airspeed_mps: float, alt_m: float, climb_rate_mps: float,
             lateral_accel_mps2: float) -> AutopilotCommand:
        """One 120 Hz step from the measurements (SI, body rates) to surface commands.

        Parameters
        ----------
        bank_ref_rad : bank reference, rad (positive right; clamped and rate-limited here)
        airspeed_sp_mps, alt_sp_m : TECS setpoints, m/s (true airspeed) and m
        bank_rad, pitch_rad : Euler bank and pitch, rad
        p_rps, q_rps, r_rps : body rates, rad/s
        airspeed_mps : true airspeed, m/s
        alt_m : altitude, m
        climb_rate_mps : climb rate, m/s (positive up)
        lateral_accel_mps2 : body-y specific force, m/s^2

        Returns
        -------
        AutopilotCommand
            surfaces in [-1, 1], throttle in [0, 1], and the bank and pitch setpoints (rad)
        """
        # clamps are written as comparisons (``x if x < hi else hi`` is ``min(hi, x)``
        # exactly, NaN included) at a fraction of a builtin call's cost
        g, dt = self.gains, self.dt_s
        # bank reference: clamp, then rate-limit
        lim = self.bank_limit_rad
        ref = bank_ref_rad if bank_ref_rad < lim else lim
        ref = ref if ref > -lim else -lim
        max_step = self._max_bank_step
        d_bank = ref - self.bank_sp_rad
        d_bank = d_bank if d_bank < max_step else max_step
        self.bank_sp_rad += d_bank if d_bank > -max_step else -max_step
        bank_sp = self.bank_sp_rad

        throttle, pitch_sp = self.tecs.update(airspeed_mps, alt_m, climb_rate_mps,
                                              airspeed_sp_mps, alt_sp_m, bank_rad)
        if self.throttle_override is not None:
            throttle = self.throttle_override
        v_stall = g.stall_airspeed_mps
        v = v_stall if v_stall > airspeed_mps else airspeed_mps
        scaler = g.trim_airspeed_mps / v

        # Euler-rate setpoints, then body rates (PX4 fw_att_control)
        sin, cos = math.sin, math.cos
        sphi, cphi = sin(bank_rad), cos(bank_rad)
        sth, cth = sin(pitch_rad), cos(pitch_rad)
        roll_rate_sp = (bank_sp - bank_rad) / g.roll.time_constant_s
        pitch_rate_sp = (pitch_sp - pitch_rad) / g.pitch.time_constant_s
        bank_ff = bank_rad if bank_rad < 1.2 else 1.2
        bank_ff = bank_ff if bank_ff > -1.2 else -1.2
        yaw_rate_sp = math.tan(bank_ff) * cth * G_MPS2 / v
        p_sp = roll_rate_sp - sth * yaw_rate_sp
        q_sp = cphi * pitch_rate_sp + cth * sphi * yaw_rate_sp
        r_sp = -sphi * pitch_rate_sp + cphi * cth * yaw_rate_sp

        aileron = self.roll.update(p_sp, p_rps, scaler)
        elevator = -self.pitch.update(q_sp, q_rps, scaler)
        # rudder: positive rudder yaws left, so the yaw loop's output is negated;
        # lateral specific force > 0 (pushed right, beta < 0) needs right... see docs
        yg = g.yaw
        if yg.lat_accel_i > 0:
            i_max = yg.lat_accel_i_max
            ay = self._ay_integ + lateral_accel_mps2 * yg.lat_accel_i * dt
            ay = ay if ay < i_max else i_max
            self._ay_integ = ay if ay > -i_max else -i_max
        rudder = (-self.yaw.update(r_sp, r_rps, scaler)
                  + (yg.lat_accel_p * lateral_accel_mps2 + self._ay_integ) * scaler * scaler
                  + yg.aileron_to_rudder * aileron)
        rudder = rudder if rudder < 1.0 else 1.0
        rudder = rudder if rudder > -1.0 else -1.0
        return AutopilotCommand(aileron, elevator, rudder, throttle, bank_sp, pitch_sp)

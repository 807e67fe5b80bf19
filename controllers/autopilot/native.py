"""The inner loop's plant step (:meth:`Autopilot.step`) as one compiled C call.

The run loop steps the autopilot (:meth:`controllers.autopilot.autopilot.Autopilot.step`)
120 times a simulated second; interpreted, that is about
a fifth of an L1 run's time. :class:`NativeAutopilot` continues a reset
:class:`~controllers.autopilot.autopilot.Autopilot` (bank-reference clamp and rate limit,
:class:`~controllers.autopilot.tecs.Tecs`, the three
:class:`~controllers.autopilot.rate_loop.RateLoop` axes and turn coordination) in C.

The Python classes are the definition; :data:`SOURCE` is their transcription, statement by
statement in the same order of floating-point operations, and gives the same numbers bit
for bit (no fused multiply-adds, ``-ffp-contract=off``; the C library's ``sin``, ``cos``,
``tan`` that Python's ``math`` uses too; every gain and the state after :meth:`Autopilot.reset
<controllers.autopilot.autopilot.Autopilot.reset>` read from the Python object).
``tests/test_autopilot_native.py`` compares both on random inputs that reach every limit
and on a closed-loop JSBSim run. Without a C compiler, or with a throttle override (the
stall tests), :meth:`NativeAutopilot.build` returns None and the Python autopilot runs.
"""

from __future__ import annotations

import ctypes

from controllers.autopilot.autopilot import Autopilot
from harness import native_build
from harness.frames import G_MPS2

N_IN = 12
"""Inputs per step, the arguments of :meth:`Autopilot.step` in order: bank reference (rad),
airspeed and altitude setpoints (m/s, m), bank, pitch (rad), body rates p, q, r (rad/s),
true airspeed (m/s), altitude (m), climb rate (m/s, up), lateral specific force (m/s^2)."""
N_OUT = 6
"""Outputs per step: aileron, elevator, rudder, throttle, bank and pitch setpoints
(:class:`~controllers.autopilot.autopilot.AutopilotCommand`)."""

SOURCE = r"""
/* fw-nmpc-harness: the autopilot's plant step (controllers/autopilot/native.py), a
   transcription of autopilot.py, tecs.py and rate_loop.py (bit-identical results). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum {
  C_DT, C_BANK_LIM, C_MAX_BANK_STEP, C_V_STALL, C_V_TRIM, C_ROLL_TC, C_PITCH_TC, C_G,
  C_AY_I, C_AY_I_MAX, C_AY_P, C_AIL2RUD,
  C_R_RMAX, C_R_P, C_R_I, C_R_FF, C_R_IMAX,
  C_P_RMAX, C_P_P, C_P_I, C_P_FF, C_P_IMAX,
  C_Y_RMAX, C_Y_P, C_Y_I, C_Y_FF, C_Y_IMAX,
  C_T_VMIN, C_T_VDOT_ALPHA, C_T_CLIMB_MAX, C_T_SINK_MAX, C_T_ALT_TC, C_T_SPEED_TC, C_T_ROLL_COMP,
  C_T_THR_DAMP, C_T_K_THR, C_T_THR_MIN, C_T_THR_MAX, C_T_THR_I, C_T_THR_ALPHA, C_T_W_SPE, C_T_W_SKE,
  C_T_PITCH_FF, C_T_PITCH_DAMP, C_T_PITCH_MIN, C_T_PITCH_MAX, C_T_PITCH_I,
  /* state after reset */
  S_BANK_SP, S_AY_INTEG, S_R_INTEG, S_R_SAT, S_P_INTEG, S_P_SAT, S_Y_INTEG, S_Y_SAT,
  S_T_THR_TRIM, S_T_PITCH_TRIM, S_T_THR_INTEG, S_T_PITCH_INTEG, S_T_V_PREV, S_T_V_DOT, S_T_THROTTLE,
  S_T_PITCH_SP,
  N_CFG
};
#define N_STATE (N_CFG - S_BANK_SP)

typedef struct { double c[N_CFG]; } fw_ap;  /* constants, then the state (from S_BANK_SP on) */

void *fw_ap_create(const double *cfg) {
  fw_ap *a = malloc(sizeof(fw_ap));
  if (a) memcpy(a->c, cfg, sizeof(a->c));
  return a;
}
void fw_ap_free(void *p) { free(p); }
/* the state, in the S_* order */
void fw_ap_state(void *p, double *out) { memcpy(out, ((fw_ap *)p)->c + S_BANK_SP, N_STATE * sizeof(double)); }

static double rate_loop(double *c, int k, double sp_in, double rate, double scaler) {
  /* k: first of the axis's RMAX, P, I, FF, IMAX; integ and sat at S_*_INTEG, S_*_SAT */
  int si = k == C_R_RMAX ? S_R_INTEG : (k == C_P_RMAX ? S_P_INTEG : S_Y_INTEG);
  double rmax = c[k];
  double sp = sp_in < rmax ? sp_in : rmax;
  sp = sp > -rmax ? sp : -rmax;
  double err = sp - rate;
  double s2 = scaler * scaler;
  double i_gain = c[k + 2];
  if (i_gain > 0.0 && !(c[si + 1] * err > 0.0)) {
    double i_max = c[k + 4];
    double integ = c[si] + err * c[C_DT] * s2 * i_gain;
    integ = integ < i_max ? integ : i_max;
    c[si] = integ > -i_max ? integ : -i_max;
  }
  double u = sp * c[k + 3] * scaler + err * c[k + 1] * s2 + c[si];
  if (u > 1.0) { c[si + 1] = 1.0; return 1.0; }
  if (u < -1.0) { c[si + 1] = -1.0; return -1.0; }
  c[si + 1] = 0.0;
  return u;
}

static void tecs(double *c, double airspeed, double alt, double climb, double v_sp_in, double alt_sp,
                 double bank, double *thr_out, double *pitch_out) {
  double dt = c[C_DT];
  double v_min = c[C_T_VMIN];
  double v = v_min > airspeed ? v_min : airspeed;
  if (isfinite(c[S_T_V_PREV])) {
    double raw = (airspeed - c[S_T_V_PREV]) / dt;
    c[S_T_V_DOT] += (raw - c[S_T_V_DOT]) * c[C_T_VDOT_ALPHA];
  }
  c[S_T_V_PREV] = airspeed;
  double v_dot = c[S_T_V_DOT];
  double climb_max = c[C_T_CLIMB_MAX], sink_max = c[C_T_SINK_MAX];
  double h_dot_sp = (alt_sp - alt) / c[C_T_ALT_TC];
  h_dot_sp = h_dot_sp < climb_max ? h_dot_sp : climb_max;
  h_dot_sp = h_dot_sp > -sink_max ? h_dot_sp : -sink_max;
  double v_sp = v_min > v_sp_in ? v_min : v_sp_in;
  double v_dot_sp = (v_sp - airspeed) / c[C_T_SPEED_TC];
  double G = c[C_G];
  double spe_dot_sp = G * h_dot_sp, spe_dot = G * climb;
  double ske_dot_sp = v * v_dot_sp, ske_dot = v * v_dot;
  double cos_b = cos(bank);
  cos_b = cos_b < 0.3 ? 0.3 : cos_b;
  double ste_dot_sp = spe_dot_sp + ske_dot_sp + c[C_T_ROLL_COMP] * (1.0 / cos_b - 1.0);
  double ste_err = ste_dot_sp - (spe_dot + ske_dot);
  double k_thr = c[C_T_K_THR];
  double thr = c[S_T_THR_TRIM] + (ste_dot_sp + c[C_T_THR_DAMP] * ste_err) * k_thr + c[S_T_THR_INTEG];
  double thr_min = c[C_T_THR_MIN], thr_max = c[C_T_THR_MAX];
  if (c[C_T_THR_I] > 0) {
    double d_i = ste_err * c[C_T_THR_I] * dt * k_thr;
    if (!((thr >= thr_max && d_i > 0) || (thr <= thr_min && d_i < 0))) {
      double integ = c[S_T_THR_INTEG] + d_i;
      integ = integ < 0.5 ? integ : 0.5;
      c[S_T_THR_INTEG] = integ > -0.5 ? integ : -0.5;
    }
  }
  thr = thr < thr_max ? thr : thr_max;
  thr = thr > thr_min ? thr : thr_min;
  c[S_T_THROTTLE] += (thr - c[S_T_THROTTLE]) * c[C_T_THR_ALPHA];
  double w_spe = c[C_T_W_SPE], w_ske = c[C_T_W_SKE];
  double seb_dot_sp = w_spe * spe_dot_sp - w_ske * ske_dot_sp;
  double seb_dot = w_spe * spe_dot - w_ske * ske_dot;
  double seb_err = seb_dot_sp - seb_dot;
  double gv = G * v;
  double pitch = (c[S_T_PITCH_TRIM] + (c[C_T_PITCH_FF] * seb_dot_sp + c[C_T_PITCH_DAMP] * seb_err) / gv
                  + c[S_T_PITCH_INTEG]);
  double pitch_min = c[C_T_PITCH_MIN], pitch_max = c[C_T_PITCH_MAX];
  if (c[C_T_PITCH_I] > 0) {
    double d_i = seb_err * c[C_T_PITCH_I] * dt / gv;
    if (!((pitch >= pitch_max && d_i > 0) || (pitch <= pitch_min && d_i < 0))) {
      double integ = c[S_T_PITCH_INTEG] + d_i;
      integ = integ < 0.5 ? integ : 0.5;
      c[S_T_PITCH_INTEG] = integ > -0.5 ? integ : -0.5;
    }
  }
  pitch = pitch < pitch_max ? pitch : pitch_max;
  c[S_T_PITCH_SP] = pitch = pitch > pitch_min ? pitch : pitch_min;
  *thr_out = c[S_T_THROTTLE];
  *pitch_out = pitch;
}

void fw_ap_step(void *p, const double *in, double *out) {
  double *c = ((fw_ap *)p)->c;
  double bank_ref = in[0], airspeed_sp = in[1], alt_sp = in[2], bank = in[3], pitch_m = in[4];
  double p_rps = in[5], q_rps = in[6], r_rps = in[7], airspeed = in[8], alt = in[9], climb = in[10];
  double ay_meas = in[11];
  double dt = c[C_DT];
  double lim = c[C_BANK_LIM];
  double ref = bank_ref < lim ? bank_ref : lim;
  ref = ref > -lim ? ref : -lim;
  double max_step = c[C_MAX_BANK_STEP];
  double d_bank = ref - c[S_BANK_SP];
  d_bank = d_bank < max_step ? d_bank : max_step;
  c[S_BANK_SP] += d_bank > -max_step ? d_bank : -max_step;
  double bank_sp = c[S_BANK_SP];
  double throttle, pitch_sp;
  tecs(c, airspeed, alt, climb, airspeed_sp, alt_sp, bank, &throttle, &pitch_sp);
  double v_stall = c[C_V_STALL];
  double v = v_stall > airspeed ? v_stall : airspeed;
  double scaler = c[C_V_TRIM] / v;
  double sphi = sin(bank), cphi = cos(bank), sth = sin(pitch_m), cth = cos(pitch_m);
  double roll_rate_sp = (bank_sp - bank) / c[C_ROLL_TC];
  double pitch_rate_sp = (pitch_sp - pitch_m) / c[C_PITCH_TC];
  double bank_ff = bank < 1.2 ? bank : 1.2;
  bank_ff = bank_ff > -1.2 ? bank_ff : -1.2;
  double yaw_rate_sp = tan(bank_ff) * cth * c[C_G] / v;
  double p_sp = roll_rate_sp - sth * yaw_rate_sp;
  double q_sp = cphi * pitch_rate_sp + cth * sphi * yaw_rate_sp;
  double r_sp = -sphi * pitch_rate_sp + cphi * cth * yaw_rate_sp;
  double aileron = rate_loop(c, C_R_RMAX, p_sp, p_rps, scaler);
  double elevator = -rate_loop(c, C_P_RMAX, q_sp, q_rps, scaler);
  if (c[C_AY_I] > 0) {
    double i_max = c[C_AY_I_MAX];
    double ay = c[S_AY_INTEG] + ay_meas * c[C_AY_I] * dt;
    ay = ay < i_max ? ay : i_max;
    c[S_AY_INTEG] = ay > -i_max ? ay : -i_max;
  }
  double rudder = (-rate_loop(c, C_Y_RMAX, r_sp, r_rps, scaler)
                   + (c[C_AY_P] * ay_meas + c[S_AY_INTEG]) * scaler * scaler
                   + c[C_AIL2RUD] * aileron);
  rudder = rudder < 1.0 ? rudder : 1.0;
  rudder = rudder > -1.0 ? rudder : -1.0;
  out[0] = aileron; out[1] = elevator; out[2] = rudder; out[3] = throttle; out[4] = bank_sp; out[5] = pitch_sp;
}
"""

STATE_FIELDS: tuple[str, ...] = (
    "bank_sp_rad", "ay_integ", "roll.integ", "roll.sat", "pitch.integ", "pitch.sat", "yaw.integ", "yaw.sat",
    "tecs.throttle_trim", "tecs.pitch_trim_rad", "tecs.thr_integ", "tecs.pitch_integ", "tecs.v_prev",
    "tecs.v_dot", "tecs.throttle", "tecs.pitch_sp_rad")
"""The state the C step carries, in its ``S_*`` order (:meth:`NativeAutopilot.state`)."""


def _config(ap: Autopilot) -> list[float]:
    """The C context's constants, then the state, in its ``C_*``/``S_*`` order, read from a
    (reset) Python autopilot."""
    g, t = ap.gains, ap.tecs
    cfg = [ap.dt_s, ap.bank_limit_rad, ap._max_bank_step, g.stall_airspeed_mps, g.trim_airspeed_mps,
           g.roll.time_constant_s, g.pitch.time_constant_s, G_MPS2,
           g.yaw.lat_accel_i, g.yaw.lat_accel_i_max, g.yaw.lat_accel_p, g.yaw.aileron_to_rudder]
    for loop in (ap.roll, ap.pitch, ap.yaw):
        cfg += [loop.rate_max_rps, loop._p, loop._i, loop._ff, loop._i_max]
    tg = t.g
    cfg += [tg.airspeed_min_mps, t._v_dot_alpha, tg.climb_max_mps, tg.sink_max_mps, tg.alt_time_constant_s,
            tg.speed_time_constant_s, tg.roll_throttle_comp, tg.throttle_damping, t._k_thr, tg.throttle_min,
            tg.throttle_max, tg.throttle_integrator, t._thr_alpha, t.w_spe, t.w_ske, tg.pitch_ff,
            tg.pitch_damping, t.pitch_min_rad, t.pitch_max_rad, tg.pitch_integrator]
    return cfg + _state_of(ap)


def _state_of(ap: Autopilot) -> list[float]:
    t = ap.tecs
    return [ap.bank_sp_rad, ap._ay_integ, ap.roll.integ, ap.roll._sat, ap.pitch.integ, ap.pitch._sat,
            ap.yaw.integ, ap.yaw._sat, t.throttle_trim, t.pitch_trim_rad, t.thr_integ, t.pitch_integ,
            t._v_prev, t._v_dot, t.throttle, t.pitch_sp_rad]


N_CFG = 47 + len(STATE_FIELDS)
"""Length of :func:`_config` (the C enum's ``N_CFG``)."""


def _declare(lib: ctypes.CDLL) -> None:
    vp = ctypes.c_void_p
    lib.fw_ap_create.restype, lib.fw_ap_create.argtypes = vp, [vp]
    lib.fw_ap_free.restype, lib.fw_ap_free.argtypes = None, [vp]
    lib.fw_ap_state.restype, lib.fw_ap_state.argtypes = None, [vp, vp]
    lib.fw_ap_step.restype, lib.fw_ap_step.argtypes = None, [vp, vp, vp]


def _library() -> ctypes.CDLL | None:
    """The compiled step (built once per cache, loaded once per process), or None."""
    return native_build.load_library(SOURCE, "fw_autopilot", what="autopilot", declare=_declare,
                                     fallback="running the Python autopilot (the same numbers, slower)")


class NativeAutopilot(native_build.NativeHandle):
    """A reset :class:`~controllers.autopilot.autopilot.Autopilot` continued in C (module docstring).

    Fill :attr:`inputs` (the arguments of ``Autopilot.step`` in order, :data:`N_IN`), call
    :attr:`step` (no arguments), read :attr:`outputs` (:data:`N_OUT`). The Python
    autopilot it was built from is not updated.

    Attributes
    ----------
    inputs, outputs : ``ctypes`` double arrays bound to the compiled step
    step : the compiled step on :attr:`inputs`, writing :attr:`outputs`
    """

    def __init__(self, lib: ctypes.CDLL, ap: Autopilot) -> None:
        cfg = _config(ap)
        if len(cfg) != N_CFG:
            raise RuntimeError(f"autopilot: {len(cfg)} constants for {N_CFG} slots")
        super().__init__(lib, "fw_ap", cfg)
        self.inputs = (ctypes.c_double * N_IN)()
        self.outputs = (ctypes.c_double * N_OUT)()
        step, ctx = lib.fw_ap_step, self._ctx
        inp, out = ctypes.addressof(self.inputs), ctypes.addressof(self.outputs)
        # the bound call holds this handle (its default), so the C state it points at lives
        # as long as the call does, even when only the call is kept
        self.step = lambda _handle=self: step(ctx, inp, out)

    @classmethod
    def build(cls, ap: Autopilot) -> NativeAutopilot | None:
        """The compiled step continuing ``ap`` (just reset), or None without a compiled library
        or with a throttle override (the Python autopilot runs then)."""
        if ap.throttle_override is not None:
            return None
        lib = _library()
        return cls(lib, ap) if lib is not None else None

    def state(self) -> dict[str, float]:
        """The carried state by name (:data:`STATE_FIELDS`: setpoints, integrators, filters)."""
        buf = (ctypes.c_double * len(STATE_FIELDS))()
        self._lib.fw_ap_state(self._ctx, ctypes.addressof(buf))
        return dict(zip(STATE_FIELDS, buf[:]))


def python_state(ap: Autopilot) -> dict[str, float]:
    """The Python autopilot's carried state by the names of :data:`STATE_FIELDS`."""
    return dict(zip(STATE_FIELDS, _state_of(ap)))


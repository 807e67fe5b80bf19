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

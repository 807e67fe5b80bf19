/* fw-nmpc-harness: sensors + navigation filter + wind EKF (harness/estimation/native.py).
   A transcription of harness/sensors/suite.py, harness/estimation/navigation.py and
   harness/estimation/wind.py: same operations in the same order (bit-identical results). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct { double t, dt, pos[3], vel[3], ppp, ppv, pvv; } nav_entry;
typedef struct { double t_arrive, t_valid, pos[3], vel[3]; } fix_t;

enum {
  C_GNSS_RATE, C_GNSS_LAT, C_POS_SIG, C_VEL_SIG, C_DRIFT_SIG, C_DRIFT_TAU, C_AS_SCALE, C_AS_SIG,
  C_ATT_TAU, C_RATE_SIG, C_ACCEL_SIG, C_ATT_S0, C_ATT_S1, C_ATT_S2, C_TIME_EPS,
  C_DRIFT0, C_DRIFT1, C_DRIFT2, C_ATT_E0, C_ATT_E1, C_ATT_E2,
  C_Q2, C_R_POS, C_R_VEL, C_KEEP_S,
  C_QW, C_QK, C_R_TAS, C_R_BETA, C_PERIOD, C_SCHED_EPS, C_GATE_TAS, C_GATE_BETA, C_REINIT,
  C_INIT_GV, C_INIT_HEAD_VAR, C_INIT_SLIP_VAR, C_INIT_SCALE_VAR, C_MAX_WIND_VAR, C_MAX_SCALE_VAR,
  C_SCALE_LO, C_SCALE_HI, C_MIN_BX, C_LEARN_BANK,
  N_CFG
};

typedef struct {
  double c[N_CFG];
  /* sensors */
  double drift[3], att_err[3], t_last_fix; int has_last_fix; long next_slot;
  fix_t *pend; int pend_head, pend_n, pend_cap;
  int has_prev; double prev_t, prev_vn, prev_ve, prev_vd;
  double att_dt, att_a, att_cs0, att_cs1, att_cs2;
  double *z[4]; long z_len[4], z_pos[4];
  /* navigation */
  nav_entry *hist; int h_head, h_n, h_cap;
  /* wind */
  int w_init; double x[3], p[9], tas_rej, beta_rej, since; int has_held; double held[3];
  long resets;
} fw_est;

static double py_wrap_pi(double a) {  /* frames.wrap_pi with Python's float modulo */
  double wx = 2.0 * M_PI, m = fmod(a + M_PI, wx);
  if (m) { if ((wx < 0) != (m < 0)) m += wx; } else m = copysign(0.0, wx);
  m = m - M_PI;
  return m < M_PI ? m : -M_PI;
}
static double py_max0(double a) { return (0.0 > a) ? 0.0 : a; }  /* max(a, 0.0) */

void *fw_est_create(const double *cfg) {
  fw_est *e = calloc(1, sizeof(fw_est));
  if (!e) return 0;
  memcpy(e->c, cfg, sizeof(e->c));
  e->drift[0] = cfg[C_DRIFT0]; e->drift[1] = cfg[C_DRIFT1]; e->drift[2] = cfg[C_DRIFT2];
  e->att_err[0] = cfg[C_ATT_E0]; e->att_err[1] = cfg[C_ATT_E1]; e->att_err[2] = cfg[C_ATT_E2];
  e->att_dt = NAN;
  e->pend_cap = 16; e->pend = malloc(e->pend_cap * sizeof(fix_t));
  e->h_cap = 64; e->hist = malloc(e->h_cap * sizeof(nav_entry));
  if (!e->pend || !e->hist) { free(e->pend); free(e->hist); free(e); return 0; }
  return e;
}

void fw_est_free(void *p) { fw_est *e = p; if (e) { free(e->pend); free(e->hist); free(e); } }

void fw_est_set_stream(void *p, int k, double *buf, long n) {
  fw_est *e = p; e->z[k] = buf; e->z_len[k] = n; e->z_pos[k] = 0;
}
long fw_est_stream_pos(void *p, int k) { return ((fw_est *)p)->z_pos[k]; }
long fw_est_resets(void *p) { return ((fw_est *)p)->resets; }

static double *take(fw_est *e, int k, int n) { double *z = e->z[k] + e->z_pos[k]; e->z_pos[k] += n; return z; }

/* ---------------------------------------------------------------- sensors */
static void take_fix(fw_est *e, const double *s, fix_t *f) {
  const double *c = e->c; double *z = take(e, 0, 9);
  double d0 = e->drift[0], d1 = e->drift[1], d2 = e->drift[2];
  if (e->has_last_fix && c[C_DRIFT_SIG] > 0.0) {
    double a = exp(-(s[0] - e->t_last_fix) / c[C_DRIFT_TAU]);
    double cc = sqrt(py_max0(1.0 - a * a)) * c[C_DRIFT_SIG];
    d0 = a * d0 + cc * z[6]; d1 = a * d1 + cc * z[7]; d2 = a * d2 + cc * z[8];
    e->drift[0] = d0; e->drift[1] = d1; e->drift[2] = d2;
  }
  e->t_last_fix = s[0]; e->has_last_fix = 1;
  double ps = c[C_POS_SIG], vs = c[C_VEL_SIG];
  f->t_valid = s[0];
  f->pos[0] = s[1] + ps * z[0] + d0; f->pos[1] = s[2] + ps * z[1] + d1; f->pos[2] = -s[3] + ps * z[2] + d2;
  f->vel[0] = s[4] + vs * z[3]; f->vel[1] = s[5] + vs * z[4]; f->vel[2] = s[6] + vs * z[5];
}

static int gnss_due(const fw_est *e, double t) {
  return (double)e->next_slot / e->c[C_GNSS_RATE] <= t + e->c[C_TIME_EPS];
}

static void pend_push(fw_est *e, const fix_t *f) {
  if (e->pend_n == e->pend_cap) {
    fix_t *n = malloc(2 * e->pend_cap * sizeof(fix_t)); int i;
    for (i = 0; i < e->pend_n; ++i) n[i] = e->pend[(e->pend_head + i) % e->pend_cap];
    free(e->pend); e->pend = n; e->pend_head = 0; e->pend_cap *= 2;
  }
  e->pend[(e->pend_head + e->pend_n) % e->pend_cap] = *f; e->pend_n++;
}

/* ---------------------------------------------------------------- navigation */
static nav_entry *hist_at(fw_est *e, int i) { return &e->hist[(e->h_head + i) % e->h_cap]; }

static void hist_push(fw_est *e, const nav_entry *x) {
  if (e->h_n == e->h_cap) {
    nav_entry *n = malloc(2 * e->h_cap * sizeof(nav_entry)); int i;
    for (i = 0; i < e->h_n; ++i) n[i] = *hist_at(e, i);
    free(e->hist); e->hist = n; e->h_head = 0; e->h_cap *= 2;
  }
  e->hist[(e->h_head + e->h_n) % e->h_cap] = *x; e->h_n++;
}

static void propagate_cov(const fw_est *e, double *cov, double dt) {
  double q2 = e->c[C_Q2], dt2 = dt * dt, ppp = cov[0], ppv = cov[1], pvv = cov[2];
  cov[0] = ppp + 2.0 * dt * ppv + dt2 * pvv + q2 * dt2 * dt2 / 3.0;
  cov[1] = ppv + dt * pvv + 0.5 * q2 * dt2 * dt;
  cov[2] = pvv + q2 * dt2;
}

static void nav_fuse(fw_est *e, const fix_t *f) {
  double t_valid = f->t_valid; int j = e->h_n - 1, i;
  while (j > 0 && fabs(hist_at(e, j - 1)->t - t_valid) <= fabs(hist_at(e, j)->t - t_valid)) j -= 1;
  nav_entry *h0 = hist_at(e, j);
  double shift = h0->t - t_valid;
  double ppp = h0->ppp, ppv = h0->ppv, pvv = h0->pvv;
  double s11 = ppp + e->c[C_R_POS], s12 = ppv, s22 = pvv + e->c[C_R_VEL];
  double det = s11 * s22 - s12 * s12;
  double i11 = s22 / det, i12 = -s12 / det, i22 = s11 / det;
  double k11 = ppp * i11 + ppv * i12, k12 = ppp * i12 + ppv * i22;
  double k21 = ppv * i11 + pvv * i12, k22 = ppv * i12 + pvv * i22;
  double dp[3], dv[3], cov[3];
  for (i = 0; i < 3; ++i) {
    double yp = f->pos[i] + f->vel[i] * shift - h0->pos[i], yv = f->vel[i] - h0->vel[i];
    dp[i] = k11 * yp + k12 * yv; dv[i] = k21 * yp + k22 * yv;
  }
  cov[0] = (1.0 - k11) * ppp - k12 * ppv;
  cov[1] = (1.0 - k11) * ppv - k12 * pvv;
  cov[2] = -k21 * ppv + (1.0 - k22) * pvv;
  double t_j = h0->t;
  for (i = j; i < e->h_n; ++i) {
    nav_entry *h = hist_at(e, i); int a;
    double el = h->t - t_j;
    if (i > j) propagate_cov(e, cov, h->dt);
    for (a = 0; a < 3; ++a) { h->pos[a] = h->pos[a] + dp[a] + dv[a] * el; h->vel[a] = h->vel[a] + dv[a]; }
    h->ppp = cov[0]; h->ppv = cov[1]; h->pvv = cov[2];
  }
}

/* ---------------------------------------------------------------- wind */
static void wind_initialise(fw_est *e, double vn, double ve, double vd, double airspeed, double yaw,
                            double scale, double scale_var) {
  const double *c = e->c;
  double tas = airspeed / scale;
  double v_h = sqrt(py_max0(tas * tas - vd * vd));
  double co = cos(yaw), si = sin(yaw);
  e->x[0] = vn - v_h * co; e->x[1] = ve - v_h * si; e->x[2] = scale;
  double lat = v_h * v_h * (c[C_INIT_HEAD_VAR] + c[C_INIT_SLIP_VAR]);
  double dw_dk = tas / scale;
  double lon = c[C_R_TAS] / (scale * scale) + dw_dk * dw_dk * scale_var;
  double gv = c[C_INIT_GV];
  double p01 = (lon - lat) * co * si, p02 = dw_dk * scale_var * co, p12 = dw_dk * scale_var * si;
  double *p = e->p;
  p[0] = gv + lon * co * co + lat * si * si; p[1] = p01; p[2] = p02;
  p[3] = p01; p[4] = gv + lon * si * si + lat * co * co; p[5] = p12;
  p[6] = p02; p[7] = p12; p[8] = scale_var;
  e->tas_rej = e->beta_rej = 0.0;
  e->w_init = 1;
}

static int wind_fuse(fw_est *e, double h0, double h1, double h2, double innov, double r, double gate,
                     int learn_scale) {
  double *P = e->p, *x = e->x;
  double p00 = P[0], p01 = P[1], p02 = P[2], p10 = P[3], p11 = P[4], p12 = P[5], p20 = P[6], p21 = P[7],
         p22 = P[8];
  double ph0 = p00 * h0 + p01 * h1 + p02 * h2;
  double ph1 = p10 * h0 + p11 * h1 + p12 * h2;
  double ph2 = p20 * h0 + p21 * h1 + p22 * h2;
  double s = h0 * ph0 + h1 * ph1 + h2 * ph2 + r;
  if (!(s > 0.0) || innov * innov > gate * gate * s) return 0;
  double k0 = ph0 / s, k1 = ph1 / s;
  x[0] += k0 * innov;
  x[1] += k1 * innov;
  if (learn_scale) {
    double k2 = ph2 / s;
    x[2] += k2 * innov;
    P[0] = p00 - k0 * ph0; P[1] = p01 - k0 * ph1; P[2] = p02 - k0 * ph2;
    P[3] = p10 - k1 * ph0; P[4] = p11 - k1 * ph1; P[5] = p12 - k1 * ph2;
    P[6] = p20 - k2 * ph0; P[7] = p21 - k2 * ph1; P[8] = p22 - k2 * ph2;
    return 1;
  }
  P[0] = p00 + (-k0 * ph0 - ph0 * k0 + k0 * k0 * s); P[1] = p01 + (-k0 * ph1 - ph0 * k1 + k0 * k1 * s);
  P[2] = p02 - k0 * ph2;
  P[3] = p10 + (-k1 * ph0 - ph1 * k0 + k1 * k0 * s); P[4] = p11 + (-k1 * ph1 - ph1 * k1 + k1 * k1 * s);
  P[5] = p12 - k1 * ph2;
  P[6] = p20 - ph2 * k0; P[7] = p21 - ph2 * k1; P[8] = p22;
  return 1;
}

static void wind_run(fw_est *e, double dt, double vn, double ve, double vd, double airspeed, double roll,
                     double pitch, double yaw) {
  const double *c = e->c; double *P = e->p, *x = e->x;
  if (!e->w_init) { wind_initialise(e, vn, ve, vd, airspeed, yaw, 1.0, c[C_INIT_SCALE_VAR]); return; }
  double q_wind = c[C_QW] * dt;
  P[0] += q_wind; P[4] += q_wind; P[8] += c[C_QK] * dt;
  double rn = vn - x[0], re = ve - x[1];
  double a = sqrt(rn * rn + re * re + vd * vd);
  int learn = fabs(roll) >= c[C_LEARN_BANK];
  int tas_ok = 0, beta_ok = 0;
  if (a > 1e-6) {
    double k = x[2], tas_innov = airspeed - k * a, neg_k = -k;
    tas_ok = wind_fuse(e, neg_k * rn / a, neg_k * re / a, a, tas_innov, c[C_R_TAS], c[C_GATE_TAS], learn);
  }
  double cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch), cy = cos(yaw), sy = sin(yaw);
  double r00 = cp * cy, r10 = cp * sy, r20 = -sp;
  double sr_sp = sr * sp;
  double r01 = sr_sp * cy - cr * sy, r11 = sr_sp * sy + cr * cy, r21 = sr * cp;
  rn = vn - x[0]; re = ve - x[1];
  double bx = r00 * rn + r10 * re + r20 * vd;
  double by = r01 * rn + r11 * re + r21 * vd;
  if (bx > c[C_MIN_BX]) {
    double beta = by / bx, inv = 1.0 / bx, beta_innov = -beta;
    beta_ok = wind_fuse(e, (-r01 + beta * r00) * inv, (-r11 + beta * r10) * inv, 0.0, beta_innov, c[C_R_BETA],
                        c[C_GATE_BETA], learn);
  }
  double tas_rej = e->tas_rej = tas_ok ? 0.0 : e->tas_rej + dt;
  double beta_rej = e->beta_rej = beta_ok ? 0.0 : e->beta_rej + dt;
  if (tas_rej > c[C_REINIT] || beta_rej > c[C_REINIT]) {
    wind_initialise(e, vn, ve, vd, airspeed, yaw, x[2], P[8]);
    e->resets += 1;
  }
  if (P[0] > c[C_MAX_WIND_VAR]) P[0] = c[C_MAX_WIND_VAR];
  if (P[4] > c[C_MAX_WIND_VAR]) P[4] = c[C_MAX_WIND_VAR];
  if (P[8] > c[C_MAX_SCALE_VAR]) P[8] = c[C_MAX_SCALE_VAR];
  if (x[2] < c[C_SCALE_LO]) x[2] = c[C_SCALE_LO];
  if (x[2] > c[C_SCALE_HI]) x[2] = c[C_SCALE_HI];
}

/* ---------------------------------------------------------------- one guidance step */
/* in: t, north, east, alt, vn, ve, vd, airspeed, bank, bank_rate, pitch, yaw (true state)
   out: nav north, east, down, vn, ve, vd; wind n, e, scale; airspeed, roll, pitch, yaw, roll rate
   returns 0, or a bit mask of streams to refill (nothing changed), or -1 (time backwards), -2
   (no fix in the first sample) */
int fw_est_step(void *p, const double *s, double *out) {
  fw_est *e = p; const double *c = e->c;
  double t = s[0];
  double dt = e->has_prev ? t - e->prev_t : 0.0;
  if (dt < 0.0) return -1;
  int first = !e->has_prev, due = gnss_due(e, t), need = 0;
  if (due && e->z_pos[0] + 9 > e->z_len[0]) need |= 1;
  if (e->z_pos[1] + 1 > e->z_len[1]) need |= 2;
  if (e->z_pos[2] + 4 > e->z_len[2]) need |= 4;
  if (e->z_pos[3] + 3 > e->z_len[3]) need |= 8;
  if (need) return need;
  /* GNSS: schedule and take fixes; the first call's fix is delivered at once, later ones
     queue for their latency and the arrived ones (a prefix of the queue) are fused below */
  fix_t fix, first_fix; int have_first = 0, n_arrived = 0;
  while ((double)e->next_slot / c[C_GNSS_RATE] <= t + c[C_TIME_EPS]) e->next_slot += 1;
  if (due) {
    take_fix(e, s, &fix);
    if (first) { first_fix = fix; have_first = 1; }
    else { fix.t_arrive = t + c[C_GNSS_LAT]; pend_push(e, &fix); }
  }
  if (!first)
    while (n_arrived < e->pend_n
           && e->pend[(e->pend_head + n_arrived) % e->pend_cap].t_arrive <= t + c[C_TIME_EPS]) n_arrived++;
  double *za = take(e, 1, 1);
  double airspeed = c[C_AS_SCALE] * s[7] + c[C_AS_SIG] * za[0];
  double *zt = take(e, 2, 4);
  double e0 = e->att_err[0], e1 = e->att_err[1], e2 = e->att_err[2];
  if (!first) {
    if (dt != e->att_dt) {
      double tau = c[C_ATT_TAU];
      double a = tau > 0.0 ? exp(-dt / tau) : 0.0;
      double cc = sqrt(py_max0(1.0 - a * a));
      e->att_dt = dt; e->att_a = a;
      e->att_cs0 = cc * c[C_ATT_S0]; e->att_cs1 = cc * c[C_ATT_S1]; e->att_cs2 = cc * c[C_ATT_S2];
    }
    double a = e->att_a;
    e0 = a * e0 + e->att_cs0 * zt[0]; e1 = a * e1 + e->att_cs1 * zt[1]; e2 = a * e2 + e->att_cs2 * zt[2];
    e->att_err[0] = e0; e->att_err[1] = e1; e->att_err[2] = e2;
  }
  double roll_rate = s[9] + c[C_RATE_SIG] * zt[3];
  double *zi = take(e, 3, 3);
  double dvel[3] = {0.0, 0.0, 0.0};
  if (!first) {
    double ci = c[C_ACCEL_SIG] * dt;
    dvel[0] = s[4] - e->prev_vn + ci * zi[0]; dvel[1] = s[5] - e->prev_ve + ci * zi[1];
    dvel[2] = s[6] - e->prev_vd + ci * zi[2];
  }
  e->has_prev = 1; e->prev_t = t; e->prev_vn = s[4]; e->prev_ve = s[5]; e->prev_vd = s[6];
  double roll = s[8] + e0, pitch = s[10] + e1, yaw = py_wrap_pi(s[11] + e2);
  /* navigation */
  int i;
  if (!e->h_n) {  /* the first call: start from its fix (it delivers no other) */
    if (!have_first) return -2;
    fix_t *f = &first_fix;
    double age = t - f->t_valid;
    nav_entry x0; x0.t = t; x0.dt = 0.0;
    for (i = 0; i < 3; ++i) { x0.vel[i] = f->vel[i]; x0.pos[i] = f->pos[i] + x0.vel[i] * age; }
    x0.ppp = c[C_R_POS]; x0.ppv = 0.0; x0.pvv = c[C_R_VEL];
    hist_push(e, &x0);
  } else {
    nav_entry *last = hist_at(e, e->h_n - 1), x1;
    double ndt = t - last->t;
    x1.t = t; x1.dt = ndt;
    for (i = 0; i < 3; ++i) {
      x1.pos[i] = last->pos[i] + (last->vel[i] + 0.5 * dvel[i]) * ndt; x1.vel[i] = last->vel[i] + dvel[i];
    }
    double cov[3] = {last->ppp, last->ppv, last->pvv};
    propagate_cov(e, cov, ndt);
    x1.ppp = cov[0]; x1.ppv = cov[1]; x1.pvv = cov[2];
    hist_push(e, &x1);
    double keep_after = t - c[C_KEEP_S];
    while (e->h_n > 2 && hist_at(e, 1)->t < keep_after) { e->h_head = (e->h_head + 1) % e->h_cap; e->h_n--; }
    for (i = 0; i < n_arrived; ++i) {  /* oldest first, taken off the queue */
      fix = e->pend[e->pend_head];
      e->pend_head = (e->pend_head + 1) % e->pend_cap; e->pend_n--;
      nav_fuse(e, &fix);
    }
  }
  nav_entry *cur = hist_at(e, e->h_n - 1);
  /* wind, on its schedule (period 0: every call) */
  double period = c[C_PERIOD];
  int run = 1;
  double wdt = dt;
  if (period != 0.0) {
    e->since += dt;
    if (e->has_held && e->since < period - c[C_SCHED_EPS]) run = 0;
    else { wdt = e->since; e->since = 0.0; }
  }
  if (run) {
    wind_run(e, wdt, cur->vel[0], cur->vel[1], cur->vel[2], airspeed, roll, pitch, yaw);
    e->held[0] = e->x[0]; e->held[1] = e->x[1]; e->held[2] = e->x[2]; e->has_held = 1;
  }
  out[0] = cur->pos[0]; out[1] = cur->pos[1]; out[2] = cur->pos[2];
  out[3] = cur->vel[0]; out[4] = cur->vel[1]; out[5] = cur->vel[2];
  out[6] = e->held[0]; out[7] = e->held[1]; out[8] = e->held[2];
  out[9] = airspeed; out[10] = roll; out[11] = pitch; out[12] = yaw; out[13] = roll_rate;
  return 0;
}

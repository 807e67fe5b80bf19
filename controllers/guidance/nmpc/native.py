"""The whole RTI step in one compiled C call: CasADi-generated functions plus HPIPM's own API.

:class:`NativeRti` runs, inside one C function called once per solve through ``ctypes``:

1. the generated ``prep`` (condition the guess) and ``lin_stages`` (per-stage Gauss-Newton
   blocks, gradients, gap Jacobians, gaps and bank bounds, see
   :mod:`~controllers.guidance.nmpc.solver`);
2. a finiteness check of the QP data;
3. the QP: first without its bank bounds by a Riccati recursion over the stages (the exact
   minimiser; x_0 fixed, so ``dx_0 = 0`` is eliminated). When every bank step lies within
   its bounds this is also the minimiser of the bounded QP (strictly convex: the minimiser
   is unique) and the step is done. Otherwise HPIPM's OCP-QP interface is called directly
   (``d_ocp_qp_set_*`` with the stage blocks, ``d_ocp_qp_ipm_solve``): no sparse-to-stage
   conversion, no CasADi ``conic`` layer;
4. the generated ``post`` (``w + dw``, cost, cross-track errors) and a finiteness check of
   the result; with diagnostics off (:meth:`NativeRti.set_diagnostics`, what the closed-loop
   runner asks for: it reads neither) only ``w + dw`` and its finiteness check.

Why the Riccati pass: the BLASFEO shipped with casadi is its generic (unvectorised)
target, so HPIPM's interior point takes about 0.1 ms for the 3-5 iterations it needs at
N = 40, while the bank bounds are inactive in nearly every call of a settled flight and
one Riccati pass (about 25 k multiply-adds at N = 40) solves such a QP exactly.

The QP is the one of the reference path (HPIPM through ``conic``; HPIPM with the same mode
and iteration limit): stage 0's states are fixed by equal box bounds, the bank step is boxed at every
stage, the other states are free. Per part wall times (``clock_gettime``) come back with
the result, so a benchmark sees the QP solver's own time beside the whole call.

The C source (the generated functions followed by :data:`SHIM_SOURCE`) is compiled once
per horizon with the flags of :func:`~controllers.guidance.nmpc.solver.compile_functions`,
against the HPIPM and BLASFEO libraries and headers shipped inside the ``casadi`` package,
and cached on disk keyed by a hash of the source.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import math
import time
from pathlib import Path

import casadi as ca
import numpy as np

log = logging.getLogger(__name__)

CASADI_DIR: Path = Path(ca.__file__).resolve().parent
"""The ``casadi`` package folder: ``libhpipm.so``, ``libblasfeo.so`` and ``include/``."""

N_INFO = 7
"""Entries of the info vector: status, iterations, seconds of prep+lin, QP set-up, QP solve,
post, and the QP path taken (0 Riccati, 1 HPIPM, -1 none)."""

STATUS_NAN_IN_QP = -2
STATUS_LIN_FAILED = -1
STATUS_POST_FAILED = -3
STATUS_NAN_IN_SOLUTION = -4

SHIM_SOURCE = r"""
/* ---- fw-nmpc native RTI step (controllers/guidance/nmpc/native.py) ---- */
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <time.h>
#include "hpipm_d_ocp_qp_dim.h"
#include "hpipm_d_ocp_qp.h"
#include "hpipm_d_ocp_qp_sol.h"
#include "hpipm_d_ocp_qp_ipm.h"

#define FW_NX 6
#define FW_NXU 7

typedef struct {
  const casadi_real **arg; casadi_real **res; casadi_int *iw; casadi_real *w;
} fw_mem;

typedef struct {
  int n;
  struct d_ocp_qp_dim dim; struct d_ocp_qp qp; struct d_ocp_qp_sol sol;
  struct d_ocp_qp_ipm_arg arg; struct d_ocp_qp_ipm_ws ws;
  void *mem_dim, *mem_qp, *mem_sol, *mem_arg, *mem_ws;
  fw_mem m_prep, m_lin, m_post;
  double *w_lin, *hs, *gs, *as, *gaps, *h_n, *g_n, *lbu, *ubu, *dw;
  int *nx, *nu, *nbx, *nbu, *ng, *ns;
  int idxbx0[FW_NX], idxbu[1];
  int riccati_first, diagnostics, *fix;
  double *ric_P, *ric_p, *ric_K, *ric_k, *ric_Se, *ric_Re, *ric_re, *mu;
} fw_ctx;

static double fw_now(void) {
  struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void fw_mem_alloc(fw_mem *m, int (*work)(casadi_int*, casadi_int*, casadi_int*, casadi_int*)) {
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  m->arg = calloc(sz_arg > 0 ? sz_arg : 1, sizeof(casadi_real*));
  m->res = calloc(sz_res > 0 ? sz_res : 1, sizeof(casadi_real*));
  m->iw = calloc(sz_iw > 0 ? sz_iw : 1, sizeof(casadi_int));
  m->w = calloc(sz_w > 0 ? sz_w : 1, sizeof(casadi_real));
}

static void fw_mem_free(fw_mem *m) { free(m->arg); free(m->res); free(m->iw); free(m->w); }

CASADI_SYMBOL_EXPORT void *fw_rti_create(int n, int nw, int iter_max) {
  fw_ctx *c = calloc(1, sizeof(fw_ctx));
  int k;
  c->n = n;
  c->nx = calloc(n + 1, sizeof(int)); c->nu = calloc(n + 1, sizeof(int));
  c->nbx = calloc(n + 1, sizeof(int)); c->nbu = calloc(n + 1, sizeof(int));
  c->ng = calloc(n + 1, sizeof(int)); c->ns = calloc(n + 1, sizeof(int));
  for (k = 0; k <= n; ++k) {
    c->nx[k] = FW_NX; c->nu[k] = k < n ? 1 : 0; c->nbu[k] = k < n ? 1 : 0;
    c->nbx[k] = k == 0 ? FW_NX : 0;
  }
  for (k = 0; k < FW_NX; ++k) c->idxbx0[k] = k;
  c->idxbu[0] = 0;
  c->mem_dim = malloc(d_ocp_qp_dim_memsize(n));
  d_ocp_qp_dim_create(n, &c->dim, c->mem_dim);
  d_ocp_qp_dim_set_all(c->nx, c->nu, c->nbx, c->nbu, c->ng, c->ns, &c->dim);
  c->mem_qp = malloc(d_ocp_qp_memsize(&c->dim));
  d_ocp_qp_create(&c->dim, &c->qp, c->mem_qp);
  c->mem_sol = malloc(d_ocp_qp_sol_memsize(&c->dim));
  d_ocp_qp_sol_create(&c->dim, &c->sol, c->mem_sol);
  c->mem_arg = malloc(d_ocp_qp_ipm_arg_memsize(&c->dim));
  d_ocp_qp_ipm_arg_create(&c->dim, &c->arg, c->mem_arg);
  d_ocp_qp_ipm_arg_set_default(SPEED_ABS, &c->arg);
  d_ocp_qp_ipm_arg_set_iter_max(&iter_max, &c->arg);
  c->mem_ws = malloc(d_ocp_qp_ipm_ws_memsize(&c->dim, &c->arg));
  d_ocp_qp_ipm_ws_create(&c->dim, &c->arg, &c->ws, c->mem_ws);
  /* constant data: index sets and the fixed initial state step */
  d_ocp_qp_set_idxbx(0, c->idxbx0, &c->qp);
  for (k = 0; k < n; ++k) d_ocp_qp_set_idxbu(k, c->idxbu, &c->qp);
  fw_mem_alloc(&c->m_prep, fw_nmpc_prep_work);
  fw_mem_alloc(&c->m_lin, fw_nmpc_lin_stages_work);
  fw_mem_alloc(&c->m_post, fw_nmpc_post_work);
  c->w_lin = calloc(nw, sizeof(double)); c->dw = calloc(nw, sizeof(double));
  c->hs = calloc(FW_NXU * FW_NXU * n, sizeof(double)); c->gs = calloc(FW_NXU * n, sizeof(double));
  c->as = calloc(FW_NX * FW_NXU * n, sizeof(double)); c->gaps = calloc(FW_NX * n, sizeof(double));
  c->h_n = calloc(FW_NX * FW_NX, sizeof(double)); c->g_n = calloc(FW_NX, sizeof(double));
  c->lbu = calloc(n, sizeof(double)); c->ubu = calloc(n, sizeof(double));
  c->ric_P = calloc(FW_NX * FW_NX * (n + 1), sizeof(double));
  c->ric_p = calloc(FW_NX * (n + 1), sizeof(double));
  c->ric_K = calloc(FW_NX * n, sizeof(double)); c->ric_k = calloc(n, sizeof(double));
  c->ric_Se = calloc(FW_NX * n, sizeof(double)); c->ric_Re = calloc(n, sizeof(double));
  c->ric_re = calloc(n, sizeof(double)); c->mu = calloc(n, sizeof(double));
  c->fix = calloc(n, sizeof(int));
  c->riccati_first = 1;
  c->diagnostics = 1;
  return c;
}

CASADI_SYMBOL_EXPORT void fw_rti_free(void *ptr) {
  fw_ctx *c = ptr;
  if (!c) return;
  free(c->mem_dim); free(c->mem_qp); free(c->mem_sol); free(c->mem_arg); free(c->mem_ws);
  fw_mem_free(&c->m_prep); fw_mem_free(&c->m_lin); fw_mem_free(&c->m_post);
  free(c->w_lin); free(c->dw); free(c->hs); free(c->gs); free(c->as); free(c->gaps);
  free(c->h_n); free(c->g_n); free(c->lbu); free(c->ubu);
  free(c->ric_P); free(c->ric_p); free(c->ric_K); free(c->ric_k);
  free(c->ric_Se); free(c->ric_Re); free(c->ric_re); free(c->mu); free(c->fix);
  free(c->nx); free(c->nu); free(c->nbx); free(c->nbu); free(c->ng); free(c->ns);
  free(c);
}

CASADI_SYMBOL_EXPORT void fw_rti_set_riccati_first(void *ptr, int on) {
  ((fw_ctx *)ptr)->riccati_first = on;
}

/* on (default): post evaluates the cost and the horizon's cross-track errors at the new
   iterate; off: only w_lin + dw (cost and e_t NaN, the finiteness check on w alone). */
CASADI_SYMBOL_EXPORT void fw_rti_set_diagnostics(void *ptr, int on) {
  ((fw_ctx *)ptr)->diagnostics = on;
}

/* Riccati recursion of the QP with the bank steps of the stages with fix[k] != 0 held at
   their lower (-1) or upper (+1) bound (dx_0 = 0 eliminated). Sets dw and, for the held
   stages, mu[k], the derivative of the QP cost with respect to the held step. Returns -1
   when a reduced input Hessian is not positive, else 0. */
static int fw_riccati_pass(fw_ctx *c, const int *fix, double *mu) {
  int n = c->n, k, i, j, l;
  double *P = c->ric_P, *p = c->ric_p, *K = c->ric_K, *kf = c->ric_k;
  double x[FW_NX], xn[FW_NX];
  memcpy(P + FW_NX * FW_NX * n, c->h_n, sizeof(double) * FW_NX * FW_NX);
  memcpy(p + FW_NX * n, c->g_n, sizeof(double) * FW_NX);
  for (k = n - 1; k >= 0; --k) {
    const double *h = c->hs + FW_NXU * FW_NXU * k, *A = c->as + FW_NX * FW_NXU * k;
    const double *B = A + FW_NX * FW_NX, *b = c->gaps + FW_NX * k, *g = c->gs + FW_NXU * k;
    const double *Pn = P + FW_NX * FW_NX * (k + 1), *pn = p + FW_NX * (k + 1);
    double PA[FW_NX * FW_NX], PB[FW_NX], v[FW_NX], *Se = c->ric_Se + FW_NX * k, Re, re;
    double ubar = fix[k] > 0 ? c->ubu[k] : c->lbu[k];
    for (j = 0; j < FW_NX; ++j)
      for (i = 0; i < FW_NX; ++i) {
        double acc = 0.0;
        for (l = 0; l < FW_NX; ++l) acc += Pn[i + FW_NX * l] * A[l + FW_NX * j];
        PA[i + FW_NX * j] = acc;
      }
    for (i = 0; i < FW_NX; ++i) {
      double acc = 0.0, acc2 = pn[i];
      for (l = 0; l < FW_NX; ++l) { acc += Pn[i + FW_NX * l] * B[l]; acc2 += Pn[i + FW_NX * l] * b[l]; }
      PB[i] = acc; v[i] = acc2;
    }
    Re = h[FW_NX + FW_NXU * FW_NX]; re = g[FW_NX];
    for (l = 0; l < FW_NX; ++l) { Re += B[l] * PB[l]; re += B[l] * v[l]; }
    if (!(Re > 1e-12)) return -1;
    c->ric_Re[k] = Re; c->ric_re[k] = re;
    for (j = 0; j < FW_NX; ++j) {
      double acc = h[FW_NX + FW_NXU * j];
      for (l = 0; l < FW_NX; ++l) acc += B[l] * PA[l + FW_NX * j];
      Se[j] = acc;
      K[FW_NX * k + j] = fix[k] ? 0.0 : -acc / Re;
    }
    kf[k] = fix[k] ? ubar : -re / Re;
    if (k > 0) {  /* cost-to-go at stage k; P_0, p_0 are not needed (dx_0 = 0) */
      double *Pk = P + FW_NX * FW_NX * k, *pk = p + FW_NX * k;
      for (j = 0; j < FW_NX; ++j)
        for (i = 0; i <= j; ++i) {
          double acc = h[i + FW_NXU * j];
          for (l = 0; l < FW_NX; ++l) acc += A[l + FW_NX * i] * PA[l + FW_NX * j];
          if (!fix[k]) acc -= Se[i] * Se[j] / Re;
          Pk[i + FW_NX * j] = acc; Pk[j + FW_NX * i] = acc;
        }
      for (i = 0; i < FW_NX; ++i) {
        double acc = g[i];
        for (l = 0; l < FW_NX; ++l) acc += A[l + FW_NX * i] * v[l];
        pk[i] = fix[k] ? acc + Se[i] * ubar : acc - Se[i] * re / Re;
      }
    }
  }
  for (i = 0; i < FW_NX; ++i) x[i] = 0.0;
  for (k = 0; k < n; ++k) {
    const double *A = c->as + FW_NX * FW_NXU * k, *B = A + FW_NX * FW_NX, *b = c->gaps + FW_NX * k;
    double u = kf[k];
    for (l = 0; l < FW_NX; ++l) u += K[FW_NX * k + l] * x[l];
    if (fix[k]) {
      double acc = c->ric_Re[k] * u + c->ric_re[k];
      for (l = 0; l < FW_NX; ++l) acc += c->ric_Se[FW_NX * k + l] * x[l];
      mu[k] = acc;
    }
    memcpy(c->dw + FW_NXU * k, x, sizeof(double) * FW_NX);
    c->dw[FW_NXU * k + FW_NX] = u;
    for (i = 0; i < FW_NX; ++i) {
      double acc = b[i] + B[i] * u;
      for (l = 0; l < FW_NX; ++l) acc += A[i + FW_NX * l] * x[l];
      xn[i] = acc;
    }
    memcpy(x, xn, sizeof(double) * FW_NX);
  }
  memcpy(c->dw + FW_NXU * n, x, sizeof(double) * FW_NX);
  return 0;
}

/* The bounded QP by an active-set iteration on Riccati passes, warm-started with the last
   call's set of held bank steps: free steps beyond a bound are held at it, held steps
   whose cost derivative points into the feasible side are released, until neither
   happens. The end point satisfies the QP's KKT conditions, so it is its unique
   minimiser. Returns the number of passes (> 0) on success, 0 when no KKT point was
   reached within FW_AS_MAX passes, -1 on a non-positive reduced Hessian. */
#define FW_AS_MAX 8
static int fw_active_set(fw_ctx *c) {
  int n = c->n, k, pass;
  for (pass = 1; pass <= FW_AS_MAX; ++pass) {
    int changed = 0;
    if (fw_riccati_pass(c, c->fix, c->mu)) return -1;
    for (k = 0; k < n; ++k) {
      double u = c->dw[FW_NXU * k + FW_NX];
      if (c->fix[k] == 0) {
        if (u > c->ubu[k]) { c->fix[k] = 1; changed = 1; }
        else if (u < c->lbu[k]) { c->fix[k] = -1; changed = 1; }
      } else if ((c->fix[k] > 0 && c->mu[k] > 0.0) || (c->fix[k] < 0 && c->mu[k] < 0.0)) {
        c->fix[k] = 0; changed = 1;
      }
    }
    if (!changed) return pass;
  }
  return 0;
}

static int fw_all_finite(const double *v, int len) {
  int i;
  for (i = 0; i < len; ++i) if (!isfinite(v[i])) return 0;
  return 1;
}

/* One RTI step. Outputs: w_out (nw), lam_out (N*NX, gap multipliers), cost (1), e_t (N+1),
   w_lin_out (nw, the conditioned guess), info (7: status, iterations, s prep+lin, s set-up,
   s QP solve, s post, QP path 0 Riccati / 1 HPIPM / -1 none). Returns the status (0/1 HPIPM
   ok/max-iter, >1 HPIPM failure, <0 see native.py). */
CASADI_SYMBOL_EXPORT int fw_rti_solve(void *ptr, const double *w_guess, const double *x_init,
                                      const double *P, double *w_out, double *lam_out,
                                      double *cost, double *e_t, double *w_lin_out, double *info) {
  fw_ctx *c = ptr;
  int n = c->n, k, i, j, status = 0, iters = 0;
  double t0 = fw_now(), t1, t2, t3, t4;
  double Q[FW_NX * FW_NX], S[FW_NX], R[1], zero[FW_NX] = {0};
  fw_mem *m = &c->m_prep;
  m->arg[0] = w_guess; m->arg[1] = x_init; m->arg[2] = P; m->res[0] = c->w_lin;
  if (fw_nmpc_prep(m->arg, m->res, m->iw, m->w, 0)) { status = -1; goto done_early; }
  m = &c->m_lin;
  m->arg[0] = c->w_lin; m->arg[1] = P;
  m->res[0] = c->hs; m->res[1] = c->gs; m->res[2] = c->as; m->res[3] = c->gaps;
  m->res[4] = c->h_n; m->res[5] = c->g_n; m->res[6] = c->lbu; m->res[7] = c->ubu;
  if (fw_nmpc_lin_stages(m->arg, m->res, m->iw, m->w, 0)) { status = -1; goto done_early; }
  if (!(fw_all_finite(c->hs, FW_NXU * FW_NXU * n) && fw_all_finite(c->gs, FW_NXU * n)
        && fw_all_finite(c->as, FW_NX * FW_NXU * n) && fw_all_finite(c->gaps, FW_NX * n)
        && fw_all_finite(c->h_n, FW_NX * FW_NX) && fw_all_finite(c->g_n, FW_NX))) {
    status = -2; goto done_early;
  }
  t1 = fw_now();
  memset(lam_out, 0, sizeof(double) * (size_t)(FW_NX * n));  /* not computed (as HPIPM's speed_abs) */
  if (c->riccati_first && (iters = fw_active_set(c)) > 0) {
    t2 = t1; t3 = fw_now(); info[6] = 0.0;
    goto post;
  }
  iters = 0;
  info[6] = 1.0;
  t1 = fw_now();
  for (k = 0; k < n; ++k) {
    const double *h = c->hs + FW_NXU * FW_NXU * k, *a = c->as + FW_NX * FW_NXU * k;
    for (j = 0; j < FW_NX; ++j) {
      for (i = 0; i < FW_NX; ++i) Q[i + FW_NX * j] = h[i + FW_NXU * j];
      S[j] = h[FW_NX + FW_NXU * j];  /* row u, column x_j */
    }
    R[0] = h[FW_NX + FW_NXU * FW_NX];
    d_ocp_qp_set_A(k, (double *)a, &c->qp);              /* first NX columns */
    d_ocp_qp_set_B(k, (double *)(a + FW_NX * FW_NX), &c->qp);  /* last column */
    d_ocp_qp_set_b(k, c->gaps + FW_NX * k, &c->qp);
    d_ocp_qp_set_Q(k, Q, &c->qp); d_ocp_qp_set_S(k, S, &c->qp); d_ocp_qp_set_R(k, R, &c->qp);
    d_ocp_qp_set_q(k, c->gs + FW_NXU * k, &c->qp);
    d_ocp_qp_set_r(k, c->gs + FW_NXU * k + FW_NX, &c->qp);
    d_ocp_qp_set_lbu(k, c->lbu + k, &c->qp); d_ocp_qp_set_ubu(k, c->ubu + k, &c->qp);
  }
  d_ocp_qp_set_Q(n, c->h_n, &c->qp); d_ocp_qp_set_q(n, c->g_n, &c->qp);
  d_ocp_qp_set_lbx(0, zero, &c->qp); d_ocp_qp_set_ubx(0, zero, &c->qp);
  t2 = fw_now();
  d_ocp_qp_ipm_solve(&c->qp, &c->sol, &c->arg, &c->ws);
  d_ocp_qp_ipm_get_status(&c->ws, &status);
  d_ocp_qp_ipm_get_iter(&c->ws, &iters);
  t3 = fw_now();
  for (k = 0; k <= n; ++k) {
    d_ocp_qp_sol_get_x(k, &c->sol, c->dw + FW_NXU * k);
    if (k < n) {
      d_ocp_qp_sol_get_u(k, &c->sol, c->dw + FW_NXU * k + FW_NX);
      double u = c->dw[FW_NXU * k + FW_NX], tol = 1e-7 * (1.0 + fabs(c->ubu[k] - c->lbu[k]));
      c->fix[k] = u >= c->ubu[k] - tol ? 1 : (u <= c->lbu[k] + tol ? -1 : 0);
    }
  }
post:
  if (c->diagnostics) {
    m = &c->m_post;
    m->arg[0] = c->w_lin; m->arg[1] = c->dw; m->arg[2] = P;
    m->res[0] = w_out; m->res[1] = cost; m->res[2] = e_t;
    if (fw_nmpc_post(m->arg, m->res, m->iw, m->w, 0)) status = -3;
    else if ((status == 0 || status == 1)
             && !(fw_all_finite(w_out, FW_NXU * n + FW_NX) && isfinite(cost[0]))) status = -4;
  } else {  /* the same sum as the generated post's, without its cost and e_t */
    for (i = 0; i < FW_NXU * n + FW_NX; ++i) w_out[i] = c->w_lin[i] + c->dw[i];
    cost[0] = NAN;
    for (k = 0; k <= n; ++k) e_t[k] = NAN;
    if ((status == 0 || status == 1) && !fw_all_finite(w_out, FW_NXU * n + FW_NX)) status = -4;
  }
  t4 = fw_now();
  memcpy(w_lin_out, c->w_lin, sizeof(double) * (size_t)(FW_NXU * n + FW_NX));
  info[0] = status; info[1] = iters; info[2] = t1 - t0; info[3] = t2 - t1; info[4] = t3 - t2;
  info[5] = t4 - t3;
  return status;
done_early:
  memcpy(w_lin_out, c->w_lin, sizeof(double) * (size_t)(FW_NXU * n + FW_NX));
  info[0] = status; info[1] = 0; info[2] = fw_now() - t0; info[3] = info[4] = info[5] = 0.0;
  info[6] = -1.0;
  return status;
}
"""


def build_flags() -> list[str]:
    """Compiler and linker flags for the shim: HPIPM/BLASFEO headers and libraries of casadi."""
    d = str(CASADI_DIR)
    return [f"-I{d}/include", f"-L{d}", "-lhpipm", "-lblasfeo", f"-Wl,-rpath,{d}"]


def available() -> bool:
    """True when the casadi package ships HPIPM's library and headers."""
    return ((CASADI_DIR / "libhpipm.so").is_file()
            and (CASADI_DIR / "include" / "hpipm_d_ocp_qp_ipm.h").is_file())


def _ptr(a: np.ndarray) -> ctypes.c_void_p:
    return ctypes.c_void_p(a.ctypes.data)


class NativeRti:
    """The compiled RTI step of one horizon, bound to preallocated arrays.

    Parameters
    ----------
    lib_path : shared library built from the generated functions and :data:`SHIM_SOURCE`
    horizon : N
    nw : length of the decision vector
    iter_max : HPIPM iteration limit
    w_guess, x_init, P : input arrays (filled by the caller before :meth:`__call__`)

    Attributes
    ----------
    w, lam, cost, e_t, w_lin, info : output arrays, overwritten by every call
    call_s : wall time of the last call as Python sees it (the C step plus the ``ctypes``
        hop), s
    """

    def __init__(self, lib_path: Path, horizon: int, nw: int, iter_max: int,
                 w_guess: np.ndarray, x_init: np.ndarray, P: np.ndarray) -> None:
        self._lib = ctypes.CDLL(str(lib_path))
        self._lib.fw_rti_create.restype = ctypes.c_void_p
        self._lib.fw_rti_create.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int]
        self._lib.fw_rti_free.argtypes = [ctypes.c_void_p]
        self._lib.fw_rti_free.restype = None
        self._lib.fw_rti_set_riccati_first.argtypes = [ctypes.c_void_p, ctypes.c_int]
        self._lib.fw_rti_set_riccati_first.restype = None
        self._lib.fw_rti_set_diagnostics.argtypes = [ctypes.c_void_p, ctypes.c_int]
        self._lib.fw_rti_set_diagnostics.restype = None
        solve = self._lib.fw_rti_solve
        solve.restype = ctypes.c_int
        solve.argtypes = [ctypes.c_void_p] * 10
        self._ctx = ctypes.c_void_p(self._lib.fw_rti_create(horizon, nw, iter_max))
        if not self._ctx.value:
            raise RuntimeError("fw_rti_create failed")
        nx = 6
        self.w = np.zeros(nw)
        self.lam = np.zeros(horizon * nx)
        self.cost = np.zeros(1)
        self.e_t = np.zeros(horizon + 1)
        self.w_lin = np.zeros(nw)
        self.info = np.zeros(N_INFO)
        self._keep = (w_guess, x_init, P)  # the arrays the pointers refer to
        args = [self._ctx] + [_ptr(a) for a in (w_guess, x_init, P, self.w, self.lam, self.cost,
                                               self.e_t, self.w_lin, self.info)]
        self._call = functools.partial(solve, *args)
        self.call_s = math.nan

    def set_riccati_first(self, on: bool) -> None:
        """Try the bound-free Riccati solve before HPIPM (default on; off: HPIPM always)."""
        self._lib.fw_rti_set_riccati_first(self._ctx, int(bool(on)))

    def set_diagnostics(self, on: bool) -> None:
        """Evaluate the cost and the horizon's cross-track errors at the new iterate (default
        on); off: ``cost`` and ``e_t`` are NaN and only the decision vector is checked finite."""
        self._lib.fw_rti_set_diagnostics(self._ctx, int(bool(on)))

    @property
    def qp_used(self) -> str:
        """QP path of the last call: ``"riccati"``, ``"hpipm"`` or ``"none"`` (failed before)."""
        return {0: "riccati", 1: "hpipm"}.get(int(self.info[6]), "none")

    def __call__(self) -> int:
        """Run one step on the bound inputs; returns the status (see ``fw_rti_solve``)."""
        t0 = time.perf_counter()
        code = self._call()
        self.call_s = time.perf_counter() - t0
        return code

    def __del__(self) -> None:
        lib, ctx = getattr(self, "_lib", None), getattr(self, "_ctx", None)
        if lib is not None and ctx is not None and ctx.value:
            lib.fw_rti_free(ctx)
            self._ctx = None

    @property
    def part_ms(self) -> dict[str, float]:
        """Wall time of the parts of the last call, ms: the C step's own parts (``clock_gettime``)
        and ``native_call``, the whole call as Python sees it (:attr:`call_s`)."""
        i = self.info
        return {"prep_lin": i[2] * 1e3, "qp_setup": i[3] * 1e3, "qp_solve": i[4] * 1e3,
                "post": i[5] * 1e3, "native_call": self.call_s * 1e3}


#: HPIPM's return statuses by name (both QP paths report them so).
HPIPM_STATUS: dict[int, str] = {0: "ok", 1: "qp_max_iter", 2: "qp_min_step", 3: "qp_nan"}
_STATUS_NAMES: dict[int, str] = {**HPIPM_STATUS, STATUS_LIN_FAILED: "linearisation_failed",
                                 STATUS_NAN_IN_QP: "nan_in_qp", STATUS_POST_FAILED: "post_failed",
                                 STATUS_NAN_IN_SOLUTION: "nan_in_solution"}


def status_text(code: int) -> str:
    """Name of a status of ``fw_rti_solve`` (HPIPM's, or one of the ``STATUS_*`` failures)."""
    return _STATUS_NAMES.get(int(code), f"qp_status_{int(code)}")


def is_finite_result(w: np.ndarray, cost: np.ndarray) -> bool:
    """True when the step's decision vector and cost are finite."""
    return bool(np.all(np.isfinite(w))) and math.isfinite(float(cost[0]))

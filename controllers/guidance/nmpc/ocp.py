"""Optimal control problem of the lateral NMPC: multiple shooting, RK4, least squares.

Decision vector (the order HPIPM needs)::

    w = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N]

Shooting gaps ``g_k = F(x_k, u_k) - x_{k+1}`` (``F``: ``substeps`` RK4 steps over
``dt_s``, control held over the interval). The cost is the ACADO-style least squares::

    J = sum_k  y_k' W y_k + w_pc,k (mu_r,k - mu_r_ref,k)^2   +   y_N' W_N y_N

with ``y_k = [e_t, e_chi, mu, q_mu, mu_r]`` and ``y_N = [e_t, e_chi, mu, q_mu]``
(:mod:`~controllers.guidance.nmpc.model`; in excess wind its ``e_t`` and ``e_chi`` terms
take their excess-wind form, while the cross-track error the functions report is ``e_t``
itself). The plan-change weight decays along the horizon,
``w_pc,k = plan_change (k/N - 1)^2`` (paper: 100 at the first node, 0 at the last), and
``mu_r_ref`` is the previous plan, time-aligned by :func:`align_plan`. Hard bounds
``|mu_r,k| <= u_max``.

Weights, the reference plan and ``u_max`` are parameters, so one (compiled) solver serves
every weighting. OCP parameter vector ``P``::

    [p_model (NP), W (NY), W_N (NY_N), mu_r_ref (N), w_pc (N), u_max]
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from controllers.guidance.nmpc.model import NP, NU, NX, NY, NY_N, LateralModel, export_lateral_model
from harness.scenario import NmpcWeights


def rk4_step(f: ca.Function, x: ca.SX, u: ca.SX, p: ca.SX, dt_s: float, substeps: int) -> ca.SX:
    """``substeps`` classical RK4 steps of ``x_dot = f(x, u, p)`` over ``dt_s`` (u held)."""
    h = dt_s / substeps
    for _ in range(substeps):
        k1 = f(x, u, p)
        k2 = f(x + 0.5 * h * k1, u, p)
        k3 = f(x + 0.5 * h * k2, u, p)
        k4 = f(x + h * k3, u, p)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def plan_change_weights(horizon: int, weight: float, enabled: bool) -> np.ndarray:
    """``weight * (k/N - 1)^2`` for k = 0..N-1 (zeros when ``enabled`` is False)."""
    if not enabled:
        return np.zeros(horizon)
    k = np.arange(horizon)
    return weight * (k / horizon - 1.0) ** 2


@lru_cache(maxsize=64)
def alignment_weights(rows: int, shift_nodes: float,
                      extrapolate: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices ``lo, hi`` and weights ``frac`` of :func:`align_plan` (cached, read-only).

    Row ``i`` of an aligned plan is ``(1 - frac_i) v[lo_i] + frac_i v[hi_i]``.
    """
    s = max(float(shift_nodes), 0.0)
    pos = np.arange(rows) + s
    last = rows - 1
    lo = np.minimum(np.floor(pos).astype(int), last)
    hi = np.minimum(lo + 1, last)
    frac = pos - lo
    if extrapolate and rows >= 2:
        past = lo >= last  # at or past the last row: extrapolate from the last two rows
        lo = np.where(past, last - 1, lo)
        hi = np.where(past, last, hi)
        frac = np.where(past, pos - (last - 1), frac)
    else:
        frac = np.where(lo == last, 0.0, frac)
    for a in (lo, hi, frac):
        a.setflags(write=False)
    return lo, hi, frac


def align_plan(values: np.ndarray, shift_nodes: float, extrapolate: bool = False) -> np.ndarray:
    """Time-align a previous plan to a solve ``shift_nodes`` intervals later.

    Row ``i`` of the result is the previous plan at fractional node ``i + shift_nodes``,
    by linear interpolation between rows. For a piecewise-constant control sequence this
    is exactly its time average over the new interval ``i``, i.e. what the previous plan
    would have applied there. Past the last row the plan is held (``extrapolate=False``,
    for controls) or linearly extrapolated from the last two rows (``extrapolate=True``,
    for states).

    Parameters
    ----------
    values : (K, ...) previous plan, one row per node
    shift_nodes : time since the previous solve divided by the node spacing (< 0 -> 0)
    extrapolate : extrapolate the tail instead of holding the last row
    """
    values = np.asarray(values, dtype=float)
    lo, hi, frac = alignment_weights(values.shape[0], float(shift_nodes), bool(extrapolate))
    if values.ndim > 1:
        frac = frac.reshape((-1,) + (1,) * (values.ndim - 1))
    return values[lo] + frac * (values[hi] - values[lo])


@lru_cache(maxsize=64)
def decision_alignment_weights(horizon: int, shift_nodes: float) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices and weights that time-align a whole decision vector.

    :func:`align_plan` of the states (``extrapolate=True``) and of the controls (held)
    at once, in the layout of :class:`LateralOcp`: element ``i`` of the aligned vector is
    ``w[lo_i] + frac_i (w[hi_i] - w[lo_i])``, so each state and control equals its
    :func:`align_plan` value bit for bit.

    Returns
    -------
    (lo_hi, frac) : indices (2, nw), rows ``lo`` and ``hi``, and weights (nw,) (cached, read-only)
    """
    stride = NX + NU
    lo_x, hi_x, f_x = alignment_weights(horizon + 1, shift_nodes, True)
    lo_u, hi_u, f_u = alignment_weights(horizon, shift_nodes, False)
    nw = (horizon + 1) * NX + horizon * NU
    lo_hi, frac = np.empty((2, nw), dtype=np.intp), np.empty(nw)
    states = (np.arange(horizon + 1)[:, None] * stride + np.arange(NX)).reshape(-1)  # x_k[j]
    controls = np.arange(horizon) * stride + NX                                        # u_k
    cols = np.tile(np.arange(NX), horizon + 1)
    for row, (i_x, i_u) in enumerate(((lo_x, lo_u), (hi_x, hi_u))):
        lo_hi[row, states] = np.repeat(i_x, NX) * stride + cols
        lo_hi[row, controls] = i_u * stride + NX
    frac[states] = np.repeat(f_x, NX)
    frac[controls] = f_u
    for a in (lo_hi, frac):
        a.setflags(write=False)
    return lo_hi, frac


class PlanAligner:
    """:func:`align_plan` of a whole decision vector (states extrapolated, controls held), in place.

    The per-call form of the controller's time alignment: the same values as
    :func:`align_plan` on the states and controls in four NumPy operations on the whole
    vector (one gather of both rows by fancy indexing: ``np.take(..., out=)`` is several
    times slower at this size).

    Parameters
    ----------
    horizon : N
    """

    def __init__(self, horizon: int) -> None:
        self.horizon = int(horizon)

    def __call__(self, w_prev: np.ndarray, shift_nodes: float, out: np.ndarray) -> np.ndarray:
        """Write the previous decision vector ``w_prev`` aligned by ``shift_nodes`` into ``out``."""
        lo_hi, frac = decision_alignment_weights(self.horizon, shift_nodes)
        a, d = w_prev[lo_hi]  # fresh (2, nw): rows lo and hi
        np.subtract(d, a, out=d)
        np.multiply(frac, d, out=d)
        return np.add(a, d, out=out)


@dataclass(frozen=True)
class OcpParamLayout:
    """Offsets into the OCP parameter vector ``P`` (see the module docstring)."""

    horizon: int

    @property
    def model(self) -> slice:
        return slice(0, NP)

    @property
    def w_stage(self) -> slice:
        return slice(NP, NP + NY)

    @property
    def w_terminal(self) -> slice:
        return slice(NP + NY, NP + NY + NY_N)

    @property
    def u_ref(self) -> slice:
        o = NP + NY + NY_N
        return slice(o, o + self.horizon)

    @property
    def w_plan_change(self) -> slice:
        o = NP + NY + NY_N + self.horizon
        return slice(o, o + self.horizon)

    @property
    def u_max(self) -> int:
        return NP + NY + NY_N + 2 * self.horizon

    @property
    def size(self) -> int:
        return self.u_max + 1


class LateralOcp:
    """The discretised OCP as CasADi SX expressions and functions.

    Parameters
    ----------
    horizon : N, number of shooting intervals
    dt_s : interval length, s
    substeps : RK4 steps per interval
    model : symbolic model (default: :func:`export_lateral_model`)

    Attributes
    ----------
    w, P : SX decision vector (nw,) and parameter vector (np,)
    residual : SX least-squares residual ``r`` with ``J = r' r``
    gaps : SX shooting gaps (N * NX,), ``F(x_k, u_k) - x_{k+1}``
    ix, iu : index arrays of the states (N+1, NX) and controls (N,) in ``w``
    f_step : Function ``(x, u, p_model) -> x_next`` (one interval)
    f_gap : Function ``(x, u, x_next, p_model) -> F(x, u) - x_next``
    f_stage_residual : Function ``(x, u, p_model, w_stage, u_ref, w_pc) -> (r_k, e_t)``
    f_terminal_residual : Function ``(x, p_model, w_terminal) -> (r_N, e_t)``
    f_cost : Function ``(w, P) -> J``
    f_e_t : Function ``(w, P) -> e_t`` (N+1,) along the horizon
    """

    def __init__(self, horizon: int = 40, dt_s: float = 0.1, substeps: int = 1,
                 model: LateralModel | None = None) -> None:
        if horizon < 1 or dt_s <= 0 or substeps < 1:
            raise ValueError("horizon >= 1, dt_s > 0 and substeps >= 1 are required")
        self.horizon = int(horizon)
        self.dt_s = float(dt_s)
        self.substeps = int(substeps)
        self.model = model if model is not None else export_lateral_model()
        self.layout = OcpParamLayout(self.horizon)
        n = self.horizon
        self.nx, self.nu = NX, NU
        self.nw = (n + 1) * NX + n * NU
        self.ng = n * NX
        stride = NX + NU
        self.ix = np.array([[k * stride + j for j in range(NX)] for k in range(n + 1)])
        self.iu = np.array([k * stride + NX for k in range(n)])

        m = self.model
        # ---- stage-level functions (mapped over the horizon by the RTI solver)
        xs, us, xn = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("x_next", NX)
        ps = ca.SX.sym("p", NP)
        w_st, w_te = ca.SX.sym("w_stage", NY), ca.SX.sym("w_terminal", NY_N)
        u_ref_k, w_pc_k = ca.SX.sym("u_ref"), ca.SX.sym("w_pc")
        self.f_step = ca.Function("fw_lateral_step", [xs, us, ps],
                                  [rk4_step(m.f_dyn, xs, us, ps, self.dt_s, self.substeps)],
                                  ["x", "u", "p"], ["x_next"])
        y_k = m.f_out(xs, us, ps)
        r_k = ca.vertcat(ca.sqrt(w_st) * y_k, ca.sqrt(w_pc_k) * (us - u_ref_k))
        self.f_stage_residual = ca.Function(
            "fw_ocp_stage_r", [xs, us, ps, w_st, u_ref_k, w_pc_k], [r_k, m.f_e_t(xs, ps)],
            ["x", "u", "p", "w_stage", "u_ref", "w_pc"], ["r", "e_t"])
        y_n = m.f_out_e(xs, ps)
        self.f_terminal_residual = ca.Function(
            "fw_ocp_terminal_r", [xs, ps, w_te], [ca.sqrt(w_te) * y_n, m.f_e_t(xs, ps)],
            ["x", "p", "w_terminal"], ["r", "e_t"])
        self.f_gap = ca.Function("fw_ocp_gap", [xs, us, xn, ps], [self.f_step(xs, us, ps) - xn],
                                 ["x", "u", "x_next", "p"], ["gap"])

        # ---- the whole horizon, expanded (IPOPT reference, cost and outputs)
        w = ca.SX.sym("w", self.nw)
        P = ca.SX.sym("P", self.layout.size)
        lay = self.layout
        p_model = P[lay.model]
        res, gaps, e_t = [], [], []
        for k in range(n):
            xk, uk, xk1 = self.x_at(w, k), w[self.iu[k]], self.x_at(w, k + 1)
            r, et = self.f_stage_residual(xk, uk, p_model, P[lay.w_stage], P[lay.u_ref][k],
                                          P[lay.w_plan_change][k])
            res.append(r)
            e_t.append(et)
            gaps.append(self.f_gap(xk, uk, xk1, p_model))
        r, et = self.f_terminal_residual(self.x_at(w, n), p_model, P[lay.w_terminal])
        res.append(r)
        e_t.append(et)
        self.w, self.P = w, P
        self.residual = ca.vertcat(*res)
        self.gaps = ca.vertcat(*gaps)
        self.cost = ca.sumsqr(self.residual)
        self.f_cost = ca.Function("fw_ocp_cost", [w, P], [self.cost], ["w", "P"], ["J"])
        self.f_e_t = ca.Function("fw_ocp_e_t", [w, P], [ca.vertcat(*e_t)], ["w", "P"], ["e_t"])
        self._f_rollout: ca.Function | None = None

    def x_at(self, w: ca.SX | ca.MX, k: int) -> ca.SX | ca.MX:
        """State of node ``k`` in a (symbolic) decision vector."""
        o = int(self.ix[k, 0])
        return w[o:o + NX]

    # ------------------------------------------------------------------ numeric helpers
    def pack_params(self, p_model: np.ndarray, weights: NmpcWeights, u_ref: np.ndarray,
                    w_plan_change: np.ndarray, u_max_rad: float, out: np.ndarray | None = None,
                    ) -> np.ndarray:
        """Assemble the OCP parameter vector ``P`` (into ``out`` when given)."""
        lay = self.layout
        P = np.empty(lay.size) if out is None else out
        P[lay.model] = p_model
        P[lay.w_stage] = (weights.e_t, weights.e_chi, weights.mu, weights.q_mu, weights.mu_r)
        P[lay.w_terminal] = (weights.e_t_terminal, weights.e_chi_terminal, weights.mu_terminal,
                             weights.q_mu_terminal)
        P[lay.u_ref] = u_ref
        P[lay.w_plan_change] = w_plan_change
        P[lay.u_max] = u_max_rad
        return P

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States (N+1, NX) and controls (N,) of a decision vector."""
        w = np.asarray(w)
        return w[self.ix], w[self.iu]

    def join(self, x_traj: np.ndarray, u_traj: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Decision vector from states (N+1, NX) and controls (N,)."""
        w = np.empty(self.nw) if out is None else out
        w[self.ix] = x_traj
        w[self.iu] = np.asarray(u_traj).reshape(-1)
        return w

    def rollout(self, x0: np.ndarray, u_traj: np.ndarray, p_model: np.ndarray) -> np.ndarray:
        """States (N+1, NX) from ``x0`` under ``u_traj`` (N,) with the discrete model."""
        if self._f_rollout is None:
            self._f_rollout = self.f_step.mapaccum("fw_lateral_rollout", self.horizon)
        xs = np.empty((self.horizon + 1, NX))
        xs[0] = x0
        xs[1:] = np.asarray(self._f_rollout(x0, np.reshape(u_traj, (1, -1)), p_model)).T
        return xs


@lru_cache(maxsize=8)
def shared_ocp(horizon: int = 40, dt_s: float = 0.1, substeps: int = 1) -> LateralOcp:
    """The :class:`LateralOcp` of these settings (default model), built once per process.

    Building one takes tens of milliseconds of CasADi graph work, a sizeable share of a short
    run; a comparison, a campaign worker or a benchmark flies many runs with the same OCP.
    The OCP holds symbolic expressions, functions of them and index arrays, none changed
    after construction (:meth:`LateralOcp.rollout` adds its mapped function once), so runs
    can share it; each builds its own solver, whose arrays and QP workspace are per run.
    """
    return LateralOcp(horizon, dt_s, substeps)

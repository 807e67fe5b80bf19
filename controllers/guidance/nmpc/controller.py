"""The lateral NMPC as a guidance law (Stastny et al. 2017), plus a kinematic closed loop.

Each call of :meth:`NmpcGuidance.step`:

1. builds ``x0 = [n, e, mu, xi, q_mu, x_sw = 0]`` from the state and the model
   parameters from airspeed, wind and the tracker's active/next segments;
2. time-aligns the previous plan to this call (:func:`~controllers.guidance.nmpc.ocp.align_plan`
   with ``shift = (t - t_prev) / dt_s``, 0.5 nodes at 20 Hz with 0.1 s nodes; done on the
   whole decision vector at once by :class:`~controllers.guidance.nmpc.ocp.PlanAligner`, into
   the solver's own input arrays, with the same values). The aligned
   controls are both the plan-change reference ``mu_r_ref`` and, with the aligned states,
   the warm start. The original ACADO loop compared node ``i`` with node ``i + 1`` of the
   previous plan (a full node, 0.1 s, although only 0.05 s had passed) and warm-started
   without shifting; here the reference is what the previous plan would apply over the
   same time interval;
3. runs one solver call (RTI by default) and applies ``u[0]``, the control of the
   interval that starts now. The original applied ``u[1]`` together with a 10 ms old
   state; the harness holds the plant while guidance computes, so there is no computation
   delay to compensate and ``u[0]`` is the consistent choice;
4. on any failure (non-finite input, solver failure, NaN) applies the time-aligned
   previous plan instead (``failed=True``), keeps it as the plan, and re-initialises the
   guess by a rollout on the next call. The output is always finite and within the bank
   limit.

Offset-free prediction (``offset_free: true``, the default). The paper's model predicts
the ground velocity ``V [cos xi, sin xi] + w`` with the wind ``w`` it is told. When that
wind is wrong by a constant, the predicted ground track is wrong by the same constant and
the cross-track error settles where its cost balances the model error: a steady offset.
The controller therefore estimates an input disturbance from what it measures at every
call, ``r = v_g - (V [cos xi, sin xi] + w)`` (measured minus modelled ground velocity,
NE, m/s), low-passes it with time constant ``disturbance_tau_s`` into ``d``, and predicts
with ``w + d``. With the true wind ``d`` stays near zero; with a wrong one it converges to
the error (the classic offset-free MPC construction with a constant-disturbance model), so
the prediction matches the measured motion and the steady offset vanishes. ``d`` also
absorbs what the model leaves out at the current state (sideslip, an airspeed-scale
error). It is reported as ``extras["disturbance_ne_mps"]``. The airspeed in ``r`` and in the
model is the measurement low-passed over ``airspeed_tau_s`` (its sensor noise made the bank
reference busy), which lets ``disturbance_tau_s`` be short (0.025 s: each 20 Hz call moves
``d`` two thirds of the way to ``r``). The prediction then starts from nearly the measured
ground velocity: after a wind change it follows the ground track before the wind estimate
does, and a jump of the wind estimate (a re-initialisation) reaches the prediction only as
``(1 - gain)`` of the jump for about one call, where a longer time constant let it in for
several (with 0.1 s, two thirds of a 13.8 m/s re-initialisation 1.3 s after an 8 m/s wind
reversal, and a saturated bank reference). On an
arc, integral action (``xtrack_integral_tau_s``) moves the circle the model tracks by the
integral of the cross-track error, so what the model gets wrong in a steady turn leaves no
standing error (``docs/guidance.md``, NMPC).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from math import isfinite

import numpy as np

from controllers.guidance.base import Guidance, GuidanceInput, GuidanceOutput
from controllers.guidance.nmpc.model import IP_SEG_CUR, IP_V, IP_WE, IP_WN, NP, NX, model_params, update_model_params
from controllers.guidance.nmpc.ocp import PlanAligner, align_plan, plan_change_weights, shared_ocp
from controllers.guidance.nmpc.solver import SolveResult, make_solver
from harness.mission.geometry import Arc, Segment
from harness.plant.kinematic import KinematicPlant
from harness.scenario import NmpcSettings, RollModel, Scenario

log = logging.getLogger(__name__)


XTRACK_INTEGRAL_GATE_M: float = 2.0
"""Cross-track error (m) within which the arc's cross-track integral integrates, and its bound."""


class NmpcGuidance(Guidance):
    """Lateral NMPC guidance: bank reference from the real-time-iteration NMPC.

    Parameters
    ----------
    bank_limit_rad : hard bound on ``mu_r``, rad
    settings : NMPC settings (horizon, dt, weights, solver, codegen, ...)
    roll_model : closed-loop roll model the NMPC predicts with

    Notes
    -----
    ``GuidanceOutput.solve_ms`` is the wall time of the whole :meth:`step`;
    ``extras`` holds ``solver_ms`` (solver call only), ``qp_iterations``,
    ``predicted_e_t`` (N+1,), ``plan_bank_ref_rad`` (N,) and ``disturbance_ne_mps`` (2,);
    after :meth:`set_diagnostics` ``(False)`` (the run loop's setting: it reads none of
    them) only the first two, and ``cost`` is NaN on the native path.
    """

    name = "nmpc"

    @property
    def implementation(self) -> str:
        """The solver's path (:attr:`RtiSolver.implementation
        <controllers.guidance.nmpc.solver.RtiSolver.implementation>`): the compiled native step
        and the interpreted ``conic`` path agree to HPIPM's tolerance, not bit for bit."""
        return f"nmpc {self.solver.implementation}"

    def __init__(self, bank_limit_rad: float, settings: NmpcSettings | None = None,
                 roll_model: RollModel | None = None) -> None:
        super().__init__(bank_limit_rad)
        self.settings = settings if settings is not None else NmpcSettings()
        self.roll_model = roll_model if roll_model is not None else RollModel()
        s = self.settings
        self.ocp = shared_ocp(s.horizon, s.dt_s, s.integrator_substeps)
        self.solver = make_solver(self.ocp, s.solver, codegen=s.codegen)
        n, nw = self.ocp.horizon, self.ocp.nw
        # the solver's own input arrays, filled in place every call (no copies into the solver)
        self._w_guess, self._x0, self._P = self.solver.w_guess, self.solver.x_init, self.solver.P
        self.ocp.pack_params(np.zeros(NP), s.weights.scaled_tracking(s.tracking_weight_scale), np.zeros(n),
                             plan_change_weights(n, s.weights.plan_change, s.deviation_penalty),
                             self.bank_limit_rad, out=self._P)
        self._p_model = self._P[self.ocp.layout.model]  # view: filled in place
        self._u_ref = self._P[self.ocp.layout.u_ref]    # view
        self._x0[:] = 0.0                               # x_sw = 0 stays
        # the plan in the decision-vector layout, padded to N+1 rows [x_k, u_k] (u_N unused):
        # states, controls and the predicted positions are views of it
        self._plan = np.zeros((n + 1) * (NX + self.ocp.nu))
        rows = self._plan.reshape(n + 1, NX + self.ocp.nu)
        self._w_plan = self._plan[:nw]
        self._X, self._U, self._ne = rows[:, :NX], rows[:n, NX], rows[:, :2]
        self._lam = np.zeros((n, NX))
        self._align = PlanAligner(n)
        self._t_plan = math.nan
        self._needs_init = True
        self._segments: tuple[Segment | None, Segment | None] | None = None
        self._p_fixed_finite = False     # the model parameters other than airspeed and wind
        self._dist_n = self._dist_e = 0.0  # ground-velocity disturbance estimate d, NE, m/s
        self._airspeed = math.nan  # low-passed airspeed the model predicts with, m/s
        self._roll_bias = 0.0      # roll model input disturbance estimate delta, rad
        self._roll_lp_y = 0.0      # low-passes of the roll residual and of the bank rate
        self._roll_lp_q = math.nan
        self._bank_ref_out = math.nan  # the bank reference returned by the last call, rad
        self._xt_int_m = 0.0       # cross-track integral on the active arc, m
        self._xt_int_seg: Arc | None = None

    def set_diagnostics(self, on: bool) -> None:
        """Compute ``cost`` and the array ``extras`` (default on). Off (the run loop's
        setting), ``extras`` holds ``solver_ms`` and ``qp_iterations`` only and the compiled
        native step leaves the cost NaN, about a sixth cheaper (:attr:`RtiSolver.diagnostics
        <controllers.guidance.nmpc.solver.RtiSolver.diagnostics>`). The plan, and so the
        bank reference, is the same bit for bit, except where the cost overflows with the
        plan finite (``docs/guidance.md``, Diagnostics)."""
        super().set_diagnostics(on)
        self.solver.diagnostics = on

    @classmethod
    def from_scenario(cls, scn: Scenario) -> NmpcGuidance:
        """Build from ``scn.guidance.nmpc``, the bank limit and the resolved roll model."""
        return cls(scn.guidance.bank_limit_rad, scn.guidance.nmpc, scn.resolved_roll_model())

    @property
    def plan_change_reference_rad(self) -> np.ndarray:
        """The time-aligned previous plan used as ``mu_r_ref`` at the last call (N,), rad."""
        return self._u_ref.copy()

    @property
    def plan_rad(self) -> np.ndarray:
        """The current plan ``mu_r`` (N,), rad."""
        return self._U.copy()

    # ------------------------------------------------------------------ helpers
    def _fill_x0(self, inp: GuidanceInput) -> bool:
        st = inp.state
        n, e, mu, xi, q_mu = st.north_m, st.east_m, st.bank_rad, st.heading_air_rad, st.bank_rate_rps
        self._x0[:5] = (n, e, mu, xi, q_mu)
        return isfinite(n) and isfinite(e) and isfinite(mu) and isfinite(xi) and isfinite(q_mu)

    def _prediction_airspeed(self, st) -> float:
        """The airspeed the model predicts with, m/s: the low-passed measurement when offset-free
        (:meth:`step`), the measurement itself in the paper's formulation."""
        if self.settings.offset_free and isfinite(self._airspeed):
            return self._airspeed
        return float(st.airspeed_mps)

    def _update_disturbance(self, inp: GuidanceInput, gain: float) -> None:
        """Move the disturbance ``d`` by ``gain`` (0..1) toward measured minus modelled ground velocity."""
        st = inp.state
        v = max(self._prediction_airspeed(st), 1.0)
        xi, wind = st.heading_air_rad, inp.wind_ned_mps
        r_n = st.vn_mps - (v * math.cos(xi) + float(wind[0]))
        r_e = st.ve_mps - (v * math.sin(xi) + float(wind[1]))
        if not (isfinite(r_n) and isfinite(r_e)):
            return
        self._dist_n += float(gain * (r_n - self._dist_n))
        self._dist_e += float(gain * (r_e - self._dist_e))

    def _update_roll_bias(self, inp: GuidanceInput, dt_s: float) -> None:
        """Update the roll model's input disturbance ``delta`` over ``dt_s`` since the last call.

        The model is ``mu_ddot = b0 (mu_r + delta) - a1 mu_dot - a0 mu``, so
        ``delta = (mu_ddot + a1 mu_dot + a0 mu) / b0 - mu_r``. Its first-order low-pass
        (time constant ``roll_bias_tau_s``) needs no differentiated bank rate: the low-pass of
        ``mu_ddot`` is ``(mu_dot - LP(mu_dot)) / T``. So ``delta = LP(y) + (q - LP(q)) / (b0 T)``
        with ``y = (a1 q + a0 mu) / b0 - mu_r`` and ``mu_r`` the reference this law returned at
        the last call (held since). In steady state ``delta`` is what the aircraft's closed
        roll loop does differently from the identified model (its DC gain, a bank offset),
        so the prediction holds the bank the aircraft really holds.
        """
        st, rm, tau = inp.state, self.roll_model, self.settings.roll_bias_tau_s
        mu, q, mu_r = float(st.bank_rad), float(st.bank_rate_rps), self._bank_ref_out
        y = (rm.a1 * q + rm.a0 * mu) / rm.b0 - mu_r
        if not (isfinite(y) and dt_s > 0.0):
            return
        gain = dt_s / (tau + dt_s)
        self._roll_lp_y += gain * (y - self._roll_lp_y)
        self._roll_lp_q += gain * (q - self._roll_lp_q)
        bias = self._roll_lp_y + (q - self._roll_lp_q) / (rm.b0 * tau)
        limit = self.bank_limit_rad
        self._roll_bias = min(max(bias, -limit), limit)

    def _update_xtrack_integral(self, inp: GuidanceInput, dt_s: float) -> None:
        """Integrate the cross-track error on the active arc (m per ``xtrack_integral_tau_s``).

        Whatever the model gets wrong in a steady turn (the roll loop's DC gain, the bank
        weights' price on the bank a circle needs, the turn rate of a real aircraft at that
        bank) leaves a steady cross-track error that the prediction cannot see. The integral
        ``I = (1/T) int e_t dt`` moves the circle the model tracks by ``I`` (radius
        ``R + dir I``: outward when the aircraft sits inside) until the error the aircraft
        flies is zero, the classic integral action of offset-free tracking. It integrates
        only within :data:`XTRACK_INTEGRAL_GATE_M` of the arc (not while capturing it), is
        held within that bound, and starts from zero on every new segment (lines have no
        turn to get wrong).
        """
        seg, st = inp.active, inp.state
        if not isinstance(seg, Arc):
            self._xt_int_m, self._xt_int_seg = 0.0, None
            return
        if seg is not self._xt_int_seg:
            self._xt_int_m, self._xt_int_seg = 0.0, seg
        e_t = seg.xtrack_m(float(st.north_m), float(st.east_m))
        if isfinite(e_t) and abs(e_t) < XTRACK_INTEGRAL_GATE_M and dt_s > 0.0:
            bound = XTRACK_INTEGRAL_GATE_M
            self._xt_int_m = min(max(self._xt_int_m + dt_s / self.settings.xtrack_integral_tau_s * e_t,
                                     -bound), bound)

    def _fill_model_params(self, inp: GuidanceInput) -> bool:
        if inp.active is None:
            return False
        s, p = self.settings, self._p_model
        w_n, w_e = float(inp.wind_ned_mps[0]), float(inp.wind_ned_mps[1])
        if s.offset_free:
            w_n += self._dist_n
            w_e += self._dist_e
        st = inp.state
        spacing_m = max(st.groundspeed_mps, st.airspeed_mps) * s.dt_s
        v = self._prediction_airspeed(st)
        reach_m = s.horizon * s.dt_s * (v + math.hypot(w_n, w_e))
        end_seen, switch_m = active_switch_view(inp, reach_m, s.switch_distance_m, spacing_m)
        segs = (inp.active, resolvable_next_segment(inp, spacing_m), end_seen, switch_m)
        if segs != self._segments:
            rm = self.roll_model
            model_params(v, np.array((w_n, w_e)), rm.b0, rm.a1, rm.a0,
                         s.course_field_gain, switch_m, segs[0], segs[1],
                         out=p, excess_wind_bound_m=s.excess_wind_bound_m if s.excess_wind else 0.0,
                         active_endless=not end_seen,
                         roll_bias_rad=self._roll_bias)
            self._segments = segs
            fixed = np.ones(p.size, dtype=bool)
            fixed[[IP_V, IP_WN, IP_WE]] = False
            self._p_fixed_finite = bool(np.all(np.isfinite(p[fixed])))
        else:  # only airspeed and wind change between calls
            update_model_params(p, v, (w_n, w_e), self._roll_bias)
        if self._xt_int_seg is not None and inp.active is self._xt_int_seg:  # the arc as the prediction tracks it
            arc = self._xt_int_seg
            p[IP_SEG_CUR + 3] = arc.radius_m + arc.direction * self._xt_int_m
        return self._p_fixed_finite and isfinite(p[IP_V]) and isfinite(p[IP_WN]) and isfinite(p[IP_WE])

    def model_parameters(self, inp: GuidanceInput) -> np.ndarray | None:
        """The model parameter vector (``NP``,) this law would predict with at ``inp``
        (airspeed, wind plus disturbance, roll model, and the path as the prediction sees
        it: the active and next segments and the switch between them), or None when the
        input gives no usable path. A copy; the controller's own state moves as in a step."""
        return self._p_model.copy() if self._fill_model_params(inp) else None

    def _initial_plan(self, u_traj: np.ndarray) -> None:
        """Plan and guess from a rollout of ``u_traj`` from the current ``x0``."""
        u = np.clip(np.nan_to_num(u_traj), -self.bank_limit_rad, self.bank_limit_rad)
        self._U[:] = u
        self._X[:] = self.ocp.rollout(self._x0, u, self._p_model)
        self._lam[:] = 0.0

    def reset(self, inp: GuidanceInput) -> None:
        """Initialise the horizon with a wings-level rollout (``mu_r = 0``) from ``inp``."""
        self._segments = None
        self._t_plan = inp.t_s
        self._dist_n = self._dist_e = 0.0
        self._airspeed = float(inp.state.airspeed_mps)
        self._roll_bias = self._roll_lp_y = 0.0
        self._roll_lp_q = float(inp.state.bank_rate_rps)
        self._xt_int_m, self._xt_int_seg = 0.0, None
        self._bank_ref_out = float(inp.state.bank_rad)  # what the aircraft held before guidance
        if self.settings.offset_free:  # start from the first measurement
            self._update_disturbance(inp, 1.0)
        if self._fill_x0(inp) and self._fill_model_params(inp):
            self._initial_plan(np.zeros(self.ocp.horizon))
            self._needs_init = False
        else:
            self._plan[:] = 0.0
            self._needs_init = True

    # ------------------------------------------------------------------ step
    def step(self, inp: GuidanceInput) -> GuidanceOutput:
        """One NMPC call (module docstring); ``bank_ref_rad = u[0]`` of the new plan."""
        t_start = time.perf_counter()
        if math.isnan(self._t_plan):
            self.reset(inp)
        node_s = self.ocp.dt_s
        shift = max(inp.t_s - self._t_plan, 0.0) / node_s
        if not isfinite(shift):
            shift = 0.0
        s = self.settings
        if s.offset_free:  # first-order low-passes over the time since the last call
            dt_s = shift * node_s
            v_meas = float(inp.state.airspeed_mps)
            if isfinite(v_meas):
                v_gain = dt_s / (s.airspeed_tau_s + dt_s) if s.airspeed_tau_s > 0.0 else 1.0
                self._airspeed += v_gain * (v_meas - self._airspeed)
            self._update_disturbance(inp, dt_s / (s.disturbance_tau_s + dt_s))
            if s.roll_bias_tau_s > 0.0:
                self._update_roll_bias(inp, dt_s)
            if s.xtrack_integral_tau_s > 0.0:
                self._update_xtrack_integral(inp, dt_s)
        # previous plan, time-aligned to now: warm start (states extrapolated, controls
        # held) and, its controls, the plan-change reference
        w_guess, u_ref = self._w_guess, self._u_ref
        self._align(self._w_plan, float(shift), w_guess)
        u_ref[:] = w_guess[self.ocp.iu]
        inputs_ok = self._fill_x0(inp) and self._fill_model_params(inp)
        if inputs_ok and self._needs_init:
            self._initial_plan(u_ref)
            np.copyto(w_guess, self._w_plan)
            self._needs_init = False

        result: SolveResult | None = None
        if inputs_ok:
            solver = self.solver
            lam = align_plan(self._lam, shift).reshape(-1) if solver.uses_duals else None
            result = solver.solve(w_guess, self._x0, self._P, lam_g=lam)
        if result is not None and result.success:
            np.copyto(self._w_plan, result.w)
            if self.solver.uses_duals:
                self._lam[:] = result.lam_g.reshape(self.ocp.horizon, NX)
            ok, status, cost, e_t = True, result.status, result.cost, result.e_t
        else:
            # fall back on the previous plan, time-aligned; rebuild the guess next call
            if result is not None:
                status = result.status
            else:
                status = "invalid_input" if inp.active is not None else "no_path"
            x_guess = w_guess[self.ocp.ix]
            if np.all(np.isfinite(x_guess)):
                self._X[:] = x_guess
            self._U[:] = np.clip(np.nan_to_num(u_ref), -self.bank_limit_rad, self.bank_limit_rad)
            self._needs_init = True
            ok, cost, e_t = False, math.nan, np.full(self.ocp.horizon + 1, math.nan)
            log.debug("NMPC fallback at t=%.2f s: %s", inp.t_s, status)
        self._t_plan = inp.t_s
        extras = {"solver_ms": result.solve_ms if result is not None else math.nan,
                  "qp_iterations": result.iterations if result is not None else 0}
        if self.diagnostics:
            extras.update(predicted_e_t=e_t, plan_bank_ref_rad=self._U.copy(),
                          disturbance_ne_mps=np.array((self._dist_n, self._dist_e)))
        self._bank_ref_out = self.clamp_bank(float(self._U[0]))
        return GuidanceOutput(
            bank_ref_rad=self._bank_ref_out,
            solve_ms=(time.perf_counter() - t_start) * 1e3,
            status=status,
            failed=not ok,
            cost=cost,
            predicted_ne=self._ne.copy(),
            extras=extras,
        )


def active_switch_view(inp: GuidanceInput, reach_m: float, switch_distance_m: float,
                       node_spacing_m: float) -> tuple[bool, float]:
    """Whether the prediction may switch off the active segment, and within what distance.

    The model's switch condition is geometric (module docstring of
    :mod:`~controllers.guidance.nmpc.model`): past the end point along the end tangent and
    within the switch distance of it. On an arc that sweeps a full circle or more the end
    point is also the start point (and every lap's), so geometry alone would switch the
    prediction to the next segment as soon as the arc became active. The tracker knows
    the path length left (``inp.active_remaining_m``); while the end lies beyond what any
    node of the horizon can reach (``reach_m``, horizon time x (airspeed + wind), plus the
    switch distance), the active arc is handed over as endless: the prediction cannot
    switch, as it could not legitimately. Once the end is within reach, the nodes lie on
    the last ``reach_m`` of the arc, and a false switch near the geometric end one lap
    early could only happen where the circumference is shorter than ``reach_m`` plus twice
    the switch distance: there the switch distance is reduced to half of what the
    circumference leaves over ``reach_m`` (at least two node spacings).

    Returns
    -------
    (end_seen, switch_m) : False while the active segment is to be treated as endless;
        the switch distance to use, m
    """
    seg, remaining = inp.active, inp.active_remaining_m
    if not isinstance(seg, Arc) or not math.isfinite(seg.sweep_rad):
        return True, switch_distance_m
    if remaining is not None and remaining > reach_m + switch_distance_m:
        return False, switch_distance_m
    spare_m = 0.5 * (2.0 * math.pi * seg.radius_m - reach_m)
    return True, min(switch_distance_m, max(spare_m, 2.0 * node_spacing_m))


def resolvable_next_segment(inp: GuidanceInput, node_spacing_m: float) -> Segment | None:
    """The next segment the prediction should switch to, skipping ones it cannot resolve.

    The model knows two segments, the current one and the next (paper design). A path
    piece shorter than the distance between two prediction nodes (``node_spacing_m``,
    ground speed times ``dt_s``) is never seen by the nodes: if it were handed over as
    "next", the prediction would follow its circle (or line) for the rest of the horizon
    instead of the segment after it, e.g. a 1 m left arc between a line and a long right
    arc at a Dubins waypoint. So the first upcoming segment at least one node spacing
    long is used; without ``inp.upcoming`` (or when none is long enough) it is
    ``inp.next``. The tracker still flies and scores every segment.
    """
    for seg in inp.upcoming:
        if seg.length_m >= node_spacing_m:
            return seg
    return inp.next


# --------------------------------------------------------------------------- closed loop
@dataclass
class KinematicLoopResult:
    """Time series of :func:`fly_kinematic`, one row per guidance call.

    Attributes
    ----------
    t_s, north_m, east_m : time and position at the call
    xtrack_m : cross-track error of the path at the call (geometry.py), m
    bank_ref_rad : commanded bank reference
    solve_ms : ``GuidanceOutput.solve_ms`` (whole guidance call), ms
    solver_ms : ``extras["solver_ms"]`` (solver call only; NaN when absent), ms
    qp_iterations : ``extras["qp_iterations"]`` (0 when absent)
    failed : fallback flags
    """

    t_s: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    xtrack_m: np.ndarray
    bank_ref_rad: np.ndarray
    solve_ms: np.ndarray
    solver_ms: np.ndarray
    qp_iterations: np.ndarray
    failed: np.ndarray

    def settled_rms_xtrack_m(self, settle_s: float) -> float:
        """RMS cross-track error over ``t >= settle_s``, m."""
        m = self.t_s >= settle_s
        return float(np.sqrt(np.mean(self.xtrack_m[m] ** 2)))

    def mean_abs_bank_step_rad(self) -> float:
        """Mean ``|mu_r[k] - mu_r[k-1]|`` over consecutive calls, rad."""
        return float(np.mean(np.abs(np.diff(self.bank_ref_rad))))


def fly_kinematic(guidance: Guidance, plant: KinematicPlant, path: Segment, next_seg: Segment | None,
                  wind_ned_mps: tuple[float, float, float], duration_s: float, rate_hz: float = 20.0,
                  north_m: float = 0.0, east_m: float = 0.0, airspeed_mps: float = 14.0,
                  heading_rad: float = 0.0, bank_rad: float = 0.0) -> KinematicLoopResult:
    """Fly ``guidance`` against ``plant`` on one path segment in steady wind.

    A minimal loop for tests and benchmarks (the harness has the full run loop): the
    plant steps at ``plant.dt_s``, guidance runs every ``round(1 / (rate_hz dt_s))`` plant
    steps and its bank reference is held in between. The active segment is ``path``
    throughout (no mission tracker), ``next_seg`` is handed over as the next segment.
    """
    every = max(1, int(round(1.0 / (rate_hz * plant.dt_s))))
    n_steps = int(round(duration_s / plant.dt_s))
    wind = np.asarray(wind_ned_mps, dtype=float)
    state = plant.reset(north_m, east_m, 100.0, airspeed_mps, heading_rad, bank_rad, wind)
    rows: list[tuple[float, ...]] = []
    bank_ref = 0.0
    first = True
    for k in range(n_steps):
        if k % every == 0:
            inp = GuidanceInput(t_s=state.t_s, state=state, wind_ned_mps=wind, active=path, next=next_seg)
            if first:
                guidance.reset(inp)
                first = False
            out = guidance.step(inp)
            bank_ref = out.bank_ref_rad
            err = path.errors(state.position_ne, state.course_rad)
            rows.append((state.t_s, state.north_m, state.east_m, err.xtrack_m, bank_ref,
                         out.solve_ms, out.extras.get("solver_ms", math.nan),
                         out.extras.get("qp_iterations", 0), float(out.failed)))
        state = plant.step(bank_ref, wind)
    a = np.array(rows)
    return KinematicLoopResult(t_s=a[:, 0], north_m=a[:, 1], east_m=a[:, 2], xtrack_m=a[:, 3],
                               bank_ref_rad=a[:, 4], solve_ms=a[:, 5], solver_ms=a[:, 6],
                               qp_iterations=a[:, 7].astype(int), failed=a[:, 8].astype(bool))

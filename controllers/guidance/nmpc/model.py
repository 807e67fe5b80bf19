"""Symbolic lateral model of the NMPC (Stastny et al. 2017), CasADi SX.

State ``x = [n, e, mu, xi, q_mu, x_sw]`` (m, m, rad, rad, rad/s, s), control
``u = [mu_r]`` (rad). Frames and signs follow ``docs/conventions.md``: NED, heading ``xi``
(air-relative) clockwise from north, bank positive right.

Dynamics::

    n_dot    = V cos(xi) + w_n
    e_dot    = V sin(xi) + w_e
    mu_dot   = q_mu
    xi_dot   = g tan(mu) / V
    q_mu_dot = b0 (mu_r + delta) - a1 q_mu - a0 mu
    x_sw_dot = 1 while the switch condition holds or once x_sw >= 0.05, else 0

The outputs ``y = [e_t, e_chi, mu, q_mu, mu_r]`` refer to the current segment while
``x_sw < 0.05`` and to the next one afterwards (in-horizon segment switching of the
original ACADO code). ``e_t`` is the harness cross-track error (positive right of the
path). The desired course is ``chi_d = atan2(T_e, T_n) - atan(k_chi e_t)``: the minus
sign makes a positive ``k_chi`` steer back toward the path with the harness's sign of ``e_t``
(the original code wrote ``+atan(k_chi e_t)`` with ``e_t = T x (d - p)``, the opposite
sign; both are the same law). ``e_chi = atan2(sin(chi_d - chi), cos(chi_d - chi))``
with ``chi = atan2(e_dot, n_dot)`` the predicted ground course.

Excess wind (docs/results.md, wind stronger than the airspeed). In wind faster than the
airspeed the paper's terms break down: the reachable ground courses form a cone about
downwind, so with the path upwind the least-drift heading (into the wind) has the course
error at +-pi, where it wraps and its Gauss-Newton linearisation flips sign every call;
the course itself is undefined as the ground speed passes zero (wind = airspeed); and the
cross-track error grows without bound, a large residual whose linearisation (which drops
the residual's curvature) sends the real-time iteration between the bank limits. With
the excess-wind bound ``b_x > 0`` (parameter ``IP_XS_BOUND``) a weight ``sigma`` of the
wind-to-airspeed ratio (0 up to 0.9, smoothstep to 1 at 1.0; parameters only,
:func:`excess_wind_blend_sym`) blends in::

    chi_d  = atan2(T_e, T_n) - atan((k_chi + sigma / b_x) e_t)     course toward the path
    y[0]   = e_t ((1 - sigma) + sigma / sqrt(1 + (e_t / b_x)^2))   bounded by b_x
    c      = (1 - sigma) g(|v_g|)
    e_chi  = c e_course + (1 - c) 2 sin(e_xi / 2)

with ``e_xi`` the heading error to PX4 NPFG's reference air velocity for the bearing
``chi_d`` (:func:`desired_air_velocity_sym`: the wind triangle where the bearing is
reachable, NPFG's excess-wind air velocity where it is not, straight into the wind for an
upwind bearing) and ``g`` a smoothstep in the predicted ground speed, 0 up to 1 m/s and 1
from 3 m/s on (:func:`direction_error_sym`). The heading error is defined at any ground
speed and its ``2 sin(e_xi / 2)`` form keeps the Gauss-Newton terms smooth through the
wrap. ``g`` covers wind just below the airspeed too: there the course of the predicted
ground velocity turns ``V / |v_g|`` times faster than the heading (10x at 1.4 m/s) and
moves by ``delta_w / |v_g|`` rad for a wind error ``delta_w``, so the paper's course error
turned the wind estimate's error (about 0.5 m/s) into tens of degrees and the bank
reference into noise; the heading error's gain is 1. With ``sigma = 0`` and
``|v_g| >= 3`` m/s (every node while the wind is 3 m/s or more below the airspeed), and
with ``b_x = 0`` in every wind, every output is the paper's, bit for bit.

Segment parameters (``SEG_LEN = 9`` numbers, built by :func:`segment_params`)::

    line:   [0, a_n, a_e, b_n, b_e, t_n, t_e, 0, 0]      a -> b, unit tangent t
    arc:    [1, c_n, c_e, R, dir, p_n, p_e, T_n, T_e]    end point p, end tangent T
    loiter: [2, c_n, c_e, R, dir, 0, 0, 0, 0]            endless arc: never switches

``delta`` is the roll model's input disturbance (parameter ``IP_ROLL_BIAS``, estimated by the
controller when ``roll_bias_tau_s > 0``, else 0: the paper's roll model).

``dir`` is +1 clockwise, -1 counter-clockwise. Model parameters (``NP`` numbers, built
by :func:`model_params`): ``[V, w_n, w_e, b0, a1, a0, k_chi, d_sw, b_x, delta, seg_cur(9),
seg_next(9)]``.

Switch conditions (against the current segment, as in the original): line: past the
end point ``b`` along the tangent and within ``d_sw`` of it; arc: past the end point
along the end tangent, ``T_end . v_g / |v_g| > 0.8`` and within ``d_sw`` of the end.
On an arc sweeping more than about ``2 pi - d_sw / R`` the end condition alone would
already hold near the arc's start (its end point is the start point); the controller
therefore hands an arc whose end is out of the horizon's reach over as a loiter
(:func:`~controllers.guidance.nmpc.controller.active_switch_view`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from harness.frames import G_MPS2
from harness.mission.geometry import Arc, Line, Segment

# state / control layout
NX: int = 6
NU: int = 1
IX_N, IX_E, IX_MU, IX_XI, IX_QMU, IX_SW = range(NX)
STATE_NAMES: tuple[str, ...] = ("n", "e", "mu", "xi", "q_mu", "x_sw")
NY: int = 5
"""Stage outputs ``[e_t, e_chi, mu, q_mu, mu_r]``."""
NY_N: int = 4
"""Terminal outputs ``[e_t, e_chi, mu, q_mu]``."""

# segment parameter layout
SEG_LEN: int = 9
SEG_LINE: int = 0
SEG_ARC: int = 1
SEG_LOITER: int = 2

# model parameter layout
IP_V, IP_WN, IP_WE, IP_B0, IP_A1, IP_A0, IP_KCHI, IP_DSW, IP_XS_BOUND, IP_ROLL_BIAS = range(10)
IP_SEG_CUR: int = 10
IP_SEG_NEXT: int = IP_SEG_CUR + SEG_LEN
NP: int = IP_SEG_NEXT + SEG_LEN

SWITCH_THRESHOLD: float = 0.05
"""``x_sw`` at or above which the next segment is used (s of switch-condition time)."""
ALIGN_MIN: float = 0.8
"""Arc switch: minimum of ``T_end . v_g / |v_g|``."""
_EPS_NORM: float = 1e-10
_MIN_AIRSPEED_MPS: float = 1.0
XS_RATIO_START: float = 0.9
"""Wind-to-airspeed ratio at which the excess-wind terms start to blend in (below: the
paper's formulation exactly)."""
XS_RATIO_FULL: float = 1.0
"""Wind-to-airspeed ratio from which the excess-wind terms apply fully."""
COURSE_GROUNDSPEED_LOW_MPS: float = 1.0
"""Predicted ground speed (m/s) at and below which the direction term is the heading error
alone: the course of a ground velocity near zero is undefined."""
COURSE_GROUNDSPEED_HIGH_MPS: float = 3.0
"""Predicted ground speed (m/s) from which the course error has its full weight ``1 - sigma``
(below: a smoothstep in ``|v_g|`` hands it over to the heading error). The course of
``V [cos xi, sin xi] + w`` turns ``V / |v_g|`` times faster than the heading and moves by
``delta_w / |v_g|`` rad for a wind error ``delta_w``; at 1-2 m/s that is 7-14 times the
heading's own rate and tens of degrees for a wind estimate off by half a metre per second.
The predicted ground speed is at least ``V - |w|``, so in wind slower than the airspeed by
3 m/s or more (every paper case) the direction term is the paper's course error exactly."""


@dataclass(frozen=True)
class LateralModel:
    """Symbolic model (acados-examples style): expressions and their functions.

    Attributes
    ----------
    x, u, p : SX symbols, shapes (NX,), (NU,), (NP,)
    f_expl : SX, explicit ODE right-hand side ``x_dot(x, u, p)``
    y, y_e : SX, stage outputs ``[e_t, e_chi, mu, q_mu, mu_r]`` and terminal outputs
        ``[e_t, e_chi, mu, q_mu]`` (the cost's terms: ``e_t`` is bounded in excess wind)
    switch : SX, 1 when the switch condition holds at ``x`` (against the current segment)
    f_dyn : Function ``(x, u, p) -> x_dot``
    f_out : Function ``(x, u, p) -> y``
    f_out_e : Function ``(x, p) -> y_e``
    f_e_t : Function ``(x, p) -> e_t``
    """

    x: ca.SX
    u: ca.SX
    p: ca.SX
    f_expl: ca.SX
    y: ca.SX
    y_e: ca.SX
    switch: ca.SX
    f_dyn: ca.Function
    f_out: ca.Function
    f_out_e: ca.Function
    f_e_t: ca.Function
    name: str = "fw_lateral"


# --------------------------------------------------------------------------- numeric helpers
def segment_params(seg: Optional[Segment], current: Optional[Segment] = None,
                   endless: bool = False) -> np.ndarray:
    """Parameter vector (``SEG_LEN``,) of a path segment for the model.

    Parameters
    ----------
    seg : Line or Arc (geometry.py), or None
    current : used instead when ``seg`` is None (a missing next segment repeats the
        current one)
    endless : write an arc as a loiter (type 2: its end never triggers a switch)

    Returns
    -------
    np.ndarray of shape (SEG_LEN,), layout in the module docstring. An Arc with
    infinite sweep is a loiter (type 2), which never triggers a switch.
    """
    if seg is None:
        if current is None:
            raise ValueError("segment_params needs a segment (seg and current are both None)")
        seg = current
    out = np.zeros(SEG_LEN)
    if isinstance(seg, Line):
        t = seg.tangent_ne
        out[:] = (SEG_LINE, seg.start_ne[0], seg.start_ne[1], seg.end_ne[0], seg.end_ne[1],
                  t[0], t[1], 0.0, 0.0)
    elif isinstance(seg, Arc):
        if endless or math.isinf(seg.sweep_rad):
            out[:5] = (SEG_LOITER, seg.center_ne[0], seg.center_ne[1], seg.radius_m, seg.direction)
        else:
            p_n, p_e, chi_end = seg.end_pose()
            out[:] = (SEG_ARC, seg.center_ne[0], seg.center_ne[1], seg.radius_m, seg.direction,
                      p_n, p_e, math.cos(chi_end), math.sin(chi_end))
    else:
        raise TypeError(f"not a path segment: {seg!r}")
    return out


def model_params(airspeed_mps: float, wind_ne_mps: np.ndarray, roll_b0: float, roll_a1: float,
                 roll_a0: float, course_field_gain: float, switch_distance_m: float,
                 active: Segment, next_seg: Optional[Segment], out: Optional[np.ndarray] = None,
                 excess_wind_bound_m: float = 0.0, active_endless: bool = False,
                 roll_bias_rad: float = 0.0) -> np.ndarray:
    """Fill the model parameter vector (``NP``,).

    Parameters
    ----------
    airspeed_mps : V, m/s (floored at 1 m/s so that ``g tan(mu) / V`` stays finite)
    wind_ne_mps : air-mass velocity ``[w_n, w_e]`` (blowing toward), m/s
    roll_b0, roll_a1, roll_a0 : roll model ``mu_ddot = b0 mu_r - a1 q_mu - a0 mu``
    course_field_gain : ``k_chi``, 1/m
    switch_distance_m : switch acceptance distance to the segment end, m
    active, next_seg : current and next path segment (None next repeats the current)
    out : optional preallocated array to fill
    excess_wind_bound_m : track-error bound of the excess-wind terms, m (module
        docstring; 0 turns them off: the paper's formulation in every wind)
    active_endless : hand an active arc over as a loiter, whose end never switches
        (the controller's choice while the arc's end is out of the horizon's reach)
    roll_bias_rad : input disturbance ``delta`` of the roll model, rad
        (``mu_ddot = b0 (mu_r + delta) - a1 mu_dot - a0 mu``; 0: the paper)
    """
    p = np.empty(NP) if out is None else out
    update_model_params(p, airspeed_mps, wind_ne_mps, roll_bias_rad)
    p[IP_B0], p[IP_A1], p[IP_A0] = roll_b0, roll_a1, roll_a0
    p[IP_KCHI] = course_field_gain
    p[IP_DSW] = switch_distance_m
    p[IP_XS_BOUND] = max(float(excess_wind_bound_m), 0.0)
    p[IP_SEG_CUR:IP_SEG_CUR + SEG_LEN] = segment_params(active, endless=active_endless)
    p[IP_SEG_NEXT:IP_SEG_NEXT + SEG_LEN] = segment_params(next_seg, active)
    return p


def update_model_params(p_model: np.ndarray, airspeed_mps: float, wind_ne_mps: np.ndarray,
                        roll_bias_rad: float = 0.0) -> None:
    """Write airspeed (floored at 1 m/s), wind ``[w_n, w_e]`` and the roll model's input
    disturbance (rad) into ``p_model`` in place: the parameters that change every call."""
    p_model[IP_V] = max(float(airspeed_mps), _MIN_AIRSPEED_MPS)
    p_model[IP_WN] = wind_ne_mps[0]
    p_model[IP_WE] = wind_ne_mps[1]
    p_model[IP_ROLL_BIAS] = roll_bias_rad


# --------------------------------------------------------------------------- symbolic pieces
def _cross(a_n: ca.SX, a_e: ca.SX, b_n: ca.SX, b_e: ca.SX) -> ca.SX:
    return a_n * b_e - a_e * b_n


def path_errors_sym(pos_n: ca.SX, pos_e: ca.SX, seg: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Cross-track error and unit tangent of a position against a segment vector.

    Returns
    -------
    (e_t, T_n, T_e) : ``e_t = (d - p) x T`` (m, positive right of the path) and the unit
        tangent at the closest point ``d`` (line: the line's direction; arc/loiter:
        ``dir * (-r_e, r_n)`` with ``r = (p - c)/|p - c|``).
    """
    # line
    a_n, a_e, t_n, t_e = seg[1], seg[2], seg[5], seg[6]
    et_line = _cross(a_n - pos_n, a_e - pos_e, t_n, t_e)
    # arc / loiter
    c_n, c_e, radius, direction = seg[1], seg[2], seg[3], seg[4]
    r_n, r_e = pos_n - c_n, pos_e - c_e
    dist = ca.sqrt(r_n * r_n + r_e * r_e + _EPS_NORM)
    ru_n, ru_e = r_n / dist, r_e / dist
    d_n, d_e = c_n + radius * ru_n, c_e + radius * ru_e
    ta_n, ta_e = -direction * ru_e, direction * ru_n
    et_arc = _cross(d_n - pos_n, d_e - pos_e, ta_n, ta_e)
    is_line = seg[0] < 0.5
    return (ca.if_else(is_line, et_line, et_arc), ca.if_else(is_line, t_n, ta_n),
            ca.if_else(is_line, t_e, ta_e))


def switch_condition_sym(pos_n: ca.SX, pos_e: ca.SX, vg_n: ca.SX, vg_e: ca.SX, seg: ca.SX,
                         switch_distance_m: ca.SX) -> ca.SX:
    """1 when the end of segment ``seg`` is reached (module docstring), else 0."""
    d2_max = switch_distance_m * switch_distance_m
    # line: end point b, tangent t
    b_n, b_e, t_n, t_e = seg[3], seg[4], seg[5], seg[6]
    bp_n, bp_e = pos_n - b_n, pos_e - b_e
    line_ok = ca.logic_and(bp_n * t_n + bp_e * t_e > 0, bp_n * bp_n + bp_e * bp_e < d2_max)
    # arc: end point p, end tangent T
    p_n, p_e, te_n, te_e = seg[5], seg[6], seg[7], seg[8]
    ep_n, ep_e = pos_n - p_n, pos_e - p_e
    vg = ca.sqrt(vg_n * vg_n + vg_e * vg_e + _EPS_NORM)
    arc_ok = ca.logic_and(
        ca.logic_and(ep_n * te_n + ep_e * te_e > 0, (te_n * vg_n + te_e * vg_e) > ALIGN_MIN * vg),
        ep_n * ep_n + ep_e * ep_e < d2_max)
    seg_type = seg[0]
    return ca.if_else(seg_type < 0.5, line_ok, ca.if_else(seg_type < 1.5, arc_ok, 0))


def _smoothstep_sym(z: ca.SX) -> ca.SX:
    """0 for ``z <= 0``, 1 for ``z >= 1``, ``z^2 (3 - 2 z)`` between (C1 at both ends)."""
    return ca.if_else(z <= 0.0, 0.0, ca.if_else(z >= 1.0, 1.0, z * z * (3.0 - 2.0 * z)))


def excess_wind_blend_sym(w_n: ca.SX, w_e: ca.SX, airspeed: ca.SX, enabled: ca.SX) -> ca.SX:
    """Weight ``sigma`` in [0, 1] of the excess-wind terms from the wind-to-airspeed ratio.

    ``sigma = 0`` for ``|w| / V <= XS_RATIO_START`` (and when not ``enabled``), 1 from
    ``XS_RATIO_FULL`` on, a smoothstep between. It depends on parameters only, so it
    adds no nonlinearity in the states.
    """
    ratio = ca.sqrt(w_n * w_n + w_e * w_e) / airspeed
    z = (ratio - XS_RATIO_START) / (XS_RATIO_FULL - XS_RATIO_START)
    return ca.if_else(enabled, _smoothstep_sym(z), 0.0)


def desired_air_velocity_sym(b_n: ca.SX, b_e: ca.SX, w_n: ca.SX, w_e: ca.SX,
                             airspeed: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Air velocity (heading times airspeed) that best flies the desired bearing ``b``.

    PX4 NPFG's reference air velocity at constant airspeed. A ground velocity along the
    unit bearing ``b`` exists when the wind ``w`` is slower than the airspeed ``V``, or
    when ``|w x b| < V`` and ``w . b > 0`` (NPFG's bearing feasibility); then the air
    velocity solves the wind triangle, ``a = s b - w`` with the ground speed
    ``s = w . b + sqrt(V^2 - (w x b)^2)``. Otherwise (only when ``|w| > V``) it is NPFG's
    excess-wind air velocity ``a = V unit(sqrt(|w|^2 - V^2) b - w)``: straight into the
    wind when ``b`` points upwind, the least drift there is, and equal to the wind
    triangle's solution where ``b`` leaves the reachable cone (continuous across the
    feasibility boundary).

    Parameters
    ----------
    b_n, b_e : unit desired bearing, NE
    w_n, w_e : wind (blowing toward), NE, m/s
    airspeed : V, m/s (> 0)

    Returns
    -------
    (a_n, a_e) : air velocity, NE, m/s, of length ``V``
    """
    w2 = w_n * w_n + w_e * w_e
    v2 = airspeed * airspeed
    w_cross_b = _cross(w_n, w_e, b_n, b_e)
    w_dot_b = w_n * b_n + w_e * b_e
    feasible = ca.logic_or(w2 <= v2, ca.logic_and(w_cross_b * w_cross_b < v2, w_dot_b > 0))
    s = w_dot_b + ca.sqrt(ca.fmax(v2 - w_cross_b * w_cross_b, 0.0))
    k = ca.sqrt(ca.fmax(w2 - v2, 0.0))
    x_n, x_e = k * b_n - w_n, k * b_e - w_e
    x_norm = ca.sqrt(x_n * x_n + x_e * x_e + _EPS_NORM)
    return (ca.if_else(feasible, s * b_n - w_n, airspeed * x_n / x_norm),
            ca.if_else(feasible, s * b_e - w_e, airspeed * x_e / x_norm))


def paper_course_error_sym(vg_n: ca.SX, vg_e: ca.SX, chi_d: ca.SX) -> ca.SX:
    """``wrap(chi_d - atan2(v_e, v_n))``: the paper's course error, rad."""
    dchi = chi_d - ca.atan2(vg_e, vg_n)
    return ca.atan2(ca.sin(dchi), ca.cos(dchi))


def heading_error_sym(xi: ca.SX, a_n: ca.SX, a_e: ca.SX) -> ca.SX:
    """``2 sin(theta / 2)`` of the angle ``theta`` from the heading ``xi`` to the air velocity ``a``.

    ``theta`` to first order (``2 sin(theta/2) = theta - theta^3/24``); its square
    ``2 (1 - cos theta)`` and the Gauss-Newton gradient and Hessian terms ``sin theta`` and
    ``cos^2(theta/2)`` are smooth through ``theta = +-pi``, so the linearisation does not
    flip where the heading passes opposite the reference. Defined for every heading (the
    airspeed is never zero), unlike a course at zero ground speed.
    """
    h_n, h_e = ca.cos(xi), ca.sin(xi)
    theta = ca.atan2(_cross(h_n, h_e, a_n, a_e), h_n * a_n + h_e * a_e)
    return 2.0 * ca.sin(0.5 * theta)


def direction_error_sym(vg_n: ca.SX, vg_e: ca.SX, xi: ca.SX, chi_d: ca.SX, w_n: ca.SX, w_e: ca.SX,
                        airspeed: ca.SX, sigma: ca.SX, enabled: ca.SX) -> ca.SX:
    """The direction term ``e_chi`` of the cost, rad.

    ``e_chi = c e_course + (1 - c) e_heading`` with the course weight
    ``c = (1 - sigma) g(|v_g|)``: ``e_course`` is the paper's course error
    (:func:`paper_course_error_sym`), ``e_heading`` the heading error to the air velocity
    that best flies ``chi_d`` (:func:`heading_error_sym`, :func:`desired_air_velocity_sym`),
    ``sigma`` the excess-wind weight (:func:`excess_wind_blend_sym`) and ``g`` a
    smoothstep in the predicted ground speed, 0 up to :data:`COURSE_GROUNDSPEED_LOW_MPS`
    and 1 from :data:`COURSE_GROUNDSPEED_HIGH_MPS` on. Where the bearing is reachable both
    errors vanish at the same heading; the heading error keeps a unit gain in the heading
    where the course error's gain ``V / |v_g|`` (and its sensitivity to the wind) grows
    without bound as the ground speed falls. With ``sigma = 0`` and ``|v_g|`` at or above
    :data:`COURSE_GROUNDSPEED_HIGH_MPS` (every node when ``|w| <= V - 3`` m/s) this is the
    paper's course error exactly, and so it is in every wind when not ``enabled``.

    Parameters
    ----------
    vg_n, vg_e : predicted ground velocity, NE, m/s
    xi : heading, rad
    chi_d : desired course, rad
    w_n, w_e : wind (blowing toward), NE, m/s
    airspeed : V, m/s
    sigma : excess-wind weight in [0, 1]
    enabled : excess-wind formulation on (nonzero) or off (the paper's course error)
    """
    e_course = paper_course_error_sym(vg_n, vg_e, chi_d)
    speed = ca.sqrt(vg_n * vg_n + vg_e * vg_e + _EPS_NORM)
    z = (speed - COURSE_GROUNDSPEED_LOW_MPS) / (COURSE_GROUNDSPEED_HIGH_MPS - COURSE_GROUNDSPEED_LOW_MPS)
    g = _smoothstep_sym(z)
    c = ca.if_else(enabled, (1.0 - sigma) * g, 1.0)
    a_n, a_e = desired_air_velocity_sym(ca.cos(chi_d), ca.sin(chi_d), w_n, w_e, airspeed)
    e_heading = heading_error_sym(xi, a_n, a_e)
    blend = c * e_course + (1.0 - c) * e_heading
    # c = 0 leaves the course out altogether: it is undefined (0/0) at zero ground speed
    return ca.if_else(c >= 1.0, e_course, ca.if_else(c <= 0.0, e_heading, blend))


def export_lateral_model() -> LateralModel:
    """Build the symbolic lateral model (see the module docstring)."""
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    p = ca.SX.sym("p", NP)
    pos_n, pos_e, mu, xi, q_mu, x_sw = (x[i] for i in range(NX))
    mu_r = u[0]
    airspeed = p[IP_V]
    seg_cur = p[IP_SEG_CUR:IP_SEG_CUR + SEG_LEN]
    seg_next = p[IP_SEG_NEXT:IP_SEG_NEXT + SEG_LEN]

    n_dot = airspeed * ca.cos(xi) + p[IP_WN]
    e_dot = airspeed * ca.sin(xi) + p[IP_WE]
    xi_dot = G_MPS2 * ca.tan(mu) / airspeed
    roll_bias = p[IP_ROLL_BIAS]
    q_mu_dot = p[IP_B0] * (mu_r + roll_bias) - p[IP_A1] * q_mu - p[IP_A0] * mu
    switch = switch_condition_sym(pos_n, pos_e, n_dot, e_dot, seg_cur, p[IP_DSW])
    sw_dot = ca.if_else(ca.logic_or(x_sw >= SWITCH_THRESHOLD, switch), 1.0, 0.0)
    f_expl = ca.vertcat(n_dot, e_dot, q_mu, xi_dot, q_mu_dot, sw_dot)

    seg = ca.if_else(x_sw < SWITCH_THRESHOLD, seg_cur, seg_next)
    e_t, t_n, t_e = path_errors_sym(pos_n, pos_e, seg)
    xs_bound = p[IP_XS_BOUND]
    xs_on = xs_bound > 0
    sigma = excess_wind_blend_sym(p[IP_WN], p[IP_WE], airspeed, xs_on)
    bound = ca.fmax(xs_bound, 1e-3)
    chi_d = ca.atan2(t_e, t_n) - ca.atan((p[IP_KCHI] + sigma / bound) * e_t)
    e_chi = direction_error_sym(n_dot, e_dot, xi, chi_d, p[IP_WN], p[IP_WE], airspeed, sigma, xs_on)
    e_t_cost = e_t * ((1.0 - sigma) + sigma / ca.sqrt(1.0 + (e_t / bound) ** 2))
    y_e = ca.vertcat(e_t_cost, e_chi, mu, q_mu)
    y = ca.vertcat(y_e, mu_r)

    return LateralModel(
        x=x, u=u, p=p, f_expl=f_expl, y=y, y_e=y_e, switch=switch,
        f_dyn=ca.Function("fw_lateral_dyn", [x, u, p], [f_expl], ["x", "u", "p"], ["xdot"]),
        f_out=ca.Function("fw_lateral_y", [x, u, p], [y], ["x", "u", "p"], ["y"]),
        f_out_e=ca.Function("fw_lateral_y_e", [x, p], [y_e], ["x", "p"], ["y_e"]),
        f_e_t=ca.Function("fw_lateral_e_t", [x, p], [e_t], ["x", "p"], ["e_t"]),
    )

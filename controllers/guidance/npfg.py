"""PX4's nonlinear path-following guidance, NPFG (Stastny & Siegwart), as a bank and airspeed law.

A faithful port of PX4's ``src/lib/npfg/npfg.cpp`` in its ``guideToPath`` form (PX4 v1.14 to
v1.16; PX4 1.17 split the same equations into ``DirectionalGuidance`` and
``CourseToAirspeedRefMapper``), with the path handling of PX4's fixed-wing position controller
(``navigateWaypoints`` / ``navigateLoiter``). References: T. Stastny and R. Siegwart, "On
Flying Backwards: Preventing Run-away of Small, Low-speed, Fixed-wing UAVs in Strong Winds",
IROS 2019; T. Stastny, doctoral thesis, ETH Zurich 2020. Walk-through and the mapping of each
function to PX4's: ``docs/guidance.md``.

One call (:func:`guide_to_path`), in PX4's order, on the path's closest point ``d``, unit
tangent ``T`` (direction of travel), curvature ``kappa`` (1/m, + clockwise) and the signed
track error ``e = T x (p - d)`` (m, + right of the path, as ``docs/conventions.md``):

1. on-track bearing feasibility ``feas_on_track`` of ``T`` in the wind;
2. the adapted period: lower bounds ``pi tau / zeta`` (straight or calm) and ``4 pi tau zeta``
   (curved path in wind, ``zeta >= 0.5``; blended back to ``pi tau / zeta`` as ``feas_on_track``
   falls), both times the safety factor, with ``tau`` the roll time constant; an upper bound
   ``4 pi zeta / (omega_air * wind factor * feas_on_track)`` for track keeping on curves, both
   ramped in with the track proximity;
3. gains ``k_p = 4 pi zeta / T_adapted`` (rad/s), time constant ``T_adapted zeta`` (s) and the
   track-error bound ``|v_g| * time constant`` (m; ``0.5 tc (|v_g|^2 + 1)`` below 1 m/s);
4. look-ahead angle ``pi/2 (e_n - 1)^2`` of the normalised track error ``e_n = |e| / bound``
   (clamped to [0, 1]): the bearing ``b`` blends the unit vector toward the path (far) into the
   tangent (on the path); track proximity ``sin^2`` of that angle;
5. bearing feasibility ``feas`` of ``b``: ``sin^2(pi/2 clamp((V_a - |w x b|) / 1.5, 0, 1))``
   (``|w|`` in place of ``|w x b|`` when the wind has a component against ``b``), 1.5 m/s being
   PX4's ``AIRSPEED_BUFFER``;
6. the minimum forward ground speed demand: the larger of the user minimum (``FW_GND_SPD_MIN``)
   and the track-keeping demand ``(1 - feas feas_on_track) * NPFG_GSP_MAX_TK *
   clamp(e_n / 0.5, 0, 1)``;
7. the reference air velocity: the wind triangle solved along ``b`` at the nominal airspeed, at
   the airspeed that gives the minimum ground speed (up to the maximum airspeed), at the
   maximum airspeed when the wind exceeds the nominal airspeed, or, when ``b`` is infeasible
   even then, the run-away mitigation ``normalise(sqrt(|w|^2 - V_max^2) b - w) V_max``; its norm
   is the airspeed reference;
8. lateral acceleration ``k_p (v_a x v_a,ref) / |v_a,ref|`` (``k_p V_a`` with the turn's sign
   beyond 90 deg of heading error) plus the curvature feed-forward ``V_a (1 + w.T / sqrt(V_a^2 -
   (w x T)^2)) kappa_d max(v_g.T, 0)`` at the closest point, scaled by ``feas feas_on_track`` and
   the track proximity; ``kappa_d = kappa / max(1 - kappa e, |kappa| 0.5 m)``.

The bank reference is ``clamp(atan(a / g), +-bank_limit)``. Differences from PX4: in the
excess-wind branch reached only with both ``min_groundspeed`` and ``track_keeping`` off (not
PX4's defaults), PX4's ``refAirVelocity`` returns the wind vector itself as the air velocity
reference ("regulate, but not overcome, excess wind ... a zero ground velocity configuration"),
which points the nose downwind; here it is the negated wind, the zero-ground-velocity
configuration its comment describes (PX4 1.17 dropped the branch). No roll
slew-rate limit (``FW_PN_R_SLEW_MAX``; the harness's inner loop has its own dynamics, as for
L1) and no "fly back to the end waypoint" branch: the harness's mission tracker switches
segments at the end point, and past the end of a finished mission the last line is followed
as an infinite line, as the path errors and the other laws treat it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from controllers.guidance.base import Guidance, GuidanceInput, GuidanceOutput
from harness.frames import G_MPS2, cross2
from harness.mission.geometry import Arc, Line

if TYPE_CHECKING:
    from harness.scenario import Scenario

EPSILON: float = 1.0e-6
"""PX4's ``NPFG_EPSILON``: a small number bigger than the machine epsilon."""
MIN_RADIUS_M: float = 0.5
"""PX4's ``MIN_RADIUS``: the smallest effective path radius (against singularities), m."""
NTE_FRACTION: float = 0.5
"""PX4's ``NTE_FRACTION``: normalised track error at which the track-keeping ground speed
demand reaches its maximum."""
AIRSPEED_BUFFER_MPS: float = 1.5
"""PX4's ``AIRSPEED_BUFFER``: width of the bearing-feasibility transition, m/s."""
INITIAL_TRACK_ERROR_BOUND_M: float = 212.13
"""PX4's initial ``track_error_bound_`` (before the first call), m; it sets the first call's
switch distance."""
SWITCH_DISTANCE_MAX_M: float = 500.0
"""The waypoint radius PX4's ``navigateWaypoints`` passes to ``switchDistance``, m."""


@dataclass(frozen=True)
class NpfgParams:
    """NPFG tuning, PX4's parameter names and defaults (``fw_path_navigation_params.c``).

    Attributes
    ----------
    period_s : nominal period ``NPFG_PERIOD`` (10 s)
    damping : damping ratio ``NPFG_DAMPING`` (0.7)
    roll_time_const_s : roll response time constant ``NPFG_ROLL_TC`` (0.5 s); 0 disables the
        period bounds
    period_safety_factor : ``NPFG_PERIOD_SF`` (1.5), multiplies the lower period bounds
    period_lb : ``NPFG_LB_PERIOD`` (on): lower-bound the period
    period_ub : ``NPFG_UB_PERIOD`` (on): upper-bound it on curves in wind (needs ``period_lb``)
    track_keeping : ``NPFG_TRACK_KEEP`` (on): raise the ground speed demand to return to the
        track when the bearing is infeasible
    min_groundspeed : ``NPFG_EN_MIN_GSP`` (on): hold ``min_groundspeed_mps`` forward
    wind_excess_regulation : ``NPFG_WIND_REG`` (on): allow airspeed increments at all
    min_groundspeed_mps : ``FW_GND_SPD_MIN`` (5 m/s), minimum forward ground speed
    track_keeping_groundspeed_max_mps : ``NPFG_GSP_MAX_TK`` (5 m/s), the track-keeping demand
        at and beyond half the track-error bound
    switch_distance_multiplier : ``NPFG_SW_DST_MLT`` (0.32), times the track-error bound: how
        close to a line's start the aircraft flies straight at it when behind the start
    airspeed_nom_mps : nominal true airspeed (the setpoint), m/s
    airspeed_max_mps : maximum true airspeed reference (PX4 ``FW_AIRSPD_MAX``), m/s
    """

    airspeed_nom_mps: float
    airspeed_max_mps: float
    period_s: float = 10.0
    damping: float = 0.7
    roll_time_const_s: float = 0.5
    period_safety_factor: float = 1.5
    period_lb: bool = True
    period_ub: bool = True
    track_keeping: bool = True
    min_groundspeed: bool = True
    wind_excess_regulation: bool = True
    min_groundspeed_mps: float = 5.0
    track_keeping_groundspeed_max_mps: float = 5.0
    switch_distance_multiplier: float = 0.32

    def __post_init__(self) -> None:
        # PX4's setters: setPeriod max(T, eps), setDamping clamp(eps, 1), setAirspeedNom/Max
        # max(V, 0.1), setPeriodSafetyFactor max(1), setMinGroundSpeed max(0)
        if not self.period_s > 0.0:
            raise ValueError(f"NPFG period must be > 0 s, got {self.period_s}")
        if not 0.0 < self.damping <= 1.0:
            raise ValueError(f"NPFG damping must be in (0, 1], got {self.damping}")
        if not self.airspeed_max_mps >= self.airspeed_nom_mps > 0.1:
            raise ValueError(f"NPFG airspeeds need 0.1 < nominal <= maximum, got "
                             f"{self.airspeed_nom_mps} and {self.airspeed_max_mps} m/s")
        if self.period_safety_factor < 1.0 or self.roll_time_const_s < 0.0:
            raise ValueError("NPFG period safety factor must be >= 1 and the roll time constant >= 0")
        if self.min_groundspeed_mps < 0.0 or self.track_keeping_groundspeed_max_mps < 0.0:
            raise ValueError("NPFG ground speeds must be >= 0 m/s")


@dataclass(frozen=True)
class NpfgResult:
    """Everything one NPFG evaluation produced (PX4's ``npfg_status`` and more).

    Attributes
    ----------
    lateral_accel_mps2 : total lateral acceleration command, m/s^2 (+ right)
    lateral_accel_ff_mps2 : curvature feed-forward before the feasibility/proximity scaling, m/s^2
    airspeed_ref_mps : airspeed reference ``|v_a,ref|``, m/s (true airspeed)
    air_vel_ref_ne : reference air velocity ``[n, e]``, m/s
    bearing_ne : unit bearing vector ``[n, e]``
    signed_track_error_m : ``T x (p - d)``, m (+ right of the path)
    track_error_bound_m : ground-speed dependent track-error bound, m
    normalized_track_error : ``clamp(|e| / bound, 0, 1)``
    track_proximity : ``sin^2`` of the look-ahead angle (1 on the path, 0 at the bound)
    feas : bearing feasibility of the bearing, [0, 1]
    feas_on_track : bearing feasibility of the path tangent at the closest point, [0, 1]
    min_groundspeed_ref_mps : minimum forward ground speed demand, m/s
    adapted_period_s : the period after the bounds, s
    p_gain_rps : ``4 pi zeta / adapted period``, rad/s
    time_const_s : ``adapted period * zeta``, s
    """

    lateral_accel_mps2: float
    lateral_accel_ff_mps2: float
    airspeed_ref_mps: float
    air_vel_ref_ne: tuple[float, float]
    bearing_ne: tuple[float, float]
    signed_track_error_m: float
    track_error_bound_m: float
    normalized_track_error: float
    track_proximity: float
    feas: float
    feas_on_track: float
    min_groundspeed_ref_mps: float
    adapted_period_s: float
    p_gain_rps: float
    time_const_s: float


# --------------------------------------------------------------------------- PX4's helpers
def track_error_bound_m(ground_speed_mps: float, time_const_s: float) -> float:
    """``trackErrorBound``: ``|v_g| tc`` above 1 m/s, ``0.5 tc (|v_g|^2 + 1)`` below, m."""
    if ground_speed_mps > 1.0:
        return ground_speed_mps * time_const_s
    return 0.5 * time_const_s * (ground_speed_mps * ground_speed_mps + 1.0)


def normalized_track_error(track_error_m: float, bound_m: float) -> float:
    """``normalizedTrackError``: ``clamp(|e| / bound, 0, 1)``."""
    return min(1.0, max(0.0, track_error_m / bound_m))


def look_ahead_angle_rad(nte: float) -> float:
    """``lookAheadAngle``: ``pi/2 (e_n - 1)^2``, rad (0 at the bound: straight at the path)."""
    return 0.5 * math.pi * (nte - 1.0) ** 2


def track_proximity(look_ahead_rad: float) -> float:
    """``trackProximity``: ``sin^2`` of the look-ahead angle."""
    s = math.sin(look_ahead_rad)
    return s * s


def wind_factor(airspeed_mps: float, wind_speed_mps: float) -> float:
    """``windFactor``: ``2 (1 - sqrt(1 - min(1, w / V_a)))``, 2 when ``w > V_a``."""
    if wind_speed_mps > airspeed_mps or airspeed_mps < EPSILON:
        return 2.0
    return 2.0 * (1.0 - math.sqrt(1.0 - min(1.0, wind_speed_mps / airspeed_mps)))


def bearing_feasibility(wind_cross_bearing: float, wind_dot_bearing: float, airspeed_mps: float,
                        wind_speed_mps: float) -> float:
    """``bearingFeasibility``: continuous feasibility in [0, 1] of holding a bearing in the wind.

    ``sin^2(pi/2 clamp((V_a - c) / 1.5 m/s, 0, 1))`` with ``c = |w x b|``, or ``c = |w|`` when
    the wind has a component against the bearing (``w . b < 0``).
    """
    c = wind_speed_mps if wind_dot_bearing < 0.0 else abs(wind_cross_bearing)
    s = math.sin(0.5 * math.pi * min(1.0, max(0.0, (airspeed_mps - c) / AIRSPEED_BUFFER_MPS)))
    return s * s


def bearing_is_feasible(wind_cross_bearing: float, wind_dot_bearing: float, airspeed_mps: float,
                        wind_speed_mps: float) -> bool:
    """``bearingIsFeasible``: ``|w x b| < V_a`` and (``w . b > 0`` or ``|w| < V_a``)."""
    return abs(wind_cross_bearing) < airspeed_mps and (wind_dot_bearing > 0.0 or wind_speed_mps < airspeed_mps)


def project_airspeed_on_bearing(airspeed_mps: float, wind_cross_bearing: float) -> float:
    """``projectAirspOnBearing``: ``sqrt(max(V_a^2 - (w x b)^2, 0))``, m/s."""
    return math.sqrt(max(airspeed_mps * airspeed_mps - wind_cross_bearing * wind_cross_bearing, 0.0))


def solve_wind_triangle(wind_cross_bearing: float, airsp_dot_bearing: float,
                        b_n: float, b_e: float) -> tuple[float, float]:
    """``solveWindTriangle``: air velocity ``[n, e]`` with the given along-bearing part that
    cancels the wind's cross-bearing part (a rotation with the speeds baked in), m/s."""
    return (airsp_dot_bearing * b_n - wind_cross_bearing * b_e,
            wind_cross_bearing * b_n + airsp_dot_bearing * b_e)


def infeasible_air_vel_ref(w_n: float, w_e: float, b_n: float, b_e: float, wind_speed_mps: float,
                           airspeed_mps: float) -> tuple[float, float]:
    """``infeasibleAirVelRef``: the run-away mitigation air velocity for an infeasible bearing,
    ``normalise(sqrt(max(|w|^2 - V^2, 0)) b - w) V``, m/s."""
    k = math.sqrt(max(wind_speed_mps * wind_speed_mps - airspeed_mps * airspeed_mps, 0.0))
    v_n, v_e = k * b_n - w_n, k * b_e - w_e
    norm = math.hypot(v_n, v_e)
    if norm < EPSILON:  # PX4's normalized() of a zero vector; cannot happen for an infeasible bearing
        return (0.0, 0.0)
    return (v_n / norm * airspeed_mps, v_e / norm * airspeed_mps)


def period_lower_bound_s(p: NpfgParams, air_turn_rate_rps: float, wind_fac: float, feas_on_track: float) -> float:
    """``periodLowerBound`` (marginal stability w.r.t. the roll time constant), s, before the safety factor."""
    lb = math.pi * p.roll_time_const_s / p.damping
    if air_turn_rate_rps * wind_fac < EPSILON or p.damping < 0.5:
        return lb
    windy_curved_damped = 4.0 * math.pi * p.roll_time_const_s * p.damping
    return windy_curved_damped * feas_on_track + (1.0 - feas_on_track) * lb


def period_upper_bound_s(p: NpfgParams, air_turn_rate_rps: float, wind_fac: float, feas_on_track: float) -> float:
    """``periodUpperBound`` (track keeping on a curve in wind), s; inf on a straight or in calm air."""
    denom = air_turn_rate_rps * wind_fac
    if denom > EPSILON:
        # times the on-track feasibility: no curvature to keep when the bearing is infeasible
        d = denom * feas_on_track
        return 4.0 * math.pi * p.damping / d if d > 0.0 else math.inf
    return math.inf


def adapt_period_s(p: NpfgParams, ground_speed_mps: float, airspeed_mps: float, wind_speed_mps: float,
                   track_error_m: float, path_curvature: float, feas_on_track: float) -> float:
    """``adaptPeriod``: the user period bounded below (roll time constant) and, on curves in
    wind, above (track keeping), the curvature-dependent parts ramped in with the track
    proximity computed at the lower-bounded straight-path period, s."""
    period = p.period_s
    air_turn_rate = abs(path_curvature * airspeed_mps)
    wf = wind_factor(airspeed_mps, wind_speed_mps)
    if p.period_lb and p.roll_time_const_s > EPSILON:
        lb_zero_curv = period_lower_bound_s(p, 0.0, wf, feas_on_track) * p.period_safety_factor
        lb = period_lower_bound_s(p, air_turn_rate, wf, feas_on_track) * p.period_safety_factor
        bound = track_error_bound_m(ground_speed_mps, lb_zero_curv * p.damping)
        prox = track_proximity(look_ahead_angle_rad(normalized_track_error(track_error_m, bound)))
        lb = lb * prox + (1.0 - prox) * lb_zero_curv
        period = max(lb, period)
        if p.period_ub:
            ub = period_upper_bound_s(p, air_turn_rate, wf, feas_on_track)
            if math.isfinite(ub) and period > ub:
                adapted = max(lb, ub)
                period = adapted * prox + (1.0 - prox) * period
    return period


def min_groundspeed_mps(p: NpfgParams, nte: float, feas: float) -> float:
    """``minGroundSpeed``: the larger of the track-keeping demand and the user minimum, m/s."""
    track_keeping = 0.0
    if p.track_keeping and p.wind_excess_regulation:
        track_keeping = (1.0 - feas) * p.track_keeping_groundspeed_max_mps * min(1.0, max(0.0, nte / NTE_FRACTION))
    desired = p.min_groundspeed_mps if (p.min_groundspeed and p.wind_excess_regulation) else 0.0
    return max(track_keeping, desired)


def ref_air_velocity(p: NpfgParams, w_n: float, w_e: float, b_n: float, b_e: float, wind_cross_bearing: float,
                     wind_dot_bearing: float, wind_speed_mps: float, min_gsp_mps: float) -> tuple[float, float]:
    """``refAirVelocity``: reference air velocity ``[n, e]`` (m/s) along the bearing, with the
    airspeed raised for the minimum ground speed or the excess wind, up to the maximum."""
    v_nom, v_max = p.airspeed_nom_mps, p.airspeed_max_mps
    if (min_gsp_mps > wind_dot_bearing and (p.min_groundspeed or p.track_keeping) and p.wind_excess_regulation):
        # minimum ground speed and/or track keeping: the airspeed that reaches it along b
        airspeed_min = math.hypot(min_gsp_mps - wind_dot_bearing, wind_cross_bearing)
        if airspeed_min > v_max:
            if bearing_is_feasible(wind_cross_bearing, wind_dot_bearing, v_max, wind_speed_mps):
                return solve_wind_triangle(wind_cross_bearing, project_airspeed_on_bearing(v_max, wind_cross_bearing),
                                           b_n, b_e)
            return infeasible_air_vel_ref(w_n, w_e, b_n, b_e, wind_speed_mps, v_max)
        v = airspeed_min if airspeed_min > v_nom else v_nom
        return solve_wind_triangle(wind_cross_bearing, project_airspeed_on_bearing(v, wind_cross_bearing), b_n, b_e)
    if bearing_is_feasible(wind_cross_bearing, wind_dot_bearing, v_nom, wind_speed_mps):
        return solve_wind_triangle(wind_cross_bearing, project_airspeed_on_bearing(v_nom, wind_cross_bearing),
                                   b_n, b_e)
    if p.wind_excess_regulation and bearing_is_feasible(wind_cross_bearing, wind_dot_bearing, v_max, wind_speed_mps):
        if wind_dot_bearing <= 0.0:
            # regulate, not overcome, the excess wind: zero ground velocity in the limit, i.e. an
            # air velocity of -w (PX4's code returns +w here, which heads downwind, against its
            # own comment; see the module docstring)
            return (-w_n, -w_e)
        # at right angles to the bearing: the least airspeed that holds it
        return solve_wind_triangle(wind_cross_bearing, 0.0, b_n, b_e)
    return infeasible_air_vel_ref(w_n, w_e, b_n, b_e, wind_speed_mps,
                                  v_max if p.wind_excess_regulation else v_nom)


def lateral_accel_ff_mps2(t_n: float, t_e: float, vg_n: float, vg_e: float, wind_dot_upt: float,
                          wind_cross_upt: float, airspeed_mps: float, signed_track_error_m: float,
                          path_curvature: float) -> float:
    """``lateralAccelFF``: lateral acceleration holding the path curvature at the closest
    point with no heading error, in the air-mass frame, m/s^2."""
    path_frame_curvature = path_curvature / max(1.0 - path_curvature * signed_track_error_m,
                                                abs(path_curvature) * MIN_RADIUS_M)
    tangent_ground_speed = max(vg_n * t_n + vg_e * t_e, 0.0)
    path_frame_rate = path_frame_curvature * tangent_ground_speed
    speed_ratio = 1.0 + wind_dot_upt / max(project_airspeed_on_bearing(airspeed_mps, wind_cross_upt), EPSILON)
    return airspeed_mps * speed_ratio * path_frame_rate


def lateral_accel_mps2(p_gain_rps: float, va_n: float, va_e: float, ref_n: float, ref_e: float,
                       airspeed_mps: float, airspeed_ref_mps: float) -> float:
    """``lateralAccel``: ``k_p (v_a x v_a,ref) / |v_a,ref|``; beyond 90 deg of heading error
    the maximum ``k_p V_a`` toward the reference, m/s^2."""
    dot = va_n * ref_n + va_e * ref_e
    cross = cross2(va_n, va_e, ref_n, ref_e)
    if dot < 0.0:
        return p_gain_rps * (-airspeed_mps if cross < 0.0 else airspeed_mps)
    return p_gain_rps * cross / max(airspeed_ref_mps, EPSILON)


def guide_to_path(p: NpfgParams, pos_ne: np.ndarray, ground_vel_ne: np.ndarray, wind_ne: np.ndarray,
                  tangent_ne: np.ndarray, closest_ne: np.ndarray, path_curvature: float) -> NpfgResult:
    """PX4's ``NPFG::guideToPath``: lateral acceleration and airspeed reference for one path point.

    Parameters
    ----------
    p : tuning
    pos_ne : aircraft position ``[n, e]``, m
    ground_vel_ne : ground velocity ``[n, e]``, m/s
    wind_ne : wind velocity ``[n, e]`` (blowing toward), m/s
    tangent_ne : unit path tangent at the closest point, direction of travel
    closest_ne : closest point on the path ``[n, e]``, m
    path_curvature : signed curvature at the closest point, 1/m (+ clockwise)
    """
    vg_n, vg_e = float(ground_vel_ne[0]), float(ground_vel_ne[1])
    w_n, w_e = float(wind_ne[0]), float(wind_ne[1])
    t_n, t_e = float(tangent_ne[0]), float(tangent_ne[1])
    ground_speed = math.hypot(vg_n, vg_e)
    va_n, va_e = vg_n - w_n, vg_e - w_e
    airspeed = math.hypot(va_n, va_e)
    wind_speed = math.hypot(w_n, w_e)
    e = cross2(t_n, t_e, float(pos_ne[0]) - float(closest_ne[0]), float(pos_ne[1]) - float(closest_ne[1]))

    wind_cross_upt = cross2(w_n, w_e, t_n, t_e)
    wind_dot_upt = w_n * t_n + w_e * t_e
    feas_on_track = bearing_feasibility(wind_cross_upt, wind_dot_upt, airspeed, wind_speed)
    track_error = abs(e)
    period = adapt_period_s(p, ground_speed, airspeed, wind_speed, track_error, path_curvature, feas_on_track)
    p_gain = 4.0 * math.pi * p.damping / period
    time_const = period * p.damping
    bound = track_error_bound_m(ground_speed, time_const)
    nte = normalized_track_error(track_error, bound)
    look_ahead = look_ahead_angle_rad(nte)
    prox = track_proximity(look_ahead)

    # bearing: cos(look-ahead) toward the path + sin(look-ahead) along it
    normal_n, normal_e = -t_e, t_n  # 90 deg clockwise of the tangent (to the right)
    sgn = -1.0 if e < 0.0 else 1.0
    c_la, s_la = math.cos(look_ahead), math.sin(look_ahead)
    b_n = c_la * (-sgn * normal_n) + s_la * t_n
    b_e = c_la * (-sgn * normal_e) + s_la * t_e

    wind_cross_bearing = cross2(w_n, w_e, b_n, b_e)
    wind_dot_bearing = w_n * b_n + w_e * b_e
    feas = bearing_feasibility(wind_cross_bearing, wind_dot_bearing, airspeed, wind_speed)
    feas_combined = feas * feas_on_track
    min_gsp = min_groundspeed_mps(p, nte, feas_combined)
    ref_n, ref_e = ref_air_velocity(p, w_n, w_e, b_n, b_e, wind_cross_bearing, wind_dot_bearing, wind_speed, min_gsp)
    airspeed_ref = math.hypot(ref_n, ref_e)
    accel_fb = lateral_accel_mps2(p_gain, va_n, va_e, ref_n, ref_e, airspeed, airspeed_ref)
    accel_ff = lateral_accel_ff_mps2(t_n, t_e, vg_n, vg_e, wind_dot_upt, wind_cross_upt, airspeed, e,
                                     path_curvature)
    return NpfgResult(
        lateral_accel_mps2=accel_fb + feas_combined * prox * accel_ff, lateral_accel_ff_mps2=accel_ff,
        airspeed_ref_mps=airspeed_ref, air_vel_ref_ne=(ref_n, ref_e), bearing_ne=(b_n, b_e),
        signed_track_error_m=e, track_error_bound_m=bound, normalized_track_error=nte, track_proximity=prox,
        feas=feas, feas_on_track=feas_on_track, min_groundspeed_ref_mps=min_gsp, adapted_period_s=period,
        p_gain_rps=p_gain, time_const_s=time_const)


# --------------------------------------------------------------------------- guidance law
class NpfgGuidance(Guidance):
    """NPFG on the harness's mission segments: lines as PX4's ``navigateWaypoints``, arcs
    (loiters and the finite arcs of box and Dubins paths) as ``navigateLoiter``.

    Returns the bank reference and the airspeed reference (``GuidanceOutput.airspeed_ref_mps``,
    which the run loop hands to TECS within the aircraft's envelope) and the look-ahead point
    ``p + bound * b`` (the bearing drawn one track-error bound long) for the map.

    Parameters
    ----------
    bank_limit_rad : bank reference limit, rad (PX4 ``FW_R_LIM``)
    params : NPFG tuning, :class:`NpfgParams`
    """

    name = "npfg"

    def __init__(self, bank_limit_rad: float, params: NpfgParams) -> None:
        super().__init__(bank_limit_rad)
        self.params = params
        self._bound_m = INITIAL_TRACK_ERROR_BOUND_M

    @classmethod
    def from_scenario(cls, scn: Scenario) -> NpfgGuidance:
        """Build from ``scn.guidance.npfg``, the airspeed setpoint (nominal airspeed) and the
        aircraft's maximum level-flight airspeed (``envelope.yaml``, :mod:`harness.envelope`;
        the setpoint itself when the aircraft folder has no envelope: no airspeed increase)."""
        from harness.envelope import load_envelope

        g, s = scn.guidance, scn.guidance.npfg
        v_nom = scn.setpoints.airspeed_mps
        v_max = load_envelope(scn.aircraft).max_airspeed_mps
        params = NpfgParams(
            airspeed_nom_mps=v_nom, airspeed_max_mps=v_max if math.isfinite(v_max) else v_nom,
            period_s=s.period_s, damping=s.damping, roll_time_const_s=s.roll_time_const_s,
            period_safety_factor=s.period_safety_factor, period_lb=s.period_lb, period_ub=s.period_ub,
            track_keeping=s.track_keeping, min_groundspeed=s.min_groundspeed,
            wind_excess_regulation=s.wind_excess_regulation, min_groundspeed_mps=s.min_groundspeed_mps,
            track_keeping_groundspeed_max_mps=s.track_keeping_groundspeed_max_mps,
            switch_distance_multiplier=s.switch_distance_multiplier)
        return cls(g.bank_limit_rad, params)

    def reset(self, inp: GuidanceInput) -> None:
        """Back to PX4's initial track-error bound (it sets the first switch distance)."""
        self._bound_m = INITIAL_TRACK_ERROR_BOUND_M

    def switch_distance_m(self) -> float:
        """``switchDistance(500 m)``: ``min(500, bound * NPFG_SW_DST_MLT)`` of the last call, m."""
        return min(SWITCH_DISTANCE_MAX_M, self._bound_m * self.params.switch_distance_multiplier)

    def path_point(self, seg: Line | Arc, p_ne: np.ndarray, v_ne: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, float, str]:
        """``(tangent, closest point, curvature, mode)`` PX4's position controller hands to
        ``guideToPath`` for the segment; mode ``line``, ``point`` (behind a line's start, further
        than the switch distance: straight at the start) or ``loiter``."""
        if isinstance(seg, Line):
            a = np.asarray(seg.start_ne, dtype=float)
            t = seg.tangent_ne
            a_to_p = p_ne - a
            dist_a = float(np.hypot(a_to_p[0], a_to_p[1]))
            if float(np.dot(t, a_to_p)) < -EPSILON and dist_a > self.switch_distance_m():
                return -a_to_p / dist_a, a, 0.0, "point"
            return t, a + float(np.dot(a_to_p, t)) * t, 0.0, "line"
        # the scalar arithmetic on plain floats: the same operations without numpy's cost per
        # scalar (np.hypot stays: math.hypot may differ from it in the last bit)
        c_n, c_e = float(seg.center_ne[0]), float(seg.center_ne[1])
        radius = max(seg.radius_m, MIN_RADIUS_M)
        cp_n, cp_e = float(p_ne[0]) - c_n, float(p_ne[1]) - c_e
        dist = float(np.hypot(cp_n, cp_e))
        if dist < 0.1:  # PX4: the closest point is undefined at the centre
            speed = float(np.hypot(v_ne[0], v_ne[1]))
            u_n, u_e = (float(v_ne[0]) / speed, float(v_ne[1]) / speed) if speed >= 0.1 else (1.0, 0.0)
        else:
            u_n, u_e = cp_n / dist, cp_e / dist
        tangent = np.array([seg.direction * -u_e, seg.direction * u_n])
        return tangent, np.array([c_n + radius * u_n, c_e + radius * u_e]), seg.direction / radius, "loiter"

    def step(self, inp: GuidanceInput) -> GuidanceOutput:
        """Bank and airspeed references for the active segment; wings level at the nominal
        airspeed without one (PX4's ``navigateLevelFlight``)."""
        t0 = time.perf_counter()
        seg = inp.active
        p_ne = inp.state.position_ne
        if not isinstance(seg, (Line, Arc)):
            return GuidanceOutput(bank_ref_rad=0.0, solve_ms=(time.perf_counter() - t0) * 1e3,
                                  airspeed_ref_mps=self.params.airspeed_nom_mps, extras={"mode": "level"})
        v_ne = inp.state.ground_velocity_ne
        tangent, closest, curvature, mode = self.path_point(seg, p_ne, v_ne)
        r = guide_to_path(self.params, p_ne, v_ne, inp.wind_ned_mps[:2], tangent, closest, curvature)
        self._bound_m = r.track_error_bound_m
        bank = self.clamp_bank(math.atan(r.lateral_accel_mps2 / G_MPS2))
        (b_n, b_e), bound = r.bearing_ne, r.track_error_bound_m
        lookahead = np.array([p_ne[0] + bound * b_n, p_ne[1] + bound * b_e])
        extras = {"mode": mode, "lateral_accel_mps2": r.lateral_accel_mps2, "feas": r.feas,
                  "feas_on_track": r.feas_on_track, "track_error_bound_m": r.track_error_bound_m,
                  "adapted_period_s": r.adapted_period_s, "min_groundspeed_ref_mps": r.min_groundspeed_ref_mps}
        return GuidanceOutput(bank_ref_rad=bank, solve_ms=(time.perf_counter() - t0) * 1e3, status="ok",
                              airspeed_ref_mps=r.airspeed_ref_mps, lookahead_ne=lookahead, extras=extras)

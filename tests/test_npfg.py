"""NPFG (``controllers/guidance/npfg.py``, ``docs/guidance.md``): the law against values worked out
by hand from PX4's equations, then flown on the JSBSim Techpod.

The expected numbers are computed in each test from PX4's formulas written out inline (gain
``4 pi zeta / T``, time constant ``T zeta``, track-error bound ``|v_g| T zeta``, look-ahead angle
``pi/2 (e_n - 1)^2``, wind triangle, lateral acceleration ``k_p (v_a x v_ref) / |v_ref|``,
feed-forward ``V_a (1 + w.T / sqrt(V_a^2 - (w x T)^2)) kappa v_g.T``), not with the module's helpers.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_recording import column, read_rrd, temporal_rows

from controllers.guidance.base import GuidanceInput
from controllers.guidance.npfg import NpfgGuidance, NpfgParams, guide_to_path
from harness.campaign.table import RUNS_CSV, read_rows
from harness.cli import main, resolve_scenario_path
from harness.envelope import load_envelope
from harness.frames import G_MPS2
from harness.metrics import compute_metrics
from harness.mission.geometry import CCW, CW, Arc, Line
from harness.outputs import read_timeseries_csv
from harness.plant.state import AircraftState
from harness.runner import RunOptions, airspeed_command, simulate
from harness.scenario import load_scenario

V_NOM, V_MAX = 14.0, 22.0
T_NOM, ZETA = 10.0, 0.7
K_P = 4.0 * math.pi * ZETA / T_NOM  # PX4 pGain at the nominal period, rad/s
TC = T_NOM * ZETA  # PX4 timeConst, s
NORTH_LINE = Line((0.0, 0.0), (1000.0, 0.0))


def params(**kw) -> NpfgParams:
    return NpfgParams(airspeed_nom_mps=V_NOM, airspeed_max_mps=V_MAX, **kw)


def state(n: float, e: float, v_ne: tuple[float, float], wind_ne: tuple[float, float] = (0.0, 0.0)) -> AircraftState:
    """An aircraft at (n, e) with ground velocity v_ne in the given wind (level, 100 m)."""
    air_n, air_e = v_ne[0] - wind_ne[0], v_ne[1] - wind_ne[1]
    heading = math.atan2(air_e, air_n)
    return AircraftState(t_s=0.0, north_m=n, east_m=e, alt_m=100.0, airspeed_mps=math.hypot(air_n, air_e),
                         groundspeed_mps=math.hypot(*v_ne), vn_mps=v_ne[0], ve_mps=v_ne[1], vd_mps=0.0,
                         heading_air_rad=heading, course_rad=math.atan2(v_ne[1], v_ne[0]), bank_rad=0.0,
                         bank_rate_rps=0.0, p_rps=0.0, q_rps=0.0, r_rps=0.0, pitch_rad=0.0, yaw_rad=heading,
                         alpha_rad=0.0, beta_rad=0.0, throttle=0.5, wind_n_mps=wind_ne[0], wind_e_mps=wind_ne[1])


def step(seg, st: AircraftState, bank_limit_deg: float = 35.0, **kw):
    g = NpfgGuidance(math.radians(bank_limit_deg), params(**kw))
    inp = GuidanceInput(0.0, st, np.array([st.wind_n_mps, st.wind_e_mps, 0.0]), seg, None)
    g.reset(inp)
    return g.step(inp)


def test_on_the_line_with_a_heading_error_turns_back_with_the_p_gain():
    chi = math.radians(10.0)
    out = step(NORTH_LINE, state(0.0, 0.0, (14.0 * math.cos(chi), 14.0 * math.sin(chi))))
    # on the path: bearing = tangent (1, 0), reference air velocity 14 (1, 0) (calm, nominal airspeed)
    air = np.array([14.0 * math.cos(chi), 14.0 * math.sin(chi)])
    ref = np.array([14.0, 0.0])
    accel = K_P * (air[0] * ref[1] - air[1] * ref[0]) / 14.0
    assert out.extras["lateral_accel_mps2"] == pytest.approx(accel, rel=1e-9)
    assert out.bank_ref_rad == pytest.approx(math.atan(accel / G_MPS2), rel=1e-9)
    assert math.degrees(out.bank_ref_rad) == pytest.approx(-12.3, abs=0.05)  # turns left, back to north
    assert out.extras["track_error_bound_m"] == pytest.approx(14.0 * TC)
    assert out.extras["adapted_period_s"] == T_NOM  # lower bound 1.5 pi 0.5 / 0.7 = 3.4 s is below 10 s
    assert out.airspeed_ref_mps == pytest.approx(V_NOM)
    np.testing.assert_allclose(out.lookahead_ne, [14.0 * TC, 0.0], atol=1e-9)


def test_far_off_the_line_it_heads_straight_at_the_path():
    out = step(NORTH_LINE, state(0.0, 200.0, (14.0, 0.0)), bank_limit_deg=60.0)
    # |e| = 200 m > bound 14 * 7 = 98 m: normalised error 1, look-ahead angle 0, bearing = toward the
    # path = west (0, -1); reference air velocity 14 (0, -1), 90 deg from the air velocity (14, 0)
    accel = K_P * (14.0 * -14.0 - 0.0 * 0.0) / 14.0
    assert accel == pytest.approx(-12.315, abs=1e-3)
    assert out.extras["lateral_accel_mps2"] == pytest.approx(accel, rel=1e-9)
    assert out.bank_ref_rad == pytest.approx(math.atan(accel / G_MPS2), rel=1e-9)
    np.testing.assert_allclose(out.lookahead_ne, [0.0, 200.0 - 98.0], atol=1e-9)
    # beyond 90 deg of heading error: the largest demand k_p V_a, turning toward the reference
    back = step(NORTH_LINE, state(0.0, 200.0, (-14.0, 1.0)), bank_limit_deg=60.0)
    assert back.extras["lateral_accel_mps2"] == pytest.approx(K_P * math.hypot(14.0, 1.0), rel=1e-9)
    # and within the scenario's bank limit
    assert step(NORTH_LINE, state(0.0, 200.0, (14.0, 0.0))).bank_ref_rad == pytest.approx(-math.radians(35.0))


def test_half_way_in_the_bearing_blends_toward_and_along_the_path():
    r = guide_to_path(params(), np.array([0.0, -49.0]), np.array([14.0, 0.0]), np.zeros(2),
                      np.array([1.0, 0.0]), np.array([0.0, 0.0]), 0.0)
    nte = 49.0 / 98.0
    la = math.pi / 2.0 * (nte - 1.0) ** 2  # look-ahead angle from the normal toward the path
    assert r.signed_track_error_m == pytest.approx(-49.0)  # left of the path
    np.testing.assert_allclose(r.bearing_ne, [math.sin(la), math.cos(la)], atol=1e-12)  # east and north
    assert r.track_proximity == pytest.approx(math.sin(la) ** 2)


def test_crosswind_below_airspeed_crabs_at_the_nominal_airspeed():
    w = (0.0, -8.0)  # 8 m/s toward the west
    out = step(NORTH_LINE, state(0.0, 0.0, (14.0, -8.0), w), bank_limit_deg=45.0)  # nose north, drifting west
    # bearing north; wind x bearing = 0*0 - (-8)*1 = 8; along-bearing airspeed sqrt(14^2 - 8^2)
    ref = np.array([math.sqrt(14.0**2 - 8.0**2), 8.0])
    accel = K_P * (14.0 * ref[1] - 0.0 * ref[0]) / 14.0
    assert out.extras["lateral_accel_mps2"] == pytest.approx(accel, rel=1e-9)
    assert out.extras["feas"] == 1.0 and out.extras["feas_on_track"] == 1.0  # 14 - 8 > 1.5 m/s buffer
    assert out.airspeed_ref_mps == pytest.approx(V_NOM)  # hypot(5, 8) < 14: nominal airspeed suffices
    # the buffer: with 13.25 m/s of crosswind, 0.75 m/s short of the airspeed, feasibility is sin^2(pi/4)
    r = guide_to_path(params(), np.zeros(2), np.array([14.0, -13.25]), np.array([0.0, -13.25]),
                      np.array([1.0, 0.0]), np.zeros(2), 0.0)
    assert r.feas == pytest.approx(math.sin(math.pi / 4.0) ** 2)


def test_headwind_above_airspeed_raises_the_airspeed_for_the_minimum_ground_speed():
    w = (-15.4, 0.0)  # 1.1 x the airspeed, straight against the path
    out = step(NORTH_LINE, state(0.0, 0.0, (14.0 - 15.4, 0.0), w))  # nose north, going backwards
    # wind . bearing = -15.4 < 0 and |w| > V_a: feasibility 0; minimum forward ground speed 5 m/s
    # (FW_GND_SPD_MIN) needs hypot(5 + 15.4, 0) = 20.4 m/s <= 22: that airspeed, along the bearing
    assert out.extras["feas"] == 0.0
    assert out.extras["min_groundspeed_ref_mps"] == 5.0
    assert out.airspeed_ref_mps == pytest.approx(5.0 + 15.4)
    assert out.bank_ref_rad == pytest.approx(0.0, abs=1e-12)
    assert out.extras["track_error_bound_m"] == pytest.approx(1.4 * TC)  # |v_g| = 1.4 m/s
    # 1.3 x the airspeed: 5 + 18.2 > 22, the bearing is still feasible at 22: the maximum airspeed
    assert step(NORTH_LINE, state(0.0, 0.0, (14.0 - 18.2, 0.0), (-18.2, 0.0))).airspeed_ref_mps == pytest.approx(V_MAX)
    # without wind-excess regulation the reference stays nominal
    assert step(NORTH_LINE, state(0.0, 0.0, (-1.4, 0.0), w), wind_excess_regulation=False).airspeed_ref_mps == \
        pytest.approx(V_NOM)


def test_without_ground_speed_demands_excess_wind_is_regulated_not_overcome():
    # 15.4 m/s headwind, no minimum ground speed, no track keeping: infeasible at 14 m/s, feasible at
    # 22 m/s, wind against the bearing: hold zero ground velocity, the air velocity -w (into the wind)
    out = step(NORTH_LINE, state(0.0, 0.0, (-1.4, 0.0), (-15.4, 0.0)), min_groundspeed=False, track_keeping=False)
    assert out.airspeed_ref_mps == pytest.approx(15.4)
    assert out.bank_ref_rad == pytest.approx(0.0, abs=1e-12)  # nose already into the wind
    # a wind from ahead-left: the reference turns the nose into it (right turn for a wind toward south-west)
    out = step(NORTH_LINE, state(0.0, 0.0, (14.0 - 12.0, -9.0), (-12.0, -9.0)), min_groundspeed=False,
               track_keeping=False)
    ref = np.array([12.0, 9.0])
    assert out.airspeed_ref_mps == pytest.approx(15.0)
    assert out.extras["lateral_accel_mps2"] == pytest.approx(K_P * (14.0 * ref[1] - 0.0 * ref[0]) / 15.0, rel=1e-9)


def test_wind_above_the_maximum_airspeed_uses_the_run_away_mitigation():
    w = np.array([-15.0, -20.0])  # 25 m/s from the north-east: more than the 22 m/s maximum
    st = state(0.0, 0.0, (14.0 - 15.0, -20.0), (w[0], w[1]))  # nose north
    out = step(NORTH_LINE, st, bank_limit_deg=60.0)
    # bearing north b = (1, 0): w x b = 20 < 22 but w . b < 0 and |w| > 22: infeasible even at 22 m/s;
    # mitigation: normalise(sqrt(|w|^2 - V_max^2) b - w) V_max
    k = math.sqrt(25.0**2 - 22.0**2)
    v = np.array([k, 0.0]) - w
    ref = v / np.linalg.norm(v) * 22.0
    air = np.array([14.0, 0.0])
    accel = K_P * (air[0] * ref[1] - air[1] * ref[0]) / 22.0
    assert out.airspeed_ref_mps == pytest.approx(22.0)
    assert out.extras["lateral_accel_mps2"] == pytest.approx(accel, rel=1e-9)


def test_track_keeping_adds_ground_speed_when_the_path_is_infeasible_off_track():
    # 30 m left of the line, headwind 15.4: feasibility 0; the track-keeping demand is
    # NPFG_GSP_MAX_TK * clamp(e_n / 0.5, 0, 1) with e_n = 30 / (|v_g| T zeta)
    r = guide_to_path(params(min_groundspeed_mps=0.0), np.array([0.0, -30.0]), np.array([-1.4, 0.0]),
                      np.array([-15.4, 0.0]), np.array([1.0, 0.0]), np.zeros(2), 0.0)
    assert r.feas_on_track == 0.0
    nte = min(1.0, 30.0 / (1.4 * TC))
    assert r.min_groundspeed_ref_mps == pytest.approx(5.0 * min(1.0, nte / 0.5))


def test_on_a_calm_arc_the_feed_forward_holds_the_turn():
    arc = Arc((0.0, 0.0), 60.0, CW)
    out = step(arc, state(60.0, 0.0, (0.0, 14.0)))  # on the circle, north of the centre, flying east
    # feed-forward V_a (1 + 0) kappa v_g.T = 14 * 14 / 60, full (proximity 1, feasibility 1), no feedback
    accel = 14.0 * 14.0 / 60.0
    assert out.extras["lateral_accel_mps2"] == pytest.approx(accel, rel=1e-9)
    assert out.bank_ref_rad == pytest.approx(math.atan(accel / G_MPS2), rel=1e-9)
    assert math.degrees(out.bank_ref_rad) == pytest.approx(18.42, abs=0.01)


def test_on_an_arc_in_headwind_the_feed_forward_uses_the_ground_speed_and_the_period_bounds():
    arc = Arc((0.0, 0.0), 60.0, CW)
    st = state(60.0, 0.0, (0.0, 9.0), (0.0, -5.0))  # nose east at 14 m/s into 5 m/s: 9 m/s over ground
    r = guide_to_path(params(period_s=100.0), np.array([60.0, 0.0]), np.array([0.0, 9.0]), np.array([0.0, -5.0]),
                      np.array([0.0, 1.0]), np.array([60.0, 0.0]), 1.0 / 60.0)
    # speed ratio 1 + w.T / sqrt(V_a^2 - (w x T)^2) = 1 - 5/14, times V_a kappa v_g.T: = v_g^2 / R
    assert r.lateral_accel_ff_mps2 == pytest.approx(14.0 * (1.0 - 5.0 / 14.0) * 9.0 / 60.0, rel=1e-9)
    assert r.lateral_accel_ff_mps2 == pytest.approx(81.0 / 60.0, rel=1e-9)
    # period upper bound 4 pi zeta / (V_a kappa * wind factor), wind factor 2 (1 - sqrt(1 - w / V_a)),
    # taken at 100 s nominal (on the track: proximity 1)
    wind_factor = 2.0 * (1.0 - math.sqrt(1.0 - 5.0 / 14.0))
    assert r.adapted_period_s == pytest.approx(4.0 * math.pi * ZETA / (14.0 / 60.0 * wind_factor), rel=1e-9)
    # the curved-path lower bound 1.5 * 4 pi tau zeta = 6.6 s lifts a 5 s nominal period
    r5 = guide_to_path(params(period_s=5.0), np.array([60.0, 0.0]), np.array([0.0, 9.0]), np.array([0.0, -5.0]),
                       np.array([0.0, 1.0]), np.array([60.0, 0.0]), 1.0 / 60.0)
    assert r5.adapted_period_s == pytest.approx(1.5 * 4.0 * math.pi * 0.5 * ZETA, rel=1e-9)
    out = step(arc, st)
    assert out.extras["lateral_accel_mps2"] == pytest.approx(81.0 / 60.0, rel=1e-9)  # no heading error


def test_behind_a_line_start_it_flies_at_the_start_first():
    g = NpfgGuidance(math.radians(35.0), params())
    st = state(-500.0, 100.0, (14.0, 0.0))
    inp = GuidanceInput(0.0, st, np.zeros(3), NORTH_LINE, None)
    g.reset(inp)
    out = g.step(inp)
    assert out.extras["mode"] == "point"  # 510 m behind, beyond the switch distance 0.32 * 212.13 m
    to_start = np.array([500.0, -100.0]) / math.hypot(500.0, 100.0)
    np.testing.assert_allclose(out.lookahead_ne, [-500.0, 100.0] + 14.0 * TC * to_start, atol=1e-9)


def test_the_switch_distance_comes_from_the_previous_calls_track_error_bound():
    # PX4 navigateWaypoints asks switchDistance(500) = min(500, NPFG_SW_DST_MLT * track_error_bound_)
    # before guideToPath runs: the bound of the previous call (212.13 m before the first one)
    g = NpfgGuidance(math.radians(35.0), params())
    st = state(-40.0, 30.0, (14.0, 0.0))  # 50 m from the start, behind it and 30 m right of the line
    inp = GuidanceInput(0.0, st, np.zeros(3), NORTH_LINE, None)
    g.reset(inp)
    assert g.switch_distance_m() == pytest.approx(0.32 * 212.13)
    first = g.step(inp)
    assert first.extras["mode"] == "line"  # 50 m < 67.9 m: the line itself, e = +30 m
    nte = 30.0 / (14.0 * TC)
    la = math.pi / 2.0 * (nte - 1.0) ** 2
    bearing = math.cos(la) * np.array([0.0, -1.0]) + math.sin(la) * np.array([1.0, 0.0])
    np.testing.assert_allclose(first.lookahead_ne, np.array([-40.0, 30.0]) + 14.0 * TC * bearing, atol=1e-9)
    assert g.switch_distance_m() == pytest.approx(0.32 * 14.0 * TC)  # 31.4 m now
    second = g.step(inp)
    assert second.extras["mode"] == "point"  # 50 m > 31.4 m: straight at the start, (40, -30) / 50
    np.testing.assert_allclose(second.lookahead_ne, np.array([-40.0, 30.0]) + 14.0 * TC * np.array([0.8, -0.6]),
                               atol=1e-9)


def test_a_counter_clockwise_loiter_turns_left_and_the_curvature_follows_the_offset():
    # PX4 navigateLoiter: tangent = dir * (-u_e, u_n), curvature dir / R, dir = -1 counter-clockwise
    ccw = Arc((0.0, 0.0), 60.0, CCW)
    out = step(ccw, state(60.0, 0.0, (0.0, -14.0)))  # north of the centre, flying west
    accel = -14.0 * 14.0 / 60.0
    assert out.extras["lateral_accel_mps2"] == pytest.approx(accel, rel=1e-9)
    assert out.bank_ref_rad == pytest.approx(math.atan(accel / G_MPS2), rel=1e-9)
    assert math.degrees(out.bank_ref_rad) == pytest.approx(-18.42, abs=0.01)  # banks left
    # lateralAccelFF at the closest point: kappa / max(1 - kappa e, |kappa| 0.5 m), e = T x (p - d)
    g = NpfgGuidance(math.radians(35.0), params())
    for arc, n, v_e, e_expected, radius_there in [
            (Arc((0.0, 0.0), 60.0, CW), 70.0, 14.0, -10.0, 70.0),  # outside a clockwise circle: left of it
            (Arc((0.0, 0.0), 60.0, CW), 50.0, 14.0, 10.0, 50.0),  # inside: right of it
            (ccw, 70.0, -14.0, 10.0, 70.0)]:  # outside a counter-clockwise circle: right of it
        p, v = np.array([n, 0.0]), np.array([0.0, v_e])
        t, d, kappa, mode = g.path_point(arc, p, v)
        assert mode == "loiter" and kappa == arc.direction / 60.0
        np.testing.assert_allclose(t, [0.0, arc.direction * 1.0], atol=1e-12)
        np.testing.assert_allclose(d, [60.0, 0.0], atol=1e-12)
        r = guide_to_path(params(), p, v, np.zeros(2), t, d, kappa)
        assert r.signed_track_error_m == pytest.approx(e_expected)
        assert r.lateral_accel_ff_mps2 == pytest.approx(arc.direction * 14.0 * 14.0 / radius_there, rel=1e-9)


def test_at_a_loiter_centre_the_closest_point_is_ahead_of_the_ground_velocity():
    g = NpfgGuidance(math.radians(35.0), params())
    arc = Arc((0.0, 0.0), 60.0, CW)
    t, d, _, _ = g.path_point(arc, np.array([0.05, 0.0]), np.array([0.0, 14.0]))  # moving east
    np.testing.assert_allclose(d, [0.0, 60.0], atol=1e-12)
    np.testing.assert_allclose(t, [-1.0, 0.0], atol=1e-12)  # clockwise at the east point: south
    _, d, _, _ = g.path_point(arc, np.array([0.05, 0.0]), np.array([0.0, 0.05]))  # (almost) still
    np.testing.assert_allclose(d, [60.0, 0.0], atol=1e-12)  # PX4: the north point


def test_the_period_lower_bound_blends_with_on_track_feasibility_and_track_proximity():
    # 13.25 m/s across the tangent of a clockwise 60 m circle: feas_on_track = sin^2(pi/4) = 0.5
    w = np.array([13.25, 0.0])
    air_e = math.sqrt(14.0**2 - 13.25**2)
    v = np.array([0.0, air_e])  # nose crabbed into the wind, ground velocity along the tangent (east)
    tau, sf = 0.5, 1.5
    lb_straight = sf * math.pi * tau / ZETA
    lb_curved = sf * (4.0 * math.pi * tau * ZETA * 0.5 + 0.5 * math.pi * tau / ZETA)  # periodLowerBound
    r = guide_to_path(params(period_s=1.0), np.array([60.0, 0.0]), v, w, np.array([0.0, 1.0]),
                      np.array([60.0, 0.0]), 1.0 / 60.0)
    assert r.feas_on_track == pytest.approx(0.5)
    assert r.adapted_period_s == pytest.approx(lb_curved, rel=1e-9)  # on the track: the curved bound
    # 5 m outside: the curved part ramped in with the track proximity at the straight bound's time constant
    r5 = guide_to_path(params(period_s=1.0), np.array([65.0, 0.0]), v, w, np.array([0.0, 1.0]),
                       np.array([60.0, 0.0]), 1.0 / 60.0)
    nte = 5.0 / (air_e * lb_straight * ZETA)
    prox = math.sin(math.pi / 2.0 * (nte - 1.0) ** 2) ** 2
    assert 0.0 < prox < 1.0
    assert r5.adapted_period_s == pytest.approx(lb_curved * prox + (1.0 - prox) * lb_straight, rel=1e-9)


def test_a_crosswind_beyond_the_airspeed_with_a_tailwind_part_takes_the_least_airspeed():
    # w = (6, -16) on a north line: w x b = 16 > 14 (infeasible at nominal, feasible at 22), w . b = 6
    # above the 5 m/s minimum: refAirVelocity's "right angle to the bearing" air velocity (0, 16)
    out = step(NORTH_LINE, state(0.0, 0.0, (14.0 + 6.0, -16.0), (6.0, -16.0)), bank_limit_deg=60.0)
    ref = np.array([0.0, 16.0])
    assert out.airspeed_ref_mps == pytest.approx(16.0)
    assert out.extras["feas"] == 0.0
    assert out.extras["lateral_accel_mps2"] == pytest.approx(K_P * (14.0 * ref[1] - 0.0 * ref[0]) / 16.0, rel=1e-9)


def test_the_track_keeping_demand_grows_with_the_track_error_up_to_half_the_bound():
    # 2 m left of the line in a 15.4 m/s headwind, |v_g| = 1.4 m/s: bound 1.4 * 7 = 9.8 m, e_n = 0.204;
    # infeasible bearing (feas 0): demand NPFG_GSP_MAX_TK * e_n / 0.5
    r = guide_to_path(params(min_groundspeed_mps=0.0), np.array([0.0, -2.0]), np.array([-1.4, 0.0]),
                      np.array([-15.4, 0.0]), np.array([1.0, 0.0]), np.zeros(2), 0.0)
    assert r.feas == 0.0 and r.normalized_track_error == pytest.approx(2.0 / 9.8)
    assert r.min_groundspeed_ref_mps == pytest.approx(5.0 * (2.0 / 9.8) / 0.5)
    # and the airspeed for it along the bearing (east toward the path, north along it): hypot(demand - w.b, w x b)
    la = math.pi / 2.0 * (2.0 / 9.8 - 1.0) ** 2
    b = np.array([math.sin(la), math.cos(la)])
    np.testing.assert_allclose(r.bearing_ne, b, atol=1e-12)
    w_dot_b, w_cross_b = -15.4 * b[0] + 0.0 * b[1], -15.4 * b[1] - 0.0 * b[0]  # w_n b_e - w_e b_n
    assert r.airspeed_ref_mps == pytest.approx(math.hypot(r.min_groundspeed_ref_mps - w_dot_b, w_cross_b))


def test_airspeed_command_is_clamped_to_the_envelope():
    env = load_envelope("techpod")
    assert airspeed_command(math.nan, 14.0, env) == 14.0
    assert airspeed_command(30.0, 14.0, env) == env.max_airspeed_mps == 22.0
    assert airspeed_command(3.0, 14.0, env) == env.stall_airspeed_mps
    assert airspeed_command(17.5, 14.0, env) == 17.5


# --------------------------------------------------------------------------- JSBSim
def fly(name: str, *overrides: str, guidance=None):
    scn = load_scenario(resolve_scenario_path(name), ["guidance.controller=npfg", *overrides])
    res = simulate(scn, guidance=guidance, options=RunOptions(progress=False))
    assert res.completed, res.failure
    return res, compute_metrics(res)


@pytest.mark.parametrize("name", ["line_calm", "circle_calm"])
def test_npfg_calm_line_and_circle_settle_below_1m(name):
    res, m = fly(name)
    assert m["knowledge"] == "estimated"
    assert m["xtrack_rms_settled_m"] < 1.0
    assert len(res.lookahead) == m["rows"]
    np.testing.assert_allclose(res.columns["airspeed_ref_mps"], 14.0)  # calm: nominal airspeed throughout


@pytest.mark.parametrize("name", ["box", "dubins_5wp"])
def test_npfg_box_and_dubins_complete_every_segment(name):
    res, m = fly(name)
    assert m["segments_completed"] >= len(res.path)
    assert set(np.unique(res.columns["segment"]).astype(int)) == set(range(len(res.path)))


class _Recorder(NpfgGuidance):
    """NPFG that remembers the airspeed reference of each call."""

    def step(self, inp):
        out = super().step(inp)
        self.refs.append(out.airspeed_ref_mps)
        return out


def test_npfg_airspeed_reference_reaches_tecs_in_a_headwind_above_airspeed():
    scn = load_scenario(resolve_scenario_path("line_calm"),
                        ["guidance.controller=npfg", "knowledge=truth", "wind.steady.north_mps=-15.4", "duration_s=40"])
    g = _Recorder.from_scenario(scn)
    g.refs = []
    res = simulate(scn, guidance=g, options=RunOptions(progress=False))
    assert res.completed, res.failure
    c = res.columns
    np.testing.assert_array_equal(c["airspeed_ref_mps"], np.clip(g.refs, 9.3, 22.0))
    late = c["t_s"] >= 30.0
    assert np.all(np.abs(c["airspeed_ref_mps"][late] - 20.4) < 0.05)  # 5 m/s over ground into 15.4 m/s
    assert np.all(c["airspeed_mps"][late] > 19.8)  # TECS flies it: the aircraft makes headway
    assert np.all(c["groundspeed_mps"][late] > 4.3) and c["north_m"][-1] > c["north_m"][late][0] + 40.0
    assert compute_metrics(res)["airspeed_ref_max_mps"] == pytest.approx(float(np.max(c["airspeed_ref_mps"])))


def test_cli_run_records_the_lookahead_point_and_the_airspeed_reference(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "line_calm", "--controller", "npfg", "--duration", "8", "--out", str(out),
                 "--set", "knowledge=truth", "--no-progress"]) == 0
    c = read_timeseries_csv(out / "timeseries.csv")
    ents = read_rrd(out / "run.rrd")
    la = ents["world/npfg/lookahead"]
    assert temporal_rows(la) == len(c["t_s"])
    pts = np.array([p[0] for p in column(la["temporal"], "Points3D:positions")])  # [east, north, alt]
    # one track-error bound ahead of the aircraft: |v_g| * period * damping on a calm line, with the
    # gains the run says it flew (the aircraft's tuned ones)
    gains = json.loads((out / "metrics.json").read_text())["guidance_gains"]
    assert gains["source"] == "tuned"
    dist = np.hypot(pts[:, 0] - c["east_m"], pts[:, 1] - c["north_m"])
    np.testing.assert_allclose(dist, c["groundspeed_mps"] * gains["period_s"] * gains["damping"], rtol=1e-5)
    right = c["east_m"] > 5.0  # it starts 30 m east of the line: while east of it, the point leads west
    assert right.sum() > 20 and np.all(pts[right, 0] < c["east_m"][right])
    ref = ents["energy/airspeed_ref_mps"]["temporal"]
    np.testing.assert_allclose(np.concatenate(column(ref, "Scalars:scalars")), c["airspeed_ref_mps"])
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controller"] == "npfg" and metrics["airspeed_ref_mean_mps"] == 14.0


def test_compare_and_a_campaign_fly_npfg_beside_the_others(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "line_crosswind", "--controllers", "l1,npfg", "--duration", "4", "--out", str(out),
                 "--no-progress"]) == 0
    doc = json.loads((out / "compare.json").read_text())
    assert doc["controllers"] == ["l1", "npfg"] and doc["metrics"]["npfg"]["completed"] is True
    ents = read_rrd(out / "compare.rrd")
    assert temporal_rows(ents["npfg/world/npfg/lookahead"]) == doc["metrics"]["npfg"]["rows"]
    assert not any("lookahead" in e for e in ents if e.startswith("l1/"))  # L1 returns no point

    camp = tmp_path / "three.yaml"
    camp.write_text("name: three\ndescription: the three laws on a short crosswind line\n"
                    "scenarios: [examples/line_crosswind]\ncontrollers: [l1, npfg, nmpc]\n"
                    "set: {duration_s: 4, metrics.settle_s: 2}\nseeds: [1]\n")
    sweep = tmp_path / "sweep"
    assert main(["sweep", str(camp), "--jobs", "1", "--out", str(sweep), "--no-progress"]) == 0
    _, rows = read_rows(sweep / RUNS_CSV)
    assert sorted(r["controller"] for r in rows) == ["l1", "nmpc", "npfg"]
    assert {r["status"] for r in rows} == {"completed"}
    npfg = next(r for r in rows if r["controller"] == "npfg")
    assert float(npfg["airspeed_ref_max_mps"]) == pytest.approx(14.0)  # 8 m/s crosswind: the nominal airspeed suffices


class _Overspeed(NpfgGuidance):
    """NPFG asking for more airspeed than the aircraft has (to see the run loop's clamp)."""

    def step(self, inp):
        out = super().step(inp)
        out.airspeed_ref_mps = 30.0
        return out


def test_an_airspeed_reference_beyond_the_envelope_reaches_tecs_clamped():
    scn = load_scenario(resolve_scenario_path("line_calm"), ["guidance.controller=npfg", "duration_s=20"])
    res = simulate(scn, guidance=_Overspeed.from_scenario(scn), options=RunOptions(progress=False))
    assert res.completed, res.failure
    c = res.columns
    np.testing.assert_array_equal(c["airspeed_ref_mps"], 22.0)  # envelope.yaml max_airspeed_mps
    assert c["airspeed_mps"][0] == pytest.approx(14.0, abs=0.1) and c["airspeed_mps"][-1] > 19.0
    assert np.max(c["airspeed_mps"]) < 22.5

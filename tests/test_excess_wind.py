"""Wind stronger than the airspeed: the NMPC's excess-wind formulation and L1's guard.

Model-level checks of the direction and cross-track terms (identical to the paper's
in wind 3 m/s or more below the airspeed; well conditioned at low ground speed; finite
and continuous through zero ground speed and through the heading wrap), then flights on
the kinematic plant and on JSBSim at 0.95x, 1.1x and 1.3x the airspeed (docs/results.md,
wind stronger than the airspeed).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from controllers.guidance.l1 import L1Guidance
from controllers.guidance.nmpc.model import (
    COURSE_GROUNDSPEED_HIGH_MPS,
    IP_XS_BOUND,
    NX,
    desired_air_velocity_sym,
    export_lateral_model,
    model_params,
)
from harness.cli import resolve_scenario_path
from harness.metrics import compute_metrics
from harness.mission.geometry import Arc, Line
from harness.runner import RunOptions, simulate
from harness.scenario import load_scenario

MODEL = export_lateral_model()
ROLL = (13.48, 6.577, 13.97)
V = 14.0
LINE_N = Line((0.0, 0.0), (3000.0, 0.0))
LOITER = Arc((0.0, 0.0), 60.0, 1)
F_Y = MODEL.f_out
F_JAC = ca.Function("jac_y", [MODEL.x, MODEL.u, MODEL.p], [ca.jacobian(MODEL.y, MODEL.x)])
F_AIR = (lambda b, w, v: ca.Function("air", [b, w, v], [ca.vertcat(*desired_air_velocity_sym(
    b[0], b[1], w[0], w[1], v))]))(ca.SX.sym("b", 2), ca.SX.sym("w", 2), ca.SX.sym("v"))


def params(seg, wind, bound_m: float = 20.0) -> np.ndarray:
    return model_params(V, np.asarray(wind, dtype=float), *ROLL, 0.0, 35.0, seg, None,
                        excess_wind_bound_m=bound_m)


def y_of(x, p) -> np.ndarray:
    return np.asarray(F_Y(x, [0.1], p)).reshape(-1)


# --------------------------------------------------------------------------- model
@settings(max_examples=60, deadline=None)
@given(n=st.floats(-300, 300), e=st.floats(-300, 300), xi=st.floats(-math.pi, math.pi),
       mu=st.floats(-0.6, 0.6), wind_speed=st.floats(0.0, V - COURSE_GROUNDSPEED_HIGH_MPS),
       wind_dir=st.floats(-math.pi, math.pi), seg=st.sampled_from([LINE_N, LOITER]))
def test_same_as_the_paper_3_mps_below_the_airspeed(n, e, xi, mu, wind_speed, wind_dir, seg) -> None:
    """Wind 3 m/s or more below the airspeed (every ground speed >= 3 m/s): the outputs and their
    Jacobian are the paper formulation's, bit for bit."""
    wind = (wind_speed * math.cos(wind_dir), wind_speed * math.sin(wind_dir))
    x = [n, e, mu, xi, 0.05, 0.0]
    p_on, p_off = params(seg, wind), params(seg, wind, bound_m=0.0)
    assert p_off[IP_XS_BOUND] == 0.0 and p_on[IP_XS_BOUND] == 20.0
    np.testing.assert_array_equal(y_of(x, p_on), y_of(x, p_off))
    np.testing.assert_array_equal(np.asarray(F_JAC(x, [0.1], p_on)), np.asarray(F_JAC(x, [0.1], p_off)))


def heading_sweep(p, center_rad: float, half_width_rad: float, n: int = 4001):
    """e_chi and its heading derivative along headings ``center +- half_width`` at (50, 0)."""
    xis = center_rad + np.linspace(-half_width_rad, half_width_rad, n)
    e_chi = np.array([y_of([50.0, 0.0, 0.0, xi, 0.0, 0.0], p)[1] for xi in xis])
    d_e_chi = np.array([np.asarray(F_JAC([50.0, 0.0, 0.0, xi, 0.0, 0.0], [0.1], p))[1, 3] for xi in xis])
    return xis, e_chi, d_e_chi


@settings(max_examples=40, deadline=None)
@given(xi=st.floats(-math.pi, math.pi), ratio=st.floats(0.0, 1.4), wind_dir=st.floats(-math.pi, math.pi))
def test_paper_course_error_when_turned_off(xi, ratio, wind_dir) -> None:
    """`excess_wind: false` (bound 0): e_chi is the paper's wrapped course error in every wind."""
    wind = (ratio * V * math.cos(wind_dir), ratio * V * math.sin(wind_dir))
    vg = (V * math.cos(xi) + wind[0], V * math.sin(xi) + wind[1])
    assume(math.hypot(*vg) > 1e-3)
    e_chi = y_of([0.0, 0.0, 0.0, xi, 0.0, 0.0], params(LINE_N, wind, bound_m=0.0))[1]
    # northbound line, on it (k_chi = 0 here): chi_d = 0
    assert e_chi == pytest.approx(-math.atan2(vg[1], vg[0]), abs=1e-12)


@pytest.mark.parametrize("ratio", [0.9, 0.95])
def test_direction_term_well_conditioned_at_low_ground_speed(ratio: float) -> None:
    """Headwind of 0.9x / 0.95x the airspeed on a northbound line, heading about north (ground
    speed 1.4 / 0.7 m/s): the paper's course error turns V / |v_g| = 10 / 20 times faster than the
    heading, so a wind error of 0.5 m/s moves it by 20-40 deg. Near the reference heading the
    excess-wind term's gain stays that of the heading error; it vanishes at the same heading and
    keeps its sign on either side (the hand-over to the course error is monotone)."""
    wind = (-ratio * V, 0.0)
    _, old, d_old = heading_sweep(params(LINE_N, wind, bound_m=0.0), 0.0, 0.3, n=601)
    xis, new, d_new = heading_sweep(params(LINE_N, wind), 0.0, 0.3, n=601)
    assert abs(d_old[300]) > 0.99 / (1.0 - ratio)  # V / |v_g| at xi = 0
    assert abs(d_new[300]) < 2.0  # unit gain of the heading error, plus the course error's share
    near = np.abs(xis) <= 0.05  # +-3 deg about it
    assert np.abs(d_new[near]).mean() < 0.5 * np.abs(d_old[near]).mean()
    assert old[300] == 0.0 and abs(new[300]) < 1e-12  # both vanish heading north
    assert np.all(np.diff(new) < 0.0)  # strictly decreasing: one zero, no sign flips


def test_direction_term_is_finite_and_continuous_through_zero_ground_speed() -> None:
    """Wind = airspeed from ahead on a northbound line: heading north the ground velocity is zero.

    The paper's course error jumps by about pi there (its derivative is unbounded); the
    excess-wind term stays finite and continuous, and so does its derivative's size."""
    wind = (-V, 0.0)  # blowing south at the airspeed
    step = 2 * 0.2 / 4000
    _, old, _ = heading_sweep(params(LINE_N, wind, bound_m=0.0), 0.0, 0.2)
    assert np.abs(np.diff(old)).max() > 1.5 and old[0] - old[-1] > 3.0  # the singularity it crosses
    xis, new, d_new = heading_sweep(params(LINE_N, wind), 0.0, 0.2)
    assert np.all(np.isfinite(new)) and np.all(np.isfinite(d_new))
    assert np.abs(np.diff(new)).max() < 2.0 * step  # |d e_chi / d xi| <= 2 along the sweep
    assert np.abs(d_new).max() < 2.0
    assert np.abs(new[np.argmin(np.abs(xis))]) < 1e-9  # heading into the wind: on reference


def test_gauss_newton_terms_do_not_flip_where_the_heading_wraps() -> None:
    """1.3x the airspeed, heading sweeps through the reference + pi: r^2, r r' and r'^2 stay continuous."""
    wind = (0.0, -1.3 * V)  # from the east; northbound line
    p = params(LINE_N, wind)
    a = np.asarray(F_AIR([1.0, 0.0], wind, V)).reshape(-1)
    xi_ref = math.atan2(a[1], a[0])
    _, r, dr = heading_sweep(p, xi_ref + math.pi, 0.05)
    assert np.sign(r[0]) != np.sign(r[-1])  # the residual itself changes sign across the wrap
    for g in (r * r, r * dr, dr * dr):
        assert np.abs(np.diff(g)).max() < 1e-3


def test_desired_air_velocity_npfg_cases() -> None:
    """Upwind bearing in excess wind: into the wind; feasible bearing: the wind triangle."""
    w = np.array([0.0, -1.1 * V])
    a = np.asarray(F_AIR([0.0, 1.0], w, V)).reshape(-1)  # bearing east, straight upwind
    np.testing.assert_allclose(a, [0.0, V], atol=1e-9)
    b = np.array([math.cos(2.5), math.sin(2.5)])  # south-east, into a 10 m/s wind from the east
    a = np.asarray(F_AIR(b, [0.0, -10.0], V)).reshape(-1)
    g = a + [0.0, -10.0]
    assert np.linalg.norm(a) == pytest.approx(V)
    assert g[0] * b[1] - g[1] * b[0] == pytest.approx(0.0, abs=1e-9) and g @ b > 0  # along b
    # continuous where the bearing leaves the reachable cone (half-angle asin(V/W) about
    # downwind); the wind triangle's ground speed has a square-root slope at the edge
    half = math.asin(1 / 1.1)
    for side in (-1.0, 1.0):
        gaps = []
        for d in (1e-6, 1e-12):
            inside, outside = (np.array([math.cos(-math.pi / 2 + side * (half + dd)),
                                         math.sin(-math.pi / 2 + side * (half + dd))]) for dd in (-d, d))
            gaps.append(np.linalg.norm(np.asarray(F_AIR(inside, w, V)) - np.asarray(F_AIR(outside, w, V))))
        assert gaps[1] < 1e-4 and gaps[1] < 1e-2 * gaps[0]


@settings(max_examples=40, deadline=None)
@given(n=st.floats(-500, 500), e=st.floats(-500, 500), xi=st.floats(-math.pi, math.pi),
       ratio=st.floats(0.85, 1.4), wind_dir=st.floats(-math.pi, math.pi), seg=st.sampled_from([LINE_N, LOITER]))
def test_outputs_and_jacobian_finite_in_strong_wind(n, e, xi, ratio, wind_dir, seg) -> None:
    # at a loiter's centre the path tangent itself is undefined (any formulation)
    assume(seg is LINE_N or math.hypot(n, e) > 1.0)
    wind = (ratio * V * math.cos(wind_dir), ratio * V * math.sin(wind_dir))
    x = [n, e, 0.2, xi, 0.0, 0.0]
    p = params(seg, wind)
    assert np.all(np.isfinite(y_of(x, p)))
    assert np.all(np.isfinite(np.asarray(F_JAC(x, [0.1], p))))
    assert len(x) == NX


def test_l1_finite_at_zero_ground_speed() -> None:
    """L1 floors the ground speed (0.1 m/s, as PX4): a zero or tiny ground velocity gives a finite bank."""
    g = L1Guidance(math.radians(35.0))
    for v in ((0.0, 0.0), (1e-12, 0.0), (0.0, -1e-300), (1e-8, 1e-8)):
        for pos in ((0.0, 0.0), (100.0, 0.0), (0.0, 60.0), (60.0, 0.0)):
            va, pa = np.array(v), np.array(pos)
            assert math.isfinite(g.line_accel(np.zeros(2), np.array([100.0, 0.0]), pa, va))
            assert math.isfinite(g.loiter_accel(np.zeros(2), 60.0, 1, pa, va))


# --------------------------------------------------------------------------- flights
CASES = {  # name -> (scenario, overrides); 40 s each
    "loiter": ("loiter_excess_wind", ()),
    "line_across": ("line_crosswind", ("wind.steady.from_deg=90",)),  # northbound line, wind from the east
    "line_into": ("line_crosswind", ("wind.steady.from_deg=0",)),     # wind from ahead
}


def fly(case: str, ratio: float, controller: str, *extra: str):
    name, overrides = CASES[case]
    scn = load_scenario(resolve_scenario_path(name), [
        f"guidance.controller={controller}", f"wind.steady.speed_mps={ratio * V}", "duration_s=40",
        "metrics.settle_s=20", *overrides, *extra])
    res = simulate(scn, options=RunOptions(progress=False))
    return res, compute_metrics(res)


def drift_rate_mps(res) -> float:
    """Growth of |e_t| over the last 15 s, m/s (least squares)."""
    t, e = res.columns["t_s"], np.abs(res.columns["xtrack_m"])
    m = t >= t[-1] - 15.0
    return float(np.polyfit(t[m], e[m], 1)[0])


def check_nmpc(res, m, case: str, ratio: float) -> None:
    assert res.completed, res.failure
    assert m["solver_failures"] == 0
    assert np.all(np.isfinite(res.columns["bank_ref_rad"]))
    assert m["bank_ref_step_mean_deg"] < 2.0, m["bank_ref_step_mean_deg"]
    least = (ratio - 1.0) * V  # heading straight into the wind
    if case == "line_into":  # holds the line while blown backwards along it
        assert m["xtrack_max_settled_m"] < 1.0
    else:  # drifts no faster than the least drift there is (+10 %)
        assert drift_rate_mps(res) < 1.1 * least + 0.1, drift_rate_mps(res)


@pytest.mark.parametrize("ratio", [1.1, 1.3])
@pytest.mark.parametrize("case", sorted(CASES))
def test_nmpc_kinematic_excess_wind(case: str, ratio: float) -> None:
    res, m = fly(case, ratio, "nmpc", "plant=kinematic")
    check_nmpc(res, m, case, ratio)


def test_paper_formulation_oscillates_in_excess_wind() -> None:
    """The cause, kept reproducible: `excess_wind: false` switches between the bank limits."""
    _, m = fly("loiter", 1.3, "nmpc", "plant=kinematic", "guidance.nmpc.excess_wind=false")
    assert m["bank_ref_step_mean_deg"] > 10.0


@pytest.mark.parametrize("case", ["loiter", "line_into"])
def test_jsbsim_wind_just_below_the_airspeed(case: str) -> None:
    """JSBSim, estimated knowledge, wind 0.95x the airspeed: ground speed about 0.7 m/s into the
    wind, where the paper's course error amplifies the wind estimate's error 20 times (3-4 deg of
    bank reference step per call, at the limits). The settled bank reference is smooth."""
    res, m = fly(case, 0.95, "nmpc")
    assert res.completed, res.failure
    assert m["solver_failures"] == 0
    t, bank_ref = res.columns["t_s"], res.columns["bank_ref_rad"]
    settled = t >= 20.0
    step = float(np.degrees(np.abs(np.diff(bank_ref[settled]))).mean())
    assert step < 2.0, step
    if case == "line_into":  # holds the line while creeping up it
        assert m["bank_ref_step_mean_deg"] < 2.0
        assert m["xtrack_max_settled_m"] < 1.0


@pytest.mark.parametrize(("case", "ratio"), [("loiter", 1.3), ("line_across", 1.1), ("line_into", 1.3)])
def test_jsbsim_excess_wind(case: str, ratio: float) -> None:
    """JSBSim, default knowledge (estimated): the NMPC as on the kinematic plant; L1 completes, finite."""
    res, m = fly(case, ratio, "nmpc")
    check_nmpc(res, m, case, ratio)
    res, m = fly(case, ratio, "l1")
    assert res.completed, res.failure
    assert np.all(np.isfinite(res.columns["bank_ref_rad"]))

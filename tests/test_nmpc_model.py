"""Symbolic NMPC model: dynamics, path outputs, segment switching, segment parameters."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from controllers.guidance.nmpc.model import (
    IP_KCHI,
    IP_SEG_CUR,
    IX_SW,
    NP,
    NX,
    SEG_ARC,
    SEG_LEN,
    SEG_LINE,
    SEG_LOITER,
    export_lateral_model,
    model_params,
    segment_params,
)
from harness.frames import G_MPS2, wrap_pi
from harness.mission.geometry import Arc, Line

MODEL = export_lateral_model()
ROLL = (13.48, 6.577, 13.97)
LINE = Line((0.0, 0.0), (200.0, 0.0))
ARC = Arc((200.0, 60.0), 60.0, 1, start_rad=-math.pi / 2, sweep_rad=math.pi)
LOITER = Arc((0.0, 0.0), 60.0, 1)

coord = st.floats(-300.0, 300.0)
angle = st.floats(-math.pi, math.pi)


def params(active, nxt=None, v=14.0, wind=(0.0, 0.0), k_chi=0.0, d_sw=35.0) -> np.ndarray:
    return model_params(v, np.array(wind), *ROLL, k_chi, d_sw, active, nxt)


def xdot(x, u, p) -> np.ndarray:
    return np.asarray(MODEL.f_dyn(x, u, p)).reshape(-1)


def outputs(x, u, p) -> np.ndarray:
    return np.asarray(MODEL.f_out(x, u, p)).reshape(-1)


def test_dynamics_known_values() -> None:
    p = params(LINE, v=14.0, wind=(1.5, -10.0))
    mu, xi, q = math.radians(30.0), 0.3, 0.2
    d = xdot([5.0, 7.0, mu, xi, q, 0.0], [0.4], p)
    assert d[0] == pytest.approx(14.0 * math.cos(xi) + 1.5)
    assert d[1] == pytest.approx(14.0 * math.sin(xi) - 10.0)
    assert d[2] == pytest.approx(q)
    assert d[3] == pytest.approx(G_MPS2 * math.tan(mu) / 14.0)  # coordinated turn rate
    assert d[4] == pytest.approx(13.48 * 0.4 - 6.577 * q - 13.97 * mu)
    assert d[5] == 0.0  # far from the end of the line: no switch


def test_roll_model_dc_gain() -> None:
    """At rest in roll, mu settles to b0/a0 mu_r (the roll model's DC gain)."""
    p = params(LINE)
    mu_r = 0.3
    mu_ss = 13.48 / 13.97 * mu_r
    assert xdot([0, 0, mu_ss, 0, 0, 0], [mu_r], p)[4] == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=30, deadline=None)
@given(n=coord, e=coord, mu=st.floats(-0.6, 0.6), xi=angle, q=st.floats(-1, 1),
       u=st.floats(-0.6, 0.6))
def test_jacobian_matches_finite_differences(n, e, mu, xi, q, u) -> None:
    # at the loiter's centre every point of the circle is closest: e_t has no derivative
    # there, and central differences over +-1e-6 m are meaningless within a metre of it
    assume(math.hypot(n - LOITER.center_ne[0], e - LOITER.center_ne[1]) > 1.0)
    p = params(LOITER, wind=(2.0, -6.0))
    x0 = np.array([n, e, mu, xi, q, 0.0])
    jac = ca.Function("j", [MODEL.x, MODEL.u, MODEL.p],
                      [ca.jacobian(MODEL.f_expl, MODEL.x), ca.jacobian(MODEL.y, MODEL.x)])
    jf, jy = (np.asarray(a) for a in jac(x0, u, p))
    h = 1e-6
    for i in range(NX - 1):  # x_sw only enters through conditions
        dx = np.zeros(NX)
        dx[i] = h
        fd_f = (xdot(x0 + dx, [u], p) - xdot(x0 - dx, [u], p)) / (2 * h)
        fd_y = (outputs(x0 + dx, [u], p) - outputs(x0 - dx, [u], p)) / (2 * h)
        if abs(fd_y[1]) > 1e3:  # e_chi wrapped across +-pi between the two samples
            continue
        np.testing.assert_allclose(jf[:, i], fd_f, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(jy[:, i], fd_y, rtol=1e-4, atol=1e-5)


@settings(max_examples=40, deadline=None)
@given(n=coord, e=coord, xi=angle, seg=st.sampled_from([LINE, ARC, LOITER]))
def test_outputs_match_geometry(n, e, xi, seg) -> None:
    """e_t and e_chi (k_chi = 0) equal geometry.py's errors for the predicted ground course.

    (The arc centre itself, where the closest point is undefined, is left out.)"""
    if isinstance(seg, Arc):
        assume(math.hypot(n - seg.center_ne[0], e - seg.center_ne[1]) > 1.0)
    wind = (3.0, -4.0)
    p = params(seg, wind=wind)
    x = [n, e, 0.1, xi, 0.0, 0.0]
    y = outputs(x, [0.2], p)
    vn, ve = 14.0 * math.cos(xi) + wind[0], 14.0 * math.sin(xi) + wind[1]
    err = seg.errors(np.array([n, e]), math.atan2(ve, vn))
    assert y[0] == pytest.approx(err.xtrack_m, abs=1e-5)
    assert wrap_pi(y[1] - err.course_err_rad) == pytest.approx(0.0, abs=1e-6)
    assert y[2] == pytest.approx(0.1) and y[4] == pytest.approx(0.2)


def test_course_field_steers_back_to_path() -> None:
    """Right of a northbound line (e_t > 0) flying north, k_chi > 0 asks to turn left."""
    p = params(LINE, k_chi=0.05)
    y = outputs([50.0, 20.0, 0.0, 0.0, 0.0, 0.0], [0.0], p)
    assert y[0] == pytest.approx(20.0)
    assert y[1] == pytest.approx(-math.atan(0.05 * 20.0))
    p[IP_KCHI] = 0.0
    assert outputs([50.0, 20.0, 0.0, 0.0, 0.0, 0.0], [0.0], p)[1] == pytest.approx(0.0)


def switch_rate(seg, pos, xi, d_sw=35.0, nxt=None) -> float:
    p = params(seg, nxt if nxt is not None else LINE, d_sw=d_sw)
    return float(xdot([pos[0], pos[1], 0.0, xi, 0.0, 0.0], [0.0], p)[IX_SW])


def test_line_switch_condition() -> None:
    assert switch_rate(LINE, (190.0, 3.0), 0.0) == 0.0       # before the end point
    assert switch_rate(LINE, (210.0, 3.0), 0.0) == 1.0       # past it, close
    assert switch_rate(LINE, (240.0, 3.0), 0.0) == 0.0       # past it, too far
    assert switch_rate(LINE, (240.0, 3.0), 0.0, d_sw=50.0) == 1.0


def test_arc_switch_condition() -> None:
    end = np.array(ARC.end_pose()[:2])          # (200, 120), end course south
    south = math.pi
    assert switch_rate(ARC, end + (-5.0, 0.0), south) == 1.0    # past the end, aligned
    assert switch_rate(ARC, end + (5.0, 0.0), south) == 0.0     # not yet at the end
    assert switch_rate(ARC, end + (-5.0, 0.0), 0.0) == 0.0      # flying the wrong way
    assert switch_rate(ARC, end + (-40.0, 0.0), south) == 0.0   # beyond the distance


def test_latched_switch_and_next_segment_outputs() -> None:
    """x_sw >= 0.05 keeps counting and the outputs refer to the next segment."""
    p = params(LINE, ARC)
    x = [100.0, 0.0, 0.0, 0.0, 0.0, 0.06]
    assert xdot(x, [0.0], p)[IX_SW] == 1.0
    y = outputs(x, [0.0], p)
    assert y[0] == pytest.approx(ARC.errors(np.array([100.0, 0.0]), 0.0).xtrack_m)


@settings(max_examples=40, deadline=None)
@given(n=coord, e=coord, xi=angle)
def test_loiter_never_switches(n, e, xi) -> None:
    assert switch_rate(LOITER, (n, e), xi, d_sw=1e4, nxt=LINE) == 0.0


def test_segment_params_layout() -> None:
    pl = segment_params(LINE)
    assert pl.shape == (SEG_LEN,) and pl[0] == SEG_LINE
    np.testing.assert_allclose(pl[1:7], [0, 0, 200, 0, 1, 0])
    pa = segment_params(ARC)
    assert pa[0] == SEG_ARC
    np.testing.assert_allclose(pa[1:9], [200, 60, 60, 1, 200, 120, -1, 0], atol=1e-12)
    assert segment_params(LOITER)[0] == SEG_LOITER
    np.testing.assert_array_equal(segment_params(None, ARC), pa)
    with pytest.raises(ValueError):
        segment_params(None)
    with pytest.raises(TypeError):
        segment_params("line")  # type: ignore[arg-type]
    p = params(LINE)  # a missing next segment repeats the current one
    assert p.shape == (NP,)
    np.testing.assert_array_equal(p[IP_SEG_CUR:IP_SEG_CUR + SEG_LEN], p[IP_SEG_CUR + SEG_LEN:])

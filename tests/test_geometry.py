"""Path errors of lines and arcs (``docs/conventions.md``): signs, wrap, closest point, tangent."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from harness.frames import cross2, wrap_pi
from harness.mission.geometry import CCW, CW, Arc, Line, direction_sign

coord = st.floats(-500.0, 500.0, allow_nan=False)
angle = st.floats(-4 * math.pi, 4 * math.pi, allow_nan=False)
radius = st.floats(5.0, 300.0)
direction = st.sampled_from([CW, CCW])


def _heading_of(v: np.ndarray) -> float:
    return math.atan2(v[1], v[0])


# --------------------------------------------------------------------------- signs
@pytest.mark.parametrize("course_deg", [0.0, 45.0, 90.0, 180.0, -135.0])
def test_line_xtrack_sign_right_positive(course_deg: float) -> None:
    chi = math.radians(course_deg)
    t = np.array([math.cos(chi), math.sin(chi)])
    right = np.array([-t[1], t[0]])  # heading + 90 deg (clockwise)
    line = Line((10.0, -20.0), tuple(np.array([10.0, -20.0]) + 100.0 * t))
    mid = np.array(line.point_at(50.0))
    e_right = line.errors(mid + 7.0 * right, chi)
    e_left = line.errors(mid - 7.0 * right, chi)
    assert e_right.xtrack_m == pytest.approx(7.0)
    assert e_left.xtrack_m == pytest.approx(-7.0)
    assert e_right.course_err_rad == pytest.approx(0.0, abs=1e-12)
    assert e_right.along_m == pytest.approx(50.0)


def test_line_north_east_examples() -> None:
    north = Line((0.0, 0.0), (100.0, 0.0))
    assert north.errors(np.array([30.0, 5.0]), 0.0).xtrack_m == pytest.approx(5.0)  # east = right
    assert north.errors(np.array([30.0, -5.0]), 0.0).xtrack_m == pytest.approx(-5.0)
    east = Line((0.0, 0.0), (0.0, 100.0))
    assert east.errors(np.array([5.0, 30.0]), 0.0).xtrack_m == pytest.approx(-5.0)  # north = left
    assert east.errors(np.array([-5.0, 30.0]), 0.0).xtrack_m == pytest.approx(5.0)  # south = right


@pytest.mark.parametrize("direction", [CW, CCW])
@pytest.mark.parametrize("bearing_deg", [0.0, 90.0, 179.0, -120.0])
def test_arc_xtrack_sign(direction: int, bearing_deg: float) -> None:
    """Clockwise: the right side is the inside; counter-clockwise: the outside."""
    arc = Arc((50.0, -30.0), 60.0, direction)
    b = math.radians(bearing_deg)
    r_hat = np.array([math.cos(b), math.sin(b)])
    c = np.array(arc.center_ne)
    inside = arc.errors(c + 50.0 * r_hat, 0.0).xtrack_m
    outside = arc.errors(c + 70.0 * r_hat, 0.0).xtrack_m
    assert inside == pytest.approx(10.0 * direction)
    assert outside == pytest.approx(-10.0 * direction)


def test_arc_tangent_direction_examples() -> None:
    # 100 m north of the centre: cw flies east, ccw flies west
    p = np.array([100.0, 0.0])
    assert _heading_of(Arc((0.0, 0.0), 100.0, CW).errors(p, 0.0).tangent_ne) == pytest.approx(math.pi / 2)
    assert _heading_of(Arc((0.0, 0.0), 100.0, CCW).errors(p, 0.0).tangent_ne) == pytest.approx(-math.pi / 2)


def test_direction_sign() -> None:
    assert direction_sign("cw") == CW == 1
    assert direction_sign("CCW") == CCW == -1
    assert direction_sign(-1) == -1
    with pytest.raises(ValueError):
        direction_sign("left")
    with pytest.raises(ValueError):
        direction_sign(0)


# --------------------------------------------------------------------------- course error wrap
@pytest.mark.parametrize(
    ("line_course_deg", "course_deg", "expected_deg"),
    [(179.0, -179.0, -2.0), (-179.0, 179.0, 2.0), (0.0, 10.0, -10.0), (170.0, -170.0, -20.0)],
)
def test_course_error_wraps_across_pi(line_course_deg: float, course_deg: float, expected_deg: float) -> None:
    chi_d = math.radians(line_course_deg)
    line = Line((0.0, 0.0), (100.0 * math.cos(chi_d), 100.0 * math.sin(chi_d)))
    err = line.errors(np.array([1.0, 1.0]), math.radians(course_deg)).course_err_rad
    assert err == pytest.approx(math.radians(expected_deg))


def test_wrap_pi_half_open_interval() -> None:
    assert wrap_pi(math.pi) == -math.pi
    assert wrap_pi(-math.pi) == -math.pi
    just_below = float(np.nextafter(-math.pi, -10.0))
    assert -math.pi <= wrap_pi(just_below) < math.pi


@given(chi_d=angle, chi=angle)
def test_course_error_range_and_consistency(chi_d: float, chi: float) -> None:
    line = Line((0.0, 0.0), (math.cos(chi_d), math.sin(chi_d)))
    err = line.errors(np.array([0.3, -0.2]), chi).course_err_rad
    assert -math.pi <= err < math.pi
    # the error rotates chi onto the line's course
    assert math.cos(chi + err) == pytest.approx(math.cos(chi_d), abs=1e-9)
    assert math.sin(chi + err) == pytest.approx(math.sin(chi_d), abs=1e-9)


# --------------------------------------------------------------------------- closest point properties
@settings(max_examples=200)
@given(an=coord, ae=coord, bn=coord, be=coord, pn=coord, pe=coord)
def test_line_closest_point_properties(an: float, ae: float, bn: float, be: float, pn: float, pe: float) -> None:
    if math.hypot(bn - an, be - ae) < 1.0:
        return
    line = Line((an, ae), (bn, be))
    p = np.array([pn, pe])
    e = line.errors(p, 0.0)
    d, t = e.closest_ne, e.tangent_ne
    assert np.linalg.norm(t) == pytest.approx(1.0)
    # d lies on the line, p - d is orthogonal to it, |e_t| is the distance
    assert abs(cross2(*np.subtract(d, line.start_ne), *t)) < 1e-6
    assert abs(np.dot(p - d, t)) < 1e-6
    assert abs(e.xtrack_m) == pytest.approx(np.linalg.norm(p - d), abs=1e-6)
    assert np.allclose(line.point_at(e.along_m), d, atol=1e-6)
    # stepping along the right normal by the cross-track error returns to the path
    right = np.array([-t[1], t[0]])
    assert np.allclose(p - e.xtrack_m * right, d, atol=1e-6)


@settings(max_examples=200)
@given(cn=coord, ce=coord, r=radius, dirn=direction, start=angle,
       b=st.floats(-math.pi, math.pi), rho=st.floats(0.05, 3.0))
def test_arc_closest_point_properties(cn: float, ce: float, r: float, dirn: int, start: float,
                                      b: float, rho: float) -> None:
    arc = Arc((cn, ce), r, dirn, start_rad=start)
    c = np.array([cn, ce])
    p = c + rho * r * np.array([math.cos(b), math.sin(b)])
    e = arc.errors(p, 0.0)
    d, t = e.closest_ne, e.tangent_ne
    assert np.linalg.norm(d - c) == pytest.approx(r, rel=1e-9)
    assert np.linalg.norm(t) == pytest.approx(1.0)
    assert abs(np.dot(t, d - c)) < 1e-6 * r  # tangent perpendicular to the radius
    assert abs(e.xtrack_m) == pytest.approx(abs(rho - 1.0) * r, abs=1e-6)
    # direction: cw tangent = radius rotated +90 deg (clockwise), ccw = -90 deg
    r_hat = (d - c) / r
    assert np.allclose(t, dirn * np.array([-r_hat[1], r_hat[0]]), atol=1e-9)
    # along-track distance maps back to the closest point and the tangent
    assert 0.0 <= e.along_m < 2.0 * math.pi * r + 1e-9
    assert np.allclose(arc.point_at(e.along_m), d, atol=1e-6 * r)
    assert np.allclose(arc.tangent_at(e.along_m), t, atol=1e-6)
    right = np.array([-t[1], t[0]])
    assert np.allclose(p - e.xtrack_m * right, d, atol=1e-6 * r)


@given(r=radius, dirn=direction, start=angle, sweep=st.floats(0.01, 2.0 * math.pi))
def test_arc_poses_are_consistent(r: float, dirn: int, start: float, sweep: float) -> None:
    arc = Arc((3.0, 4.0), r, dirn, start_rad=start, sweep_rad=sweep)
    n0, e0, h0 = arc.start_pose()
    n1, e1, h1 = arc.end_pose()
    assert np.allclose(arc.point_at(0.0), [n0, e0])
    assert np.allclose(arc.point_at(arc.length_m), [n1, e1], atol=1e-9 * r)
    # heading turns by the sweep in the arc's direction (clockwise = heading increases)
    assert math.cos(h1 - h0 - dirn * sweep) == pytest.approx(1.0, abs=1e-9)


def test_invalid_segments_rejected() -> None:
    with pytest.raises(ValueError):
        Line((1.0, 1.0), (1.0, 1.0))
    with pytest.raises(ValueError):
        Arc((0.0, 0.0), 0.0, CW)
    with pytest.raises(ValueError):
        Arc((0.0, 0.0), 10.0, 0)
    with pytest.raises(ValueError):
        Arc((0.0, 0.0), 10.0, CW, sweep_rad=0.0)


def test_line_finished_past_end() -> None:
    line = Line((0.0, 0.0), (100.0, 0.0))
    assert not line.is_finished(np.array([99.0, 20.0]))
    assert line.is_finished(np.array([100.5, -20.0]))


@settings(max_examples=200, deadline=None)
@given(n=st.floats(-500, 500), e=st.floats(-500, 500), direction=st.sampled_from([1, -1]),
       seg=st.sampled_from(["line", "arc"]))
def test_xtrack_alone_equals_the_full_path_errors(n: float, e: float, direction: int, seg: str) -> None:
    path = (Line((10.0, -20.0), (250.0, 80.0)) if seg == "line"
            else Arc((30.0, -40.0), 70.0, direction, start_rad=0.3, sweep_rad=2.0))
    full = path.errors(np.array([n, e]), 0.0).xtrack_m
    assert path.xtrack_m(n, e) == pytest.approx(full, rel=1e-12, abs=1e-9)


def test_line_tangent_is_kept_read_only_and_a_replaced_line_gets_its_own():
    line = Line((0.0, 0.0), (3.0, 4.0))
    t = line.tangent_ne
    assert line.tangent_ne is t and line.errors(np.array([1.0, 1.0]), 0.0).tangent_ne is t
    np.testing.assert_array_equal(t, [0.6, 0.8])
    with pytest.raises(ValueError, match="read-only"):
        t[0] = 1.0
    np.testing.assert_array_equal(dataclasses.replace(line, end_ne=(0.0, 5.0)).tangent_ne, [0.0, 1.0])


@settings(max_examples=300, deadline=None)
@given(n=st.floats(-500, 500), e=st.floats(-500, 500), course=st.floats(-4.0, 4.0),
       direction=st.sampled_from([1, -1]), seg=st.sampled_from(["line", "arc", "centre"]))
def test_track_errors_are_the_path_errors_bit_for_bit(n: float, e: float, course: float, direction: int,
                                                      seg: str) -> None:
    """The run loop's ``track_errors`` is ``errors`` without the result object; the arc's
    errors equal its closest point and tangent as ``point_at``/``tangent_at`` give them."""
    path = (Line((10.0, -20.0), (250.0, 80.0)) if seg == "line"
            else Arc((30.0, -40.0), 70.0, direction, start_rad=0.3, sweep_rad=2.0))
    p = np.array([30.0, -40.0]) if seg == "centre" else np.array([n, e])
    full = path.errors(p, course)
    assert path.track_errors(p, course) == (full.xtrack_m, full.course_err_rad)
    if isinstance(path, Arc):
        d, t = path.point_at(full.along_m), path.tangent_at(full.along_m)
        np.testing.assert_allclose(full.closest_ne, d, rtol=0, atol=1e-9)
        np.testing.assert_allclose(full.tangent_ne, t, rtol=0, atol=1e-12)
        assert full.xtrack_m == cross2(*(full.closest_ne - p), *full.tangent_ne)
        assert full.course_err_rad == wrap_pi(math.atan2(full.tangent_ne[1], full.tangent_ne[0]) - course)

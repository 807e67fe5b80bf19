"""Mission models -> segment paths (the mission types of ``docs/scenario-format.md``)."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from harness.frames import min_turn_radius_m, wrap_pi
from harness.mission.builder import DUBINS_RADIUS_MARGIN, MissionPath, build_path, path_for_scenario
from harness.mission.geometry import CCW, CW, Arc, Line
from harness.scenario import (
    BoxMission,
    CircleMission,
    DubinsMission,
    LineMission,
    SegmentsMission,
    validate_scenario,
)

V_MPS = 14.0
BANK_RAD = math.radians(35.0)
R_MIN = min_turn_radius_m(V_MPS, BANK_RAD)


def _assert_continuous(path: MissionPath, tol: float = 1e-6) -> None:
    segs = list(path.segments)
    pairs = list(zip(segs, segs[1:])) + ([(segs[-1], segs[0])] if path.loop else [])
    for a, b in pairs:
        pa, pb = a.end_pose(), b.start_pose()
        assert math.dist(pa[:2], pb[:2]) < tol
        assert abs(wrap_pi(pa[2] - pb[2])) < tol


def test_line() -> None:
    path = build_path(LineMission(type="line", start_m=(0, 0), end_m=(300, 100)), V_MPS, BANK_RAD)
    assert path.kind == "line" and not path.loop
    (seg,) = path.segments
    assert isinstance(seg, Line)
    assert seg.start_ne == (0, 0) and seg.end_ne == (300, 100)
    assert path.length_m == pytest.approx(math.hypot(300, 100))


@pytest.mark.parametrize(("direction", "sign"), [("cw", CW), ("ccw", CCW)])
def test_circle(direction: str, sign: int) -> None:
    path = build_path(CircleMission(type="circle", center_m=(10, -5), radius_m=60, direction=direction),
                      V_MPS, BANK_RAD)
    (arc,) = path.segments
    assert isinstance(arc, Arc) and arc.direction == sign
    assert arc.center_ne == (10, -5) and arc.radius_m == 60
    assert math.isinf(arc.sweep_rad) and math.isinf(path.length_m)


@settings(max_examples=60, deadline=None)
@given(ln=st.floats(60.0, 600.0), le=st.floats(60.0, 600.0), frac=st.floats(0.0, 1.0),
       cn=st.floats(-200.0, 200.0), ce=st.floats(-200.0, 200.0), direction=st.sampled_from(["cw", "ccw"]))
def test_box_is_a_closed_rounded_rectangle(ln, le, frac, cn, ce, direction) -> None:
    r = R_MIN + frac * (0.5 * min(ln, le) - R_MIN)
    path = build_path(BoxMission(type="box", center_m=(cn, ce), size_m=(ln, le), turn_radius_m=r,
                                 direction=direction), V_MPS, BANK_RAD)
    assert path.loop and path.kind == "box" and path.turn_radius_m == r
    _assert_continuous(path)
    arcs = [s for s in path.segments if isinstance(s, Arc)]
    assert len(arcs) == 4
    sign = CW if direction == "cw" else CCW
    for a in arcs:
        assert a.radius_m == r and a.direction == sign and a.sweep_rad == pytest.approx(math.pi / 2)
    assert path.length_m == pytest.approx(2 * (ln + le) - 8 * r + 2 * math.pi * r)
    # the first leg flies north; the path touches the rectangle's sides
    assert path.segments[0].start_pose()[2] == pytest.approx(0.0, abs=1e-9)
    pts = np.array([s.point_at(x) for s in path.segments for x in np.linspace(0, s.length_m, 9)])
    assert pts[:, 0].min() == pytest.approx(cn - ln / 2) and pts[:, 0].max() == pytest.approx(cn + ln / 2)
    assert pts[:, 1].min() == pytest.approx(ce - le / 2) and pts[:, 1].max() == pytest.approx(ce + le / 2)


def test_box_first_leg_side() -> None:
    box = dict(type="box", center_m=(0, 0), size_m=(200, 100), turn_radius_m=30)
    cw = build_path(BoxMission(**box, direction="cw"), V_MPS, BANK_RAD).segments[0]
    ccw = build_path(BoxMission(**box, direction="ccw"), V_MPS, BANK_RAD).segments[0]
    assert cw.start_ne == pytest.approx((-70, -50)) and cw.end_ne == pytest.approx((70, -50))  # west side
    assert ccw.start_ne == pytest.approx((-70, 50)) and ccw.end_ne == pytest.approx((70, 50))  # east side


def test_square_box_of_two_radii_is_four_quarter_arcs() -> None:
    path = build_path(BoxMission(type="box", size_m=(80, 80), turn_radius_m=40), V_MPS, BANK_RAD)
    assert len(path.segments) == 4 and all(isinstance(s, Arc) for s in path.segments)
    _assert_continuous(path)
    assert path.length_m == pytest.approx(2 * math.pi * 40)


def test_box_tighter_than_the_bank_limit_rejected() -> None:
    with pytest.raises(ValueError, match="minimum turn radius"):
        build_path(BoxMission(type="box", size_m=(200, 200), turn_radius_m=0.5 * R_MIN), V_MPS, BANK_RAD)


WAYPOINTS = [(0.0, 0.0, 0.0), (200.0, 100.0, 90.0), (0.0, 250.0, 200.0), (-150.0, 60.0, -60.0)]


@pytest.mark.parametrize("loop", [False, True])
def test_dubins_through_waypoints(loop: bool) -> None:
    path = build_path(DubinsMission(type="dubins", waypoints=WAYPOINTS, loop=loop), V_MPS, BANK_RAD)
    assert path.loop == loop and path.kind == "dubins"
    assert path.turn_radius_m == pytest.approx(DUBINS_RADIUS_MARGIN * R_MIN)
    _assert_continuous(path)
    # every waypoint pose is a joint of the path (or its start / end)
    joints = [path.segments[0].start_pose()] + [s.end_pose() for s in path.segments]
    for n, e, h in WAYPOINTS:
        assert any(math.dist((n, e), j[:2]) < 1e-6 and abs(wrap_pi(math.radians(h) - j[2])) < 1e-6
                   for j in joints), (n, e, h)
    last = path.segments[-1].end_pose()
    target = WAYPOINTS[0] if loop else WAYPOINTS[-1]
    assert math.dist(last[:2], target[:2]) < 1e-6
    for s in path.segments:
        if isinstance(s, Arc):
            assert s.radius_m == pytest.approx(DUBINS_RADIUS_MARGIN * R_MIN) and math.isfinite(s.sweep_rad)


def test_dubins_explicit_radius_and_too_tight_radius() -> None:
    path = build_path(DubinsMission(type="dubins", waypoints=WAYPOINTS, turn_radius_m=50.0), V_MPS, BANK_RAD)
    assert {s.radius_m for s in path.segments if isinstance(s, Arc)} == {50.0}
    with pytest.raises(ValueError, match="turn_radius_m"):
        build_path(DubinsMission(type="dubins", waypoints=WAYPOINTS, turn_radius_m=R_MIN - 1.0), V_MPS, BANK_RAD)


def test_segments_items_converted_and_continuous(caplog: pytest.LogCaptureFixture) -> None:
    items = [
        {"type": "line", "start_m": (0, 0), "end_m": (100, 0)},
        {"type": "arc", "center_m": (100, 50), "radius_m": 50, "direction": "cw", "start_deg": -90,
         "sweep_deg": 180},
        {"type": "line", "start_m": (100, 100), "end_m": (0, 100)},
        {"type": "arc", "center_m": (0, 50), "radius_m": 50, "direction": "cw", "start_deg": 90, "sweep_deg": 180},
    ]
    with caplog.at_level(logging.WARNING):
        path = build_path(SegmentsMission(type="segments", items=items, loop=True), V_MPS, BANK_RAD)
    assert not caplog.records
    assert path.loop and len(path.segments) == 4
    arc = path.segments[1]
    assert isinstance(arc, Arc) and arc.start_rad == pytest.approx(-math.pi / 2)
    assert arc.sweep_rad == pytest.approx(math.pi) and arc.direction == CW
    _assert_continuous(path)


def test_segments_discontinuity_is_logged(caplog: pytest.LogCaptureFixture) -> None:
    items = [{"type": "line", "start_m": (0, 0), "end_m": (100, 0)},
             {"type": "line", "start_m": (105, 0), "end_m": (200, 0)}]
    with caplog.at_level(logging.WARNING):
        path = build_path(SegmentsMission(type="segments", items=items), V_MPS, BANK_RAD)
    assert len(path.segments) == 2
    assert any("5.0 m" in r.getMessage() for r in caplog.records)
    caplog.clear()
    with caplog.at_level(logging.WARNING):  # closing the loop jumps 200 m back
        build_path(SegmentsMission(type="segments", items=items, loop=True), V_MPS, BANK_RAD)
    assert any("200.0 m" in r.getMessage() for r in caplog.records)


def test_segments_arc_too_tight_rejected() -> None:
    items = [{"type": "arc", "center_m": (0, 0), "radius_m": R_MIN / 2, "sweep_deg": 90}]
    with pytest.raises(ValueError, match="items.0.radius_m"):
        build_path(SegmentsMission(type="segments", items=items), V_MPS, BANK_RAD)


@pytest.mark.parametrize(("airspeed", "bank"), [(0.0, BANK_RAD), (14.0, 0.0), (14.0, math.pi / 2)])
def test_bad_flight_limits_rejected(airspeed: float, bank: float) -> None:
    with pytest.raises(ValueError):
        build_path(LineMission(type="line", start_m=(0, 0), end_m=(1, 0)), airspeed, bank)


def test_path_for_scenario_uses_setpoint_and_bank_limit() -> None:
    scn = validate_scenario({
        "name": "t", "duration_s": 10, "setpoints": {"airspeed_mps": 16},
        "guidance": {"bank_limit_deg": 30},
        "mission": {"type": "dubins", "waypoints": [[0, 0, 0], [300, 0, 180]]},
    })
    path = path_for_scenario(scn)
    assert path.turn_radius_m == pytest.approx(DUBINS_RADIUS_MARGIN * min_turn_radius_m(16, math.radians(30)))

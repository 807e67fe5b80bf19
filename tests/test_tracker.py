"""Mission tracker on synthetic trajectories sampled along the paths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from harness.mission.builder import MissionPath, build_path
from harness.mission.geometry import CW, Arc, Line
from harness.mission.tracker import MissionTracker
from harness.scenario import BoxMission, CircleMission, DubinsMission, LineMission

V_MPS, BANK_RAD = 14.0, math.radians(35.0)
BOX = BoxMission(type="box", center_m=(20, -10), size_m=(300, 200), turn_radius_m=40, direction="cw")
WAYPOINTS = [(0.0, 0.0, 0.0), (250.0, 120.0, 90.0), (0.0, 300.0, 200.0), (-150.0, 60.0, -60.0)]


def _samples(path: MissionPath, laps: int = 1, ds_m: float = 1.4, offset_m: float = 3.0,
             seed: int = 0) -> list[tuple[np.ndarray, int]]:
    """Points flown along the path (a noisy lateral offset), with the segment index each
    point was sampled on; the last point is a little past the end."""
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, int]] = []
    for _ in range(laps):
        for k, seg in enumerate(path.segments):
            n = max(2, int(math.ceil(seg.length_m / ds_m)))
            for s in np.linspace(0.0, seg.length_m, n, endpoint=False):
                t = seg.tangent_at(s)
                right = np.array([-t[1], t[0]])
                out.append((seg.point_at(s) + rng.uniform(-offset_m, offset_m) * right, k))
    last = path.segments[-1]
    out.append((last.point_at(last.length_m) + 0.5 * last.tangent_at(last.length_m), len(path.segments) - 1))
    return out


def _fly(tracker: MissionTracker, samples) -> list[int]:
    indices = []
    for p, _ in samples:
        tracker.update(p, np.zeros(2))
        indices.append(tracker.index)
    return indices


def _assert_in_order(indices: list[int], count: int, loop: bool) -> None:
    for a, b in zip(indices, indices[1:]):
        assert b == a or b == a + 1 or (loop and a == count - 1 and b == 0), (a, b)


def test_box_completes_every_segment_and_loops() -> None:
    path = build_path(BOX, V_MPS, BANK_RAD)
    tracker = MissionTracker(path)
    samples = _samples(path, laps=2)
    indices = _fly(tracker, samples)
    _assert_in_order(indices, len(path.segments), loop=True)
    assert tracker.segments_completed == 2 * len(path.segments)
    assert not tracker.finished
    assert tracker.index == 0 and tracker.next is path.segments[1]
    # the tracker never runs ahead of the segment the point was sampled on, and lags by
    # at most the sample that crosses a joint
    lag = [(k - i) % len(path.segments) for i, (_, k) in zip(indices[:-1], samples[:-1])]  # last: past the end
    assert max(lag) <= 1
    assert sum(lag) <= 2 * len(path.segments)  # at most one late sample per joint


def test_next_wraps_on_a_loop() -> None:
    path = build_path(BOX, V_MPS, BANK_RAD)
    tracker = MissionTracker(path)
    samples = _samples(path)
    for p, _k in samples:
        tracker.update(p)
        if tracker.index == len(path.segments) - 1:
            assert tracker.next is path.segments[0]
            break
    else:
        pytest.fail("never reached the last segment")


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), offset=st.floats(0.0, 15.0))
def test_dubins_finishes_and_keeps_last_segment(seed: int, offset: float) -> None:
    path = build_path(DubinsMission(type="dubins", waypoints=WAYPOINTS), V_MPS, BANK_RAD)
    tracker = MissionTracker(path)
    indices = _fly(tracker, _samples(path, offset_m=offset, seed=seed))
    _assert_in_order(indices, len(path.segments), loop=False)
    assert tracker.finished
    assert tracker.segments_completed == len(path.segments)
    assert tracker.index == len(path.segments) - 1 and tracker.active is path.segments[-1]
    assert tracker.next is None
    # flying on: nothing changes, errors still refer to the last segment
    last = path.segments[-1]
    p = last.point_at(last.length_m) + 30.0 * last.tangent_at(last.length_m)
    tracker.update(p)
    assert tracker.finished and tracker.segments_completed == len(path.segments)
    assert tracker.errors(p, 0.0).along_m == pytest.approx(last.errors(p, 0.0).along_m)


def test_upcoming_lists_the_following_segments_in_order() -> None:
    box = build_path(BOX, V_MPS, BANK_RAD)
    tracker = MissionTracker(box)
    n = len(box.segments)
    assert tracker.upcoming(3) == box.segments[1:4]
    assert tracker.upcoming(n + 1) == box.segments[1:] + box.segments[:2]  # a loop wraps
    assert tracker.upcoming(0) == () and tracker.upcoming(1)[0] is tracker.next
    dubins = build_path(DubinsMission(type="dubins", waypoints=WAYPOINTS), V_MPS, BANK_RAD)
    tracker = MissionTracker(dubins)
    assert tracker.upcoming(100) == dubins.segments[1:]  # no wrap without a loop
    circle = MissionTracker(build_path(CircleMission(type="circle", radius_m=60), V_MPS, BANK_RAD))
    assert circle.upcoming(3) == ()  # an endless loiter has nothing after it


def test_dubins_loop_wraps() -> None:
    path = build_path(DubinsMission(type="dubins", waypoints=WAYPOINTS, loop=True), V_MPS, BANK_RAD)
    tracker = MissionTracker(path)
    indices = _fly(tracker, _samples(path, laps=2))
    _assert_in_order(indices, len(path.segments), loop=True)
    assert tracker.segments_completed == 2 * len(path.segments) and not tracker.finished


def test_circle_never_finishes() -> None:
    path = build_path(CircleMission(type="circle", radius_m=60, direction="cw"), V_MPS, BANK_RAD)
    tracker = MissionTracker(path)
    arc = path.segments[0]
    for b in np.linspace(0.0, 5 * 2 * math.pi, 2000):  # five laps, clockwise
        tracker.update(np.array([60.0 * math.cos(b), 60.0 * math.sin(b)]))
    assert not tracker.finished and tracker.segments_completed == 0
    assert tracker.active is arc and tracker.next is None


def test_line_mission_finishes_past_end() -> None:
    path = build_path(LineMission(type="line", start_m=(0, 0), end_m=(200, 0)), V_MPS, BANK_RAD)
    tracker = MissionTracker(path)
    tracker.update(np.array([199.0, 8.0]))
    assert not tracker.finished and tracker.next is None
    tracker.update(np.array([200.1, -8.0]))
    assert tracker.finished and tracker.segments_completed == 1
    assert tracker.errors(np.array([250.0, 5.0]), 0.0).xtrack_m == pytest.approx(5.0)


def _arc_then_line(sweep_rad: float) -> MissionPath:
    arc = Arc((0.0, 0.0), 50.0, CW, start_rad=math.pi, sweep_rad=sweep_rad)  # starts south, flies west
    n, e, h = arc.end_pose()
    line = Line((n, e), (n + 100 * math.cos(h), e + 100 * math.sin(h)))
    return MissionPath((arc, line))


@pytest.mark.parametrize("sweep_deg", [3.0, 90.0, 180.0, 300.0, 355.0, 359.0])
def test_arc_finishes_exactly_at_its_sweep(sweep_deg: float) -> None:
    sweep = math.radians(sweep_deg)
    path = _arc_then_line(sweep)
    arc = path.segments[0]
    tracker = MissionTracker(path)
    for frac in np.linspace(0.0, 0.995, 400):
        tracker.update(arc.point_at(frac * arc.length_m) * 1.05)  # 5 % outside the circle
        assert tracker.index == 0, f"switched at {frac:.3f} of the sweep"
    assert tracker.arc_progress_rad == pytest.approx(0.995 * sweep, rel=1e-9)
    tracker.update(arc.point_at(1.001 * arc.length_m))
    assert tracker.index == 1 and tracker.segments_completed == 1


def test_arc_progress_is_unwrapped_across_pi() -> None:
    # a 270 deg arc starting at bearing 170 deg crosses the +-pi bearing cut immediately
    arc = Arc((0.0, 0.0), 40.0, CW, start_rad=math.radians(170.0), sweep_rad=math.radians(270.0))
    tracker = MissionTracker(MissionPath((arc, Line(arc.end_pose()[:2], (0.0, 0.0)))))
    for frac in np.linspace(0.0, 0.99, 300):
        tracker.update(arc.point_at(frac * arc.length_m))
    assert tracker.index == 0
    assert tracker.arc_progress_rad == pytest.approx(0.99 * arc.sweep_rad)


def test_arc_entry_counts_from_where_the_aircraft_is() -> None:
    arc = Arc((0.0, 0.0), 50.0, CW, start_rad=0.0, sweep_rad=math.radians(180.0))
    path = MissionPath((arc, Line(arc.end_pose()[:2], (-50.0, -100.0))))
    # entering half-way round: 90 deg already swept
    tracker = MissionTracker(path)
    tracker.update(np.array([0.0, 70.0]))
    assert tracker.arc_progress_rad == pytest.approx(math.pi / 2)
    # entering a little before the start: negative progress, the whole arc still to fly
    tracker = MissionTracker(path)
    tracker.update(np.array([50.0 * math.cos(-0.2), 50.0 * math.sin(-0.2)]))
    assert tracker.arc_progress_rad == pytest.approx(-0.2) and tracker.index == 0
    # entering past the end (in the gap nearer the end): done at once
    tracker = MissionTracker(path)
    tracker.update(np.array([50.0 * math.cos(math.pi + 0.3), 50.0 * math.sin(math.pi + 0.3)]))
    assert tracker.index == 1


def test_flying_back_undoes_arc_progress() -> None:
    arc = Arc((0.0, 0.0), 50.0, CW, start_rad=0.0, sweep_rad=math.pi)
    tracker = MissionTracker(MissionPath((arc, Line(arc.end_pose()[:2], (-50.0, -100.0)))))
    for b in np.linspace(0.0, 2.5, 50):
        tracker.update(np.array([50 * math.cos(b), 50 * math.sin(b)]))
    for b in np.linspace(2.5, 1.0, 50):  # turned back the wrong way
        tracker.update(np.array([50 * math.cos(b), 50 * math.sin(b)]))
    assert tracker.arc_progress_rad == pytest.approx(1.0)
    assert tracker.index == 0


def test_remaining_length_tells_a_full_circles_start_from_its_end() -> None:
    """On a 720 deg arc the start and the end are one point: the remaining length, from the
    tracker's continuous progress, is 4 pi R at the start and falls to 0 at the end."""
    arc = Arc((0.0, 0.0), 50.0, CW, start_rad=0.0, sweep_rad=4.0 * math.pi)
    line = Line((0.0, 50.0), (0.0, 250.0))  # the tangent at the arc's end (north point, cw: east)
    tracker = MissionTracker(MissionPath((arc, line)))
    start = np.array([50.0, 0.0])
    tracker.update(start)
    assert tracker.remaining_m == pytest.approx(4.0 * math.pi * 50.0)
    seen = []
    for b in np.linspace(0.0, 4.0 * math.pi - 0.01, 400):
        p = np.array([50.0 * math.cos(b), 50.0 * math.sin(b)])
        tracker.update(p)
        seen.append(tracker.remaining_m)
    assert tracker.index == 0
    assert np.all(np.diff(seen) < 0) and seen[-1] == pytest.approx(0.5, abs=1e-6)
    tracker.update(np.array([50.0, 1.0]))  # past the end: the line is active
    assert tracker.index == 1
    tracker.update(np.array([0.0, 60.0]))
    assert tracker.remaining_m == pytest.approx(190.0)
    loiter = MissionTracker(MissionPath((Arc((0.0, 0.0), 60.0, CW),)))
    assert math.isnan(loiter.remaining_m)  # nothing known before the first update
    loiter.update(start)
    assert loiter.remaining_m == math.inf

"""The NMPC's view of the path across its horizon agrees with the mission tracker's.

Generated ``segments`` missions (arcs sweeping up to 720 deg in both directions, lines
between them, loops) and ``dubins`` missions (waypoints close enough to force loops) are
flown ideally: positions along the path at 14 m/s, offset sideways by a few metres. At
call points along the flight the NMPC's model parameters (its current and next segment,
and whether it may switch) are taken from the controller as a run gives them
(``GuidanceInput`` from the real tracker), and the cross-track error the model sees at
each node of a horizon laid along the same flight is compared with the tracker's own for
that position (a copy of the tracker flown ahead). On the wrong segment (the other circle
of a figure eight, the next arc of a Dubins word) the two differ by metres to hundreds.
"""

from __future__ import annotations

import copy
import math

import casadi as ca
import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from controllers.guidance.base import GuidanceInput
from controllers.guidance.nmpc.controller import NmpcGuidance, resolvable_next_segment
from controllers.guidance.nmpc.model import IP_DSW, IP_SEG_CUR, SWITCH_THRESHOLD, export_lateral_model
from harness.mission.builder import MissionPath, build_path
from harness.mission.geometry import Arc
from harness.mission.tracker import MissionTracker
from harness.plant.state import AircraftState
from harness.scenario import NmpcSettings, RollModel, validate_scenario

V_MPS = 14.0
CALL_S = 0.05          # guidance period
SAMPLE_S = 0.05        # spacing of the ideal flight's samples, s
BANK_LIMIT = math.radians(35.0)
MODEL = export_lateral_model()
_F_SWITCH = ca.Function("switch", [MODEL.x, MODEL.u, MODEL.p], [MODEL.switch])
TOL_M = 0.05           # model and tracker see the same cross-track error within this
GUIDANCE = NmpcGuidance(BANK_LIMIT, NmpcSettings(), RollModel(b0=13.48, a1=6.577, a0=13.97))


def _samples(path: MissionPath, offset_m: float, duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions (K, 2) and courses (K,) of a flight along ``path``, ``offset_m`` right of it."""
    segs, pts, courses = list(path.segments), [], []
    step_m = V_MPS * SAMPLE_S
    i, s = 0, 0.0
    while len(pts) * SAMPLE_S < duration_s:
        seg = segs[i % len(segs)]
        if s > seg.length_m:
            s -= seg.length_m
            i += 1
            if i >= len(segs) and not path.loop:
                break
            continue
        p, t = seg.point_at(s), seg.tangent_at(s)
        right = np.array([-t[1], t[0]])
        pts.append(p + offset_m * right)
        courses.append(math.atan2(t[1], t[0]))
        s += step_m
    return np.array(pts), np.array(courses)


def _state(p: np.ndarray, course: float, t_s: float) -> AircraftState:
    return AircraftState(t_s=t_s, north_m=float(p[0]), east_m=float(p[1]), alt_m=100.0,
                         vn_mps=V_MPS * math.cos(course), ve_mps=V_MPS * math.sin(course), vd_mps=0.0,
                         airspeed_mps=V_MPS, groundspeed_mps=V_MPS, heading_air_rad=course,
                         course_rad=course, bank_rad=0.0, bank_rate_rps=0.0, p_rps=0.0, q_rps=0.0, r_rps=0.0,
                         pitch_rad=0.0, yaw_rad=course, alpha_rad=0.0, beta_rad=0.0, throttle=0.3)


def check_view(path: MissionPath, offset_m: float, duration_s: float, call_every: int = 7) -> int:
    """Fly ``path`` ideally; at every ``call_every``-th sample compare the model's and the
    tracker's cross-track errors along the horizon. Returns the number of nodes compared."""
    pts, courses = _samples(path, offset_m, duration_s)
    s = GUIDANCE.settings
    per_node = int(round(s.dt_s / SAMPLE_S))
    tracker = MissionTracker(path)
    compared = 0
    for j in range(len(pts)):
        tracker.update(pts[j])
        if tracker.finished:
            break
        if j % call_every or j + s.horizon * per_node >= len(pts):
            continue
        upcoming = tracker.upcoming(4)
        inp = GuidanceInput(j * SAMPLE_S, _state(pts[j], courses[j], j * SAMPLE_S), np.zeros(3),
                            tracker.active, upcoming[0] if upcoming else None, upcoming,
                            tracker.remaining_m)
        p = GUIDANCE.model_parameters(inp)
        assert p is not None
        nxt = resolvable_next_segment(inp, V_MPS * s.dt_s)
        ahead = copy.copy(tracker)  # shares the segments: identity tells them apart
        x_sw, seen, k_switch = 0.0, [tracker.active], -1
        for k in range(s.horizon + 1):
            q, c = pts[j + k * per_node], courses[j + k * per_node]
            if k:
                for m in range(j + (k - 1) * per_node + 1, j + k * per_node + 1):
                    ahead.update(pts[m])
                if ahead.active is not seen[-1]:
                    seen.append(ahead.active)
                    k_switch = k
            if len(seen) > 2 or (len(seen) == 2 and seen[1] is not nxt):
                break  # beyond the two segments the model knows, or on a skipped short piece
            x = np.array([q[0], q[1], 0.0, c, 0.0, x_sw])
            e_model = float(MODEL.f_e_t(x, p))
            e_tracker = ahead.active.xtrack_m(float(q[0]), float(q[1]))
            # the model registers a switch one node after its condition first holds: at the
            # first node past the end it may still see the segment before
            if k != k_switch:
                assert abs(e_model - e_tracker) <= TOL_M, (
                    f"t={j * SAMPLE_S:.2f} s node {k}: model e_t {e_model:.3f} m, tracker {e_tracker:.3f} m "
                    f"(active {tracker.active}, remaining {tracker.remaining_m:.1f} m, "
                    f"model segment type {p[IP_SEG_CUR]:.0f}, switch distance {p[IP_DSW]:.1f} m)")
                compared += 1
            # the model's switch state over the next interval (as its RK4 integrates it)
            if x_sw >= SWITCH_THRESHOLD or float(_F_SWITCH(x, 0.0, p)) > 0.5:
                x_sw += s.dt_s
    return compared


def _chain(items: list[tuple], start: tuple[float, float, float]) -> list[dict]:
    """Scenario ``segments`` items chained from pose ``start``: ``("line", length)`` or
    ``("arc", radius, dir, sweep_deg)``."""
    n, e, chi = start
    out = []
    for it in items:
        if it[0] == "line":
            n2, e2 = n + it[1] * math.cos(chi), e + it[1] * math.sin(chi)
            out.append({"type": "line", "start_m": [n, e], "end_m": [n2, e2]})
            n, e = n2, e2
        else:
            _, r, d, sweep = it
            # centre to the right (cw, d=+1) or left (ccw) of the course
            c_n, c_e = n + d * r * math.cos(chi + math.pi / 2), e + d * r * math.sin(chi + math.pi / 2)
            b0 = math.atan2(e - c_e, n - c_n)
            out.append({"type": "arc", "center_m": [c_n, c_e], "radius_m": r,
                        "direction": "cw" if d > 0 else "ccw", "start_deg": math.degrees(b0),
                        "sweep_deg": sweep})
            arc = Arc((c_n, c_e), r, d, b0, math.radians(sweep))
            n, e, chi = arc.end_pose()
    return out


def _path(mission: dict) -> MissionPath:
    scn = validate_scenario({"name": "view", "duration_s": 10, "mission": mission})
    return build_path(scn.mission, V_MPS, BANK_LIMIT)


def test_figure_eight_of_full_circles() -> None:
    """Two 360 deg arcs of 70 m: the model sees the circle the tracker flies, at the junction too."""
    items = _chain([("arc", 70.0, 1, 360.0), ("arc", 70.0, -1, 360.0)], (0.0, 0.0, 0.0))
    path = _path({"type": "segments", "items": items, "loop": True})
    assert check_view(path, offset_m=3.0, duration_s=70.0) > 1000


def test_paper_switch_view_fails_on_full_circles() -> None:
    """Without the tracker's remaining length (``active_remaining_m=None``, as geometry alone)
    a full circle's end is its start: the model would switch to the other circle at once."""
    items = _chain([("arc", 70.0, 1, 360.0), ("arc", 70.0, -1, 360.0)], (0.0, 0.0, 0.0))
    path = _path({"type": "segments", "items": items, "loop": True})
    tracker = MissionTracker(path)
    pts, courses = _samples(path, 0.0, 2.0)
    tracker.update(pts[2])
    state = _state(pts[2], courses[2], 0.1)
    for remaining, endless in ((None, False), (tracker.remaining_m, True)):
        inp = GuidanceInput(0.1, state, np.zeros(3), tracker.active, tracker.next, tracker.upcoming(4), remaining)
        p = GUIDANCE.model_parameters(inp)
        x = np.array([pts[4][0], pts[4][1], 0.0, courses[4], 0.0, 0.0])
        assert (float(_F_SWITCH(x, 0.0, p)) > 0.5) is not endless


_items = st.lists(
    st.one_of(
        st.tuples(st.just("line"), st.floats(20.0, 150.0)),
        st.tuples(st.just("arc"), st.floats(40.0, 120.0), st.sampled_from([1, -1]), st.floats(20.0, 720.0)),
    ),
    min_size=2, max_size=5)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(items=_items, offset=st.floats(-5.0, 5.0))
def test_generated_segments_missions(items, offset) -> None:
    """Smoothly joined lines and arcs (sweeps 20-720 deg, either direction), then a long line
    so that every call's horizon lies on the mission."""
    path = _path({"type": "segments", "items": _chain(items + [("line", 120.0)], (0.0, 0.0, 0.3))})
    total_s = sum(seg.length_m for seg in path.segments) / V_MPS
    assert check_view(path, offset, duration_s=min(total_s, 120.0), call_every=10) > 0


_waypoint = st.tuples(st.floats(-150.0, 150.0), st.floats(-150.0, 150.0), st.floats(0.0, 359.0))


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(wps=st.lists(_waypoint, min_size=3, max_size=5), loop=st.booleans(), offset=st.floats(-5.0, 5.0))
def test_generated_dubins_missions(wps, loop, offset) -> None:
    """Dubins words with loops (waypoints closer than a turn diameter give 270-360 deg arcs)."""
    ring = wps + wps[:1] if loop else wps
    assume(all(math.dist(a[:2], b[:2]) > 1.0 for a, b in zip(ring, ring[1:])))
    path = _path({"type": "dubins", "waypoints": [list(w) for w in wps], "loop": loop})
    total_s = sum(seg.length_m for seg in path.segments) / V_MPS
    assert check_view(path, offset, duration_s=min(total_s * (2 if loop else 1), 120.0), call_every=10) > 0

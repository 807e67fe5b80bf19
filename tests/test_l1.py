"""L1 guidance: signs of the line and loiter laws, and closed loops on a kinematic model."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

from controllers.guidance.base import GuidanceInput
from controllers.guidance.l1 import L1Guidance
from harness.frames import G_MPS2
from harness.mission.builder import MissionPath, build_path
from harness.mission.geometry import CCW, CW, Arc, Line, Segment
from harness.mission.tracker import MissionTracker
from harness.plant.state import AircraftState
from harness.scenario import BoxMission, CircleMission, validate_scenario

log = logging.getLogger(__name__)

BANK_LIMIT = math.radians(35.0)
V_MPS = 14.0


def _state(n: float, e: float, course_rad: float, speed_mps: float = V_MPS, *,
           heading_air_rad: float | None = None, airspeed_mps: float | None = None,
           wind_ne: tuple[float, float] = (0.0, 0.0), bank_rad: float = 0.0) -> AircraftState:
    vn, ve = speed_mps * math.cos(course_rad), speed_mps * math.sin(course_rad)
    return AircraftState(
        t_s=0.0, north_m=n, east_m=e, alt_m=100.0,
        airspeed_mps=airspeed_mps if airspeed_mps is not None else speed_mps, groundspeed_mps=speed_mps,
        vn_mps=vn, ve_mps=ve, vd_mps=0.0,
        heading_air_rad=course_rad if heading_air_rad is None else heading_air_rad, course_rad=course_rad,
        bank_rad=bank_rad, bank_rate_rps=0.0, p_rps=0.0, q_rps=0.0, r_rps=0.0, pitch_rad=0.0,
        yaw_rad=course_rad, alpha_rad=0.0, beta_rad=0.0, throttle=0.5,
        wind_n_mps=wind_ne[0], wind_e_mps=wind_ne[1])


def _bank(l1: L1Guidance, seg: Segment | None, state: AircraftState) -> float:
    return l1.step(GuidanceInput(0.0, state, np.array([state.wind_n_mps, state.wind_e_mps, 0.0]),
                                 seg, None)).bank_ref_rad


NORTH = Line((0.0, 0.0), (1000.0, 0.0))
CIRCLE_CW = Arc((0.0, 0.0), 60.0, CW)
CIRCLE_CCW = Arc((0.0, 0.0), 60.0, CCW)


# --------------------------------------------------------------------------- line law signs
def test_line_signs() -> None:
    l1 = L1Guidance(BANK_LIMIT)
    assert _bank(l1, NORTH, _state(100.0, -20.0, 0.0)) > 0.0  # left of the line, along it: turn right
    assert _bank(l1, NORTH, _state(100.0, 20.0, 0.0)) < 0.0  # right of it: turn left
    assert _bank(l1, NORTH, _state(100.0, 0.0, 0.0)) == pytest.approx(0.0, abs=1e-12)
    assert _bank(l1, NORTH, _state(100.0, 0.0, -0.3)) > 0.0  # on it, heading left of it: turn right
    assert _bank(l1, NORTH, _state(100.0, 0.0, 0.3)) < 0.0
    # mirror symmetry
    b1 = _bank(l1, NORTH, _state(100.0, -7.0, 0.1))
    b2 = _bank(l1, NORTH, _state(100.0, 7.0, -0.1))
    assert b1 == pytest.approx(-b2)


def test_line_eta_limited_and_bank_clamped() -> None:
    l1 = L1Guidance(BANK_LIMIT)
    # flying away from the line at right angles: eta saturates at 90 deg, a = K v^2 / L1
    a_max = 4 * 0.75**2 * V_MPS**2 / (0.75 * 20.0 / math.pi * V_MPS)
    assert _bank(l1, NORTH, _state(100.0, -300.0, -math.pi / 2)) == pytest.approx(math.atan(a_max / G_MPS2))
    assert _bank(l1, NORTH, _state(100.0, 300.0, math.pi / 2)) == pytest.approx(-math.atan(a_max / G_MPS2))
    tight = L1Guidance(math.radians(20.0))  # and the bank limit clamps it
    assert _bank(tight, NORTH, _state(100.0, -300.0, -math.pi / 2)) == pytest.approx(math.radians(20.0))
    out = l1.step(GuidanceInput(0.0, _state(100.0, -5.0, 0.0), np.zeros(3), NORTH, None))
    assert out.status == "ok" and not out.failed and out.solve_ms >= 0.0
    assert out.extras["l1_distance_m"] == pytest.approx(0.75 * 20.0 / math.pi * V_MPS)
    # the unclamped law: a = K v^2 / L1 sin(eta1), sin(eta1) = e / L1 when parallel
    l1_m = out.extras["l1_distance_m"]
    assert out.extras["lateral_accel_mps2"] == pytest.approx(4 * 0.75**2 * V_MPS**2 / l1_m * 5.0 / l1_m)
    assert out.bank_ref_rad == pytest.approx(math.atan(out.extras["lateral_accel_mps2"] / G_MPS2))


def test_far_behind_start_flies_to_start() -> None:
    l1 = L1Guidance(BANK_LIMIT)
    line = Line((0.0, 0.0), (0.0, 500.0))  # flying east
    # 300 m west of A flying north: A is to the right (east), the line law alone would
    # only see "on the line's extension"
    bank = _bank(l1, line, _state(0.0, -300.0, 0.0))
    assert bank > 0.0
    # pointing straight at A: no turn
    assert _bank(l1, line, _state(0.0, -300.0, math.pi / 2)) == pytest.approx(0.0, abs=1e-9)


# --------------------------------------------------------------------------- loiter law signs
@pytest.mark.parametrize(("arc", "course"), [(CIRCLE_CW, math.pi / 2), (CIRCLE_CCW, -math.pi / 2)])
def test_loiter_on_circle_gives_centripetal_bank(arc: Arc, course: float) -> None:
    l1 = L1Guidance(BANK_LIMIT)
    bank = _bank(l1, arc, _state(60.0, 0.0, course))  # north of the centre, flying the tangent
    assert bank == pytest.approx(arc.direction * math.atan(V_MPS**2 / 60.0 / G_MPS2))


def test_loiter_radial_error_signs() -> None:
    l1 = L1Guidance(BANK_LIMIT)
    on = _bank(l1, CIRCLE_CW, _state(60.0, 0.0, math.pi / 2))
    assert _bank(l1, CIRCLE_CW, _state(70.0, 0.0, math.pi / 2)) > on  # outside cw: more right bank
    assert _bank(l1, CIRCLE_CW, _state(50.0, 0.0, math.pi / 2)) < on  # inside cw: less
    on_ccw = _bank(l1, CIRCLE_CCW, _state(60.0, 0.0, -math.pi / 2))
    assert _bank(l1, CIRCLE_CCW, _state(70.0, 0.0, -math.pi / 2)) < on_ccw  # outside ccw: more left
    assert _bank(l1, CIRCLE_CCW, _state(50.0, 0.0, -math.pi / 2)) > on_ccw


def test_loiter_capture_from_far_outside() -> None:
    l1 = L1Guidance(BANK_LIMIT)
    # 400 m north, flying straight at the centre: capture mode, no turn
    out = l1.step(GuidanceInput(0.0, _state(400.0, 0.0, math.pi), np.zeros(3), CIRCLE_CW, None))
    assert out.extras["mode"] == "capture"
    assert out.bank_ref_rad == pytest.approx(0.0, abs=1e-9)
    # flying north, straight away from it: a full turn at eta = +90 deg (atan2(0, -v) = +pi)
    assert _bank(l1, CIRCLE_CW, _state(400.0, 0.0, 0.0)) > math.radians(30.0)
    # flying east 400 m north of the centre: the centre is to the right
    assert _bank(l1, CIRCLE_CW, _state(400.0, 0.0, math.pi / 2)) > 0.0


def test_finite_arc_uses_loiter_law() -> None:
    l1 = L1Guidance(BANK_LIMIT)
    arc = Arc((0.0, 0.0), 60.0, CW, start_rad=-1.0, sweep_rad=1.5)
    for s in (_state(65.0, 3.0, 1.4), _state(40.0, -20.0, 2.0), _state(200.0, 50.0, -2.0)):
        l1.reset(None)  # type: ignore[arg-type]
        a = _bank(l1, arc, s)
        l1.reset(None)  # type: ignore[arg-type]
        assert a == _bank(l1, CIRCLE_CW, s)


def test_uses_only_ground_velocity() -> None:
    """Same position and ground velocity, different wind / airspeed / heading: same bank."""
    l1 = L1Guidance(BANK_LIMIT)
    for seg in (NORTH, CIRCLE_CW):
        calm = _bank(l1, seg, _state(80.0, -12.0, 0.4))
        windy = _bank(l1, seg, _state(80.0, -12.0, 0.4, heading_air_rad=1.2, airspeed_mps=20.0,
                                      wind_ne=(3.0, -9.0)))
        assert windy == calm


def test_no_segment_wings_level_and_from_scenario() -> None:
    l1 = L1Guidance(BANK_LIMIT)
    assert _bank(l1, None, _state(0.0, 0.0, 0.0)) == 0.0
    scn = validate_scenario({"name": "t", "duration_s": 10, "mission": {"type": "circle", "radius_m": 60},
                             "guidance": {"controller": "l1", "bank_limit_deg": 30,
                                          "l1": {"period_s": 17, "damping": 0.8}}})
    g = L1Guidance.from_scenario(scn)
    assert g.name == "l1" and g.period_s == 17 and g.damping == 0.8
    assert g.bank_limit_rad == pytest.approx(math.radians(30))
    with pytest.raises(ValueError):
        L1Guidance(BANK_LIMIT, period_s=0.0)


# --------------------------------------------------------------------------- closed loops
def _fly(path: MissionPath, n0: float, e0: float, xi0: float, duration_s: float, *,
         wind_ne: tuple[float, float] = (0.0, 0.0), dt_s: float = 0.01, guidance_every: int = 5,
         bank_tau_s: float = 0.3) -> tuple[np.ndarray, np.ndarray, MissionTracker]:
    """Kinematic aircraft: n' = V cos xi + w_n, e' = V sin xi + w_e, xi' = g tan(mu) / V,
    first-order bank lag ``bank_tau_s``; Euler steps of ``dt_s``; the mission tracker and
    L1 at 1 / (dt * guidance_every) Hz. Returns times and cross-track errors (``docs/conventions.md`` sign)
    at the guidance calls, and the tracker."""
    l1 = L1Guidance(BANK_LIMIT)
    tracker = MissionTracker(path)
    n, e, xi, mu, mu_r = n0, e0, xi0, 0.0, 0.0
    ts, ets = [], []
    steps = int(round(duration_s / dt_s))
    for k in range(steps):
        vn, ve = V_MPS * math.cos(xi) + wind_ne[0], V_MPS * math.sin(xi) + wind_ne[1]
        if k % guidance_every == 0:
            chi = math.atan2(ve, vn)
            p = np.array([n, e])
            tracker.update(p, np.array([vn, ve]))
            st = _state(n, e, chi, math.hypot(vn, ve), heading_air_rad=xi, airspeed_mps=V_MPS,
                        wind_ne=wind_ne, bank_rad=mu)
            inp = GuidanceInput(k * dt_s, st, np.array([*wind_ne, 0.0]), tracker.active, tracker.next)
            if k == 0:
                l1.reset(inp)
            mu_r = l1.step(inp).bank_ref_rad
            assert abs(mu_r) <= BANK_LIMIT + 1e-12
            ts.append(k * dt_s)
            ets.append(tracker.errors(p, chi).xtrack_m)
        n += vn * dt_s
        e += ve * dt_s
        xi += G_MPS2 * math.tan(mu) / V_MPS * dt_s
        mu += (mu_r - mu) / bank_tau_s * dt_s
    return np.array(ts), np.array(ets), tracker


def test_closed_loop_converges_to_line() -> None:
    # 50 m left of a north-going line, flying east toward it at 90 deg
    path = MissionPath((Line((0.0, 0.0), (2000.0, 0.0)),), kind="line")
    t, et, _ = _fly(path, 0.0, -50.0, math.pi / 2, 80.0)
    settled = np.abs(et[t >= 40.0])
    log.info("L1 line: settled max |e_t| = %.3g m", settled.max())
    assert et[0] == pytest.approx(-50.0)
    assert settled.max() < 0.5
    assert np.abs(et[t >= 60.0]).max() < 0.05
    assert et.max() < 0.15 * 50.0  # overshoot to the other side stays small (measured 6.4 m)


@pytest.mark.parametrize("direction", ["cw", "ccw"])
def test_closed_loop_converges_to_circle(direction: str) -> None:
    # the paper's start in calm air: 100 m north of the centre, heading north (away)
    path = build_path(CircleMission(type="circle", radius_m=60.0, direction=direction), V_MPS, BANK_LIMIT)
    t, et, tracker = _fly(path, 100.0, 0.0, 0.0, 120.0)
    settled = np.abs(et[t >= 60.0])
    log.info("L1 circle %s: settled max |e_t| = %.3g m", direction, settled.max())
    assert settled.max() < 0.5
    assert tracker.segments_completed == 0


def test_closed_loop_box_with_tracker() -> None:
    """Finite corner arcs flown with the loiter law, switched by the mission tracker."""
    path = build_path(BoxMission(type="box", size_m=(300, 200), turn_radius_m=40, direction="cw"),
                      V_MPS, BANK_LIMIT)
    n0, e0, h0 = path.segments[0].start_pose()
    duration = 1.5 * path.length_m / V_MPS
    t, et, tracker = _fly(path, n0, e0, h0, duration)
    log.info("L1 box: max |e_t| = %.3g m, rms %.3g m", np.abs(et).max(), np.sqrt(np.mean(et**2)))
    assert tracker.segments_completed >= len(path.segments) + 3  # a lap and a bit
    assert np.abs(et).max() < 3.5


def test_without_diagnostics_the_same_bank_reference_and_no_extras():
    """``set_diagnostics(False)`` (the run loop's setting) drops the extras only."""
    rng = np.random.default_rng(5)
    on, off = L1Guidance(math.radians(35.0)), L1Guidance(math.radians(35.0))
    off.set_diagnostics(False)
    for seg in (Line((0.0, 0.0), (300.0, 100.0)), Arc((50.0, 20.0), 60.0, -1)):
        for _ in range(50):
            n, e = rng.uniform(-200, 200, 2)
            st = _state(float(n), float(e), float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(8, 20)))
            inp = GuidanceInput(0.0, st, np.zeros(3), seg, None)
            a, b = on.step(inp), off.step(inp)
            assert a.bank_ref_rad == b.bank_ref_rad and a.extras and b.extras == {}

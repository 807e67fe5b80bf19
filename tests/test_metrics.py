"""Metrics (``docs/metrics.md``) on synthetic runs with known answers.

:func:`circle_run` (also imported by the other output tests) flies a clockwise loiter with a
known radial offset: ``offset_before_m`` outside the circle before ``settle_s`` and
``offset_after_m`` after it, a course error alternating ``+-course_err_rad``, a bank
reference alternating ``+-bank_wiggle_rad`` around the steady-turn bank, altitude
alternating ``+-alt_wiggle_m`` around the setpoint and a constant airspeed bias.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from harness.frames import G_MPS2
from harness.metrics import BANK_LIMIT_TOL_RAD, compute_metrics
from harness.mission.geometry import CW, Arc
from harness.runlog import COLUMNS, RunResult

RADIUS_M = 60.0
AIRSPEED_MPS = 14.0
ALT_SP_M = 100.0


EST_POS_ERR_M = 0.3
EST_WIND_ERR_MPS = 0.5


def circle_run(*, duration_s: float = 40.0, rate_hz: float = 20.0, settle_s: float = 20.0,
               offset_before_m: float = 5.0, offset_after_m: float = 2.0, course_err_rad: float = 0.1,
               bank_wiggle_rad: float = 0.02, alt_wiggle_m: float = 1.5, airspeed_bias_mps: float = 0.4,
               controller: str = "nmpc", horizons: bool = True, bank_limit_rad: float = math.radians(35.0),
               wall_time_s: float = 0.5, phase_rad: float = 0.0) -> RunResult:
    """A synthetic clockwise loiter around (0, 0) of radius :data:`RADIUS_M` (see module doc)."""
    path = [Arc((0.0, 0.0), RADIUS_M, CW)]
    t = np.arange(int(round(duration_s * rate_hz))) / rate_hz
    k = np.arange(t.size)
    alt_sign = np.where(k % 2 == 0, 1.0, -1.0)
    offset = np.where(t < settle_s, offset_before_m, offset_after_m)
    r = RADIUS_M + offset
    bearing = phase_rad + np.cumsum(np.r_[0.0, np.diff(t) * AIRSPEED_MPS / r[:-1]])
    north, east = r * np.cos(bearing), r * np.sin(bearing)
    chi_d = bearing + math.pi / 2.0  # clockwise loiter: tangent 90 deg right of the radial
    course = chi_d - alt_sign * course_err_rad  # e_chi = chi_d - chi = +-course_err_rad
    errs = [path[0].errors(np.array([n, e]), c) for n, e, c in zip(north, east, course)]
    mu0 = math.atan(AIRSPEED_MPS**2 / (G_MPS2 * RADIUS_M))
    cols = {name: np.zeros(t.size) for name in COLUMNS}
    cols.update({
        "t_s": t, "north_m": north, "east_m": east, "alt_m": ALT_SP_M + alt_sign * alt_wiggle_m,
        "airspeed_mps": np.full(t.size, AIRSPEED_MPS + airspeed_bias_mps),
        "airspeed_ref_mps": np.full(t.size, AIRSPEED_MPS),
        "groundspeed_mps": np.full(t.size, AIRSPEED_MPS), "heading_air_rad": course, "course_rad": course,
        "bank_rad": np.full(t.size, mu0), "bank_ref_rad": mu0 + alt_sign * bank_wiggle_rad,
        "pitch_rad": np.full(t.size, 0.05), "throttle": np.full(t.size, 0.6),
        "wind_n_mps": np.zeros(t.size), "wind_e_mps": np.full(t.size, -3.0), "wind_d_mps": np.zeros(t.size),
        "segment": np.zeros(t.size),
        "xtrack_m": np.array([e.xtrack_m for e in errs]),
        "course_err_rad": np.array([e.course_err_rad for e in errs]),
        "solve_ms": np.where(k == 7, 2.0, 0.3) if controller == "nmpc" else np.full(t.size, math.nan),
        # guidance was given a position 0.3 m north of the truth and a wind 0.5 m/s north of it
        "est_north_m": north + EST_POS_ERR_M, "est_east_m": east,
        "est_wind_n_mps": np.full(t.size, EST_WIND_ERR_MPS), "est_wind_e_mps": np.full(t.size, -3.0),
        "est_xtrack_m": np.array([path[0].errors(np.array([n + EST_POS_ERR_M, e]), c).xtrack_m
                                  for n, e, c in zip(north, east, course)]),
        "latency_ms": np.full(t.size, 25.0),
    })
    h_t, h_ne = [], []
    if horizons:
        for ti, b, ri in zip(t, bearing, r):
            bb = b + np.arange(41) * 0.1 * AIRSPEED_MPS / ri
            h_t.append(float(ti))
            h_ne.append(np.column_stack([RADIUS_M * np.cos(bb), RADIUS_M * np.sin(bb)]))
    return RunResult(scenario_name="circle_offset", controller=controller, plant="kinematic", columns=cols,
                     path=path, horizons_t_s=h_t, horizons_ne=h_ne, wall_time_s=wall_time_s,
                     solver_failures=1, segments_completed=0, settle_s=settle_s,
                     setpoints={"airspeed_mps": AIRSPEED_MPS, "alt_m": ALT_SP_M}, bank_limit_rad=bank_limit_rad)


def test_known_offsets_give_known_errors() -> None:
    res = circle_run()
    m = compute_metrics(res)
    t = res.columns["t_s"]
    n_before, n_after = int(np.sum(t < 20.0)), int(np.sum(t >= 20.0))
    # outside a clockwise circle is left of the path: e_t = -offset
    assert np.allclose(res.columns["xtrack_m"], -np.where(t < 20.0, 5.0, 2.0), atol=1e-9)
    assert m["xtrack_rms_m"] == pytest.approx(math.sqrt((n_before * 25.0 + n_after * 4.0) / t.size), rel=1e-12)
    assert m["xtrack_max_m"] == pytest.approx(5.0, rel=1e-12)
    assert m["xtrack_rms_settled_m"] == pytest.approx(2.0, rel=1e-12)
    assert m["xtrack_max_settled_m"] == pytest.approx(2.0, rel=1e-12)
    assert m["settled_rows"] == n_after
    assert m["course_err_rms_deg"] == pytest.approx(math.degrees(0.1), rel=1e-9)
    assert m["alt_err_rms_m"] == pytest.approx(1.5, rel=1e-12)
    assert m["airspeed_err_rms_mps"] == pytest.approx(0.4, rel=1e-12)
    assert m["bank_ref_step_mean_deg"] == pytest.approx(math.degrees(0.04), rel=1e-9)
    mu0 = res.columns["bank_rad"][0]
    assert m["bank_ref_max_abs_deg"] == pytest.approx(math.degrees(mu0 + 0.02), rel=1e-12)
    assert m["bank_ref_limit_violations"] == 0
    assert m["no_data"] == []


def test_identification_timing_and_counts() -> None:
    m = compute_metrics(circle_run(wall_time_s=0.5))
    assert (m["scenario"], m["controller"], m["plant"]) == ("circle_offset", "nmpc", "kinematic")
    assert m["completed"] is True and m["failure"] is None
    assert m["sim_duration_s"] == pytest.approx(39.95)
    assert m["realtime_factor"] == pytest.approx(39.95 / 0.5)
    assert m["rows"] == 800 and m["horizons"] == 800
    assert m["solver_failures"] == 1 and isinstance(m["solver_failures"], int)
    assert m["solve_ms"]["max"] == 2.0 and m["solve_ms"]["p50"] == 0.3 and m["solve_ms"]["count"] == 800
    assert m["solve_ms"]["mean"] == pytest.approx((799 * 0.3 + 2.0) / 800)


def test_types_are_plain_python_and_json_strict() -> None:
    m = compute_metrics(circle_run())
    json.dumps(m, allow_nan=False)
    for k, v in m.items():
        assert type(v) in (str, int, float, bool, dict, list, type(None)), k
    for k in ("bank_ref_limit_violations", "solver_failures", "segments_completed", "rows"):
        assert type(m[k]) is int
    assert type(m["completed"]) is bool


def test_bank_limit_violations_count_strictly_above_limit() -> None:
    res = circle_run(bank_wiggle_rad=0.02)
    mu0 = float(res.columns["bank_rad"][0])
    # the + wiggle rows (even k) exceed a limit at mu0 + 0.01; the - rows do not
    m = compute_metrics(circle_run(bank_limit_rad=mu0 + 0.01))
    assert m["bank_ref_limit_violations"] == int(np.sum(np.arange(800) % 2 == 0))
    # a reference exactly at the limit is not a violation
    res.bank_limit_rad = mu0 + 0.02
    assert compute_metrics(res)["bank_ref_limit_violations"] == 0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1.2, 1.2, allow_nan=False), min_size=2, max_size=60),
       st.floats(0.1, 1.0))
def test_violations_and_steps_match_a_direct_count(bank_ref: list[float], limit: float) -> None:
    res = circle_run(duration_s=len(bank_ref) / 20.0, horizons=False)
    res.columns["bank_ref_rad"] = np.array(bank_ref)
    res.bank_limit_rad = limit
    m = compute_metrics(res)
    assert m["bank_ref_limit_violations"] == sum(abs(b) > limit + BANK_LIMIT_TOL_RAD for b in bank_ref)
    steps = [abs(b - a) for a, b in zip(bank_ref, bank_ref[1:])]
    assert m["bank_ref_step_mean_deg"] == pytest.approx(math.degrees(sum(steps) / len(steps)), abs=1e-9)
    assert m["bank_ref_max_abs_deg"] == pytest.approx(math.degrees(max(map(abs, bank_ref))))


def test_empty_settled_window_is_flagged_not_invented() -> None:
    m = compute_metrics(circle_run(duration_s=10.0, settle_s=20.0))
    assert m["settled_rows"] == 0
    assert m["xtrack_rms_settled_m"] == 0.0 and "xtrack_rms_settled_m" in m["no_data"]
    assert "xtrack_max_settled_m" in m["no_data"]
    assert "xtrack_rms_m" not in m["no_data"] and m["xtrack_rms_m"] == pytest.approx(5.0)


def test_no_solver_no_mission_and_nan_rows() -> None:
    res = circle_run(controller="l1", horizons=False)
    res.columns["xtrack_m"][:] = math.nan
    res.columns["course_err_rad"][::2] = math.nan
    m = compute_metrics(res)
    assert m["solve_ms"] == {"mean": None, "p50": None, "p99": None, "max": None, "count": 0}
    assert m["xtrack_rms_m"] == 0.0 and {"xtrack_rms_m", "xtrack_max_m"} <= set(m["no_data"])
    # the odd rows keep course error -0.1 rad
    assert m["course_err_rms_deg"] == pytest.approx(math.degrees(0.1))
    json.dumps(m, allow_nan=False)


def test_failed_run_and_unknown_wall_time() -> None:
    res = circle_run(wall_time_s=0.0)
    res.completed, res.failure = False, "plant diverged at t=12.3 s"
    m = compute_metrics(res)
    assert m["completed"] is False and m["failure"] == "plant diverged at t=12.3 s"
    assert m["realtime_factor"] == 0.0


def test_missing_setpoint_is_a_clear_error() -> None:
    res = circle_run()
    res.setpoints = {"airspeed_mps": 14.0}
    with pytest.raises(ValueError, match="alt_m"):
        compute_metrics(res)


def test_what_guidance_knew_is_scored_against_the_truth() -> None:
    m = compute_metrics(circle_run())
    assert m["knowledge"] == "truth"
    assert m["est_pos_err_rms_m"] == pytest.approx(EST_POS_ERR_M)
    assert m["est_wind_err_rms_mps"] == pytest.approx(EST_WIND_ERR_MPS)
    assert m["latency_ms_mean"] == m["latency_ms_max"] == 25.0
    # the position guidance was given is 0.3 m further from the centre on the north side only
    assert m["est_xtrack_rms_settled_m"] != pytest.approx(m["xtrack_rms_settled_m"])


def test_the_airspeed_error_is_against_the_reference_tecs_tracked() -> None:
    res = circle_run()
    t = res.columns["t_s"]
    # a guidance law asked for 16 m/s in the second half: the error there is 14.4 - 16
    res.columns["airspeed_ref_mps"] = np.where(t >= 20.0, 16.0, AIRSPEED_MPS)
    n_after = int(np.sum(t >= 20.0))
    m = compute_metrics(res)
    want = math.sqrt(((t.size - n_after) * 0.4**2 + n_after * 1.6**2) / t.size)
    assert m["airspeed_err_rms_mps"] == pytest.approx(want, rel=1e-12)
    assert m["airspeed_ref_max_mps"] == pytest.approx(16.0)


@pytest.mark.parametrize("setting, stored", [(0.0, 0.0), (25.0, 25.0), ("measured", "measured")])
def test_latency_setting_is_a_number_unless_measured(setting, stored) -> None:
    """issue 22: ``latency_setting_ms`` was the text "0.0"."""
    r = circle_run(duration_s=5.0)
    r.extras["latency_setting_ms"] = setting
    m = compute_metrics(r)
    assert m["latency_setting_ms"] == stored and type(m["latency_setting_ms"]) is type(stored)

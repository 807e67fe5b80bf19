"""benchmarks/nmpc_evaluation.py: its own cross-track geometry on synthetic cases, and against
the harness's logged ``xtrack_m`` on short real runs (a few seconds of JSBSim flight)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from harness.runner import RunOptions, simulate
from harness.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("nmpc_evaluation", ROOT / "benchmarks" / "nmpc_evaluation.py")
ev = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ev)

LINE_N = {"kind": "line", "a": (0.0, 0.0), "b": (100.0, 0.0)}  # northbound
LINE_NE = {"kind": "line", "a": (0.0, 0.0), "b": (100.0, 100.0)}  # toward 45 deg
ARC_CW = {"kind": "arc", "c": (0.0, 0.0), "r": 50.0, "dir": 1, "start": math.pi, "sweep": math.pi / 2}
CIRCLE_CCW = {"kind": "arc", "c": (0.0, 0.0), "r": 50.0, "dir": -1, "start": 0.0, "sweep": math.inf}


def test_signed_xtrack_is_positive_right_of_the_direction_of_flight():
    n, e = np.array([10.0, 10.0, 300.0]), np.array([3.0, -4.0, 3.0])
    np.testing.assert_allclose(ev.signed_xtrack(LINE_N, n, e), [3.0, -4.0, 3.0])  # infinite line
    # toward 45 deg: the point (0, 10) is right (south-east side) by 10 / sqrt(2)
    np.testing.assert_allclose(ev.signed_xtrack(LINE_NE, np.array([0.0]), np.array([10.0])), [10 / math.sqrt(2)])
    # clockwise: inside is right; counter-clockwise: outside is right
    np.testing.assert_allclose(ev.signed_xtrack(ARC_CW, np.array([-40.0, 0.0]), np.array([0.0, 60.0])), [10.0, -10.0])
    np.testing.assert_allclose(ev.signed_xtrack(CIRCLE_CCW, np.array([0.0]), np.array([60.0])), [10.0])


def test_segment_distance_respects_finite_ends_and_sweeps():
    np.testing.assert_allclose(ev.segment_distance(LINE_N, np.array([-3.0, 50.0, 104.0]), np.array([4.0, -2.0, 3.0])),
                               [5.0, 2.0, 5.0])
    # the cw quarter arc from bearing 180 (south point) to 270 (west point)
    d = ev.segment_distance(ARC_CW, np.array([-60.0, 0.0, 60.0]), np.array([0.0, -45.0, 0.0]))
    np.testing.assert_allclose(d, [10.0, 5.0, math.hypot(60.0, 50.0)])  # nearer end: the west point
    np.testing.assert_allclose(ev.segment_distance(CIRCLE_CCW, np.array([0.0]), np.array([-70.0])), [20.0])
    both = ev.path_distance([LINE_N, CIRCLE_CCW], np.array([0.0]), np.array([-52.0]))
    np.testing.assert_allclose(both, [2.0])


def test_recompute_picks_the_segment_each_row_names():
    xt = ev.recompute_xtrack([LINE_N, CIRCLE_CCW], np.array([10.0, 0.0, 5.0]), np.array([3.0, 60.0, 1.0]),
                             np.array([0.0, 1.0, np.nan]))
    np.testing.assert_allclose(xt[:2], [3.0, 10.0])
    assert math.isnan(xt[2])


def test_wind_changes_and_overrides():
    scn = load_scenario(ev.MISSIONS_DIR / "eval_line_wind_reversal8.yaml")
    [(at, dw)] = ev.wind_changes(scn)
    assert at == 50.0 and dw == pytest.approx(16.0)
    common, per = ev.split_overrides(["seed=3", "nmpc:guidance.nmpc.disturbance_tau_s=0.5"])
    assert common == ["seed=3"] and per == {"nmpc": ["guidance.nmpc.disturbance_tau_s=0.5"]}
    ov = ev.run_overrides("l1", "truth", 1, common, per)
    assert "guidance.nmpc.disturbance_tau_s=0.5" not in ov and ov[-3:] == [
        "guidance.controller=l1", "knowledge=truth", "seed=1"]


@pytest.mark.parametrize(("mission", "overrides"), [
    ("eval_lawnmower_wind5.yaml", ["duration_s=40"]),  # a line, then an arc: both kinds of segment
    ("eval_line_wind_reversal8.yaml", ["duration_s=4"]),
])
def test_recomputed_xtrack_matches_the_harness_on_a_real_run(mission, overrides):
    scn = load_scenario(ev.MISSIONS_DIR / mission, [*overrides, "guidance.controller=l1"])
    result = simulate(scn, options=RunOptions(progress=False))
    assert result.completed
    rec = ev.analyse(result.columns, result.path, scn)
    assert rec["xtrack_diff_max_m"] < 1e-9
    seg = result.columns["segment"]
    assert np.isfinite(seg).all()
    if mission.startswith("eval_lawn"):
        assert seg.max() >= 1  # reached the arc
        settled = result.columns["t_s"] >= scn.metrics.settle_s
        assert rec["settled_rows"] == settled.sum() > 0
        assert rec["rms_settled_m"] == pytest.approx(math.sqrt(np.mean(result.columns["xtrack_m"][settled] ** 2)),
                                                     abs=1e-9)


def test_every_evaluation_mission_loads_and_is_in_scope():
    files = ev.mission_files()
    assert len(files) >= 28
    names = [f.stem for f in files]
    assert len(set(names)) == len(names)
    for f in files:
        scn = load_scenario(f)
        assert scn.name == f.stem
        assert ev.max_wind_mps(scn) <= ev.MAX_WIND_RATIO * scn.setpoints.airspeed_mps


def _summary(kind: str, nmpc: float, l1: float, npfg: float) -> dict:
    info = {"kind": kind, "lines_only": kind == "line", "wind_changes": [], "calm": True, "radius_m": 80.0}
    laws = {c: {"rms": v, "bank_step": 0.1, "completed": True} for c, v in (("nmpc", nmpc), ("l1", l1), ("npfg", npfg))}
    return {"info": info, "by_knowledge": {"estimated": laws, "truth": laws}}


@pytest.mark.parametrize("kind", ["line", "circle"])
def test_navigation_floor_allows_ten_percent_on_any_geometry_below_half_a_metre(kind):
    at_floor = ev.acceptance({"m": _summary(kind, 0.27, 0.25, 0.26)})["m"]["criteria"]["i"]
    assert at_floor["floor"] and at_floor["limit"] == 1.1 and at_floor["pass"]
    above = ev.acceptance({"m": _summary(kind, 0.62, 0.60, 0.61)})["m"]["criteria"]["i"]
    assert not above["floor"] and above["limit"] == 1.0 and not above["pass"]

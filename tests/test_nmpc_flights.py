"""The NMPC flying the real JSBSim Techpod (issue 5 acceptance items)."""

from __future__ import annotations

import numpy as np

from harness.cli import resolve_scenario_path
from harness.metrics import compute_metrics
from harness.runner import RunOptions, simulate
from harness.scenario import load_scenario


def fly(name: str, controller: str, *overrides: str):
    scn = load_scenario(resolve_scenario_path(name), [f"guidance.controller={controller}", *overrides])
    res = simulate(scn, options=RunOptions(progress=False))
    assert res.completed, res.failure
    return res, compute_metrics(res)


def test_nmpc_calm_line_and_circle():
    res, m = fly("line_calm", "nmpc")
    t, e = res.columns["t_s"], res.columns["xtrack_m"]
    assert np.abs(e[t >= 30.0]).max() < 1.0
    assert m["solver_failures"] == 0 and m["bank_ref_limit_violations"] == 0
    _, m = fly("circle_calm", "nmpc")
    assert m["xtrack_rms_settled_m"] < 1.5


def test_nmpc_beats_l1_in_crosswind_and_strong_wind_loiter():
    for name in ("line_crosswind", "loiter_strong_wind"):
        _, m_nmpc = fly(name, "nmpc")
        _, m_l1 = fly(name, "l1")
        assert m_nmpc["xtrack_rms_settled_m"] < m_l1["xtrack_rms_settled_m"], name
        assert m_nmpc["bank_ref_limit_violations"] == 0


def test_nmpc_flies_calm_box_and_dubins_within_3_m():
    """Calm air, default weights: every segment flown, settled max |e_t| < 3 m."""
    cases = {"box": ("wind.steady.speed_mps=0",), "dubins_5wp": ()}
    for name, overrides in cases.items():
        res, m = fly(name, "nmpc", *overrides)
        # the box loops (8 segments a lap); the Dubins path ends after its last segment
        assert m["segments_completed"] >= len(res.path), (name, m["segments_completed"])
        assert m["xtrack_max_settled_m"] < 3.0, (name, m["xtrack_max_settled_m"])
        assert m["solver_failures"] == 0 and m["bank_ref_limit_violations"] == 0

"""L1 guidance flying the real JSBSim Techpod on the shipped missions (issue 3 acceptance)."""

from __future__ import annotations

import numpy as np
import pytest

from harness.cli import resolve_scenario_path
from harness.metrics import compute_metrics
from harness.runner import RunOptions, simulate
from harness.scenario import load_scenario


def fly(name: str, **kw):
    scn = load_scenario(resolve_scenario_path(name), ["guidance.controller=l1"])
    res = simulate(scn, options=RunOptions(progress=False, **kw))
    assert res.completed, res.failure
    return res, compute_metrics(res)


def test_l1_calm_line_converges_below_1m():
    res, _ = fly("line_calm")
    t, e = res.columns["t_s"], res.columns["xtrack_m"]
    assert np.abs(e[t >= 30.0]).max() < 1.0


def test_l1_crosswind_line_converges_below_2m():
    res, _ = fly("line_crosswind")
    t, e = res.columns["t_s"], res.columns["xtrack_m"]
    assert np.abs(e[t >= 30.0]).max() < 2.0
    assert abs(res.columns["wind_e_mps"].mean() + 8.0) < 0.01  # the crosswind was really there


def test_l1_calm_circle_settled_rms_below_2m():
    _, m = fly("circle_calm")
    assert m["xtrack_rms_settled_m"] < 2.0


@pytest.mark.parametrize("name", ["box", "dubins_5wp"])
def test_l1_box_and_dubins_complete_every_segment(name):
    res, m = fly(name)
    n_segments = len(res.path)
    assert m["segments_completed"] >= n_segments
    seg = res.columns["segment"]
    assert set(np.unique(seg).astype(int)) == set(range(n_segments))

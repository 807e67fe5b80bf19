"""NmpcGuidance: interface, fallback, in-horizon switching, and kinematic closed loops.

The strong-wind loiter is the paper's simulation case: circle
R = 60 m at the origin, clockwise, start 100 m north heading north, V = 14 m/s, wind
east -10 m/s, bank limit 35 deg, guidance every 0.05 s, 50 s, settled from t = 20 s.
"""

from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np
import pytest

from controllers.guidance.base import GuidanceInput
from controllers.guidance.nmpc.controller import (
    KinematicLoopResult,
    NmpcGuidance,
    fly_kinematic,
    resolvable_next_segment,
)
from controllers.guidance.nmpc.ocp import align_plan
from controllers.guidance.nmpc.solver import RtiSolver
from harness.mission.geometry import Arc, Line
from harness.plant.kinematic import KinematicPlant
from harness.scenario import NmpcSettings, RollModel, validate_scenario

log = logging.getLogger(__name__)

BANK_LIMIT = math.radians(35.0)
ROLL = RollModel(b0=13.48, a1=6.577, a0=13.97)
LOITER = Arc((0.0, 0.0), 60.0, 1)
LINE = Line((0.0, 0.0), (200.0, 0.0))
TURN = Arc((200.0, 60.0), 60.0, 1, start_rad=-math.pi / 2, sweep_rad=math.pi)  # right turn after LINE


def nmpc(**kw) -> NmpcGuidance:
    return NmpcGuidance(BANK_LIMIT, NmpcSettings(**kw), ROLL)


def input_at(plant_state, t_s, active=LOITER, nxt=None, wind=(0.0, -10.0, 0.0),
             upcoming=()) -> GuidanceInput:
    return GuidanceInput(t_s=t_s, state=dataclasses.replace(plant_state, t_s=t_s),
                         wind_ned_mps=np.array(wind), active=active, next=nxt, upcoming=tuple(upcoming))


def loiter(guidance: NmpcGuidance, wind_e: float = -10.0, duration_s: float = 50.0) -> KinematicLoopResult:
    return fly_kinematic(guidance, KinematicPlant.from_roll_model(ROLL), LOITER, None, (0.0, wind_e, 0.0), duration_s,
                         rate_hz=20.0, north_m=100.0, east_m=0.0, airspeed_mps=14.0, heading_rad=0.0)


# --------------------------------------------------------------------------- interface
def test_from_scenario() -> None:
    scn = validate_scenario({
        "name": "t", "duration_s": 10, "plant": "kinematic",
        "roll_model": {"b0": 12.0, "a1": 6.0, "a0": 12.5},
        "mission": {"type": "circle", "radius_m": 60, "direction": "cw"},
        "guidance": {"bank_limit_deg": 30, "nmpc": {"horizon": 20, "deviation_penalty": False}},
    })
    g = NmpcGuidance.from_scenario(scn)
    assert g.name == "nmpc"
    assert g.bank_limit_rad == pytest.approx(math.radians(30))
    assert g.ocp.horizon == 20 and g.roll_model.b0 == 12.0
    assert not g.settings.deviation_penalty


def test_step_output() -> None:
    g = nmpc(horizon=20)
    state = KinematicPlant.from_roll_model(ROLL).reset(100.0, 0.0, 100.0, 14.0, 0.0)
    inp = input_at(state, 0.0)
    g.reset(inp)
    out = g.step(inp)
    assert out.status == "ok" and not out.failed
    assert math.isfinite(out.bank_ref_rad) and abs(out.bank_ref_rad) <= BANK_LIMIT
    assert out.predicted_ne.shape == (21, 2)
    np.testing.assert_allclose(out.predicted_ne[0], [100.0, 0.0], atol=1e-9)
    assert math.isfinite(out.cost) and out.solve_ms > 0
    assert out.extras["predicted_e_t"].shape == (21,)
    assert out.extras["predicted_e_t"][0] == pytest.approx(-40.0, abs=1e-6)  # 40 m outside, cw


def test_plan_change_reference_is_time_aligned() -> None:
    g = nmpc(horizon=20)
    state = KinematicPlant.from_roll_model(ROLL).reset(100.0, 0.0, 100.0, 14.0, 0.0)
    g.step(input_at(state, 0.0))
    plan = g.plan_rad
    g.step(input_at(state, 0.05))  # half a node later
    np.testing.assert_allclose(g.plan_change_reference_rad, align_plan(plan, 0.5))


def test_failure_falls_back_on_shifted_plan_and_recovers() -> None:
    g = nmpc(horizon=20)
    state = KinematicPlant.from_roll_model(ROLL).reset(100.0, 0.0, 100.0, 14.0, 0.0)
    for k in range(5):
        g.step(input_at(state, 0.05 * k))
    plan = g.plan_rad
    bad = dataclasses.replace(state, north_m=math.nan)
    out = g.step(input_at(bad, 0.25))
    assert out.failed and out.status == "invalid_input"
    assert math.isfinite(out.bank_ref_rad) and abs(out.bank_ref_rad) <= BANK_LIMIT
    assert out.bank_ref_rad == pytest.approx(align_plan(plan, 0.5)[0])
    assert np.all(np.isfinite(out.predicted_ne))
    out = g.step(input_at(state, 0.30, wind=(math.nan, 0.0, 0.0)))
    assert out.failed and math.isfinite(out.bank_ref_rad)
    out = g.step(input_at(state, 0.35, active=None))
    assert out.failed and out.status == "no_path" and abs(out.bank_ref_rad) <= BANK_LIMIT
    out = g.step(input_at(state, 0.40))
    assert not out.failed and out.status == "ok"


def test_in_horizon_switch_to_next_segment() -> None:
    """Near the end of a line followed by a right turn, the predicted e_t after the switch
    point refers to the arc, before it to the line."""
    g = nmpc(horizon=40)
    state = KinematicPlant.from_roll_model(ROLL).reset(175.0, 0.0, 100.0, 14.0, 0.0)
    for k in range(8):
        out = g.step(input_at(state, 0.05 * k, active=LINE, nxt=TURN, wind=(0.0, 0.0, 0.0)))
    assert out.status == "ok"
    e_t = out.extras["predicted_e_t"]
    on_line, on_arc, distinct = 0, 0, 0
    for p, e in zip(out.predicted_ne, e_t):
        along = LINE.along_m(p)
        e_line = LINE.errors(p, 0.0).xtrack_m
        e_arc = TURN.errors(p, 0.0).xtrack_m
        if along < LINE.length_m:                         # before the end point: the line
            assert e == pytest.approx(e_line, abs=1e-6)
            on_line += 1
        elif along > LINE.length_m + 2.0 * 14.0 * 0.1:     # two nodes past it: the arc
            assert e == pytest.approx(e_arc, abs=1e-6)
            on_arc += 1
            distinct += abs(e_arc - e_line) > 0.5         # nodes where the two really differ
    assert on_line >= 5 and on_arc >= 10 and distinct >= 5
    assert out.predicted_ne[-1, 1] > 3.0                  # the plan turns right onto the arc


def test_a_piece_shorter_than_a_node_spacing_is_skipped_in_the_prediction() -> None:
    """Line, then a 1 m LEFT arc, then a long RIGHT turn (a Dubins waypoint joint): the
    prediction switches to the right turn, not to the left arc's circle."""
    tiny_left = Arc((200.0, -60.0), 60.0, -1, start_rad=math.pi / 2, sweep_rad=1.0 / 60.0)
    p_n, p_e, _ = tiny_left.end_pose()
    right = Arc((p_n, p_e + 60.0), 60.0, 1, start_rad=-math.pi / 2, sweep_rad=math.pi)
    state = KinematicPlant.from_roll_model(ROLL).reset(175.0, 0.0, 100.0, 14.0, 0.0)
    calm = (0.0, 0.0, 0.0)
    inp = input_at(state, 0.0, active=LINE, nxt=tiny_left, wind=calm, upcoming=(tiny_left, right))
    assert resolvable_next_segment(inp, 14.0 * 0.1) is right
    assert resolvable_next_segment(inp, 0.5) is tiny_left  # long enough for a finer grid
    assert resolvable_next_segment(input_at(state, 0.0, active=LINE, nxt=tiny_left, wind=calm),
                                   1.4) is tiny_left       # nothing known beyond next
    g = nmpc(horizon=40)
    for k in range(8):
        out = g.step(input_at(state, 0.05 * k, active=LINE, nxt=tiny_left, wind=calm,
                              upcoming=(tiny_left, right)))
    e_t = out.extras["predicted_e_t"]
    late = [i for i, p in enumerate(out.predicted_ne) if LINE.along_m(p) > LINE.length_m + 5.0]
    assert len(late) >= 10
    for i in late:  # after the joint the errors are the right turn's
        assert e_t[i] == pytest.approx(right.errors(out.predicted_ne[i], 0.0).xtrack_m, abs=1e-6)
    assert out.predicted_ne[-1, 1] > 3.0  # and the plan turns right


def test_swapped_solver_gets_the_inputs_copied() -> None:
    """The controller fills its solver's own input arrays in place; a solver swapped in
    afterwards (the benchmark's reference path) has arrays of its own, gets the inputs
    copied and flies the same loop."""
    a, b = nmpc(horizon=20, codegen=True), nmpc(horizon=20, codegen=True)
    assert a.solver.P is a._P and a.solver.w_guess is a._w_guess
    b.solver = RtiSolver(b.ocp, codegen=False)  # interpreted, HPIPM through conic
    assert b.solver.P is not b._P
    ra, rb = loiter(a, duration_s=5.0), loiter(b, duration_s=5.0)
    assert not ra.failed.any() and not rb.failed.any()
    log.info("native vs swapped-in conic solver: max |d mu_r| %.2e rad",
             np.abs(ra.bank_ref_rad - rb.bank_ref_rad).max())
    np.testing.assert_allclose(rb.bank_ref_rad, ra.bank_ref_rad, rtol=0.0, atol=1e-6)


# --------------------------------------------------------------------------- closed loops
def test_rti_agrees_with_converged_on_calm_circle() -> None:
    """Same OCP (no plan-change term, whose reference depends on the solver's own past
    plans), RTI vs IPOPT to convergence: settled RMS e_t within 10 %."""
    rms = {}
    for solver in ("rti", "converged"):
        r = loiter(nmpc(solver=solver, deviation_penalty=False), wind_e=0.0, duration_s=30.0)
        assert not r.failed.any()
        rms[solver] = r.settled_rms_xtrack_m(20.0)
    assert rms["rti"] == pytest.approx(rms["converged"], rel=0.10)
    assert rms["converged"] < 1.0


@pytest.fixture(scope="module")
def strong_wind_loiter() -> dict[tuple[int, bool], KinematicLoopResult]:
    return {(n, dev): loiter(nmpc(horizon=n, deviation_penalty=dev))
            for n in (40, 80) for dev in (True, False)}


def test_strong_wind_loiter(strong_wind_loiter) -> None:
    lines = []
    for (n, dev), r in strong_wind_loiter.items():
        assert not r.failed.any()
        assert np.all(np.abs(r.bank_ref_rad) <= BANK_LIMIT + 1e-9)
        # holding R = 60 m downwind needs ~44 deg: the bank limit is reached
        assert np.abs(r.bank_ref_rad).max() == pytest.approx(BANK_LIMIT, abs=1e-3)
        lines.append(f"N={n} penalty={dev}: settled RMS e_t {r.settled_rms_xtrack_m(20.0):.2f} m, "
                     f"max|mu_r| {math.degrees(np.abs(r.bank_ref_rad).max()):.1f} deg, "
                     f"mean|d mu_r| {math.degrees(r.mean_abs_bank_step_rad()):.3f} deg/step")
    log.info("strong-wind loiter, kinematic plant:\n%s", "\n".join(lines))
    for dev in (True, False):  # the longer horizon sees the downwind side coming
        assert (strong_wind_loiter[(80, dev)].settled_rms_xtrack_m(20.0)
                < 0.8 * strong_wind_loiter[(40, dev)].settled_rms_xtrack_m(20.0))
    for n in (40, 80):  # the plan-change term damps the largest step of mu_r
        steps = {dev: np.abs(np.diff(strong_wind_loiter[(n, dev)].bank_ref_rad)).max()
                 for dev in (True, False)}
        assert steps[True] < steps[False]


@pytest.mark.parametrize("error", [(0.0, 2.5), (-2.0, 1.0)])
def test_offset_free_prediction_removes_the_offset_of_a_wrong_wind(error) -> None:
    """Kinematic plant, windy circle, the wind guidance is told is off by a constant."""
    from harness.metrics import compute_metrics
    from harness.runner import RunOptions, simulate
    from harness.scenario import load_scenario, resolve_scenario_path

    def settled_rms(offset_free: bool) -> float:
        scn = load_scenario(resolve_scenario_path("circle_calm"), [
            "plant=kinematic", "wind.steady.east_mps=-6", "guidance.controller=nmpc",
            f"estimation.wind_error_ne_mps=[{error[0]},{error[1]}]",
            f"guidance.nmpc.offset_free={str(offset_free).lower()}"])
        return compute_metrics(simulate(scn, options=RunOptions(progress=False)))["xtrack_rms_settled_m"]

    scn_true = load_scenario(resolve_scenario_path("circle_calm"), [
        "plant=kinematic", "wind.steady.east_mps=-6", "guidance.controller=nmpc"])
    with_truth = compute_metrics(simulate(scn_true, options=RunOptions(progress=False)))["xtrack_rms_settled_m"]
    paper, offset_free = settled_rms(False), settled_rms(True)
    assert paper > 3.0 * with_truth + 1.0     # the paper's formulation settles off the path
    assert offset_free < with_truth + 0.05    # the offset-free one as well as with the true wind


def test_runs_share_the_ocp_and_its_compiled_step_but_not_the_solver_state():
    """Two controllers of the same settings share the (immutable) OCP and, compiled, its
    library; each has its own solver arrays and QP context, and the second flies the same
    numbers as the first."""
    from controllers.guidance.nmpc.ocp import shared_ocp

    settings = NmpcSettings()
    a, b = NmpcGuidance(math.radians(35), settings), NmpcGuidance(math.radians(35), settings)
    assert a.ocp is b.ocp is shared_ocp(settings.horizon, settings.dt_s, settings.integrator_substeps)
    assert NmpcGuidance(math.radians(35), NmpcSettings(horizon=20)).ocp is not a.ocp
    assert a.solver is not b.solver and a.solver.w_guess is not b.solver.w_guess
    if a.solver.qp_path == "native":
        assert a.solver._native._ctx.value != b.solver._native._ctx.value
    path = Line((0.0, 0.0), (1000.0, 0.0))
    runs = []
    for ctrl in (a, b):
        plant = KinematicPlant(dt_s=1.0 / 120.0)
        st = plant.reset(0.0, 12.0, 100.0, 14.0, 0.3)
        refs = []
        for k in range(60):
            inp = GuidanceInput(k * 0.05, st, np.array([0.0, 2.0, 0.0]), path, None)
            if k == 0:
                ctrl.reset(inp)
            out = ctrl.step(inp)
            refs.append(out.bank_ref_rad)
            for _ in range(6):
                st = plant.step(out.bank_ref_rad, (0.0, 2.0, 0.0))
        runs.append(refs)
    assert max(abs(r) for r in runs[0]) > 0.05  # it steered back to the line
    assert runs[0] == runs[1]

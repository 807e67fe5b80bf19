"""The native RTI step (one C call: generated functions, Riccati active set, HPIPM's own API)
against the reference path (HPIPM through CasADi's ``conic`` on the sparse QP)."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from controllers.guidance.nmpc import native
from controllers.guidance.nmpc.controller import NmpcGuidance, fly_kinematic
from controllers.guidance.nmpc.solver import RtiSolver
from harness.mission.geometry import Arc
from harness.plant.kinematic import KinematicPlant
from harness.scenario import NmpcSettings, RollModel

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or not native.available(),
                                reason="no C compiler or no HPIPM in casadi")

HPIPM_STEP_TOL = 1e-6
"""HPIPM's interior point (mode speed_abs) stops at residuals of about 1e-8, the active set at
the exact KKT point: their steps differ by about 1e-9 with the bank bounds inactive and up
to 1.5e-7 (m, rad) with them active (measured on these states)."""


class Recorder(NmpcGuidance):
    """Keeps the solver inputs of every call."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.inputs: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def step(self, inp):
        out = super().step(inp)
        s = self.solver
        self.inputs.append((s.w_guess.copy(), s.x_init.copy(), s.P.copy()))
        return out


@pytest.fixture(scope="module")
def flight_inputs() -> tuple[Recorder, list]:
    """Solver inputs along 12 s of the strong-wind loiter (bank limit reached on the downwind side)."""
    roll = RollModel()
    rec = Recorder(math.radians(35.0), NmpcSettings(horizon=20, codegen=True), roll)
    fly_kinematic(rec, KinematicPlant.from_roll_model(roll), Arc((0.0, 0.0), 60.0, 1), None,
                  (0.0, -10.0, 0.0), 12.0, rate_hz=20.0, north_m=100.0)
    return rec, rec.inputs[::6]


def bounded_stages(solver: RtiSolver, w: np.ndarray) -> int:
    u = w[solver.ocp.iu]
    return int(np.sum(np.abs(u) >= solver.P[solver.ocp.layout.u_max] - 1e-9))


def test_native_is_the_default_compiled_path(flight_inputs) -> None:
    rec, _ = flight_inputs
    assert rec.solver.codegen_active and rec.solver.qp_path == "native"


def test_native_matches_reference_on_flight_states(flight_inputs, tmp_path) -> None:
    rec, inputs = flight_inputs
    fast = rec.solver
    ref = RtiSolver(rec.ocp, codegen=True, qp="conic", cache=tmp_path)
    assert ref.qp_path == "conic"
    paths, bounded = set(), 0
    for w, x0, P in inputs:
        a, b = fast.solve(w, x0, P), ref.solve(w, x0, P)
        assert a.success and b.success, (a.status, b.status)
        paths.add(fast.last_qp_stats["qp"])
        bounded += bounded_stages(fast, a.w) > 0
        np.testing.assert_allclose(a.w, b.w, rtol=0.0, atol=HPIPM_STEP_TOL)
        np.testing.assert_allclose(a.e_t, b.e_t, rtol=0.0, atol=HPIPM_STEP_TOL)
        assert a.cost == pytest.approx(b.cost, rel=1e-9)
    assert bounded >= 2, "the states must include calls with the bank bound active"
    assert "riccati" in paths


def test_native_hpipm_matches_reference(flight_inputs, tmp_path) -> None:
    """HPIPM called directly solves the same QP as HPIPM through conic (conic also hands HPIPM
    the infinite state bounds, so iterates and iteration counts differ at its tolerance)."""
    rec, inputs = flight_inputs
    solver = RtiSolver(rec.ocp, codegen=True, cache=tmp_path)
    solver._native.set_riccati_first(False)
    ref = RtiSolver(rec.ocp, codegen=True, qp="conic", cache=tmp_path)
    for w, x0, P in inputs[:6]:
        a, b = solver.solve(w, x0, P), ref.solve(w, x0, P)
        assert solver.last_qp_stats["qp"] == "hpipm"
        assert a.success and a.iterations > 0
        np.testing.assert_allclose(a.w, b.w, rtol=0.0, atol=HPIPM_STEP_TOL)


def test_native_reports_parts_and_failures(flight_inputs) -> None:
    rec, inputs = flight_inputs
    w, x0, P = inputs[3]
    res = rec.solver.solve(w, x0, P)
    parts = rec.solver.last_parts_ms
    assert set(parts) == {"prep_lin", "qp_setup", "qp_solve", "post", "native_call"}
    assert all(v >= 0.0 for v in parts.values()) and parts["qp_solve"] > 0.0
    c_parts = sum(v for k, v in parts.items() if k != "native_call")
    assert c_parts <= parts["native_call"] <= res.solve_ms  # C parts within the call within solve()
    bad = P.copy()
    bad[0] = math.nan
    res = rec.solver.solve(w, x0, bad)
    assert not res.success and res.status == "nan_in_qp" and math.isnan(res.cost)


def test_without_diagnostics_the_same_plan_bit_for_bit() -> None:
    """Diagnostics off (the run loop's setting): the same bank references and plans over a
    closed loop that reaches the bank bound, the cost NaN and only the scalar extras; on
    again, the cost and the predicted errors are back."""
    roll = RollModel()
    flights = {}
    for on in (True, False):
        g = Recorder(math.radians(35.0), NmpcSettings(horizon=20, codegen=True), roll)
        g.set_diagnostics(on)
        plans, costs, e_ts = [], [], []
        step = g.step

        def keep(inp, step=step, g=g, plans=plans, costs=costs, e_ts=e_ts):
            out = step(inp)
            plans.append(g.plan_rad)
            costs.append(out.cost)
            e_ts.append(out.extras["predicted_e_t"].copy() if g.diagnostics else out.extras)
            return out

        g.step = keep
        res = fly_kinematic(g, KinematicPlant.from_roll_model(roll), Arc((0.0, 0.0), 60.0, 1), None,
                            (0.0, -10.0, 0.0), 12.0, rate_hz=20.0, north_m=100.0)
        assert not res.failed.any()
        flights[on] = (res, np.array(plans), np.array(costs), np.array(e_ts) if on else e_ts, g)
    (a, plans_a, cost_a, e_t_a, _), (b, plans_b, cost_b, e_t_b, g_off) = flights[True], flights[False]
    assert np.array_equal(a.bank_ref_rad, b.bank_ref_rad) and np.array_equal(plans_a, plans_b)
    assert np.isclose(np.abs(plans_a).max(), math.radians(35.0)), "the flight must reach the bank bound"
    assert np.all(np.isfinite(cost_a)) and np.all(np.isfinite(e_t_a))
    assert np.all(np.isnan(cost_b))
    assert all(set(extras) == {"solver_ms", "qp_iterations"} for extras in e_t_b)
    # on again: the same solve gives the cost and errors of the diagnosing solver
    w, x0, P = g_off.inputs[-1]
    g_off.set_diagnostics(True)
    res = g_off.solver.solve(w, x0, P)
    assert res.success and math.isfinite(res.cost) and np.all(np.isfinite(res.e_t))

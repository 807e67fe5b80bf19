"""NMPC OCP and solvers: plan alignment, bounds, RTI vs IPOPT, code generation, failures."""

from __future__ import annotations

import logging
import math
import shutil

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers.guidance.nmpc.model import IX_SW, NX, model_params
from controllers.guidance.nmpc.ocp import LateralOcp, PlanAligner, align_plan, plan_change_weights
from controllers.guidance.nmpc.solver import ConvergedSolver, RtiSolver, make_solver
from harness.mission.geometry import Arc, Line
from harness.scenario import NmpcWeights

U_MAX = math.radians(35.0)
ROLL = (13.48, 6.577, 13.97)
LOITER = Arc((0.0, 0.0), 60.0, 1)


@pytest.fixture(scope="module")
def ocp() -> LateralOcp:
    return LateralOcp(horizon=20, dt_s=0.1)


def problem(ocp: LateralOcp, seg=LOITER, x0=(100.0, 0.0, 0.0, 0.0, 0.0, 0.0), wind=(0.0, -10.0),
            u_ref=None, plan_change=True, weights: NmpcWeights | None = None,
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    weights = weights if weights is not None else NmpcWeights()
    n = ocp.horizon
    p_model = model_params(14.0, np.array(wind), *ROLL, 0.0, 35.0, seg, None)
    P = ocp.pack_params(p_model, weights, np.zeros(n) if u_ref is None else u_ref,
                        plan_change_weights(n, 100.0, plan_change), U_MAX)
    x0 = np.array(x0, dtype=float)
    u = np.zeros(n)
    return ocp.join(ocp.rollout(x0, u, p_model), u), x0, P


def iterate(solver: RtiSolver, w, x0, P, iters: int):
    for _ in range(iters):
        res = solver.solve(w, x0, P)
        assert res.success, res.status
        w = res.w
    return res


# --------------------------------------------------------------------------- OCP helpers
def test_plan_change_weights() -> None:
    w = plan_change_weights(40, 100.0, True)
    assert w[0] == 100.0 and np.all(np.diff(w) < 0) and w[-1] == pytest.approx(100.0 / 40**2)
    np.testing.assert_allclose(w, 100.0 * (np.arange(40) / 40 - 1.0) ** 2)
    assert not plan_change_weights(40, 100.0, False).any()


@settings(max_examples=40, deadline=None)
@given(u=st.lists(st.floats(-1, 1), min_size=3, max_size=12), shift=st.floats(0.0, 3.0))
def test_align_plan_is_interval_average(u, shift) -> None:
    """Aligned control i = time average of the piecewise-constant old plan over new interval i."""
    u = np.array(u)
    k = len(u)
    got = align_plan(u, shift)
    t = np.linspace(0.0, 1.0, 2001)[:-1] + 0.5 / 2000  # midpoints within one interval
    for i in range(k):
        idx = np.minimum(np.floor(i + shift + t).astype(int), k - 1)
        assert got[i] == pytest.approx(u[idx].mean(), abs=1e-3)


def test_align_plan_states_extrapolate() -> None:
    x = np.column_stack([np.arange(5.0), 2.0 * np.arange(5.0)])
    np.testing.assert_allclose(align_plan(x, 0.5, extrapolate=True)[:, 0], np.arange(5.0) + 0.5)
    np.testing.assert_allclose(align_plan(x, 0.0), x)
    np.testing.assert_allclose(align_plan(np.arange(4.0), 2.0), [2.0, 3.0, 3.0, 3.0])


@settings(max_examples=40, deadline=None)
@given(horizon=st.integers(1, 12), shift=st.floats(0.0, 14.0), seed=st.integers(0, 2**31 - 1))
def test_plan_aligner_equals_align_plan_bit_for_bit(horizon, shift, seed) -> None:
    """The in-place whole-vector alignment: states extrapolated, controls held, exactly as align_plan."""
    stride = NX + 1  # the layout of LateralOcp: [x_0, u_0, ..., x_N]
    ix = np.arange(horizon + 1)[:, None] * stride + np.arange(NX)
    iu = np.arange(horizon) * stride + NX
    nw = (horizon + 1) * NX + horizon
    rng = np.random.default_rng(seed)
    w = rng.normal(size=nw) * rng.choice([1e-3, 1.0, 1e3], size=nw)
    out = np.full(nw, np.nan)
    PlanAligner(horizon)(w, shift, out)
    np.testing.assert_array_equal(out[ix], align_plan(w[ix], shift, extrapolate=True))
    np.testing.assert_array_equal(out[iu], align_plan(w[iu], shift))


def test_join_split_roundtrip(ocp: LateralOcp) -> None:
    xs = np.random.default_rng(0).normal(size=(ocp.horizon + 1, NX))
    us = np.arange(ocp.horizon, dtype=float)
    x2, u2 = ocp.split(ocp.join(xs, us))
    np.testing.assert_array_equal(x2, xs)
    np.testing.assert_array_equal(u2, us)


def test_rk4_interval_accuracy() -> None:
    """One RK4 step per 0.1 s interval agrees with 20 substeps to about a millimetre."""
    coarse, fine = LateralOcp(5, 0.1, 1), LateralOcp(5, 0.1, 20)
    p = model_params(14.0, np.array([0.0, -10.0]), *ROLL, 0.0, 35.0, LOITER, None)
    u = np.array([0.6, -0.6, 0.6, 0.3, -0.2])
    x0 = np.array([0.0, 0.0, 0.3, 0.5, 0.5, 0.0])
    diff = coarse.rollout(x0, u, p) - fine.rollout(x0, u, p)
    assert np.abs(diff[:, :2]).max() < 2e-3 and np.abs(diff[:, 2:5]).max() < 1e-3


# --------------------------------------------------------------------------- solvers
def test_rti_respects_bank_bounds(ocp: LateralOcp) -> None:
    """Far right of a line, flying away, bank nearly free: the plan saturates at the bound."""
    line = Line((0.0, 0.0), (1000.0, 0.0))
    cheap_bank = NmpcWeights(mu=0.0, q_mu=0.0, mu_r=0.01)
    w, x0, P = problem(ocp, seg=line, x0=(0.0, 200.0, 0.0, math.radians(60.0), 0.0, 0.0), wind=(0, 0),
                       weights=cheap_bank, plan_change=False)
    solver = RtiSolver(ocp)
    for _ in range(10):
        res = solver.solve(w, x0, P)
        assert res.success, res.status
        u = ocp.split(res.w)[1]
        assert np.all(np.abs(u) <= U_MAX + 1e-9)
        w = res.w
    assert u.min() == pytest.approx(-U_MAX, abs=1e-4)  # hard left turn, at the limit


def test_rti_converges_to_ipopt_solution(ocp: LateralOcp) -> None:
    """Iterated Gauss-Newton RTI reaches the IPOPT optimum of the same NLP."""
    w, x0, P = problem(ocp)
    rti = iterate(RtiSolver(ocp), w, x0, P, 15)
    ref = ConvergedSolver(ocp).solve(w, x0, P)
    assert ref.success, ref.status
    assert rti.cost == pytest.approx(ref.cost, rel=1e-6)
    np.testing.assert_allclose(ocp.split(rti.w)[1], ocp.split(ref.w)[1], atol=1e-4)
    assert rti.e_t.shape == (ocp.horizon + 1,)
    np.testing.assert_allclose(rti.e_t, ref.e_t, atol=1e-3)
    # the x0 block is the measured state and the gaps are closed
    np.testing.assert_allclose(ocp.split(rti.w)[0][0], x0, atol=1e-12)
    x, u = ocp.split(rti.w)
    p_model = P[ocp.layout.model]
    np.testing.assert_allclose(ocp.rollout(x0, u, p_model)[:, :5], x[:, :5], atol=1e-6)


def test_plan_change_term_pulls_to_reference(ocp: LateralOcp) -> None:
    w, x0, P0 = problem(ocp, plan_change=False)
    free = iterate(RtiSolver(ocp), w, x0, P0, 10)
    u_free = ocp.split(free.w)[1]
    ref = np.full(ocp.horizon, -0.2)
    _, _, P1 = problem(ocp, u_ref=ref, plan_change=True)
    pulled = ocp.split(iterate(RtiSolver(ocp), w, x0, P1, 10).w)[1]
    assert abs(pulled[0] - ref[0]) < 0.5 * abs(u_free[0] - ref[0])


def test_guess_conditioning_unwraps_heading_and_switch_state(ocp: LateralOcp) -> None:
    """A guess 2 pi off in heading with a stale x_sw column gives the same step."""
    w, x0, P = problem(ocp)
    base = RtiSolver(ocp).solve(w, x0, P)
    x, u = ocp.split(w)
    x[:, 3] += 2.0 * math.pi  # the guess unwrapped differently from the measured heading
    x[:, IX_SW] = 1.0
    shifted = RtiSolver(ocp).solve(ocp.join(x, u), x0, P)
    np.testing.assert_allclose(ocp.split(shifted.w)[1], ocp.split(base.w)[1], atol=1e-9)


@pytest.mark.parametrize("mode", ["rti", "converged"])
def test_nan_parameters_fail_cleanly(ocp: LateralOcp, mode: str) -> None:
    w, x0, P = problem(ocp)
    P = P.copy()
    P[0] = math.nan
    res = make_solver(ocp, mode).solve(w, x0, P)
    assert not res.success and res.status != "ok"


def test_make_solver_rejects_unknown_mode(ocp: LateralOcp) -> None:
    with pytest.raises(ValueError):
        make_solver(ocp, "sqp")


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")
def test_codegen_matches_interpreted(tmp_path) -> None:
    small = LateralOcp(horizon=10, dt_s=0.1)
    w, x0, P = problem(small)
    compiled = RtiSolver(small, codegen=True, cache=tmp_path, qp="conic")
    assert compiled.codegen_active and compiled.qp_path == "conic"
    assert len(list(tmp_path.glob("*.so"))) == 1
    a, b = RtiSolver(small).solve(w, x0, P), compiled.solve(w, x0, P)
    assert b.success
    np.testing.assert_allclose(b.w, a.w, rtol=1e-10, atol=1e-10)
    assert b.cost == pytest.approx(a.cost, rel=1e-12)
    RtiSolver(small, codegen=True, cache=tmp_path, qp="conic")  # cached: no second library
    assert len(list(tmp_path.glob("*.so"))) == 1


def test_codegen_falls_back_without_compiler(monkeypatch, caplog, tmp_path) -> None:
    monkeypatch.setenv("CC", "no-such-compiler-fw-nmpc")
    with caplog.at_level(logging.WARNING):
        solver = RtiSolver(LateralOcp(horizon=5), codegen=True, cache=tmp_path)
        again = RtiSolver(LateralOcp(horizon=6), codegen=True, cache=tmp_path)
    assert not solver.codegen_active and not again.codegen_active
    assert solver.qp_path == again.qp_path == "conic"
    assert caplog.text.count("no C compiler") == 1  # once per process, not per solver
    w, x0, P = problem(LateralOcp(horizon=5))
    assert solver.solve(w, x0, P).success

"""Roll identification: ARX algebra, the continuous fit, order selection, the 2-1-1 pipeline.

The synthetic flyer integrates a continuous truth with ``solve_ivp`` (independent of the
ZOH code under test) and adds white noise; ``test_sysid_report`` reuses it.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from harness.sysid.arx import (
    ArxModel,
    OrderRow,
    RollData,
    arx2_to_continuous,
    fit_arx,
    fit_arx_iv,
    fit_roll_model,
    nrmse_fit_percent,
    select_order,
    simulate_arx,
    simulate_roll_model,
    zoh_roll_matrices,
)
from harness.sysid.experiment import (
    CHECK,
    ESTIMATION,
    VALIDATION,
    SysidSettings,
    fly_plan,
    identify,
    manoeuvre_plan,
    two_one_one,
)

PAPER = {"b0": 13.48, "a1": 6.577, "a0": 13.97}

Rhs = Callable[[np.ndarray, float], np.ndarray]


# --------------------------------------------------------------------------- synthetic flyer
def second_order(b0: float = PAPER["b0"], a1: float = PAPER["a1"], a0: float = PAPER["a0"]) -> Rhs:
    return lambda x, u: np.array([x[1], b0 * u - a1 * x[1] - a0 * x[0]])


def first_order(gain: float = 0.95, tau_s: float = 0.35) -> Rhs:
    return lambda x, u: np.array([(gain * u - x[0]) / tau_s, 0.0])


def rate_limited(limit_rps: float) -> Rhs:
    """The paper's loop with a (smooth) bank-rate saturation: not linear."""
    lin = second_order()
    return lambda x, u: np.array([limit_rps * math.tanh(x[1] / limit_rps), lin(x, u)[1]])


def make_flyer(rhs: Rhs, rate_hz: float, noise_fraction: float):
    """A ``fly_bank_schedule``-like callable flying ``x' = rhs(x, mu_r)``, ``x = [mu, mu_dot]``.

    ``mu_r`` is sampled at ``rate_hz`` and held; the truth is integrated piecewise
    between input changes; white noise of ``noise_fraction`` x the manoeuvre amplitude is
    added to the bank (and 3x that to the rate).
    """

    def fly(aircraft, airspeed_mps, bank_ref_fn, duration_s, seed, turbulence=None):
        rng = np.random.default_rng(seed)
        t = np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz
        u = np.asarray(bank_ref_fn(t), dtype=float)
        x = np.zeros(2)
        xs = np.zeros((len(t), 2))
        edges = np.concatenate(([0], np.flatnonzero(np.diff(u) != 0.0) + 1, [len(t) - 1]))
        for i0, i1 in zip(edges[:-1], edges[1:]):
            if i1 > i0:
                sol = solve_ivp(lambda _t, xx, ui=u[i0]: rhs(xx, ui), (t[i0], t[i1]), x,
                                t_eval=t[i0:i1 + 1], rtol=1e-10, atol=1e-12)
                xs[i0:i1 + 1] = sol.y.T
                x = sol.y[:, -1]
        sigma = noise_fraction * np.max(np.abs(u))
        return {
            "t_s": t,
            "bank_ref_rad": u,
            "bank_rad": xs[:, 0] + rng.normal(0.0, sigma, len(t)),
            "bank_rate_rps": xs[:, 1] + rng.normal(0.0, 3.0 * sigma, len(t)),
        }

    return fly


# --------------------------------------------------------------------------- ARX algebra
@st.composite
def stable_arx(draw) -> ArxModel:
    na = draw(st.integers(1, 3))
    nb = draw(st.integers(1, 3))
    nk = draw(st.integers(0, 2))
    # real poles inside the unit circle, so the model is stable
    poles = draw(st.lists(st.floats(-0.9, 0.95), min_size=na, max_size=na))
    a = np.poly(poles)[1:]
    b = np.array(draw(st.lists(st.floats(-1.0, 1.0).filter(lambda v: abs(v) > 0.05), min_size=nb, max_size=nb)))
    return ArxModel(na, nb, nk, a, b, 0.05)


@settings(max_examples=40, deadline=None)
@given(model=stable_arx(), seed=st.integers(0, 2**16))
def test_simulate_arx_is_the_free_run_recursion(model: ArxModel, seed: int) -> None:
    rng = np.random.default_rng(seed)
    u = rng.normal(size=60)
    y_meas = rng.normal(size=60)
    sim = simulate_arx(model, u, y_meas)
    ref = list(y_meas[: model.n_lag])
    for k in range(model.n_lag, len(u)):
        ref.append(-sum(model.a[i - 1] * ref[k - i] for i in range(1, model.na + 1))
                   + sum(model.b[j - 1] * u[k - model.nk - j] for j in range(1, model.nb + 1)))
    np.testing.assert_allclose(sim, ref, atol=1e-9)
    # free run: only the initial samples of the measurement are used
    y_other = y_meas.copy()
    y_other[model.n_lag:] += 5.0
    np.testing.assert_array_equal(simulate_arx(model, u, y_other), sim)


@settings(max_examples=30, deadline=None)
@given(model=stable_arx(), seed=st.integers(0, 2**16))
def test_fit_arx_recovers_noise_free_coefficients_over_separate_experiments(model: ArxModel, seed: int) -> None:
    rng = np.random.default_rng(seed)
    u_list, y_list = [], []
    for _ in range(3):
        u = rng.normal(size=80)
        y0 = rng.normal(size=model.n_lag)  # each experiment starts from its own state
        u_list.append(u)
        y_list.append(simulate_arx(model, u, y0))
    fit = fit_arx(u_list, y_list, model.na, model.nb, model.nk, model.sample_time_s)
    np.testing.assert_allclose(fit.a, model.a, atol=1e-7)
    np.testing.assert_allclose(fit.b, model.b, atol=1e-7)
    assert fit.sample_time_s == model.sample_time_s


def test_fit_arx_never_regresses_across_experiment_boundaries() -> None:
    model = ArxModel(2, 2, 1, np.array([-1.2, 0.4]), np.array([0.3, 0.2]), 0.05)
    rng = np.random.default_rng(1)
    us = [rng.normal(size=40) for _ in range(4)]
    ys = [simulate_arx(model, u, rng.normal(size=model.n_lag) * 3.0) for u in us]
    separate = fit_arx(us, ys, 2, 2, 1)
    glued = fit_arx([np.concatenate(us)], [np.concatenate(ys)], 2, 2, 1)
    np.testing.assert_allclose(separate.a, model.a, atol=1e-9)
    assert np.max(np.abs(glued.a - model.a)) > 1e-3  # the jumps at the joins corrupt a glued fit


def test_nrmse_fit_percent_reference_points() -> None:
    y = np.sin(np.linspace(0.0, 6.0, 200)) + 0.3
    assert nrmse_fit_percent(y, y) == pytest.approx(100.0)
    assert nrmse_fit_percent(y, np.full_like(y, y.mean())) == pytest.approx(0.0, abs=1e-12)
    assert nrmse_fit_percent(y, y + 0.1 * (y - y.mean())) == pytest.approx(90.0)
    assert nrmse_fit_percent(y, np.full_like(y, np.inf)) == -math.inf


def test_fit_arx_iv_removes_the_noise_bias_of_least_squares() -> None:
    true = _zoh_arx(0.05)
    rng = np.random.default_rng(3)
    us, ys = [], []
    for _ in range(12):
        u = np.repeat(rng.choice([-0.4, 0.0, 0.4], size=20), 10)
        us.append(u)
        ys.append(simulate_arx(true, u, 0.0) + rng.normal(0.0, 0.02, len(u)))
    ls = fit_arx(us, ys, 2, 2, 0, 0.05)
    iv = fit_arx_iv(us, ys, 2, 2, 0, 0.05)
    err_ls = np.max(np.abs(ls.a - true.a))
    err_iv = np.max(np.abs(iv.a - true.a))
    assert err_iv < 0.02
    assert err_ls > 5.0 * err_iv


# --------------------------------------------------------------------------- continuous model
def _zoh_arx(dt_s: float, b0: float = PAPER["b0"], a1: float = PAPER["a1"], a0: float = PAPER["a0"]) -> ArxModel:
    """The exact (2, 2, 0) ARX of the ZOH-discretised continuous model."""
    ad, bd = zoh_roll_matrices(b0, a1, a0, dt_s)
    den = [-(ad[0, 0] + ad[1, 1]), ad[0, 0] * ad[1, 1] - ad[0, 1] * ad[1, 0]]
    num = [bd[0], -ad[1, 1] * bd[0] + ad[0, 1] * bd[1]]
    return ArxModel(2, 2, 0, np.array(den), np.array(num), dt_s)


@settings(max_examples=60, deadline=None)
@given(b0=st.floats(0.05, 200.0), a1=st.floats(0.01, 60.0), a0=st.floats(0.01, 200.0),
       dt_s=st.sampled_from([0.005, 0.02, 0.05, 0.1]))
def test_zoh_closed_form_matches_expm(b0: float, a1: float, a0: float, dt_s: float) -> None:
    m = np.zeros((3, 3))
    m[0, 1] = 1.0
    m[1] = [-a0, -a1, b0]
    e = expm(m * dt_s)
    ad, bd = zoh_roll_matrices(b0, a1, a0, dt_s)
    np.testing.assert_allclose(ad, e[:2, :2], rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(bd, e[:2, 2], rtol=1e-7, atol=1e-12)


def test_simulate_roll_model_matches_ode_from_an_initial_state() -> None:
    dt = 0.02
    u = np.repeat([0.0, 0.3, -0.2, 0.0], 50)
    t = np.arange(len(u)) * dt
    sim = simulate_roll_model(PAPER["b0"], PAPER["a1"], PAPER["a0"], u, dt, bank0_rad=0.1, bank_rate0_rps=-0.4)
    rhs = second_order()
    ref = solve_ivp(lambda tt, x: rhs(x, u[min(int(tt / dt + 1e-9), len(u) - 1)]), (0.0, t[-1]),
                    [0.1, -0.4], t_eval=t, rtol=1e-10, atol=1e-12, max_step=dt / 4)
    np.testing.assert_allclose(sim, ref.y[0], atol=2e-5)


@pytest.mark.parametrize("dt_s", [0.02, 0.05, 0.1])
def test_arx2_to_continuous_inverts_the_zoh_exactly(dt_s: float) -> None:
    b0, a1, a0 = arx2_to_continuous(_zoh_arx(dt_s))
    assert (b0, a1, a0) == pytest.approx((PAPER["b0"], PAPER["a1"], PAPER["a0"]), rel=1e-9)


def test_arx2_to_continuous_refuses_other_orders() -> None:
    with pytest.raises(ValueError, match="na=2"):
        arx2_to_continuous(ArxModel(1, 1, 0, np.array([-0.8]), np.array([0.2]), 0.05))


def test_fit_roll_model_noise_free_is_exact_from_a_poor_start() -> None:
    rng = np.random.default_rng(0)
    data = []
    for _ in range(4):
        u = np.repeat(rng.choice([-0.5, 0.0, 0.5], size=12), 25)
        data.append(RollData(u, simulate_roll_model(PAPER["b0"], PAPER["a1"], PAPER["a0"], u, 0.01), 0.01))
    fit = fit_roll_model(data[:3], data[3:], initial_guess=(2.0, 20.0, 3.0))
    assert (fit.b0, fit.a1, fit.a0) == pytest.approx((PAPER["b0"], PAPER["a1"], PAPER["a0"]), rel=1e-6)
    assert fit.fit_val_percent > 99.99
    assert fit.zeta == pytest.approx(PAPER["a1"] / (2.0 * math.sqrt(PAPER["a0"])), rel=1e-6)
    assert fit.to_roll_model().dc_gain == pytest.approx(fit.dc_gain)


def test_fit_roll_model_finds_a_dead_time_when_asked() -> None:
    rng = np.random.default_rng(2)
    data = []
    for _ in range(4):
        u = np.repeat(rng.choice([-0.5, 0.0, 0.5], size=12), 25)
        y = simulate_roll_model(PAPER["b0"], PAPER["a1"], PAPER["a0"], u, 0.01, delay_samples=6)
        data.append(RollData(u, y, 0.01))
    no_delay = fit_roll_model(data[:3], data[3:])
    with_delay = fit_roll_model(data[:3], data[3:], max_delay_samples=10)
    assert with_delay.delay_s == pytest.approx(0.06)
    assert with_delay.a0 == pytest.approx(PAPER["a0"], rel=1e-5)
    assert no_delay.delay_s == 0.0 and no_delay.fit_val_percent < with_delay.fit_val_percent


# --------------------------------------------------------------------------- order selection
def _row(na: int, nb: int, nk: int, fit_val: float, stable: bool = True) -> OrderRow:
    model = ArxModel(na, nb, nk, np.zeros(na), np.ones(nb), 0.05)
    return OrderRow(na, nb, nk, na + nb, fit_val + 1.0, fit_val, stable, model)


def test_select_order_takes_the_simplest_within_tolerance() -> None:
    table = [_row(1, 1, 0, 85.0), _row(2, 1, 0, 91.2), _row(2, 2, 0, 91.9), _row(4, 4, 0, 92.0),
             _row(1, 2, 1, 90.5), _row(3, 4, 1, 99.0, stable=False)]
    assert (lambda r: (r.na, r.nb))(select_order(table, 1.0)) == (2, 1)
    assert (lambda r: (r.na, r.nb))(select_order(table, 0.5)) == (2, 2)
    # equal parameter counts: the smaller na wins (fewer NMPC states)
    assert select_order([_row(2, 1, 0, 90.0), _row(1, 2, 0, 90.0)]).na == 1
    with pytest.raises(ValueError):
        select_order([_row(2, 2, 0, -math.inf, stable=False)])


# --------------------------------------------------------------------------- design
def test_two_one_one_shape() -> None:
    sig = two_one_one(math.radians(-20.0), unit_s=0.5, start_s=1.0)
    t = np.array([0.0, 0.99, 1.0, 1.99, 2.0, 2.49, 2.5, 2.99, 3.0, 5.0])
    a = math.radians(-20.0)
    np.testing.assert_allclose(sig(t), [0, 0, a, a, -a, -a, a, a, 0, 0])
    assert sig.end_s == pytest.approx(3.0)
    assert sig(1.2) == pytest.approx(a)  # scalar in, scalar out


def test_plan_covers_amplitudes_directions_and_holds_one_out_per_group() -> None:
    s = SysidSettings()
    plan = manoeuvre_plan(s)
    assert len(plan) == 28 and len({m.name for m in plan}) == 28
    check = [m for m in plan if m.role == CHECK]
    assert len(check) == 4  # 30 deg, both directions, two units: reported, never fitted
    assert {round(math.degrees(abs(m.signal.amplitude_rad))) for m in check} == {30}
    val = [m for m in plan if m.role == VALIDATION]
    groups = {(round(abs(m.signal.amplitude_rad), 9), math.copysign(1, m.signal.amplitude_rad)) for m in val}
    assert len(val) == 6 and len(groups) == 6  # one per amplitude x direction
    assert {m.signal.unit_s for m in val} == set(s.unit_durations_s)
    assert all(4.0 <= m.duration_s <= 9.0 for m in plan)
    fitted = [m for m in plan if m.role != CHECK]
    assert {round(math.degrees(abs(m.signal.amplitude_rad))) for m in fitted} == {5, 10, 15}


def test_fly_plan_passes_flight_conditions_and_removes_the_offset() -> None:
    calls = []
    fly = make_flyer(second_order(), 50.0, 0.0)

    def spy(**kw):
        calls.append(kw)
        rec = fly(**kw)
        rec["bank_rad"] = rec["bank_rad"] + 0.02  # trim offset
        return rec

    s = SysidSettings(seed=7, airspeed_mps=16.0, turbulence={"model": "dryden"}, amplitudes_deg=(10.0,),
                      unit_durations_s=(0.4, 0.6), check_amplitudes_deg=())
    exps = fly_plan(spy, manoeuvre_plan(s), s)
    assert [c["seed"] for c in calls] == [7, 8, 9, 10]
    assert all(c["airspeed_mps"] == 16.0 and c["turbulence"] == {"model": "dryden"} for c in calls)
    assert all(e.bank_offset_rad == pytest.approx(0.02) for e in exps)
    assert all(abs(e.bank_rad[0]) < 1e-12 for e in exps)


def test_fly_plan_rejects_non_uniform_samples() -> None:
    def bad(**kw):
        t = np.sort(np.random.default_rng(0).uniform(0.0, kw["duration_s"], 100))
        return {"t_s": t, "bank_ref_rad": 0 * t, "bank_rad": 0 * t, "bank_rate_rps": 0 * t}

    s = SysidSettings(amplitudes_deg=(10.0,), unit_durations_s=(0.4, 0.6))
    with pytest.raises(ValueError, match="not uniform"):
        fly_plan(bad, manoeuvre_plan(s), s)


# --------------------------------------------------------------------------- identification
@pytest.mark.parametrize(("rate_hz", "noise"), [(50.0, 0.01), (120.0, 0.05)])
def test_identify_recovers_the_paper_model(rate_hz: float, noise: float) -> None:
    result = identify(make_flyer(second_order(), rate_hz, noise), SysidSettings(seed=11))
    rm = result.roll_model
    assert rm.b0 == pytest.approx(PAPER["b0"], rel=0.03)
    assert rm.a1 == pytest.approx(PAPER["a1"], rel=0.03)
    assert rm.a0 == pytest.approx(PAPER["a0"], rel=0.03)
    assert result.chosen.na == 2
    assert result.warnings == [] and not result.poor_fit
    # the fit is limited by the noise only: close to 100 (1 - noise / signal spread)
    assert rm.fit_val_percent > (97.0 if noise == 0.01 else 85.0)
    assert len(result.experiments) == 28
    assert sum(e.role == ESTIMATION for e in result.experiments) == 18
    assert len(result.validation_traces) == 6
    # a linear truth is linear at large amplitude too: the check manoeuvres fit as well
    assert result.check_fit_percent > (97.0 if noise == 0.01 else 85.0)
    # 24 manoeuvres of 5.6-8 s: the estimation takes seconds, not minutes
    assert result.identify_wall_s < 5.0


def test_identify_picks_first_order_for_a_first_order_loop() -> None:
    result = identify(make_flyer(first_order(), 100.0, 0.03), SysidSettings(seed=5))
    assert (result.chosen.na, result.chosen.nb, result.chosen.nk) == (1, 1, 0)
    assert any("na=1" in w for w in result.warnings)
    assert not result.poor_fit  # the 2nd-order model can still mimic it (a fast second pole)
    assert result.roll_model.dc_gain == pytest.approx(0.95, rel=0.03)


def test_identify_warns_on_a_rate_limited_loop(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING, logger="harness.sysid"):
        result = identify(make_flyer(rate_limited(0.3), 100.0, 0.02), SysidSettings(seed=1))
    assert result.poor_fit
    assert result.roll_model.fit_val_percent < 80.0
    assert any("poorly" in w for w in result.warnings)
    assert any("poorly" in r.getMessage() and r.levelno == logging.WARNING for r in caplog.records)


def _delayed(fly, delay_s: float):
    """The loop answers the reference ``delay_s`` late; the record holds the reference itself."""

    def delayed_fly(**kw):
        ref = kw.pop("bank_ref_fn")
        rec = fly(bank_ref_fn=lambda t: ref(np.asarray(t) - delay_s), **kw)
        rec["bank_ref_rad"] = ref(rec["t_s"])
        return rec

    return delayed_fly


def test_identify_flags_a_dead_time_and_the_delay_scan_finds_it() -> None:
    fly = _delayed(make_flyer(second_order(), 100.0, 0.02), 0.1)
    plain = identify(fly, SysidSettings(seed=2))
    assert plain.chosen.nk >= 1  # the ARX grid sees the delay
    assert any("below the best ARX" in w and "max_delay_samples" in w for w in plain.warnings)
    scanned = identify(fly, SysidSettings(seed=2, max_delay_samples=15))
    rm = scanned.roll_model
    assert rm.delay_s == pytest.approx(0.1)
    assert (rm.b0, rm.a1, rm.a0) == pytest.approx((PAPER["b0"], PAPER["a1"], PAPER["a0"]), rel=0.03)
    assert not any("below the best ARX" in w for w in scanned.warnings)

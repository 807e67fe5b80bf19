"""What guidance is given: truth, estimates from simulated sensors, the injected wind error."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from harness.estimation.knowledge import Knowledge
from harness.plant.state import AircraftState
from harness.runner import RunOptions, simulate
from harness.scenario import load_scenario, resolve_scenario_path


def _state(**kw) -> AircraftState:
    base = dict(t_s=0.0, north_m=10.0, east_m=-5.0, alt_m=100.0, airspeed_mps=14.0, groundspeed_mps=14.0,
                vn_mps=14.0, ve_mps=0.0, vd_mps=0.0, heading_air_rad=0.0, course_rad=0.0, bank_rad=0.1,
                bank_rate_rps=0.0, p_rps=0.0, q_rps=0.0, r_rps=0.0, pitch_rad=0.02, yaw_rad=0.0,
                alpha_rad=0.05, beta_rad=0.0, throttle=0.3, wind_n_mps=0.0, wind_e_mps=-3.0)
    base.update(kw)
    return AircraftState(**base)


def _scn(*overrides: str):
    return load_scenario(resolve_scenario_path("line_crosswind"), list(overrides))


def test_default_knowledge_is_estimated_on_jsbsim_and_truth_on_the_kinematic_plant():
    assert _scn().knowledge == "estimated"
    assert _scn("plant=kinematic").knowledge == "truth"
    assert _scn("plant=kinematic", "knowledge=estimated").knowledge == "estimated"


def test_truth_passes_the_state_through_and_adds_the_wind_error():
    k = Knowledge(_scn("knowledge=truth", "estimation.wind_error_ne_mps=[1.5,-2]"))
    st = _state()
    seen = k.observe(st)
    np.testing.assert_allclose(seen.wind_ned_mps, [1.5, -5.0, 0.0])
    assert (seen.state.wind_n_mps, seen.state.wind_e_mps) == (1.5, -5.0)
    assert dataclasses.replace(seen.state, wind_n_mps=0.0, wind_e_mps=-3.0) == st
    assert Knowledge(_scn("knowledge=truth")).observe(st).state is st


def test_estimated_knowledge_hides_the_truth_and_is_seeded():
    scn = _scn("knowledge=estimated", "seed=5")
    a, b = Knowledge(scn), Knowledge(scn)
    c = Knowledge(_scn("knowledge=estimated", "seed=6"))
    seen = []
    for i in range(40):
        st = _state(t_s=i * 0.05, north_m=14.0 * i * 0.05)
        seen.append((a.observe(st), b.observe(st), c.observe(st)))
    sa, sb, sc = seen[-1]
    assert sa.state == sb.state and np.array_equal(sa.wind_ned_mps, sb.wind_ned_mps)
    assert sa.state != sc.state
    # alpha and beta are not measured; position, attitude and airspeed carry sensor errors
    assert math.isnan(sa.state.alpha_rad) and math.isnan(sa.state.beta_rad)
    st = _state(t_s=39 * 0.05, north_m=14.0 * 39 * 0.05)
    assert sa.state.north_m != st.north_m and sa.state.bank_rad != st.bank_rad
    assert abs(sa.state.north_m - st.north_m) < 3.0
    assert abs(sa.state.airspeed_mps - 14.0) < 1.5
    # the estimated state is built without the key check: it must name every field
    assert sa.state.__dict__.keys() == {f.name for f in dataclasses.fields(AircraftState)}


def test_ideal_sensors_give_the_true_position_through_the_run_loop():
    scn = _scn("knowledge=estimated", "sensors.preset=ideal", "duration_s=15")
    res = simulate(scn, "l1", options=RunOptions(progress=False))
    c = res.columns
    assert res.knowledge == "estimated"
    np.testing.assert_allclose(c["est_north_m"], c["north_m"], atol=1e-6)
    np.testing.assert_allclose(c["est_east_m"], c["east_m"], atol=1e-6)


@pytest.mark.parametrize("knowledge", ["truth", "estimated"])
def test_est_columns_say_what_guidance_was_given(knowledge):
    scn = _scn(f"knowledge={knowledge}", "estimation.wind_error_ne_mps=[0,2]", "duration_s=20")
    res = simulate(scn, "l1", options=RunOptions(progress=False))
    c = res.columns
    wind_err = np.hypot(c["est_wind_n_mps"] - c["wind_n_mps"], c["est_wind_e_mps"] - 2.0 - c["wind_e_mps"])
    pos_err = np.hypot(c["est_north_m"] - c["north_m"], c["est_east_m"] - c["east_m"])
    if knowledge == "truth":
        assert np.all(pos_err == 0.0)
        np.testing.assert_allclose(wind_err, 0.0, atol=1e-12)
    else:
        assert 0.0 < np.sqrt(np.mean(pos_err**2)) < 1.5
        # the wind estimate (without the injected 2 m/s) is within 1 m/s of the truth after 5 s
        assert np.sqrt(np.mean(wind_err[c["t_s"] >= 5.0] ** 2)) < 1.0


def test_describe_knowledge_names_mode_sensors_wind_error_and_latency():
    from harness.estimation.knowledge import describe_knowledge

    assert describe_knowledge("truth") == "truth"
    assert describe_knowledge("estimated", "typical") == "estimated (typical)"
    assert describe_knowledge("estimated", "ideal", (0.0, 3.0), "25.0") == \
        "estimated (ideal), wind error 3.0 m/s, latency 25 ms"
    assert describe_knowledge("truth", latency_ms="measured") == "truth, latency measured"

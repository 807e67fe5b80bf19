"""Kinematic plant: the NMPC's model flown as plant."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers.guidance.nmpc.model import export_lateral_model, model_params
from harness.frames import G_MPS2
from harness.mission.geometry import Line
from harness.plant.kinematic import DEFAULT_DT_S, KinematicPlant
from harness.scenario import RollModel

ROLL = RollModel(b0=13.48, a1=6.577, a0=13.97)


def test_reset_fills_state() -> None:
    plant = KinematicPlant.from_roll_model(ROLL)
    s = plant.reset(100.0, -20.0, 80.0, 14.0, math.radians(10.0), math.radians(5.0), (1.0, -10.0, 0.5))
    assert plant.dt_s == pytest.approx(DEFAULT_DT_S) and plant.t_s == 0.0
    assert (s.north_m, s.east_m, s.alt_m, s.airspeed_mps) == (100.0, -20.0, 80.0, 14.0)
    assert s.heading_air_rad == pytest.approx(math.radians(10.0))
    assert s.bank_rad == pytest.approx(math.radians(5.0)) and s.bank_rate_rps == 0.0
    vn, ve = 14.0 * math.cos(math.radians(10.0)) + 1.0, 14.0 * math.sin(math.radians(10.0)) - 10.0
    assert (s.vn_mps, s.ve_mps) == (pytest.approx(vn), pytest.approx(ve))
    assert s.groundspeed_mps == pytest.approx(math.hypot(vn, ve))
    assert s.course_rad == pytest.approx(math.atan2(ve, vn))
    assert (s.wind_n_mps, s.wind_e_mps, s.wind_d_mps) == (1.0, -10.0, 0.5)
    assert s.pitch_rad == 0.0 and s.vd_mps == 0.0
    assert math.isnan(s.throttle)  # no engine model: "not modelled", not a number to plot
    assert s.is_finite()  # the run loop's divergence check ignores the unmodelled throttle


def test_divergence_check_still_sees_every_modelled_field() -> None:
    s = KinematicPlant().reset(0.0, 0.0, 100.0, 14.0, 0.0)
    assert not dataclasses.replace(s, bank_rad=math.nan).is_finite()
    assert not dataclasses.replace(s, throttle=math.inf).is_finite()
    assert dataclasses.replace(s, throttle=0.3).is_finite()


def test_keyword_roll_model_matches_from_roll_model() -> None:
    """The run loop builds the plant as KinematicPlant(b0=..., a1=..., a0=..., dt_s=...)."""
    a = KinematicPlant(b0=ROLL.b0, a1=ROLL.a1, a0=ROLL.a0, dt_s=DEFAULT_DT_S)
    b = KinematicPlant.from_roll_model(ROLL)
    assert (a.b0, a.a1, a.a0, a.dt_s) == (b.b0, b.a1, b.a0, b.dt_s)


@settings(max_examples=30, deadline=None)
@given(mu=st.floats(-0.7, 0.7), xi=st.floats(-4.0, 4.0), q=st.floats(-1.0, 1.0),
       u=st.floats(-0.7, 0.7), wn=st.floats(-10, 10), we=st.floats(-10, 10), v=st.floats(8, 30))
def test_derivatives_equal_nmpc_model(mu, xi, q, u, wn, we, v) -> None:
    plant = KinematicPlant.from_roll_model(ROLL)
    plant.reset(0.0, 0.0, 100.0, v, 0.0)
    model = export_lateral_model()
    seg = Line((0.0, 0.0), (100.0, 0.0))
    p = model_params(v, np.array([wn, we]), ROLL.b0, ROLL.a1, ROLL.a0, 0.0, 35.0, seg, None)
    expect = np.asarray(model.f_dyn([3.0, 4.0, mu, xi, q, 0.0], [u], p)).reshape(-1)[:5]
    np.testing.assert_allclose(plant.derivatives([3.0, 4.0, mu, xi, q], u, wn, we), expect,
                               rtol=1e-12, atol=1e-12)


def test_steady_turn_rate_and_radius() -> None:
    """Constant mu_r: bank settles at b0/a0 mu_r and the aircraft turns at g tan(mu)/V."""
    plant = KinematicPlant.from_roll_model(ROLL)
    plant.reset(0.0, 0.0, 100.0, 14.0, 0.0)
    mu_r = math.radians(20.0)
    for _ in range(int(10.0 / plant.dt_s)):
        s0 = plant.step(mu_r, (0.0, 0.0, 0.0))
    mu_ss = ROLL.dc_gain * mu_r
    assert s0.bank_rad == pytest.approx(mu_ss, rel=1e-6)
    s1 = plant.step(mu_r, (0.0, 0.0, 0.0))
    turn = (s1.heading_air_rad - s0.heading_air_rad) / plant.dt_s
    assert turn == pytest.approx(G_MPS2 * math.tan(mu_ss) / 14.0, rel=1e-6)
    assert s1.lateral_accel_mps2 == pytest.approx(14.0 * turn, rel=1e-6)
    assert s1.r_rps == pytest.approx(turn * math.cos(mu_ss), rel=1e-6)


def test_wind_drift_and_time() -> None:
    plant = KinematicPlant.from_roll_model(ROLL)
    plant.reset(0.0, 0.0, 100.0, 14.0, 0.0)
    for _ in range(120):
        s = plant.step(0.0, (0.0, 5.0, 0.0))
    assert plant.t_s == pytest.approx(1.0) and s.t_s == pytest.approx(1.0)
    assert (s.north_m, s.east_m) == (pytest.approx(14.0), pytest.approx(5.0))
    assert s.course_rad == pytest.approx(math.atan2(5.0, 14.0))
    assert s.heading_air_rad == pytest.approx(0.0)


def test_rk4_step_is_converged() -> None:
    """RK4 at 1/120 s agrees with 8 substeps per step to well below a millimetre."""
    coarse, fine = KinematicPlant.from_roll_model(ROLL), KinematicPlant.from_roll_model(ROLL, substeps=8)
    for p in (coarse, fine):
        p.reset(0.0, 0.0, 100.0, 14.0, 0.0)
    for k in range(int(20.0 / coarse.dt_s)):
        u = math.radians(30.0) * math.sin(0.5 * k * coarse.dt_s)
        a = coarse.step(u, (0.0, -10.0, 0.0))
        b = fine.step(u, (0.0, -10.0, 0.0))
    assert math.hypot(a.north_m - b.north_m, a.east_m - b.east_m) < 1e-6
    assert abs(a.bank_rad - b.bank_rad) < 1e-9


def test_rejects_bad_setup() -> None:
    with pytest.raises(ValueError):
        KinematicPlant.from_roll_model(ROLL, dt_s=0.0)
    with pytest.raises(ValueError):
        KinematicPlant.from_roll_model(ROLL).reset(0.0, 0.0, 0.0, 0.0, 0.0)

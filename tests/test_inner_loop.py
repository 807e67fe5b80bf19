"""Inner loop on the real JSBSim Techpod (issue 2 acceptance): level flight, bank hold,
bank step, wind triangle, turbulence determinism, stall."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.autopilot import load_gains
from harness.frames import G_MPS2, wind_from_speed_dir
from harness.inner_loop import fit_circle, fly_bank_schedule
from harness.plant.jsbsim_plant import TURB_TYPES, JSBSimPlant

DEG = math.pi / 180.0


def test_level_flight_holds_altitude_and_airspeed():
    d = fly_bank_schedule(lambda t: 0.0, 60.0)
    m = d["t_s"] >= 10.0
    assert np.abs(d["alt_m"][m] - 100.0).max() <= 1.0
    assert np.abs(d["airspeed_mps"][m] - 14.0).max() <= 0.3
    assert d["throttle"][m].min() >= 0.10 and d["throttle"][m].max() <= 0.80


def test_bank_hold_30deg_turns_at_textbook_radius():
    d = fly_bank_schedule(lambda t: 30 * DEG if t >= 5.0 else 0.0, 40.0)
    hold = d["t_s"] >= 10.0  # 30 s of hold after the roll-in
    assert np.abs(d["alt_m"][hold] - 100.0).max() <= 3.0
    assert np.abs(d["airspeed_mps"][hold] - 14.0).max() <= 0.5
    _, _, radius = fit_circle(d["north_m"][hold], d["east_m"][hold])
    v = d["airspeed_mps"][hold].mean()
    mu = d["bank_rad"][hold].mean()
    r_theory = v**2 / (G_MPS2 * math.tan(mu))
    assert abs(radius / r_theory - 1.0) <= 0.05
    assert np.abs(d["beta_rad"][hold]).max() < 3 * DEG


def test_bank_step_response_overshoot_and_rise():
    d = fly_bank_schedule(lambda t: 30 * DEG if t >= 1.0 else 0.0, 6.0, sample_hz=120)
    after = d["t_s"] >= 1.0
    t, mu = d["t_s"][after] - 1.0, d["bank_rad"][after]
    overshoot = (mu.max() - 30 * DEG) / (30 * DEG)
    t90 = t[np.argmax(mu >= 0.9 * 30 * DEG)]
    assert overshoot <= 0.10
    assert 0.3 <= t90 <= 1.0


@pytest.mark.parametrize("vector", [True, False])
def test_wind_triangle_in_10mps_east_wind(vector):
    wind = (0.0, -10.0, 0.0) if vector else (*wind_from_speed_dir(10.0, 90.0), 0.0)
    d = fly_bank_schedule(lambda t: 0.0, 30.0, wind_ned_mps=wind)
    m = d["t_s"] >= 5.0
    v, xi = d["airspeed_mps"][m], d["heading_air_rad"][m]
    vn, ve = v * np.cos(xi) + wind[0], v * np.sin(xi) + wind[1]
    chi_pred, vg_pred = np.arctan2(ve, vn), np.hypot(vn, ve)
    assert np.degrees(np.abs(chi_pred - d["course_rad"][m])).max() < 1.0
    assert np.abs(vg_pred - d["groundspeed_mps"][m]).max() < 0.3
    # heading north with the wind from the east: the ground course points west of north
    assert d["course_rad"][m].mean() < -0.5


def test_speed_from_and_vector_wind_forms_fly_identically():
    a = fly_bank_schedule(lambda t: 0.2 if t > 3 else 0.0, 10.0, wind_ned_mps=(0.0, -10.0, 0.0))
    b = fly_bank_schedule(lambda t: 0.2 if t > 3 else 0.0, 10.0,
                          wind_ned_mps=(*wind_from_speed_dir(10.0, 90.0), 0.0))
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_turbulence_is_seeded_and_read_back():
    def run(seed, model="dryden"):
        return fly_bank_schedule(lambda t: 0.0, 8.0, turbulence=(model, "moderate"), seed=seed)

    a, b, c = run(3), run(3), run(4)
    np.testing.assert_array_equal(a["wind_n_mps"], b["wind_n_mps"])
    np.testing.assert_array_equal(a["bank_rad"], b["bank_rad"])
    assert not np.array_equal(a["wind_n_mps"], c["wind_n_mps"])
    assert np.std(a["wind_e_mps"]) > 0.05  # turbulence is really there

    for model in ("dryden", "tustin"):
        plant = JSBSimPlant()
        plant.set_turbulence(model, "moderate", 1)
        plant.reset(0, 0, 100, 14, 0)
        assert plant.get("atmosphere/turb-type") == TURB_TYPES[model]
        assert plant.get("atmosphere/turbulence/milspec/severity") == 4
        assert plant.get("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps") > 0


def test_stall_with_throttle_cut_between_8_and_11_mps():
    gains = load_gains()
    gains.tecs.speed_weight = 0.0  # pitch holds altitude only
    d = fly_bank_schedule(lambda t: 0.0, 20.0, gains=gains, throttle_override=0.0)
    stalled = d["alpha_rad"] >= 0.24  # the CL break of the model
    assert stalled.any()
    v_stall = d["airspeed_mps"][np.argmax(stalled)]
    assert 8.0 <= v_stall <= 11.0

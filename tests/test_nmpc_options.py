"""The NMPC's offset-free options (``docs/guidance.md``, NMPC options): the airspeed low-pass
and the arc's cross-track integral (on by default) and the roll model's input disturbance
(off by default)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from controllers.guidance.base import GuidanceInput
from controllers.guidance.nmpc.controller import NmpcGuidance, fly_kinematic
from controllers.guidance.nmpc.model import IP_ROLL_BIAS, IP_SEG_CUR, IP_V, IP_WE
from harness.mission.geometry import Arc, Line
from harness.plant.kinematic import KinematicPlant
from harness.scenario import NmpcSettings, RollModel

BANK_LIMIT = math.radians(35.0)
MODEL = RollModel(b0=18.25, a1=8.02, a0=17.24)      # DC gain 1.06, as identified in JSBSim
PLANT = RollModel(b0=17.24, a1=8.02, a0=17.24)      # the closed roll loop holds its reference: DC gain 1
CIRCLE = Arc((0.0, 0.0), 50.0, 1)


def _guidance(**kw) -> NmpcGuidance:
    return NmpcGuidance(BANK_LIMIT, NmpcSettings(**kw), MODEL)


def _circle(g: NmpcGuidance, plant: RollModel = PLANT, duration_s: float = 50.0):
    return fly_kinematic(g, KinematicPlant.from_roll_model(plant), CIRCLE, None, (0.0, 0.0, 0.0), duration_s,
                         north_m=50.0, east_m=0.0, heading_rad=math.pi / 2)


def _input(t_s: float, airspeed: float) -> GuidanceInput:
    plant = KinematicPlant.from_roll_model(PLANT)
    st = plant.reset(0.0, -2.0, 100.0, airspeed, 0.0, 0.0, np.zeros(3))
    st = dataclasses.replace(st, t_s=t_s, airspeed_mps=airspeed)
    return GuidanceInput(t_s, st, np.zeros(3), Line((0.0, 0.0), (500.0, 0.0)), None)


#: The formulation without the options that are on by default.
PLAIN = {"airspeed_tau_s": 0.0, "xtrack_integral_tau_s": 0.0}


def test_the_roll_bias_is_off_by_default_and_in_the_papers_formulation() -> None:
    for kw in ({}, {"roll_bias_tau_s": 2.0, "offset_free": False}):
        g = _guidance(**kw)
        _circle(g, duration_s=10.0)
        assert g._roll_bias == 0.0 and g.model_parameters(_input(10.0, 14.0))[IP_ROLL_BIAS] == 0.0
    g = _guidance(roll_bias_tau_s=2.0)
    _circle(g, duration_s=10.0)
    assert g._roll_bias != 0.0


def test_airspeed_low_pass_takes_the_noise_out_of_the_prediction() -> None:
    """A measurement alternating +-0.3 m/s call to call: raw it moves the model's airspeed by
    0.6 m/s a call; with a 1 s low-pass by under 0.05 m/s."""
    spread = {}
    for tau in (0.0, 1.0):
        g = _guidance(airspeed_tau_s=tau)
        seen = []
        for k in range(120):
            inp = _input(0.05 * k, 14.0 + (0.3 if k % 2 else -0.3))
            if k == 0:
                g.reset(inp)
            g.step(inp)
            seen.append(g.model_parameters(inp)[IP_V])
        spread[tau] = float(np.ptp(seen[-20:]))  # after 5 time constants
    assert spread[0.0] > 0.59
    assert spread[1.0] < 0.05


def test_roll_bias_converges_to_the_plants_steady_state_difference() -> None:
    """Model DC gain 1.06, plant 1: in the steady turn the estimate is (a0/b0) mu - mu_r, so the
    model's steady bank for the applied reference is the bank flown."""
    g = _guidance(roll_bias_tau_s=2.0)
    r = _circle(g)
    mu_r = r.bank_ref_rad[-1]
    expected = MODEL.a0 / MODEL.b0 * mu_r - mu_r   # the plant holds mu = mu_r
    assert abs(g._roll_bias - expected) < 0.05 * abs(expected)
    assert abs(expected) > math.radians(0.5)


def test_xtrack_integral_removes_the_standing_error_on_a_circle() -> None:
    """The roll model's DC gain wrong by 6 % and the bank weights' price on the circle's bank:
    a standing error without the integral, none with it (the default; no roll bias)."""
    assert NmpcSettings().xtrack_integral_tau_s == 5.0
    base = _circle(_guidance(**PLAIN), duration_s=60.0).settled_rms_xtrack_m(40.0)
    integral = _circle(_guidance(**{**PLAIN, "xtrack_integral_tau_s": 5.0}), duration_s=60.0).settled_rms_xtrack_m(40.0)
    assert base > 0.1
    assert integral < 0.1 * base


def test_xtrack_integral_starts_from_zero_on_each_arc_and_is_bounded() -> None:
    g = _guidance(xtrack_integral_tau_s=1.0)
    far = _input(0.0, 14.0)
    arc_inp = dataclasses.replace(far, active=CIRCLE, state=dataclasses.replace(far.state, north_m=48.5, east_m=0.0))
    g.reset(arc_inp)
    for k in range(1, 200):  # 1.5 m inside the circle, held: the integral saturates at the gate
        g._update_xtrack_integral(dataclasses.replace(arc_inp, t_s=0.05 * k), 0.05)
    assert g._xt_int_m == 2.0
    p = g.model_parameters(arc_inp)
    assert p[IP_SEG_CUR + 3] == CIRCLE.radius_m + 2.0  # the model's circle moved outward (cw)
    line_p = g.model_parameters(far)  # another segment before the integral has seen it: untouched
    assert line_p[IP_SEG_CUR + 3] == far.active.end_ne[0]
    g._update_xtrack_integral(far, 0.05)  # a line: no integral
    assert g._xt_int_m == 0.0 and g._xt_int_seg is None


def test_the_prediction_starts_from_the_measured_ground_velocity_after_a_wind_change() -> None:
    """Defaults: the measured ground velocity steps by 8 m/s east (a wind change the wind
    estimate has not seen yet). One 20 Hz call later the wind the model predicts with is within
    a third of the step of what the measurement implies, two calls later within a ninth; a
    jump of the wind estimate itself reaches the prediction as at most a third of the jump for
    one call. (With the former 0.1 s time constant: two thirds after one call, and two thirds of
    a wind-estimate jump passed on.)"""
    g = NmpcGuidance(BANK_LIMIT, NmpcSettings(), MODEL)
    calm = _input(0.0, 14.0)
    g.reset(calm)
    g.step(calm)
    seen = []
    for k in (1, 2):
        inp = _input(0.05 * k, 14.0)
        inp = dataclasses.replace(inp, state=dataclasses.replace(inp.state, ve_mps=inp.state.ve_mps + 8.0))
        g.step(inp)
        seen.append(g.model_parameters(inp)[IP_WE])
    assert abs(seen[0] - 8.0) <= 8.0 / 3 + 1e-9
    assert abs(seen[1] - 8.0) <= 8.0 / 9 + 1e-9
    # the wind estimate now catches up at once (a re-initialisation): the prediction's wind moves
    # by at most a third of that jump, and back within a ninth of it on the next call
    told = []
    for k in (3, 4):
        inp = _input(0.05 * k, 14.0)
        st = dataclasses.replace(inp.state, ve_mps=inp.state.ve_mps + 8.0)
        inp = dataclasses.replace(inp, state=st, wind_ned_mps=np.array((0.0, 8.0, 0.0)))
        g.step(inp)
        told.append(g.model_parameters(inp)[IP_WE])
    assert abs(told[0] - 8.0) <= 8.0 / 3 + 1e-9 and abs(told[1] - 8.0) <= 8.0 / 9 + 1e-9

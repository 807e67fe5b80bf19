"""Autopilot building blocks on synthetic inputs: rate loop, TECS, bank-reference handling."""

from __future__ import annotations

import math

import pytest

from controllers.autopilot import Autopilot, load_gains
from controllers.autopilot.gains import RateLoopGains
from controllers.autopilot.rate_loop import RateLoop
from controllers.autopilot.tecs import Tecs

DT = 1.0 / 120.0


def test_rate_loop_feed_forward_and_scaling():
    g = RateLoopGains(p=0.2, i=0.0, ff=0.5, i_max=0.2, rate_max_dps=90)
    loop = RateLoop(g, DT)
    assert loop.update(0.4, 0.4, 1.0) == pytest.approx(0.2)  # on the setpoint: FF only
    assert loop.update(0.4, 0.4, 0.5) == pytest.approx(0.1)  # FF scales with 1/V
    assert loop.update(0.4, 0.0, 0.5) == pytest.approx(0.1 + 0.4 * 0.2 * 0.25)  # P with 1/V^2


def test_rate_loop_clamps_setpoint_and_output_and_freezes_integrator():
    g = RateLoopGains(p=5.0, i=1.0, ff=0.0, i_max=0.2, rate_max_dps=45)
    loop = RateLoop(g, DT)
    assert loop.update(10.0, 0.0, 1.0) == 1.0  # saturated
    frozen = loop.integ
    for _ in range(100):
        loop.update(10.0, 0.0, 1.0)
    assert loop.integ == frozen  # no wind-up in the saturated direction
    loop = RateLoop(RateLoopGains(p=0.0, i=1.0, ff=0.0, i_max=0.2, rate_max_dps=45), DT)
    for _ in range(10_000):
        loop.update(0.5, 0.0, 1.0)
    assert loop.integ == pytest.approx(0.2)  # clamped at i_max
    assert RateLoop(g, DT).update(10.0, math.radians(45), 1.0) == pytest.approx(0.0)  # sp clamped to 45 deg/s


def test_tecs_climb_and_speed_demands():
    g = load_gains().tecs
    tecs = Tecs(g, DT, throttle_trim=0.25)
    tecs.reset(0.25, 0.0, 14.0)
    thr, pitch = 0.0, 0.0
    for _ in range(60):
        thr, pitch = tecs.update(14.0, 90.0, 0.0, 14.0, 100.0, 0.0)  # 10 m low
    assert thr > 0.25 and pitch > 0.0  # more energy, and put it into height
    tecs.reset(0.25, 0.0, 14.0)
    for _ in range(60):
        thr, pitch = tecs.update(14.0, 100.0, 0.0, 17.0, 100.0, 0.0)  # 3 m/s slow
    assert thr > 0.25 and pitch < 0.0  # more energy, and trade height for speed
    assert g.throttle_min <= thr <= g.throttle_max
    assert math.radians(g.pitch_min_deg) <= pitch <= math.radians(g.pitch_max_deg)


def test_bank_reference_is_clamped_and_rate_limited():
    gains = load_gains()
    ap = Autopilot(gains, DT, math.radians(35))
    ap.reset(0.25, 0.0, 14.0)
    cmd = ap.step(math.radians(80), 14.0, 100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 14.0, 100.0, 0.0, 0.0)
    assert cmd.bank_sp_rad == pytest.approx(math.radians(gains.bank_rate_limit_dps) * DT)
    for _ in range(240):
        cmd = ap.step(math.radians(80), 14.0, 100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 14.0, 100.0, 0.0, 0.0)
    assert cmd.bank_sp_rad == pytest.approx(math.radians(35))
    assert cmd.aileron > 0.0  # a right bank demand rolls right
    assert all(-1.0 <= c <= 1.0 for c in (cmd.aileron, cmd.elevator, cmd.rudder))

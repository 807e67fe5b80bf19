"""Navigation filter: ideal sensors give the truth, convergence, delayed beats naive fusion."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from synthetic_flight import fly

from harness.estimation.navigation import NavigationFilter
from harness.scenario import NavigationSettings, SensorSettings
from harness.sensors.suite import SensorSample, SensorSuite


def _manoeuvring(duration_s: float):
    """Turning with a varying yaw rate through a changing wind (the ground velocity accelerates)."""
    return fly(duration_s, 0.05, 14.0, yaw_rate=lambda t: 0.3 * math.sin(0.25 * t),
               wind=lambda t: (4.0 + 2.0 * math.sin(0.1 * t), -3.0 + 0.05 * t, 0.0))


def _errors(sens: SensorSettings, seed: int, duration_s: float, naive: bool = False):
    suite = SensorSuite(sens, seed)
    nav = NavigationFilter(NavigationSettings(), sens.gnss)
    out = []
    for s in _manoeuvring(duration_s):
        sample = suite.sample(s)
        if naive:  # fuse each fix as if it were valid on arrival
            sample = dataclasses.replace(sample, gnss=tuple(
                dataclasses.replace(f, t_valid_s=sample.t_s) for f in sample.gnss))
        est = nav.update(sample)
        out.append((s.t_s, *(np.array(est.pos_ned)[:2] - [s.north_m, s.east_m]),
                    *(np.array(est.vel_ned)[:2] - [s.vn_mps, s.ve_mps]), est.pos_sigma_m, est.vel_sigma_mps))
    return np.array(out)


def test_ideal_sensors_give_the_truth():
    sens = SensorSettings(preset="ideal")
    suite = SensorSuite(sens, seed=1)
    nav = NavigationFilter(NavigationSettings(), sens.gnss)
    worst_p = worst_v = 0.0
    for s in _manoeuvring(60.0):
        est = nav.update(suite.sample(s))
        assert est.t_s == s.t_s
        worst_p = max(worst_p, float(np.abs(np.array(est.pos_ned) - [s.north_m, s.east_m, -s.alt_m]).max()))
        worst_v = max(worst_v, float(np.abs(np.array(est.vel_ned) - [s.vn_mps, s.ve_mps, s.vd_mps]).max()))
    assert worst_p < 1e-9 and worst_v < 1e-9


def test_converges_with_typical_sensors():
    e = _errors(SensorSettings(preset="typical"), seed=4, duration_s=120.0)
    settled = e[e[:, 0] > 10.0]
    pos_rms = math.sqrt(np.mean(settled[:, 1] ** 2 + settled[:, 2] ** 2))
    vel_rms = math.sqrt(np.mean(settled[:, 3] ** 2 + settled[:, 4] ** 2))
    # receiver: 0.5 m white + 0.21 m drift per axis (0.76 m horizontal), 0.15 m/s per axis
    assert pos_rms < 0.6, pos_rms
    assert vel_rms < 0.15, vel_rms
    # the reported 1-sigma is of the size of the errors (per axis)
    assert 0.5 < np.mean(settled[:, 5]) / (pos_rms / math.sqrt(2)) < 2.0
    assert 0.5 < np.mean(settled[:, 6]) / (vel_rms / math.sqrt(2)) < 2.0


@pytest.mark.parametrize("latency_s", [0.1, 0.3])
def test_delayed_fusion_beats_naive_fusion_of_delayed_fixes(latency_s):
    sens = SensorSettings(preset="typical", gnss={"latency_s": latency_s})
    rms = {}
    for naive in (False, True):
        e = _errors(sens, seed=9, duration_s=120.0, naive=naive)
        settled = e[e[:, 0] > 10.0]
        rms[naive] = (math.sqrt(np.mean(settled[:, 1] ** 2 + settled[:, 2] ** 2)),
                      math.sqrt(np.mean(settled[:, 3] ** 2 + settled[:, 4] ** 2)))
    assert rms[False][0] < 0.6 and rms[False][1] < 0.15  # as good as without latency
    assert rms[False][0] < 0.8 * rms[True][0], rms
    assert rms[False][1] < 0.8 * rms[True][1], rms


def test_needs_a_fix_to_start():
    sens = SensorSettings(preset="typical")
    nav = NavigationFilter(NavigationSettings(), sens.gnss)
    empty = SensorSample(t_s=0.0, dt_s=0.0, gnss=(), airspeed_mps=14.0, roll_rad=0.0, pitch_rad=0.0,
                         yaw_rad=0.0, roll_rate_rps=0.0, delta_vel_ned=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="GNSS fix"):
        nav.update(empty)


def test_short_run_pinned():
    """200 samples of a straight line then a turn with typical sensors: the estimate equals,
    to rounding, the one the filter gave before its arithmetic was rewritten in plain
    floats (a regression pin)."""
    sens = SensorSettings(preset="typical")
    suite, nav = SensorSuite(sens, 7), NavigationFilter(NavigationSettings(), sens.gnss)
    for s in fly(9.95, 0.05, 14.0, lambda t: 0.0 if t < 4.0 else 0.25, lambda t: (4.0, -3.0, 0.0)):
        est = nav.update(suite.sample(s))
    np.testing.assert_allclose(np.array(est.pos_ned), [152.83172553216923, 20.035493373895953, -100.13538108575015],
                               rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(np.array(est.vel_ned), [5.514122717339554, 10.937281513800315, -0.0028310959887481073],
                               rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose([est.pos_sigma_m, est.vel_sigma_mps], [0.12925223199668115, 0.09028689867491813],
                               rtol=1e-9, atol=1e-9)

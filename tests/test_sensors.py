"""Simulated sensors: noise statistics, Gauss-Markov drift, latency, rate, seeding, ideal = truth."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from synthetic_flight import fly

from harness.plant.state import AircraftState
from harness.scenario import SensorSettings
from harness.sensors.suite import SensorSuite

DT = 0.05


def _states(n: int, yaw: float = 0.3) -> list[AircraftState]:
    """Straight level flight at 14 m/s, ``n`` states ``DT`` apart."""
    base = next(fly(0.0, DT, yaw0_rad=yaw))
    return [dataclasses.replace(base, t_s=k * DT, north_m=base.vn_mps * k * DT, east_m=base.ve_mps * k * DT)
            for k in range(n)]


def _settings(**over) -> SensorSettings:
    return SensorSettings(preset="typical", **over)


def test_ideal_sensors_give_the_truth_exactly():
    suite = SensorSuite(SensorSettings(preset="ideal"), seed=3)
    states = list(fly(20.0, DT, yaw_rate=lambda t: 0.2 * math.sin(0.3 * t),
                      wind=lambda t: (3.0, -2.0 + 0.1 * t, 0.0)))
    prev = None
    for s in states:
        out = suite.sample(s)
        assert len(out.gnss) == 1
        fix = out.gnss[0]
        assert fix.t_valid_s == s.t_s
        np.testing.assert_array_equal(np.array(fix.pos_ned), [s.north_m, s.east_m, -s.alt_m])
        np.testing.assert_array_equal(np.array(fix.vel_ned), [s.vn_mps, s.ve_mps, s.vd_mps])
        assert (out.airspeed_mps, out.roll_rad, out.pitch_rad, out.roll_rate_rps) == (
            s.airspeed_mps, s.bank_rad, s.pitch_rad, s.bank_rate_rps)
        assert out.yaw_rad == s.yaw_rad
        if prev is None:
            assert out.dt_s == 0.0 and not np.array(out.delta_vel_ned).any()
        else:
            assert out.dt_s == pytest.approx(DT)
            np.testing.assert_array_equal(np.array(out.delta_vel_ned),
                                          [s.vn_mps - prev.vn_mps, s.ve_mps - prev.ve_mps, s.vd_mps - prev.vd_mps])
        prev = s


def test_white_noise_levels():
    sens = _settings(gnss={"rate_hz": 20.0, "pos_drift_sigma_m": 0.0, "latency_s": 0.0},
                     airspeed={"scale": 1.04}, attitude={"error_tau_s": 0.0})  # white attitude errors
    suite = SensorSuite(sens, seed=11)
    states = _states(6000)
    pos, vel, tas, att, dv = [], [], [], [], []
    for s in states:
        out = suite.sample(s)
        fix = out.gnss[0]
        pos.append(np.array(fix.pos_ned) - [s.north_m, s.east_m, -s.alt_m])
        vel.append(np.array(fix.vel_ned) - [s.vn_mps, s.ve_mps, s.vd_mps])
        tas.append(out.airspeed_mps - 1.04 * s.airspeed_mps)
        att.append([out.roll_rad - s.bank_rad, out.pitch_rad - s.pitch_rad,
                    out.yaw_rad - s.yaw_rad, out.roll_rate_rps - s.bank_rate_rps])
        if out.dt_s > 0:
            dv.append(np.array(out.delta_vel_ned) / out.dt_s)  # true change is zero here
    rel = 0.05  # 6000 samples: the standard error of a std estimate is ~0.9 %
    np.testing.assert_allclose(np.std(pos, axis=0), 0.5, rtol=rel)
    np.testing.assert_allclose(np.std(vel, axis=0), 0.15, rtol=rel)
    assert np.std(tas) == pytest.approx(0.3, rel=rel)
    assert abs(np.mean(tas)) < 0.02
    np.testing.assert_allclose(np.std(att, axis=0),
                               np.radians([0.3, 0.3, 1.0, 0.5]), rtol=rel)
    np.testing.assert_allclose(np.std(dv, axis=0), 0.35, rtol=rel)


def test_gauss_markov_drift_std_and_correlation():
    tau = 5.0
    sens = _settings(gnss={"rate_hz": 20.0, "pos_sigma_m": 0.0, "pos_drift_sigma_m": 2.0,
                               "pos_drift_tau_s": tau, "latency_s": 0.0})
    suite = SensorSuite(sens, seed=5)
    err = np.array([np.array(suite.sample(s).gnss[0].pos_ned)[:2] - [s.north_m, s.east_m] for s in _states(40000)])
    # 2000 s = 400 time constants: the std estimate is good to ~5 %
    np.testing.assert_allclose(err.std(axis=0), 2.0, rtol=0.12)
    lag = round(tau / DT)
    x = err - err.mean(axis=0)
    corr = (x[:-lag] * x[lag:]).mean(axis=0) / x.var(axis=0)
    np.testing.assert_allclose(corr, math.exp(-1.0), atol=0.1)
    lag1 = (x[:-1] * x[1:]).mean(axis=0) / x.var(axis=0)
    np.testing.assert_allclose(lag1, math.exp(-DT / tau), atol=0.01)


def test_attitude_errors_are_gauss_markov():
    tau = 2.0
    suite = SensorSuite(_settings(attitude={"error_tau_s": tau}), seed=9)
    states = _states(40000)  # 2000 s = 1000 time constants
    err = np.array([[o.roll_rad - s.bank_rad, o.pitch_rad - s.pitch_rad, o.yaw_rad - s.yaw_rad]
                    for s, o in ((s, suite.sample(s)) for s in states)])
    np.testing.assert_allclose(err.std(axis=0), np.radians([0.3, 0.3, 1.0]), rtol=0.08)
    x = err - err.mean(axis=0)
    lag = round(tau / DT)
    np.testing.assert_allclose((x[:-lag] * x[lag:]).mean(axis=0) / x.var(axis=0), math.exp(-1.0), atol=0.08)
    lag1 = (x[:-1] * x[1:]).mean(axis=0) / x.var(axis=0)
    np.testing.assert_allclose(lag1, math.exp(-DT / tau), atol=0.01)


def test_latency_and_rate():
    sens = _settings(gnss={"rate_hz": 5.0, "latency_s": 0.1})
    suite = SensorSuite(sens, seed=2)
    arrivals = []
    for s in _states(200):
        for fix in suite.sample(s).gnss:
            arrivals.append((s.t_s, fix.t_valid_s))
    assert arrivals[0] == (0.0, 0.0)  # the first fix is delivered at once
    later = arrivals[1:]
    for t_arr, t_valid in later:
        assert t_arr - t_valid == pytest.approx(0.1, abs=1e-9)
    valid = np.array([a[1] for a in arrivals])
    np.testing.assert_allclose(np.diff(valid), 0.2, atol=1e-9)  # 5 Hz
    assert len(arrivals) == 50  # 10 s at 5 Hz (the last fix, valid at 9.8 s, arrives at 9.9 s)


def test_fix_faster_than_calls_gives_one_per_call_and_latency_is_buffered():
    sens = _settings(gnss={"rate_hz": 50.0, "latency_s": 0.3})
    suite = SensorSuite(sens, seed=2)
    counts = [len(suite.sample(s).gnss) for s in _states(40)]
    # the fix taken at 0.05 s arrives at 0.35 s (sample 7); from then on one per call
    assert counts[0] == 1 and counts[1:7] == [0] * 6 and set(counts[7:]) == {1}


def test_seeded_and_streams_independent():
    states = _states(100)

    def run(seed: int, sens: SensorSettings) -> tuple[np.ndarray, np.ndarray]:
        suite = SensorSuite(sens, seed)
        out = [suite.sample(s) for s in states]
        return (np.array([o.gnss[0].pos_ned for o in out if o.gnss]),
                np.array([[o.airspeed_mps, o.yaw_rad, *o.delta_vel_ned] for o in out]))

    a_gnss, a_rest = run(7, _settings())
    b_gnss, b_rest = run(7, _settings())
    np.testing.assert_array_equal(a_gnss, b_gnss)
    np.testing.assert_array_equal(a_rest, b_rest)
    c_gnss, c_rest = run(8, _settings())
    assert not np.array_equal(a_gnss, c_gnss) and not np.array_equal(a_rest, c_rest)
    # a noisier airspeed sensor leaves the GNSS and attitude draws alone
    d_gnss, d_rest = run(7, _settings(airspeed={"sigma_mps": 1.0}))
    np.testing.assert_array_equal(a_gnss, d_gnss)
    np.testing.assert_array_equal(a_rest[:, 1:], d_rest[:, 1:])
    assert not np.array_equal(a_rest[:, 0], d_rest[:, 0])


def test_yaw_wrapped():
    suite = SensorSuite(_settings(attitude={"heading_sigma_deg": 5.0}), seed=1)
    yaws = [suite.sample(s).yaw_rad for s in _states(400, yaw=math.pi - 0.01)]
    assert all(-math.pi <= y < math.pi for y in yaws)
    assert min(yaws) < -3.0 and max(yaws) > 3.0  # noise crosses the wrap both ways


def test_time_must_increase():
    suite = SensorSuite(_settings(), seed=1)
    s0, s1 = _states(2)
    suite.sample(s1)
    with pytest.raises(ValueError, match="increase"):
        suite.sample(s0)

"""Wind EKF (PX4 airspeed-selector form) on synthetic flights through the simulated sensors
and the navigation filter: circles, straight lines, an airspeed scale error, a wind step
in light turbulence, and the innovation gate."""

from __future__ import annotations

import math

import numpy as np
from synthetic_flight import fly, gauss_markov_wind

from harness.estimation.navigation import NavigationFilter
from harness.estimation.wind import WindEstimator
from harness.scenario import NavigationSettings, SensorSettings, WindEstimatorSettings

DT = 0.05
V = 14.0
#: The tuning these tests hold the estimator to (the recommended defaults).
TUNING = WindEstimatorSettings(wind_nsd_mps2=0.5, scale_nsd=1e-4, airspeed_noise_mps=1.0, sideslip_noise_rad=0.15)
#: Light turbulence at 100 m as JSBSim's MIL-spec Dryden model gives it at the Techpod's
#: speed (measured: 0.7-1.1 m/s per horizontal axis, autocorrelation 0.4 after 5 s).
TURB_SIGMA_MPS, TURB_TAU_S = 0.9, 5.0


def _racetrack(t: float) -> float:
    """Yaw rate of a racetrack: 20 s straight, 180 deg at 0.2 rad/s, repeated."""
    leg = 20.0 + math.pi / 0.2
    return 0.0 if (t % leg) < 20.0 else 0.2


def _run(duration_s, yaw_rate, wind, preset="typical", seed=1, scale=1.0, tuning=TUNING):
    """Fly, sample, navigate, estimate; rows ``t, w_est_n, w_est_e, w_n, w_e, k, sig_n, sig_e``."""
    sens = SensorSettings(preset=preset, airspeed={"scale": scale})
    from harness.sensors.suite import SensorSuite

    suite = SensorSuite(sens, seed)
    nav = NavigationFilter(NavigationSettings(), sens.gnss)
    west = WindEstimator(tuning)
    rows = []
    for s in fly(duration_s, DT, V, yaw_rate, wind):
        smp = suite.sample(s)
        ne = nav.update(smp)
        e = west.update(smp.dt_s, ne.vel_ned, smp.airspeed_mps, smp.roll_rad, smp.pitch_rad, smp.yaw_rad)
        rows.append((s.t_s, *e.wind_ne_mps, s.wind_n_mps, s.wind_e_mps, e.airspeed_scale, *e.wind_sigma_ne_mps))
    return np.array(rows), west


def _err(r: np.ndarray) -> np.ndarray:
    return np.hypot(r[:, 1] - r[:, 3], r[:, 2] - r[:, 4])


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x ** 2)))


def test_circle_in_known_wind_converges():
    r, _west = _run(90.0, lambda t: 0.25, lambda t: (5.0, -4.0, 0.0))
    err = _err(r)
    assert _rms(err[r[:, 0] > 20.0]) < 0.35
    assert abs(r[-1, 5] - 1.0) < 0.01
    # the reported sigma is conservative in calm air (tuned for turbulence) but bounded
    sig = np.hypot(r[:, 6], r[:, 7])[r[:, 0] > 20.0]
    assert _rms(err[r[:, 0] > 20.0]) < np.mean(sig) < 1.0


def test_straight_flight_observes_both_components():
    """A wind change across the heading is seen through the sideslip, one along it through
    the airspeed (the scale is not learned on a straight line)."""
    for step in ((0.0, 3.0), (3.0, 0.0)):  # heading north: across, then along
        r, _ = _run(60.0, lambda t: 0.0,
                    lambda t, step=step: (2.0 + step[0] * (t >= 20.0), 1.0 + step[1] * (t >= 20.0), 0.0))
        late = r[:, 0] > 35.0
        assert _rms(r[late, 1] - r[late, 3]) < 0.3, step
        assert _rms(r[late, 2] - r[late, 4]) < 0.3, step
        assert r[-1, 5] == 1.0  # no scale learning on the line


def test_airspeed_scale_error_identified_in_turns():
    for scale in (1.05, 0.95):
        r, _ = _run(300.0, lambda t: 0.25, lambda t: (4.0, 3.0, 0.0), scale=scale)
        assert abs(r[-1, 5] - scale) < 0.01, (scale, r[-1, 5])
        assert _rms(_err(r)[r[:, 0] > 200.0]) < 0.5


def test_wind_step_in_light_turbulence():
    """5 m/s step of the mean wind at 60 s; racetrack; typical sensors; light turbulence."""
    step_t = 60.0
    n = int(200.0 / DT) + 1
    first_t, late_bad, rms = [], [], []
    for seed in (1, 2, 3):
        turb = gauss_markov_wind(TURB_SIGMA_MPS, TURB_TAU_S, DT, n, seed + 100)

        def wind(t, turb=turb):
            k = round(t / DT)
            mn, me = (6.0, 3.0) if t < step_t else (3.0, 7.0)  # |step| = 5 m/s
            return (mn + turb[k, 0], me + turb[k, 1], turb[k, 2])

        r, _ = _run(200.0, _racetrack, wind, seed=seed)
        err_vec = r[:, 1:3] - r[:, 3:5]
        # the estimator follows the wind at the aircraft; its error is judged over 2 s
        # (40 samples) so that single turbulent samples it cannot follow do not count
        kern = np.ones(40) / 40
        err = np.hypot(np.convolve(err_vec[:, 0], kern, "same"), np.convolve(err_vec[:, 1], kern, "same"))
        t = r[:, 0]
        after = (t >= step_t) & (t < t[-1] - 1.0)
        good = np.nonzero(after & (err <= 1.0))[0]
        first_t.append(t[good[0]] - step_t if len(good) else math.inf)
        # 20 s after the step the estimate is within 1 m/s nearly all the time: the
        # attitude errors (slow Gauss-Markov) and the scale estimate leave excursions
        late = after & (t >= step_t + 20.0)
        late_bad.append(float(np.mean(err[late] > 1.0)))
        steady = ((t > 20.0) & (t < step_t)) | (t > step_t + 20.0)
        rms.append(_rms(np.hypot(err_vec[steady, 0], err_vec[steady, 1])))
    assert max(first_t) < 5.0, first_t
    assert max(late_bad) < 0.05, late_bad
    assert max(rms) < 0.75, rms


def test_gate_rejects_a_bad_sample():
    west = WindEstimator(TUNING)
    vel = np.array([14.0 + 3.0, 2.0, 0.0])  # heading north, wind (3, 2)
    for _ in range(400):
        west.update(DT, vel, 14.0, 0.0, 0.05, 0.0)
    before = west.update(DT, vel, 14.0, 0.0, 0.05, 0.0)
    spike = west.update(DT, vel, 30.0, 0.0, 0.05, math.radians(40.0))  # airspeed and yaw glitch
    assert west.last_fused == (False, False)
    assert np.abs(spike.wind_ne_mps - before.wind_ne_mps).max() < 0.05
    np.testing.assert_allclose(before.wind_ne_mps, [3.0, 2.0], atol=0.05)


def test_persistent_rejection_reinitialises_from_the_wind_triangle():
    west = WindEstimator(TUNING)
    for _ in range(200):
        west.update(DT, np.array([17.0, 2.0, 0.0]), 14.0, 0.0, 0.05, 0.0)
    for _ in range(60):  # the wind jumps by 8 m/s across the heading
        est = west.update(DT, np.array([17.0, 10.0, 0.0]), 14.0, 0.0, 0.05, 0.0)
    assert west.resets == 1
    np.testing.assert_allclose(est.wind_ne_mps, [3.0, 10.0], atol=0.3)


def test_jsbsim_flight_with_typical_sensors():
    """The real plant (Techpod, autopilot, 6/3 m/s wind, alternating 25 deg turns): the
    estimators see its actual sideslip (about 1.5 deg in these turns, against the
    zero-sideslip assumption), angle of attack and climb rate."""
    from controllers.autopilot import Autopilot, load_gains
    from harness.plant.jsbsim_plant import JSBSimPlant
    from harness.sensors.suite import SensorSuite

    dt = 1.0 / 120.0
    plant = JSBSimPlant("techpod", dt)
    st = plant.reset(0, 0, 100, 14, 0, wind_ned_mps=(6.0, 3.0, 0.0))
    ap = Autopilot(load_gains("techpod"), dt, math.radians(35))
    ap.reset(plant.trim["throttle"], plant.trim["pitch_rad"], st.airspeed_mps)
    sens = SensorSettings(preset="typical")
    suite = SensorSuite(sens, 4)
    nav = NavigationFilter(NavigationSettings(), sens.gnss)
    west = WindEstimator(TUNING)
    rows = []
    for g in range(int(90.0 * 20)):
        s = plant.state()
        smp = suite.sample(s)
        ne = nav.update(smp)
        e = west.update(smp.dt_s, ne.vel_ned, smp.airspeed_mps, smp.roll_rad, smp.pitch_rad, smp.yaw_rad)
        rows.append((s.t_s, *(e.wind_ne_mps - [s.wind_n_mps, s.wind_e_mps]),
                     *(np.array(ne.pos_ned)[:2] - [s.north_m, s.east_m]), e.airspeed_scale))
        ref = math.radians(25.0) * (1 if (g // 300) % 2 else -1) if g >= 100 else 0.0
        for _ in range(6):
            plant.set_wind((6.0, 3.0, 0.0))
            c = ap.step(ref, 14.0, 100.0, *plant.measurements())
            plant.apply(c.aileron, c.elevator, c.rudder, c.throttle)
    r = np.array(rows)
    late = r[:, 0] > 20.0
    assert _rms(np.hypot(r[late, 1], r[late, 2])) < 0.75  # the acceptance asks for 1 m/s
    assert np.abs(r[late, 5] - 1.0).max() < 0.03
    assert _rms(np.hypot(r[late, 3], r[late, 4])) < 1.0


def test_short_run_pinned():
    """200 samples (straight for 4 s, then a turn banked enough to learn the scale), typical
    sensors, a 5 % airspeed scale error: the estimate equals, to rounding, the one the
    filter gave before its arithmetic was rewritten in plain floats (a regression pin)."""
    r, west = _run(9.95, lambda t: 0.0 if t < 4.0 else 0.25, lambda t: (4.0, -3.0, 0.0), seed=7, scale=1.05)
    assert len(r) == 200 and west.resets == 0
    np.testing.assert_allclose(r[-1, [1, 2, 5, 6, 7]],
                               [3.512150761882034, -3.5191328704497935, 1.0096180848932907,
                                0.5154703928410811, 0.49772357441576826], rtol=1e-9, atol=1e-9)


def test_px4_schedule_runs_the_filter_every_100_ms_and_holds_the_estimate_between():
    """``rate_hz: 10`` (PX4's airspeed selector): at 20 Hz calls the estimate changes every
    second call only, is held unchanged in between, and still converges on the circle."""
    tuning = TUNING.model_copy(update={"rate_hz": 10.0})
    r, west = _run(90.0, lambda t: 0.25, lambda t: (5.0, -4.0, 0.0), tuning=tuning)
    changed = np.any(np.diff(r[:, 1:3], axis=0) != 0.0, axis=1)
    # the filter started at call 0 and ran at calls 2, 4, ...: row k -> k + 1 changes for odd k only
    assert changed[1::2].all() and not changed[0::2].any()
    assert _rms(_err(r)[r[:, 0] > 20.0]) < 0.35
    assert abs(r[-1, 5] - 1.0) < 0.01
    # every call without the schedule: the estimate moves at every call
    r_all, _ = _run(10.0, lambda t: 0.25, lambda t: (5.0, -4.0, 0.0))
    assert np.all(np.any(np.diff(r_all[:, 1:3], axis=0) != 0.0, axis=1))

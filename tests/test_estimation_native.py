"""The compiled sensors + estimators give the Python classes' numbers bit for bit."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
from synthetic_flight import fly, gauss_markov_wind

from harness import native_build
from harness.estimation import native
from harness.estimation.knowledge import Knowledge
from harness.scenario import load_scenario, resolve_scenario_path

from support import assert_same_run_without_library, without_compiler

pytestmark = pytest.mark.skipif(native_build.compiler() is None, reason="no C compiler")


def _scn(*overrides: str):
    return load_scenario(resolve_scenario_path("line_crosswind"), ["knowledge=estimated", *overrides])


def _same(a: float, b: float) -> bool:
    """Equal as IEEE doubles (NaN equal to NaN)."""
    return a == b or (math.isnan(a) and math.isnan(b))


def _compare(scn, states) -> tuple[int, int]:
    """Observe ``states`` through both paths; assert every field and the wind equal. Returns
    (steps, wind re-initialisations)."""
    py, c = Knowledge(scn, native=False), Knowledge(scn)
    assert c.native and not py.native
    n = 0
    for st in states:
        a, b = py.observe(st), c.observe(st)
        da, db = a.state.__dict__, b.state.__dict__
        bad = [k for k in da if not _same(da[k], db[k])]
        assert not bad, (st.t_s, {k: (da[k], db[k]) for k in bad})
        assert np.array_equal(a.wind_ned_mps, b.wind_ned_mps), (st.t_s, a.wind_ned_mps, b.wind_ned_mps)
        assert py.airspeed_scale == c.airspeed_scale
        n += 1
    assert py._wind.resets == c._native.resets
    return n, c._native.resets


def _racetrack(t: float) -> float:
    return 0.0 if (t % 40.0) < 20.0 else 0.25


def _turbulent(seed: int, step_t: float | None = None, step=(0.0, 0.0)):
    dt = 0.05
    turb = gauss_markov_wind(1.2, 8.0, dt, int(400.0 / dt) + 2, seed)

    def wind(t):
        k = round(t / dt)
        mn, me = (4.0, -3.0) if step_t is None or t < step_t else step
        return (mn + turb[k, 0], me + turb[k, 1], turb[k, 2])

    return wind


@pytest.mark.parametrize("overrides", [
    (),
    ("seed=11", "sensors.airspeed.scale=1.08"),
    ("sensors.preset=ideal",),
    ("sensors.gnss.rate_hz=1", "sensors.gnss.latency_s=0.55"),  # a fix every 20 calls, 11 calls late
    ("sensors.gnss.rate_hz=50", "sensors.gnss.latency_s=0"),  # faster than the calls: one per call
    ("sensors.gnss.latency_s=2.0", "sensors.gnss.pos_drift_tau_s=30"),  # ten fixes pending
    ("estimation.wind.rate_hz=10",),
    ("estimation.wind.rate_hz=3", "sensors.attitude.error_tau_s=0"),
    ("estimation.wind_error_ne_mps=[2,-1]", "sensors.attitude.heading_sigma_deg=4"),
    ("estimation.wind.scale_nsd=1", "estimation.wind.wind_nsd_mps2=30", "sensors.airspeed.scale=1.45",
     "sensors.airspeed.sigma_mps=4"),  # the variance and scale limits bind
])
def test_same_numbers_as_the_python_classes(overrides):
    scn = _scn(*overrides)
    n, _ = _compare(scn, fly(300.0, yaw_rate=_racetrack, wind=_turbulent(3)))
    assert n == 6001


def test_same_numbers_through_wind_re_initialisations():
    # a 14 m/s jump of the wind: the gates reject every sample and the filter restarts
    scn = _scn("seed=2")
    _, resets = _compare(scn, fly(200.0, yaw_rate=_racetrack, wind=_turbulent(5, 100.0, (-8.0, 9.0))))
    assert resets >= 1


def test_same_numbers_with_irregular_intervals():
    states = list(fly(120.0, dt_s=0.01, yaw_rate=_racetrack, wind=_turbulent(7)))
    # intervals of 0.03 to 0.12 s: the attitude-error factors and the covariance change every call
    pick, k = [], 0
    for i in range(400):
        pick.append(states[k])
        k += 3 + (i * 7) % 10
        if k >= len(states):
            break
    n, _ = _compare(_scn("sensors.gnss.rate_hz=7"), pick)
    assert n > 100


def test_same_numbers_with_long_queues():
    # 50 Hz fixes arriving 2 s late; calls every 0.1 s for 10 s, then every 0.01 s: about
    # 100 fixes pending and 300 stored estimates, so the C side's queues grow past their
    # first allocation while both are wrapped around (their oldest entries already gone);
    # then a 3 s gap, after which all the pending fixes arrive at one call
    states = list(fly(40.0, dt_s=0.01, yaw_rate=_racetrack, wind=_turbulent(9)))
    picked = states[:1000:10] + states[1000:2500] + states[2800:]
    n, _ = _compare(_scn("sensors.gnss.rate_hz=50", "sensors.gnss.latency_s=2.0"), picked)
    assert n == len(picked)


def test_time_going_backwards_is_the_same_error():
    scn = _scn()
    states = list(fly(1.0))
    for knowledge in (Knowledge(scn, native=False), Knowledge(scn)):
        knowledge.observe(states[10])
        with pytest.raises(ValueError, match="sensor sample times must increase"):
            knowledge.observe(states[5])


def test_closed_loop_csv_is_the_same(monkeypatch):
    """A JSBSim run in turbulence: every column equal with either path."""
    scn = load_scenario(resolve_scenario_path("gusty_turbulent_line"), ["seed=4"])
    assert scn.knowledge == "estimated"
    assert_same_run_without_library(monkeypatch, native, scn, "l1", 20.0)


def test_without_a_compiler_the_python_classes_run(monkeypatch, tmp_path, caplog):
    without_compiler(monkeypatch, tmp_path)
    with caplog.at_level(logging.WARNING):
        a, b = Knowledge(_scn()), Knowledge(_scn())
    assert not a.native and not b.native
    assert caplog.text.count("no C compiler") == 1  # once per process
    assert "Python sensors and estimators" in caplog.text
    st = next(iter(fly(1.0)))
    assert math.isfinite(a.observe(st).state.north_m)


def test_the_library_is_cached(monkeypatch, tmp_path):
    monkeypatch.setenv(native_build.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(native_build, "_loaded", {})
    assert Knowledge(_scn()).native
    libs = list(tmp_path.glob("fw_estimation_*.so"))
    assert len(libs) == 1
    monkeypatch.setattr(native_build, "_loaded", {})
    inode = libs[0].stat().st_ino
    runs = []
    run = native_build.subprocess.run
    monkeypatch.setattr(native_build.subprocess, "run", lambda *a, **kw: runs.append(a) or run(*a, **kw))
    assert Knowledge(_scn()).native  # loaded again, not rebuilt
    assert runs == [] and list(tmp_path.glob("fw_estimation_*.so")) == libs and libs[0].stat().st_ino == inode

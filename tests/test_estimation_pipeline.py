"""The one compiled estimation step: it is the three classes' functions composed, the
compiler follows their definition, and compiled and interpreted give the same numbers."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from synthetic_flight import fly

from harness.estimation import pipeline, wind
from harness.estimation.knowledge import Knowledge
from harness.estimation.navigation import NavigationFilter
from harness.estimation.pipeline import Pipeline
from harness.estimation.wind import WindEstimator
from harness.jit import ENABLED
from harness.scenario import (
    EstimationSettings,
    SensorSettings,
    WindEstimatorSettings,
    load_scenario,
    resolve_scenario_path,
)
from harness.sensors.suite import SensorSuite

TESTS = Path(__file__).resolve().parent


def _racetrack(t: float) -> float:
    return 0.0 if (t % 40.0) < 20.0 else 0.25


def _wind_steps(t: float) -> tuple[float, float, float]:
    """4/-3 m/s, a 3 m/s step at 10 s, a 14 m/s jump at 20 s (the gates reject, the filter restarts)."""
    if t < 10.0:
        return (4.0, -3.0, 0.0)
    return (4.0, 0.0, 0.0) if t < 20.0 else (-8.0, 9.0, 0.0)


def _short_run(overrides: list[str]) -> list[list[float]]:
    """Every field guidance is given on 30 s of racetrack through wind steps."""
    scn = load_scenario(resolve_scenario_path("line_crosswind"), ["knowledge=estimated", *overrides])
    k = Knowledge(scn)
    return [list(k.observe(s).state.__dict__.values()) for s in fly(30.0, yaw_rate=_racetrack, wind=_wind_steps)]


#: 1 Hz fixes arriving 0.55 s late (most calls get none) and a 10 Hz wind filter
SHORT_RUN = ["seed=3", "sensors.gnss.rate_hz=1", "sensors.gnss.latency_s=0.55", "estimation.wind.rate_hz=10"]


def _objects(sens: SensorSettings, est: EstimationSettings, seed: int):
    return SensorSuite(sens, seed), NavigationFilter(est.navigation, sens.gnss), WindEstimator(est.wind)


@pytest.mark.skipif(not ENABLED, reason="numba's JIT is disabled")
def test_compiled_and_interpreted_agree():
    """The same Python interpreted (numba's own switch, in a fresh process) gives the same
    numbers as compiled: a test of the compiler, on wind steps and missed fixes."""
    code = (f"import json, sys; sys.path.insert(0, {str(TESTS)!r}); "
            "from test_estimation_pipeline import _short_run, SHORT_RUN; "
            "from harness.jit import IMPLEMENTATION; "
            "print(json.dumps([IMPLEMENTATION, _short_run(SHORT_RUN)]))")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    implementation, interpreted = json.loads(proc.stdout)
    assert implementation == "python (interpreted)"
    compiled = np.array(_short_run(SHORT_RUN), dtype=float)
    np.testing.assert_array_equal(compiled, np.array(interpreted, dtype=float))


@pytest.mark.skipif(not ENABLED, reason="numba's JIT is disabled")
def test_a_changed_process_noise_reaches_the_compiled_filter():
    """The wind EKF's process noise, changed in its settings, changes what the compiled
    filter computes, to the numbers the interpreted function gives with the same value."""
    vel = (17.0, 2.0, 0.0)

    def last_state(settings: WindEstimatorSettings, update) -> np.ndarray:
        west = WindEstimator(settings)
        for i in range(200):  # heading north in a 3/2 m/s wind, a roll and yaw wobble
            update(west.params, west.state, 0.05, *vel, 14.0 + 0.1 * math.sin(0.3 * i), 0.2 * math.sin(0.1 * i),
                   0.05, 0.02 * math.cos(0.2 * i))
        return west.state.copy()

    default, noisy = WindEstimatorSettings(), WindEstimatorSettings(wind_nsd_mps2=2.0)
    compiled = last_state(noisy, wind.run)
    assert not np.array_equal(compiled["P"], last_state(default, wind.run)["P"])
    assert not np.array_equal(compiled["x"], last_state(default, wind.run)["x"])
    interpreted = last_state(noisy, wind.run.py_func)  # the predict step, where Q enters, interpreted
    for field in compiled.dtype.names:
        np.testing.assert_array_equal(compiled[field], interpreted[field], err_msg=field)


@pytest.mark.parametrize("overrides", [
    {},
    {"gnss": {"rate_hz": 50.0, "latency_s": 2.0}},  # 100 fixes in flight: the rings grow
])
def test_the_step_is_the_three_classes_in_turn(overrides):
    """:class:`Pipeline` gives what the three classes' methods give in turn, and leaves their
    objects as those methods would (calls at 100 Hz: 300 stored estimates)."""
    sens, est = SensorSettings(preset="typical", **overrides), EstimationSettings()
    suite, nav, west = _objects(sens, est, 5)
    pipe = Pipeline(*_objects(sens, est, 5))
    for s in fly(12.0, dt_s=0.01, yaw_rate=_racetrack, wind=_wind_steps):
        smp = suite.sample(s)
        ne = nav.update(smp)
        we = west.update(smp.dt_s, ne.vel_ned, smp.airspeed_mps, smp.roll_rad, smp.pitch_rad, smp.yaw_rad)
        out = pipe.step(s)
        assert out == [*ne.pos_ned, *ne.vel_ned, *we.wind_ne, we.airspeed_scale, smp.airspeed_mps, smp.roll_rad,
                       smp.pitch_rad, smp.yaw_rad, smp.roll_rate_rps]
    assert dataclasses.astuple(pipe.nav.estimate()) == dataclasses.astuple(nav.estimate())
    assert pipe.wind.resets == west.resets and pipe.wind.last_fused == west.last_fused
    if overrides:
        assert len(pipe.sensors.queue) > 100 and len(pipe.nav.hist) > 256


def test_errors_are_raised_and_change_nothing():
    sens, est = SensorSettings(preset="typical"), EstimationSettings()
    states = list(fly(1.0))
    pipe = Pipeline(*_objects(sens, est, 1))
    pipe.step(states[10])
    before = pipe.sensors.state.copy()
    with pytest.raises(ValueError, match="sensor sample times must increase"):
        pipe.step(states[5])
    assert pipe.sensors.state.tobytes() == before.tobytes()
    late = Pipeline(*_objects(SensorSettings(preset="typical", gnss={"rate_hz": 1.0}), est, 1))
    with pytest.raises(ValueError, match="GNSS fix in its first sample"):
        late.step(dataclasses.replace(states[0], t_s=-0.5))  # before the first fix slot


def test_metrics_name_the_implementation():
    k = Knowledge(load_scenario(resolve_scenario_path("line_crosswind"), ["knowledge=estimated"]))
    assert k.implementation == pipeline.IMPLEMENTATION == ("numba" if ENABLED else "python (interpreted)")
    assert Knowledge(load_scenario(resolve_scenario_path("line_crosswind"), ["knowledge=truth"])).implementation \
        == "none"

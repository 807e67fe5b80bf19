"""The compiled autopilot step gives the Python autopilot's numbers bit for bit."""

from __future__ import annotations

import logging
import math
import random

import pytest

from controllers.autopilot import Autopilot, load_gains
from controllers.autopilot import native as native_ap
from controllers.autopilot.native import NativeAutopilot, python_state
from harness import native_build
from harness.scenario import load_scenario, resolve_scenario_path

from support import assert_same_run_without_library, without_compiler

pytestmark = pytest.mark.skipif(native_build.compiler() is None, reason="no C compiler")

DT = 1.0 / 120.0


def _gains(**changes):
    """The Techpod's gains with ``axis__field=value`` changes (``tecs__throttle_integrator=0``)."""
    g = load_gains("techpod")
    for key, value in changes.items():
        axis, field = key.split("__")
        g = g.model_copy(update={axis: getattr(g, axis).model_copy(update={field: value})})
    return g


def _same_state(a: dict[str, float], b: dict[str, float]) -> bool:
    """Equal carried states (NaN equal to NaN: the airspeed of a reset without one)."""
    return a.keys() == b.keys() and all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a)


def _random_inputs(rnd: random.Random) -> tuple[float, ...]:
    """Arguments of Autopilot.step, wide enough to reach every clamp and saturation."""
    return (rnd.uniform(-1.5, 1.5), rnd.uniform(5.0, 28.0), rnd.uniform(20.0, 180.0),
            rnd.uniform(-1.6, 1.6), rnd.uniform(-0.8, 0.8), rnd.uniform(-4, 4), rnd.uniform(-4, 4),
            rnd.uniform(-4, 4), rnd.uniform(4.0, 32.0), rnd.uniform(20.0, 180.0), rnd.uniform(-8, 8),
            rnd.uniform(-25, 25))


@pytest.mark.parametrize("changes", [
    {},
    {"yaw__lat_accel_i": 0.0, "tecs__throttle_integrator": 0.0, "tecs__pitch_integrator": 0.0},
    {"roll__time_constant_s": 0.2, "tecs__speed_weight": 2.0, "tecs__throttle_max": 0.6},
    {"tecs__throttle_integrator": 5.0, "tecs__pitch_integrator": 5.0},  # the integrators reach +-0.5
])
@pytest.mark.parametrize("reset_airspeed", [14.0, math.nan])  # NaN: the first step does not differentiate
def test_same_numbers_as_the_python_autopilot(changes, reset_airspeed):
    ap = Autopilot(_gains(**changes), DT, math.radians(35.0))
    ap.reset(0.31, 0.04, reset_airspeed, 0.1)
    fast = NativeAutopilot.build(ap)
    assert _same_state(fast.state(), python_state(ap))
    rnd = random.Random(7)
    hit = {"rate_sat": 0, "bank_step": 0, "thr_limit": 0, "pitch_limit": 0, "tecs_integ_limit": 0}
    args = _random_inputs(rnd)
    for k in range(12000):
        # held stretches (integrators wind up to their limits) between random jumps
        if k % 1000 == 0 or k < 50:
            args = _random_inputs(rnd)
        ref = ap.step(*args)
        fast.inputs[:] = args
        fast.step()
        got = fast.outputs[:]
        assert tuple(ref) == tuple(got), (k, tuple(ref), got)
        hit["rate_sat"] += abs(ref.aileron) == 1.0 or abs(ref.elevator) == 1.0
        hit["bank_step"] += abs(ref.bank_sp_rad) < math.radians(35.0) and ref.bank_sp_rad != args[0]
        # (the throttle is slewed toward its clamped command: it approaches a limit)
        tg = ap.gains.tecs
        hit["thr_limit"] += min(abs(ref.throttle - tg.throttle_min), abs(ref.throttle - tg.throttle_max)) < 1e-3
        hit["pitch_limit"] += ref.pitch_sp_rad in (ap.tecs.pitch_min_rad, ap.tecs.pitch_max_rad)
        hit["tecs_integ_limit"] += abs(ap.tecs.thr_integ) == 0.5 or abs(ap.tecs.pitch_integ) == 0.5
    assert _same_state(fast.state(), python_state(ap))
    if changes.get("tecs__throttle_integrator", 0.0) < 1.0:  # anti-windup stops them first
        del hit["tecs_integ_limit"]
    assert all(v > 0 for v in hit.values()), hit  # every limit was exercised


def test_a_throttle_override_keeps_the_python_autopilot():
    ap = Autopilot(load_gains("techpod"), DT, math.radians(35.0))
    ap.throttle_override = 0.0
    assert NativeAutopilot.build(ap) is None


def test_closed_loop_csv_is_the_same(monkeypatch):
    """A JSBSim run in turbulence with an altitude change: every column equal."""
    scn = load_scenario(resolve_scenario_path("gusty_turbulent_line"), ["seed=8", "setpoints.alt_m=110"])
    assert_same_run_without_library(monkeypatch, native_ap, scn, "npfg", 20.0)


def test_without_a_compiler_the_python_autopilot_runs(monkeypatch, tmp_path, caplog):
    without_compiler(monkeypatch, tmp_path)
    with caplog.at_level(logging.WARNING):
        for _ in range(2):
            ap = Autopilot(load_gains("techpod"), DT, math.radians(35.0))
            assert NativeAutopilot.build(ap) is None
    assert caplog.text.count("no C compiler") == 1
    assert "Python autopilot" in caplog.text


def test_the_bound_step_keeps_its_compiled_state_alive():
    """Only the step and its arrays kept (the handle itself dropped and collected): the C
    state stays, and the numbers are still the Python autopilot's."""
    import gc

    ref = Autopilot(load_gains("techpod"), DT, math.radians(35.0))
    ref.reset(0.31, 0.04, 14.0, 0.1)
    ap = Autopilot(load_gains("techpod"), DT, math.radians(35.0))
    ap.reset(0.31, 0.04, 14.0, 0.1)
    fast = NativeAutopilot.build(ap)
    inputs, outputs, step = fast.inputs, fast.outputs, fast.step
    del fast
    gc.collect()
    junk = [bytearray(4096) for _ in range(64)]  # reuse of freed memory would show here
    rnd = random.Random(3)
    for _ in range(500):
        args = _random_inputs(rnd)
        inputs[:] = args
        step()
        assert tuple(outputs[:]) == tuple(ref.step(*args))
    del junk

"""Autopilot equations on synthetic inputs: rate loop, TECS, bank-reference handling; a gain of
the definition reaching the compiled step; compiled and interpreted giving the same numbers."""

from __future__ import annotations

import json
import math
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from controllers.autopilot import Autopilot, load_gains
from controllers.autopilot.autopilot import RATE_LOOP_STATE, TECS_STATE, rate_loop, tecs
from controllers.autopilot.gains import RateLoopGains
from controllers.autopilot.record import JIT, get_field, node, record
from harness.resources import aircraft_dir

DT = 1.0 / 120.0
TESTS = Path(__file__).resolve().parent


def _part(gains, state: dict):
    """``(g, s, data)``: a part's gains and state as the equations are handed them, in one
    record (``data``, read by dotted name: ``get_field(data, "state.integ")``)."""
    data = record({"gains": gains.model_dump(), "state": dict(state)})
    return node(data, "gains"), node(data, "state"), data


def test_rate_loop_feed_forward_and_scaling():
    g, s, _ = _part(RateLoopGains(p=0.2, i=0.0, ff=0.5, i_max=0.2, rate_max_dps=90), RATE_LOOP_STATE)
    assert rate_loop(g, s, 0.4, 0.4, 1.0, DT) == pytest.approx(0.2)  # on the setpoint: FF only
    assert rate_loop(g, s, 0.4, 0.4, 0.5, DT) == pytest.approx(0.1)  # FF scales with 1/V
    assert rate_loop(g, s, 0.4, 0.0, 0.5, DT) == pytest.approx(0.1 + 0.4 * 0.2 * 0.25)  # P with 1/V^2


def test_rate_loop_clamps_setpoint_and_output_and_freezes_integrator():
    gains = RateLoopGains(p=5.0, i=1.0, ff=0.0, i_max=0.2, rate_max_dps=45)
    g, s, data = _part(gains, RATE_LOOP_STATE)
    assert rate_loop(g, s, 10.0, 0.0, 1.0, DT) == 1.0  # saturated
    frozen = get_field(data, "state.integ")
    assert frozen > 0.0
    for _ in range(100):
        rate_loop(g, s, 10.0, 0.0, 1.0, DT)
    assert get_field(data, "state.integ") == frozen  # no wind-up in the saturated direction
    g, s, data = _part(RateLoopGains(p=0.0, i=1.0, ff=0.0, i_max=0.2, rate_max_dps=45), RATE_LOOP_STATE)
    for _ in range(10_000):
        rate_loop(g, s, 0.5, 0.0, 1.0, DT)
    assert get_field(data, "state.integ") == pytest.approx(0.2)  # clamped at i_max
    g, s, _ = _part(gains, RATE_LOOP_STATE)
    assert rate_loop(g, s, 10.0, math.radians(45), 1.0, DT) == pytest.approx(0.0)  # sp clamped to 45 deg/s


def test_tecs_climb_and_speed_demands():
    gains = load_gains().tecs
    trim = {**TECS_STATE, "throttle_trim": 0.25, "throttle": 0.25, "v_prev": 14.0}
    g, s, _ = _part(gains, trim)
    thr, pitch = 0.0, 0.0
    for _ in range(60):
        thr, pitch = tecs(g, s, 14.0, 90.0, 0.0, 14.0, 100.0, 0.0, DT)  # 10 m low
    assert thr > 0.25 and pitch > 0.0  # more energy, and put it into height
    g, s, _ = _part(gains, trim)
    for _ in range(60):
        thr, pitch = tecs(g, s, 14.0, 100.0, 0.0, 17.0, 100.0, 0.0, DT)  # 3 m/s slow
    assert thr > 0.25 and pitch < 0.0  # more energy, and trade height for speed
    assert gains.throttle_min <= thr <= gains.throttle_max
    assert math.radians(gains.pitch_min_deg) <= pitch <= math.radians(gains.pitch_max_deg)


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


def test_a_throttle_override_replaces_tecs_throttle_only():
    ap = Autopilot(load_gains(), DT, math.radians(35))
    ref = Autopilot(load_gains(), DT, math.radians(35))
    for a in (ap, ref):
        a.reset(0.3, 0.02, 14.0)
    ap.throttle_override = 0.0
    assert ap.throttle_override == 0.0 and ref.throttle_override is None
    args = (0.3, 15.0, 110.0, 0.1, 0.05, 0.1, 0.0, 0.0, 14.0, 100.0, 0.5, 0.2)
    got, want = ap.step(*args), ref.step(*args)
    assert got.throttle == 0.0 and want.throttle > 0.0
    assert got._replace(throttle=want.throttle) == want  # the rest is the same step


# ---- one definition, compiled and interpreted


def _random_inputs(rnd: random.Random) -> tuple[float, ...]:
    """Arguments of Autopilot.step, wide enough to reach every clamp and saturation."""
    return (rnd.uniform(-1.5, 1.5), rnd.uniform(5.0, 28.0), rnd.uniform(20.0, 180.0),
            rnd.uniform(-1.6, 1.6), rnd.uniform(-0.8, 0.8), rnd.uniform(-4, 4), rnd.uniform(-4, 4),
            rnd.uniform(-4, 4), rnd.uniform(4.0, 32.0), rnd.uniform(20.0, 180.0), rnd.uniform(-8, 8),
            rnd.uniform(-25, 25))


def fly_random(gains_path: str | None, n: int = 4000) -> tuple[list[list[float]], dict[str, int]]:
    """``n`` steps on random inputs held for stretches (the integrators wind up to their
    limits) from a reset without an airspeed (the first step does not differentiate), a
    throttle override over the last tenth: the outputs and how often each limit was hit."""
    ap = Autopilot(load_gains(path=gains_path) if gains_path else load_gains(), DT, math.radians(35.0))
    ap.reset(0.31, 0.04, math.nan, 0.1)
    rnd = random.Random(7)
    tg = ap.gains.tecs
    pitch_limits = (math.radians(tg.pitch_min_deg), math.radians(tg.pitch_max_deg))
    hit = dict.fromkeys(("rate_sat", "bank_step", "bank_limit", "rudder_limit", "thr_limit", "pitch_limit",
                         "tecs_integ_limit", "override"), 0)
    out, args = [], _random_inputs(rnd)
    for k in range(n):
        if k % (n // 12) == 0 or k < 50:
            args = _random_inputs(rnd)
        if k == n - n // 10:
            ap.throttle_override = 0.45
        c = ap.step(*args)
        out.append(list(c))
        st = ap.state()
        hit["rate_sat"] += abs(c.aileron) == 1.0 or abs(c.elevator) == 1.0
        hit["bank_step"] += abs(c.bank_sp_rad) < math.radians(35.0) and c.bank_sp_rad != args[0]
        hit["bank_limit"] += abs(c.bank_sp_rad) == math.radians(35.0)
        hit["rudder_limit"] += abs(c.rudder) == 1.0
        # (the throttle is slewed toward its clamped command: it approaches a limit)
        hit["thr_limit"] += min(abs(c.throttle - tg.throttle_min), abs(c.throttle - tg.throttle_max)) < 1e-3
        hit["pitch_limit"] += c.pitch_sp_rad in pitch_limits
        hit["tecs_integ_limit"] += abs(st["tecs.thr_integ"]) == 0.5 or abs(st["tecs.pitch_integ"]) == 0.5
        hit["override"] += c.throttle == 0.45
    return out, hit


def _interpreted(gains_path: str | None, n: int) -> list[list[float]]:
    """:func:`fly_random`'s outputs from a process with numba's JIT off (the same Python)."""
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); from test_autopilot import fly_random; "
            "rows = fly_random(sys.argv[2] or None, int(sys.argv[3]))[0]; "
            "print(json.dumps([[x.hex() for x in row] for row in rows]))")
    proc = subprocess.run([sys.executable, "-c", code, str(TESTS), gains_path or "", str(n)], capture_output=True,
                          text=True, env={**os.environ, "NUMBA_DISABLE_JIT": "1"}, check=True)
    return [[float.fromhex(x) for x in row] for row in json.loads(proc.stdout)]


def _gains_file(tmp_path: Path, **tecs_changes) -> str:
    """The Techpod's ``autopilot.yaml`` with changes (the aircraft's definition of the gains)."""
    doc = yaml.safe_load((aircraft_dir("techpod") / "autopilot.yaml").read_text())
    doc["tecs"].update(tecs_changes)
    path = tmp_path / "autopilot.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


@pytest.mark.skipif(not JIT, reason="numba's JIT is off in this process")
def test_compiled_and_interpreted_give_the_same_numbers(tmp_path):
    """numba's compiled step and the same Python interpreted (``NUMBA_DISABLE_JIT=1``) agree
    bit for bit on inputs reaching every limit (strong TECS integrators reach theirs too)."""
    path = _gains_file(tmp_path, throttle_integrator=5.0, pitch_integrator=5.0)
    compiled, hit = fly_random(path)
    assert all(v > 0 for v in hit.values()), hit  # every limit was exercised
    assert compiled == _interpreted(path, len(compiled))


@pytest.mark.skipif(not JIT, reason="numba's JIT is off in this process")
def test_a_gain_changed_in_autopilot_yaml_reaches_the_compiled_step(tmp_path):
    """One value edited in the aircraft's ``autopilot.yaml``: the compiled step follows it
    (its outputs move) and still equals the interpreted step given the same file."""
    path = _gains_file(tmp_path, pitch_damping=0.3)
    default, _ = fly_random(None, n=600)
    changed = fly_random(path, n=600)[0]
    assert changed != default
    assert changed == _interpreted(path, 600)

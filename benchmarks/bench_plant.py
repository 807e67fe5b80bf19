"""Benchmark: JSBSim Techpod + autopilot step rate and real-time factor (issue 2).

Baseline in the same run: bare ``FGFDMExec.run()`` with fixed commands. Reports median
and max over repeats of a 120 s flight (30 deg bank step at 5 s), and the ratio, with the
autopilot stepped as the run loop steps it (one numba-compiled call of
``controllers/autopilot/autopilot.py``'s step; under ``NUMBA_DISABLE_JIT=1`` the same Python
interpreted). The set-ups alternate within each repeat.

    python benchmarks/bench_plant.py [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

from controllers.autopilot import Autopilot, load_gains
from harness.inner_loop import autopilot_stepper
from harness.plant.jsbsim_plant import JSBSimPlant

DT_S = 1.0 / 120.0
DURATION_S = 120.0


def bare_run() -> float:
    """Wall time of 120 s of bare fdm.run() with constant commands."""
    plant = JSBSimPlant("techpod", DT_S)
    plant.reset(0, 0, 100, 14, 0)
    n = int(DURATION_S / DT_S)
    t0 = time.perf_counter()
    for _ in range(n):
        plant.fdm.run()
    return time.perf_counter() - t0


def plant_and_autopilot() -> float:
    """Wall time of 120 s of plant + autopilot at 120 Hz (full state read at 20 Hz)."""
    plant = JSBSimPlant("techpod", DT_S)
    s = plant.reset(0, 0, 100, 14, 0)
    ap = Autopilot(load_gains("techpod"), DT_S, math.radians(35))
    ap.reset(plant.trim["throttle"], plant.trim["pitch_rad"], s.airspeed_mps)
    step, _ = autopilot_stepper(plant, ap)
    n = int(DURATION_S / DT_S)
    t0 = time.perf_counter()
    for k in range(n):
        ref = math.radians(30) if k * DT_S >= 5 else 0.0
        if k % 6 == 0:
            plant.state()
        plant.set_wind((0.0, 0.0, 0.0))
        step(ref, 14.0, 100.0)
    return time.perf_counter() - t0


CASES = {"bare_jsbsim": bare_run, "plant_autopilot": plant_and_autopilot}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    n_steps = int(DURATION_S / DT_S)
    res = {}
    walls_of: dict[str, list[float]] = {name: [] for name in CASES}
    for _ in range(args.repeats):
        for name, fn in CASES.items():
            walls_of[name].append(fn())
    for name, walls in walls_of.items():
        res[name] = {
            "wall_median_s": statistics.median(walls), "wall_max_s": max(walls),
            "steps_per_s_median": n_steps / statistics.median(walls),
            "realtime_factor_median": DURATION_S / statistics.median(walls),
            "realtime_factor_min": DURATION_S / max(walls),
        }
    res["ratio_plant_autopilot_vs_bare"] = res["plant_autopilot"]["wall_median_s"] / res["bare_jsbsim"]["wall_median_s"]
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"{'case':24s} {'steps/s (median)':>17s} {'RT factor median':>17s} {'RT factor worst':>16s}")
    for name in CASES:
        r = res[name]
        print(f"{name:24s} {r['steps_per_s_median']:17.0f} {r['realtime_factor_median']:17.0f} "
              f"{r['realtime_factor_min']:16.0f}")
    print(f"plant+autopilot costs {res['ratio_plant_autopilot_vs_bare']:.1f}x bare JSBSim")


if __name__ == "__main__":
    main()

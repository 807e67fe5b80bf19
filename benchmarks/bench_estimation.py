"""Benchmark: cost per guidance step of the sensors and estimators beside the closed loop.

Flies the JSBSim Techpod with the autopilot for 60 s (bank steps, 6/3 m/s wind), timing
each guidance step of plant + autopilot (6 plant steps at 120 Hz and one full state
read; the autopilot compiled by numba as in a run), and
records the true states. Then, on those states with the ``typical`` sensors,
times each call of ``SensorSuite.sample``, ``NavigationFilter.update`` and
``WindEstimator.update`` and of the three together (each a numba-compiled function behind
a Python method that builds its result objects), of the one compiled call that replaces
them in a run (``Pipeline.step``: the same functions on the same objects, one dispatch),
and of the whole ``Knowledge.observe`` (estimate plus the state guidance is given).
Reports median and max per step in microseconds over ``--repeats`` passes, and each one's
share of the closed loop (plant + autopilot alone, guidance excluded). Under
``NUMBA_DISABLE_JIT=1`` the same code runs interpreted.

    python benchmarks/bench_estimation.py [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

from controllers.autopilot import Autopilot, load_gains
from harness.cli import resolve_scenario_path
from harness.estimation.knowledge import Knowledge
from harness.estimation.navigation import NavigationFilter
from harness.estimation.pipeline import Pipeline
from harness.estimation.wind import WindEstimator
from harness.inner_loop import autopilot_stepper
from harness.plant.jsbsim_plant import JSBSimPlant
from harness.plant.state import AircraftState
from harness.scenario import EstimationSettings, SensorSettings, load_scenario
from harness.sensors.suite import SensorSuite

DT_S = 1.0 / 120.0
STEPS_PER_GUIDANCE = 6
DURATION_S = 60.0


def fly_plant() -> tuple[list[float], list[AircraftState]]:
    """Per-guidance-step wall times (s) of plant + autopilot, and the true states."""
    plant = JSBSimPlant("techpod", DT_S)
    s = plant.reset(0, 0, 100, 14, 0, wind_ned_mps=(6.0, 3.0, 0.0))
    ap = Autopilot(load_gains("techpod"), DT_S, math.radians(35))
    ap.reset(plant.trim["throttle"], plant.trim["pitch_rad"], s.airspeed_mps)
    step, _ = autopilot_stepper(plant, ap)  # as the run loop steps it
    walls, states = [], []
    n = int(DURATION_S / DT_S) // STEPS_PER_GUIDANCE
    for g in range(n):
        t0 = time.perf_counter()
        states.append(plant.state())
        ref = math.radians(25.0) * (1 if (g // 200) % 2 else -1) if g >= 100 else 0.0
        for _ in range(STEPS_PER_GUIDANCE):
            plant.set_wind((6.0, 3.0, 0.0))
            step(ref, 14.0, 100.0)
        walls.append(time.perf_counter() - t0)
    return walls, states


def time_estimation(states: list[AircraftState], seed: int) -> dict[str, list[float]]:
    """Wall time (s) of each call of the three stages and of their sum, per guidance step."""
    sens = SensorSettings(preset="typical")
    est = EstimationSettings()
    suite, nav, wind = SensorSuite(sens, seed), NavigationFilter(est.navigation, sens.gnss), WindEstimator(est.wind)
    out: dict[str, list[float]] = {"sensors": [], "navigation": [], "wind": [], "total": []}
    clock = time.perf_counter
    for s in states:
        t0 = clock()
        smp = suite.sample(s)
        t1 = clock()
        ne = nav.update(smp)
        t2 = clock()
        wind.update(smp.dt_s, ne.vel_ned, smp.airspeed_mps, smp.roll_rad, smp.pitch_rad, smp.yaw_rad)
        t3 = clock()
        out["sensors"].append(t1 - t0)
        out["navigation"].append(t2 - t1)
        out["wind"].append(t3 - t2)
        out["total"].append(t3 - t0)
    return out


def time_pipeline(states: list[AircraftState], seed: int) -> list[float]:
    """Wall time (s) of each call of the one compiled step (the outputs as floats)."""
    sens = SensorSettings(preset="typical")
    est = EstimationSettings()
    pipe = Pipeline(SensorSuite(sens, seed), NavigationFilter(est.navigation, sens.gnss), WindEstimator(est.wind))
    out, clock = [], time.perf_counter
    for s in states:
        t0 = clock()
        pipe.step(s)
        out.append(clock() - t0)
    return out


def time_observe(states: list[AircraftState], seed: int) -> list[float]:
    """Wall time (s) of each ``Knowledge.observe`` under the default (estimated, typical) knowledge."""
    knowledge = Knowledge(load_scenario(resolve_scenario_path("loiter_strong_wind"), [f"seed={seed}"]))
    out, clock = [], time.perf_counter
    for s in states:
        t0 = clock()
        knowledge.observe(s)
        out.append(clock() - t0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    walls, states = fly_plant()
    res: dict[str, dict[str, float]] = {
        "plant_autopilot": {"median_us": 1e6 * statistics.median(walls), "max_us": 1e6 * max(walls)}}
    runs = [time_estimation(states, seed) for seed in range(args.repeats)]
    for name in ("sensors", "navigation", "wind", "total"):
        per_step = [t for r in runs for t in r[name][1:]]  # the first call initialises
        res[name] = {"median_us": 1e6 * statistics.median(per_step), "max_us": 1e6 * max(per_step)}
    extra = {"pipeline (one call)": [time_pipeline(states, seed) for seed in range(args.repeats)],
             "observe": [time_observe(states, seed) for seed in range(args.repeats)]}
    for name, per_run in extra.items():
        per_step = [t for r in per_run for t in r[1:]]
        res[name] = {"median_us": 1e6 * statistics.median(per_step), "max_us": 1e6 * max(per_step)}
    for name, r in res.items():
        if name != "plant_autopilot":
            r["share_of_plant_autopilot"] = r["median_us"] / res["plant_autopilot"]["median_us"]
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"{'per guidance step':22s} {'median us':>10s} {'max us':>10s} {'of plant+autopilot':>19s}")
    for name, r in res.items():
        share = f"{100 * r['share_of_plant_autopilot']:18.1f}%" if "share_of_plant_autopilot" in r else ""
        print(f"{name:22s} {r['median_us']:10.1f} {r['max_us']:10.1f} {share}")
    print(f"(total: the three classes' methods in turn; {STEPS_PER_GUIDANCE} plant steps per guidance step, "
          "guidance itself excluded)")


if __name__ == "__main__":
    main()

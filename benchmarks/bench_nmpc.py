"""Benchmark: NMPC per-call time in closed loop (issue 5, SPEC section 9).

Flies the paper's strong-wind loiter (R = 60 m cw, V = 14 m/s, wind east -10 m/s,
start 100 m north, 50 s, guidance at 20 Hz = 1000 calls) against the kinematic plant,
``--repeats`` times per set-up, for each horizon with and without generated C. Reports
median, p99 and max of the whole ``NmpcGuidance.step`` (``step_*``, the SPEC figure) and
of the solver call alone (``solver_*``), the mean QP iterations and the build time
(first build with code generation includes compilation unless cached).

    python benchmarks/bench_nmpc.py [--horizons 40,80] [--repeats 3] [--no-codegen] [--json]

SPEC targets: N = 40 median <= 0.5 ms, max <= 2 ms; N = 80 median <= 1 ms.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from controllers.guidance.nmpc.controller import NmpcGuidance, fly_kinematic
from harness.mission.geometry import Arc
from harness.plant.kinematic import KinematicPlant
from harness.scenario import NmpcSettings, RollModel

TARGETS_MS = {40: {"median": 0.5, "max": 2.0}, 80: {"median": 1.0}}


def run_case(horizon: int, codegen: bool, repeats: int) -> dict:
    """Time ``repeats`` closed-loop loiters of one set-up."""
    roll = RollModel()
    t0 = time.perf_counter()
    guidance = NmpcGuidance(math.radians(35.0), NmpcSettings(horizon=horizon, codegen=codegen), roll)
    build_s = time.perf_counter() - t0
    step_ms, solver_ms, iters, rms = [], [], [], []
    for _ in range(repeats):
        r = fly_kinematic(guidance, KinematicPlant.from_roll_model(roll), Arc((0.0, 0.0), 60.0, 1), None,
                          (0.0, -10.0, 0.0), 50.0, rate_hz=20.0, north_m=100.0)
        step_ms.append(r.solve_ms)
        solver_ms.append(r.solver_ms)
        iters.append(r.qp_iterations)
        rms.append(r.settled_rms_xtrack_m(20.0))
    s, v = np.concatenate(step_ms), np.concatenate(solver_ms)
    return {
        "horizon": horizon, "codegen": guidance.solver.codegen_active, "calls": int(s.size),
        "build_s": build_s,
        "step_median_ms": float(np.median(s)), "step_p99_ms": float(np.percentile(s, 99)),
        "step_max_ms": float(s.max()),
        "solver_median_ms": float(np.median(v)), "solver_p99_ms": float(np.percentile(v, 99)),
        "solver_max_ms": float(v.max()),
        "qp_iterations_mean": float(np.concatenate(iters).mean()),
        "xtrack_rms_settled_m": float(np.mean(rms)),
    }


def jitter_control(calls: int) -> dict:
    """Per-call wall time of a fixed pure-Python work unit (~0.3 ms), ``calls`` times.

    Identical work every call, so its spread is the machine's scheduling jitter: read the
    NMPC maxima against it.
    """
    times = np.empty(calls)
    for i in range(calls):
        t0 = time.perf_counter()
        acc = 0
        for k in range(12000):
            acc += k
        times[i] = (time.perf_counter() - t0) * 1e3
    return {"median_ms": float(np.median(times)), "p99_ms": float(np.percentile(times, 99)),
            "max_ms": float(times.max())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizons", default="40,80", help="comma-separated horizons N")
    ap.add_argument("--repeats", type=int, default=3, help="closed-loop loiters per set-up")
    ap.add_argument("--no-codegen", action="store_true", help="skip the generated-C set-ups")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()
    horizons = [int(h) for h in args.horizons.split(",")]
    cases = [(n, cg) for n in horizons for cg in ((False,) if args.no_codegen else (False, True))]
    rows = [run_case(n, cg, args.repeats) for n, cg in cases]
    control = jitter_control(rows[0]["calls"] if rows else 1000)
    if args.json:
        print(json.dumps({"targets_ms": TARGETS_MS, "results": rows, "jitter_control": control},
                         indent=2))
        return
    head = (f"{'N':>3} {'codegen':>7} {'calls':>5} {'step med':>9} {'p99':>7} {'max':>7} "
            f"{'solver med':>10} {'p99':>7} {'max':>7} {'QP it':>6} {'build s':>8} {'RMS e_t':>8}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['horizon']:>3} {str(r['codegen']):>7} {r['calls']:>5} {r['step_median_ms']:>9.3f} "
              f"{r['step_p99_ms']:>7.3f} {r['step_max_ms']:>7.3f} {r['solver_median_ms']:>10.3f} "
              f"{r['solver_p99_ms']:>7.3f} {r['solver_max_ms']:>7.3f} {r['qp_iterations_mean']:>6.2f} "
              f"{r['build_s']:>8.2f} {r['xtrack_rms_settled_m']:>8.2f}")
    print(f"jitter control (fixed work unit, same number of calls): median {control['median_ms']:.3f}, "
          f"p99 {control['p99_ms']:.3f}, max {control['max_ms']:.3f}")
    print("times in ms; targets (step): N=40 median <= 0.5, max <= 2; N=80 median <= 1")


if __name__ == "__main__":
    main()

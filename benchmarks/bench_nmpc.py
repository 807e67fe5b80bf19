"""Benchmark: NMPC per-call time in closed loop (targets in docs/benchmarks.md).

Flies the paper's strong-wind loiter (R = 60 m cw, V = 14 m/s, wind east -10 m/s,
start 100 m north, 50 s, guidance at 20 Hz = 1000 calls) against the kinematic plant,
``--repeats`` missions per set-up, for each horizon with and without generated C.

Reported per set-up: median and p99 over all calls of the whole ``NmpcGuidance.step``
(``step``, the figure the target is about) and of the solver call alone (``solver``); the per-mission
maximum (median over the missions and the worst one); mean QP iterations; build time
(with code generation the first build compiles unless cached). Beside them, in the same
calls, the parts of the solver call (``RtiSolver.last_parts_ms``): generated prep +
linearisation, QP set-up, the QP solver's own time (``qp_solve``: the Riccati active set or
HPIPM inside the native step, the ``conic`` call on the reference path) and post; the
rest of ``step`` is Python (the controller's and the solver's). On the native path also
the whole compiled call as Python sees it (``native_call``: the C step plus the ``ctypes``
hop) and, per call, ``step`` minus it: the Python around the one C call. Ratios:
``step / qp_solve`` and ``solver / qp_solve`` of the medians (the target: step <= 1.5x the
QP solver's time), ``step / native_call`` (the Python's share: step <= 1.5x the compiled
call), and, on the native path, the share of calls whose QP fell back to HPIPM (the bank
bound's active set not settled within the active-set passes).

This machine (a 2-core VM) loses the CPU now and then for tens of milliseconds: a fixed
pure-Python loop of 0.25 ms peaks at about 50 ms in 20 000 runs, in wall and in thread
CPU time alike, also under SCHED_FIFO. To read the NMPC maxima against that, each NMPC
call is followed by a *control*: a fixed pure-Python work unit calibrated to the same
median duration as the NMPC call, so both see the same machine for the same time. For
both the table gives the median, p99, p99.9, maximum and the share of calls over the
the 2 ms target; the NMPC maximum also per mission (median over missions).

    python benchmarks/bench_nmpc.py [--horizons 40,80] [--repeats 5] [--no-codegen] [--conic] [--json]

``--conic`` adds the compiled reference path (HPIPM through CasADi's ``conic``) per horizon.
Generated C runs twice per horizon: with the diagnostics (the cost and the predicted
cross-track errors, ``diag yes``) and without them, as ``harness run`` calls it (``diag no``).

Targets: N = 40 median <= 0.12 ms and <= 1.5x the QP solver's own time, max <= 2 ms;
N = 80 median <= 0.25 ms.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from controllers.guidance.base import Guidance, GuidanceInput, GuidanceOutput
from controllers.guidance.nmpc.controller import NmpcGuidance, fly_kinematic
from controllers.guidance.nmpc.solver import RtiSolver
from harness.mission.geometry import Arc
from harness.plant.kinematic import KinematicPlant
from harness.scenario import NmpcSettings, RollModel

TARGETS_MS = {40: {"median": 0.12, "max": 2.0, "ratio_to_qp": 1.5, "ratio_to_native_call": 1.5}, 80: {"median": 0.25}}
LIMIT_MS = 2.0
"""Target per-call maximum (N = 40)."""


def work_unit_ms(iterations: int) -> float:
    """Wall time of a fixed pure-Python work unit (the same work every call), ms."""
    t0 = time.perf_counter()
    acc = 0
    for k in range(iterations):
        acc += k
    return (time.perf_counter() - t0) * 1e3


def calibrate_work_unit(target_ms: float, samples: int = 200) -> int:
    """Loop count whose median :func:`work_unit_ms` is about ``target_ms``."""
    probe = 4000
    median_ms = float(np.median([work_unit_ms(probe) for _ in range(samples)]))
    return max(1, round(probe * target_ms / median_ms))


class ControlledGuidance(Guidance):
    """Delegates to ``inner``, keeps the solver's part times, times a fixed work unit after each step."""

    def __init__(self, inner: Guidance, unit_iterations: int) -> None:
        super().__init__(inner.bank_limit_rad)
        self.inner = inner
        self.unit_iterations = unit_iterations
        self.control_ms: list[float] = []
        self.parts: list[dict[str, float]] = []
        self.qp_paths: list[str] = []

    def reset(self, inp: GuidanceInput) -> None:
        self.inner.reset(inp)

    def step(self, inp: GuidanceInput) -> GuidanceOutput:
        out = self.inner.step(inp)
        solver = self.inner.solver
        self.parts.append(dict(solver.last_parts_ms))
        self.qp_paths.append(str(solver.last_qp_stats.get("qp", solver.qp_path)))
        self.control_ms.append(work_unit_ms(self.unit_iterations))
        return out


def spread(ms: np.ndarray) -> dict:
    """Median, p99, p99.9, max and share over :data:`LIMIT_MS` of per-call times."""
    return {"median": float(np.median(ms)), "p99": float(np.percentile(ms, 99)),
            "p999": float(np.percentile(ms, 99.9)), "max": float(ms.max()),
            "over_limit_pct": float(100.0 * np.mean(ms > LIMIT_MS))}


def run_case(horizon: int, codegen: bool, repeats: int, qp: str = "native", diagnostics: bool = True) -> dict:
    """Time ``repeats`` closed-loop loiters (missions) of one set-up, with the control.

    ``diagnostics=False`` is the run loop's setting (``Guidance.set_diagnostics``): the
    native step skips the cost and the predicted cross-track errors."""
    roll = RollModel()
    t0 = time.perf_counter()
    nmpc = NmpcGuidance(math.radians(35.0), NmpcSettings(horizon=horizon, codegen=codegen), roll)
    if qp == "conic" and nmpc.solver.qp_path != "conic":  # the reference path, built the same way
        nmpc.solver = RtiSolver(nmpc.ocp, codegen=codegen, qp=qp)
    nmpc.set_diagnostics(diagnostics)
    build_s = time.perf_counter() - t0

    def mission(guidance: Guidance):
        return fly_kinematic(guidance, KinematicPlant.from_roll_model(roll), Arc((0.0, 0.0), 60.0, 1),
                             None, (0.0, -10.0, 0.0), 50.0, rate_hz=20.0, north_m=100.0)

    warm = mission(nmpc)  # warm-up mission: calibrates the control to the NMPC median
    unit = calibrate_work_unit(float(np.median(warm.solve_ms)))
    step_ms, solver_ms, control_ms, iters, rms, mission_max = [], [], [], [], [], []
    parts: list[dict[str, float]] = []
    paths: list[str] = []
    for _ in range(repeats):
        guidance = ControlledGuidance(nmpc, unit)
        r = mission(guidance)
        step_ms.append(r.solve_ms)
        solver_ms.append(r.solver_ms)
        control_ms.append(np.asarray(guidance.control_ms))
        parts += guidance.parts
        paths += guidance.qp_paths
        iters.append(r.qp_iterations)
        rms.append(r.settled_rms_xtrack_m(20.0))
        mission_max.append(float(r.solve_ms.max()))
    s = np.concatenate(step_ms)
    solver_all = np.concatenate(solver_ms)
    keys = ("prep_lin", "qp_setup", "qp_solve", "post", "native_call")
    part_ms = {k: spread(np.array([p[k] for p in parts])) for k in keys if all(k in p for p in parts)}
    qp_med = part_ms["qp_solve"]["median"]
    call = part_ms.get("native_call")
    step_med = float(np.median(s))
    # per call: step minus its compiled call, the Python around the C step
    python_ms = s - np.array([p["native_call"] for p in parts]) if call is not None else None
    return {
        "horizon": horizon, "codegen": nmpc.solver.codegen_active, "qp_path": nmpc.solver.qp_path,
        "diagnostics": diagnostics,
        "calls": int(s.size), "parts_ms": part_ms,
        "step_to_qp": step_med / qp_med if qp_med > 0 else math.inf,
        "solver_to_qp": float(np.median(solver_all)) / qp_med if qp_med > 0 else math.inf,
        "step_to_native_call": step_med / call["median"] if call is not None else math.nan,
        "python_ms": spread(python_ms) if python_ms is not None else None,
        "hpipm_share_pct": float(100.0 * np.mean([p == "hpipm" for p in paths])),  # native fallback
        "missions": repeats, "build_s": build_s,
        "step_ms": spread(s),
        "step_mission_max_ms": {"median": float(np.median(mission_max)), "max": float(max(mission_max))},
        "solver_ms": spread(solver_all),
        "control_ms": spread(np.concatenate(control_ms)),
        "qp_iterations_mean": float(np.concatenate(iters).mean()),
        "xtrack_rms_settled_m": float(np.mean(rms)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizons", default="40,80", help="comma-separated horizons N")
    ap.add_argument("--repeats", type=int, default=5, help="closed-loop loiters (missions) per set-up")
    ap.add_argument("--no-codegen", action="store_true", help="skip the generated-C set-ups")
    ap.add_argument("--conic", action="store_true", help="add the compiled conic (reference) path")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()
    horizons = [int(h) for h in args.horizons.split(",")]
    cases = [(n, False, "native", True) for n in horizons]
    if not args.no_codegen:  # with and without diagnostics (the run loop's setting)
        cases += [(n, True, "native", diag) for n in horizons for diag in (True, False)]
    if args.conic and not args.no_codegen:
        cases += [(n, True, "conic", True) for n in horizons]
    rows = [run_case(n, cg, args.repeats, qp, diag) for n, cg, qp, diag in cases]
    if args.json:
        print(json.dumps({"targets_ms": TARGETS_MS, "results": rows}, indent=2))
        return
    head = (f"{'N':>3} {'codegen':>7} {'diag':>4} {'calls':>5} | {'step med':>8} {'p99':>6} {'p99.9':>6} {'max':>6} "
            f"{'>2ms %':>6} {'mission max med':>15} | {'control med':>11} {'p99.9':>6} {'max':>6} "
            f"{'>2ms %':>6} | {'QP it':>5} {'build s':>7} {'RMS e_t':>7}")
    print(head)
    print("-" * len(head))
    for r in rows:
        st, c = r["step_ms"], r["control_ms"]
        diag = "yes" if r["diagnostics"] else "no"
        print(f"{r['horizon']:>3} {r['codegen']!s:>7} {diag:>4} {r['calls']:>5} | {st['median']:>8.3f} "
              f"{st['p99']:>6.3f} {st['p999']:>6.2f} {st['max']:>6.1f} {st['over_limit_pct']:>6.2f} "
              f"{r['step_mission_max_ms']['median']:>15.2f} | {c['median']:>11.3f} {c['p999']:>6.2f} "
              f"{c['max']:>6.1f} {c['over_limit_pct']:>6.2f} | {r['qp_iterations_mean']:>5.2f} "
              f"{r['build_s']:>7.2f} {r['xtrack_rms_settled_m']:>7.2f}")
    print()
    head = (f"{'N':>3} {'path':>6} {'diag':>4} | {'prep+lin':>8} {'QP set-up':>9} {'QP solve':>8} {'max':>6} "
            f"{'post':>6} | "
            f"{'C call':>6} {'solver':>6} {'step':>6} {'Python':>6} | {'step/QP':>7} {'solver/QP':>9} "
            f"{'step/call':>9} {'fallback %':>10}")
    print(head)
    print("-" * len(head))
    for r in rows:
        p = r["parts_ms"]
        call = format(p["native_call"]["median"], ".4f") if "native_call" in p else "-"
        py = format(r["python_ms"]["median"], ".4f") if r["python_ms"] is not None else "-"
        ratio = format(r["step_to_native_call"], ".2f") if math.isfinite(r["step_to_native_call"]) else "-"
        print(f"{r['horizon']:>3} {r['qp_path'] + ('' if r['codegen'] else '*'):>6} "
              f"{'yes' if r['diagnostics'] else 'no':>4} | {p['prep_lin']['median']:>8.4f} "
              f"{p['qp_setup']['median']:>9.4f} {p['qp_solve']['median']:>8.4f} {p['qp_solve']['max']:>6.3f} "
              f"{p['post']['median']:>6.4f} | {call:>6} {r['solver_ms']['median']:>6.3f} "
              f"{r['step_ms']['median']:>6.3f} {py:>6} | {r['step_to_qp']:>7.2f} {r['solver_to_qp']:>9.2f} {ratio:>9} "
              f"{format(r['hpipm_share_pct'], '.1f') if r['qp_path'] == 'native' else '-':>10}")
    print("times in ms (medians over the same calls; * interpreted); diag no: without the cost and predicted"
          " errors, as in a run (the conic path computes them always); C call: the compiled step as Python sees it"
          " (native path); Python: step minus its C call, per call; control: a fixed work unit of the same median"
          " duration run after every NMPC call; targets (step): N=40 median <= 0.12 and <= 1.5x QP solve,"
          " max <= 2; N=80 median <= 0.25")


if __name__ == "__main__":
    main()

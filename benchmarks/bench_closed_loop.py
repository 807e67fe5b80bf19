"""Benchmark: closed-loop real-time factor, JSBSim + autopilot + guidance + logging.

Flies a shipped scenario (default: the paper's strong-wind loiter, 50 s) through the
same path as ``harness run``: :func:`harness.runner.simulate` on the JSBSim plant (with
the in-loop logging into the run log), then the run directory's writers into a temporary
directory, timed in two parts: the rerun ``.rrd`` (:func:`harness.recording.record_run`),
then the rest of the run directory (:func:`harness.outputs.write_run_dir` without the
``.rrd``: resolved scenario, CSV, metrics JSON and the PNG). The two parts run one after
the other here, so ``outputs`` is more than ``harness run`` takes: it writes the PNG beside
the recording (``benchmarks/bench_outputs.py`` times that). Each set-up is repeated, round-robin with the others,
``--repeats`` times; the table gives median and worst real-time factors of

- ``loop``: the closed loop alone, plant + autopilot + estimation + guidance + the in-loop
  logging from the first plant step to the last (``RunResult.wall_time_s``, what
  ``metrics.json`` calls ``realtime_factor``),
- ``loop + rrd``: the whole ``simulate()`` call (the set-up before the loop included:
  loading and trimming JSBSim, building guidance) and the rerun recording,
- ``whole run``: everything ``harness run`` does and writes, PNG included,

the median wall times of the set-up, of the recording and of the rest of the run directory
(``outputs`` = recording + rest), and each set-up's median time as a ratio to the L1 run
measured in the same invocation.

Two floors are timed in the same round-robin: ``bare plant + autopilot`` (the JSBSim plant
and the autopilot stepped through the same scenario at a fixed bank reference, with the
wind field, no guidance, estimation or logging: what any controller's run costs at least)
and ``bare JSBSim run()`` (``FGFDMExec.run`` alone, commands held: the physics). The
autopilot and the sensors and estimators run compiled by numba from their one Python
definition in every set-up, as in ``harness run`` (``controllers/autopilot/autopilot.py``,
``harness/estimation/pipeline.py``); the whole benchmark under ``NUMBA_DISABLE_JIT=1`` runs
the same Python interpreted.

The ratios of one set-up's time to another's (the NMPC's to L1's, each to the bare plant +
autopilot loop) are also given paired: repeat i of both ran in the same round, so the
median of the per-round ratios with its bootstrap 95 % interval does not move with the
machine's speed the way a ratio of two medians over a drifting minute does.

    python benchmarks/bench_closed_loop.py [--scenario loiter_strong_wind] [--repeats 3] [--json]

Targets (docs/benchmarks.md): the closed loop (``loop``) NMPC >= 150x real time and at most
2x an L1 run, L1 >= 500x; a run's outputs other than the flight (``outputs``: the rerun
recording and the rest of the run directory) under 0.1 s; under the default (estimated)
knowledge L1 >= 200x, and the sensors and estimators cost the loop at most 10 % of its
speed (its real-time factor under estimated knowledge at least 0.9 times the factor of the
same loop given the truth; equivalently its time at most 1/0.9 = 1.111 times). That cost
is the median of the paired ratios (repeat i under estimated knowledge over repeat i given
the truth, flown back to back) with a
bootstrap 95 % interval: this VM's speed drifts by tens of percent between minutes, which a
ratio of two separate medians does not cancel. It is printed both ways: extra time in
percent of the truth's, and lost speed in percent of the truth's real-time factor.
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from harness.cli import resolve_scenario_path
from harness.inner_loop import autopilot_stepper
from harness.outputs import write_run_dir
from harness.recording import record_run
from harness.runner import PLANT_DT_S, RunOptions, _make_plant, simulate
from harness.scenario import load_scenario
from harness.wind import WindField

TARGETS_X = {"nmpc": 150.0, "l1": 500.0, "bare": 0.0, "jsbsim": 0.0}
#: Set-ups under the scenario's defaults (on JSBSim: estimated knowledge, typical sensors),
#: plus L1 and the NMPC given the truth, so that the sensors' and estimators' share of the
#: closed loop shows in the same run.
SETUPS: tuple[tuple[str, str, list[str]], ...] = (
    ("l1", "l1", []),
    ("l1 truth", "l1", ["knowledge=truth"]),
    ("nmpc N=40", "nmpc", []),
    ("nmpc N=40 truth", "nmpc", ["knowledge=truth"]),
    ("nmpc N=40 interpreted", "nmpc", ["guidance.nmpc.codegen=false"]),
    ("nmpc N=80", "nmpc", ["guidance.nmpc.horizon=80"]),
    ("bare plant + autopilot", "bare", []),
    ("bare JSBSim run()", "jsbsim", []),
)
BARE_BANK_RAD = 0.5
"""Fixed bank reference of the bare loop (about the loiter's), rad."""


def time_bare(scn, physics_only: bool) -> float:
    """Seconds of the bare loop over the scenario's duration (see the module docstring): the
    autopilot stepped as the run loop steps it."""
    wind = WindField(scn.wind)
    plant, ap, _ = _make_plant(scn, wind)
    v_sp, h_sp = scn.initial.airspeed_mps, scn.initial.alt_m
    n_steps = round(scn.duration_s / PLANT_DT_S)
    fdm = plant.fdm
    step, _ = autopilot_stepper(plant, ap)
    t0 = time.perf_counter()
    if physics_only:
        for _ in range(n_steps):
            fdm.run()
        return time.perf_counter() - t0
    for k in range(n_steps):
        plant.set_wind(wind(k * PLANT_DT_S))
        step(BARE_BANK_RAD, v_sp, h_sp)
    return time.perf_counter() - t0


def time_run(scn, controller: str, out: Path) -> dict[str, float]:
    """One complete run into ``out``: seconds of the set-up, the closed loop, the recording
    and the rest of the run directory (a bare loop: all of it is loop)."""
    if controller in ("bare", "jsbsim"):
        bare = time_bare(scn, controller == "jsbsim")
        return {"setup": 0.0, "loop": bare, "rrd": 0.0, "rest": 0.0}
    out.mkdir()
    t0 = time.perf_counter()
    result = simulate(scn, controller, options=RunOptions(progress=False))
    t1 = time.perf_counter()
    record_run(result, out / "run.rrd")
    t2 = time.perf_counter()
    write_run_dir(result, scn, out, rrd=False)
    t3 = time.perf_counter()
    if not result.completed:
        raise RuntimeError(f"{controller} run did not complete: {result.failure}")
    return {"setup": (t1 - t0) - result.wall_time_s, "loop": result.wall_time_s, "rrd": t2 - t1, "rest": t3 - t2}


def run_setups(scenario: Path, setups, repeats: int) -> dict[str, dict]:
    """Time ``repeats`` complete runs of every set-up, round-robin (repeat i of every set-up
    before repeat i + 1 of any), so a slow spell of the machine hits all set-ups alike and
    the ratios stay meaningful. A first short run of each set-up builds and is not timed."""
    scns = {label: (load_scenario(scenario, ov), ctrl, ov)
            for label, ctrl, ov in setups}
    times: dict[str, list[dict[str, float]]] = {label: [] for label in scns}
    with tempfile.TemporaryDirectory() as tmp:
        for scn, ctrl, _ in scns.values():
            if ctrl not in ("bare", "jsbsim"):
                simulate(scn, ctrl, options=RunOptions(progress=False, duration_s=1.0))  # build, cache
        for i in range(repeats):
            for j, (label, (scn, ctrl, _)) in enumerate(scns.items()):
                times[label].append(time_run(scn, ctrl, Path(tmp) / f"run{j}-{i}"))
    return {label: summarize(scn, ctrl, ov, times[label]) for label, (scn, ctrl, ov) in scns.items()}


def summarize(scn, controller: str, overrides: list[str], times: list[dict[str, float]]) -> dict:
    """Real-time factors and part times of one set-up from its runs' :func:`time_run` parts."""
    med = statistics.median
    closed_s = [t["loop"] for t in times]
    loop_rrd_s = [t["setup"] + t["loop"] + t["rrd"] for t in times]
    whole_s = [sum(t.values()) for t in times]
    duration = scn.duration_s
    return {
        "controller": controller, "overrides": overrides, "repeats": len(times), "sim_duration_s": duration,
        "loop_rtf_median": duration / med(closed_s), "loop_rtf_worst": duration / max(closed_s),
        "loop_median_s": med(closed_s), "loop_min_s": min(closed_s), "loop_s": closed_s,
        "loop_rrd_rtf_median": duration / med(loop_rrd_s), "loop_rrd_rtf_worst": duration / max(loop_rrd_s),
        "loop_rrd_median_s": med(loop_rrd_s), "loop_rrd_min_s": min(loop_rrd_s), "loop_rrd_s": loop_rrd_s,
        "whole_rtf_median": duration / med(whole_s), "whole_rtf_worst": duration / max(whole_s),
        "setup_median_s": med(t["setup"] for t in times), "rrd_median_s": med(t["rrd"] for t in times),
        "rest_median_s": med(t["rest"] for t in times),
        "outputs_median_s": med(t["rrd"] + t["rest"] for t in times),
        "outputs_max_s": max(t["rrd"] + t["rest"] for t in times),
    }


def paired_ratio(a: dict, b: dict, key: str = "loop") -> dict:
    """Time of set-up ``a`` over set-up ``b``, repeat by repeat: repeat i of both ran in the
    same round (round-robin), so a slow spell of this VM hits both sides of each ratio. The
    median of the ratios with its bootstrap 95 % interval, beside the ratio of the medians."""
    from harness.campaign.stats import bootstrap_median_ci

    ratios = np.array([x / y for x, y in zip(a[f"{key}_s"], b[f"{key}_s"])])
    lo, hi = bootstrap_median_ci(ratios)
    return {"pairs": int(ratios.size), "median": float(np.median(ratios)), "ci95": (float(lo), float(hi)),
            "of_medians": a[f"{key}_median_s"] / b[f"{key}_median_s"], "all": ratios.tolist()}


PAIRED = (("nmpc N=40", "l1", "loop", 2.0), ("nmpc N=40", "l1", "loop_rrd", 2.0),
          ("l1", "bare plant + autopilot", "loop", None), ("nmpc N=40", "bare plant + autopilot", "loop", None))
"""Paired ratios the table reports: (set-up, over set-up, times, target maximum or None)."""


def estimator_cost(est: dict, truth: dict, key: str = "loop_rrd") -> dict:
    """Extra loop + rrd time of a set-up under estimated knowledge over the same set-up given
    the truth, in percent, and the speed it loses (``1 - 1 / ratio``). Repeat i of both ran
    back to back (round-robin), so their ratio is a paired sample that a slow spell of this
    VM hits on both sides; the median of those ratios with its bootstrap 95 % interval is the
    figure to quote, beside the ratio of the medians and of the fastest runs."""
    r = paired_ratio(est, truth, key)
    med, (lo, hi) = r["median"], r["ci95"]
    # lost speed, 1 - RTF_est / RTF_truth = 1 - 1 / ratio: monotone in the ratio, so the
    # median and the interval's ends carry over
    return {"pairs": r["pairs"], "paired_median_pct": 100.0 * (med - 1.0),
            "ci95_pct": (100.0 * (lo - 1.0), 100.0 * (hi - 1.0)),
            "speed_loss_pct": 100.0 * (1.0 - 1.0 / med),
            "speed_loss_ci95_pct": (100.0 * (1.0 - 1.0 / lo), 100.0 * (1.0 - 1.0 / hi)),
            "of_medians_pct": 100.0 * (r["of_medians"] - 1.0),
            "of_fastest_pct": 100.0 * (est[f"{key}_min_s"] / truth[f"{key}_min_s"] - 1.0)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="loiter_strong_wind", help="shipped scenario name or YAML path")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per set-up")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()
    logging.basicConfig(level=logging.ERROR)  # the loiter's feasibility warning is expected
    path = resolve_scenario_path(args.scenario)
    rows = run_setups(path, SETUPS, args.repeats)
    for key in ("loop", "loop_rrd"):
        base = rows["l1"][f"{key}_median_s"]
        for r in rows.values():
            r[f"{key}_ratio_to_l1"] = r[f"{key}_median_s"] / base
    costs = {f"{ctrl}, {key}": estimator_cost(rows[ctrl], rows[f"{ctrl} truth"], key)
             for ctrl in ("l1", "nmpc N=40") for key in ("loop", "loop_rrd")}
    paired = {f"{a} / {b}, {key}": paired_ratio(rows[a], rows[b], key) for a, b, key, _ in PAIRED}
    if args.json:
        print(json.dumps({"scenario": str(path), "targets_x": TARGETS_X, "results": rows,
                          "estimator_cost": costs, "paired_ratios": paired}, indent=2))
        return
    head = (f"{'set-up':<22} {'loop RTF med':>12} {'worst':>6} {'/ L1':>5} {'loop+rrd med':>12} {'/ L1':>5} "
            f"{'whole med':>9} {'set-up s':>8} {'rrd s':>6} {'outputs s':>9} {'target':>7}")
    print(f"{path.stem}, {next(iter(rows.values()))['sim_duration_s']:.0f} s simulated, "
          f"{args.repeats} runs per set-up; RTF = real-time factor, / L1 = median time over the L1 run's, "
          "outputs = recording + rest of the run directory (median)")
    print(head)
    print("-" * len(head))
    for label, r in rows.items():
        target = TARGETS_X[r["controller"]]
        print(f"{label:<22} {r['loop_rtf_median']:>11.0f}x {r['loop_rtf_worst']:>5.0f}x {r['loop_ratio_to_l1']:>5.2f} "
              f"{r['loop_rrd_rtf_median']:>11.0f}x {r['loop_rrd_ratio_to_l1']:>5.2f} {r['whole_rtf_median']:>8.0f}x "
              f"{r['setup_median_s']:>8.3f} {r['rrd_median_s']:>6.3f} {r['outputs_median_s']:>9.3f} "
              f">={target:>4.0f}x")
    for (name, c), (_, _, _, target) in zip(paired.items(), PAIRED):
        print(f"time of {name}: {c['median']:.2f}x (95 % CI {c['ci95'][0]:.2f} to {c['ci95'][1]:.2f}; median of "
              f"the {c['pairs']} paired rounds; ratio of medians {c['of_medians']:.2f})"
              + (f"; target at most {target:g}x" if target else ""))
    for name, c in costs.items():
        print(f"sensors + estimators, {name}: {c['speed_loss_pct']:.1f} % of the speed given the truth "
              f"(95 % CI {c['speed_loss_ci95_pct'][0]:.1f} to {c['speed_loss_ci95_pct'][1]:.1f} %; target: at "
              f"most 10 %), i.e. {c['paired_median_pct']:+.1f} % time; median of the {c['pairs']} paired rounds; "
              f"ratio of medians {c['of_medians_pct']:+.1f} %, of the fastest runs {c['of_fastest_pct']:+.1f} %")


if __name__ == "__main__":
    main()

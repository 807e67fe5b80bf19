"""Benchmark: what each output of a run directory costs beside the flight.

Flies a shipped scenario once (default: the strong-wind loiter, 50 s, on its plant) with
each controller, then writes every file of the run directory (what ``harness run`` writes
after the flight) ``--repeats`` times into temporary directories, the writers taken in
turn within each repeat:

- ``scenario.yaml`` (:func:`harness.scenario.dump_scenario`)
- ``timeseries.csv`` (:func:`harness.outputs.write_timeseries_csv`)
- ``metrics.json`` (:func:`harness.metrics.compute_metrics` + :func:`harness.outputs.write_json`)
- ``summary.png`` (:func:`harness.plots.plot_summary`)
- ``run.rrd`` (:func:`harness.recording.record_run`)

and the whole :func:`harness.outputs.write_run_dir` (all of them, atomically, marker last,
the PNG in a worker thread beside the rest). Reported per controller: median and maximum
per output over the repeats, ms, their sum, the whole run directory, the first whole run
directory of the process (what one ``harness run`` pays: fonts loaded on first use), and
the flight's own wall time for scale.

    python benchmarks/bench_outputs.py [--scenario loiter_strong_wind] [--controllers l1,npfg,nmpc]
                                       [--repeats 7] [--json]

Target: all outputs other than the flight (``write_run_dir``) under 0.15 s for a 50 s scenario.
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import tempfile
import time
from pathlib import Path

from harness.cli import resolve_scenario_path
from harness.metrics import compute_metrics
from harness.outputs import write_json, write_run_dir, write_timeseries_csv
from harness.plots import plot_summary
from harness.recording import record_run
from harness.runner import RunOptions, simulate
from harness.scenario import dump_scenario, load_scenario

TARGET_S = 0.15
FILES = ("scenario.yaml", "timeseries.csv", "metrics.json", "summary.png", "run.rrd")
OUTPUTS = (*FILES, "write_run_dir")


def time_outputs(result, scn, out: Path) -> dict[str, float]:
    """Seconds of each writer into ``out`` (a fresh directory), then of the whole run directory."""
    out.mkdir()
    t = [time.perf_counter()]
    dump_scenario(scn, out / "scenario.yaml")
    t.append(time.perf_counter())
    write_timeseries_csv(result, out / "timeseries.csv")
    t.append(time.perf_counter())
    metrics = compute_metrics(result)
    write_json(metrics, out / "metrics.json")
    t.append(time.perf_counter())
    plot_summary(result, metrics, out / "summary.png")
    t.append(time.perf_counter())
    record_run(result, out / "run.rrd")
    t.append(time.perf_counter())
    write_run_dir(result, scn, out / "whole")
    t.append(time.perf_counter())
    return {name: t[i + 1] - t[i] for i, name in enumerate(OUTPUTS)}


def summarise(times: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    """Median and maximum (s) of each output, of their sum, and the first whole run directory."""
    out = {k: {"median": statistics.median(x[k] for x in times), "max": max(x[k] for x in times)}
           for k in OUTPUTS}
    sums = [sum(x[k] for k in FILES) for x in times]
    out["sum"] = {"median": statistics.median(sums), "max": max(sums)}
    out["first_write_run_dir"] = {"median": times[0]["write_run_dir"], "max": times[0]["write_run_dir"]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="loiter_strong_wind", help="shipped scenario name or YAML path")
    ap.add_argument("--controllers", default="l1,npfg,nmpc", help="comma-separated controllers")
    ap.add_argument("--repeats", type=int, default=7, help="writes per output")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()
    logging.basicConfig(level=logging.ERROR)
    path = resolve_scenario_path(args.scenario)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for ctrl in args.controllers.split(","):
            scn = load_scenario(path, [])
            t0 = time.perf_counter()
            result = simulate(scn, ctrl, options=RunOptions(progress=False))
            flight_s = time.perf_counter() - t0
            times = [time_outputs(result, scn, Path(tmp) / f"{ctrl}-{i}") for i in range(args.repeats)]
            rows[ctrl] = {"flight_s": flight_s, "sim_duration_s": scn.duration_s, "outputs_s": summarise(times)}
    if args.json:
        print(json.dumps({"scenario": str(path), "target_s": TARGET_S, "results": rows}, indent=2))
        return
    cols = (*OUTPUTS, "sum", "first_write_run_dir")
    names = {"write_run_dir": "run dir", "first_write_run_dir": "first run dir"}
    head = f"{'controller':<10} {'flight s':>8} | " + " ".join(f"{names.get(k, k):>14}" for k in cols)
    print(f"{path.stem}: median (max) ms per output over {args.repeats} writes")
    print(head)
    print("-" * len(head))
    for ctrl, r in rows.items():
        cells = " ".join(f"{1e3 * r['outputs_s'][k]['median']:>7.1f} ({1e3 * r['outputs_s'][k]['max']:>4.0f})"
                         for k in cols)
        print(f"{ctrl:<10} {r['flight_s']:>8.2f} | {cells}")
    verdict = {c: r["outputs_s"]["write_run_dir"]["median"] < TARGET_S for c, r in rows.items()}
    print(f"target: run dir (all outputs, median) < {TARGET_S * 1e3:.0f} ms: "
          + ", ".join(f"{c} {'met' if ok else 'NOT met'}" for c, ok in verdict.items()))


if __name__ == "__main__":
    main()

"""Benchmark: campaign scaling (``--jobs 1`` vs ``--jobs 2``) and per-run overhead.

Builds a 40-run campaign (crosswind line and calm circle x NMPC and L1 x 5 wind speeds x
2 seeds, light turbulence, ``--duration`` s each) and times, ``--repeats`` times each:

- ``bare``: :func:`harness.runner.simulate` on every resolved scenario, one after the
  other in this process (no metrics, no table, no worker);
- ``jobs 1`` / ``jobs 2``: :func:`harness.campaign.execute.run_campaign` on a
  :class:`~harness.campaign.backends.LocalBackend` with 1 / 2 worker processes into a
  fresh directory: worker start, pickling, metrics, the streamed ``runs.csv``;
- ``finalize``: the final tables, summary and figures (once per campaign, not per run).

Reported: medians (and worst) of each, the speed-up ``jobs 1 / jobs 2`` and the per-run
overhead ``(jobs 1 - bare) / runs`` as a fraction of a bare run. Targets: speed-up >= 1.8
on 2 cores, overhead < 5 %.

    python benchmarks/bench_campaign.py [--duration 30] [--speeds 0,4,8,12,16] [--repeats 3] [--json]

A quick smoke run: ``--duration 2 --speeds 0 --repeats 1`` (8 runs).
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import tempfile
import time
from pathlib import Path

from harness.campaign.backends import LocalBackend
from harness.campaign.execute import (
    CampaignRun,
    execute_run,
    failed_outcome,
    finalize,
    run_campaign,
)
from harness.campaign.spec import load_campaign
from harness.runner import RunOptions, simulate

CAMPAIGN = """name: bench
scenarios: [examples/line_crosswind, examples/circle_calm]
controllers: [nmpc, l1]
set: {{duration_s: {duration}, metrics.settle_s: {settle}, wind.turbulence: {{model: dryden, severity: light}},
       wind.steady: {{speed_mps: 0, from_deg: 90}}}}
grid:
  wind.steady.speed_mps: [{speeds}]
seeds: [1, 2]
"""


def bare(campaign) -> float:
    t0 = time.perf_counter()
    for r in campaign.runs:
        simulate(r.resolved, options=RunOptions(progress=False))
    return time.perf_counter() - t0


def sweep(campaign, jobs: int, out: Path) -> tuple[float, CampaignRun]:
    t0 = time.perf_counter()
    cr = run_campaign(campaign, out, LocalBackend(jobs, execute_run, failed_outcome), progress=False)
    elapsed = time.perf_counter() - t0
    bad = [r for r in cr.rows.values() if r["status"] != "completed"]
    if bad:
        raise RuntimeError(f"{len(bad)} runs did not complete, e.g. {bad[0]['failure']}")
    return elapsed, cr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per run")
    ap.add_argument("--speeds", default="0,4,8,12,16", help="wind speeds (m/s), comma-separated: 8 runs each")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)

    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        camp_file = tmp_path / "bench.yaml"
        camp_file.write_text(CAMPAIGN.format(duration=args.duration, settle=min(20.0, args.duration / 2),
                                             speeds=args.speeds))
        campaign = load_campaign(camp_file)
        n = len(campaign.runs)
        simulate(campaign.runs[1].resolved, options=RunOptions(progress=False, duration_s=1.0))  # warm (NMPC build)
        times: dict[str, list[float]] = {"bare": [], "jobs 1": [], "jobs 2": [], "finalize": []}
        for i in range(args.repeats):
            times["bare"].append(bare(campaign))
            for jobs in (1, 2):
                t, cr = sweep(campaign, jobs, tmp_path / f"j{jobs}-{i}")
                times[f"jobs {jobs}"].append(t)
            t0 = time.perf_counter()
            finalize(cr)
            times["finalize"].append(time.perf_counter() - t0)

    med = {k: statistics.median(v) for k, v in times.items()}
    res = {
        "runs": n, "duration_s": args.duration, "repeats": args.repeats,
        "median_s": med, "max_s": {k: max(v) for k, v in times.items()},
        "speedup_jobs2": med["jobs 1"] / med["jobs 2"],
        "bare_run_s": med["bare"] / n,
        "overhead_per_run_s": (med["jobs 1"] - med["bare"]) / n,
        "overhead_fraction": (med["jobs 1"] - med["bare"]) / med["bare"],
    }
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"{n} runs of {args.duration:g} s simulated, {args.repeats} repeats (median / worst wall time)")
    for k in times:
        print(f"  {k:9s} {med[k]:8.2f} s / {res['max_s'][k]:8.2f} s")
    print(f"  speed-up jobs 1 -> jobs 2: {res['speedup_jobs2']:.2f}x (target >= 1.8)")
    print(f"  per-run overhead vs bare simulate: {1e3 * res['overhead_per_run_s']:.1f} ms on "
          f"{1e3 * res['bare_run_s']:.0f} ms runs = {100 * res['overhead_fraction']:.1f} % (target < 5 %)")


if __name__ == "__main__":
    main()

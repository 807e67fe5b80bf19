"""Cost of the rerun logging (harness.recording) for one run, against baselines.

A synthetic 120 s run at 20 Hz (2400 rows, 1200 NMPC horizons of 41 points) is recorded
to a temporary ``.rrd`` several times. Reported (median / max wall time over repeats):

- ``record_run``: what a run pays (blueprint, batched ``send_columns``, flush, footer)
- ``empty recording``: open + blueprint + close with no data (fixed overhead)
- ``per-step log``: the same entities with one ``set_time`` + ``log`` per step (what the
  batched design avoids)
- ``csv + metrics + png``: the rest of the run directory, for context

and the share of the wall-time budget of the same 120 s run (50x real time
with NMPC: 2.4 s; 200x with L1: 0.6 s) that ``record_run`` takes.

Usage: ``python benchmarks/bench_logging.py [--repeats 7] [--per-step-repeats 3] [--json FILE]``
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import rerun as rr

from harness.metrics import compute_metrics
from harness.mission.geometry import CW, Arc
from harness.outputs import write_timeseries_csv
from harness.plots import plot_summary
from harness.recording import (
    SCALAR_SERIES,
    TIMELINE,
    build_blueprint,
    close_recording,
    open_recording,
    record_run,
)
from harness.runlog import COLUMNS, RunResult

log = logging.getLogger("bench_logging")

DURATION_S = 120.0
RATE_HZ = 20.0
HORIZON_POINTS = 41
REALTIME_TARGETS = {"nmpc (50x)": 50.0, "l1 (200x)": 200.0}


def synthetic_run(duration_s: float = DURATION_S, rate_hz: float = RATE_HZ, horizon_every: int = 2,
                  seed: int = 0) -> RunResult:
    """A loiter-like run with noise: ``duration_s * rate_hz`` rows, a horizon every
    ``horizon_every`` rows (``HORIZON_POINTS`` points each)."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(duration_s * rate_hz)) / rate_hz
    b = t * 14.0 / 60.0
    cols = {name: rng.normal(0.0, 0.1, t.size) for name in COLUMNS}
    cols.update({"t_s": t, "north_m": 60.0 * np.cos(b), "east_m": 60.0 * np.sin(b),
                 "alt_m": 100.0 + rng.normal(0, 0.5, t.size), "airspeed_mps": 14.0 + rng.normal(0, 0.2, t.size),
                 "segment": np.zeros(t.size), "solve_ms": np.abs(rng.normal(0.3, 0.05, t.size))})
    h_t = [float(x) for x in t[::horizon_every]]
    h_ne = [np.column_stack([60.0 * np.cos(bb + np.arange(HORIZON_POINTS) * 0.023),
                             60.0 * np.sin(bb + np.arange(HORIZON_POINTS) * 0.023)]) for bb in b[::horizon_every]]
    return RunResult("bench", "nmpc", "kinematic", cols, path=[Arc((0.0, 0.0), 60.0, CW)], horizons_t_s=h_t,
                     horizons_ne=h_ne, wall_time_s=1.0, setpoints={"airspeed_mps": 14.0, "alt_m": 100.0})


def log_per_step(result: RunResult, rrd_path: Path) -> None:
    """Baseline: the same entities logged row by row (``set_time`` + ``log`` per step)."""
    rec = open_recording(rrd_path, build_blueprint({"": result}))
    assert rec is not None
    c = result.columns
    horizons = dict(zip(result.horizons_t_s, result.horizons_ne))
    for i, t in enumerate(c["t_s"]):
        rec.set_time(TIMELINE, duration=float(t))
        p = [c["east_m"][i], c["north_m"][i], c["alt_m"][i]]
        rec.log("world/trajectory", rr.Points3D([p]))
        rec.log("world/aircraft", rr.Points3D([p]))
        rec.log("world/wind", rr.Arrows3D(origins=[p], vectors=[[c["wind_e_mps"][i], c["wind_n_mps"][i], 0.0]]))
        if float(t) in horizons:
            h = horizons[float(t)]
            rec.log("world/nmpc/horizon", rr.LineStrips3D([np.column_stack([h[:, 1], h[:, 0],
                                                                             np.full(len(h), p[2])])]))
        for path, column, _, _ in SCALAR_SERIES:
            rec.log(path, rr.Scalars(float(c[column][i])))
    close_recording(rec)


def other_outputs(result: RunResult, out: Path) -> None:
    """CSV, metrics and summary PNG of the run directory (no rrd)."""
    write_timeseries_csv(result, out / "timeseries.csv")
    m = compute_metrics(result)
    (out / "metrics.json").write_text(json.dumps(m))
    plot_summary(result, m, out / "summary.png")


def empty_recording(result: RunResult, rrd_path: Path) -> None:
    rec = open_recording(rrd_path, build_blueprint({"": result}))
    assert rec is not None
    close_recording(rec)


def time_it(fn: Callable[[Path], object], repeats: int, workdir: Path) -> list[float]:
    """Wall times (s) of ``fn(path)`` with a fresh output path per repeat."""
    times = []
    for k in range(repeats):
        target = workdir / f"r{k}"
        target.mkdir()
        t0 = time.perf_counter()
        fn(target)
        times.append(time.perf_counter() - t0)
    return times


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--per-step-repeats", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")

    result = synthetic_run()
    rows, horizons = len(result.columns["t_s"]), len(result.horizons_ne)
    cases: dict[str, tuple[Callable[[Path], object], int]] = {
        "record_run (batched)": (lambda d: record_run(result, d / "run.rrd"), args.repeats),
        "empty recording": (lambda d: empty_recording(result, d / "run.rrd"), args.repeats),
        "per-step log (baseline)": (lambda d: log_per_step(result, d / "run.rrd"), args.per_step_repeats),
        "csv + metrics + png": (lambda d: other_outputs(result, d), args.repeats),
    }
    report: dict = {"rows": rows, "horizons": horizons, "horizon_points": HORIZON_POINTS,
                    "sim_duration_s": DURATION_S, "cases": {}}
    with tempfile.TemporaryDirectory() as tmp:
        record_run(result, Path(tmp) / "warmup.rrd")  # imports, first-call costs
        for i, (name, (fn, repeats)) in enumerate(cases.items()):
            wd = Path(tmp) / f"case{i}"
            wd.mkdir()
            ts = time_it(fn, repeats, wd)
            size = (wd / "r0" / "run.rrd").stat().st_size if (wd / "r0" / "run.rrd").exists() else None
            report["cases"][name] = {"median_ms": 1e3 * statistics.median(ts), "max_ms": 1e3 * max(ts),
                                     "repeats": repeats, "rrd_bytes": size}
    rec_ms = report["cases"]["record_run (batched)"]["median_ms"]
    report["budget_share"] = {k: rec_ms / (1e3 * DURATION_S / f) for k, f in REALTIME_TARGETS.items()}
    report["per_row_us"] = 1e3 * rec_ms / rows

    log.info("%d rows, %d horizons x %d points, %.0f s simulated", rows, horizons, HORIZON_POINTS, DURATION_S)
    log.info("%-26s %10s %10s %8s %12s", "case", "median ms", "max ms", "repeats", "rrd bytes")
    for name, r in report["cases"].items():
        log.info("%-26s %10.1f %10.1f %8d %12s", name, r["median_ms"], r["max_ms"], r["repeats"],
                 "-" if r["rrd_bytes"] is None else f"{r['rrd_bytes']:,}")
    log.info("record_run: %.1f us per row; share of the wall budget of this run: %s", report["per_row_us"],
             ", ".join(f"{k} {100 * v:.1f}%" for k, v in report["budget_share"].items()))
    speedup = report["cases"]["per-step log (baseline)"]["median_ms"] / rec_ms
    log.info("per-step log / batched: %.1fx", speedup)
    report["per_step_over_batched"] = speedup
    if args.json:
        args.json.write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
    return report


if __name__ == "__main__":
    main()

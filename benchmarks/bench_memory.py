"""Benchmark: resident memory of a long run, per controller.

Flies the strong-wind loiter (``scenarios/paper/loiter_strong_wind.yaml``, JSBSim) for
``--minutes`` simulated minutes (default 30) with each controller, every controller in
a fresh Python process so the figures do not mix. The resident set size (``VmRSS`` of
``/proc/self/status``, MB) is read every ``--every`` simulated seconds from inside the
loop (a thin wrapper around the guidance law's ``step``), then once more after the run
directory (CSV, metrics, PNG, ``run.rrd``) has been written; ``peak`` is the process's
high-water mark (``VmHWM``) at the end, writing included.

``growth`` is the RSS at the end of the flight minus the RSS one simulated minute in
(after the solver, JSBSim and the first buffers are built). Writing the run directory
adds a fixed amount (matplotlib's figure, rerun's recording stream and its threads) that
does not depend on the duration: to show that, each controller also flies a
``--reference-minutes`` flight (default 2) in its own process, and ``peak growth`` is the
long flight's peak minus the reference flight's. Target: both growths under 30 MB for a
30-minute loiter with every controller.

    python benchmarks/bench_memory.py [--minutes 30] [--every 60] [--reference-minutes 2]
                                      [--controllers nmpc,l1] [--json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

GROWTH_TARGET_MB = 30.0
SCENARIO = "loiter_strong_wind"


def _status_mb(key: str) -> float:
    """``VmRSS`` / ``VmHWM`` of this process, MB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no {key} in /proc/self/status")


def measure(controller: str, minutes: float, every_s: float) -> dict:
    """Fly one controller in this process; RSS samples ``(sim t_s, MB)`` and the summary."""
    from controllers.registry import make_guidance
    from harness.outputs import write_run_dir
    from harness.runner import RunOptions, simulate
    from harness.scenario import load_scenario, resolve_scenario_path

    scn = load_scenario(resolve_scenario_path(SCENARIO),
                        [f"duration_s={minutes * 60.0}", f"guidance.controller={controller}"])
    guid = make_guidance(controller, scn)
    samples: list[tuple[float, float]] = []
    step = guid.step
    next_t = [0.0]

    def sampled_step(inp):
        if inp.t_s >= next_t[0]:
            samples.append((inp.t_s, _status_mb("VmRSS")))
            next_t[0] += every_s
        return step(inp)

    guid.step = sampled_step  # type: ignore[method-assign]
    result = simulate(scn, guidance=guid, options=RunOptions(progress=False))
    flight_end = _status_mb("VmRSS")
    with tempfile.TemporaryDirectory() as tmp:
        metrics = write_run_dir(result, scn, Path(tmp) / "run")
    after_write = _status_mb("VmRSS")
    base = next((mb for t, mb in samples if t >= 60.0), samples[0][1])
    return {"controller": controller, "completed": metrics["completed"],
            "sim_duration_s": metrics["sim_duration_s"], "wall_time_s": result.wall_time_s,
            "samples": samples, "rss_1min_mb": base, "rss_flight_end_mb": flight_end,
            "rss_after_write_mb": after_write, "peak_mb": _status_mb("VmHWM"),
            "growth_mb": flight_end - base}


def _table(rows: list[dict]) -> str:
    times = sorted({t for r in rows for t, _ in r["samples"]})
    step = max(1, len(times) // 10)
    shown = times[::step] + ([times[-1]] if times[-1] not in times[::step] else [])
    lines = ["RSS [MB] at simulated time:", "| t [min] | " + " | ".join(r["controller"] for r in rows) + " |",
             "| ---: | " + " | ".join("---:" for _ in rows) + " |"]
    for t in shown:
        cells = []
        for r in rows:
            mb = dict(r["samples"]).get(t)
            cells.append("" if mb is None else f"{mb:.1f}")
        lines.append(f"| {t / 60.0:.1f} | " + " | ".join(cells) + " |")
    lines += ["", "| controller | sim [s] | wall [s] | RSS 1 min | RSS end of flight | growth | after writing | "
              f"peak | peak, {rows[0]['reference']['sim_duration_s']:.0f} s flight | peak growth | "
              f"both < {GROWTH_TARGET_MB:.0f} MB |",
              "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in rows:
        ok = "yes" if _ok(r) else "NO"
        lines.append(f"| {r['controller']} | {r['sim_duration_s']:.0f} | {r['wall_time_s']:.1f} | "
                     f"{r['rss_1min_mb']:.1f} | {r['rss_flight_end_mb']:.1f} | {r['growth_mb']:+.1f} | "
                     f"{r['rss_after_write_mb']:.1f} | {r['peak_mb']:.1f} | {r['reference']['peak_mb']:.1f} | "
                     f"{r['peak_growth_mb']:+.1f} | {ok} |")
    return "\n".join(lines)


def _ok(r: dict) -> bool:
    return r["growth_mb"] < GROWTH_TARGET_MB and r["peak_growth_mb"] < GROWTH_TARGET_MB


def _child(controller: str, minutes: float, every_s: float) -> dict:
    out = subprocess.run([sys.executable, __file__, "--child", controller, "--minutes", str(minutes),
                          "--every", str(every_s)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0, help="simulated minutes per controller")
    ap.add_argument("--every", type=float, default=60.0, help="RSS sample interval, simulated s")
    ap.add_argument("--reference-minutes", type=float, default=2.0,
                    help="simulated minutes of the reference flight (peak without the duration)")
    ap.add_argument("--controllers", default="nmpc,l1")
    ap.add_argument("--json", action="store_true", help="print the raw results as JSON")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        json.dump(measure(args.child, args.minutes, args.every), sys.stdout)
        return 0
    rows = []
    for c in (c.strip() for c in args.controllers.split(",") if c.strip()):
        r = _child(c, args.minutes, args.every)
        r["reference"] = ref = _child(c, args.reference_minutes, args.every)
        r["peak_growth_mb"] = r["peak_mb"] - ref["peak_mb"]
        rows.append(r)
    print(json.dumps(rows, indent=2) if args.json else _table(rows))
    return 0 if all(_ok(r) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())

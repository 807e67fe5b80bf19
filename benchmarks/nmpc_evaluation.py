"""NMPC evaluation suite for issue 20: every evaluation mission x guidance law x knowledge x seed,
scored from the time series' true positions with this file's own geometry.

What it flies
-------------
* ``benchmarks/missions/*.yaml``: held-out evaluation missions (never used for tuning):
  full-circle arcs, a figure eight, a lawnmower survey, wind reversals, wind turns of 90 deg
  and more, moderate turbulence, 40 m / 120 m circles, an 18 m/s cruise.
* the shipped missions: every ``scenarios/examples/*.yaml`` except ``roll_steps`` and
  ``loiter_excess_wind``, and ``scenarios/paper/{calm_box,calm_dubins,calm_loiter,
  loiter_strong_wind}.yaml``.

Each run is ``harness.runner.simulate`` on the scenario loaded with ``load_scenario`` and the
overrides ``guidance.controller=C``, ``knowledge=K``, ``seed=S`` and any ``--set``. Missions
whose steady or scheduled wind exceeds 0.9x the airspeed setpoint are skipped (out of scope).

What it computes per run (``analyse``), independently of ``metrics.json``
----------------------------------------------------------------------------
* ``xt``: the signed cross-track error recomputed from the CSV's TRUE positions
  (``north_m``, ``east_m``) against the segment the ``segment`` column names (lines: the
  infinite line through the segment, positive right of the direction of flight; arcs:
  ``dir (R - |p - c|)``, cw = +1), from the segment's parameters only; ``xtrack_diff_max_m``
  is its largest difference to the logged ``xtrack_m``.
* ``path_dist``: the unsigned distance to the nearest point of the whole path (finite lines,
  arcs limited to their sweep), independent of the tracker's choice of segment.
* settled RMS / max of ``xt`` over ``t >= metrics.settle_s``; the harness's own
  ``xtrack_rms_settled_m`` beside it as a check.
* mean |bank-reference step| per guidance call, deg, over the whole run (the definition of
  ``metrics.json``'s ``bank_ref_step_mean_deg``) and over the settled window.
* for every change of the scheduled steady wind of 5 m/s or more (horizontal vector
  difference, from the resolved scenario's ``wind.steady`` and ``wind.schedule``): the
  maximum |xt| in the 15 s after it.
* completion and failure reason.

Cache
-----
L1 and NPFG runs (not the NMPC: it is always flown) are cached under
``~/.cache/fw-nmpc-eval/`` (or ``$FW_NMPC_EVAL_CACHE``), keyed by a SHA-256 of: the fully
resolved scenario (``Scenario.resolved_dict()``, seed and controller included), the git blob
hashes of every source file of the harness that is imported (``harness/``, ``controllers/``
without ``controllers/guidance/nmpc/``, ``aircraft/``; tracked and untracked-not-ignored
files of the working tree, as they are on disk), the JSBSim and numpy versions, and
``EVAL_VERSION`` (bump it when ``analyse`` changes). So after an NMPC-only change a re-run
flies only the NMPC; any change elsewhere (autopilot, estimators, the tracker, ...) flies
everything again. ``--no-cache`` ignores and does not write it; ``--cache-nmpc`` also caches the
NMPC (keyed with ``controllers/guidance/nmpc/`` included).

Reproduce
---------
::

    cd <checkout> && python3 -m venv .venv && .venv/bin/pip install -e ".[dev]"
    .venv/bin/python benchmarks/nmpc_evaluation.py --out runs/nmpc-eval          # everything
    .venv/bin/python benchmarks/nmpc_evaluation.py --missions 'eval_figure*' --controllers nmpc,npfg --seeds 0
    .venv/bin/python benchmarks/nmpc_evaluation.py --set nmpc:guidance.nmpc.disturbance_tau_s=0.5 --out runs/tau05
    .venv/bin/python benchmarks/nmpc_evaluation.py --knowledge estimated --set sensors.preset=ideal

The full default suite (28 missions x 3 laws x 2 knowledge x 10 seeds = 1680 runs) takes about
15 min on 2 quiet cores from a cold cache (28 min on 2 cores shared with other jobs), about
two thirds of that with the baselines cached; ``--seeds 0,1,2`` a third of it, ``--seeds 0
--knowledge estimated`` about 30-50 s. Ten seeds, because at the navigation floor the
per-seed differences between the laws (a few centimetres) are below the seed-to-seed spread
(4-6 cm), and three seeds' medians there move by more than the criteria's margins. ``--render
results.json --out DIR`` re-makes the summary and tables from an earlier run without flying.

``--out DIR`` gets ``results.json`` (configuration, every run, per-mission summary,
acceptance), ``results.csv`` (one row per run) and ``table.md`` (the tables and the
ACCEPTANCE section, also printed). ``--set KEY=VALUE`` applies to every controller,
``--set CTRL:KEY=VALUE`` only to ``CTRL`` (repeatable).

Table and acceptance (issue 20)
-------------------------------
Per mission and knowledge: medians over seeds of each law's settled RMS, NMPC over the best
baseline (ratio of medians), mean bank step per call and NMPC/NPFG, maximum |e_t| in the 15 s
after wind changes and NMPC/NPFG. Acceptance, from the medians:

(i)   estimated knowledge: NMPC settled RMS <= 1.0 x min(L1, NPFG); on a *navigation-floor*
      mission <= 1.1 x. Floor rule: the better baseline's settled RMS is below
      ``FLOOR_RMS_M`` (0.5 m) under estimated knowledge, whatever the geometry. With
      estimates every law sits at the error of the position it is given (0.28 m RMS, its
      slow 0.21 m GNSS bias included), which no guidance law removes, so 10 % there is noise,
      not guidance: on calm circles as on lines (given the truth the NMPC flies them at
      0.002-0.04 m, the baselines at 0.004-0.12 m; estimated, all three at 0.24-0.33 m, the
      per-seed differences a few centimetres against a seed-to-seed spread of 4-6 cm). A
      mission where a baseline is well above that floor (turbulence, wind changes, corners)
      is judged at 1.0x.
(ii)  estimated: after wind changes >= 5 m/s, NMPC max |e_t| in 15 s <= 1.5 x NPFG's
      (per mission: the median over seeds of each run's largest post-change maximum).
(iii) estimated: NMPC mean bank step <= 1.2 x NPFG's.
(iv)  truth, calm air (no steady or scheduled wind, turbulence or gusts), circle missions of
      radius 40-120 m: NMPC settled RMS <= 0.05 m.
(v)   estimated, shipped ``box`` and ``dubins_5wp``: NMPC <= 0.3 x L1 and <= 0.5 x NPFG.
"""

from __future__ import annotations

import argparse
import csv
import fnmatch
import hashlib
import json
import logging
import math
import multiprocessing
import os
import platform
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

#: Bump when the per-run analysis changes (invalidates the cache).
EVAL_VERSION = 1
#: Wind changes at least this large (m/s, horizontal vector difference) are scored.
WIND_CHANGE_MIN_MPS = 5.0
#: Window after a wind change, s.
POST_CHANGE_WINDOW_S = 15.0
#: Navigation floor: the better baseline below this settled RMS (estimated knowledge), m.
FLOOR_RMS_M = 0.5
#: Missions with wind above this fraction of the airspeed setpoint are out of scope.
MAX_WIND_RATIO = 0.9

BENCH_DIR = Path(__file__).resolve().parent
MISSIONS_DIR = BENCH_DIR / "missions"
CONTROLLERS = ("nmpc", "l1", "npfg")
KNOWLEDGE = ("estimated", "truth")
EXCLUDED_EXAMPLES = {"roll_steps.yaml", "loiter_excess_wind.yaml"}
PAPER_MISSIONS = ("calm_box", "calm_dubins", "calm_loiter", "loiter_strong_wind")


# --------------------------------------------------------------------------- missions
def repo_root() -> Path:
    """The checkout whose ``harness`` package is imported (the code actually flown)."""
    import harness

    return Path(harness.__file__).resolve().parent.parent


def shipped_mission_files() -> list[Path]:
    from harness.resources import SCENARIO_ROOT

    examples = sorted(p for p in (SCENARIO_ROOT / "examples").glob("*.yaml") if p.name not in EXCLUDED_EXAMPLES)
    return examples + [SCENARIO_ROOT / "paper" / f"{n}.yaml" for n in PAPER_MISSIONS]


def mission_files(patterns: list[str] | None = None) -> list[Path]:
    """Evaluation missions then shipped ones, filtered by glob on the file stem or path."""
    files = sorted(MISSIONS_DIR.glob("*.yaml")) + shipped_mission_files()
    if not patterns:
        return files
    return [f for f in files if any(fnmatch.fnmatch(f.stem, p) or fnmatch.fnmatch(str(f), p) for p in patterns)]


def split_overrides(sets: list[str]) -> tuple[list[str], dict[str, list[str]]]:
    """``KEY=V`` for all controllers, ``CTRL:KEY=V`` for one."""
    common: list[str] = []
    per: dict[str, list[str]] = {}
    for text in sets:
        key = text.split("=", 1)[0]
        if ":" in key:
            ctrl, rest = text.split(":", 1)
            per.setdefault(ctrl.strip(), []).append(rest)
        else:
            common.append(text)
    return common, per


def run_overrides(controller: str, knowledge: str, seed: int, common: list[str],
                  per: dict[str, list[str]]) -> list[str]:
    return [*common, *per.get(controller, []), f"guidance.controller={controller}",
            f"knowledge={knowledge}", f"seed={seed}"]


def wind_changes(scn) -> list[tuple[float, float]]:
    """``(at_s, |dw|)`` of every scheduled steady-wind change of at least WIND_CHANGE_MIN_MPS."""
    prev = np.array(scn.wind.steady.ned_mps()[:2], dtype=float)
    out = []
    for c in scn.wind.schedule:
        w = np.array(c.steady.ned_mps()[:2], dtype=float)
        dw = float(np.hypot(*(w - prev)))
        if dw >= WIND_CHANGE_MIN_MPS - 1e-6:
            out.append((float(c.at_s), dw))
        prev = w
    return out


def max_wind_mps(scn) -> float:
    ws = [scn.wind.steady] + [c.steady for c in scn.wind.schedule]
    return max(math.hypot(*w.ned_mps()[:2]) for w in ws)


def is_calm(scn) -> bool:
    w = scn.wind
    return (max_wind_mps(scn) == 0.0 and w.turbulence is None and not w.gusts)


# --------------------------------------------------------------------------- geometry
def segment_params(seg) -> dict[str, Any]:
    """The defining numbers of a harness ``Line`` / ``Arc`` (nothing else is used from it)."""
    if hasattr(seg, "radius_m"):
        return {"kind": "arc", "c": (float(seg.center_ne[0]), float(seg.center_ne[1])), "r": float(seg.radius_m),
                "dir": int(seg.direction), "start": float(seg.start_rad), "sweep": float(seg.sweep_rad)}
    return {"kind": "line", "a": (float(seg.start_ne[0]), float(seg.start_ne[1])),
            "b": (float(seg.end_ne[0]), float(seg.end_ne[1]))}


def signed_xtrack(p: dict[str, Any], n: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Signed cross-track error to one segment, positive right of the direction of flight.

    Line: distance to the infinite line through ``a``, ``b`` (projection on the right normal
    ``(-t_e, t_n)``). Arc: ``dir * (R - |p - c|)`` (cw: inside is right).
    """
    if p["kind"] == "line":
        (an, ae), (bn, be) = p["a"], p["b"]
        L = math.hypot(bn - an, be - ae)
        tn, te = (bn - an) / L, (be - ae) / L
        return (n - an) * (-te) + (e - ae) * tn
    cn, ce = p["c"]
    return p["dir"] * (p["r"] - np.hypot(n - cn, e - ce))


def segment_distance(p: dict[str, Any], n: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Unsigned distance to the finite segment (line between its ends; arc within its sweep)."""
    if p["kind"] == "line":
        (an, ae), (bn, be) = p["a"], p["b"]
        dn, de = bn - an, be - ae
        s = np.clip(((n - an) * dn + (e - ae) * de) / (dn * dn + de * de), 0.0, 1.0)
        return np.hypot(n - (an + s * dn), e - (ae + s * de))
    cn, ce = p["c"]
    r = np.hypot(n - cn, e - ce)
    on_circle = np.abs(r - p["r"])
    if p["sweep"] >= 2.0 * math.pi - 1e-12:
        return on_circle
    bearing = np.arctan2(e - ce, n - cn)
    swept = np.mod(p["dir"] * (bearing - p["start"]), 2.0 * math.pi)
    inside = swept <= p["sweep"]
    ends = []
    for b in (p["start"], p["start"] + p["dir"] * p["sweep"]):
        ends.append(np.hypot(n - (cn + p["r"] * math.cos(b)), e - (ce + p["r"] * math.sin(b))))
    return np.where(inside, on_circle, np.minimum(*ends))


def path_distance(params: list[dict[str, Any]], n: np.ndarray, e: np.ndarray) -> np.ndarray:
    return np.min(np.vstack([segment_distance(p, n, e) for p in params]), axis=0)


def recompute_xtrack(params: list[dict[str, Any]], n: np.ndarray, e: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Signed cross-track of each row to the segment its ``segment`` index names (NaN without one)."""
    out = np.full(n.shape, np.nan)
    ok = np.isfinite(seg)
    idx = np.where(ok, seg, -1).astype(int)
    for i, p in enumerate(params):
        m = idx == i
        if m.any():
            out[m] = signed_xtrack(p, n[m], e[m])
    return out


# --------------------------------------------------------------------------- one run
def _rms(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def _max_abs(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.max(np.abs(x))) if x.size else float("nan")


def _bank_step(b: np.ndarray) -> float:
    d = np.diff(b)
    d = d[np.isfinite(d)]
    return float(np.degrees(np.mean(np.abs(d)))) if d.size else float("nan")


def analyse(columns: dict[str, np.ndarray], segments: list, scn) -> dict[str, Any]:
    """The evaluation metrics of one run from its time series (see the module docstring)."""
    t = np.asarray(columns["t_s"], float)
    n, e = np.asarray(columns["north_m"], float), np.asarray(columns["east_m"], float)
    seg = np.asarray(columns["segment"], float)
    logged = np.asarray(columns["xtrack_m"], float)
    bank = np.asarray(columns["bank_ref_rad"], float)
    params = [segment_params(s) for s in segments]
    xt = recompute_xtrack(params, n, e, seg)
    both = np.isfinite(xt) & np.isfinite(logged)
    diff = float(np.max(np.abs(xt[both] - logged[both]))) if both.any() else float("nan")
    pd = path_distance(params, n, e) if params else np.full(n.shape, np.nan)
    settle = float(scn.metrics.settle_s)
    s = t >= settle
    changes = []
    for at, dw in wind_changes(scn):
        w = (t >= at) & (t <= at + POST_CHANGE_WINDOW_S)
        changes.append({"at_s": at, "dw_mps": dw, "max_abs_xt_m": _max_abs(xt[w]),
                        "window_complete": bool(t.size and t[-1] >= at + POST_CHANGE_WINDOW_S)})
    post = [c["max_abs_xt_m"] for c in changes if math.isfinite(c["max_abs_xt_m"])]
    return {
        "rows": int(t.size), "sim_duration_s": float(t[-1]) if t.size else 0.0,
        "settle_s": settle, "settled_rows": int(s.sum()),
        "rms_settled_m": _rms(xt[s]), "max_settled_m": _max_abs(xt[s]),
        "rms_all_m": _rms(xt),
        "path_dist_rms_settled_m": _rms(pd[s]), "path_dist_max_settled_m": _max_abs(pd[s]),
        "xtrack_diff_max_m": diff,
        "bank_step_deg": _bank_step(bank), "bank_step_settled_deg": _bank_step(bank[s]),
        "wind_changes": changes, "post_change_max_m": max(post) if post else None,
        "est_pos_err_rms_m": _rms(np.hypot(np.asarray(columns["est_north_m"]) - n,
                                           np.asarray(columns["est_east_m"]) - e)),
    }


def fly(task: dict[str, Any]) -> dict[str, Any]:
    """Worker: load, simulate, analyse one run. Never raises (a failure is a record)."""
    logging.getLogger().setLevel(logging.ERROR)
    from harness.metrics import compute_metrics
    from harness.runner import RunOptions, simulate
    from harness.scenario import load_scenario

    rec = {k: task[k] for k in ("mission", "file", "controller", "knowledge", "seed", "overrides")}
    t0 = time.perf_counter()
    try:
        scn = load_scenario(task["file"], task["overrides"])
        result = simulate(scn, options=RunOptions(progress=False))
        rec.update(analyse(result.columns, result.path, scn))
        m = compute_metrics(result)
        rec["harness_rms_settled_m"] = m["xtrack_rms_settled_m"]
        rec["harness_bank_step_deg"] = m["bank_ref_step_mean_deg"]
        rec["completed"], rec["failure"] = bool(result.completed), result.failure
    except Exception as exc:  # noqa: BLE001 - a crashing run is a row
        rec["completed"], rec["failure"] = False, f"{type(exc).__name__}: {exc}"
    rec["wall_s"] = time.perf_counter() - t0
    rec["cached"] = False
    return rec


# --------------------------------------------------------------------------- cache
def git_blob_hash(data: bytes) -> str:
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def source_files(root: Path) -> list[str]:
    dirs = ["harness", "controllers", "aircraft"]
    try:
        out = subprocess.run(["git", "-C", str(root), "ls-files", "-co", "--exclude-standard", "--", *dirs],
                             check=True, capture_output=True, text=True).stdout.split("\n")
        files = [f for f in out if f]
    except (OSError, subprocess.CalledProcessError):
        files = [str(p.relative_to(root)) for d in dirs for p in (root / d).rglob("*")
                 if p.is_file() and "__pycache__" not in p.parts and p.suffix not in (".pyc", ".so", ".o")]
    return sorted(f for f in files if (root / f).is_file())


def source_hash(root: Path, include_nmpc: bool) -> str:
    h = hashlib.sha256()
    for f in source_files(root):
        if not include_nmpc and f.startswith("controllers/guidance/nmpc/"):
            continue
        h.update(f"{f} {git_blob_hash((root / f).read_bytes())}\n".encode())
    try:
        import jsbsim

        h.update(f"jsbsim {jsbsim.__version__}\n".encode())
    except Exception:  # noqa: BLE001
        pass
    h.update(f"numpy {np.__version__} python {platform.python_version()} eval {EVAL_VERSION}\n".encode())
    return h.hexdigest()


def cache_dir() -> Path:
    return Path(os.environ.get("FW_NMPC_EVAL_CACHE", Path.home() / ".cache" / "fw-nmpc-eval"))


def run_key(resolved: dict[str, Any], src_hash: str) -> str:
    doc = json.dumps(resolved, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(f"{src_hash}\n{doc}".encode()).hexdigest()


def cache_get(key: str) -> dict[str, Any] | None:
    p = cache_dir() / key[:2] / f"{key}.json"
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None


def cache_put(key: str, rec: dict[str, Any]) -> None:
    d = cache_dir() / key[:2]
    d.mkdir(parents=True, exist_ok=True)
    tmp = d / f".{key}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(rec))
    os.replace(tmp, d / f"{key}.json")


# --------------------------------------------------------------------------- summary
def _med(xs: list[float | None]) -> float | None:
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return float(statistics.median(xs)) if xs else None


def _get(per: dict[str, Any], controller: str, key: str) -> Any:
    """``per[controller][key]``, None when either is missing."""
    return (per.get(controller) or {}).get(key)


def _ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or b == 0:
        return None
    return a / b


def summarise(runs: list[dict[str, Any]], missions: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Per mission and knowledge: medians over seeds per controller."""
    out: dict[str, Any] = {}
    for name, info in missions.items():
        out[name] = {"info": info, "by_knowledge": {}}
        for k in KNOWLEDGE:
            per: dict[str, Any] = {}
            for c in CONTROLLERS:
                rs = [r for r in runs if r["mission"] == name and r["knowledge"] == k and r["controller"] == c]
                if not rs:
                    continue
                per[c] = {"n": len(rs), "completed": all(r.get("completed") for r in rs),
                          "rms": _med([r.get("rms_settled_m") for r in rs]),
                          "rms_by_seed": {str(r["seed"]): r.get("rms_settled_m") for r in rs},
                          "max": _med([r.get("max_settled_m") for r in rs]),
                          "bank_step": _med([r.get("bank_step_deg") for r in rs]),
                          "bank_step_settled": _med([r.get("bank_step_settled_deg") for r in rs]),
                          "path_dist_rms": _med([r.get("path_dist_rms_settled_m") for r in rs]),
                          "post": _med([r.get("post_change_max_m") for r in rs]),
                          "xtrack_diff_max": max((r.get("xtrack_diff_max_m") or 0.0) for r in rs)}
            if per:
                out[name]["by_knowledge"][k] = per
    return out


def acceptance(summary: dict[str, Any]) -> dict[str, Any]:
    res: dict[str, Any] = {}
    for name, s in summary.items():
        info, est, tru = s["info"], s["by_knowledge"].get("estimated", {}), s["by_knowledge"].get("truth", {})
        crit: dict[str, Any] = {}
        g = _get
        n, l1, pf = g(est, "nmpc", "rms"), g(est, "l1", "rms"), g(est, "npfg", "rms")
        bases = [x for x in (l1, pf) if x is not None]
        if n is not None and bases:
            best = min(bases)
            floor = best < FLOOR_RMS_M
            lim = 1.1 if floor else 1.0
            crit["i"] = {"pass": n <= lim * best, "nmpc": n, "best_baseline": best, "ratio": n / best,
                         "limit": lim, "floor": floor}
        if info["wind_changes"]:
            a, b = g(est, "nmpc", "post"), g(est, "npfg", "post")
            if a is not None and b is not None:
                crit["ii"] = {"pass": a <= 1.5 * b, "nmpc": a, "npfg": b, "ratio": _ratio(a, b), "limit": 1.5}
        a, b = g(est, "nmpc", "bank_step"), g(est, "npfg", "bank_step")
        if a is not None and b is not None:
            crit["iii"] = {"pass": a <= 1.2 * b, "nmpc": a, "npfg": b, "ratio": _ratio(a, b), "limit": 1.2}
        if info["calm"] and info["kind"] == "circle" and 40.0 - 1e-9 <= (info["radius_m"] or 0) <= 120.0 + 1e-9:
            a = g(tru, "nmpc", "rms")
            if a is not None:
                crit["iv"] = {"pass": a <= 0.05, "nmpc_truth": a, "limit_m": 0.05}
        if name in ("box", "dubins_5wp") and n is not None and l1 is not None and pf is not None:
            crit["v"] = {"pass": n <= 0.3 * l1 and n <= 0.5 * pf, "nmpc": n, "l1": l1, "npfg": pf,
                         "ratio_l1": n / l1, "ratio_npfg": n / pf}
        done = all(v["completed"] for kk in s["by_knowledge"].values() for v in kk.values())
        res[name] = {"criteria": crit, "all_completed": done,
                     "pass": done and all(v["pass"] for v in crit.values())}
    return res


def _f(x: float | None, nd: int = 2) -> str:
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{x:.{nd}f}" if abs(x) >= 0.01 or x == 0 else f"{x:.3f}"


def render(summary: dict[str, Any], acc: dict[str, Any], config: dict[str, Any]) -> str:
    lines = ["# NMPC evaluation", "",
             f"Generated by `benchmarks/nmpc_evaluation.py` at {config['utc']} on commit {config['commit']}"
             f"{' (dirty tree)' if config['dirty'] else ''}; controllers {','.join(config['controllers'])}, seeds "
             f"{','.join(map(str, config['seeds']))}, overrides {config['sets'] or 'none'}. "
             f"{config['n_runs']} runs ({config['n_cached']} from the cache), {config['wall_s']:.0f} s wall.", "",
             "Settled RMS / max of the cross-track error recomputed from the true positions (m), medians over "
             "seeds; ratios are ratios of medians; bank step = mean |change of the bank reference| per guidance "
             "call over the whole run (deg; *settled*: over t >= settle_s only); post = max |e_t| in the 15 s "
             "after each wind change >= 5 m/s. `!` marks a mission with a run that did not complete.", ""]
    for k in KNOWLEDGE:
        rows = [(name, s["by_knowledge"][k]) for name, s in summary.items() if k in s["by_knowledge"]]
        if not rows:
            continue
        lines += [f"## {k} knowledge", "",
                  "| mission | NMPC | L1 | NPFG | NMPC / best | NMPC max | L1 max | NPFG max | bank step N / L / P "
                  "| N / P step | N / P step, settled | post N / L / P | N / P post | max e_t diff vs log |",
                  "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: | --- | ---: | ---: |"]
        for name, per in rows:
            def g(c: str, key: str, per=per) -> Any:
                return _get(per, c, key)

            best = min([x for x in (g("l1", "rms"), g("npfg", "rms")) if x is not None], default=None)
            bad = "" if all(v["completed"] for v in per.values()) else " !"
            post = " / ".join(_f(g(c, "post")) for c in CONTROLLERS) if g("nmpc", "post") is not None else "-"
            diff = max((v["xtrack_diff_max"] for v in per.values()), default=0.0)
            lines.append(
                f"| `{name}`{bad} | {_f(g('nmpc', 'rms'))} | {_f(g('l1', 'rms'))} | {_f(g('npfg', 'rms'))} | "
                f"{_f(_ratio(g('nmpc', 'rms'), best))} | {_f(g('nmpc', 'max'))} | {_f(g('l1', 'max'))} | "
                f"{_f(g('npfg', 'max'))} | {' / '.join(_f(g(c, 'bank_step')) for c in CONTROLLERS)} | "
                f"{_f(_ratio(g('nmpc', 'bank_step'), g('npfg', 'bank_step')))} | "
                f"{_f(_ratio(g('nmpc', 'bank_step_settled'), g('npfg', 'bank_step_settled')))} | {post} | "
                f"{_f(_ratio(g('nmpc', 'post'), g('npfg', 'post'))) if post != '-' else '-'} | "
                f"{diff:.1e} |")
        lines.append("")
    lines += ["## ACCEPTANCE (issue 20)", "",
              "(i) estimated: NMPC RMS <= 1.0x min(L1, NPFG), 1.1x on navigation-floor missions (best "
              f"baseline < {FLOOR_RMS_M} m); (ii) post-change max <= 1.5x NPFG; (iii) bank step <= 1.2x NPFG; "
              "(iv) truth, calm circles 40-120 m: RMS <= 0.05 m; (v) `box`, `dubins_5wp`: <= 0.3x L1 and "
              "<= 0.5x NPFG. `-`: criterion does not apply.", "",
              "| mission | (i) RMS | (ii) post-change | (iii) bank step | (iv) calm circle, truth | (v) box/dubins | "
              "verdict |", "| --- | --- | --- | --- | --- | --- | --- |"]
    n_pass = 0
    for name, a in acc.items():
        c = a["criteria"]
        cell = {}
        if "i" in c:
            cell["i"] = f"{'PASS' if c['i']['pass'] else 'FAIL'} {c['i']['ratio']:.3f}x (<= {c['i']['limit']:.1f}" \
                        f"{', floor' if c['i']['floor'] else ''})"
        for key in ("ii", "iii"):
            if key in c:
                verdict = "PASS" if c[key]["pass"] else "FAIL"
                cell[key] = f"{verdict} {_f(c[key]['ratio'], 3)}x ({_f(c[key]['nmpc'])} vs {_f(c[key]['npfg'])})"
        if "iv" in c:
            cell["iv"] = f"{'PASS' if c['iv']['pass'] else 'FAIL'} {c['iv']['nmpc_truth']:.3f} m"
        if "v" in c:
            cell["v"] = f"{'PASS' if c['v']['pass'] else 'FAIL'} {c['v']['ratio_l1']:.2f}x L1, " \
                        f"{c['v']['ratio_npfg']:.2f}x NPFG"
        verdict = "PASS" if a["pass"] else ("FAIL" if a["all_completed"] else "FAIL (incomplete run)")
        n_pass += a["pass"]
        lines.append(f"| `{name}` | " + " | ".join(cell.get(k, "-") for k in ("i", "ii", "iii", "iv", "v"))
                     + f" | **{verdict}** |")
    lines += ["", f"{n_pass} of {len(acc)} missions pass every applicable criterion.", ""]
    if config["skipped"]:
        lines += [f"Skipped (wind above {MAX_WIND_RATIO}x the airspeed): {', '.join(config['skipped'])}.", ""]
    return "\n".join(lines)


# --------------------------------------------------------------------------- main
CSV_FIELDS = ["mission", "controller", "knowledge", "seed", "completed", "failure", "cached", "rms_settled_m",
              "max_settled_m", "rms_all_m", "path_dist_rms_settled_m", "path_dist_max_settled_m",
              "harness_rms_settled_m", "xtrack_diff_max_m", "bank_step_deg", "bank_step_settled_deg",
              "harness_bank_step_deg", "post_change_max_m", "wind_changes", "est_pos_err_rms_m", "rows",
              "sim_duration_s", "settle_s", "wall_s", "overrides", "file"]


def rerender(results_json: Path, out: Path | None) -> int:
    """The summary, acceptance and table of an earlier run's ``results.json`` (current rules)."""
    doc = json.loads(results_json.read_text())
    missions = {n: {**m, "wind_changes": [tuple(c) for c in m["wind_changes"]]} for n, m in doc["missions"].items()}
    summary = summarise(doc["runs"], missions)
    acc = acceptance(summary)
    text = render(summary, acc, doc["config"])
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "results.json").write_text(json.dumps({**doc, "summary": summary, "acceptance": acc}, indent=1,
                                                     default=str))
        (out / "table.md").write_text(text)
    print(text)
    return 0


def _git(root: Path, *args: str) -> str:
    try:
        return subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True,
                              text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--missions", action="append", default=[], metavar="GLOB",
                    help="mission file stems or paths to fly (glob, repeatable or comma-separated; default all)")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--seeds", default="0,1,2,3,4,5,6,7,8,9")
    ap.add_argument("--knowledge", default=",".join(KNOWLEDGE))
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="[CTRL:]KEY=VALUE")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="write results.json, results.csv, table.md here")
    ap.add_argument("--no-cache", action="store_true", help="neither read nor write the baseline cache")
    ap.add_argument("--cache-nmpc", action="store_true", help="also cache NMPC runs (keyed on the NMPC's code too)")
    ap.add_argument("--list", action="store_true", help="list the missions and exit")
    ap.add_argument("--render", type=Path, metavar="RESULTS_JSON",
                    help="re-make the summary, acceptance and table.md (into --out) from an earlier results.json; "
                         "flies nothing")
    args = ap.parse_args(argv)
    if args.render is not None:
        return rerender(args.render, args.out)

    from harness.mission.builder import path_for_scenario
    from harness.scenario import ScenarioError, load_scenario

    logging.basicConfig(level=logging.ERROR)
    patterns = [p for m in args.missions for p in m.split(",") if p]
    controllers = [c for c in args.controllers.split(",") if c]
    seeds = [int(s) for s in args.seeds.split(",") if s]
    knowledge = [k for k in args.knowledge.split(",") if k]
    common, per = split_overrides(args.sets)
    root = repo_root()
    t_start = time.perf_counter()
    src = {False: source_hash(root, False), True: source_hash(root, True)}

    missions: dict[str, dict[str, Any]] = {}
    skipped: list[str] = []
    tasks, runs = [], []
    for f in mission_files(patterns):
        try:
            base = load_scenario(f, common)
        except ScenarioError as e:
            print(f"bad mission {f}: {e}", file=sys.stderr)
            return 2
        name = f.stem
        if max_wind_mps(base) > MAX_WIND_RATIO * base.setpoints.airspeed_mps:
            skipped.append(name)
            continue
        path = path_for_scenario(base)
        kinds = {segment_params(s)["kind"] for s in path.segments}
        missions[name] = {"file": str(f), "kind": path.kind, "lines_only": kinds == {"line"},
                          "calm": is_calm(base), "wind_changes": wind_changes(base),
                          "radius_m": getattr(base.mission, "radius_m", None),
                          "shipped": not f.is_relative_to(MISSIONS_DIR)}
        if args.list:
            print(f"{name:40s} {path.kind:9s} {base.duration_s:5.0f} s  {base.description[:70]}")
            continue
        for k in knowledge:
            for c in controllers:
                for s in seeds:
                    ov = run_overrides(c, k, s, common, per)
                    task = {"mission": name, "file": str(f), "controller": c, "knowledge": k, "seed": s,
                            "overrides": ov, "duration": base.duration_s}
                    use_cache = not args.no_cache and (c != "nmpc" or args.cache_nmpc)
                    if use_cache:
                        scn = load_scenario(f, ov)
                        task["key"] = run_key(scn.resolved_dict(), src[c == "nmpc"])
                        hit = cache_get(task["key"])
                        if hit is not None and hit.get("completed") is not None:
                            hit.update(cached=True, overrides=ov)
                            runs.append(hit)
                            continue
                    tasks.append(task)
    if args.list:
        return 0
    # longest first (the NMPC is ~8x slower than the baselines)
    tasks.sort(key=lambda t: -t["duration"] * (8 if t["controller"] == "nmpc" else 1))
    total = len(tasks) + len(runs)
    print(f"{len(missions)} missions, {total} runs: {len(runs)} cached, {len(tasks)} to fly on {args.jobs} "
          f"worker(s)", flush=True)

    def done(task: dict[str, Any], rec: dict[str, Any]) -> None:
        runs.append(rec)
        if "key" in task and rec.get("rows"):  # simulate ran: deterministic, worth keeping
            cache_put(task["key"], rec)
        print(f"[{len(runs)}/{total}] {rec['mission']} {rec['controller']} {rec['knowledge']} seed {rec['seed']}: "
              f"rms {_f(rec.get('rms_settled_m'))} m, step {_f(rec.get('bank_step_deg'))} deg"
              f"{'' if rec.get('completed') else ' FAILED: ' + str(rec.get('failure'))} ({rec['wall_s']:.1f} s)",
              flush=True)

    if args.jobs <= 1:
        for t in tasks:
            done(t, fly(t))
    else:
        ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
        with ProcessPoolExecutor(max_workers=args.jobs, mp_context=ctx) as pool:
            futs = {pool.submit(fly, t): t for t in tasks}
            for fut in as_completed(futs):
                done(futs[fut], fut.result())

    wall = time.perf_counter() - t_start
    order = {n: i for i, n in enumerate(missions)}
    runs.sort(key=lambda r: (order.get(r["mission"], 1e9), KNOWLEDGE.index(r["knowledge"]),
                             CONTROLLERS.index(r["controller"]) if r["controller"] in CONTROLLERS else 9, r["seed"]))
    summary = summarise(runs, missions)
    acc = acceptance(summary)
    config = {"utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
              "commit": _git(root, "rev-parse", "--short", "HEAD"),
              "dirty": bool(_git(root, "status", "--porcelain", "--", "harness", "controllers", "aircraft")),
              "repo": str(root), "controllers": controllers, "seeds": seeds, "knowledge": knowledge,
              "sets": args.sets, "n_runs": len(runs), "n_cached": sum(bool(r.get("cached")) for r in runs),
              "wall_s": wall, "skipped": skipped, "eval_version": EVAL_VERSION,
              "floor_rms_m": FLOOR_RMS_M, "source_hash_baselines": src[False], "source_hash_all": src[True]}
    text = render(summary, acc, config)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "results.json").write_text(json.dumps(
            {"config": config, "missions": missions, "runs": runs, "summary": summary, "acceptance": acc},
            indent=1, default=str))
        with open(args.out / "results.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=CSV_FIELDS, extrasaction="ignore")
            w.writeheader()
            for r in runs:
                row = dict(r)
                row["wind_changes"] = ";".join(f"{c['at_s']:g}s:{c['dw_mps']:.1f}mps:{c['max_abs_xt_m']:.3f}m"
                                               for c in r.get("wind_changes") or [])
                row["overrides"] = " ".join(r.get("overrides") or [])
                w.writerow(row)
        (args.out / "table.md").write_text(text)
    print(text)
    worst = max((r.get("xtrack_diff_max_m") or 0.0 for r in runs), default=0.0)
    print(f"largest |recomputed - logged| cross-track over all runs: {worst:.2e} m; wall {wall:.0f} s")
    if args.out is not None:
        print(f"wrote {args.out}/results.json, results.csv, table.md")
    return 0 if all(r.get("completed") for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())

"""Campaign statistics: ``summary.json`` and ``summary.md`` (definitions in docs/campaigns.md).

- **Groups**: per scenario, condition (the varied values; seeds pooled) and controller, and
  pooled over all conditions per scenario and controller: run counts by status and, for
  each summary metric over the *completed* runs, the median, quartiles (IQR = q75 - q25),
  95th percentile (linear interpolation) and maximum. A metric that a run lists in
  ``no_data`` does not count.
- **Paired comparisons**: for every pair of controllers (a, b) in the campaign's order,
  per scenario and over all scenarios, the runs of a and b with the same scenario,
  condition and seed that both completed. Per metric: the median of the ratios a/b
  (pairs with b = 0 are left out and counted), its 95 % percentile-bootstrap confidence
  interval (resampling pairs, fixed generator seed, :data:`BOOTSTRAP_RESAMPLES`
  resamples) and the two-sided Wilcoxon signed-rank p-value of the differences a - b
  (:func:`scipy.stats.wilcoxon`, zero differences dropped; ``None`` when every difference
  is zero). A ratio below 1 means a has the smaller error.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

#: The metrics summarised (settled cross-track error, metres).
SUMMARY_METRICS: tuple[str, ...] = ("xtrack_rms_settled_m", "xtrack_max_settled_m")
BOOTSTRAP_RESAMPLES: int = 2000
BOOTSTRAP_SEED: int = 0
CONFIDENCE: float = 0.95
ALL = "all"


def metric_values(df: pd.DataFrame, metric: str) -> np.ndarray:
    """The metric per row as floats: NaN unless the run completed and the metric had data."""
    vals = df[metric].astype("float64").to_numpy(na_value=np.nan).copy()
    ok = (df["status"] == "completed").to_numpy(dtype=bool, na_value=False).copy()
    if "no_data" in df:
        nod = df["no_data"].fillna("").astype(str).to_numpy()
        ok &= np.array([metric not in s.split(";") for s in nod], dtype=bool)
    vals[~ok] = np.nan
    return vals


def describe(values: np.ndarray) -> dict[str, Any]:
    """``n, median, q25, q75, iqr, p95, max`` of the finite values (``None`` when there are none)."""
    v = values[np.isfinite(values)]
    if not v.size:
        return {"n": 0, "median": None, "q25": None, "q75": None, "iqr": None, "p95": None, "max": None}
    q25, med, q75, p95 = (float(x) for x in np.percentile(v, [25, 50, 75, 95]))
    return {"n": int(v.size), "median": med, "q25": q25, "q75": q75, "iqr": q75 - q25, "p95": p95,
            "max": float(np.max(v))}


def _counts(status: pd.Series) -> dict[str, int]:
    return {s: int((status == s).sum()) for s in ("completed", "failed", "interrupted")}


def _metric_table(df: pd.DataFrame, metrics: Sequence[str]) -> dict[str, np.ndarray]:
    """:func:`metric_values` of every metric, by metric."""
    return {m: metric_values(df, m) for m in metrics}


def group_stats(df: pd.DataFrame, conditions: pd.Series, metrics: Sequence[str] = SUMMARY_METRICS,
                *, pooled: bool = False, values: Mapping[str, np.ndarray] | None = None) -> list[dict[str, Any]]:
    """Statistics per (scenario, condition, controller), or per (scenario, controller) when
    ``pooled``; groups in order of first appearance. ``values``: the :func:`metric_values`
    of ``df`` by metric, when the caller has them already."""
    keys = ["scenario", "controller"] if pooled else ["scenario", "_condition", "controller"]
    work = df.assign(_condition=conditions.to_numpy())
    values = _metric_table(df, metrics) if values is None else values
    out = []
    for key, idx in work.groupby(keys, sort=False).indices.items():
        g = dict(zip(keys, key))
        entry: dict[str, Any] = {"scenario": g["scenario"]}
        if not pooled:
            entry["condition"] = g["_condition"]
        entry["controller"] = g["controller"]
        entry["runs"] = len(idx)
        entry.update(_counts(work["status"].iloc[idx]))
        entry["metrics"] = {m: describe(values[m][idx]) for m in metrics}
        out.append(entry)
    return out


def bootstrap_median_ci(x: np.ndarray, *, resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED,
                        confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of the median of ``x``."""
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(resamples, x.size))
    meds = np.median(x[idx], axis=1)
    a = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(meds, [a, 1.0 - a])
    return float(lo), float(hi)


#: Up to this many non-zero differences without ties the Wilcoxon p-value is exact; beyond,
#: or with tied magnitudes, the normal approximation (with tie correction) is used.
WILCOXON_EXACT_MAX_N: int = 50


def wilcoxon_p(diff: np.ndarray) -> float | None:
    """Two-sided Wilcoxon signed-rank p-value of paired differences (zeros dropped; exact
    distribution for small untied samples, else the normal approximation: deterministic)."""
    d = diff[diff != 0.0]
    if not d.size:
        return None
    exact = d.size <= WILCOXON_EXACT_MAX_N and np.unique(np.abs(d)).size == d.size
    return float(sps.wilcoxon(d, alternative="two-sided", method="exact" if exact else "asymptotic").pvalue)


def paired_comparison(a: np.ndarray, b: np.ndarray) -> dict[str, Any]:
    """Paired comparison of two aligned arrays (NaN pairs are not pairs)."""
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    pos = b > 0.0
    ratio = a[pos] / b[pos]
    out: dict[str, Any] = {"n_pairs": int(a.size), "excluded_zero_denominator": int(np.count_nonzero(~pos)),
                           "a_lower": int(np.count_nonzero(a < b)), "b_lower": int(np.count_nonzero(b < a)),
                           "ties": int(np.count_nonzero(a == b)),
                           "median_a": float(np.median(a)) if a.size else None,
                           "median_b": float(np.median(b)) if b.size else None,
                           "median_ratio": None, "ci95_low": None, "ci95_high": None,
                           "wilcoxon_p": wilcoxon_p(a - b) if a.size else None}
    if ratio.size:
        out["median_ratio"] = float(np.median(ratio))
        out["ci95_low"], out["ci95_high"] = bootstrap_median_ci(ratio)
    return out


def paired_stats(df: pd.DataFrame, conditions: pd.Series, controllers: Sequence[str],
                 metrics: Sequence[str] = SUMMARY_METRICS, *,
                 values: Mapping[str, np.ndarray] | None = None) -> list[dict[str, Any]]:
    """Every controller pair, per scenario and over all scenarios (``scenario: "all"``).
    ``values``: the :func:`metric_values` of ``df`` by metric, when the caller has them already."""
    work = df.assign(_condition=conditions.to_numpy())
    values = _metric_table(df, metrics) if values is None else values
    for m in metrics:
        work[f"_v_{m}"] = values[m]
    key = ["scenario", "_condition", "seed"]
    scenarios = list(dict.fromkeys(work["scenario"]))
    out = []
    for ca, cb in itertools.combinations(controllers, 2):
        left = work[work["controller"] == ca].set_index(key)
        right = work[work["controller"] == cb].set_index(key)
        joined = left.add_suffix("_a").join(right.add_suffix("_b"), how="inner")
        for scn in [*scenarios, ALL] if len(scenarios) > 1 else scenarios:
            part = joined if scn == ALL else joined[joined.index.get_level_values("scenario") == scn]
            for m in metrics:
                res = paired_comparison(part[f"_v_{m}_a"].to_numpy(dtype=float),
                                        part[f"_v_{m}_b"].to_numpy(dtype=float))
                out.append({"scenario": scn, "a": ca, "b": cb, "metric": m, **res})
    return out


def summarize(df: pd.DataFrame, conditions: pd.Series, controllers: Sequence[str], *, campaign: str,
              metrics: Sequence[str] = SUMMARY_METRICS, extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``summary.json`` document."""
    doc: dict[str, Any] = {"campaign": campaign, "runs": len(df), **_counts(df["status"]),
                           "metrics": list(metrics), "controllers": list(controllers)}
    doc.update(extra or {})
    values = _metric_table(df, metrics)
    doc["pooled"] = group_stats(df, conditions, metrics, pooled=True, values=values)
    doc["groups"] = group_stats(df, conditions, metrics, values=values)
    doc["paired"] = paired_stats(df, conditions, controllers, metrics, values=values)
    bad = df[df["status"] != "completed"]
    doc["not_completed"] = [{"run_id": r.run_id, "scenario": r.scenario, "controller": r.controller,
                             "status": r.status, "failure": None if pd.isna(r.failure) else str(r.failure)}
                            for r in bad.itertuples()]
    return doc


# --------------------------------------------------------------------------- markdown
def number_text(v: float | None, fmt: str = ".3f") -> str:
    """A number for a table (``fmt``), ``n/a`` for a missing or NaN one."""
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def _p(v: float | None) -> str:
    if v is None:
        return "n/a"
    return f"{v:.2e}" if v < 1e-3 else f"{v:.3f}"


def summary_markdown(doc: Mapping[str, Any], *, max_failures: int = 50) -> str:
    """``summary.md`` from the ``summary.json`` document."""
    lines = [f"# Campaign {doc['campaign']}", "",
             (f"{doc['runs']} runs: {doc['completed']} completed, {doc['failed']} failed, "
              f"{doc['interrupted']} interrupted.")]
    if doc.get("wall_time_s") is not None:
        n_att = len(doc.get("attempts_wall_time_s") or [1])
        lines[-1] += f" Wall time {doc['wall_time_s']:.1f} s" + (f" over {n_att} attempts." if n_att > 1 else ".")
    if doc.get("collapsed_runs"):
        lines += ["", (f"{doc['collapsed_runs']} further combinations of the grid fly what one of these runs flies "
                       "(e.g. a calm wind from every direction): flown once, counted once.")]
    lines += ["", "Metrics in metres over completed runs; definitions in docs/campaigns.md.", ""]
    lines += ["## Paired comparisons", "",
              "Same scenario, condition and seed, both completed. Ratio a/b < 1: a has the smaller error.", "",
              "| scenario | a | b | metric | pairs | median a | median b | median ratio a/b | 95 % CI | a lower "
              "| b lower | Wilcoxon p |",
              "| --- | --- | --- | --- | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: |"]
    for p in doc["paired"]:
        ci = "n/a" if p["ci95_low"] is None else f"[{p['ci95_low']:.3f}, {p['ci95_high']:.3f}]"
        lines.append(f"| {p['scenario']} | {p['a']} | {p['b']} | {p['metric']} | {p['n_pairs']} | "
                     f"{number_text(p['median_a'])} | {number_text(p['median_b'])} | "
                     f"{number_text(p['median_ratio'])} | {ci} | "
                     f"{p['a_lower']} | {p['b_lower']} | {_p(p['wilcoxon_p'])} |")
    for title, key, with_cond in (("All conditions", "pooled", False), ("Per condition", "groups", True)):
        lines += ["", f"## {title}", ""]
        head = ("| scenario | " + ("condition | " if with_cond else "")
                + "controller | runs | failed | interrupted | metric | n | median | IQR | p95 | max |")
        lines += [head, "| " + " | ".join("---" for _ in head.strip("|").split("|")) + " |"]
        for g in doc[key]:
            for m, s in g["metrics"].items():
                cond = f"{g['condition']} | " if with_cond else ""
                lines.append(f"| {g['scenario']} | {cond}{g['controller']} | {g['runs']} | {g['failed']} | "
                             f"{g['interrupted']} | {m} | {s['n']} | {number_text(s['median'])} | "
                             f"{number_text(s['iqr'])} | "
                             f"{number_text(s['p95'])} | {number_text(s['max'])} |")
    if doc["not_completed"]:
        lines += ["", "## Runs not completed", "", "| run_id | scenario | controller | status | reason |",
                  "| --- | --- | --- | --- | --- |"]
        for r in doc["not_completed"][:max_failures]:
            reason = (r["failure"] or "").replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {r['run_id']} | {r['scenario']} | {r['controller']} | {r['status']} | {reason} |")
        if len(doc["not_completed"]) > max_failures:
            lines.append(f"\n... and {len(doc['not_completed']) - max_failures} more (summary.json, runs.csv).")
    return "\n".join(lines) + "\n"

"""Campaign statistics: group statistics and paired comparisons against direct numpy and
scipy computations, on tables built like ``runs.parquet``."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from harness.campaign import stats
from harness.campaign.stats import (
    bootstrap_median_ci,
    describe,
    group_stats,
    metric_values,
    paired_comparison,
    paired_stats,
    summarize,
    summary_markdown,
    wilcoxon_p,
)


def _table(n_seeds: int = 12, seed: int = 0) -> tuple[pd.DataFrame, pd.Series]:
    """Two scenarios x two conditions x n seeds x controllers a, b; b about twice a."""
    rng = np.random.default_rng(seed)
    rows = []
    for scn in ("s1", "s2"):
        for cond in ("w=0", "w=8"):
            for s in range(n_seeds):
                base = rng.uniform(1.0, 2.0)
                for c, f in (("a", 1.0), ("b", 2.0 + rng.normal(0, 0.1))):
                    rows.append({"run_id": f"{scn}{cond}{s}{c}", "scenario": scn, "controller": c, "seed": s,
                                 "status": "completed", "cond": cond, "xtrack_rms_settled_m": base * f,
                                 "xtrack_max_settled_m": 3 * base * f, "no_data": ""})
    df = pd.DataFrame(rows)
    return df.drop(columns="cond"), df["cond"]


def test_describe_matches_numpy() -> None:
    v = np.array([3.0, 1.0, np.nan, 2.0, 10.0])
    d = describe(v)
    fin = v[np.isfinite(v)]
    assert d["n"] == 4 and d["median"] == np.median(fin) and d["max"] == 10.0
    assert d["iqr"] == pytest.approx(np.percentile(fin, 75) - np.percentile(fin, 25))
    assert d["p95"] == pytest.approx(np.percentile(fin, 95))
    assert describe(np.array([np.nan]))["median"] is None


def test_metric_values_skip_failed_and_no_data_runs() -> None:
    df = pd.DataFrame({"status": ["completed", "failed", "completed", "interrupted"],
                       "m": [1.0, 2.0, 0.0, None], "no_data": ["", "", "x;m", ""]})
    v = metric_values(df, "m")
    assert v[0] == 1.0 and np.isnan(v[1:]).all()


def test_groups_per_condition_and_pooled() -> None:
    df, cond = _table()
    groups = group_stats(df, cond)
    assert len(groups) == 2 * 2 * 2
    g = groups[0]
    assert (g["scenario"], g["condition"], g["controller"], g["runs"], g["completed"]) == ("s1", "w=0", "a", 12, 12)
    sel = (df["scenario"] == "s1") & (cond == "w=0") & (df["controller"] == "a")
    assert g["metrics"]["xtrack_rms_settled_m"]["median"] == np.median(df.loc[sel, "xtrack_rms_settled_m"])
    pooled = group_stats(df, cond, pooled=True)
    assert [(p["scenario"], p["controller"], p["runs"]) for p in pooled] == [
        ("s1", "a", 24), ("s1", "b", 24), ("s2", "a", 24), ("s2", "b", 24)]


def test_paired_comparison_definitions() -> None:
    a = np.array([1.0, 2.0, 3.0, 4.0, np.nan, 5.0, 1.0])
    b = np.array([2.0, 4.1, 5.0, 9.5, 1.0, 0.0, 1.0])
    res = paired_comparison(a, b)
    ok = np.isfinite(a) & np.isfinite(b)
    assert res["n_pairs"] == 6 and res["excluded_zero_denominator"] == 1
    assert res["median_ratio"] == np.median(a[ok][b[ok] > 0] / b[ok][b[ok] > 0])
    assert res["a_lower"] == 4 and res["b_lower"] == 1 and res["ties"] == 1
    d = (a - b)[ok]
    assert res["wilcoxon_p"] == pytest.approx(sps.wilcoxon(d[d != 0], method="exact").pvalue)
    assert res["ci95_low"] <= res["median_ratio"] <= res["ci95_high"]


def test_bootstrap_ci_is_deterministic_and_covers_the_median() -> None:
    x = np.random.default_rng(3).lognormal(0.0, 0.5, 40)
    lo, hi = bootstrap_median_ci(x)
    assert (lo, hi) == bootstrap_median_ci(x)
    assert lo < np.median(x) < hi and hi - lo < 1.0


def test_wilcoxon_edge_cases() -> None:
    assert wilcoxon_p(np.zeros(5)) is None
    d = np.random.default_rng(1).normal(0.5, 1.0, 200)  # large sample: normal approximation
    assert wilcoxon_p(d) == pytest.approx(sps.wilcoxon(d, method="asymptotic").pvalue)


def test_paired_stats_pairs_same_condition_and_seed() -> None:
    df, cond = _table()
    res = paired_stats(df, cond, ["a", "b"])
    assert {(r["scenario"], r["metric"]) for r in res} == {(s, m) for s in ("s1", "s2", "all")
                                                          for m in ("xtrack_rms_settled_m", "xtrack_max_settled_m")}
    allp = next(r for r in res if r["scenario"] == "all" and r["metric"] == "xtrack_rms_settled_m")
    assert allp["n_pairs"] == 48 and allp["a_lower"] == 48
    assert 0.45 < allp["median_ratio"] < 0.55 and allp["ci95_high"] < 0.6
    assert allp["wilcoxon_p"] < 1e-6
    # a failed run of b removes exactly its pair
    lost = (df["controller"] == "b") & (df["seed"] == 0) & (df["scenario"] == "s1") & (cond == "w=0")
    df.loc[lost, "status"] = "failed"
    allp2 = next(r for r in paired_stats(df, cond, ["a", "b"]) if r["scenario"] == "all"
                 and r["metric"] == "xtrack_rms_settled_m")
    assert allp2["n_pairs"] == 47


def test_summary_document_and_markdown() -> None:
    df, cond = _table(n_seeds=3)
    df["failure"] = None
    df.loc[0, ["status", "failure"]] = ["failed", "plant diverged at t=3.00 s: bank 90 deg (upset)"]
    doc = summarize(df, cond, ["a", "b"], campaign="t")
    assert (doc["runs"], doc["completed"], doc["failed"], doc["interrupted"]) == (24, 23, 1, 0)
    assert doc["not_completed"][0]["failure"].startswith("plant diverged")
    md = summary_markdown(doc)
    assert "# Campaign t" in md and "| all | a | b | xtrack_rms_settled_m | 11 |" in md
    assert "## Runs not completed" in md and "plant diverged" in md


def test_summary_reads_each_metric_once_and_equals_the_parts(monkeypatch: pytest.MonkeyPatch) -> None:
    """``summarize`` computes each metric's values once and hands them to the group and paired
    statistics: the same numbers as each computed on its own."""
    df, cond = _table(n_seeds=5, seed=3)
    df["failure"] = None
    df.loc[[1, 6], ["status", "failure"]] = ["failed", "plant diverged"]
    df.loc[[2, 9], "no_data"] = "xtrack_max_settled_m"
    calls: list[str] = []
    real = stats.metric_values

    def counting(frame: pd.DataFrame, metric: str) -> np.ndarray:
        calls.append(metric)
        return real(frame, metric)

    monkeypatch.setattr(stats, "metric_values", counting)
    doc = summarize(df, cond, ["a", "b"], campaign="t")
    assert sorted(calls) == sorted(stats.SUMMARY_METRICS)
    assert doc["pooled"] == group_stats(df, cond, pooled=True)
    assert doc["groups"] == group_stats(df, cond)
    assert doc["paired"] == paired_stats(df, cond, ["a", "b"])
    n = {m: sum(g["metrics"][m]["n"] for g in doc["pooled"]) for m in stats.SUMMARY_METRICS}
    assert n == {"xtrack_rms_settled_m": len(df) - 2, "xtrack_max_settled_m": len(df) - 4}  # failed, no data

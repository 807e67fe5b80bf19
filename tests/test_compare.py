"""Comparison outputs: compare.json/md/png/rrd, best marking, text summaries."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from rerun.chunk import RrdReader

from harness.compare import (
    COMPARE_ARTIFACTS,
    KEY_METRICS,
    best_controllers,
    comparison_markdown,
    comparison_text,
    format_summary,
    metric_value,
    run_comparison,
    write_comparison,
)
from harness.metrics import compute_metrics
from harness.outputs import OutputExistsError
from harness.scenario import validate_scenario

from support import check_run_dir
from test_metrics import circle_run


@pytest.fixture(scope="module")
def results() -> dict:
    # nmpc settles 1 m off the path, l1 3 m off: nmpc is better on every cross-track metric
    nmpc = circle_run(duration_s=30.0, offset_before_m=4.0, offset_after_m=1.0)
    l1 = circle_run(duration_s=30.0, offset_before_m=6.0, offset_after_m=3.0, controller="l1",
                    horizons=False, wall_time_s=0.1)
    return {"nmpc": (nmpc, compute_metrics(nmpc)), "l1": (l1, compute_metrics(l1))}


@pytest.fixture(scope="module")
def compare_dir(results: dict, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("cmp")
    return out, write_comparison(results, out)


def test_all_files_written(compare_dir: tuple[Path, dict]) -> None:
    out, _ = compare_dir
    for name in COMPARE_ARTIFACTS:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name


def test_json_holds_metrics_per_controller_and_best(compare_dir: tuple[Path, dict], results: dict) -> None:
    out, doc = compare_dir
    stored = json.loads((out / "compare.json").read_text())
    assert stored == doc
    assert stored["controllers"] == ["nmpc", "l1"]
    assert stored["metrics"]["l1"] == results["l1"][1]
    assert stored["best"]["xtrack_rms_settled_m"] == ["nmpc"]
    assert stored["best"]["realtime_factor"] == ["l1"]  # 0.1 s wall vs 0.5 s
    assert "alt_err_rms_m" not in stored["best"]  # identical for both: no best
    assert stored["best"]["solve_ms.mean"] == ["nmpc"]  # l1 has no solve times: not ranked


def test_markdown_table_marks_best(compare_dir: tuple[Path, dict]) -> None:
    out, _ = compare_dir
    md = (out / "compare.md").read_text()
    assert "| metric | nmpc | l1 |" in md
    row = next(line for line in md.splitlines() if line.startswith("| cross-track rms, settled [m]"))
    assert row == "| cross-track rms, settled [m] | **1.00** | 3.00 |"
    solve = next(line for line in md.splitlines() if line.startswith("| solve time mean"))
    assert solve.endswith("| n/a |")
    table = [line for line in md.splitlines() if line.startswith("| ")]
    assert len(table) == len(KEY_METRICS) + 5  # header, rule, status, guidance knew, guidance gains
    assert "| guidance knew | truth | truth |" in md
    assert "| guidance gains | - | - |" in md  # these synthetic runs carry no gains


def test_rrd_has_both_prefixes(compare_dir: tuple[Path, dict]) -> None:
    out, _ = compare_dir
    ents = {c.entity_path for c in RrdReader(out / "compare.rrd").stream().to_chunks()}
    assert {"/nmpc/errors/xtrack_m", "/l1/errors/xtrack_m", "/nmpc/world/nmpc/horizon"} <= ents


def test_text_table_and_summary(results: dict) -> None:
    by = {c: m for c, (_, m) in results.items()}
    text = comparison_text(by)
    line = next(x for x in text.splitlines() if x.startswith("cross-track rms, settled"))
    assert line.split()[-2:] == ["1.00*", "3.00"]
    s = format_summary(by["l1"])
    assert "circle_offset / l1 / kinematic: completed" in s and "solve mean n/a" in s
    assert "settled (t >= 20 s) rms 3.00 m" in s


def test_no_data_metrics_are_not_ranked() -> None:
    short = compute_metrics(circle_run(duration_s=5.0))  # shorter than settle_s
    full = compute_metrics(circle_run(duration_s=30.0, offset_after_m=9.0))
    assert metric_value(short, "xtrack_rms_settled_m") is None
    assert best_controllers({"a": short, "b": full})["xtrack_rms_settled_m"] == ["b"]
    assert "| n/a |" in comparison_markdown({"a": short, "b": full})


def test_failed_run_status_shown() -> None:
    res = circle_run(duration_s=5.0)
    res.completed, res.failure = False, "solver diverged"
    m = compute_metrics(res)
    assert "FAILED (solver diverged)" in format_summary(m)
    assert "FAILED (solver diverged)" in comparison_markdown({"nmpc": m})


def test_run_comparison_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """``harness compare`` on the real run loop (JSBSim, 4 s): run dirs, comparison files, refusal."""
    scn = validate_scenario({"name": "cmp_smoke", "duration_s": 4,
                             "mission": {"type": "circle", "radius_m": 60, "direction": "cw"}})
    out = tmp_path / "cmp"
    assert run_comparison(scn, ["nmpc", "l1"], out, rrd=False) == 0
    assert "cross-track rms [m]" in capsys.readouterr().out
    doc = json.loads((out / "compare.json").read_text())
    assert doc["controllers"] == ["nmpc", "l1"]
    for c in ("nmpc", "l1"):
        assert doc["metrics"][c]["controller"] == c
        assert yaml.safe_load((out / c / "scenario.yaml").read_text())["guidance"]["controller"] == c
        assert check_run_dir(out / c, want_rrd=False) == []
    assert not (out / "compare.rrd").exists()
    # L1 flies the aircraft's tuned gains by default, and the comparison says so
    from harness.campaign.tune import check_controller
    from harness.guidance_gains import tuned_gains
    from harness.scenario import L1Settings

    tuned = tuned_gains("techpod", {"l1": L1Settings})["l1"]
    assert doc["metrics"]["l1"]["guidance_gains"] == {**tuned, "tracking_weight_scale": None, "disturbance_tau_s": None,
                                                      "source": "tuned"}
    tuned_nmpc = tuned_gains("techpod", {"nmpc": check_controller("nmpc")})["nmpc"]
    assert doc["metrics"]["nmpc"]["guidance_gains"] == {"period_s": None, "damping": None, **tuned_nmpc,
                                                        "source": "tuned"}  # the Techpod's tuned NMPC values
    assert (f"| guidance gains | tracking weights x{tuned_nmpc['tracking_weight_scale']:g}, "
            f"disturbance tau {tuned_nmpc['disturbance_tau_s']:g} s (tuned) | "
            f"period {tuned['period_s']:g} s, damping {tuned['damping']:g} (tuned) |"
            in (out / "compare.md").read_text())
    with pytest.raises(OutputExistsError):
        run_comparison(scn, ["l1"], out)


def test_best_is_not_marked_on_ties_or_below_the_printed_precision() -> None:
    """issue 22: 0 violations for all three carry no mark; a difference in the fourth digit of a
    value printed with two decimals is a tie, marked for both (and no mark when all tie)."""
    base = {"xtrack_rms_m": 2.0, "bank_ref_limit_violations": 0, "alt_err_rms_m": 1.0}
    by = {"nmpc": {**base, "xtrack_rms_m": 2.0001, "alt_err_rms_m": 1.0004},
          "l1": {**base, "xtrack_rms_m": 2.0002, "alt_err_rms_m": 1.0},
          "npfg": {**base, "xtrack_rms_m": 2.5, "alt_err_rms_m": 1.0003}}
    best = best_controllers(by)
    assert "bank_ref_limit_violations" not in best  # 0 / 0 / 0
    assert "alt_err_rms_m" not in best  # 1.00 / 1.00 / 1.00 as printed
    assert best["xtrack_rms_m"] == ["nmpc", "l1"]  # 2.00 and 2.00 beat 2.50
    md = comparison_markdown(by)
    row = next(x for x in md.splitlines() if x.startswith("| bank ref limit violations"))
    assert "**" not in row
    text = comparison_text(by)
    row = next(x for x in text.splitlines() if x.startswith("altitude error rms"))
    assert "*" not in row

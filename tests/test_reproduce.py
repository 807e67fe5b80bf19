"""The paper reproduction: claim rules on synthetic runs, then the real --quick suite end to end."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.compare import gains_text
from harness.outputs import read_timeseries_csv
from harness.reproduce import HOLDS, NOT_EVALUATED, NOT_HELD, PARTLY, VERDICTS, Case, CaseOutcome, paper_cases
from harness.reproduce.cases import BASELINES, CALM, CALM_SCENARIOS, PX4_GAINS_OVERRIDE, SIMULATION
from harness.reproduce.claims import (
    claim_bank_bound,
    claim_horizon,
    claim_l1_similar,
    claim_plan_change,
    claim_real_time,
    required_downwind_bank_deg,
)
from harness.runlog import COLUMNS, RunResult
from harness.scenario import load_scenario, resolve_scenario_path, validate_scenario

from support import check_run_dir

BASE = {"name": "t", "duration_s": 10, "mission": {"type": "circle", "radius_m": 60}}


def outcome(case_id: str, *, group: str = SIMULATION, controller: str = "nmpc", horizon: int = 40,
            penalty: bool = True, rms: float = 1.0, bank_ref_deg=None, solve_ms=None,
            violations: int = 0, completed: bool = True) -> CaseOutcome:
    """A synthetic flown case: 100 rows at 20 Hz, the given bank references / solve times."""
    n = 100
    cols = {c: np.zeros(n) for c in COLUMNS}
    cols["t_s"] = np.arange(n) * 0.05
    if bank_ref_deg is not None:
        cols["bank_ref_rad"] = np.radians(np.asarray(bank_ref_deg, dtype=float))
    if solve_ms is not None:
        cols["solve_ms"] = np.asarray(solve_ms, dtype=float)
    scn = validate_scenario({**BASE, "guidance": {"nmpc": {"horizon": horizon, "deviation_penalty": penalty}}})
    result = RunResult(scenario_name="t", controller=controller, plant="kinematic", columns=cols,
                       completed=completed, failure=None if completed else "diverged")
    peak = float(np.max(np.abs(np.degrees(cols["bank_ref_rad"]))))
    metrics = {"xtrack_rms_settled_m": rms, "xtrack_max_settled_m": 2 * rms, "bank_limit_deg": 35.0,
               "bank_ref_max_abs_deg": peak, "bank_ref_limit_violations": violations}
    return CaseOutcome(case=Case(case_id, group, "t", controller), scenario=scn, result=result,
                       metrics=metrics, run_dir=Path("/nonexistent") / case_id)


def by_id(*outcomes: CaseOutcome) -> dict[str, CaseOutcome]:
    return {o.case.case_id: o for o in outcomes}


# --------------------------------------------------------------------------- claim rules
def test_horizon_claim_compares_n80_with_n40_per_setting() -> None:
    runs = by_id(outcome("a", horizon=40, rms=10.0), outcome("b", horizon=80, rms=7.0),
                 outcome("c", horizon=40, penalty=False, rms=10.0), outcome("d", horizon=80, penalty=False, rms=11.0))
    c = claim_horizon(runs)
    assert c.verdict == PARTLY and len(c.rows) == 2
    assert claim_horizon(by_id(runs["a"], runs["b"])).verdict == HOLDS
    assert claim_horizon(by_id(runs["c"], runs["d"])).verdict == NOT_HELD


def test_a_failed_run_leaves_its_claim_not_evaluated() -> None:
    runs = by_id(outcome("a", horizon=40), outcome("b", horizon=80, completed=False))
    c = claim_horizon(runs)
    assert c.verdict == NOT_EVALUATED and "b" in c.evidence
    assert claim_horizon({}).verdict == NOT_EVALUATED


def test_bank_bound_claim_fails_on_a_violation() -> None:
    ok = outcome("a", bank_ref_deg=np.full(100, 35.0))
    assert claim_bank_bound(by_id(ok)).verdict == HOLDS
    bad = outcome("b", bank_ref_deg=np.full(100, 35.5), violations=100)
    assert claim_bank_bound(by_id(ok, bad)).verdict == NOT_HELD
    l1 = outcome("c", controller="l1", bank_ref_deg=np.full(100, 40.0), violations=100)
    assert claim_bank_bound(by_id(ok, l1)).verdict == HOLDS  # the claim is about the NMPC


def test_plan_change_claim_uses_the_largest_step() -> None:
    smooth = np.linspace(0.0, 10.0, 100)
    jumpy = smooth.copy()
    jumpy[50] += 20.0
    runs = by_id(outcome("a", penalty=True, bank_ref_deg=smooth), outcome("b", penalty=False, bank_ref_deg=jumpy))
    c = claim_plan_change(runs)
    assert c.verdict == HOLDS
    assert c.data[0]["max_step_no_penalty_deg"] == pytest.approx(20.0 + 10.0 / 99)
    swapped = by_id(outcome("a", penalty=False, bank_ref_deg=smooth), outcome("b", penalty=True, bank_ref_deg=jumpy))
    assert claim_plan_change(swapped).verdict == NOT_HELD


def test_real_time_claim_counts_calls_over_the_period() -> None:
    fast = outcome("a", solve_ms=np.full(100, 0.5))
    assert claim_real_time(by_id(fast)).verdict == HOLDS
    one_stall = outcome("b", solve_ms=np.r_[np.full(99, 0.5), 60.0])
    c = claim_real_time(by_id(fast, one_stall))
    assert c.verdict == PARTLY and c.data[1]["calls_over_period"] == 1
    slow = outcome("c", solve_ms=np.full(100, 80.0))
    assert claim_real_time(by_id(slow)).verdict == NOT_HELD


def test_required_downwind_bank_of_the_paper_loiter() -> None:
    o = outcome("a")
    o.scenario = load_scenario(resolve_scenario_path("loiter_strong_wind_model"))
    # V + |w| = 24 m/s on R = 60 m: atan(24^2 / (9.80665 * 60)) = 44.4 deg
    assert required_downwind_bank_deg(o) == pytest.approx(math.degrees(math.atan(576.0 / (9.80665 * 60.0))))
    assert required_downwind_bank_deg(o) == pytest.approx(44.4, abs=0.05)


def test_suite_cases_are_unique_and_load() -> None:
    full, quick = paper_cases(False), paper_cases(True)
    assert len({c.case_id for c in full}) == len(full)
    assert {c.case_id for c in quick} < {c.case_id for c in full}
    for c in full:
        scn = load_scenario(resolve_scenario_path(c.scenario), list(c.overrides))
        assert scn.name == c.scenario
    sim = [c for c in quick if c.group == SIMULATION]
    assert len(sim) == 4  # N = 40, 80 x penalty on/off with the paper's weights
    assert {c.scenario for c in quick if c.group == CALM} == {"calm_loiter", "calm_box", "calm_dubins"}


def calm_outcome(name: str, controller: str, rms: float, *, px4: bool = False) -> CaseOutcome:
    """A synthetic calm-mission case (``px4``: flown with PX4's default gains)."""
    o = outcome(f"{name}-{controller}{'-px4' if px4 else ''}", group=CALM, controller=controller, rms=rms)
    o.scenario = validate_scenario({**BASE, "name": name})
    o.case = Case(o.case.case_id, CALM, name, controller, overrides=(PX4_GAINS_OVERRIDE,) if px4 else ())
    if controller == "l1":
        o.metrics["guidance_gains"] = ({"period_s": 20.0, "damping": 0.75, "source": "px4"} if px4 else
                                       {"period_s": 14.0, "damping": 0.8, "source": "tuned"})
    return o


@pytest.mark.parametrize("tuned_rms, px4_rms, verdict, px4_similar", [
    (0.7, 2.5, HOLDS, 0),      # tuned similar everywhere, PX4 defaults nowhere: judged on tuned
    (2.5, 0.7, NOT_HELD, 2),   # the other way round: PX4's defaults do not rescue the claim
    (0.9, 0.9, HOLDS, 2),
])
def test_l1_claim_is_judged_on_tuned_l1_with_px4_defaults_beside(tuned_rms, px4_rms, verdict, px4_similar):
    names = ("calm_box", "calm_dubins")
    runs = [o for n in names for o in (calm_outcome(n, "nmpc", 0.5), calm_outcome(n, "l1", tuned_rms),
                                       calm_outcome(n, "l1", px4_rms, px4=True))]
    c = claim_l1_similar(by_id(*runs))
    assert c.verdict == verdict
    assert f"similar on {px4_similar} of 2" in c.evidence and "gains source: tuned" in c.evidence
    assert [d["mission"] for d in c.data] == list(names)
    for d in c.data:
        assert (d["l1_rms_settled_m"], d["l1_px4_rms_settled_m"]) == (tuned_rms, px4_rms)
        assert d["l1_gains"] == {"period_s": 14.0, "damping": 0.8, "source": "tuned"}
    # the gains cell is the run summary's wording of the gains (harness.compare.gains_text)
    assert c.rows[0][2] == gains_text(runs[1].metrics) == "period 14 s, damping 0.8 (tuned)"


def test_every_baseline_flies_tuned_and_with_px4_defaults_on_the_calm_missions() -> None:
    for quick in (True, False):
        calm = {(c.scenario, c.controller, PX4_GAINS_OVERRIDE in c.overrides) for c in paper_cases(quick)
                if c.group == CALM}
        assert set(BASELINES) == {"l1", "npfg"}  # both of PX4's guidance laws
        for name in CALM_SCENARIOS:
            for ctrl in BASELINES:
                assert {(name, ctrl, False), (name, ctrl, True)} <= calm
        strong = {c.controller for c in paper_cases(quick) if c.group != CALM and c.group != SIMULATION}
        assert strong == {"nmpc", *BASELINES}


# --------------------------------------------------------------------------- the real suite
@pytest.fixture(scope="module")
def quick_report(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reproduce") / "rep"
    assert main(["reproduce", "--quick", "--out", str(out), "--no-progress"]) == 0
    return out


def test_quick_suite_writes_the_report(quick_report: Path) -> None:
    text = (quick_report / "REPORT.md").read_text()
    report = json.loads((quick_report / "report.json").read_text())
    ids = [c["claim_id"] for c in report["claims"]]
    assert ids == ["C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "E1"]
    for c in report["claims"]:
        assert c["verdict"] in VERDICTS and c["verdict"] != NOT_EVALUATED, c
        assert f"## {c['claim_id']}. {c['title']}" in text
        if c["figure"]:
            assert (quick_report / "figures" / c["figure"]).is_file()
    assert report["mode"] == "quick"
    assert (quick_report / "sysid" / "sysid.md").is_file()
    assert len(report["cases"]) == len(paper_cases(True))
    for cid, case in report["cases"].items():
        assert case["metrics"]["completed"] is True, cid
        assert (quick_report / case["run_dir"] / "run.rrd").is_file()
    # the code that ran is named, as each case's metrics.json says it
    paths = {cid: case["metrics"]["code_paths"] for cid, case in report["cases"].items()}
    nmpc = sorted({p["guidance"] for p in paths.values() if p["guidance"] != "python"})
    assert nmpc and all(v.startswith("nmpc rti ") for v in nmpc), nmpc
    assert "Code that ran" in text and all(f"`{v.removeprefix('nmpc ')}`" in text for v in nmpc)
    assert {p["autopilot"] for p in paths.values()} >= {"none"}  # the simulation study: kinematic
    # every case directory is a normal run directory (docs/run-directory.md)
    for cid in ("sim-paper_table-n80-no-penalty", "calm_dubins-l1"):
        assert check_run_dir(quick_report / "cases" / cid) == []


def test_quick_suite_numbers_come_from_the_run_directories(quick_report: Path) -> None:
    """The C1 table equals settled RMS recomputed from each case's timeseries.csv."""
    report = json.loads((quick_report / "report.json").read_text())
    c1 = next(c for c in report["claims"] if c["claim_id"] == "C1")
    for row in c1["data"]:
        for n in (40, 80):
            tag = "penalty" if row["penalty"] else "no-penalty"
            run_dir = quick_report / "cases" / f"sim-{row['weights']}-n{n}-{tag}"
            cols = read_timeseries_csv(run_dir / "timeseries.csv")
            scn = load_scenario(run_dir / "scenario.yaml")
            assert scn.guidance.nmpc.horizon == n and scn.guidance.nmpc.deviation_penalty == row["penalty"]
            settled = cols["t_s"] >= scn.metrics.settle_s
            rms = float(np.sqrt(np.mean(cols["xtrack_m"][settled] ** 2)))
            assert row[f"rms_n{n}_m"] == pytest.approx(rms, rel=1e-12)
            assert json.loads((run_dir / "metrics.json").read_text())["xtrack_rms_settled_m"] == pytest.approx(rms)


def test_quick_suite_reports_c7_with_tuned_and_px4_default_l1(quick_report: Path) -> None:
    report = json.loads((quick_report / "report.json").read_text())
    c7 = next(c for c in report["claims"] if c["claim_id"] == "C7")
    assert [d["mission"] for d in c7["data"]] == list(CALM_SCENARIOS)
    for d in c7["data"]:
        tuned = json.loads((quick_report / "cases" / f"{d['mission']}-l1" / "metrics.json").read_text())
        px4 = json.loads((quick_report / "cases" / f"{d['mission']}-l1-px4" / "metrics.json").read_text())
        assert tuned["guidance_gains"]["source"] == "tuned" and d["l1_gains"] == tuned["guidance_gains"]
        assert px4["guidance_gains"] == {"period_s": 20.0, "damping": 0.75, "tracking_weight_scale": None,
                                         "disturbance_tau_s": None, "source": "px4"}
        assert d["l1_rms_settled_m"] == tuned["xtrack_rms_settled_m"]
        assert d["l1_px4_rms_settled_m"] == px4["xtrack_rms_settled_m"]
    assert "with PX4's defaults similar on" in c7["evidence"]
    assert "guidance gains" in (quick_report / "REPORT.md").read_text()


def test_reproduce_refuses_an_existing_report(quick_report: Path, capsys) -> None:
    before = (quick_report / "REPORT.md").read_text()
    assert main(["reproduce", "--quick", "--out", str(quick_report), "--no-progress"]) == 2
    assert "exists" in capsys.readouterr().err
    assert (quick_report / "REPORT.md").read_text() == before


"""``harness tune`` (harness/campaign/tune.py, docs/tuning.md): a real small tuning through the
CLI on the JSBSim plant, the objective recomputed from the run table, the written
guidance.yaml flown by a scenario afterwards, and bad input refused with nothing written."""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import pytest
import yaml

from harness.campaign import CAMPAIGN_ROOT
from harness.campaign.spec import load_campaign
from harness.campaign.tune import check_tuning_campaign, run_score
from harness.cli import main
from harness.guidance_gains import GUIDANCE_FILE
from harness.resources import AIRCRAFT_ROOT, SCENARIO_ROOT
from harness.scenario import L1Settings

from support import local_dask_cluster

PERIODS, DAMPINGS = [12, 20], [0.75, 0.9]
#: The NMPC's tuned keys in a baseline run's metrics.json guidance_gains (null: not that law's)
NO_NMPC = {"tracking_weight_scale": None, "disturbance_tau_s": None}
LINE = """name: tiny_line
duration_s: 30
aircraft: {aircraft}
initial: {{north_m: 0, east_m: 25, heading_deg: 20}}
mission: {{type: line, start_m: [0, 0], end_m: [1000, 0]}}
guidance: {{controller: l1}}
metrics: {{settle_s: 15}}
"""
CIRCLE = """name: tiny_circle
duration_s: 30
aircraft: {aircraft}
initial: {{north_m: 90, east_m: 0, heading_deg: 90}}
wind: {{steady: {{speed_mps: 4, from_deg: 250}}}}
mission: {{type: circle, radius_m: 70, direction: cw}}
guidance: {{controller: l1}}
metrics: {{settle_s: 15}}
"""
CAMPAIGN = """name: tiny_tune
scenarios: [tiny_line.yaml, tiny_circle.yaml]
controllers: [l1]
grid:
  guidance.l1.period_s: {periods}
  guidance.l1.damping: {dampings}
seeds: [3]
"""


def _setup(root: Path, campaign: str | None = None) -> tuple[Path, Path]:
    """A Techpod copy without tuned values, two short training scenarios on it, a campaign file."""
    aircraft = root / "ac" / "techpod"
    shutil.copytree(AIRCRAFT_ROOT / "techpod", aircraft, ignore=shutil.ignore_patterns(GUIDANCE_FILE))
    (root / "tiny_line.yaml").write_text(LINE.format(aircraft=aircraft))
    (root / "tiny_circle.yaml").write_text(CIRCLE.format(aircraft=aircraft))
    path = root / "tune.yaml"
    path.write_text(campaign or CAMPAIGN.format(periods=PERIODS, dampings=DAMPINGS))
    return aircraft, path


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    """One real tuning: 2 periods x 2 dampings x 2 scenarios x 1 seed on 2 local processes, --write."""
    root = tmp_path_factory.mktemp("tune")
    aircraft, campaign = _setup(root)
    out = root / "out"
    rc = main(["tune", "l1", "--campaign", str(campaign), "--out", str(out), "--write", "--jobs", "2",
               "--no-progress"])
    return {"rc": rc, "root": root, "aircraft": aircraft, "out": out}


def _csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_tuning_writes_its_directory_and_the_guidance_file(tuned):
    assert tuned["rc"] == 0
    out = tuned["out"]
    for name in ("tuning.csv", "tuning.json", "tuning.md", "objective.png", "runs.csv", "runs.parquet", "plan.json"):
        assert (out / name).is_file(), name
    assert (out / "objective.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((out / "tuning.json").read_text())
    assert doc["controller"] == "l1" and doc["runs"] == 8 and doc["failed_runs"] == 0
    assert doc["grid"] == {"period_s": [12.0, 20.0], "damping": [0.75, 0.9]}
    assert doc["training"] == ["tiny_line", "tiny_circle"] and doc["seeds"] == [3]
    assert "xtrack_rms_settled_m" in doc["objective"]
    written = yaml.safe_load((tuned["aircraft"] / GUIDANCE_FILE).read_text())
    chosen = doc["chosen"]
    assert written["l1"]["period_s"] == chosen["period_s"] and written["l1"]["damping"] == chosen["damping"]
    prov = written["l1"]["tuning"]
    assert prov["objective"] == doc["objective"] and prov["objective_value"] == chosen["objective"]
    assert prov["px4_default"] == {"period_s": 20.0, "damping": 0.75, "objective_value": 1.0}
    assert prov["training"] == doc["training"] and prov["grid"] == doc["grid"] and "date_utc" in prov
    assert "commit" in prov
    md = (out / "tuning.md").read_text()
    assert f"Chosen: period {chosen['period_s']:g} s, damping {chosen['damping']:g}" in md and doc["objective"] in md


def test_the_objective_is_recomputed_from_the_run_table(tuned):
    """J = mean over (scenario, seed) of s / s_px4, s from each run's metrics."""
    runs = _csv(tuned["out"] / "runs.csv")
    assert len(runs) == 8 and all(r["status"] == "completed" for r in runs)
    assert {r["guidance_gains.source"] for r in runs} == {"scenario"}
    score = {(float(r["guidance.l1.period_s"]), float(r["guidance.l1.damping"]), r["scenario"], r["seed"]):
             float(r["xtrack_rms_settled_m"]) + 0.25 * float(r["xtrack_max_settled_m"])
             + float(r["bank_ref_step_mean_deg"]) for r in runs}
    for r in runs:  # the campaign table carries the gains each run flew
        assert float(r["guidance_gains.period_s"]) == float(r["guidance.l1.period_s"])
        assert math.isclose(run_score({k: float(r[k]) for k in ("xtrack_rms_settled_m", "xtrack_max_settled_m",
                                                                  "bank_ref_step_mean_deg")}),
                            score[(float(r["guidance.l1.period_s"]), float(r["guidance.l1.damping"]),
                                   r["scenario"], r["seed"])], rel_tol=1e-12)
    table = _csv(tuned["out"] / "tuning.csv")
    assert len(table) == 4
    for row in table:
        p, d = float(row["period_s"]), float(row["damping"])
        ratios = [score[(p, d, s, seed)] / score[(20.0, 0.75, s, seed)]
                  for (pp, dd, s, seed) in score if (pp, dd) == (p, d)]
        assert len(ratios) == 2
        assert math.isclose(float(row["objective"]), sum(ratios) / len(ratios), rel_tol=1e-12)
        if (p, d) == (20.0, 0.75):
            assert float(row["objective"]) == 1.0
    # the choice: of the candidates within 1 % of the least J, PX4's defaults if among them, else the
    # longest period, then the least J
    least = min(float(r["objective"]) for r in table)
    near = [r for r in table if float(r["objective"]) <= least * 1.01]
    px4 = [r for r in near if (float(r["period_s"]), float(r["damping"])) == (20.0, 0.75)]
    want = px4[0] if px4 else max(near, key=lambda r: (float(r["period_s"]), -float(r["objective"])))
    doc = json.loads((tuned["out"] / "tuning.json").read_text())
    assert (doc["chosen"]["period_s"], doc["chosen"]["damping"]) == (float(want["period_s"]), float(want["damping"]))
    assert {(c["period_s"], c["damping"]) for c in doc["near_best"]} == {
        (float(r["period_s"]), float(r["damping"])) for r in near}


def test_a_scenario_then_flies_the_tuned_values_and_px4_is_one_set_away(tuned, tmp_path):
    chosen = json.loads((tuned["out"] / "tuning.json").read_text())["chosen"]
    scn = tuned["root"] / "tiny_line.yaml"
    base = ["run", str(scn), "--no-rrd", "--no-progress", "--duration", "4"]
    assert main([*base, "--out", str(tmp_path / "tuned")]) == 0
    gains = json.loads((tmp_path / "tuned" / "metrics.json").read_text())["guidance_gains"]
    assert gains == {"period_s": chosen["period_s"], "damping": chosen["damping"], **NO_NMPC, "source": "tuned"}
    resolved = yaml.safe_load((tmp_path / "tuned" / "scenario.yaml").read_text())
    values = {"period_s": chosen["period_s"], "damping": chosen["damping"]}
    assert resolved["guidance"]["l1"] == {"filled": {"source": "tuned", **values}, **values}
    # the resolved file flies the same values again, and says they are the tuned ones
    assert main(["run", str(tmp_path / "tuned" / "scenario.yaml"), "--no-rrd", "--no-progress",
                 "--out", str(tmp_path / "again")]) == 0
    again = json.loads((tmp_path / "again" / "metrics.json").read_text())["guidance_gains"]
    assert again == gains
    assert main([*base, "--out", str(tmp_path / "px4"), "--set", "guidance.baseline_gains=px4"]) == 0
    px4 = json.loads((tmp_path / "px4" / "metrics.json").read_text())["guidance_gains"]
    assert px4 == {"period_s": 20.0, "damping": 0.75, **NO_NMPC, "source": "px4"}


def test_running_the_same_tuning_again_resumes_without_flying(tuned, capsys):
    campaign = tuned["root"] / "tune.yaml"
    rc = main(["tune", "l1", "--campaign", str(campaign), "--out", str(tuned["out"]), "--jobs", "1", "--no-progress"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "chosen: period" in text and "not written" in text


def test_a_tuning_on_a_dask_cluster_chooses_the_same(tuned, tmp_path):
    """The same tuning sent to a real Dask scheduler (2 worker processes) gives the same table."""
    with local_dask_cluster() as address:
        out = tmp_path / "dask"
        assert main(["tune", "l1", "--campaign", str(tuned["root"] / "tune.yaml"), "--out", str(out),
                     "--scheduler", address, "--no-progress"]) == 0
    assert (out / "tuning.csv").read_text() == (tuned["out"] / "tuning.csv").read_text()


# --------------------------------------------------------------------------- bad input
def _refused(tmp_path: Path, capsys, argv: list[str], *needles: str) -> None:
    out = tmp_path / "out"
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    rc = main(["tune", *argv, "--out", str(out), "--write", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2, err
    for n in needles:
        assert n in err, (n, err)
    assert not out.exists()
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == before  # nothing written anywhere


@pytest.mark.parametrize("ctrl", ["scripted", "pid"])
def test_a_controller_that_cannot_be_tuned_exits_2(tmp_path, capsys, ctrl):
    _refused(tmp_path, capsys, [ctrl], repr(ctrl), "tunable: l1")


@pytest.mark.parametrize("campaign, field", [
    (CAMPAIGN.format(periods=[12, 15], dampings=DAMPINGS), "grid.guidance.l1.period_s"),
    (CAMPAIGN.format(periods=PERIODS, dampings=[0.8]), "grid.guidance.l1.damping"),
    (CAMPAIGN.format(periods=PERIODS, dampings=DAMPINGS).replace("controllers: [l1]", "controllers: [nmpc]"),
     "controllers"),
    (CAMPAIGN.format(periods=PERIODS, dampings=DAMPINGS).replace("  guidance.l1.damping: [0.75, 0.9]\n", ""),
     "grid.guidance.l1.damping"),
    (CAMPAIGN.format(periods=PERIODS, dampings=DAMPINGS) + "random: {n: 2, keys: {initial.heading_deg: "
     "{uniform: [0, 90]}}}\n", "random"),
    (CAMPAIGN.format(periods=PERIODS, dampings=DAMPINGS).replace("grid:\n", "grid:\n  wind.steady.east_mps: [0, 2]\n"),
     "grid.wind.steady.east_mps"),
    (CAMPAIGN.format(periods=PERIODS, dampings=DAMPINGS).replace("seeds: [3]", "seeds: [3]\nbogus: 1"), "bogus"),
    (CAMPAIGN.format(periods="[12, -20]", dampings=DAMPINGS), "grid.guidance.l1.period_s"),
    ("name: [\n", "not valid YAML"),
])
def test_a_bad_tuning_campaign_exits_2_naming_file_and_field(tmp_path, capsys, campaign, field):
    _, path = _setup(tmp_path, campaign)
    _refused(tmp_path, capsys, ["l1", "--campaign", str(path)], str(path), field)


def test_training_scenarios_of_two_aircraft_are_refused(tmp_path, capsys):
    _, path = _setup(tmp_path)
    (tmp_path / "tiny_circle.yaml").write_text(CIRCLE.format(aircraft="techpod"))
    _refused(tmp_path, capsys, ["l1", "--campaign", str(path)], str(path), "scenarios", "different aircraft")


def test_a_corrupt_guidance_file_to_update_exits_2(tmp_path, capsys):
    aircraft, path = _setup(tmp_path)
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: [\n")
    _refused(tmp_path, capsys, ["l1", "--campaign", str(path)], str(aircraft / GUIDANCE_FILE), "not valid YAML")


def test_an_output_directory_holding_something_else_exits_2(tmp_path, capsys):
    _, path = _setup(tmp_path)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    rc = main(["tune", "l1", "--campaign", str(path), "--out", str(other), "--no-progress"])
    assert rc == 2 and "holds no campaign" in capsys.readouterr().err
    assert [p.name for p in other.iterdir()] == ["notes.txt"]


def test_a_missing_campaign_file_exits_2(tmp_path, capsys):
    _refused(tmp_path, capsys, ["l1", "--campaign", str(tmp_path / "nope.yaml")], "nope.yaml")


# --------------------------------------------------------------------------- shipped tuning
def test_the_shipped_l1_tuning_is_a_valid_tuning_on_training_scenarios_of_their_own():
    campaign = load_campaign(CAMPAIGN_ROOT / "tune_l1.yaml")
    assert check_tuning_campaign(campaign, "l1", L1Settings) == "techpod"
    training = {r.resolved.name: r.resolved for r in campaign.runs}
    assert len(training) == 8
    assert all(str(r.base_path).startswith(str(SCENARIO_ROOT / "tuning")) for r in campaign.runs)
    kinds = {(s.mission.type, s.wind.steady.ned_mps() != (0.0, 0.0, 0.0)) for s in training.values()}
    assert kinds == {(m, w) for m in ("line", "circle", "box", "dubins") for w in (False, True)}
    # distinct from the comparison scenarios: no mission and wind of theirs is reused
    from harness.scenario import load_scenario

    compared = [load_scenario(p) for d in ("examples", "paper") for p in sorted((SCENARIO_ROOT / d).glob("*.yaml"))]
    shipped = {(c.mission.model_dump_json() if c.mission else "", c.wind.model_dump_json()) for c in compared}
    for s in training.values():
        assert (s.mission.model_dump_json(), s.wind.model_dump_json()) not in shipped, s.name
        assert all(s.mission.model_dump_json() != c.mission.model_dump_json() for c in compared if c.mission)


def test_the_choice_keeps_px4_defaults_unless_beaten_beyond_the_noise():
    import pandas as pd

    from harness.campaign.tune import choose

    px4 = {"period_s": 10.0, "damping": 0.7}

    def table(j_px4: float) -> pd.DataFrame:
        return pd.DataFrame({"period_s": [8.0, 10.0, 10.0, 12.0], "damping": [0.6, 0.6, 0.7, 0.7],
                             "objective": [1.02, 0.997, j_px4, 1.05]})

    # PX4's defaults within 1 % of the least J: they stay
    assert (choose(table(1.0), px4)["period_s"], choose(table(1.0), px4)["damping"]) == (10.0, 0.7)
    # beaten by more than 1 %: the near-best candidate (here the only one) is chosen
    c = choose(table(1.02), px4)
    assert (c["period_s"], c["damping"]) == (10.0, 0.6)
    # without PX4's values the longest period among the equally good wins
    c = choose(table(1.0))
    assert (c["period_s"], c["damping"]) == (10.0, 0.6)

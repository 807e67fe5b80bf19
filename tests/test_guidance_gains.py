"""Where the baseline laws' period and damping come from (harness/guidance_gains.py, docs/tuning.md):
the aircraft's tuned guidance.yaml, PX4's defaults, or the scenario itself."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest
import yaml

from harness.cli import main
from harness.guidance_gains import GUIDANCE_FILE, gains_source, guidance_file, tuned_gains
from harness.resources import AIRCRAFT_ROOT
from harness.scenario import L1Settings, ScenarioError, load_scenario, validate_scenario

from support import plugin_tunable_sections

ROOT = Path(__file__).resolve().parent.parent
PX4_L1 = {"period_s": 20.0, "damping": 0.75}
#: The NMPC's tuned keys in a baseline run's metrics.json guidance_gains (null: not that law's)
NO_NMPC = {"tracking_weight_scale": None, "disturbance_tau_s": None}
#: metrics.json keys that measure the machine, not the run (docs/campaigns.md)
WALL_TIME_KEYS = ("wall_time_s", "realtime_factor", "solve_ms")


@pytest.fixture
def aircraft(tmp_path: Path) -> Path:
    """A copy of the Techpod without tuned values (its folder, to name in ``aircraft``)."""
    dest = tmp_path / "ac" / "techpod"
    shutil.copytree(AIRCRAFT_ROOT / "techpod", dest, ignore=shutil.ignore_patterns(GUIDANCE_FILE))
    return dest


def _scn(aircraft: Path, **guidance) -> dict:
    return {"name": "g", "duration_s": 5, "aircraft": str(aircraft), "mission": {"type": "circle", "radius_m": 60},
            "guidance": {"controller": "l1", **guidance}}


def _gains(doc: dict) -> dict:
    return validate_scenario(doc).guidance.gains_of("l1")


def test_without_a_guidance_file_px4_defaults_are_flown_and_said(aircraft):
    assert _gains(_scn(aircraft)) == {**PX4_L1, "source": "px4"}


def test_tuned_values_come_from_the_aircraft_folder(aircraft):
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 13.5, damping: 0.82, tuning: {objective: x}}\n")
    assert _gains(_scn(aircraft)) == {"period_s": 13.5, "damping": 0.82, "source": "tuned"}
    assert _gains(_scn(aircraft, baseline_gains="px4")) == {**PX4_L1, "source": "px4"}


def test_an_explicit_key_wins_and_the_source_says_so(aircraft):
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 13.5, damping: 0.82}\n")
    assert _gains(_scn(aircraft, l1={"period_s": 17})) == {"period_s": 17.0, "damping": 0.82,
                                                          "source": "scenario+tuned"}
    assert _gains(_scn(aircraft, l1={"damping": 0.7}, baseline_gains="px4")) == {
        "period_s": 20.0, "damping": 0.7, "source": "scenario+px4"}
    # PX4's default values written out explicitly are the scenario's, not the tuned ones
    assert _gains(_scn(aircraft, l1=dict(PX4_L1))) == {**PX4_L1, "source": "scenario"}


def test_the_resolved_scenario_flies_the_same_values_from_the_same_source_again(aircraft, tmp_path):
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 13.5, damping: 0.82}\n")
    scn = validate_scenario(_scn(aircraft))
    again = validate_scenario(scn.resolved_dict())
    assert scn.resolved_dict()["guidance"]["l1"] == {
        "filled": {"source": "tuned", "period_s": 13.5, "damping": 0.82}, "period_s": 13.5, "damping": 0.82}
    assert again.resolved_dict() == scn.resolved_dict()  # a fixed point: same file, same campaign run id
    # the file changes afterwards: the resolved scenario keeps what it flew, and where it came from
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 9, damping: 0.6}\n")
    later = validate_scenario(scn.resolved_dict())
    assert again.guidance.gains_of("l1") == later.guidance.gains_of("l1") == {
        "period_s": 13.5, "damping": 0.82, "source": "tuned"}
    assert _gains(_scn(aircraft))["period_s"] == 9.0  # a fresh scenario reads the new file


def test_a_key_changed_in_a_resolved_scenario_is_the_scenarios(aircraft):
    """``--set`` (or an edit) of a recorded key: that key is the scenario's, the other keeps its
    recorded source and value, and the record drops the changed key."""
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 13.5, damping: 0.82}\n")
    doc = validate_scenario(_scn(aircraft, l1={"period_s": 17})).resolved_dict()
    assert doc["guidance"]["l1"]["filled"] == {"source": "tuned", "damping": 0.82}
    (aircraft / GUIDANCE_FILE).unlink()  # not read again: both keys are set
    doc["guidance"]["l1"]["period_s"] = 17.0  # unchanged: still the scenario's
    assert _gains(doc) == {"period_s": 17.0, "damping": 0.82, "source": "scenario+tuned"}
    doc["guidance"]["l1"]["damping"] = 0.7
    scn = validate_scenario(doc)
    assert scn.guidance.gains_of("l1") == {"period_s": 17.0, "damping": 0.7, "source": "scenario"}
    assert "filled" not in scn.resolved_dict()["guidance"]["l1"]


@pytest.mark.parametrize("l1, field, needle", [
    ({"period_s": 13.5, "filled": {"source": "tuned", "period_s": 13.5, "damping": 0.82}}, "guidance.l1.filled",
     "set both"),
    ({"period_s": 13.5, "damping": 0.8, "filled": {"source": "tuned"}}, "guidance.l1.filled", "records no value"),
    ({"period_s": 13.5, "damping": 0.8, "filled": {"source": "mine", "damping": 0.8}}, "guidance.l1.filled.source",
     "tuned"),
])
def test_a_bad_filled_record_is_bad_input_naming_the_field(aircraft, l1, field, needle):
    with pytest.raises(ScenarioError) as e:
        validate_scenario(_scn(aircraft, l1=l1), "s.yaml")
    assert e.value.field == field and needle in e.value.message


def _cells_but_solve_ms(path: Path) -> list[list[str]]:
    """The CSV's cells as written, without ``solve_ms`` (the guidance call's wall-clock time)."""
    rows = list(csv.reader(path.read_text().splitlines()))
    drop = rows[0].index("solve_ms")
    return [r[:drop] + r[drop + 1:] for r in rows]


def test_a_reflown_run_directory_flies_the_same_gains_and_reports_their_source(aircraft, tmp_path):
    """Through the CLI on JSBSim: ``harness run <rundir>/scenario.yaml`` flies the run again bit
    for bit (the aircraft's tuned values changed in between are not read) and says the gains
    are the tuned ones; a ``--set`` of one of them says so."""
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 13.5, damping: 0.82}\n")
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_scn(aircraft)))
    first, again, changed = tmp_path / "first", tmp_path / "again", tmp_path / "changed"
    assert main(["run", str(path), "--duration", "4", "--no-rrd", "--no-progress", "--out", str(first)]) == 0
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 9, damping: 0.6}\n")
    flags = ["--no-rrd", "--no-progress"]
    assert main(["run", str(first / "scenario.yaml"), *flags, "--out", str(again)]) == 0
    assert main(["run", str(first / "scenario.yaml"), *flags, "--set", "guidance.l1.period_s=15",
                 "--out", str(changed)]) == 0
    m1, m2, m3 = (json.loads((d / "metrics.json").read_text()) for d in (first, again, changed))
    assert m1["guidance_gains"] == m2["guidance_gains"] == {"period_s": 13.5, "damping": 0.82, **NO_NMPC,
                                                             "source": "tuned"}
    assert m3["guidance_gains"] == {"period_s": 15.0, "damping": 0.82, **NO_NMPC, "source": "scenario+tuned"}
    assert _cells_but_solve_ms(again / "timeseries.csv") == _cells_but_solve_ms(first / "timeseries.csv")
    assert (again / "scenario.yaml").read_text() == (first / "scenario.yaml").read_text()
    assert {k: v for k, v in m2.items() if k not in WALL_TIME_KEYS} == \
        {k: v for k, v in m1.items() if k not in WALL_TIME_KEYS}


@pytest.mark.parametrize("text, field", [
    ("l1: {period_s: 12, damping: 5}\n", "l1.damping"),
    ("l1: {period_s: -1, damping: 0.7}\n", "l1.period_s"),
    ("l1: {period_s: 12}\n", "l1.damping"),
    ("l1: {period_s: 12, damping: 0.7, gain: 3}\n", "l1.gain"),
    ("l2: {period_s: 12, damping: 0.7}\n", "l2"),
    ("l1: [12, 0.7]\n", "l1"),
    ("- 1\n", GUIDANCE_FILE),
    ("l1: {period_s: [\n", "not valid YAML"),
])
def test_a_bad_guidance_file_is_bad_input_naming_file_and_field(aircraft, tmp_path, text, field):
    (aircraft / GUIDANCE_FILE).write_text(text)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_scn(aircraft)))
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    msg = str(e.value)
    assert str(path) in msg and str(aircraft / GUIDANCE_FILE) in msg and field in msg


def test_a_bad_guidance_file_is_not_read_when_every_key_is_given(aircraft):
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: -1, damping: 0.7}\n")
    # every key of every tunable law given, a tunable plug-in's too (when one is installed)
    plugins = plugin_tunable_sections()
    doc = _scn(aircraft, l1=dict(PX4_L1), npfg={"period_s": 10.0, "damping": 0.7},
               nmpc={"tracking_weight_scale": 1.0, "disturbance_tau_s": 1.0}, **plugins)
    g = validate_scenario(doc).guidance
    assert g.gains_of("l1")["source"] == "scenario" and g.gains_of("npfg")["source"] == "scenario"


def test_laws_without_tunable_gains_report_none(aircraft):
    g = validate_scenario(_scn(aircraft)).guidance
    assert g.gains_of("scripted") is None and g.gains_of("pid") is None
    assert g.gains_of("nmpc")["source"] == "px4"  # tunable too (tests/test_tune_nmpc.py)


def test_the_shipped_techpod_has_tuned_l1_values_that_shipped_scenarios_fly():
    tuned = tuned_gains("techpod", {"l1": L1Settings})
    assert set(tuned["l1"]) == {"period_s", "damping"}
    doc = yaml.safe_load(guidance_file("techpod").read_text())
    prov = doc["l1"]["tuning"]
    for key in ("date_utc", "objective", "objective_value", "px4_default", "grid", "training", "commit"):
        assert key in prov, key
    assert prov["px4_default"]["period_s"] == 20.0 and prov["px4_default"]["objective_value"] == 1.0
    assert prov["objective_value"] <= 1.0
    for name in ("calm_box", "calm_dubins"):
        scn = load_scenario(ROOT / "scenarios" / "paper" / f"{name}.yaml", ["guidance.controller=l1"])
        assert scn.guidance.gains_of("l1") == {**tuned["l1"], "source": "tuned"}


def test_every_tunable_law_present_is_resolved_the_same_way(aircraft):
    """A second tunable law (NPFG's settings: period_s, damping with PX4's defaults) is
    resolved by the same code the moment its settings exist."""
    from pydantic import BaseModel

    from harness.guidance_gains import resolve_gains

    class NpfgLike(BaseModel):
        period_s: float = 10.0
        damping: float = 0.7

    class Guidance(BaseModel):
        baseline_gains: str = "tuned"
        l1: L1Settings = L1Settings()
        npfg: NpfgLike = NpfgLike()

    assert resolve_gains(Guidance(), str(aircraft)) == {"l1": {"source": "px4", **PX4_L1},
                                                        "npfg": {"source": "px4", "period_s": 10.0, "damping": 0.7}}
    (aircraft / GUIDANCE_FILE).write_text("npfg: {period_s: 7, damping: 0.8}\n")
    g = Guidance.model_validate({"l1": {"period_s": 15}})
    filled = resolve_gains(g, str(aircraft))
    assert filled == {"l1": {"source": "px4", "damping": 0.75}, "npfg": {"source": "tuned", "period_s": 7.0,
                                                                         "damping": 0.8}}
    assert gains_source(filled["l1"], "l1") == "scenario+px4" and gains_source(filled["npfg"], "npfg") == "tuned"
    assert (g.npfg.period_s, g.npfg.damping, g.l1.period_s, g.l1.damping) == (7.0, 0.8, 15.0, 0.75)
    # a scenario reads the file's npfg section only for npfg (ignored by a build without NPFG)
    assert _gains(_scn(aircraft)) == {**PX4_L1, "source": "px4"}


def test_switching_baseline_gains_in_a_resolved_file_warns_that_the_recorded_values_fly(aircraft, tmp_path):
    """A run directory's file keeps its filled-in values; changing only ``baseline_gains``
    there does not re-fill them, and the run says so (the values and their source stay)."""
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 13.5, damping: 0.82}\n")
    resolved = validate_scenario(_scn(aircraft)).resolved_dict()
    assert validate_scenario(resolved).guidance.gains_warnings("l1") == []  # re-flown as written
    resolved["guidance"]["baseline_gains"] = "px4"
    guidance = validate_scenario(resolved).guidance
    [warning] = guidance.gains_warnings("l1")
    assert "period_s and damping fly the values filled from 'tuned'" in warning
    assert "remove period_s and damping and filled to take them from 'px4'" in warning
    assert guidance.gains_of("l1") == {"period_s": 13.5, "damping": 0.82, "source": "tuned"}
    # NPFG had no tuned entry, so PX4's values were filled in: the record agrees with px4
    assert guidance.gains_warnings("npfg") == []
    del resolved["guidance"]["l1"]["filled"], resolved["guidance"]["l1"]["period_s"]
    del resolved["guidance"]["l1"]["damping"]
    px4 = validate_scenario(resolved).guidance  # as the warning says: PX4's values, no warning
    assert px4.gains_of("l1") == {**PX4_L1, "source": "px4"} and px4.gains_warnings("l1") == []


def test_an_aircraft_without_tuned_values_flies_the_defaults_without_a_warning(aircraft):
    """``baseline_gains: tuned`` on an aircraft with no tuned values for a law fills the reference
    defaults (source px4): no news for a run of that aircraft, for a fresh file or a resolved one."""
    scn = validate_scenario(_scn(aircraft))
    assert scn.guidance.gains_of("l1")["source"] == "px4"
    assert scn.guidance.gains_warnings("l1", scn.aircraft) == []
    again = validate_scenario(scn.resolved_dict())
    assert again.guidance.gains_warnings("l1", again.aircraft) == []
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 13.5, damping: 0.82}\n")  # tuned since: the record is stale
    [warning] = again.guidance.gains_warnings("l1", again.aircraft)
    assert "fly the values filled from 'px4'" in warning


def test_the_run_logs_the_gains_warning(aircraft, tmp_path, caplog):
    (aircraft / GUIDANCE_FILE).write_text("l1: {period_s: 13.5, damping: 0.82}\n")
    resolved = validate_scenario(_scn(aircraft)).resolved_dict()
    resolved["guidance"]["baseline_gains"] = "px4"
    path = tmp_path / "edited.yaml"
    path.write_text(yaml.safe_dump(resolved))
    assert main(["run", str(path), "--duration", "2", "--no-rrd", "--no-progress", "--out", str(tmp_path / "o")]) == 0
    assert "guidance.l1: period_s and damping fly the values filled from 'tuned'" in caplog.text

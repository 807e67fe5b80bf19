"""``harness tune nmpc`` (harness/campaign/tune.py, harness/guidance_gains.py, docs/tuning.md): the
NMPC's tracking_weight_scale x disturbance_tau_s tuned with the baselines' objective, training set and
choice rule, measured against the NmpcSettings defaults; the choice in guidance.yaml filled into
scenarios like the baselines' and reported; the paper reproduction never flies it. No tuning is flown
here (the objective and the file come from a made-up run table); one short run checks the report."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest
import yaml

from harness.campaign import CAMPAIGN_ROOT
from harness.campaign.spec import load_campaign
from harness.campaign.tune import check_controller, check_tuning_campaign, choose, write_tuning
from harness.cli import main
from harness.compare import gains_text
from harness.guidance_gains import GUIDANCE_FILE, TUNABLE, px4_defaults, read_gains_file, tuned_gains
from harness.resources import AIRCRAFT_ROOT
from harness.scenario import NmpcSettings, ScenarioError, load_scenario, validate_scenario

from support import plugin_tunable_sections

KEYS = ("tracking_weight_scale", "disturbance_tau_s")
DEFAULTS = {k: float(NmpcSettings.model_fields[k].default) for k in KEYS}
TUNED = {"tracking_weight_scale": 2.0, "disturbance_tau_s": 0.5}
#: The reference of the choice-rule tests (a pure function of the table: not the settings' defaults).
REF = {"tracking_weight_scale": 1.0, "disturbance_tau_s": 1.0}


@pytest.fixture
def aircraft(tmp_path: Path) -> Path:
    """A copy of the Techpod with its baselines' tuned values but no nmpc section."""
    dest = tmp_path / "ac" / "techpod"
    shutil.copytree(AIRCRAFT_ROOT / "techpod", dest)
    path = dest / GUIDANCE_FILE  # the shipped file's nmpc section left out
    path.write_text(yaml.safe_dump({k: v for k, v in yaml.safe_load(path.read_text()).items() if k != "nmpc"},
                                   sort_keys=False))
    return dest


def _with_nmpc(aircraft: Path, section: str) -> None:
    path = aircraft / GUIDANCE_FILE
    path.write_text(path.read_text() + section)


def _scn(aircraft: Path, **guidance) -> dict:
    return {"name": "g", "duration_s": 5, "aircraft": str(aircraft), "mission": {"type": "circle", "radius_m": 60},
            "guidance": {"controller": "nmpc", **guidance}}


def _gains(doc: dict) -> dict:
    return validate_scenario(doc).guidance.gains_of("nmpc")


# --------------------------------------------------------------------------- what is tuned
def test_the_nmpc_tunes_two_settings_measured_against_the_settings_defaults():
    assert TUNABLE["nmpc"] == KEYS
    settings_type = check_controller("nmpc")
    assert issubclass(settings_type, NmpcSettings)
    assert px4_defaults(settings_type, "nmpc") == DEFAULTS  # follows whatever defaults NmpcSettings has


def test_the_shipped_nmpc_tuning_trains_like_the_baselines_and_holds_the_defaults():
    campaign = load_campaign(CAMPAIGN_ROOT / "tune_nmpc.yaml")
    assert check_tuning_campaign(campaign, "nmpc", check_controller("nmpc")) == "techpod"
    l1 = load_campaign(CAMPAIGN_ROOT / "tune_l1.yaml")
    assert campaign.spec.scenarios == l1.spec.scenarios and campaign.spec.seeds == l1.spec.seeds
    assert len(campaign.runs) == 8 * 16
    for k in KEYS:
        assert DEFAULTS[k] in [float(v) for v in campaign.spec.grid[f"guidance.nmpc.{k}"]]


def test_a_grid_without_the_defaults_is_refused_naming_the_key(tmp_path):
    text = re.sub(r"(guidance\.nmpc\.disturbance_tau_s: )\[[^]]*\]", r"\1[0.3, 0.5]",
                  (CAMPAIGN_ROOT / "tune_nmpc.yaml").read_text())
    assert "disturbance_tau_s: [0.3, 0.5]" in text
    path = tmp_path / "t.yaml"
    path.write_text(text.replace("  - tuning/", f"  - {CAMPAIGN_ROOT.parent}/tuning/"))
    with pytest.raises(ScenarioError) as e:
        check_tuning_campaign(load_campaign(path), "nmpc", check_controller("nmpc"))
    assert "grid.guidance.nmpc.disturbance_tau_s" in str(e.value) and "NmpcSettings defaults" in str(e.value)


# --------------------------------------------------------------------------- choice rule
def _table(j_default: float) -> pd.DataFrame:
    return pd.DataFrame({"tracking_weight_scale": [0.5, 1.0, 1.0, 2.0, 2.0, 4.0],
                         "disturbance_tau_s": [1.0, 1.0, 0.5, 0.5, 2.0, 2.0],
                         "objective": [1.10, j_default, 0.95, 0.945, 0.952, 0.946]})


def test_the_nmpc_choice_keeps_the_defaults_unless_beaten_beyond_the_noise():
    assert {k: choose(_table(0.95), REF, "nmpc")[k] for k in KEYS} == {"tracking_weight_scale": 1.0,
                                                                           "disturbance_tau_s": 1.0}


def test_otherwise_the_gentlest_nmpc_is_chosen_smallest_scale_then_longest_tau_then_least_j():
    # within 1 % of 0.945: (1, 0.5), (2, 0.5), (2, 2), (4, 2); the smallest scale wins over a lower J
    c = choose(_table(1.0), REF, "nmpc")
    assert (c["tracking_weight_scale"], c["disturbance_tau_s"]) == (1.0, 0.5)
    # at equal scale, the longest time constant, even against a lower J
    t = _table(1.0)
    t.loc[2, "objective"] = 2.0  # (1, 0.5) out
    c = choose(t, REF, "nmpc")
    assert (c["tracking_weight_scale"], c["disturbance_tau_s"]) == (2.0, 2.0)
    # at equal scale and time constant (a grid with repeated rows cannot hold that; J decides among the rest)
    t.loc[4, "objective"] = 2.0
    c = choose(t, REF, "nmpc")
    assert (c["tracking_weight_scale"], c["disturbance_tau_s"]) == (2.0, 0.5)


# --------------------------------------------------------------------------- tuning outputs
TINY = """name: tiny_nmpc
scenarios: [tiny.yaml]
controllers: [nmpc]
grid:
  guidance.nmpc.tracking_weight_scale: [1, 2]
  guidance.nmpc.disturbance_tau_s: [{tau_short}, {tau}]
seeds: [3, 4]
"""
TINY_SCN = """name: tiny
duration_s: 20
aircraft: {aircraft}
mission: {{type: circle, radius_m: 70}}
guidance: {{controller: nmpc}}
"""


TAU = DEFAULTS["disturbance_tau_s"]
assert DEFAULTS["tracking_weight_scale"] == 1.0  # the tiny grid's scales [1, 2] hold the default


def _fake_runs(campaign) -> pd.DataFrame:
    """A run table as the campaign driver writes it, scores made up: (2, TAU / 2) is best by 5 %."""
    rows = []
    for r in campaign.runs:
        s, tau = r.varied["guidance.nmpc.tracking_weight_scale"], r.varied["guidance.nmpc.disturbance_tau_s"]
        f = 0.95 if (s, tau) == (2, TAU / 2) else 1.0 + 0.02 * s * tau / TAU
        if (s, tau) == (1, TAU):
            f = 1.0
        rows.append({"scenario": r.scenario, "seed": r.seed, "status": "completed",
                     "guidance.nmpc.tracking_weight_scale": s, "guidance.nmpc.disturbance_tau_s": tau,
                     "xtrack_rms_settled_m": 1.0 * f * (1 + r.seed), "xtrack_max_settled_m": 2.0 * f * (1 + r.seed),
                     "bank_ref_step_mean_deg": 0.5 * f * (1 + r.seed)})
    return pd.DataFrame(rows)


def test_the_chosen_nmpc_values_are_written_beside_the_baselines_and_flown(aircraft, tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY_SCN.format(aircraft=aircraft))
    (tmp_path / "tune.yaml").write_text(TINY.format(tau_short=TAU / 2, tau=TAU))
    campaign = load_campaign(tmp_path / "tune.yaml")
    settings_type = check_controller("nmpc")
    assert check_tuning_campaign(campaign, "nmpc", settings_type) == str(aircraft)
    target = aircraft / GUIDANCE_FILE
    before = read_gains_file(target)
    out = tmp_path / "out"
    out.mkdir()
    doc = write_tuning(out, campaign, _fake_runs(campaign), "nmpc", settings_type, str(aircraft), failed_runs=0,
                       wall_time_s=1.0, write_to=target, existing=before)
    want = {"tracking_weight_scale": 2.0, "disturbance_tau_s": TAU / 2}
    assert {k: doc["chosen"][k] for k in KEYS} == want
    assert abs(doc["chosen"]["objective"] - 0.95) < 1e-12 and doc["px4_default"]["objective"] == 1.0
    assert "NmpcSettings defaults stay" in doc["choice_rule"] and "smallest tracking_weight_scale" in doc["choice_rule"]
    for name in ("tuning.csv", "tuning.json", "tuning.md", "objective.png"):
        assert (out / name).is_file(), name
    md = (out / "tuning.md").read_text()
    assert f"Chosen: tracking weights x2, disturbance tau {TAU / 2:g} s" in md and "NmpcSettings defaults" in md
    written = yaml.safe_load(target.read_text())
    assert written["l1"] == before["l1"] and written["npfg"] == before["npfg"]  # the baselines' sections kept
    assert {k: written["nmpc"][k] for k in KEYS} == want
    prov = written["nmpc"]["tuning"]
    assert prov["px4_default"] == {**DEFAULTS, "objective_value": 1.0}
    assert prov["grid"] == {"tracking_weight_scale": [1.0, 2.0], "disturbance_tau_s": [TAU / 2, TAU]}
    assert prov["training"] == ["tiny"] and prov["seeds"] == [3, 4] and prov["campaign"] == "tiny_nmpc"
    # the file round trip: read back as the tuned values, filled into a scenario that sets neither key
    assert tuned_gains(str(aircraft), {"nmpc": settings_type})["nmpc"] == want
    assert _gains(_scn(aircraft)) == {**want, "source": "tuned"}


# --------------------------------------------------------------------------- the fill
def test_tuned_nmpc_values_are_filled_in_like_the_baselines(aircraft):
    assert _gains(_scn(aircraft)) == {**DEFAULTS, "source": "px4"}  # no nmpc section: the defaults, said so
    _with_nmpc(aircraft, "nmpc: {tracking_weight_scale: 2.0, disturbance_tau_s: 0.5, tuning: {objective: x}}\n")
    scn = validate_scenario(_scn(aircraft))
    assert scn.guidance.gains_of("nmpc") == {**TUNED, "source": "tuned"}
    assert (scn.guidance.nmpc.tracking_weight_scale, scn.guidance.nmpc.disturbance_tau_s) == (2.0, 0.5)
    assert scn.guidance.gains_of("l1")["source"] == "tuned"  # the baselines' sections still read
    assert _gains(_scn(aircraft, baseline_gains="px4")) == {**DEFAULTS, "source": "px4"}
    assert _gains(_scn(aircraft, nmpc={"tracking_weight_scale": 3})) == {
        "tracking_weight_scale": 3.0, "disturbance_tau_s": 0.5, "source": "scenario+tuned"}
    assert _gains(_scn(aircraft, nmpc=dict(DEFAULTS))) == {**DEFAULTS, "source": "scenario"}
    # a resolved scenario flies the same values from the same source, whatever the file says later
    resolved = scn.resolved_dict()
    assert resolved["guidance"]["nmpc"]["filled"] == {"source": "tuned", **TUNED}
    (aircraft / GUIDANCE_FILE).write_text("nmpc: {tracking_weight_scale: 4.0, disturbance_tau_s: 2.0}\n")
    assert _gains(resolved) == {**TUNED, "source": "tuned"}
    resolved["guidance"]["nmpc"]["tracking_weight_scale"] = 3.0
    assert _gains(resolved) == {"tracking_weight_scale": 3.0, "disturbance_tau_s": 0.5, "source": "scenario+tuned"}


@pytest.mark.parametrize("section, field", [
    ("nmpc: {tracking_weight_scale: 2.0, disturbance_tau_s: 0.5, horizon: 80}\n", "nmpc.horizon"),
    ("nmpc: {tracking_weight_scale: fast, disturbance_tau_s: 0.5}\n", "nmpc.tracking_weight_scale"),
    ("nmpc: {tracking_weight_scale: 2.0, disturbance_tau_s: -1}\n", "nmpc.disturbance_tau_s"),
    ("nmpc: {tracking_weight_scale: 2.0}\n", "nmpc.disturbance_tau_s"),
    ("nmpc: [2.0, 0.5]\n", "nmpc"),
])
def test_a_bad_nmpc_section_is_bad_input_naming_file_and_key(aircraft, tmp_path, capsys, section, field):
    _with_nmpc(aircraft, section)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_scn(aircraft)))
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    msg = str(e.value)
    assert str(path) in msg and str(aircraft / GUIDANCE_FILE) in msg and f"{field}:" in msg
    # the command line: exit 2, nothing flown
    assert main(["run", str(path), "--no-rrd", "--no-progress", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert str(aircraft / GUIDANCE_FILE) in err and field in err and not (tmp_path / "o").exists()


def test_both_nmpc_keys_given_read_no_file(aircraft):
    _with_nmpc(aircraft, "nmpc: {tracking_weight_scale: -1, disturbance_tau_s: 0.5}\n")
    doc = _scn(aircraft, nmpc=dict(TUNED), l1={"period_s": 20.0, "damping": 0.75},
               npfg={"period_s": 10.0, "damping": 0.7}, **plugin_tunable_sections())
    assert _gains(doc) == {**TUNED, "source": "scenario"}


# --------------------------------------------------------------------------- reproduction
def test_the_reproduction_flies_the_untuned_nmpc_whatever_the_aircraft_holds(aircraft, monkeypatch):
    """A tuned nmpc section changes the NMPC an ordinary scenario flies, never a reproduce case's."""
    import harness.guidance_gains as gg
    from harness.reproduce.cases import load_overrides, paper_cases
    from harness.scenario import resolve_scenario_path

    _with_nmpc(aircraft, "nmpc: {tracking_weight_scale: 4.0, disturbance_tau_s: 0.3}\n")
    monkeypatch.setattr(gg, "guidance_file", lambda name: aircraft / GUIDANCE_FILE)
    cases = [c for c in paper_cases() if c.controller == "nmpc"]
    assert cases
    for case in cases:
        plain = load_scenario(resolve_scenario_path(case.scenario),
                              [*case.overrides, f"guidance.controller={case.controller}"])
        assert plain.guidance.gains_of("nmpc")["source"] == "tuned", case.case_id  # without the pin: a leak
        scn = load_scenario(resolve_scenario_path(case.scenario), load_overrides(case))
        assert scn.guidance.gains_of("nmpc") == {**DEFAULTS, "source": "px4"}, case.case_id
        nmpc = scn.guidance.nmpc.model_dump(exclude={"filled"})
        assert nmpc == NmpcSettings.model_validate(
            {k: v for k, v in plain.guidance.nmpc.model_dump(exclude={"filled"}).items() if k not in KEYS}
        ).model_dump(), case.case_id
    # the baselines' cases are loaded as before
    base = [c for c in paper_cases() if c.controller != "nmpc"]
    assert all(load_overrides(c) == [*c.overrides, f"guidance.controller={c.controller}"] for c in base)


# --------------------------------------------------------------------------- reported
def test_a_run_reports_the_tuned_nmpc_values_in_metrics_and_compare(aircraft, tmp_path):
    _with_nmpc(aircraft, "nmpc: {tracking_weight_scale: 2.0, disturbance_tau_s: 0.5}\n")
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_scn(aircraft)))
    assert main(["run", str(path), "--duration", "2", "--no-rrd", "--no-progress", "--out", str(tmp_path / "o")]) == 0
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert metrics["guidance_gains"] == {"period_s": None, "damping": None, **TUNED, "source": "tuned"}
    assert gains_text(metrics) == "tracking weights x2, disturbance tau 0.5 s (tuned)"
    resolved = yaml.safe_load((tmp_path / "o" / "scenario.yaml").read_text())
    assert resolved["guidance"]["nmpc"]["filled"] == {"source": "tuned", **TUNED}
    assert gains_text({"guidance_gains": {"period_s": 14.0, "damping": 0.8, "source": "tuned"}}) == \
        "period 14 s, damping 0.8 (tuned)"

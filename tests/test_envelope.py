"""Physically impossible requests are bad input: exit 2 before anything is created."""

from __future__ import annotations

import pytest

from harness.cli import main
from harness.envelope import MAX_DURATION_S, MIN_ALT_M, load_envelope
from harness.plant.jsbsim_plant import JSBSimPlant, PlantError
from harness.preflight import check_trim
from harness.scenario import ScenarioError, validate_scenario

BASE = """name: env
duration_s: 5
mission: {type: circle, radius_m: 60}
guidance: {controller: l1}
"""


def test_envelope_file_matches_what_jsbsim_trims():
    """The documented stall and maximum airspeeds are the edges of the trimmable range."""
    env = load_envelope("techpod")
    for v, ok in ((env.stall_airspeed_mps - 0.05, False), (env.stall_airspeed_mps, True),
                  (env.max_airspeed_mps, True), (env.max_airspeed_mps + 1.0, False)):
        plant = JSBSimPlant("techpod")
        if ok:
            plant.reset(0.0, 0.0, 100.0, v, 0.0, 0.0, (0.0, 0.0, 0.0))
        else:
            with pytest.raises(PlantError, match="trim failed"):
                plant.reset(0.0, 0.0, 100.0, v, 0.0, 0.0, (0.0, 0.0, 0.0))


@pytest.mark.parametrize(("override", "field", "words"), [
    ("initial.airspeed_mps=8", "initial.airspeed_mps", "below the aircraft's stall speed 9.3 m/s"),
    ("setpoints.airspeed_mps=9", "setpoints.airspeed_mps", "below the aircraft's stall speed"),
    ("setpoints.airspeed_mps=30", "setpoints.airspeed_mps", "above the aircraft's maximum level-flight airspeed 22"),
    ("initial.airspeed_mps=25", "initial.airspeed_mps", "above the aircraft's maximum"),
    ("setpoints.alt_m=5", "setpoints.alt_m", f"below the minimum clearance of {MIN_ALT_M:g} m"),
    ("initial.alt_m=-3", "initial.alt_m", "below the minimum clearance"),
    ("duration_s=1e308", "duration_s", f"less than or equal to {MAX_DURATION_S:g}"),
    ("duration_s=.inf", "duration_s", "finite number"),
    ("initial.north_m=1e308", "initial.north_m", "less than or equal to"),
    ("seed=99999999999999999999", "seed", "less than or equal to"),
])
def test_impossible_requests_exit_2_before_anything_exists(tmp_path, capsys, monkeypatch, override, field, words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "env.yaml").write_text(BASE)
    rc = main(["run", "env.yaml", "--set", override])
    err = capsys.readouterr().err
    assert rc == 2 and f"env.yaml: {field}: " in err and words in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["env.yaml"]


def test_duration_option_overflow_is_bad_input(tmp_path, capsys):
    (tmp_path / "env.yaml").write_text(BASE)
    rc = main(["run", str(tmp_path / "env.yaml"), "--duration", "1e308", "--out", str(tmp_path / "o")])
    assert rc == 2 and "duration_s" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_untrimmable_state_is_found_before_the_run_directory(tmp_path, capsys, caplog):
    """Inside the airspeed envelope but too high for the air to carry it: JSBSim's trim
    fails, and the CLI reports that before creating the run directory, in one message that
    carries JSBSim's own reason (not also as a separate JSBSim log line)."""
    (tmp_path / "env.yaml").write_text(BASE + "initial: {alt_m: 15000}\nsetpoints: {alt_m: 15000}\n")
    scn_path = tmp_path / "env.yaml"
    for cmd in (["run", str(scn_path)], ["compare", str(scn_path), "--controllers", "l1"]):
        caplog.clear()
        rc = main([*cmd, "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err
        assert rc == 2 and f"{scn_path}: initial: the techpod cannot be trimmed" in err, err
        assert "trim failed at 14.0 m/s: Trim Failed (" in err and "trimmable" in err, err
        assert not [r for r in caplog.records if r.name == "harness.plant.jsbsim_plant"]
        assert not (tmp_path / "o").exists()


def test_check_trim_passes_the_shipped_state_and_skips_the_kinematic_plant():
    scn = validate_scenario({"name": "t", "duration_s": 5, "mission": {"type": "circle", "radius_m": 60}})
    check_trim(scn, "t.yaml")
    high = {"name": "t", "duration_s": 5, "mission": {"type": "circle", "radius_m": 60},
            "initial": {"alt_m": 15000}}
    with pytest.raises(ScenarioError, match="cannot be trimmed"):
        check_trim(validate_scenario(high), "t.yaml")
    check_trim(validate_scenario({**high, "plant": "kinematic"}), "t.yaml")

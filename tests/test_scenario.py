"""Scenario schema (``docs/scenario-format.md``): defaults, wind forms, overrides, round trip, feasibility."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
import yaml

from harness.scenario import (
    NMPC_WEIGHT_PRESETS,
    AirspeedSensor,
    AttitudeSensor,
    GnssSensor,
    ImuSensor,
    ScenarioError,
    apply_overrides,
    dump_scenario,
    load_scenario,
    validate_scenario,
)

BASE = {"name": "t", "duration_s": 10, "mission": {"type": "circle", "radius_m": 60}}


def test_defaults_fill_everything_but_the_required_keys():
    scn = validate_scenario(dict(BASE))
    assert scn.plant == "jsbsim" and scn.guidance.controller == "nmpc"
    assert scn.guidance.nmpc.horizon == 40 and scn.guidance.nmpc.dt_s == 0.1
    assert scn.guidance.bank_limit_rad == pytest.approx(math.radians(35))
    for missing in ("name", "duration_s", "mission"):
        doc = {k: v for k, v in BASE.items() if k != missing}
        with pytest.raises(ScenarioError, match=missing):
            validate_scenario(doc, "f.yaml")


@pytest.mark.parametrize("from_deg, expected", [(90, (0.0, -10.0)), (0, (-10.0, 0.0)), (270, (0.0, 10.0)),
                                                (180, (10.0, 0.0))])
def test_speed_from_means_the_same_as_the_vector(from_deg, expected):
    a = validate_scenario({**BASE, "wind": {"steady": {"speed_mps": 10, "from_deg": from_deg}}})
    b = validate_scenario({**BASE, "wind": {"steady": {"north_mps": expected[0], "east_mps": expected[1]}}})
    assert a.wind.steady.ned_mps() == b.wind.steady.ned_mps()


def test_mixed_wind_forms_are_rejected():
    with pytest.raises(ScenarioError, match="wind.steady"):
        validate_scenario({**BASE, "wind": {"steady": {"speed_mps": 10, "from_deg": 90, "east_mps": 1}}}, "f")


def test_overrides_are_yaml_typed_and_create_paths():
    doc = apply_overrides({**BASE}, ["guidance.nmpc.horizon=80", "wind.steady.east_mps=-8", "plant=kinematic"])
    scn = validate_scenario(doc)
    assert scn.guidance.nmpc.horizon == 80 and scn.wind.steady.east_mps == -8.0 and scn.plant == "kinematic"
    with pytest.raises(ScenarioError, match="KEY.PATH=VALUE"):
        apply_overrides({}, ["nonsense"])


def test_resolved_scenario_reloads_identically(tmp_path):
    scn = validate_scenario({**BASE, "wind": {"steady": {"speed_mps": 4, "from_deg": 30}}})
    path = tmp_path / "scenario.yaml"
    dump_scenario(scn, path)
    again = load_scenario(path)
    assert again.model_dump() == {**scn.model_dump(), "roll_model": again.roll_model.model_dump()}
    assert yaml.safe_load(path.read_text())["roll_model"]["b0"] == pytest.approx(scn.resolved_roll_model().b0)


def test_feasibility_warning_for_arcs_tighter_than_the_downwind_turn():
    calm = validate_scenario(dict(BASE))
    assert calm.feasibility_warnings() == []
    windy = validate_scenario({**BASE, "wind": {"steady": {"east_mps": -10}}})
    (warning,) = windy.feasibility_warnings()
    # (14 + 10)^2 / (g tan 35 deg) = 83.9 m > 60 m
    assert "mission.radius_m" in warning and "83.9 m" in warning


def _nmpc(**nmpc):
    return validate_scenario({**BASE, "guidance": {"nmpc": nmpc}}, "f.yaml").guidance.nmpc


def test_nmpc_weights_start_from_the_preset_and_keys_override_it():
    assert _nmpc().weights_preset == "acado_sim"
    assert _nmpc().weights.model_dump() == NMPC_WEIGHT_PRESETS["acado_sim"]
    for name, values in NMPC_WEIGHT_PRESETS.items():
        assert _nmpc(weights_preset=name).weights.model_dump() == values
    w = _nmpc(weights_preset="paper_table", weights={"e_t": 0.5}).weights
    assert w.e_t == 0.5 and w.e_chi == NMPC_WEIGHT_PRESETS["paper_table"]["e_chi"]
    # the paper's printed simulation table (seed section "simulation settings")
    assert NMPC_WEIGHT_PRESETS["paper_table"] == dict(
        e_t=0.01, e_chi=1.0, mu=0.1, q_mu=0.01, mu_r=10.0, plan_change=100.0,
        e_t_terminal=0.1, e_chi_terminal=10.0, mu_terminal=0.0, q_mu_terminal=0.01)


def test_resolved_weights_reload_to_the_same_numbers(tmp_path):
    scn = validate_scenario({**BASE, "guidance": {"nmpc": {"weights_preset": "paper_flight",
                                                           "weights": {"mu_r": 3.0}}}})
    dump_scenario(scn, tmp_path / "s.yaml")
    again = load_scenario(tmp_path / "s.yaml")
    assert again.guidance.nmpc == scn.guidance.nmpc


def test_bad_preset_or_weight_names_the_field():
    with pytest.raises(ScenarioError, match=r"guidance\.nmpc\.weights_preset"):
        validate_scenario({**BASE, "guidance": {"nmpc": {"weights_preset": "paper"}}}, "f.yaml")
    with pytest.raises(ScenarioError, match=r"guidance\.nmpc\.weights\.e_tt"):
        validate_scenario({**BASE, "guidance": {"nmpc": {"weights": {"e_tt": 1.0}}}}, "f.yaml")
    with pytest.raises(ScenarioError, match=r"guidance\.nmpc\.weights\.e_t"):
        validate_scenario({**BASE, "guidance": {"nmpc": {"weights": {"e_t": -1.0}}}}, "f.yaml")


def test_typical_sensors_are_the_sensor_models_documented_defaults():
    """The default ``typical`` preset resolves to the numbers the sensor models (and their docs) state."""
    sensors = validate_scenario(dict(BASE)).sensors
    assert sensors.preset == "typical"
    assert (sensors.gnss, sensors.airspeed, sensors.attitude, sensors.imu) == (
        GnssSensor(), AirspeedSensor(), AttitudeSensor(), ImuSensor())
    given = validate_scenario({**BASE, "sensors": {"preset": "typical", "gnss": {"latency_s": 0.2}}}).sensors
    assert given.gnss == GnssSensor(latency_s=0.2)
    ideal = validate_scenario({**BASE, "sensors": {"preset": "ideal", "gnss": {"latency_s": 0.2}}}).sensors
    assert ideal.gnss.latency_s == 0.2 and ideal.gnss.pos_sigma_m == 0.0 and ideal.imu.accel_sigma_mps2 == 0.0


@pytest.mark.parametrize("name", ["examples/dubins_5wp", "examples/gusty_turbulent_line", "paper/loiter_strong_wind"])
def test_scenario_yaml_is_the_text_of_the_pure_python_dumper(tmp_path, name):
    """``dump_scenario`` uses libyaml's emitter where it exists: the same text as ``yaml.safe_dump``."""
    scn = load_scenario(Path(__file__).parents[1] / "scenarios" / f"{name}.yaml")
    dump_scenario(scn, tmp_path / "scenario.yaml")
    assert (tmp_path / "scenario.yaml").read_text() == yaml.safe_dump(scn.resolved_dict(), sort_keys=False)


@pytest.mark.parametrize("text, key", [
    ("name: t\nduration_s: 10\nmission: {type: circle, radius_m: 60}\nname: u\n", "name"),
    ("name: t\nduration_s: 10\nmission: {type: circle, radius_m: 60}\n"
     "wind:\n  steady: {speed_mps: 3, from_deg: 10}\n  steady: {speed_mps: 9, from_deg: 10}\n", "steady"),
    ("name: t\nduration_s: 10\nmission: {type: circle, radius_m: 60, radius_m: 90}\n", "radius_m"),
])
def test_a_repeated_key_is_refused_not_silently_replaced(tmp_path, text, key):
    path = tmp_path / "dup.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=f"found duplicate key '{key}'") as e:
        load_scenario(path)
    assert str(e.value).startswith(f"{path}: not valid YAML")


def test_a_merge_key_may_still_be_overridden_and_set_values_are_checked(tmp_path):
    path = tmp_path / "merge.yaml"
    path.write_text("name: t\nduration_s: 10\nmission: {type: circle, radius_m: 60}\n"
                    "wind:\n  steady: &w {speed_mps: 3, from_deg: 10}\n"
                    "  schedule: [{at_s: 5, steady: {<<: *w, speed_mps: 6}}]\n")
    scn = load_scenario(path)
    assert (scn.wind.schedule[0].steady.speed_mps, scn.wind.schedule[0].steady.from_deg) == (6.0, 10.0)
    with pytest.raises(ScenarioError, match="found duplicate key 'speed_mps'"):
        load_scenario(path, ["wind.steady={speed_mps: 3, speed_mps: 4}"])


@pytest.mark.parametrize("overrides, field", [
    (["duration_s=true"], "duration_s"),
    (["seed=yes"], "seed"),
    (["initial.bank_deg=yes"], "initial.bank_deg"),
    (["guidance.latency_ms=on"], "guidance.latency_ms"),
    (["guidance.nmpc.horizon=true"], "guidance.nmpc.horizon"),
    (["mission.center_m=[true, 0]"], "mission.center_m"),
    (["mission={type: dubins, waypoints: [[0, 0, 0], [100, 0, no]]}"], "mission.waypoints"),
    (["wind.gusts=[{start_s: 1, duration_s: on}]"], "wind.gusts.0.duration_s"),
])
def test_a_yaml_boolean_is_not_taken_for_a_number(overrides, field):
    """``bank_deg: yes`` was flown as 1 deg (pydantic reads True as 1)."""
    with pytest.raises(ScenarioError, match="expected a number, not a boolean") as e:
        validate_scenario(apply_overrides(copy.deepcopy(BASE), overrides), "f")
    assert e.value.field == field


def test_booleans_still_set_boolean_keys():
    overrides = ["guidance.nmpc.codegen=no", "guidance.npfg.period_lb=off", "mission.direction=ccw"]
    scn = validate_scenario(apply_overrides(copy.deepcopy(BASE), overrides))
    assert scn.guidance.nmpc.codegen is False and scn.guidance.npfg.period_lb is False


@pytest.mark.parametrize("value", ["soon", -3, 5000])
def test_a_union_key_is_named_plainly_with_every_alternative(value):
    """It read ``guidance.latency_ms.constrained-float: Input should be a valid number``."""
    with pytest.raises(ScenarioError) as e:
        validate_scenario({**BASE, "guidance": {"latency_ms": value}}, "f")
    assert e.value.field == "guidance.latency_ms"
    assert "or Input should be 'measured'" in e.value.message


def test_an_error_in_a_set_value_says_it_came_from_set(tmp_path):
    """A bad value given by ``--set`` is reported as the override's, a bad value of the file
    as the file's (both still naming the file and the field)."""
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(BASE))
    with pytest.raises(ScenarioError) as e:
        load_scenario(path, ["seed=4", "guidance.latency_ms=-5"])
    assert e.value.field == "guidance.latency_ms"
    assert str(e.value).startswith(f"{path}: guidance.latency_ms: ")
    assert str(e.value).endswith("(got -5) (from --set guidance.latency_ms=-5)")
    with pytest.raises(ScenarioError) as e:
        load_scenario(path, ["wind={steady: {speed_mps: -1, from_deg: 0}}"])
    assert e.value.field.startswith("wind.steady.speed_mps")
    assert str(e.value).endswith("(from --set wind={steady: {speed_mps: -1, from_deg: 0}})")
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**BASE, "seed": -1}))
    with pytest.raises(ScenarioError) as e:
        load_scenario(bad, ["guidance.latency_ms=25"])
    assert e.value.field == "seed" and "--set" not in str(e.value)


@pytest.mark.parametrize("doc, field", [
    ({**BASE, "wind": {"steady": 3}}, "wind.steady"),
    ({**BASE, "wind": [1]}, "wind"),
    ({**BASE, "mission": 5}, "mission"),
])
def test_a_value_where_a_section_belongs_is_named_in_the_files_terms(doc, field):
    """Not pydantic's 'instance of SteadyWind': the file's words, the field and the value."""
    with pytest.raises(ScenarioError) as e:
        validate_scenario(doc, "f.yaml")
    assert e.value.field == field
    assert e.value.message.startswith("expected a mapping of keys (got ")
    assert "instance of" not in str(e.value)

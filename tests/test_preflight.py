"""Checks before anything is created (harness/preflight.py): a mission over at the start."""

from __future__ import annotations

import pytest

from harness.preflight import check_mission_start
from harness.scenario import ScenarioError, validate_scenario

LINE = {"name": "t", "duration_s": 5, "mission": {"type": "line", "start_m": [0, 0], "end_m": [200, 0]}}


@pytest.mark.parametrize("north_m, east_m", [(300.0, 0.0), (200.5, -40.0)])
def test_a_start_past_the_end_of_a_line_is_bad_input(north_m, east_m):
    scn = validate_scenario({**LINE, "initial": {"north_m": north_m, "east_m": east_m}})
    with pytest.raises(ScenarioError) as e:
        check_mission_start(scn, "t.yaml")
    assert e.value.field == "initial"
    assert str(e.value).startswith("t.yaml: initial: the aircraft starts at north") and "past the end" in str(e.value)


@pytest.mark.parametrize("doc", [
    {**LINE, "initial": {"north_m": 199.0}},  # before the end: flies the last metre
    {**LINE, "initial": {"north_m": -500.0, "east_m": 80.0}},  # behind the start
    {"name": "t", "duration_s": 5, "initial": {"north_m": 900.0},
     "mission": {"type": "box", "size_m": [300, 200], "turn_radius_m": 50}},  # a loop never ends
    {"name": "t", "duration_s": 5, "initial": {"north_m": 900.0}, "mission": {"type": "circle", "radius_m": 60}},
    {"name": "t", "duration_s": 5, "guidance": {"controller": "scripted"}},  # no mission
])
def test_missions_that_have_something_left_to_fly_pass(doc):
    check_mission_start(validate_scenario(doc), "t.yaml")

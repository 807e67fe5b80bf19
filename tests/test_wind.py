"""Wind fields: steady, schedule, 1-cosine gusts (turbulence is JSBSim's, see test_inner_loop)."""

from __future__ import annotations

import pytest

from harness.scenario import Wind
from harness.wind import OneMinusCosineGust, WindField


def test_steady_and_schedule_step_changes():
    w = WindField(Wind.model_validate({"steady": {"speed_mps": 10, "from_deg": 90},
                                       "schedule": [{"at_s": 5, "steady": {"north_mps": 2, "east_mps": 1}}]}))
    assert w(0.0) == (0.0, -10.0, 0.0) and w(4.999) == (0.0, -10.0, 0.0)
    assert w(5.0) == (2.0, 1.0, 0.0) and w(100.0) == (2.0, 1.0, 0.0)


def test_one_minus_cosine_gust_shape():
    g = OneMinusCosineGust(10.0, 4.0, (0.0, 6.0, -2.0))
    assert g.at(9.99) == (0.0, 0.0, 0.0) and g.at(14.01) == (0.0, 0.0, 0.0)
    assert g.at(12.0) == pytest.approx((0.0, 6.0, -2.0))  # peak in the middle
    assert g.at(11.0)[1] == pytest.approx(3.0)  # half way up at a quarter
    field = WindField(Wind.model_validate({"steady": {"north_mps": 1}, "gusts": [
        {"start_s": 10, "duration_s": 4, "east_mps": 6}]}))
    assert field(12.0) == pytest.approx((1.0, 6.0, 0.0))


def test_a_steady_wind_alone_is_a_constant_and_a_schedule_or_gust_is_not():
    steady = WindField(Wind.model_validate({"steady": {"speed_mps": 10, "from_deg": 90}}))
    assert steady.constant == (0.0, -10.0, 0.0)
    assert all(steady(t) == steady.constant for t in (0.0, 7.5, 1e4))
    assert WindField(Wind.model_validate({"steady": {"north_mps": 1}, "schedule": [
        {"at_s": 5, "steady": {"north_mps": 2}}]})).constant is None
    gusty = WindField(Wind.model_validate({"steady": {"north_mps": 1}, "gusts": [
        {"start_s": 10, "duration_s": 4, "east_mps": 6}]}))
    assert gusty.constant is None and gusty(0.0) == (1.0, 0.0, 0.0)


def test_phases_and_event_times_are_what_a_run_of_that_length_flies() -> None:
    w = WindField(Wind.model_validate({
        "steady": {"speed_mps": 4, "from_deg": 0},
        "schedule": [{"at_s": 10, "steady": {"north_mps": 0, "east_mps": -9}},
                     {"at_s": 90, "steady": {"north_mps": 1}}],
        "gusts": [{"start_s": 5, "duration_s": 2, "east_mps": 3}, {"start_s": 70, "duration_s": 2}]}))
    phases = w.phases(60.0)
    assert [p[0] for p in phases] == [0.0, 10.0] and phases[1][1:] == (0.0, -9.0)
    assert abs(phases[0][1] + 4.0) < 1e-12 and abs(phases[0][2]) < 1e-12
    assert w.event_times(60.0) == (5.0, 10.0)

"""The pure-pursuit plug-in: its geometry, and a flight through the harness.

Run from this folder with the harness and this package installed: ``python -m pytest -q tests``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fw_pure_pursuit import LAW
from fw_pure_pursuit.law import PurePursuitGuidance, PurePursuitSettings

from controllers.guidance.base import GuidanceInput
from controllers.registry import laws
from harness.mission.geometry import Line
from harness.plant.state import AircraftState

BANK_LIMIT = math.radians(35)


def _state(north: float, east: float, vn: float, ve: float) -> AircraftState:
    fields = dict.fromkeys(AircraftState.__dataclass_fields__, 0.0)
    fields.update(north_m=north, east_m=east, alt_m=100.0, vn_mps=vn, ve_mps=ve, groundspeed_mps=math.hypot(vn, ve),
                  airspeed_mps=14.0, course_rad=math.atan2(ve, vn))
    return AircraftState.of(**fields)


def _input(state: AircraftState) -> GuidanceInput:
    return GuidanceInput(t_s=0.0, state=state, wind_ned_mps=np.zeros(3), active=Line((0.0, 0.0), (1000.0, 0.0)),
                         next=None)


def test_the_law_is_registered_from_its_entry_point():
    law = laws()["pure_pursuit"]
    assert law == LAW and "fw-pure-pursuit" in law.origin
    assert law.settings_model() is PurePursuitSettings and law.tunable == ("lookahead_m", "gain")


def test_on_the_line_flying_along_it_is_wings_level():
    g = PurePursuitGuidance(BANK_LIMIT, lookahead_m=40.0)
    out = g.step(_input(_state(100.0, 0.0, 14.0, 0.0)))
    assert out.bank_ref_rad == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(out.lookahead_ne, [140.0, 0.0])


def test_left_of_the_line_banks_right_by_the_pure_pursuit_law():
    g = PurePursuitGuidance(BANK_LIMIT, lookahead_m=40.0)
    out = g.step(_input(_state(100.0, -10.0, 14.0, 0.0)))  # 10 m west of a line flown north
    eta = math.atan2(10.0, 40.0)
    expected = math.atan(2 * 14.0**2 * math.sin(eta) / math.hypot(40.0, 10.0) / 9.80665)
    assert out.bank_ref_rad == pytest.approx(expected, rel=1e-9) and out.bank_ref_rad > 0


def test_the_bank_reference_is_clipped_to_the_limit():
    g = PurePursuitGuidance(BANK_LIMIT, lookahead_m=5.0)
    out = g.step(_input(_state(100.0, 0.0, -14.0, 0.0)))  # flying away from the aim point
    assert abs(out.bank_ref_rad) == pytest.approx(BANK_LIMIT)


def test_it_flies_a_shipped_scenario_through_the_harness():
    import harness

    r = harness.simulate("line_crosswind", controller="pure_pursuit",
                         overrides={"duration_s": 40, "guidance.pure_pursuit.lookahead_m": 50})
    assert r.completed and r.metrics["controller"] == "pure_pursuit"
    assert r.scenario.guidance.pure_pursuit.lookahead_m == 50
    assert r.metrics["xtrack_rms_settled_m"] < 2.0

"""Roll identification on the real JSBSim loop (issue 4 acceptance)."""

from __future__ import annotations

import pytest
import yaml

from controllers.autopilot import load_gains
from harness import AIRCRAFT_ROOT
from harness.scenario import load_aircraft_roll_model
from harness.sysid.cli import identify_jsbsim
from harness.sysid.report import write_report


@pytest.fixture(scope="module")
def shipped_gains_result():
    return identify_jsbsim("techpod", 14.0)


def test_second_order_model_fits_held_out_manoeuvres(shipped_gains_result, tmp_path):
    result = shipped_gains_result
    fit = result.roll_model
    assert fit.fit_val_percent >= 90.0
    assert len(result.validation_traces) == 6
    assert 0.8 < fit.dc_gain < 1.3
    write_report(result, tmp_path, rrd=False)
    doc = yaml.safe_load((tmp_path / "roll_model.yaml").read_text())
    assert doc["b0"] == pytest.approx(fit.b0) and doc["fit_percent"] == pytest.approx(fit.fit_val_percent)


def test_shipped_roll_model_is_not_stale(shipped_gains_result):
    """aircraft/techpod/roll_model.yaml must match a fresh identification with the shipped gains."""
    shipped = load_aircraft_roll_model("techpod")
    fresh = shipped_gains_result.roll_model
    for name in ("b0", "a1", "a0"):
        assert getattr(shipped, name) == pytest.approx(getattr(fresh, name), rel=0.05), name
    doc = yaml.safe_load((AIRCRAFT_ROOT / "techpod" / "roll_model.yaml").read_text())
    assert doc["experiment"]["airspeed_mps"] == 14.0


def test_slower_roll_loop_gives_a_slower_identified_model(shipped_gains_result):
    gains = load_gains("techpod")
    gains.roll.time_constant_s *= 1.75  # 0.4 s -> 0.7 s: the angle loop is slower
    slow = identify_jsbsim("techpod", 14.0, gains=gains).roll_model
    assert slow.omega_n_rps < 0.85 * shipped_gains_result.roll_model.omega_n_rps

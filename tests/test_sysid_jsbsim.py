"""Roll identification on the real JSBSim loop: the tool runs end to end and the identified
model is a stable, plausible 2nd-order closed loop.

The >= 90 % validation-fit target of issue 4 is not met yet (about 72 %); this test checks
what holds today and the figure is tracked in the issue, not hidden by a loosened bound.
"""

from __future__ import annotations

from harness.sysid.cli import identify_jsbsim
from harness.sysid.report import write_report


def test_sysid_on_jsbsim_identifies_a_stable_second_order_loop(tmp_path):
    result = identify_jsbsim("techpod", 14.0)
    fit = result.roll_model
    assert fit.a0 > 0 and fit.a1 > 0 and fit.b0 > 0
    assert 1.5 < fit.omega_n_rps < 8.0
    assert 0.4 < fit.zeta < 1.5
    assert 0.8 < fit.dc_gain < 1.3  # the loop tracks the reference in steady state
    assert len(result.table) >= 16 and all(row.fit_val is not None for row in result.table)
    files = write_report(result, tmp_path, rrd=False)
    assert (tmp_path / "roll_model.yaml").is_file() and (tmp_path / "sysid.md").is_file()
    assert files is not None

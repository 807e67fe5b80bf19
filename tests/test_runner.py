"""The run loop on the real plant: determinism per seed, run-directory contract, kinematic plant."""

from __future__ import annotations

import numpy as np
import pytest

from harness.cli import main, resolve_scenario_path
from harness.outputs import read_timeseries_csv
from harness.runner import RunOptions, simulate
from harness.scenario import load_scenario

from support import check_run_dir


def _run(name: str, *overrides: str):
    scn = load_scenario(resolve_scenario_path(name), list(overrides))
    return simulate(scn, options=RunOptions(progress=False))


@pytest.mark.parametrize("controller", ["nmpc", "l1"])
def test_same_seed_same_trajectory_other_seed_other_trajectory(controller):
    kw = ("duration_s=25", f"guidance.controller={controller}")
    a = _run("gusty_turbulent_line", *kw, "seed=3")
    b = _run("gusty_turbulent_line", *kw, "seed=3")
    c = _run("gusty_turbulent_line", *kw, "seed=4")
    for col in ("north_m", "east_m", "bank_ref_rad", "wind_n_mps", "xtrack_m"):
        np.testing.assert_array_equal(a.columns[col], b.columns[col])
    assert not np.array_equal(a.columns["wind_n_mps"], c.columns["wind_n_mps"])
    assert not np.array_equal(a.columns["north_m"], c.columns["north_m"])


def test_real_run_directory_passes_the_contract_checker(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "dubins_5wp", "--controller", "nmpc", "--out", str(out), "--duration", "30"]) == 0
    assert check_run_dir(out) == []
    cols = read_timeseries_csv(out / "timeseries.csv")
    assert len(cols["t_s"]) == 601  # 20 Hz for 30 s, both ends
    assert np.all(np.diff(cols["t_s"]) > 0)


def test_kinematic_plant_flies_the_roll_model_without_autopilot():
    res = _run("loiter_strong_wind", "plant=kinematic", "guidance.controller=nmpc")
    assert res.completed and res.plant == "kinematic"
    assert np.all(np.isnan(res.columns["throttle"]))  # no engine model (docs/run-directory.md)
    # no wind estimation error, no roll-model mismatch: exactly the air-relative speed set
    assert np.allclose(res.columns["airspeed_mps"], 14.0)


def test_warnings_once_lets_each_message_through_once(caplog):
    import logging

    from harness.runner import log as runner_log
    from harness.runner import warnings_once

    with caplog.at_level(logging.WARNING, logger="harness.runner"):
        with warnings_once():
            for _ in range(3):
                runner_log.warning("same %s", "news")
            runner_log.warning("other news")
        runner_log.warning("same %s", "news")  # outside: logged again
    assert [r.getMessage() for r in caplog.records] == ["same news", "other news", "same news"]

"""The run loop on the real plant: determinism per seed, run-directory contract, kinematic plant."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from harness import native_build
from harness.cli import main, resolve_scenario_path
from harness.metrics import compute_metrics
from harness.outputs import read_timeseries_csv
from harness.plant.state import AircraftState
from harness.runner import PLANT_DT_S, RunOptions, simulate, trimmed_jsbsim_plant
from harness.scenario import load_scenario
from harness.wind import WindField

from support import check_run_dir, without_compiler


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


def test_the_run_starts_from_the_plant_the_preflight_trims():
    """``trimmed_jsbsim_plant`` (also the preflight's trim) is the run's plant: the run's first row is its
    trimmed state exactly, seeded turbulence included."""
    scn = load_scenario(resolve_scenario_path("gusty_turbulent_line"),
                        ["duration_s=1", "initial.bank_deg=10", "initial.heading_deg=40"])
    first = simulate(scn, "l1", options=RunOptions(progress=False)).columns
    _, state = trimmed_jsbsim_plant(scn, WindField(scn.wind))
    assert state.bank_rad == pytest.approx(np.radians(10)) and state.alt_m == pytest.approx(100.0, abs=1e-3)
    shared = [k for k in first if hasattr(state, k)]
    assert {"north_m", "airspeed_mps", "bank_rad", "throttle", "wind_n_mps", "wind_d_mps"} <= set(shared)
    for k in shared:
        assert first[k][0] == getattr(state, k), k
    # the plant builds its states without the key check: they must name every field
    assert state.__dict__.keys() == {f.name for f in dataclasses.fields(AircraftState)}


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


def test_sample_times_are_the_step_count_over_the_plant_rate():
    """t_s of plant step k is k / 120, correctly rounded (not k * (1/120), which differs in
    the last bit at about one step in twelve)."""
    r = simulate(load_scenario(resolve_scenario_path("line_crosswind"), ["plant=kinematic"]), "l1",
                 options=RunOptions(progress=False, duration_s=6.0))
    steps = np.arange(len(r.columns["t_s"])) * 6  # 20 Hz guidance: every 6th of 120 plant steps
    np.testing.assert_array_equal(r.columns["t_s"], steps / 120)
    assert not np.array_equal(r.columns["t_s"], steps * PLANT_DT_S)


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


def test_command_delay_holds_the_previous_reference_for_the_latency():
    from harness.runner import PLANT_DT_S, CommandDelay

    d = CommandDelay(25.0, PLANT_DT_S)  # 25 ms = 3 plant steps of 1/120 s
    assert d.steps_for(0.0) == 3
    assert d.push(0, 0.1, 0.0) == pytest.approx(25.0)
    assert [d.at(k) for k in range(5)] == [0.0, 0.0, 0.0, 0.1, 0.1]
    m = CommandDelay("measured", PLANT_DT_S)
    assert (m.steps_for(0.3), m.steps_for(8.4), m.steps_for(0.0)) == (1, 2, 0)
    assert CommandDelay(0.0, PLANT_DT_S).steps_for(5.0) == 0


def test_latency_delays_the_applied_bank_reference_and_is_recorded():
    # 50 ms = 6 plant steps = one guidance period at 20 Hz: the autopilot flies the previous reference
    res = _run("circle_calm", "plant=kinematic", "guidance.controller=nmpc", "duration_s=10",
               "guidance.latency_ms=50")
    c = res.columns
    np.testing.assert_array_equal(c["bank_ref_applied_rad"][1:], c["bank_ref_rad"][:-1])
    assert np.all(c["latency_ms"] == pytest.approx(50.0))
    res = _run("circle_calm", "plant=kinematic", "guidance.controller=nmpc", "duration_s=5",
               "guidance.latency_ms=measured")
    c = res.columns
    steps = np.ceil(c["solve_ms"] / (1e3 * PLANT_DT_S) - 1e-9)
    np.testing.assert_allclose(c["latency_ms"], steps * 1e3 * PLANT_DT_S)
    assert np.all(c["latency_ms"] > 0.0)


def _without_wall_clock(csv_text: str) -> list[list[str]]:
    """CSV rows without ``solve_ms``, the one column that is wall-clock time, not simulation."""
    rows = [line.split(",") for line in csv_text.splitlines()]
    i = rows[0].index("solve_ms")
    return [r[:i] + r[i + 1:] for r in rows]


def test_estimated_knowledge_is_deterministic_per_seed(tmp_path):
    """Same seed, same CSV bit for bit but for the solve time (typical sensors, turbulence);
    another seed differs."""
    texts = []
    for i, seed in enumerate((7, 7, 8)):
        out = tmp_path / f"r{i}"
        assert main(["run", "gusty_turbulent_line", "--controller", "nmpc", "--out", str(out), "--no-rrd",
                     "--duration", "12", "--seed", str(seed)]) == 0
        texts.append(_without_wall_clock((out / "timeseries.csv").read_text()))
    assert len(texts[0]) == 1 + 241 and texts[0] == texts[1]  # header + 20 Hz for 12 s
    assert texts[0] != texts[2]


@pytest.mark.parametrize("controller, overrides, want", [
    ("l1", [], {"guidance": "python", "autopilot": "numba", "estimation": "numba"}),
    ("nmpc", ["knowledge=truth"], {"guidance": "nmpc rti native (generated C)", "autopilot": "numba",
                                    "estimation": "none"}),
    ("nmpc", ["plant=kinematic"], {"guidance": "nmpc rti native (generated C)", "autopilot": "none",
                                   "estimation": "none"}),
    ("nmpc", ["guidance.nmpc.codegen=false"], {"guidance": "nmpc rti conic (interpreted)",
                                               "autopilot": "numba", "estimation": "numba"}),
])
def test_metrics_say_what_code_ran(controller, overrides, want):
    if native_build.compiler() is None:
        pytest.skip("no C compiler")
    scn = load_scenario(resolve_scenario_path("line_crosswind"), overrides)
    r = simulate(scn, controller, options=RunOptions(progress=False, duration_s=2.0))
    assert compute_metrics(r)["code_paths"] == want


def test_metrics_say_when_the_python_paths_ran(monkeypatch, tmp_path):
    from harness.metrics import compute_metrics


    without_compiler(monkeypatch, tmp_path)
    scn = load_scenario(resolve_scenario_path("line_crosswind"), [])
    r = simulate(scn, "nmpc", options=RunOptions(progress=False, duration_s=2.0))
    # numba compiles the autopilot and the estimators with its own LLVM: they need no C compiler
    assert compute_metrics(r)["code_paths"] == {"guidance": "nmpc rti conic (interpreted)", "autopilot": "numba",
                                                "estimation": "numba"}


def test_metrics_say_when_the_autopilot_ran_interpreted(tmp_path):
    """Under ``NUMBA_DISABLE_JIT=1`` (numba's own switch) the autopilot's same Python runs
    interpreted, and ``metrics.json`` says so."""
    out = tmp_path / "run"
    subprocess.run([sys.executable, "-m", "harness", "run", "line_crosswind", "--controller", "l1", "--duration", "2",
                    "--no-rrd", "--no-progress", "--out", str(out)], check=True, capture_output=True,
                   env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    assert json.loads((out / "metrics.json").read_text())["code_paths"]["autopilot"] == "python (interpreted)"


def test_the_run_loop_turns_guidance_diagnostics_off(monkeypatch):
    """The loop reads neither the NMPC's cost nor its extras: it asks for none (a sixth of the
    compiled step), and a guidance object handed in is left as it is."""
    from controllers.guidance.base import Guidance
    from controllers.registry import make_guidance

    calls = []

    def recorded(self, on, _inner=Guidance.set_diagnostics):  # the NMPC's calls it too
        calls.append((self.name, on))
        _inner(self, on)

    monkeypatch.setattr(Guidance, "set_diagnostics", recorded)
    scn = load_scenario(resolve_scenario_path("loiter_strong_wind"), [])
    for controller in ("nmpc", "l1"):
        assert simulate(scn, controller, options=RunOptions(progress=False, duration_s=0.5)).completed
    own = make_guidance("nmpc", scn)
    simulate(scn, guidance=own, options=RunOptions(progress=False, duration_s=0.5))
    assert calls == [("nmpc", False), ("l1", False)]

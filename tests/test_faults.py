"""Fault injection: each fault ends the run (or falls back) as documented in
docs/robustness.md, ``metrics.json`` says why, the partial outputs read back, and the
exit status is 1 (2 for an unwritable output directory, found before flying).

Faults are planted with ``monkeypatch`` on the real JSBSim plant, the real NMPC solver
and the real L1 law, from a given simulated time (or solver call) on.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from pathlib import Path

from test_recording import read_rrd, temporal_rows

import harness.runner
from controllers.guidance.l1 import L1Guidance
from controllers.guidance.nmpc.solver import RtiSolver
from harness.cli import main
from harness.outputs import INCOMPLETE_MARKER, read_timeseries_csv, run_dir_complete
from harness.plant.jsbsim_plant import JSBSimPlant
from harness.runner import MAX_FALLBACK_STREAK_S

#: Simulated time from which a fault is planted, s.
FAULT_T_S = 2.0
SCENARIO = """name: faults
duration_s: 8
mission: {type: circle, radius_m: 60}
guidance: {controller: CONTROLLER, rate_hz: 20}
"""


def _run(tmp_path: Path, controller: str = "l1", *extra: str) -> tuple[int, Path]:
    scn = tmp_path / "scn.yaml"
    scn.write_text(SCENARIO.replace("CONTROLLER", controller))
    out = tmp_path / "out"
    return main(["run", str(scn), "--out", str(out), *extra]), out


def _failed_run(tmp_path: Path, controller: str, pattern: str) -> dict:
    """Fly with the planted fault; check exit 1, the reason and the readable partial outputs."""
    rc, out = _run(tmp_path, controller)
    assert rc == 1
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["completed"] is False
    assert re.search(pattern, metrics["failure"]), metrics["failure"]
    cols = read_timeseries_csv(out / "timeseries.csv")
    assert len(cols["t_s"]) > 10
    assert FAULT_T_S - 0.1 <= cols["t_s"][-1] <= FAULT_T_S + MAX_FALLBACK_STREAK_S + 0.2
    assert metrics["sim_duration_s"] == cols["t_s"][-1]
    assert (out / "summary.png").stat().st_size > 0
    assert temporal_rows(read_rrd(out / "run.rrd")["world/trajectory"]) == len(cols["t_s"])
    assert run_dir_complete(out) and not (out / INCOMPLETE_MARKER).exists()
    return metrics


def test_plant_returning_nan_ends_the_run(tmp_path, monkeypatch):
    real = JSBSimPlant.state

    def state(self):
        s = real(self)
        return dataclasses.replace(s, north_m=math.nan) if s.t_s >= FAULT_T_S else s

    monkeypatch.setattr(JSBSimPlant, "state", state)
    _failed_run(tmp_path, "l1", r"plant diverged at t=2\.0\d s: non-finite state")


def test_plant_below_the_ground_ends_the_run(tmp_path, monkeypatch):
    real = JSBSimPlant.state

    def state(self):
        s = real(self)
        return dataclasses.replace(s, alt_m=0.2) if s.t_s >= FAULT_T_S else s

    monkeypatch.setattr(JSBSimPlant, "state", state)
    _failed_run(tmp_path, "l1", r"plant diverged at t=2\.0\d s: altitude 0\.20 m: hit the ground")


def test_jsbsim_exception_ends_the_run(tmp_path, monkeypatch):
    real = JSBSimPlant.apply

    def apply(self, *args):
        if self.t_s >= FAULT_T_S:
            raise RuntimeError("FGFDMExec: injected fault")
        return real(self, *args)

    monkeypatch.setattr(JSBSimPlant, "apply", apply)
    _failed_run(tmp_path, "l1", r"run loop raised at t=2\.0\d s: RuntimeError\('FGFDMExec: injected fault'\)")


def test_solver_exception_ends_the_run(tmp_path, monkeypatch):
    real = RtiSolver.solve
    calls = [0]

    def solve(self, *args, **kwargs):
        calls[0] += 1
        if calls[0] > FAULT_T_S * 20:
            raise RuntimeError("HPIPM: injected fault")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(RtiSolver, "solve", solve)
    _failed_run(tmp_path, "nmpc", r"guidance nmpc raised at t=2\.0\d s: RuntimeError\('HPIPM: injected fault'\)")


def test_solver_failure_streak_falls_back_then_ends_the_run(tmp_path, monkeypatch):
    """Each failed solve falls back on the previous plan (``solver_failures`` counts them);
    a streak longer than MAX_FALLBACK_STREAK_S ends the run."""
    real = RtiSolver.solve
    calls = [0]

    def solve(self, *args, **kwargs):
        calls[0] += 1
        r = real(self, *args, **kwargs)
        return dataclasses.replace(r, success=False, status="injected_failure") if calls[0] > FAULT_T_S * 20 else r

    monkeypatch.setattr(RtiSolver, "solve", solve)
    streak = math.ceil(MAX_FALLBACK_STREAK_S * 20)
    metrics = _failed_run(tmp_path, "nmpc", rf"guidance nmpc fell back {streak} calls in a row .* "
                                            r"at t=\d+\.\d+ s: injected_failure")
    assert metrics["solver_failures"] == streak


def test_short_solver_failure_streak_only_falls_back(tmp_path, monkeypatch):
    """Fewer failures than the streak limit: the run completes with them counted."""
    real = RtiSolver.solve
    calls = [0]

    def solve(self, *args, **kwargs):
        calls[0] += 1
        r = real(self, *args, **kwargs)
        return dataclasses.replace(r, success=False, status="injected_failure") if 40 < calls[0] <= 50 else r

    monkeypatch.setattr(RtiSolver, "solve", solve)
    rc, out = _run(tmp_path, "nmpc", "--no-rrd")
    metrics = json.loads((out / "metrics.json").read_text())
    assert rc == 0 and metrics["completed"] is True and metrics["solver_failures"] == 10


def test_guidance_nan_ends_the_run(tmp_path, monkeypatch):
    real = L1Guidance.step

    def step(self, inp):
        out = real(self, inp)
        return dataclasses.replace(out, bank_ref_rad=math.nan) if inp.t_s >= FAULT_T_S else out

    monkeypatch.setattr(L1Guidance, "step", step)
    _failed_run(tmp_path, "l1", r"guidance l1 returned a non-finite bank reference at t=2\.0\d s")


def _unwritable_dirs(tmp_path: Path) -> list[Path]:
    dirs = [Path("/sys/harness-fault-test/run")]  # sysfs refuses mkdir, also to root
    if os.geteuid() != 0:  # root ignores permission bits
        ro = tmp_path / "readonly"
        ro.mkdir()
        ro.chmod(0o500)
        dirs.append(ro / "run")
    return dirs


def test_unwritable_output_directory_is_bad_input_found_before_flying(tmp_path, monkeypatch, capsys):
    flown = []
    monkeypatch.setattr(harness.runner, "simulate", lambda *a, **k: flown.append(a))
    scn = tmp_path / "scn.yaml"
    scn.write_text(SCENARIO.replace("CONTROLLER", "l1"))
    for out in _unwritable_dirs(tmp_path):
        for cmd in (["run", str(scn)], ["compare", str(scn), "--controllers", "l1"]):
            rc = main([*cmd, "--out", str(out)])
            err = capsys.readouterr().err
            assert rc == 2 and "not writable" in err and str(out) in err
            assert not out.exists()
    assert not flown

"""Interruption: SIGINT/SIGTERM sent to a real ``harness`` process mid-run; the files it
leaves are read back. Also the stop-request mechanism in-process and SIGKILL, which
leaves a run directory marked incomplete."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_recording import read_rrd, temporal_rows

from harness.atomic import is_partial
from harness.interrupt import AbortNow, current, exit_status, graceful_interrupt, stop_requested
from harness.outputs import INCOMPLETE_MARKER, RUN_ARTIFACTS, read_timeseries_csv, run_dir_complete

ROOT = Path(__file__).resolve().parents[1]
#: Long enough that no signal arrives after the end (L1 flies it in about 20 s wall).
LONG = """name: long
duration_s: 5000
mission: {type: circle, radius_m: 60}
guidance: {controller: l1}
"""
#: Seconds after a run directory's marker by which the flight is under way: past the set-up
#: (JSBSim's load and trim, and numba's one-off initialisation of the compiled estimators,
#: 0.5-2 s on a loaded 2-core machine).
IN_FLIGHT_S = 3.0
INTERRUPTED = re.compile(r"^interrupted at t=(\d+\.\d\d) s$")


def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "harness", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(path: Path, proc: subprocess.Popen, timeout_s: float = 60.0) -> None:
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout_s, f"{path} never appeared"
        time.sleep(0.02)


def _signal_mid_run(args: list[str], cwd: Path, marker: Path, sig: int, delay_s: float = 2.5) -> tuple[int, str]:
    """Start ``harness <args>``, signal it ``delay_s`` after ``marker`` appears (the run's
    set-up comes after the marker: the JSBSim trim, and numba's start-up in a process's
    first autopilot, about a second on a loaded 2-core VM; flying then starts)."""
    proc = _start(args, cwd)
    _wait_for(marker, proc)
    time.sleep(delay_s)
    assert proc.poll() is None, "finished before the signal"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


def _check_interrupted_run_dir(run: Path) -> float:
    """Every file of the run directory is there and readable; returns the stop time."""
    assert run_dir_complete(run)
    for name in RUN_ARTIFACTS:
        assert (run / name).stat().st_size > 0, name
    assert not [p for p in run.iterdir() if is_partial(p)]
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["completed"] is False
    m = INTERRUPTED.match(metrics["failure"])
    assert m, metrics["failure"]
    cols = read_timeseries_csv(run / "timeseries.csv")
    assert len(cols["t_s"]) > 100  # simulated time was flown and kept
    t_stop = float(m.group(1))
    assert cols["t_s"][-1] == pytest.approx(t_stop - 0.05, abs=0.011)
    assert temporal_rows(read_rrd(run / "run.rrd")["world/trajectory"]) == len(cols["t_s"])
    return t_stop


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_run_interrupted_writes_partial_run_directory(tmp_path, sig):
    (tmp_path / "long.yaml").write_text(LONG)
    rc, err = _signal_mid_run(["run", "long.yaml", "--out", "out"], tmp_path, tmp_path / "out" / INCOMPLETE_MARKER, sig,
                              delay_s=IN_FLIGHT_S)
    assert rc == exit_status(sig) == {signal.SIGINT: 130, signal.SIGTERM: 143}[sig]
    assert "interrupted" in err
    t_stop = _check_interrupted_run_dir(tmp_path / "out")
    assert 0.0 < t_stop < 5000.0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_compare_interrupted_writes_the_finished_part(tmp_path, sig):
    (tmp_path / "long.yaml").write_text(LONG)
    rc, _ = _signal_mid_run(["compare", "long.yaml", "--controllers", "l1,nmpc", "--out", "cmp"], tmp_path,
                            tmp_path / "cmp" / "l1" / INCOMPLETE_MARKER, sig, delay_s=IN_FLIGHT_S)
    assert rc == exit_status(sig)
    _check_interrupted_run_dir(tmp_path / "cmp" / "l1")
    assert not (tmp_path / "cmp" / "nmpc").exists()  # never started
    doc = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert doc["controllers"] == ["l1"]
    assert INTERRUPTED.match(doc["metrics"]["l1"]["failure"])
    assert "interrupted at t=" in (tmp_path / "cmp" / "compare.md").read_text()
    assert (tmp_path / "cmp" / "compare.png").stat().st_size > 0
    assert temporal_rows(read_rrd(tmp_path / "cmp" / "compare.rrd")["l1/world/trajectory"]) > 100


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_reproduce_interrupted_writes_report_of_the_cases_flown(tmp_path, sig):
    """Stopped during the first case: that case is written as an interrupted run, no
    further case is flown, and the report covers what exists."""
    from harness.reproduce.cases import paper_cases

    first = paper_cases(True)[0].case_id
    rc, _ = _signal_mid_run(["reproduce", "--quick", "--no-rrd", "--out", "rep"], tmp_path,
                            tmp_path / "rep" / "cases" / first / INCOMPLETE_MARKER, sig, delay_s=0.3)
    assert rc == exit_status(sig)
    rep = tmp_path / "rep"
    cases = sorted(p.name for p in (rep / "cases").iterdir())
    assert cases and len(cases) < len(paper_cases(True))
    for c in cases:
        assert run_dir_complete(rep / "cases" / c)
    metrics = json.loads((rep / "cases" / cases[-1] / "metrics.json").read_text())
    assert metrics["completed"] is True or INTERRUPTED.match(metrics["failure"])
    report = json.loads((rep / "report.json").read_text())
    assert set(report["cases"]) == set(cases)
    assert "not evaluated" in (rep / "REPORT.md").read_text()
    assert not (rep / "sysid").exists()


def test_second_sigint_aborts_at_once(tmp_path):
    (tmp_path / "long.yaml").write_text(LONG)
    proc = _start(["run", "long.yaml", "--out", "out"], tmp_path)
    _wait_for(tmp_path / "out" / INCOMPLETE_MARKER, proc)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    out = tmp_path / "out"
    # whatever was written is whole: no temporary files, every file under its final name complete
    assert not [p for p in out.iterdir() if is_partial(p)]
    if (out / "metrics.json").exists():
        assert json.loads((out / "metrics.json").read_text())["completed"] is False
    if not run_dir_complete(out):
        assert "aborted by a second SIGINT" in err and (out / INCOMPLETE_MARKER).exists()


def test_sigkill_leaves_a_directory_marked_incomplete(tmp_path):
    (tmp_path / "long.yaml").write_text(LONG)
    proc = _start(["run", "long.yaml", "--out", "out"], tmp_path)
    _wait_for(tmp_path / "out", proc)
    time.sleep(1.0)  # mid-flight: the writers only start after the 5000 s flight
    assert proc.poll() is None
    proc.kill()
    proc.communicate(timeout=30)
    out = tmp_path / "out"
    assert not run_dir_complete(out)
    assert (out / INCOMPLETE_MARKER).is_file() and not (out / "metrics.json").exists()
    # the directory is not empty, so it is not reused silently; --force cleans it up
    r = subprocess.run([sys.executable, "-m", "harness", "run", "long.yaml", "--out", "out", "--duration", "2",
                        "--no-rrd"], cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)},
                       capture_output=True, text=True)
    assert r.returncode == 2 and "exists and is not empty" in r.stderr
    r = subprocess.run([sys.executable, "-m", "harness", "run", "long.yaml", "--out", "out", "--duration", "2",
                        "--no-rrd", "--force"], cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)},
                       capture_output=True, text=True)
    assert r.returncode == 0 and run_dir_complete(out)


def test_stop_request_in_process():
    assert not stop_requested()
    # what was installed before (the default handler, or SIG_IGN when the test process was
    # started in the background by a non-interactive shell) is what must come back
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with graceful_interrupt() as stop:
        assert current() is stop and not stop.requested
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.requested and stop_requested() and stop.exit_status == 143
        with pytest.raises(AbortNow) as e:
            os.kill(os.getpid(), signal.SIGINT)
        assert e.value.exit_status == 130
    assert not stop_requested()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_a_nested_stop_starts_with_a_signal_already_received():
    """A signal the command received before a nested context began (e.g. while a campaign
    was being planned) is that context's first signal: its work stops before it starts, and
    a second signal aborts."""
    with graceful_interrupt() as outer:
        with graceful_interrupt() as fresh:
            assert not fresh.requested
        os.kill(os.getpid(), signal.SIGTERM)
        assert outer.requested
        with graceful_interrupt() as inner:
            assert inner.requested and inner.signum == signal.SIGTERM and inner.exit_status == 143
            with pytest.raises(AbortNow):
                os.kill(os.getpid(), signal.SIGINT)
        assert current() is outer
    assert not stop_requested()
    with graceful_interrupt() as later:  # a later command starts afresh
        assert not later.requested


def test_stopped_simulation_keeps_rows(monkeypatch):
    """The run loop honours a stop request at its next guidance step."""
    from controllers.guidance.l1 import L1Guidance
    from harness.runner import RunOptions, simulate
    from harness.scenario import validate_scenario

    scn = validate_scenario({"name": "s", "duration_s": 30, "plant": "kinematic",
                             "mission": {"type": "circle", "radius_m": 60}, "guidance": {"controller": "l1"}})
    step = L1Guidance.step
    with graceful_interrupt() as stop:
        def step_then_stop(self, inp):
            if inp.t_s >= 5.0:
                stop.request(signal.SIGTERM)
            return step(self, inp)

        monkeypatch.setattr(L1Guidance, "step", step_then_stop)
        result = simulate(scn, options=RunOptions(progress=False))
    assert result.failure == "interrupted at t=5.05 s" and not result.completed
    assert result.columns["t_s"][-1] == pytest.approx(5.0)

"""Execution backends: a run that raises or kills its worker process is a failed row
naming the cause and takes no other run with it; an unreachable or missing Dask is a
clear bad-input error within seconds, with nothing written."""

from __future__ import annotations

import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from harness.campaign.backends import BackendError, DaskBackend, LocalBackend
from harness.campaign.execute import RunOutcome, failed_outcome, interrupted_outcome
from harness.cli import main

from support import CAMPAIGN_24, local_dask_cluster


@dataclass(frozen=True)
class _Task:
    run_id: str
    folder: str = ""  # ``slow`` tasks: where they mark that they started and wait for release


def _work(task: _Task) -> RunOutcome:
    """Worker function: ``die`` ends its process, ``raise`` raises, ``slow`` writes
    ``<folder>/<run_id>.started`` and waits (at most 60 s) for ``<folder>/release``, others
    succeed."""
    if task.run_id.startswith("die"):
        os._exit(7)
    if task.run_id.startswith("raise"):
        raise RuntimeError("boom")
    if task.run_id.startswith("slow"):
        folder = Path(task.folder)
        (folder / f"{task.run_id}.started").touch()
        t0 = time.monotonic()
        while not (folder / "release").exists() and time.monotonic() - t0 < 60:
            time.sleep(0.02)
    time.sleep(0.05)
    return RunOutcome(task.run_id, "completed", {"pid": os.getpid()}, None)


def _wait_started(folder: Path, run_id: str, backend, timeout_s: float = 60.0) -> None:
    t0 = time.monotonic()
    while not (folder / f"{run_id}.started").exists():
        assert time.monotonic() - t0 < timeout_s, f"{run_id} did not start within {timeout_s} s"
        assert backend.poll(0.05) == []


def _drain(backend: LocalBackend, tasks: list[_Task], timeout_s: float = 60.0) -> dict[str, RunOutcome]:
    todo, done = list(tasks), {}
    t0 = time.monotonic()
    while len(done) < len(tasks):
        assert time.monotonic() - t0 < timeout_s, f"only {len(done)} of {len(tasks)} finished"
        while todo and len(backend.in_flight()) < backend.capacity:
            backend.submit(todo.pop(0))
        for o in backend.poll(0.1):
            assert o.run_id not in done, f"{o.run_id} reported twice"
            done[o.run_id] = o
    backend.close()
    return done


def test_worker_death_fails_only_the_run_that_killed_it() -> None:
    tasks = [_Task(f"ok{i}") for i in range(6)] + [_Task("die0")] + [_Task(f"ok{i}") for i in range(6, 12)]
    done = _drain(LocalBackend(2, _work, failed_outcome), tasks)
    assert set(done) == {t.run_id for t in tasks}
    assert done["die0"].status == "failed"
    assert "worker process died while flying this run" in done["die0"].failure
    assert "exit code 7" in done["die0"].failure
    assert all(done[f"ok{i}"].status == "completed" for i in range(12))


def test_exception_in_worker_is_a_failed_outcome() -> None:
    done = _drain(LocalBackend(1, _work, failed_outcome), [_Task("ok0"), _Task("raise0"), _Task("ok1")])
    assert done["raise0"].status == "failed" and done["raise0"].failure == "RuntimeError: boom"
    assert done["ok0"].status == done["ok1"].status == "completed"


def test_workers_run_in_parallel_processes() -> None:
    done = _drain(LocalBackend(2, _work, failed_outcome), [_Task(f"ok{i}") for i in range(8)])
    assert len({o.metrics["pid"] for o in done.values()}) == 2
    assert os.getpid() not in {o.metrics["pid"] for o in done.values()}


def test_stop_tells_the_runs_in_flight_from_the_queued_ones(tmp_path: Path) -> None:
    """One worker, two runs handed over (capacity 2): the one it flies is in flight, the one
    queued behind it had not started; the worker is ended."""
    b = LocalBackend(1, _work, failed_outcome)
    assert b.capacity == 2
    tasks = [_Task("slow0", str(tmp_path)), _Task("slow1", str(tmp_path))]
    for t in tasks:
        b.submit(t)
    _wait_started(tmp_path, "slow0", b)
    started, queued = b.stop()
    assert started == tasks[:1] and queued == tasks[1:]
    assert not (tmp_path / "slow1.started").exists()
    assert b.in_flight() == []
    b.close()


def test_dask_stop_tells_the_runs_in_flight_from_the_queued_ones(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """A real one-worker, one-thread Dask cluster holding three runs: the one its thread
    executes is in flight, the two queued (on the scheduler or the worker) had not started."""
    monkeypatch.setenv("PYTHONPATH", str(Path(__file__).resolve().parent))  # the workers import this module
    tasks = [_Task(f"slow{i}", str(tmp_path)) for i in range(3)]
    with local_dask_cluster(n_workers=1) as address:
        b = DaskBackend(address, _work, failed_outcome, interrupted_outcome)
        for t in tasks:
            b.submit(t)
        _wait_started(tmp_path, "slow0", b)
        started, queued = b.stop()
        (tmp_path / "release").touch()  # the worker thread cannot be killed: let it end
        b.close()
    assert started == tasks[:1] and queued == tasks[1:]


def test_a_worker_forked_after_the_stop_signal_flies_its_run(tmp_path: Path) -> None:
    """The campaign's stop arrives while its pool is being started (the workers are forked
    after it): a worker does not inherit the stop request, so a run it was given flies to
    the end instead of ending at t = 0 as a failed row that a resume would not fly again."""
    from harness.campaign.execute import RunTask, execute_run
    from harness.interrupt import graceful_interrupt
    from harness.scenario import validate_scenario

    scn = validate_scenario({"name": "s", "duration_s": 2, "plant": "kinematic",
                             "mission": {"type": "circle", "radius_m": 60}, "guidance": {"controller": "l1"}})
    with graceful_interrupt() as stop:
        stop.request(signal.SIGTERM)
        backend = LocalBackend(1, execute_run, failed_outcome)
        try:
            (outcome,) = _drain(backend, [RunTask("r", scn)]).values()
        finally:
            backend.close()
    assert (outcome.status, outcome.failure) == ("completed", None)
    assert outcome.metrics["sim_duration_s"] == pytest.approx(2.0)


def test_jobs_must_be_positive(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    camp = tmp_path / "c.yaml"
    camp.write_text(CAMPAIGN_24)
    assert main(["sweep", str(camp), "--jobs", "0", "--out", str(tmp_path / "o")]) == 2
    assert "--jobs must be at least 1" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_unreachable_scheduler_exits_2_within_seconds(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    camp = tmp_path / "c.yaml"
    camp.write_text(CAMPAIGN_24)
    out = tmp_path / "out"
    t0 = time.monotonic()
    rc = main(["sweep", str(camp), "--scheduler", "tcp://127.0.0.1:9", "--out", str(out), "--no-progress"])
    elapsed = time.monotonic() - t0
    err = capsys.readouterr().err
    assert rc == 2
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err
    assert elapsed < 10.0
    assert not out.exists()


def test_missing_dask_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # what an install without the extra sees
    with pytest.raises(BackendError, match=r"pip install -e \"\.\[cluster\]\""):
        DaskBackend("tcp://127.0.0.1:9", _work, failed_outcome, interrupted_outcome)


def test_jobs_and_scheduler_exclude_each_other(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    camp = tmp_path / "c.yaml"
    camp.write_text(CAMPAIGN_24)
    assert main(["sweep", str(camp), "--jobs", "2", "--scheduler", "tcp://127.0.0.1:9",
                 "--out", str(tmp_path / "o")]) == 2
    assert "not both" in capsys.readouterr().err

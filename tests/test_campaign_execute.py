"""Campaign execution: the same metrics on 1 and 2 local processes and on a real Dask
cluster, each row equal to a stand-alone ``harness run``, the per-run files of ``keep``,
resume after SIGINT and after SIGKILL (subprocesses)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from harness.campaign.execute import CampaignRun, run_table
from harness.campaign.spec import load_campaign
from harness.campaign.table import RUNS_CSV, WALL_TIME_COLUMNS, metric_dtypes, read_rows
from harness.cli import main

from support import CAMPAIGN_24, local_dask_cluster

ROOT = Path(__file__).resolve().parent.parent


def _sweep(args: list[str]) -> int:
    return main(["sweep", *args, "--no-progress"])


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("campaign") / "t24.yaml"
    p.write_text(CAMPAIGN_24)
    return p


def _rows(out: Path) -> list[dict[str, str]]:
    header, rows = read_rows(out / RUNS_CSV)
    assert header[:5] == ["run_id", "scenario", "controller", "seed", "status"]
    return rows


def _deterministic(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    """The cells that do not depend on the machine's speed, rows in run_id order."""
    return sorted(({k: v for k, v in r.items() if k not in WALL_TIME_COLUMNS} for r in rows),
                  key=lambda r: r["run_id"])


@pytest.fixture(scope="module")
def jobs1(campaign_file, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "jobs1"
    assert _sweep([str(campaign_file), "--jobs", "1", "--out", str(out)]) == 0
    return out


def test_one_row_per_run_all_completed(jobs1: Path, campaign_file: Path) -> None:
    rows = _rows(jobs1)
    planned = load_campaign(campaign_file).runs
    assert len(rows) == 24 == len(planned)
    assert [r["run_id"] for r in rows] == [r.run_id for r in planned]  # final table in plan order
    assert {r["status"] for r in rows} == {"completed"}
    assert {r["controller"] for r in rows} == {"l1", "nmpc"}
    assert {r["wind.steady.speed_mps"] for r in rows} == {"0", "4", "6"}
    # every metric of metrics.json is a column
    assert set(metric_dtypes()) <= set(rows[0])
    # the seed matters (turbulence): the two seeds of one condition differ
    by = {(r["scenario"], r["controller"], r["wind.steady.speed_mps"], r["seed"]): r for r in rows}
    assert by[("circle_calm", "l1", "4", "1")]["xtrack_rms_m"] != by[("circle_calm", "l1", "4", "2")]["xtrack_rms_m"]


def test_rows_carry_the_gains_each_run_flew(jobs1: Path) -> None:
    """Campaign runs fly the aircraft's tuned L1 and NMPC values by default, and the table says so."""
    from harness.campaign.tune import check_controller
    from harness.guidance_gains import tuned_gains
    from harness.scenario import L1Settings

    tuned = tuned_gains("techpod", {"l1": L1Settings})["l1"]
    tuned_nmpc = tuned_gains("techpod", {"nmpc": check_controller("nmpc")})["nmpc"]
    for r in _rows(jobs1):
        if r["controller"] == "l1":
            assert (float(r["guidance_gains.period_s"]), float(r["guidance_gains.damping"]),
                    r["guidance_gains.source"]) == (tuned["period_s"], tuned["damping"], "tuned")
        elif r["controller"] == "nmpc":  # the Techpod's tuned NMPC values, and no period
            assert (r["guidance_gains.period_s"], r["guidance_gains.source"]) == ("", "tuned")
            assert (float(r["guidance_gains.tracking_weight_scale"]), float(r["guidance_gains.disturbance_tau_s"])) == (
                tuned_nmpc["tracking_weight_scale"], tuned_nmpc["disturbance_tau_s"])
        else:
            assert (r["guidance_gains.period_s"], r["guidance_gains.source"]) == ("", "none")


def test_jobs_2_gives_identical_metrics(jobs1: Path, campaign_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "jobs2"
    assert _sweep([str(campaign_file), "--jobs", "2", "--out", str(out)]) == 0
    assert _deterministic(_rows(out)) == _deterministic(_rows(jobs1))


def test_dask_local_cluster_gives_identical_metrics(jobs1: Path, campaign_file: Path, tmp_path: Path) -> None:
    with local_dask_cluster() as address:
        out = tmp_path / "dask"
        assert _sweep([str(campaign_file), "--scheduler", address, "--out", str(out)]) == 0
    assert _deterministic(_rows(out)) == _deterministic(_rows(jobs1))


def test_each_row_equals_a_standalone_harness_run(jobs1: Path, tmp_path: Path) -> None:
    plan = json.loads((jobs1 / "plan.json").read_text())
    rows = {r["run_id"]: r for r in _rows(jobs1)}
    assert len(plan["runs"]) == 24
    for i, run in enumerate(plan["runs"]):
        out = tmp_path / f"run{i}"
        args = ["run", run["base"], "--controller", run["controller"], "--seed", str(run["seed"]),
                "--out", str(out), "--no-rrd", "--no-progress"]
        for s in run["set"]:
            args += ["--set", s]
        assert main(args) == 0
        metrics = json.loads((out / "metrics.json").read_text())
        row = rows[run["run_id"]]
        flat = {}
        for k, v in metrics.items():
            if isinstance(v, dict):
                flat.update({f"{k}.{kk}": vv for kk, vv in v.items()})
            else:
                flat[k] = v
        compared = 0
        for k, v in flat.items():
            if k in WALL_TIME_COLUMNS or k in ("scenario", "controller"):
                continue
            cell = row[k]
            if isinstance(v, bool):
                assert cell == str(v), k
            elif isinstance(v, float):
                assert float(cell) == v and cell == repr(v), (run["run_id"], k)  # bit for bit
            elif isinstance(v, list):
                assert cell == ";".join(str(x) for x in v), k
            elif v is None:
                assert cell == "", k
            else:
                assert cell == str(v), k
            compared += 1
        assert compared >= 25
        assert row["scenario"] == metrics["scenario"] and row["controller"] == metrics["controller"]


def test_parquet_dtypes_and_summary(jobs1: Path) -> None:
    df = pd.read_parquet(jobs1 / "runs.parquet")
    assert len(df) == 24
    assert df["seed"].dtype == "Int64"
    assert df["completed"].dtype == "boolean"
    assert df["xtrack_rms_settled_m"].dtype == "float64"
    assert df["solve_ms.count"].dtype == "Int64"
    assert df["wind.steady.speed_mps"].dtype == "Int64"
    assert pd.api.types.is_string_dtype(df["run_id"]) and pd.api.types.is_string_dtype(df["failure"])
    # the parquet values are the csv values
    rows = {r["run_id"]: r for r in _rows(jobs1)}
    for rec in df.itertuples():
        assert repr(rec.xtrack_max_settled_m) == rows[rec.run_id]["xtrack_max_settled_m"]
    summary = json.loads((jobs1 / "summary.json").read_text())
    assert summary["runs"] == summary["completed"] == 24
    pairs = [p for p in summary["paired"] if p["scenario"] == "all" and p["metric"] == "xtrack_rms_settled_m"]
    assert len(pairs) == 1 and pairs[0]["n_pairs"] == 12
    groups = [g for g in summary["groups"] if g["scenario"] == "circle_calm" and g["controller"] == "nmpc"]
    assert len(groups) == 3 and all(g["runs"] == 2 for g in groups)
    md = (jobs1 / "summary.md").read_text()
    assert "## Paired comparisons" in md and "| all | l1 | nmpc | xtrack_rms_settled_m | 12 |" in md
    assert sorted(p.name for p in (jobs1 / "figures").iterdir()) == sorted(
        [f"box_{m}.png" for m in ("xtrack_rms_settled_m", "xtrack_max_settled_m")]
        + [f"polar_{m}_wind.steady.png" for m in ("xtrack_rms_settled_m", "xtrack_max_settled_m")]
        + [f"{m}_vs_wind.steady.{k}.png" for m in ("xtrack_rms_settled_m", "xtrack_max_settled_m")
           for k in ("speed_mps", "from_deg")])


def test_the_run_table_in_memory_is_the_parquet_file(jobs1: Path, campaign_file: Path) -> None:
    """``run_table`` (what a tuning scores) is the table ``runs.parquet`` holds, value for value and dtype for dtype."""
    campaign = load_campaign(campaign_file)
    rows = {r["run_id"]: r for r in _rows(jobs1)}
    cr = CampaignRun(campaign, jobs1, rows, stopped_by=None, elapsed_s=0.0, resumed=len(rows))
    pd.testing.assert_frame_equal(run_table(cr), pd.read_parquet(jobs1 / "runs.parquet"))


def test_rerun_into_same_dir_flies_nothing_again(jobs1: Path, campaign_file: Path, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "again"
    shutil.copytree(jobs1, out)
    first = (out / RUNS_CSV).read_text()
    capsys.readouterr()
    assert _sweep([str(campaign_file), "--jobs", "1", "--out", str(out)]) == 0  # same DIR: resumes
    assert "(24 from an earlier attempt)" in capsys.readouterr().out
    assert (out / RUNS_CSV).read_text() == first


def test_keep_timeseries_and_all_write_run_dirs(tmp_path: Path) -> None:
    text = CAMPAIGN_24.replace("controllers: [l1, nmpc]", "controllers: [l1]").replace(
        "scenarios: [examples/line_crosswind, examples/circle_calm]", "scenarios: [examples/circle_calm]").replace(
        "seeds: [1, 2]", "seeds: [1]")
    for keep, files in (("metrics", None), ("timeseries", {"scenario.yaml", "timeseries.csv", "metrics.json"}),
                        ("all", {"scenario.yaml", "timeseries.csv", "metrics.json", "summary.png", "run.rrd"})):
        camp = tmp_path / f"{keep}.yaml"
        camp.write_text(text + f"keep: {keep}\n")
        out = tmp_path / keep
        assert _sweep([str(camp), "--jobs", "1", "--out", str(out)]) == 0
        rows = _rows(out)
        assert len(rows) == 3
        if files is None:
            assert not (out / "runs").exists()
            assert not list(out.rglob("*.rrd")) and not list(out.rglob("summary.png"))
            continue
        for r in rows:
            d = out / "runs" / r["run_id"]
            assert {p.name for p in d.iterdir()} == files
            m = json.loads((d / "metrics.json").read_text())
            assert repr(m["xtrack_rms_m"]) == r["xtrack_rms_m"]


# --------------------------------------------------------------------------- interruption
def _start(campaign: Path, out: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "harness", "sweep", str(campaign), "--jobs", "2", "--out", str(out),
                             "--no-progress"], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, text=True)


def _wait_for_rows(out: Path, n: int, proc: subprocess.Popen, timeout_s: float = 60.0) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        assert proc.poll() is None, proc.communicate()
        p = out / RUNS_CSV
        if p.is_file() and len(read_rows(p)[1]) >= n:
            return
        time.sleep(0.05)
    raise AssertionError(f"no {n} rows within {timeout_s} s")


@pytest.fixture
def slow_campaign(tmp_path: Path) -> Path:
    """24 NMPC/L1 runs of 11 s (a few seconds of work on 2 processes)."""
    p = tmp_path / "t24.yaml"
    p.write_text(CAMPAIGN_24.replace("duration_s: 8", "duration_s: 11"))
    return p


@pytest.mark.parametrize("sig, status, resume", [(signal.SIGINT, 130, True), (signal.SIGTERM, 143, False)])
def test_signal_writes_tables_then_resume_finishes(slow_campaign: Path, tmp_path: Path, sig, status, resume) -> None:
    out = tmp_path / "out"
    proc = _start(slow_campaign, out)
    _wait_for_rows(out, 3, proc)
    os.kill(proc.pid, sig)  # the campaign process only, as `kill` or a scheduler would
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    rows = _rows(out)
    assert len(rows) == 24  # every run has a row: finished ones and interrupted ones
    done = [r for r in rows if r["status"] == "completed"]
    assert 3 <= len(done) < 24
    assert {r["status"] for r in rows} == {"completed", "interrupted"}
    # the 2 workers were flying a run each; the runs queued behind them (the backend holds
    # 2 per worker) and those never handed over had not started
    reasons = [r["failure"] for r in rows if r["status"] == "interrupted"]
    in_flight = reasons.count(f"interrupted (signal {sig.value})")
    assert 1 <= in_flight <= 2, reasons
    assert reasons.count(f"not started (stopped by signal {sig.value})") == len(reasons) - in_flight
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] == len(done) and summary["interrupted"] == 24 - len(done)
    assert sorted(r["failure"] for r in summary["not_completed"]) == sorted(reasons)
    assert pd.read_parquet(out / "runs.parquet").shape[0] == 24
    if not resume:
        return
    # resume: only the interrupted runs fly; every run exactly once, none lost
    assert main(["sweep", str(slow_campaign), "--resume", "--out", str(out), "--jobs", "2", "--no-progress"]) == 0
    rows2 = _rows(out)
    assert sorted(r["run_id"] for r in rows2) == sorted(r.run_id for r in load_campaign(slow_campaign).runs)
    assert {r["status"] for r in rows2} == {"completed"}
    before = {r["run_id"]: r for r in done}
    for r in rows2:
        if r["run_id"] in before:
            assert r == before[r["run_id"]]  # finished rows are kept, not flown again


def test_a_signal_before_the_first_run_flies_nothing(tmp_path: Path, monkeypatch) -> None:
    """SIGTERM while the campaign starts its workers (after it was planned, before the first
    run): no run flies, every row is 'not started', the exit status is 143."""
    import harness.campaign.cli as campaign_cli

    p = tmp_path / "c.yaml"
    p.write_text("name: early\nscenarios: [examples/circle_calm]\ncontrollers: [l1]\n"
                 "set: {duration_s: 3, metrics.settle_s: 1}\nseeds: [1, 2, 3]\nkeep: metrics\n")
    make_backend = campaign_cli.make_backend

    def make_backend_then_signal(*args):
        backend = make_backend(*args)
        os.kill(os.getpid(), signal.SIGTERM)
        return backend

    monkeypatch.setattr(campaign_cli, "make_backend", make_backend_then_signal)
    out = tmp_path / "out"
    assert _sweep([str(p), "--jobs", "1", "--out", str(out)]) == 143
    rows = _rows(out)
    assert len(rows) == 3
    assert {(r["status"], r["failure"]) for r in rows} == {("interrupted", "not started (stopped by signal 15)")}
    monkeypatch.setattr(campaign_cli, "make_backend", make_backend)
    assert main(["sweep", str(p), "--resume", "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    assert {r["status"] for r in _rows(out)} == {"completed"}


def test_sigkill_then_resume_has_every_run_exactly_once(slow_campaign: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _start(slow_campaign, out)
    _wait_for_rows(out, 4, proc)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "summary.json").exists()
    partial = _rows(out)
    assert 4 <= len(partial) < 24
    assert main(["sweep", str(slow_campaign), "--resume", "--out", str(out), "--jobs", "2", "--no-progress"]) == 0
    rows = _rows(out)
    ids = [r["run_id"] for r in rows]
    assert len(ids) == len(set(ids)) == 24
    assert set(ids) == {r.run_id for r in load_campaign(slow_campaign).runs}
    assert {r["status"] for r in rows} == {"completed"}
    kept = {r["run_id"]: r for r in partial}
    assert all(r == kept[r["run_id"]] for r in rows if r["run_id"] in kept)


def test_a_run_that_raises_is_a_failed_row_and_the_rest_fly(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """At 15 km the air is too thin to trim at 14 m/s (the schema knows no ceiling): JSBSim's
    trim raises inside simulate; that run's row says so."""
    text = """name: trimfail
scenarios: [examples/circle_calm]
controllers: [l1]
set: {duration_s: 3, metrics.settle_s: 1}
grid: {initial.alt_m: [100, 15000, 200]}
"""
    camp = tmp_path / "c.yaml"
    camp.write_text(text)
    out = tmp_path / "out"
    assert _sweep([str(camp), "--jobs", "2", "--out", str(out)]) == 1  # some run failed
    rows = {r["initial.alt_m"]: r for r in _rows(out)}
    assert rows["15000"]["status"] == "failed"
    assert rows["15000"]["failure"].startswith("PlantError: trim failed at 14.0 m/s")
    assert rows["15000"]["xtrack_rms_m"] == ""  # no metrics: the run never flew
    assert rows["100"]["status"] == rows["200"]["status"] == "completed"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failed"] == 1 and summary["not_completed"][0]["failure"].startswith("PlantError")
    assert "PlantError: trim failed" in (out / "summary.md").read_text()
    # a failed run is finished: resuming does not fly it again
    assert _sweep([str(camp), "--jobs", "1", "--out", str(out)]) == 1
    assert "(3 from an earlier attempt)" in capsys.readouterr().out


def test_output_directory_checks(jobs1: Path, campaign_file: Path, tmp_path: Path,
                                 capsys: pytest.CaptureFixture) -> None:
    # a non-empty directory that is not a campaign directory
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert _sweep([str(campaign_file), "--out", str(other)]) == 2
    assert "holds no campaign" in capsys.readouterr().err
    assert [p.name for p in other.iterdir()] == ["notes.txt"]
    # the directory of another version of the campaign (other runs)
    copy = tmp_path / "copy"
    shutil.copytree(jobs1, copy)
    changed = tmp_path / "t24.yaml"
    changed.write_text(campaign_file.read_text().replace("seeds: [1, 2]", "seeds: [1, 3]"))
    before = (copy / RUNS_CSV).read_text()
    assert _sweep([str(changed), "--out", str(copy)]) == 2
    assert "different version of campaign 't24'" in capsys.readouterr().err
    assert (copy / RUNS_CSV).read_text() == before
    # nothing to resume
    assert _sweep([str(campaign_file), "--resume", "--out", str(tmp_path / "none")]) == 2
    assert "holds no campaign to resume" in capsys.readouterr().err
    assert not (tmp_path / "none").exists()


# --------------------------------------------------------------------------- size limit
def _grid_campaign(tmp_path: Path, keys: int, values: int, seeds: int) -> Path:
    axes = ["initial.heading_deg", "initial.north_m", "initial.east_m", "guidance.rate_hz", "metrics.settle_s",
            "setpoints.alt_m", "initial.alt_m"][:keys]
    grid = "".join(f"  {k}: [{', '.join(str(10 + i) for i in range(values))}]\n" for k in axes)
    p = tmp_path / "grid.yaml"
    p.write_text("name: grid\nscenarios: [examples/box]\ncontrollers: [nmpc, l1, npfg]\nset: {duration_s: 5}\n"
                 f"grid:\n{grid}seeds: [{', '.join(str(s) for s in range(1, seeds + 1))}]\n")
    return p


def test_a_huge_grid_is_refused_by_its_count_before_it_is_expanded(tmp_path: Path, capsys) -> None:
    """issue 22: seven keys of ten values x 3 controllers x 10 seeds was expanded in memory
    (minutes of CPU, gigabytes); it is counted first and refused, nothing written."""
    campaign = _grid_campaign(tmp_path, keys=7, values=10, seeds=10)
    out = tmp_path / "out"
    import controllers.registry  # noqa: F401 - imported before the clock starts (the CLI's own start-up)

    t0 = time.monotonic()
    assert _sweep([str(campaign), "--out", str(out)]) == 2
    assert time.monotonic() - t0 < 5.0
    err = capsys.readouterr().err
    assert "300000000 runs" in err and "--max-runs" in err and str(campaign) in err
    assert not out.exists()


def test_max_runs_lowers_and_raises_the_limit(tmp_path: Path, capsys) -> None:
    campaign = _grid_campaign(tmp_path, keys=1, values=2, seeds=1)  # 6 runs
    assert _sweep([str(campaign), "--out", str(tmp_path / "o"), "--max-runs", "5"]) == 2
    assert "6 runs" in capsys.readouterr().err
    assert len(load_campaign(campaign, max_runs=6).runs) == 6


def test_sigterm_while_a_large_campaign_is_planned_exits_143_at_once(tmp_path: Path) -> None:
    """issue 22: the first SIGTERM during planning was ignored until the plan was done."""
    campaign = _grid_campaign(tmp_path, keys=3, values=20, seeds=10)  # 240000 runs: minutes to plan
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    log_path = tmp_path / "stderr.txt"
    with log_path.open("w") as log_file:  # a file, not a pipe: the log never blocks the process
        proc = subprocess.Popen([sys.executable, "-m", "harness", "-v", "sweep", str(campaign), "--out", str(out),
                                 "--no-progress", "--max-runs", "1000000"], cwd=ROOT, env=env,
                                stdout=subprocess.DEVNULL, stderr=log_file, text=True)
    try:
        t_start = time.monotonic()
        while "planning 240000 runs" not in log_path.read_text():  # the handlers are in place
            assert proc.poll() is None and time.monotonic() - t_start < 60, log_path.read_text()
            time.sleep(0.05)
        time.sleep(1.0)
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        t0 = time.monotonic()
        proc.wait(timeout=10)
        waited = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    rest = log_path.read_text()
    assert proc.returncode == 143, rest
    assert waited < 2.0
    assert "while planning the campaign" in rest and "Traceback" not in rest
    assert not out.exists()


def test_combinations_that_fly_the_same_are_flown_and_counted_once(tmp_path: Path, capsys) -> None:
    """A calm wind from three directions is one flight: one run per controller, one pair, and
    the summary says how many combinations were collapsed."""
    campaign = tmp_path / "rose.yaml"
    campaign.write_text("name: rose\nscenarios: [examples/line_crosswind]\ncontrollers: [l1, npfg]\n"
                        "set: {plant: kinematic, duration_s: 4, metrics.settle_s: 1}\n"
                        "grid:\n  wind.steady: [{speed_mps: 0, from_deg: 0}, {speed_mps: 0, from_deg: 90},\n"
                        "                {speed_mps: 0, from_deg: 180}, {speed_mps: 5, from_deg: 90}]\n")
    out = tmp_path / "out"
    assert _sweep([str(campaign), "--jobs", "1", "--out", str(out)]) == 0
    assert "4 combinations flying the same as another were flown once" in capsys.readouterr().out
    doc = json.loads((out / "summary.json").read_text())
    assert doc["runs"] == doc["planned_runs"] == 4 and doc["collapsed_runs"] == 4  # 2 directions x 2 controllers
    pair = doc["paired"][0]
    assert pair["n_pairs"] == 2  # the calm flight and the 5 m/s one, not four pairs
    assert "4 further combinations of the grid fly what one of these runs flies" in (out / "summary.md").read_text()


def test_a_full_disk_stops_the_campaign_cleanly_and_a_resume_finishes_it(tmp_path: Path, capsys) -> None:
    """issue 22: a campaign that meets a full disk stops with one line (exit 1) saying how to
    finish; once there is room, --resume flies the rest."""
    from support import fill_to, small_tmpfs

    campaign = tmp_path / "disk.yaml"
    campaign.write_text("name: disk\nscenarios: [examples/circle_calm]\ncontrollers: [l1]\n"
                        "set: {plant: kinematic, knowledge: truth, duration_s: 10, metrics.settle_s: 2}\n"
                        "grid:\n  initial.heading_deg: [0, 60, 120, 180, 240, 300]\nkeep: timeseries\n")
    ref = tmp_path / "ref"
    assert _sweep([str(campaign), "--jobs", "1", "--out", str(ref)]) == 0
    run_bytes = max(sum(f.stat().st_size for f in d.iterdir()) for d in (ref / "runs").iterdir())
    capsys.readouterr()
    with small_tmpfs(tmp_path / "disk", 8192) as disk:
        ballast = fill_to(disk, int(2.5 * run_bytes) + 40_000)  # the tables and about two runs
        out = disk / "camp"
        assert _sweep([str(campaign), "--jobs", "1", "--out", str(out)]) == 1
        err = capsys.readouterr().err
        (line,) = [x for x in err.splitlines() if x.startswith("harness sweep:")]
        assert "disk full" in line and "No space left on device" in line and f"--resume --out {out}" in line
        assert "Traceback" not in err
        _, rows = read_rows(out / RUNS_CSV)
        finished = [r for r in rows if r["status"] == "completed"]
        assert 0 < len(finished) < 6
        ballast.unlink()  # room again
        assert _sweep([str(campaign), "--jobs", "1", "--out", str(out), "--resume"]) == 0
        _, rows = read_rows(out / RUNS_CSV)
        assert sorted(r["status"] for r in rows) == ["completed"] * 6
        assert {r["run_id"] for r in rows} == {r.run_id for r in load_campaign(campaign).runs}

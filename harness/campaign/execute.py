"""Executing a campaign: one run as a pure function of its resolved scenario, the streamed
``runs.csv``, resume, interruption, and the final tables (docs/campaigns.md).

A campaign directory holds ``campaign.yaml`` (the campaign file as given), ``plan.json``
(every run: id, base scenario, controller, seed, ``--set`` overrides, the stand-alone
``harness run`` command), ``runs.csv`` (one line per finished run, appended as runs
finish), and after the campaign ends or is stopped ``runs.csv`` again in plan order,
``runs.parquet``, ``summary.md``, ``summary.json`` and ``figures/``. With ``keep:
timeseries`` or ``keep: all`` each run also gets ``runs/<run_id>/``.

Running a campaign into a directory that holds the same campaign resumes it: runs with a
``completed`` or ``failed`` row are not flown again, ``interrupted`` ones are.
"""

from __future__ import annotations

import errno
import json
import logging
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from harness.atomic import write_text_atomic
from harness.campaign import table
from harness.campaign.backends import Backend
from harness.campaign.spec import Campaign, PlannedRun
from harness.interrupt import StopRequest, graceful_interrupt
from harness.scenario import Scenario, dump_scenario

log = logging.getLogger(__name__)

CAMPAIGN_COPY = "campaign.yaml"
PLAN_JSON = "plan.json"
RUNS_SUBDIR = "runs"
#: Seconds between checks for a stop request while waiting for runs.
POLL_S: float = 0.2


#: The start of the ``failure`` of a run that could not be written for a full disk: the
#: campaign stops, the run's row is ``interrupted`` and a resume flies it again.
DISK_FULL = "disk full"


def is_disk_full(exc: BaseException) -> bool:
    """True for an ``OSError`` of a full disk or an exhausted quota (ENOSPC, EDQUOT)."""
    return isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT)


class CampaignDirError(ValueError):
    """The output directory cannot take this campaign (bad input)."""


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run: the resolved scenario and what to keep on disk."""

    run_id: str
    scenario: Scenario
    keep: str = "metrics"
    run_dir: str | None = None


@dataclass(frozen=True)
class RunOutcome:
    """A finished run: ``status`` (completed | failed | interrupted), its metrics (``None``
    when the run raised or its worker died) and the failure reason."""

    run_id: str
    status: str
    metrics: dict[str, Any] | None
    failure: str | None


def execute_run(task: RunTask) -> RunOutcome:
    """Fly one run exactly as ``harness run`` does (:func:`harness.runner.simulate`, then
    :func:`harness.metrics.compute_metrics`) and write what ``task.keep`` asks for.

    ``metrics``: nothing on disk. ``timeseries``: ``run_dir/`` with ``scenario.yaml``,
    ``timeseries.csv``, ``metrics.json``. ``all``: the full run directory
    (:func:`harness.outputs.write_run_dir`, PNG and rrd included). An exception becomes a
    ``failed`` outcome with its text; the run never takes the campaign down.
    """
    from harness.metrics import compute_metrics
    from harness.outputs import (
        METRICS_FILE,
        SCENARIO_FILE,
        TIMESERIES_FILE,
        prepare_out_dir,
        write_json,
        write_run_dir,
        write_timeseries_csv,
    )
    from harness.runner import RunOptions, simulate

    try:
        result = simulate(task.scenario, options=RunOptions(progress=False))
        if task.keep == "all":
            out = prepare_out_dir(task.run_dir, force=True)
            metrics = write_run_dir(result, task.scenario, out, rrd=True)
        else:
            metrics = compute_metrics(result)
            if task.keep == "timeseries":
                out = prepare_out_dir(task.run_dir, force=True)
                dump_scenario(task.scenario, out / SCENARIO_FILE)
                write_timeseries_csv(result, out / TIMESERIES_FILE)
                write_json(metrics, out / METRICS_FILE)
    except Exception as exc:  # a crashing run is a row, not a lost campaign
        if is_disk_full(exc):  # not the run's fault: it is flown again once there is room
            return RunOutcome(task.run_id, "interrupted", None, f"{DISK_FULL}: {exc}")
        log.warning("run %s raised %s: %s", task.run_id, type(exc).__name__, exc,
                    exc_info=log.isEnabledFor(logging.DEBUG))
        return RunOutcome(task.run_id, "failed", None, f"{type(exc).__name__}: {exc}")
    return RunOutcome(task.run_id, "completed" if metrics["completed"] else "failed", metrics, metrics["failure"])


def failed_outcome(task: RunTask, reason: str) -> RunOutcome:
    """The outcome of a run that raised or killed its worker."""
    return RunOutcome(task.run_id, "failed", None, reason)


def interrupted_outcome(task: RunTask, reason: str) -> RunOutcome:
    """The outcome of a run the campaign's stop ended (in flight) or never began (not started)."""
    return RunOutcome(task.run_id, "interrupted", None, reason)


# --------------------------------------------------------------------------- rows
def row_cells(run: PlannedRun, outcome: RunOutcome) -> dict[str, str]:
    """The ``runs.csv`` cells of one run."""
    cells = {"run_id": run.run_id, "scenario": run.scenario, "controller": run.controller,
             "seed": str(run.seed), "status": outcome.status}
    cells.update({k: table.format_cell(v) for k, v in run.varied.items()})
    if outcome.metrics is not None:
        for k, v in table.flatten_metrics(outcome.metrics).items():
            if k not in ("scenario", "controller"):
                cells[k] = table.format_cell(v)
    cells["failure"] = table.format_cell(outcome.failure)
    return cells


def plan_document(campaign: Campaign) -> dict[str, Any]:
    """``plan.json``: the campaign's runs and how to fly each one alone."""
    return {"campaign": campaign.name, "source": str(campaign.source), "keep": campaign.keep,
            "collapsed_runs": campaign.collapsed,
            "runs": [{"run_id": r.run_id, "scenario": r.scenario, "base": str(r.base_path),
                      "controller": r.controller, "seed": r.seed, "set": list(r.overrides),
                      "condition": r.condition, "command": r.command()} for r in campaign.runs]}


def check_campaign_dir(out: Path, campaign: Campaign, *, must_exist: bool = False) -> bool:
    """Whether ``out`` holds an earlier attempt of this campaign (to resume).

    Raises
    ------
    CampaignDirError
        ``out`` is a file, a non-empty directory that is not a campaign directory, or the
        directory of another campaign (other name or other runs); or ``must_exist`` and
        there is nothing to resume
    """
    if out.exists() and not out.is_dir():
        raise CampaignDirError(f"output path {out} exists and is not a directory")
    if not out.is_dir() or not any(out.iterdir()):
        if must_exist:
            raise CampaignDirError(f"--resume: {out} holds no campaign to resume")
        return False
    plan_path = out / PLAN_JSON
    if not plan_path.is_file():
        raise CampaignDirError(f"output directory {out} exists, is not empty and holds no campaign "
                               f"({PLAN_JSON} missing); choose another --out")
    try:
        old = json.loads(plan_path.read_text())
        old_ids = {r["run_id"] for r in old["runs"]}
        old_name = old["campaign"]
    except (ValueError, KeyError, TypeError) as e:
        raise CampaignDirError(f"{plan_path}: unreadable ({e}); choose another --out") from None
    if old_name != campaign.name:
        raise CampaignDirError(f"output directory {out} holds campaign {old_name!r}, not {campaign.name!r}")
    new_ids = {r.run_id for r in campaign.runs}
    if old_ids != new_ids:
        raise CampaignDirError(f"output directory {out} holds a different version of campaign {campaign.name!r} "
                               f"({len(old_ids - new_ids)} of its runs are not in this file, {len(new_ids - old_ids)} "
                               f"new ones); choose another --out")
    return True


# --------------------------------------------------------------------------- driver
@dataclass
class CampaignRun:
    """The state of a campaign after :func:`run_campaign`: rows by run id, and the signal
    that stopped it (``None`` when every run was flown)."""

    campaign: Campaign
    out: Path
    rows: dict[str, dict[str, str]]
    stopped_by: StopRequest | None
    elapsed_s: float
    resumed: int
    #: Why the campaign stopped for a full disk (``disk full: could not write ...``), else None.
    disk_full: str | None = None


def _previous_rows(out: Path, campaign: Campaign) -> dict[str, dict[str, str]]:
    """Rows of finished runs (completed or failed) from an earlier attempt, by run id; the
    last row of a run wins, interrupted rows and unknown ids are dropped."""
    path = out / table.RUNS_CSV
    if not path.is_file():
        return {}
    _, rows = table.read_rows(path)
    ids = {r.run_id for r in campaign.runs}
    kept: dict[str, dict[str, str]] = {}
    for r in rows:
        if r.get("run_id") in ids and r.get("status") in ("completed", "failed"):
            kept[r["run_id"]] = r
    return kept


def run_campaign(campaign: Campaign, out: Path, backend: Backend, *, progress: bool | None = None,
                 on_row: Callable[[Mapping[str, str]], None] | None = None) -> CampaignRun:
    """Fly every run of ``campaign`` not yet finished in ``out`` on ``backend``; stream rows.

    The caller has checked ``out`` (:func:`check_campaign_dir`). SIGINT/SIGTERM stop the
    campaign: the workers are ended and every unfinished run gets an ``interrupted`` row,
    its ``failure`` ``interrupted (signal N)`` when a worker had started it, ``not started
    (stopped by signal N)`` when it was still queued; a resume flies both.
    """
    from harness.runner import progress_bar

    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    from harness.outputs import write_json

    write_json(plan_document(campaign), out / PLAN_JSON)  # atomic: plan.json marks a campaign directory
    write_text_atomic(out / CAMPAIGN_COPY, campaign.text)
    rows = _previous_rows(out, campaign)
    resumed = len(rows)
    columns = table.table_columns(campaign.varied_columns)
    csv_file = table.RunsCsv(out / table.RUNS_CSV, columns, [rows[r.run_id] for r in campaign.runs if r.run_id in rows])
    by_id = {r.run_id: r for r in campaign.runs}
    todo = deque(RunTask(r.run_id, r.resolved, campaign.keep,
                         str(out / RUNS_SUBDIR / r.run_id) if campaign.keep != "metrics" else None)
                 for r in campaign.runs if r.run_id not in rows)
    if resumed:
        log.info("resuming %s: %d of %d runs already finished", campaign.name, resumed, len(campaign.runs))
    bar = progress_bar(progress, len(todo), campaign.name, unit="run")
    failures = sum(1 for r in rows.values() if r["status"] == "failed")
    in_flight = 0
    disk_full: str | None = None

    def record(outcome: RunOutcome) -> None:
        nonlocal failures, disk_full
        cells = row_cells(by_id[outcome.run_id], outcome)
        if outcome.status == "interrupted" and (outcome.failure or "").startswith(DISK_FULL):
            disk_full = disk_full or outcome.failure
        if outcome.status != "interrupted" and disk_full is None:
            try:
                csv_file.append(cells)
            except OSError as e:
                if not is_disk_full(e):
                    raise
                disk_full = f"{DISK_FULL}: could not write {csv_file.path}: {e.strerror}"
        if disk_full is not None and outcome.status != "interrupted":  # not on disk: flown again on resume
            cells = row_cells(by_id[outcome.run_id], RunOutcome(outcome.run_id, "interrupted", None, disk_full))
        rows[outcome.run_id] = cells
        if outcome.status == "failed":
            failures += 1
            log.warning("run %s failed: %s", outcome.run_id, outcome.failure)
        if bar is not None and outcome.status != "interrupted":
            bar.update(1)
            bar.set_postfix(failed=failures, refresh=False)
        if on_row is not None:
            on_row(cells)

    stop = StopRequest()  # replaced by the active request below; idle if the loop never starts
    try:
        with graceful_interrupt() as stop:
            while (todo or in_flight) and not stop.requested and disk_full is None:
                while todo and in_flight < backend.capacity:
                    backend.submit(todo.popleft())
                    in_flight += 1
                for outcome in backend.poll(POLL_S):
                    if stop.requested and outcome.status == "failed" and outcome.metrics is None:
                        # its worker was ended by the same signal: interrupted, not failed
                        outcome = RunOutcome(outcome.run_id, "interrupted", None, f"interrupted ({outcome.failure})")
                    in_flight -= 1
                    record(outcome)
            if stop.requested or disk_full is not None:
                name = f"signal {stop.signum}" if stop.requested else DISK_FULL
                started, queued = backend.stop()
                for task in started:
                    record(interrupted_outcome(task, f"interrupted ({name})"))
                for task in [*queued, *todo]:  # handed to the backend but never begun, or never handed over
                    record(interrupted_outcome(task, f"not started (stopped by {name})"))
                todo.clear()
    finally:
        csv_file.close()
        if bar is not None:
            bar.close()
        backend.close()
    if disk_full is not None:
        log.warning("campaign %s stopped: %s", campaign.name, disk_full)
    return CampaignRun(campaign, out, rows, stop if stop.requested else None, time.perf_counter() - t0, resumed,
                       disk_full)


# --------------------------------------------------------------------------- final tables
SUMMARY_JSON = "summary.json"
SUMMARY_MD = "summary.md"


def _with_rows(cr: CampaignRun) -> list[PlannedRun]:
    """The planned runs that have a row, in plan order."""
    return [r for r in cr.campaign.runs if r.run_id in cr.rows]


def run_table(cr: CampaignRun) -> pd.DataFrame:
    """The typed run table (the content of ``runs.parquet``): one row per run that has a
    row in ``runs.csv``, in plan order."""
    campaign = cr.campaign
    rows = [cr.rows[r.run_id] for r in _with_rows(cr)]
    varied_values = {c: [r.varied.get(c) for r in campaign.runs] for c in campaign.varied_columns}
    return table.to_frame(rows, table.table_columns(campaign.varied_columns), table.column_dtypes(varied_values))


def finalize(cr: CampaignRun, runs: pd.DataFrame | None = None) -> dict[str, Any]:
    """Write ``runs.csv`` (plan order; cells unchanged), ``runs.parquet``, ``summary.json``,
    ``summary.md`` and ``figures/`` for every run that has a row; return the summary.

    ``runs`` is :func:`run_table` of ``cr`` when the caller has built it already (a tuning
    scores the same table); it is built here otherwise.
    """
    from harness.campaign import figures, stats
    from harness.outputs import write_json

    campaign, out = cr.campaign, cr.out
    planned = _with_rows(cr)
    table.write_rows(out / table.RUNS_CSV, table.table_columns(campaign.varied_columns),
                     [cr.rows[r.run_id] for r in planned])
    df = run_table(cr) if runs is None else runs
    df.to_parquet(out / table.RUNS_PARQUET, index=False)
    conditions = pd.Series([r.condition for r in planned], dtype="string")
    attempts = _previous_attempts(out / SUMMARY_JSON) + [cr.elapsed_s]
    extra = {"planned_runs": len(campaign.runs), "collapsed_runs": campaign.collapsed,
             "wall_time_s": sum(attempts), "attempts_wall_time_s": attempts,
             "resumed_runs": cr.resumed, "stopped_by_signal": cr.stopped_by.signum if cr.stopped_by else None}
    doc = stats.summarize(df, conditions, campaign.spec.controllers, campaign=campaign.name, extra=extra)
    write_json(doc, out / SUMMARY_JSON)
    write_text_atomic(out / SUMMARY_MD, stats.summary_markdown(doc))
    figures.write_figures(df, campaign.varied_columns, campaign.spec.controllers, out / figures.FIGURES_DIR)
    return doc


def _previous_attempts(path: Path) -> list[float]:
    """Wall times of the earlier attempts recorded in an existing ``summary.json`` (an
    attempt ended by SIGKILL wrote none)."""
    if not path.is_file():
        return []
    try:
        return [float(t) for t in json.loads(path.read_text()).get("attempts_wall_time_s", [])]
    except (ValueError, TypeError, AttributeError):
        return []

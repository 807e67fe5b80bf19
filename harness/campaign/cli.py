"""``harness sweep CAMPAIGN [--jobs K] [--scheduler ADDR] [--out DIR] [--resume]`` and
``harness tune l1|npfg|nmpc [--campaign FILE] [--write] [--jobs N] [--scheduler ADDR] [--out DIR]``
(the tuning itself is :mod:`harness.campaign.tune`).

Order of work, so that bad input writes nothing: load and validate the campaign (every
run), check the output directory, reach the scheduler, and only then create files.
Exit status: 0 every run completed, 1 some run failed (its row says why), 2 bad input
(campaign file, output directory, scheduler), 128 + signal when stopped by SIGINT (130)
or SIGTERM (143) after the tables of the finished runs were written.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.errors import EXIT_FAILED, EXIT_OK, BadInput

log = logging.getLogger(__name__)

SWEEP_PREFIX = "sweep"


def default_jobs() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def add_sweep_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``harness sweep``."""
    p.add_argument("campaign", help="campaign YAML file, or the name of a shipped one (scenarios/campaigns/)")
    p.add_argument("--jobs", type=int, default=None, metavar="K",
                   help=f"local worker processes (default: the number of cores, here {default_jobs()})")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="run on a Dask distributed scheduler instead, e.g. tcp://host:8786 "
                        "(needs the `cluster` extra)")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="campaign directory (default runs/sweep-<name>-<UTC timestamp>/); a directory "
                        "holding the same campaign is resumed")
    p.add_argument("--resume", action="store_true",
                   help="finish an earlier attempt: the --out DIR, or the newest runs/sweep-<name>-*/")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    add_max_runs_argument(p)


def add_max_runs_argument(p: argparse.ArgumentParser) -> None:
    """``--max-runs N``: the most runs a campaign may plan (counted before it is expanded)."""
    from harness.campaign.spec import DEFAULT_MAX_RUNS

    p.add_argument("--max-runs", type=int, default=DEFAULT_MAX_RUNS, metavar="N",
                   help=f"refuse a campaign of more runs than this, counted before anything is planned "
                        f"(default {DEFAULT_MAX_RUNS})")


def _out_dir(out: Path | None, resume: bool, name: str) -> Path:
    from harness.outputs import DEFAULT_RUNS_ROOT, utc_stamp

    if out is not None:
        return out
    if resume:
        found = sorted(p for p in DEFAULT_RUNS_ROOT.glob(f"{SWEEP_PREFIX}-{name}-*") if p.is_dir())
        if not found:
            raise BadInput(f"--resume: no {DEFAULT_RUNS_ROOT}/{SWEEP_PREFIX}-{name}-*/ to resume; give --out DIR")
        return found[-1]
    return DEFAULT_RUNS_ROOT / f"{SWEEP_PREFIX}-{name}-{utc_stamp()}"


def check_backend_choice(jobs: int | None, scheduler: str | None) -> None:
    """``--jobs`` and ``--scheduler`` exclude each other (:class:`~harness.errors.BadInput`)."""
    if scheduler and jobs is not None:
        raise BadInput("give either --jobs (local processes) or --scheduler (Dask), not both")


def backend_text(backend, scheduler: str | None) -> str:
    """Where a campaign runs, for the log and the console: the scheduler or the processes."""
    return scheduler or f"{backend.jobs} local process{'es' if backend.jobs != 1 else ''}"


def make_backend(jobs: int | None, scheduler: str | None):
    """The backend of ``--jobs K`` (local processes, default :func:`default_jobs`) or
    ``--scheduler ADDR`` (Dask); raises :class:`~harness.campaign.backends.BackendError`
    when the scheduler cannot be reached."""
    from harness.campaign.backends import DaskBackend, LocalBackend
    from harness.campaign.execute import execute_run, failed_outcome, interrupted_outcome

    if scheduler:
        return DaskBackend(scheduler, execute_run, failed_outcome, interrupted_outcome)
    return LocalBackend(jobs if jobs is not None else default_jobs(), execute_run, failed_outcome)


@dataclass
class SweepDone:
    """A flown campaign: its state, the run table, the summary, where it ran."""

    cr: Any
    runs: Any
    summary: dict[str, Any]
    out: Path
    where: str


def execute_sweep(campaign_arg: str | Path, out: Path | None, *, jobs: int | None, scheduler: str | None,
                  resume: bool, progress: bool | None, max_runs: int | None = None) -> SweepDone:
    """Load, check and fly a campaign (``harness sweep`` and :func:`harness.api.sweep`); a bad
    campaign file raises :class:`~harness.scenario.ScenarioError`, other bad input
    :class:`~harness.errors.BadInput`, before anything is written."""
    from harness.campaign.backends import BackendError
    from harness.campaign.execute import CampaignDirError, check_campaign_dir, finalize, run_campaign, run_table
    from harness.campaign.spec import load_campaign, resolve_campaign_path

    campaign = load_campaign(resolve_campaign_path(str(campaign_arg)),
                             **({} if max_runs is None else {"max_runs": max_runs}))
    check_backend_choice(jobs, scheduler)
    out = _out_dir(out, resume, campaign.name)
    try:
        check_campaign_dir(out, campaign, must_exist=resume)
        backend = make_backend(jobs, scheduler)
    except (CampaignDirError, BackendError) as e:
        raise BadInput(str(e)) from None

    where = backend_text(backend, scheduler)
    log.info("campaign %s: %d runs on %s into %s", campaign.name, len(campaign.runs), where, out)
    cr = run_campaign(campaign, out, backend, progress=progress)
    if cr.disk_full is not None:  # the caller says what happened (tables of what fits are kept)
        return SweepDone(cr, None, None, out, where)
    runs = run_table(cr)
    return SweepDone(cr, runs, finalize(cr, runs), out, where)


def run_sweep(args) -> int:
    """``harness sweep``; a bad campaign file raises :class:`~harness.scenario.ScenarioError`,
    other bad input :class:`~harness.errors.BadInput` (both reported by the caller, exit 2)."""
    done = execute_sweep(args.campaign, args.out, jobs=args.jobs, scheduler=args.scheduler, resume=args.resume,
                         progress=False if args.no_progress else None, max_runs=args.max_runs)
    cr, doc, out, where = done.cr, done.summary, done.out, done.where
    if cr.disk_full is not None:
        return _stopped_by_full_disk(cr, args.campaign, out)
    campaign = cr.campaign
    print(f"campaign {campaign.name}: {doc['runs']} of {doc['planned_runs']} runs, {doc['completed']} completed, "
          f"{doc['failed']} failed, {doc['interrupted']} interrupted ({cr.resumed} from an earlier attempt); "
          f"{cr.elapsed_s:.1f} s on {where}"
          + (f"; {campaign.collapsed} combinations flying the same as another were flown once"
             if campaign.collapsed else ""))
    scenarios = {g["scenario"] for g in doc["pooled"]}
    for p in doc["paired"]:
        if p["median_ratio"] is None or (len(scenarios) > 1 and p["scenario"] != "all"):
            continue
        print(f"  {p['scenario']}: {p['metric']} {p['a']}/{p['b']} over {p['n_pairs']} pairs: median ratio "
              f"{p['median_ratio']:.3f} [{p['ci95_low']:.3f}, {p['ci95_high']:.3f}], Wilcoxon p "
              f"{'n/a' if p['wilcoxon_p'] is None else format(p['wilcoxon_p'], '.2g')}")
    print(f"campaign directory: {out}")
    if cr.stopped_by is not None:
        print(f"stopped by signal {cr.stopped_by.signum}: finished runs are in the tables; "
              f"run again with --resume --out {out} to finish", file=sys.stderr)
        return cr.stopped_by.exit_status
    return EXIT_OK if doc["failed"] == 0 else EXIT_FAILED


def _stopped_by_full_disk(cr, campaign_arg: str, out: Path) -> int:
    """A campaign stopped by a full disk: the tables if they still fit, one line saying what
    happened and how to finish, exit 1."""
    from harness.campaign.execute import finalize

    with contextlib.suppress(OSError):  # no room for the tables either: runs.csv holds the finished runs
        finalize(cr)
    done = sum(1 for r in cr.rows.values() if r["status"] != "interrupted")
    print(f"harness sweep: {cr.disk_full}; stopped with {done} of {len(cr.campaign.runs)} runs finished "
          f"(their rows are in {out / 'runs.csv'}); free some space and run `harness sweep {campaign_arg} "
          f"--resume --out {out}` to fly the rest", file=sys.stderr)
    return EXIT_FAILED


def add_tune_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``harness tune``."""
    from harness.guidance_gains import GUIDANCE_FILE, TUNABLE

    p.add_argument("controller", help=f"guidance law to tune ({', '.join(TUNABLE)})")
    p.add_argument("--campaign", metavar="FILE",
                   help="tuning campaign file (default: the shipped scenarios/campaigns/tune_<controller>.yaml)")
    p.add_argument("--write", action="store_true",
                   help=f"write the chosen values to <aircraft folder>/{GUIDANCE_FILE} (used by default by "
                        "every scenario of that aircraft)")
    p.add_argument("--jobs", type=int, default=None, metavar="N", help="local worker processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDR", help="run on a Dask distributed scheduler, e.g. tcp://host:8786")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="tuning directory (default runs/tune-<controller>-<UTC timestamp>/); one holding the "
                        "same tuning is resumed")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    add_max_runs_argument(p)


# --------------------------------------------------------------------------- harness tune
def run_tune(args) -> int:
    """``harness tune``. Bad input raises :class:`~harness.errors.BadInput` or
    :class:`~harness.scenario.ScenarioError` before anything is written (the CLI exits 2).
    Exit status 0 when a choice was made (failed candidates are only not eligible), 1 when
    no choice could be made (the reference defaults or every candidate failed), 128 + signal when
    stopped (the tables of the finished runs are written; running again resumes)."""
    from harness.campaign.backends import BackendError
    from harness.campaign.execute import CampaignDirError, check_campaign_dir, finalize, run_campaign, run_table
    from harness.campaign.spec import load_campaign, resolve_campaign_path
    from harness.campaign.tune import (
        OBJECTIVE_TEXT,
        TUNE_PREFIX,
        check_controller,
        check_tuning_campaign,
        choice_text,
        default_campaign,
        existing_gains,
        write_tuning,
    )
    from harness.guidance_gains import guidance_file
    from harness.outputs import DEFAULT_RUNS_ROOT, utc_stamp

    ctrl = args.controller
    settings_type = check_controller(ctrl)
    path = resolve_campaign_path(args.campaign or default_campaign(ctrl))
    campaign = load_campaign(path, max_runs=args.max_runs)
    aircraft = check_tuning_campaign(campaign, ctrl, settings_type)
    target = guidance_file(aircraft)
    existing = existing_gains(target) if args.write else {}
    if args.write and not os.access(target.parent, os.W_OK):
        raise BadInput(f"--write: cannot write into the aircraft folder {target.parent}")
    check_backend_choice(args.jobs, args.scheduler)
    out = args.out or DEFAULT_RUNS_ROOT / f"{TUNE_PREFIX}-{ctrl}-{utc_stamp()}"
    try:
        check_campaign_dir(out, campaign)
        backend = make_backend(args.jobs, args.scheduler)
    except (CampaignDirError, BackendError) as e:
        raise BadInput(str(e)) from None

    where = backend_text(backend, args.scheduler)
    print(f"tuning {ctrl} for aircraft {aircraft}: {len(campaign.runs)} runs of campaign {campaign.name} "
          f"on {where} into {out}")
    print(f"objective: {OBJECTIVE_TEXT}")
    print(f"choice: {choice_text(ctrl)}")
    cr = run_campaign(campaign, out, backend, progress=False if args.no_progress else None)
    if cr.disk_full is not None:
        print(f"harness tune: {cr.disk_full}; free some space and run again with --out {out} to finish",
              file=sys.stderr)
        return EXIT_FAILED
    runs = run_table(cr)
    summary = finalize(cr, runs)
    if cr.stopped_by is not None:
        print(f"stopped by signal {cr.stopped_by.signum}; run again with --out {out} to finish", file=sys.stderr)
        return cr.stopped_by.exit_status
    try:
        doc = write_tuning(out, campaign, runs, ctrl, settings_type, aircraft, failed_runs=int(summary["failed"]),
                           wall_time_s=float(summary["wall_time_s"]), write_to=target if args.write else None,
                           existing=existing)
    except ValueError as e:
        print(f"harness tune: {e}; nothing chosen (see {out / 'runs.csv'})", file=sys.stderr)
        return EXIT_FAILED
    _print_tuning(doc)
    print(f"wrote {target}" if args.write else f"not written (add --write to install the values as {target})")
    print(f"tuning directory: {out}")
    return EXIT_OK


def _print_tuning(doc) -> None:
    from harness.campaign.stats import number_text
    from harness.campaign.tune import reference_label, values_text
    from harness.guidance_gains import TUNABLE

    ctrl, ch, px4 = doc["controller"], doc["chosen"], doc["px4_default"]
    keys = TUNABLE[ctrl]
    best = sorted((c for c in doc["candidates"] if c["objective"] is not None), key=lambda c: c["objective"])[:5]
    print(f"best candidates ({', '.join(keys)}: J):")
    for rec in best:
        print(f"  {', '.join(f'{rec[k]:g}' for k in keys)}: {rec['objective']:.3f}")
    print(f"chosen: {values_text(ch, ctrl)}, J = {number_text(ch['objective'])}; "
          f"{reference_label(ctrl)} {values_text(px4, ctrl)}: J = {number_text(px4['objective'])} "
          f"({doc['runs']} runs, {doc['failed_runs']} failed, {doc['wall_time_s']:.0f} s)")

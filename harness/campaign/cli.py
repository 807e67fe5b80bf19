"""``harness sweep CAMPAIGN [--jobs K] [--scheduler ADDR] [--out DIR] [--resume]``.

Order of work, so that bad input writes nothing: load and validate the campaign (every
run), check the output directory, reach the scheduler, and only then create files.
Exit status: 0 every run completed, 1 some run failed (its row says why), 2 bad input
(campaign file, output directory, scheduler), 128 + signal when stopped by SIGINT (130)
or SIGTERM (143) after the tables of the finished runs were written.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

log = logging.getLogger(__name__)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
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


class _BadInput(Exception):
    pass


def _out_dir(args, name: str) -> Path:
    from harness.outputs import DEFAULT_RUNS_ROOT, utc_stamp

    if args.out is not None:
        return args.out
    if args.resume:
        found = sorted(p for p in DEFAULT_RUNS_ROOT.glob(f"{SWEEP_PREFIX}-{name}-*") if p.is_dir())
        if not found:
            raise _BadInput(f"--resume: no {DEFAULT_RUNS_ROOT}/{SWEEP_PREFIX}-{name}-*/ to resume; give --out DIR")
        return found[-1]
    return DEFAULT_RUNS_ROOT / f"{SWEEP_PREFIX}-{name}-{utc_stamp()}"


def run_sweep(args) -> int:
    """``harness sweep``; a bad campaign file raises :class:`~harness.scenario.ScenarioError`
    (reported by the caller with exit 2), other bad input is reported here."""
    from harness.campaign.backends import BackendError, DaskBackend, LocalBackend
    from harness.campaign.execute import (
        CampaignDirError,
        check_campaign_dir,
        execute_run,
        failed_outcome,
        finalize,
        interrupted_outcome,
        run_campaign,
    )
    from harness.campaign.spec import load_campaign, resolve_campaign_path

    campaign = load_campaign(resolve_campaign_path(args.campaign))
    try:
        if args.scheduler and args.jobs is not None:
            raise _BadInput("give either --jobs (local processes) or --scheduler (Dask), not both")
        out = _out_dir(args, campaign.name)
        check_campaign_dir(out, campaign, must_exist=args.resume)
        if args.scheduler:
            backend = DaskBackend(args.scheduler, execute_run, failed_outcome, interrupted_outcome)
        else:
            backend = LocalBackend(args.jobs if args.jobs is not None else default_jobs(), execute_run, failed_outcome)
    except (_BadInput, CampaignDirError, BackendError) as e:
        print(f"harness sweep: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT

    where = args.scheduler or f"{backend.jobs} local process{'es' if backend.jobs != 1 else ''}"
    log.info("campaign %s: %d runs on %s into %s", campaign.name, len(campaign.runs), where, out)
    cr = run_campaign(campaign, out, backend, progress=False if args.no_progress else None)
    doc = finalize(cr)
    print(f"campaign {campaign.name}: {doc['runs']} of {doc['planned_runs']} runs, {doc['completed']} completed, "
          f"{doc['failed']} failed, {doc['interrupted']} interrupted ({cr.resumed} from an earlier attempt); "
          f"{cr.elapsed_s:.1f} s on {where}")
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

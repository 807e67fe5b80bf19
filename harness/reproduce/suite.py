"""``harness reproduce``: fly the paper suite, identify the roll model, judge the claims.

The path of one reproduction: :func:`~harness.reproduce.cases.paper_cases` lists the
runs; each is loaded from ``scenarios/paper/`` with its overrides, flown by
:func:`harness.runner.simulate` and written as a normal run directory under
``cases/<case_id>/``; ``harness sysid``'s identification runs into ``sysid/``;
:func:`~harness.reproduce.claims.evaluate_claims` decides the verdicts and
:func:`~harness.reproduce.report.write_reproduction_report` writes ``REPORT.md``,
``report.json`` and ``figures/``.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path

from harness.outputs import DEFAULT_RUNS_ROOT, prepare_out_dir, utc_stamp, write_run_dir
from harness.reproduce.cases import Case, CaseOutcome, load_overrides, paper_cases
from harness.reproduce.claims import NOT_EVALUATED, Claim, evaluate_claims
from harness.reproduce.report import REPORT_ARTIFACTS, git_commit, versions, write_reproduction_report
from harness.scenario import load_scenario, resolve_scenario_path

log = logging.getLogger(__name__)

CASES_DIR = "cases"
SYSID_DIR = "sysid"


def default_reproduce_dir(root: str | Path = DEFAULT_RUNS_ROOT) -> Path:
    """``runs/reproduce-<UTC timestamp>/``."""
    return Path(root) / f"reproduce-{utc_stamp()}"


def fly_case(case: Case, out_dir: Path, *, force: bool = False, rrd: bool = True) -> CaseOutcome:
    """Load, fly and write one case into ``out_dir/cases/<case_id>/``."""
    from harness.runner import RunOptions, simulate  # imports JSBSim: only when flying

    scn = load_scenario(resolve_scenario_path(case.scenario), load_overrides(case))
    run_dir = prepare_out_dir(out_dir / CASES_DIR / case.case_id, force, marker=True)
    result = simulate(scn, options=RunOptions(progress=False))
    metrics = write_run_dir(result, scn, run_dir, rrd=rrd)
    return CaseOutcome(case=case, scenario=scn, result=result, metrics=metrics, run_dir=run_dir)


def _identify(out_dir: Path, force: bool, rrd: bool):
    """The roll identification for claim C8: ``(result, sysid_dir, failure)``."""
    from harness.sysid import write_report
    from harness.sysid.cli import identify_jsbsim

    sysid_dir = prepare_out_dir(out_dir / SYSID_DIR, force,
                                artifacts=("roll_model.yaml", "sysid.md", "sysid.png", "sysid.rrd"))
    try:
        result = identify_jsbsim()
        write_report(result, sysid_dir, rrd=rrd)
    except Exception as exc:  # the other claims still get their report
        log.exception("roll identification failed")
        return None, sysid_dir, f"identification failed: {exc!r}"
    return result, sysid_dir, None


def verdict_table(claims: Sequence[Claim]) -> str:
    """Plain-text verdict table for the terminal."""
    width = max(len(c.title) for c in claims)
    lines = [f"{c.claim_id:3s} {c.title:{width}s}  {c.verdict}" for c in claims]
    return "\n".join(lines)


def run_reproduction(out: str | Path | None = None, *, quick: bool = False, force: bool = False,
                     rrd: bool = True, progress: bool | None = None) -> int:
    """Fly the suite and write the report. Exit status 0 when every run (and the
    identification) completed, 1 otherwise; the report is written either way, with the
    claims that lost a run marked ``not evaluated``.

    A stop request (:mod:`harness.interrupt`: SIGINT/SIGTERM under the CLI) ends the
    current case early (its run directory written as usual), skips the remaining cases
    and the identification, writes the report of what was flown and returns 130 (SIGINT)
    or 143 (SIGTERM)."""
    from harness.interrupt import current as current_stop
    from harness.runner import progress_bar, warnings_once

    out_dir = prepare_out_dir(out or default_reproduce_dir(), force, artifacts=REPORT_ARTIFACTS)
    started = datetime.now(UTC)
    t0 = time.perf_counter()
    cases = paper_cases(quick)
    bar = progress_bar(progress, len(cases) + 1, "reproduce", unit="run")
    outcomes: dict[str, CaseOutcome] = {}
    stop = current_stop()
    sysid, sysid_dir, sysid_failure = None, None, None
    try:
        with warnings_once():  # the suite flies the same scenarios many times
            for case in cases:
                if stop.requested:
                    break
                if bar is not None:
                    bar.set_postfix_str(case.case_id)
                outcomes[case.case_id] = o = fly_case(case, out_dir, force=force, rrd=rrd)
                log.info("%s: %s", case.case_id, "completed" if o.completed else f"failed: {o.result.failure}")
                if bar is not None:
                    bar.update()
            if stop.requested:
                sysid_failure = "interrupted before the roll identification"
            else:
                if bar is not None:
                    bar.set_postfix_str("roll identification")
                sysid, sysid_dir, sysid_failure = _identify(out_dir, force, rrd)
                if bar is not None:
                    bar.update()
    finally:
        if bar is not None:
            bar.close()
    claims = evaluate_claims(outcomes, sysid, sysid_failure)
    header = {"generated_utc": started.strftime("%Y-%m-%dT%H:%M:%SZ"), "mode": "quick" if quick else "full",
              "wall_time_s": time.perf_counter() - t0, "commit": git_commit(), "versions": versions(), "rrd": rrd}
    report = write_reproduction_report(out_dir, claims, outcomes, header=header, sysid_dir=sysid_dir)
    print(verdict_table(claims))
    print(f"report: {report}")
    if stop.requested:
        print(f"interrupted after {len(outcomes)} of {len(cases)} cases; the report covers those")
        return stop.exit_status
    failed = [cid for cid, o in outcomes.items() if not o.completed]
    if failed or sysid_failure:
        print(f"incomplete: {', '.join(failed + (['sysid'] if sysid_failure else []))}; the claims that need "
              f"them are {NOT_EVALUATED!r}")
        return 1
    return 0

"""The Python API: :func:`simulate`, :func:`compare` and :func:`sweep` (docs/api.md).

``harness run``, ``harness compare`` and ``harness sweep`` go through the same code
(:mod:`harness.simulation`, :mod:`harness.compare`, :mod:`harness.campaign.cli`), so a run
flown from Python is the run the command line flies: the same resolved scenario, the same
rows of ``timeseries.csv``, the same ``metrics.json``.

Bad input raises :class:`harness.scenario.ScenarioError` (a scenario or campaign that
cannot be flown: names the source and the field) or :class:`harness.errors.BadInput`
(anything else, e.g. an unknown controller), both with the message the command line
prints after ``harness <command>: error:``.
"""

from __future__ import annotations

import errno
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness.compare import ComparisonResult
from harness.compare import compare_controllers as compare
from harness.errors import BadInput
from harness.scenario import ScenarioError
from harness.simulation import SimulationResult, simulate

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["BadInput", "ComparisonResult", "ScenarioError", "SimulationResult", "SweepResult", "compare",
           "simulate", "sweep"]


# --------------------------------------------------------------------------- sweep
@dataclass
class SweepResult:
    """A finished campaign.

    Attributes
    ----------
    runs : DataFrame
        The run table (``runs.parquet``): one row per run, docs/campaigns.md.
    summary : dict
        The ``summary.json`` document (pooled statistics, paired comparisons).
    out : Path
        The campaign directory.
    """

    runs: pd.DataFrame
    summary: dict[str, Any]
    out: Path


def sweep(campaign: str | Path, out: str | Path | None = None, *, jobs: int | None = None,
          resume: bool = False, progress: bool = False) -> SweepResult:
    """Fly a campaign, as ``harness sweep`` does, and return its run table.

    Parameters
    ----------
    campaign : str or Path
        A campaign file or the name of a shipped one (``scenarios/campaigns/``).
    out : str or Path, optional
        The campaign directory (default ``runs/sweep-<name>-<UTC timestamp>/``); one holding
        the same campaign is resumed.
    jobs : int, optional
        Local worker processes (default: the cores this process may use).
    resume : bool
        Finish an earlier attempt (``out``, or the newest ``runs/sweep-<name>-*/``).
    progress : bool
        Show a progress bar (off by default).

    Returns
    -------
    SweepResult
        ``.runs`` (DataFrame), ``.summary`` (dict), ``.out``.

    Raises
    ------
    ScenarioError
        the campaign file (or a run it expands to) cannot be flown.
    BadInput
        the output directory cannot hold the campaign.
    OSError
        the disk filled while the campaign flew (ENOSPC): the finished runs are kept and a
        call with ``resume=True`` flies the rest.
    """
    from harness.campaign.cli import execute_sweep

    done = execute_sweep(campaign, None if out is None else Path(out), jobs=jobs, scheduler=None,
                         resume=resume, progress=progress)
    if done.cr.disk_full is not None:
        raise OSError(errno.ENOSPC, f"{done.cr.disk_full}; the finished runs' rows are in {done.out / 'runs.csv'}; "
                      f"free some space and call sweep(..., out={str(done.out)!r}, resume=True) to fly the rest")
    return SweepResult(done.runs, done.summary, done.out)

"""The run directory (``docs/run-directory.md``): ``scenario.yaml``, ``timeseries.csv``, ``metrics.json``,
``summary.png`` and ``run.rrd``.

``prepare_out_dir`` refuses an existing non-empty directory unless forced; ``write_run_dir``
writes everything from a finished :class:`~harness.runlog.RunResult`. The CSV holds every
value with Python's shortest round-trip float repr, so metrics recomputed from it equal
the ones in ``metrics.json``.
"""

from __future__ import annotations

import csv
import json
import logging
from collections.abc import Iterable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from harness.metrics import compute_metrics
from harness.plots import plot_summary
from harness.recording import record_run
from harness.runlog import COLUMNS, RunResult
from harness.scenario import Scenario, dump_scenario

log = logging.getLogger(__name__)

SCENARIO_FILE = "scenario.yaml"
TIMESERIES_FILE = "timeseries.csv"
METRICS_FILE = "metrics.json"
SUMMARY_FILE = "summary.png"
RRD_FILE = "run.rrd"
#: Files a run directory consists of (removed from a forced existing directory before writing).
RUN_ARTIFACTS: tuple[str, ...] = (SCENARIO_FILE, TIMESERIES_FILE, METRICS_FILE, SUMMARY_FILE, RRD_FILE)
DEFAULT_RUNS_ROOT = Path("runs")


class OutputExistsError(FileExistsError):
    """The output directory exists and is not empty (and ``force`` was not given)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        super().__init__(f"output directory {path} exists and is not empty; "
                         f"use --force to overwrite it or choose another --out")


def utc_stamp(now: datetime | None = None) -> str:
    """``YYYYmmddTHHMMSSZ`` of ``now`` (default: the current UTC time)."""
    now = now or datetime.now(UTC)
    return now.astimezone(UTC).strftime("%Y%m%dT%H%M%SZ")


def default_out_dir(scenario_name: str, controller: str, *, root: str | Path = DEFAULT_RUNS_ROOT,
                    now: datetime | None = None) -> Path:
    """``runs/<scenario>-<controller>-<UTC timestamp>/`` (relative to the working directory)."""
    return Path(root) / f"{scenario_name}-{controller}-{utc_stamp(now)}"


def prepare_out_dir(path: str | Path, force: bool = False, *,
                    artifacts: Iterable[str] = RUN_ARTIFACTS) -> Path:
    """Create the output directory; refuse an existing non-empty one unless ``force``.

    With ``force`` only the known ``artifacts`` of a previous run are removed (so stale
    files cannot be mistaken for this run's); nothing else in the directory is touched.

    Raises
    ------
    OutputExistsError
        ``path`` is a non-empty directory and ``force`` is False.
    NotADirectoryError
        ``path`` exists and is not a directory.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise NotADirectoryError(f"output path {p} exists and is not a directory")
    if p.is_dir() and any(p.iterdir()):
        if not force:
            raise OutputExistsError(p)
        for name in artifacts:
            f = p / name
            if f.is_file() or f.is_symlink():
                f.unlink()
    p.mkdir(parents=True, exist_ok=True)
    return p


def write_timeseries_csv(result: RunResult, path: str | Path) -> Path:
    """Write the ``timeseries.csv`` columns (header = :data:`COLUMNS`), one row per guidance step.

    Floats use the shortest repr that round-trips exactly; NaN is written as ``nan``."""
    n = len(result.columns["t_s"])
    data = np.column_stack([np.asarray(result.columns[k], dtype=float) for k in COLUMNS]) if n else \
        np.zeros((0, len(COLUMNS)))
    path = Path(path)
    with path.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMNS)
        w.writerows(data.tolist())
    return path


def read_timeseries_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a ``timeseries.csv`` back into column name -> float array."""
    with Path(path).open(newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [[float(v) for v in row] for row in reader]
    data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    return {name: data[:, i].copy() for i, name in enumerate(header)}


def write_json(obj: Mapping[str, Any], path: str | Path) -> Path:
    """Write strict JSON (NaN/inf refused), indented, newline-terminated."""
    path = Path(path)
    path.write_text(json.dumps(obj, indent=2, allow_nan=False) + "\n")
    return path


def write_run_dir(result: RunResult, scenario: Scenario, out_dir: str | Path, *, rrd: bool = True,
                  spawn: bool = False, connect_url: str | None = None) -> dict[str, Any]:
    """Write a complete run directory and return the metrics.

    The directory is created if needed (use :func:`prepare_out_dir` first to refuse an
    existing one). Files are written in the order scenario, CSV, metrics, PNG, rrd, so a
    failure late in the chain still leaves the data. ``rrd=False`` skips ``run.rrd``;
    ``spawn``/``connect_url`` stream the recording live as well (also without a file).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dump_scenario(scenario, out / SCENARIO_FILE)
    write_timeseries_csv(result, out / TIMESERIES_FILE)
    metrics = compute_metrics(result)
    write_json(metrics, out / METRICS_FILE)
    plot_summary(result, metrics, out / SUMMARY_FILE)
    if rrd or spawn or connect_url:
        record_run(result, out / RRD_FILE if rrd else None, spawn=spawn, connect_url=connect_url)
    log.info("wrote run directory %s", out)
    return metrics

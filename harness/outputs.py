"""The run directory (``docs/run-directory.md``): ``scenario.yaml``, ``timeseries.csv``, ``metrics.json``,
``summary.png`` and ``run.rrd``.

``prepare_out_dir`` refuses an existing non-empty directory unless forced (and an
unwritable one, before anything is flown); ``write_run_dir`` writes everything from a
finished :class:`~harness.runlog.RunResult`. The CSV holds every value with Python's
shortest round-trip float repr, so metrics recomputed from it equal the ones in
``metrics.json``.

Every file is written atomically (:mod:`harness.atomic`: temporary name, then rename).
A run directory holds the :data:`INCOMPLETE_MARKER` file from the moment it is prepared
until its last file is in place, so a directory whose run was killed hard (SIGKILL, power
cut) still says so; :func:`run_dir_complete` tells the two apart (see docs/robustness.md).
"""

from __future__ import annotations

import contextlib
import csv
import json
import logging
import os
from collections.abc import Iterable, Mapping
from concurrent.futures import ThreadPoolExecutor
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from harness.atomic import OutputWriteError, atomic_path, is_partial, write_text_atomic
from harness.metrics import compute_metrics
from harness.plots import DPI, summary_pixels, write_pixels
from harness.recording import record_run
from harness.runlog import COLUMNS, RunResult
from harness.scenario import Scenario, dump_scenario

log = logging.getLogger(__name__)

SCENARIO_FILE = "scenario.yaml"
TIMESERIES_FILE = "timeseries.csv"
METRICS_FILE = "metrics.json"
SUMMARY_FILE = "summary.png"
RRD_FILE = "run.rrd"
#: Present while a run directory is being flown and written; removed after its last file.
INCOMPLETE_MARKER = "INCOMPLETE"
_MARKER_TEXT = ("This run directory is incomplete: its run is still going, or it was killed before the\n"
                "outputs were written. A complete run directory has metrics.json and no INCOMPLETE file.\n")
#: Files a run directory consists of (removed from a forced existing directory before writing).
RUN_ARTIFACTS: tuple[str, ...] = (SCENARIO_FILE, TIMESERIES_FILE, METRICS_FILE, SUMMARY_FILE, RRD_FILE)
#: Rows converted to text per block when writing the CSV (bounds the memory of long runs).
CSV_BLOCK_ROWS = 4096
DEFAULT_RUNS_ROOT = Path("runs")


class OutputNotWritableError(OSError):
    """The output directory cannot be created or written (permissions, read-only or full disk)."""

    def __init__(self, path: Path, reason: OSError) -> None:
        self.path = path
        super().__init__(f"output directory {path} is not writable: {reason.strerror or reason}")
        self.errno = reason.errno  # a full disk stays recognisable (ENOSPC)


class OutputExistsError(FileExistsError):
    """The output directory exists and is not empty (and ``force`` was not given)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        super().__init__(f"output directory {path} exists and is not empty; "
                         f"use --force to overwrite it or choose another --out")


class RunDirWriteError(OutputWriteError):
    """A run directory could not be written in full after its run: ``path`` the file that
    failed, ``kept`` the files written before it (the :data:`INCOMPLETE_MARKER` says so)."""

    def __init__(self, error: OutputWriteError, kept: list[str], outcome: str) -> None:
        super().__init__(error.path, error.reason)
        self.kept = kept
        self.outcome = outcome

    def __str__(self) -> str:
        kept = ", ".join(self.kept) if self.kept else "nothing"
        return (f"could not write {self.path}: {self.strerror}; the run {self.outcome}, kept: {kept} "
                f"(see {self.path.parent / INCOMPLETE_MARKER})")


def _write_failed_marker(marker: Path, error: OutputWriteError, kept: list[str], outcome: str) -> None:
    """Rewrite the :data:`INCOMPLETE_MARKER` to say which file failed and what was kept (best
    effort: the failed file's temporary copy is gone, so its space is free again)."""
    missing = [f for f in RUN_ARTIFACTS if f not in kept]
    text = (f"This run directory is incomplete: the run {outcome}, but {error.path.name} could not be "
            f"written ({error.strerror}).\nKept: {', '.join(kept) if kept else 'nothing'}. "
            f"Missing: {', '.join(missing)}.\n")
    with contextlib.suppress(OSError):
        marker.write_text(text)


def utc_stamp(now: datetime | None = None) -> str:
    """``YYYYmmddTHHMMSSZ`` of ``now`` (default: the current UTC time)."""
    now = now or datetime.now(UTC)
    return now.astimezone(UTC).strftime("%Y%m%dT%H%M%SZ")


def default_out_dir(scenario_name: str, controller: str, *, root: str | Path = DEFAULT_RUNS_ROOT,
                    now: datetime | None = None) -> Path:
    """``runs/<scenario>-<controller>-<UTC timestamp>/`` (relative to the working directory)."""
    return Path(root) / f"{scenario_name}-{controller}-{utc_stamp(now)}"


def prepare_out_dir(path: str | Path, force: bool = False, *,
                    artifacts: Iterable[str] = RUN_ARTIFACTS, marker: bool = False) -> Path:
    """Create the output directory; refuse an existing non-empty one unless ``force``.

    With ``force`` only the known ``artifacts`` of a previous run (and temporary files of
    an interrupted write) are removed, so stale files cannot be mistaken for this run's;
    nothing else in the directory is touched. The directory is checked to be writable by
    writing a file into it: :data:`INCOMPLETE_MARKER` when ``marker`` (a run directory,
    see :func:`write_run_dir`), else a probe that is removed again.

    Raises
    ------
    OutputExistsError
        ``path`` is a non-empty directory and ``force`` is False.
    NotADirectoryError
        ``path`` exists and is not a directory.
    OutputNotWritableError
        the directory cannot be created or written; directories this call created are
        removed again.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise NotADirectoryError(f"output path {p} exists and is not a directory")
    if p.is_dir() and any(p.iterdir()):
        if not force:
            raise OutputExistsError(p)
        for name in (*artifacts, INCOMPLETE_MARKER):
            f = p / name
            if f.is_file() or f.is_symlink():
                f.unlink()
        for f in p.iterdir():
            if is_partial(f) and f.is_file():
                f.unlink()
    created = [a for a in (p, *p.parents) if not a.exists()]
    try:
        p.mkdir(parents=True, exist_ok=True)
        if marker:
            (p / INCOMPLETE_MARKER).write_text(_MARKER_TEXT)
        else:
            probe = p / f".write-probe-{os.getpid()}"
            probe.write_text("")
            probe.unlink()
    except OSError as e:
        for d in created:  # innermost first
            with contextlib.suppress(OSError):
                d.rmdir()
        raise OutputNotWritableError(p, e) from None
    return p


def run_dir_complete(path: str | Path) -> bool:
    """True when ``path`` is a finished run directory: ``metrics.json`` is there and the
    :data:`INCOMPLETE_MARKER` is not (a run killed hard leaves the marker)."""
    p = Path(path)
    return (p / METRICS_FILE).is_file() and not (p / INCOMPLETE_MARKER).exists()


def _column_text(values: np.ndarray) -> list[str]:
    """``repr`` of every float of a column (the shortest text that round-trips). A column
    of few distinct values (segment, latency, a steady wind) has each value converted
    once; distinct by bit pattern, so ``-0.0`` stays ``-0.0``."""
    if len(values) >= 32:
        bits = np.ascontiguousarray(values, dtype=float).view(np.int64)
        distinct, index = np.unique(bits, return_inverse=True)
        if 2 * len(distinct) <= len(values):
            text = [repr(v) for v in distinct.view(float).tolist()]
            return [text[i] for i in index.tolist()]
    return [repr(v) for v in values.tolist()]


def write_timeseries_csv(result: RunResult, path: str | Path) -> Path:
    """Write the ``timeseries.csv`` columns (header = :data:`COLUMNS`), one row per guidance step.

    Floats use the shortest repr that round-trips exactly (``repr``); NaN is written as
    ``nan``. The text is what :func:`csv.writer` writes for the same rows (no field ever
    needs quoting), built column by column."""
    n = len(result.columns["t_s"])
    data = np.column_stack([np.asarray(result.columns[k], dtype=float) for k in COLUMNS]) if n else \
        np.zeros((0, len(COLUMNS)))
    path = Path(path)
    with atomic_path(path) as tmp, tmp.open("w", newline="") as f:
        f.write(",".join(COLUMNS) + "\n")
        for i in range(0, n, CSV_BLOCK_ROWS):
            cols = [_column_text(data[i:i + CSV_BLOCK_ROWS, j]) for j in range(len(COLUMNS))]
            f.write("\n".join(map(",".join, zip(*cols))) + "\n")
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
    return write_text_atomic(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def _write_png_atomic(pixels: np.ndarray, dpi: float, path: Path) -> None:
    """``summary.png`` from finished pixels, written atomically (zlib and the file I/O
    release the GIL, so this overlaps the recording)."""
    with atomic_path(path) as tmp:
        write_pixels(pixels, tmp, dpi=dpi)


def write_run_dir(result: RunResult, scenario: Scenario, out_dir: str | Path, *, rrd: bool = True,
                  spawn: bool = False, connect_url: str | None = None) -> dict[str, Any]:
    """Write a complete run directory and return the metrics.

    The directory is created if needed (use :func:`prepare_out_dir` with ``marker=True``
    first to refuse an existing one and mark it incomplete during the flight). Every file
    is written atomically, in the order scenario, CSV, metrics, the PNG's figure (encoded
    and written in a worker thread) beside the rrd, so a failure late in the chain still
    leaves the data, and a failed PNG still the recording (its error is raised after);
    the :data:`INCOMPLETE_MARKER` is removed last, after both have finished.
    ``rrd=False`` skips ``run.rrd``; ``spawn``/``connect_url`` stream the recording live as
    well (also without a file).

    Raises
    ------
    RunDirWriteError
        a file could not be written (a full disk): it names the file and the files kept,
        and the marker is rewritten to say the same (it stays)
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    marker = out / INCOMPLETE_MARKER
    if not marker.exists():
        marker.write_text(_MARKER_TEXT)
    kept: list[str] = []
    outcome = "flew to its end" if result.completed else f"ended early ({result.failure})"
    try:
        metrics = _write_run_files(result, scenario, out, kept, rrd=rrd, spawn=spawn, connect_url=connect_url)
    except OutputWriteError as e:
        _write_failed_marker(marker, e, kept, outcome)
        raise RunDirWriteError(e, kept, outcome) from e.reason
    marker.unlink()
    log.info("wrote run directory %s", out)
    return metrics


def _write_run_files(result: RunResult, scenario: Scenario, out: Path, kept: list[str], *, rrd: bool,
                     spawn: bool, connect_url: str | None) -> dict[str, Any]:
    """The files of :func:`write_run_dir`, in order; each name joins ``kept`` once written."""
    dump_scenario(scenario, out / SCENARIO_FILE)
    kept.append(SCENARIO_FILE)
    write_timeseries_csv(result, out / TIMESERIES_FILE)
    kept.append(TIMESERIES_FILE)
    metrics = compute_metrics(result)
    write_json(metrics, out / METRICS_FILE)
    kept.append(METRICS_FILE)
    # the figure is drawn here (Python and the GIL throughout), then encoded and written in
    # a worker thread while the recording is written: the zlib pass, the file I/O and
    # rerun's encoding run outside the GIL and overlap. A drawing thread beside the
    # recording was slower: every call into rerun gives up the GIL and waited up to a
    # switch interval (5 ms) to get it back from a thread drawing in Python.
    png_error: BaseException | None = None
    try:
        pixels = summary_pixels(result, metrics)
    except Exception as e:  # noqa: BLE001 - raised once the recording is written
        png_error, pixels = e, None
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="summary-png") as pool:
        png = None if pixels is None else pool.submit(_write_png_atomic, pixels, DPI, out / SUMMARY_FILE)
        try:
            if rrd or spawn or connect_url:
                record_run(result, out / RRD_FILE if rrd else None, spawn=spawn, connect_url=connect_url)
                if rrd:
                    kept.append(RRD_FILE)
        finally:
            if png is not None:
                png_error = png.exception()
                if png_error is None:
                    kept.append(SUMMARY_FILE)
    if png_error is not None:
        raise png_error
    return metrics

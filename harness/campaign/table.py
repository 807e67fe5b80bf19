"""The run table of a campaign: ``runs.csv`` (streamed, one line per finished run) and
``runs.parquet`` (typed), see docs/campaigns.md.

Columns: ``run_id, scenario, controller, seed, status``, one column per varied key (its
dotted name), then every key of ``metrics.json`` (nested ones dotted, ``solve_ms.p50``;
``scenario`` and ``controller`` are not repeated). ``failure`` (a metrics key) holds the
reason of a failed or interrupted run. Cells are written as ``metrics.json`` holds them:
floats with Python's shortest round-trip repr (so a cell reads back bit for bit), booleans
``True``/``False``, lists joined by ``;``, ``None`` as an empty cell.
"""

from __future__ import annotations

import contextlib
import csv
import io
from collections.abc import Iterable, Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pandas as pd

from harness.atomic import atomic_path

RUNS_CSV = "runs.csv"
RUNS_PARQUET = "runs.parquet"
FIXED_COLUMNS: tuple[str, ...] = ("run_id", "scenario", "controller", "seed", "status")
STATUSES: tuple[str, ...] = ("completed", "failed", "interrupted")
#: Metrics that depend on the machine's speed: a campaign row equals a stand-alone run in
#: every other column, bit for bit.
WALL_TIME_COLUMNS: tuple[str, ...] = ("wall_time_s", "realtime_factor", "solve_ms.mean", "solve_ms.p50",
                                      "solve_ms.p99", "solve_ms.max")
#: Metrics whose empty-run value (``None``) does not show their type.
#: (``latency_setting_ms`` is a number in ``metrics.json`` or the text ``measured``)
_METRIC_DTYPE_OVERRIDES: dict[str, str] = {"failure": "string", "latency_setting_ms": "string"}
LIST_SEPARATOR = ";"


def flatten_metrics(metrics: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"solve_ms": {"p50": x}}`` -> ``{"solve_ms.p50": x}`` (lists are kept as values)."""
    out: dict[str, Any] = {}
    for k, v in metrics.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten_metrics(v, f"{name}."))
        else:
            out[name] = v
    return out


@lru_cache(maxsize=1)
def metric_dtypes() -> dict[str, str]:
    """Metric column -> pandas dtype, from :func:`harness.metrics.compute_metrics` of a run
    with no rows (so new metrics join the table by themselves). ``None`` values are floats."""
    from harness.metrics import compute_metrics
    from harness.runlog import COLUMNS, RunResult

    empty = RunResult(scenario_name="-", controller="-", plant="-", columns={k: np.zeros(0) for k in COLUMNS},
                      setpoints={"airspeed_mps": 0.0, "alt_m": 0.0})
    out = {}
    for k, v in flatten_metrics(compute_metrics(empty)).items():
        if k in ("scenario", "controller"):
            continue
        out[k] = _METRIC_DTYPE_OVERRIDES.get(k) or value_dtype([v])
    return out


def value_dtype(values: Iterable[Any]) -> str:
    """The pandas dtype of a column holding these Python values (``None`` ignored):
    ``boolean``, ``Int64``, ``float64`` or ``string``."""
    vals = [v for v in values if v is not None]
    if vals and all(isinstance(v, (bool, np.bool_)) for v in vals):
        return "boolean"
    if vals and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in vals):
        return "Int64"
    if all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) for v in vals):
        return "float64"
    return "string"


def table_columns(varied_columns: Sequence[str]) -> list[str]:
    """The header of ``runs.csv``."""
    return [*FIXED_COLUMNS, *varied_columns, *metric_dtypes()]


def format_cell(value: Any) -> str:
    """A cell of ``runs.csv`` (see the module docstring)."""
    if value is None:
        return ""
    if isinstance(value, (list, tuple)):
        return LIST_SEPARATOR.join(str(v) for v in value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_cell(text: str, dtype: str) -> Any:
    """Inverse of :func:`format_cell` for one column dtype (empty -> ``None``)."""
    if text == "":
        return None
    if dtype == "float64":
        return float(text)
    if dtype == "Int64":
        return int(text)
    if dtype == "boolean":
        if text not in ("True", "False"):
            raise ValueError(f"not a boolean cell: {text!r}")
        return text == "True"
    return text


def csv_line(cells: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


class RunsCsv:
    """``runs.csv`` opened for streaming: each row is one ``write`` + ``flush`` (in the
    kernel once the call returns), so a killed campaign loses at most the line being
    written, which :func:`read_rows` drops on resume."""

    def __init__(self, path: Path, columns: Sequence[str], rows: Iterable[Mapping[str, str]] = ()) -> None:
        self.path = Path(path)
        self.columns = list(columns)
        with atomic_path(self.path) as tmp, tmp.open("w", newline="") as f:  # whole or absent
            f.write(csv_line(self.columns))
            for r in rows:
                f.write(csv_line([r.get(c, "") for c in self.columns]))
        self._f: TextIO | None = self.path.open("a", newline="")

    def append(self, row: Mapping[str, str]) -> None:
        assert self._f is not None, "runs.csv is closed"
        self._f.write(csv_line([row.get(c, "") for c in self.columns]))
        self._f.flush()

    def close(self) -> None:
        """Close the file; a line that cannot be flushed any more (a full disk) is dropped
        (:func:`read_rows` drops a line cut short)."""
        if self._f is not None:
            f, self._f = self._f, None
            with contextlib.suppress(OSError):
                f.close()


def read_rows(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """Header and rows (column -> cell text) of a ``runs.csv``; a last line cut short by a
    kill (no newline, or the wrong number of cells) is dropped."""
    text = Path(path).read_text()
    if not text:
        return [], []
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(text))
    header = next(reader, [])
    rows = [dict(zip(header, r)) for r in reader if len(r) == len(header)]
    return header, rows


def write_rows(path: Path, columns: Sequence[str], rows: Iterable[Mapping[str, str]]) -> None:
    """Write a whole ``runs.csv`` atomically (temporary file, then rename)."""
    RunsCsv(path, columns, rows).close()


def to_frame(rows: Sequence[Mapping[str, str]], columns: Sequence[str], dtypes: Mapping[str, str]) -> pd.DataFrame:
    """The typed table: one row per run, ``dtypes`` per column (``string`` when not given)."""
    data = {}
    for c in columns:
        dt = dtypes.get(c, "string")
        data[c] = pd.array([parse_cell(r.get(c, ""), dt) for r in rows], dtype=dt)
    return pd.DataFrame(data, columns=list(columns))


def column_dtypes(varied_values: Mapping[str, Iterable[Any]]) -> dict[str, str]:
    """Dtype of every column: fixed ones, varied ones from their values, metrics."""
    out = {"run_id": "string", "scenario": "string", "controller": "string", "seed": "Int64", "status": "string"}
    out.update({k: value_dtype(v) for k, v in varied_values.items()})
    out.update(metric_dtypes())
    return out

"""The run table: cells round-trip bit for bit, a line cut by a kill is dropped, dtypes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness.campaign.table import (
    RunsCsv,
    column_dtypes,
    format_cell,
    metric_dtypes,
    parse_cell,
    read_rows,
    table_columns,
    to_frame,
    value_dtype,
)
from harness.metrics import compute_metrics  # noqa: F401  (the schema comes from it)


@pytest.mark.parametrize("value, dtype", [(0.1, "float64"), (1 / 3, "float64"), (1e-300, "float64"),
                                          (-0.0, "float64"), (float("nan"), "float64"), (7, "Int64"),
                                          (True, "boolean"), (False, "boolean"), ("a,b \"q\"", "string")])
def test_cells_round_trip(value, dtype) -> None:
    back = parse_cell(format_cell(value), dtype)
    if isinstance(value, float) and np.isnan(value):
        assert np.isnan(back)
    else:
        assert back == value and type(back) is type(value)
    assert parse_cell(format_cell(None), dtype) is None


def test_metric_schema_follows_compute_metrics() -> None:
    d = metric_dtypes()
    assert d["xtrack_rms_settled_m"] == "float64" and d["completed"] == "boolean"
    assert d["solve_ms.p50"] == "float64" and d["solve_ms.count"] == "Int64" and d["failure"] == "string"
    assert "scenario" not in d and "controller" not in d
    cols = table_columns(["wind.steady.speed_mps"])
    assert cols[:6] == ["run_id", "scenario", "controller", "seed", "status", "wind.steady.speed_mps"]


def test_value_dtype() -> None:
    assert value_dtype([1, 2, None]) == "Int64"
    assert value_dtype([1, 2.5]) == "float64"
    assert value_dtype([True, None]) == "boolean"
    assert value_dtype(["dryden", 1]) == "string"


def test_streamed_rows_survive_a_cut_last_line(tmp_path: Path) -> None:
    path = tmp_path / "runs.csv"
    f = RunsCsv(path, ["run_id", "status", "x"])
    f.append({"run_id": "r1", "status": "completed", "x": "0.1"})
    f.append({"run_id": "r2", "status": "failed", "x": ""})
    f.close()
    with path.open("a") as g:
        g.write("r3,compl")  # a kill in the middle of a line
    header, rows = read_rows(path)
    assert header == ["run_id", "status", "x"]
    assert [r["run_id"] for r in rows] == ["r1", "r2"]
    # reopening keeps the given rows only
    RunsCsv(path, header, rows).close()
    assert path.read_text() == "run_id,status,x\nr1,completed,0.1\nr2,failed,\n"


def test_frame_dtypes(tmp_path: Path) -> None:
    cols = table_columns(["k"])
    dtypes = column_dtypes({"k": [0.5, 1.0]})
    rows = [{"run_id": "r", "scenario": "s", "controller": "l1", "seed": "3", "status": "completed", "k": "0.5",
             "completed": "True", "xtrack_rms_m": "0.25", "solve_ms.count": "12", "failure": ""}]
    df = to_frame(rows, cols, dtypes)
    assert df["seed"].dtype == "Int64" and df["k"].dtype == "float64" and df["completed"].dtype == "boolean"
    assert df.loc[0, "xtrack_rms_m"] == 0.25 and df["failure"].isna().all()
    df.to_parquet(tmp_path / "t.parquet")

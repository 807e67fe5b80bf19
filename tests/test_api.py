"""The Python API (harness.simulate / compare / sweep, docs/api.md): the same runs, files and
messages as the command line."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

import harness
from harness import SCENARIO_ROOT
from harness.cli import main
from harness.errors import BadInput
from harness.scenario import ScenarioError

#: The column of timeseries.csv that is a wall-clock measurement (differs between any two runs).
TIMING_COLUMNS = ["solve_ms"]
DOCS_API = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def _cli_error(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    prefix = f"harness {argv[0]}: error: "
    assert err.startswith(prefix), err
    return err[len(prefix):]


def test_simulate_matches_harness_run_row_for_row(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["run", "loiter_strong_wind", "--controller", "l1", "--no-rrd", "--out", str(out)]) == 0
    capsys.readouterr()
    result = harness.simulate("loiter_strong_wind", controller="l1")
    ts = result.timeseries
    csv = pd.read_csv(out / "timeseries.csv")
    assert list(ts.columns) == list(csv.columns)
    assert (ts.dtypes == "float64").all()
    same = [c for c in csv.columns if c not in TIMING_COLUMNS]
    pd.testing.assert_frame_equal(ts[same], csv[same], check_exact=True)
    assert ts["solve_ms"].notna().all() and len(ts) == len(csv)
    # the result's own directory: the CSV read back is the frame, every value exactly
    own = result.write(tmp_path / "api", rrd=False)
    assert sorted(p.name for p in own.iterdir()) == ["metrics.json", "scenario.yaml", "summary.png", "timeseries.csv"]
    pd.testing.assert_frame_equal(pd.read_csv(own / "timeseries.csv"), ts, check_exact=True)
    assert json.loads((own / "metrics.json").read_text()) == json.loads(json.dumps(result.metrics))
    assert (own / "scenario.yaml").read_text() == (out / "scenario.yaml").read_text()
    assert result.metrics["controller"] == "l1" and result.completed
    assert result.scenario.guidance.controller == "l1"


def test_overrides_mapping_seed_and_scenario_mapping():
    r = harness.simulate("line_crosswind", "l1", seed=3,
                         overrides={"wind.steady.speed_mps": 5, "duration_s": 4.0})
    assert r.scenario.wind.steady.speed_mps == 5 and r.scenario.seed == 3 and r.scenario.duration_s == 4.0
    assert r.timeseries["t_s"].iloc[-1] == pytest.approx(4.0, abs=0.06)
    doc = yaml.safe_load((SCENARIO_ROOT / "examples" / "line_crosswind.yaml").read_text())
    m = harness.simulate(doc, "l1", seed=3, overrides=["wind.steady.speed_mps=5", "duration_s=4.0"])
    assert m.scenario.resolved_dict() == r.scenario.resolved_dict()
    cols = [c for c in r.timeseries.columns if c not in TIMING_COLUMNS]
    pd.testing.assert_frame_equal(m.timeseries[cols], r.timeseries[cols], check_exact=True)


def test_bad_input_raises_with_the_cli_message(capsys, tmp_path):
    with pytest.raises(ScenarioError) as e:
        harness.simulate("line_crosswind", "l1", overrides={"wind.steady.speed_mps": -5})
    cli = _cli_error(capsys, ["run", "line_crosswind", "--controller", "l1", "--set", "wind.steady.speed_mps=-5",
                              "--out", str(tmp_path / "x")])
    assert str(e.value) == cli
    with pytest.raises(BadInput) as e:  # names no registered law: refused before the scenario, as --controller
        harness.simulate("loiter_strong_wind", "nope")
    assert str(e.value) == _cli_error(capsys, ["run", "loiter_strong_wind", "--controller", "nope"])
    with pytest.raises(ScenarioError) as e:
        harness.simulate("no_such_scenario")
    assert str(e.value) == _cli_error(capsys, ["run", "no_such_scenario"])
    with pytest.raises(ScenarioError, match="<scenario mapping>: name"):
        harness.simulate({"name": "Bad Name"})
    with pytest.raises(BadInput):
        harness.simulate(42)
    assert issubclass(harness.ScenarioError, ValueError) and harness.BadInput is BadInput


def test_compare_reuses_the_comparison(tmp_path):
    cmp = harness.compare("loiter_strong_wind", ["l1", "npfg"], overrides={"duration_s": 6})
    assert list(cmp.results) == ["l1", "npfg"]
    assert list(cmp.table.columns) == ["label", "l1", "npfg"]
    assert cmp.table.loc["xtrack_rms_m", "l1"] == cmp.results["l1"].metrics["xtrack_rms_m"]
    assert set(cmp.best) <= set(cmp.table.index)
    out = cmp.write(tmp_path / "cmp", rrd=False)
    doc = json.loads((out / "compare.json").read_text())
    assert doc["controllers"] == ["l1", "npfg"] and (out / "l1" / "timeseries.csv").is_file()
    with pytest.raises(BadInput, match="twice"):
        harness.compare("loiter_strong_wind", ["l1", "l1"])
    with pytest.raises(BadInput, match="empty"):
        harness.compare("loiter_strong_wind", [])


def test_sweep_returns_the_run_table(tmp_path):
    campaign = tmp_path / "tiny.yaml"
    campaign.write_text("name: tiny\nscenarios: [paper/loiter_strong_wind]\ncontrollers: [l1, npfg]\n"
                        "set: {duration_s: 4}\nseeds: [1]\n")
    done = harness.sweep(campaign, tmp_path / "out", jobs=1)
    assert isinstance(done.runs, pd.DataFrame) and len(done.runs) == 2
    assert set(done.runs["controller"]) == {"l1", "npfg"}
    assert done.summary["runs"] == 2 and (done.out / "runs.parquet").is_file()


def test_import_harness_stays_cheap():
    code = ("import sys, harness; heavy = [m for m in ('pandas', 'pydantic', 'numpy', 'jsbsim', 'harness.api') "
            "if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_docs_api_examples_run(tmp_path, monkeypatch, capsys):
    blocks = _python_blocks(DOCS_API.read_text())
    assert len(blocks) >= 3
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    for block in blocks:  # one namespace, in order, as a reader would type them
        exec(compile(block, str(DOCS_API), "exec"), scope)  # noqa: S102 - the repository's own docs
    capsys.readouterr()

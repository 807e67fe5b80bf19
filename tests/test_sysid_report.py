"""Roll identification outputs: roll_model.yaml (reloads), sysid.md, sysid.png, sysid.rrd."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import numpy as np
import pytest
import yaml

# pytest puts tests/ on sys.path (rootdir-relative "prepend" import mode)
from test_sysid_arx import PAPER, make_flyer, rate_limited, second_order

from harness.scenario import RollModel
from harness.sysid import SysidSettings, identify, write_report
from harness.sysid.report import markdown_report, trace_entity

SMALL = SysidSettings(seed=3, amplitudes_deg=(10.0, 30.0), unit_durations_s=(0.4, 0.8),
                      na_values=(1, 2, 3), nb_values=(1, 2), nk_values=(0, 1))


@pytest.fixture(scope="module")
def result():
    return identify(make_flyer(second_order(), 50.0, 0.02), SMALL)


@pytest.fixture(scope="module")
def out_dir(result, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sysid") / "report"
    paths = write_report(result, out)
    assert set(paths) == {"roll_model", "markdown", "plot", "rrd"}
    return out


def test_all_files_written(out_dir: Path) -> None:
    for name in ("roll_model.yaml", "sysid.md", "sysid.png", "sysid.rrd"):
        assert (out_dir / name).stat().st_size > 0, name


def test_roll_model_yaml_loads_back(result, out_dir: Path) -> None:
    doc = yaml.safe_load((out_dir / "roll_model.yaml").read_text())
    rm = result.roll_model
    assert (doc["b0"], doc["a1"], doc["a0"]) == (rm.b0, rm.a1, rm.a0)
    model = RollModel(b0=doc["b0"], a1=doc["a1"], a0=doc["a0"])  # what the scenario loader builds
    assert model.omega_n_rps == pytest.approx(doc["omega_n_rps"])
    assert model.zeta == pytest.approx(doc["zeta"])
    assert model.dc_gain == pytest.approx(doc["dc_gain"])
    assert doc["b0"] == pytest.approx(PAPER["b0"], rel=0.03)
    assert doc["sample_time_s"] == pytest.approx(result.arx_sample_time_s)
    assert doc["fit_percent"] == pytest.approx(rm.fit_val_percent)
    assert len(doc["orders_tried"]) == 3 * 2 * 2
    assert {"na", "nb", "nk", "n_params", "fit_est", "fit_val"} <= set(doc["orders_tried"][0])
    assert (doc["arx"]["na"], doc["arx"]["nb"], doc["arx"]["nk"]) == (result.chosen.na, result.chosen.nb,
                                                                     result.chosen.nk)
    exp = doc["experiment"]
    assert exp["amplitudes_deg"] == [10.0, 30.0] and exp["aircraft"] == "techpod"
    assert len(exp["manoeuvres"]) == len(result.experiments)
    stamp = dt.datetime.fromisoformat(doc["identified_utc"])
    assert stamp.utcoffset() == dt.timedelta(0)
    assert doc["warnings"] == [] and doc["poor_fit"] is False


def test_markdown_has_model_table_and_method(result, out_dir: Path) -> None:
    md = (out_dir / "sysid.md").read_text()
    assert f"{result.roll_model.b0:.4g}" in md
    ch = result.chosen
    assert f"| {ch.na} | {ch.nb} | {ch.nk} | {ch.n_params} |" in md
    chosen_line = next(line for line in md.splitlines() if line.endswith("| chosen |"))
    assert chosen_line.startswith(f"| {ch.na} | {ch.nb} | {ch.nk} |")
    assert md.count("\n| ") >= len(result.table) + len(result.validation_traces)
    assert "## Warnings" in md and "none" in md
    assert "instrumental variables" in md and "output-error" in md
    for tr in result.validation_traces:
        assert f"| {tr.name} |" in md


def test_plot_is_a_png_with_one_panel_per_held_out_manoeuvre(result, out_dir: Path) -> None:
    import matplotlib.image

    data = (out_dir / "sysid.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    img = matplotlib.image.imread(out_dir / "sysid.png")
    rows = int(np.ceil(len(result.validation_traces) / 2))
    assert img.shape[0] >= rows * 200 and img.shape[1] >= 1000


def test_rrd_has_every_series_on_sim_time(result, out_dir: Path) -> None:
    from rerun.chunk import RrdReader

    chunks = RrdReader(out_dir / "sysid.rrd").stream().to_chunks()
    rows: dict[str, int] = {}
    for c in chunks:
        batch = c.to_record_batch()
        if "sim_time" in batch.schema.names:
            rows[c.entity_path.lstrip("/")] = rows.get(c.entity_path.lstrip("/"), 0) + c.num_rows
    for tr in result.traces:
        base = trace_entity(tr)
        assert rows[f"{base}/bank_rad"] == len(tr.t_s)
        assert rows[f"{base}/bank_ref_rad"] == len(tr.t_s)
        assert rows[f"{base}/bank_model_rad"] == len(tr.t_s)
        assert rows[f"{base}/bank_arx_rad"] == len(tr.t_arx_s)


def test_report_without_rrd_and_with_warnings(tmp_path: Path) -> None:
    res = identify(make_flyer(rate_limited(0.2), 50.0, 0.02), SMALL)
    paths = write_report(res, tmp_path / "nested" / "out", rrd=False)
    assert "rrd" not in paths and not (tmp_path / "nested" / "out" / "sysid.rrd").exists()
    doc = yaml.safe_load(paths["roll_model"].read_text())
    assert doc["poor_fit"] is True and doc["warnings"] == res.warnings and res.warnings
    md = markdown_report(res)
    assert all(f"- {w}" in md for w in res.warnings)

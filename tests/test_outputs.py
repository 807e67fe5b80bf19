"""Run directory (``docs/run-directory.md``): files, CSV round trip, metrics recomputed from the CSV,
the contract checker, refusing an existing directory."""

from __future__ import annotations

import json
import math
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest
import yaml

from harness.metrics import compute_metrics
from harness.outputs import (
    RUN_ARTIFACTS,
    OutputExistsError,
    default_out_dir,
    prepare_out_dir,
    read_timeseries_csv,
    write_run_dir,
)
from harness.runlog import COLUMNS, RunResult
from harness.scenario import Scenario, load_scenario, validate_scenario

from support import check_run_dir
from test_metrics import circle_run


def circle_scenario() -> Scenario:
    return validate_scenario({"name": "circle_offset", "duration_s": 40, "plant": "kinematic",
                              "mission": {"type": "circle", "center_m": [0, 0], "radius_m": 60, "direction": "cw"}})


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, RunResult, dict]:
    out = tmp_path_factory.mktemp("run") / "circle"
    res = circle_run()
    metrics = write_run_dir(res, circle_scenario(), prepare_out_dir(out))
    return out, res, metrics


def test_run_dir_has_every_file(run_dir: tuple[Path, RunResult, dict]) -> None:
    out, _, _ = run_dir
    for name in RUN_ARTIFACTS:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_contract_check_accepts_the_run_dir(run_dir: tuple[Path, RunResult, dict]) -> None:
    out, _, _ = run_dir
    assert check_run_dir(out) == []


def test_csv_header_and_values_round_trip_exactly(run_dir: tuple[Path, RunResult, dict]) -> None:
    out, res, _ = run_dir
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header == ",".join(COLUMNS)
    back = read_timeseries_csv(out / "timeseries.csv")
    assert list(back) == list(COLUMNS)
    for name in COLUMNS:
        np.testing.assert_array_equal(back[name], res.columns[name], err_msg=name)


def test_csv_text_is_what_the_csv_module_writes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Column-wise text (each distinct value of a repetitive column converted once) is byte
    for byte the text of ``csv.writer`` over the same rows: -0.0, nan, inf, tiny and huge
    values, integers as floats, in short and repetitive columns and across blocks."""
    import csv
    import io

    from harness import outputs

    rng = np.random.default_rng(7)
    n = 70
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1e-5, 1e16, 1e15, 5e-324, 1.0, -3.0, 0.1])
    res = circle_run(duration_s=n / 20.0)
    cols = dict(res.columns)
    for j, name in enumerate(COLUMNS):
        if j % 3 == 0:
            cols[name] = rng.choice(special, n)  # few distinct values
        elif j % 3 == 1:
            cols[name] = rng.normal(size=n) * 10.0 ** rng.integers(-8, 18, n)  # all distinct
        else:
            cols[name] = np.where(rng.random(n) < 0.5, -0.0, 0.0)  # signed zeros only
    res.columns = cols
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    w.writerows(np.column_stack([cols[k] for k in COLUMNS]).tolist())
    for block in (outputs.CSV_BLOCK_ROWS, 40):  # one block; blocks of 40 and 30 rows
        monkeypatch.setattr(outputs, "CSV_BLOCK_ROWS", block)
        outputs.write_timeseries_csv(res, tmp_path / "t.csv")
        assert (tmp_path / "t.csv").read_text() == buf.getvalue(), block


def test_metrics_recomputed_from_csv_agree(run_dir: tuple[Path, RunResult, dict]) -> None:
    out, res, _ = run_dir
    stored = json.loads((out / "metrics.json").read_text())
    back = read_timeseries_csv(out / "timeseries.csv")
    again = compute_metrics(RunResult(
        scenario_name=stored["scenario"], controller=stored["controller"], plant=stored["plant"], columns=back,
        horizons_t_s=list(res.horizons_t_s), completed=stored["completed"], failure=stored["failure"],
        wall_time_s=stored["wall_time_s"], solver_failures=stored["solver_failures"],
        segments_completed=stored["segments_completed"], settle_s=stored["settle_s"],
        setpoints=res.setpoints, bank_limit_rad=math.radians(stored["bank_limit_deg"])))
    assert set(again) == set(stored)
    for k, v in stored.items():
        if isinstance(v, float):
            assert again[k] == pytest.approx(v, rel=1e-9, abs=1e-6), k
        elif isinstance(v, dict):
            for kk, vv in v.items():
                if isinstance(vv, float):
                    assert again[k][kk] == pytest.approx(vv, rel=1e-9, abs=1e-6), f"{k}.{kk}"
                else:  # counts, and guidance_gains' nulls and source (not from the CSV: equal by construction)
                    assert again[k][kk] == vv, f"{k}.{kk}"
        else:
            assert again[k] == v, k


def test_metrics_json_is_the_returned_dict_and_strict(run_dir: tuple[Path, RunResult, dict]) -> None:
    out, _, metrics = run_dir
    text = (out / "metrics.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == metrics


def test_resolved_scenario_reloads_to_the_same_scenario(run_dir: tuple[Path, RunResult, dict]) -> None:
    out, _, _ = run_dir
    doc = yaml.safe_load((out / "scenario.yaml").read_text())
    for key in ("name", "duration_s", "plant", "initial", "setpoints", "wind", "guidance", "roll_model"):
        assert key in doc
    again = load_scenario(out / "scenario.yaml")
    assert again.resolved_dict() == circle_scenario().resolved_dict()


def test_existing_non_empty_dir_is_refused_unless_forced(tmp_path: Path) -> None:
    out = tmp_path / "run"
    prepare_out_dir(out)  # a new directory is created
    assert out.is_dir()
    prepare_out_dir(out)  # an empty existing one is fine
    (out / "metrics.json").write_text("{}")
    (out / "notes.txt").write_text("mine")
    with pytest.raises(OutputExistsError, match="--force"):
        prepare_out_dir(out)
    assert (out / "metrics.json").read_text() == "{}"
    prepare_out_dir(out, force=True)
    assert not (out / "metrics.json").exists(), "stale artifacts of a previous run are removed"
    assert (out / "notes.txt").read_text() == "mine", "other files are left alone"


def test_a_file_in_the_way_is_refused(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(NotADirectoryError):
        prepare_out_dir(tmp_path / "f", force=True)


def test_default_out_dir_name() -> None:
    when = datetime(2025, 3, 4, 5, 6, 7, tzinfo=UTC)
    expected = Path("runs/loiter_strong_wind-nmpc-20250304T050607Z")
    assert default_out_dir("loiter_strong_wind", "nmpc", now=when) == expected


def test_no_rrd_and_failed_run_still_pass_the_checker(tmp_path: Path) -> None:
    res = circle_run(duration_s=6.0, controller="l1", horizons=False)
    res.completed, res.failure = False, "plant diverged"
    metrics = write_run_dir(res, circle_scenario(), tmp_path / "failed", rrd=False)
    assert not (tmp_path / "failed" / "run.rrd").exists()
    assert metrics["completed"] is False and "xtrack_rms_settled_m" in metrics["no_data"]
    assert check_run_dir(tmp_path / "failed", want_rrd=False) == []


def test_a_writer_failing_late_leaves_the_directory_marked_incomplete(tmp_path, monkeypatch):
    """Data written before the failure stays readable; the marker says the set is not whole."""
    import harness.outputs as outputs
    from harness.outputs import INCOMPLETE_MARKER, run_dir_complete

    def broken_plot(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(outputs, "summary_pixels", broken_plot)
    out = prepare_out_dir(tmp_path / "run", marker=True)
    assert (out / INCOMPLETE_MARKER).is_file() and not run_dir_complete(out)
    with pytest.raises(OSError, match="No space left"):
        write_run_dir(circle_run(), circle_scenario(), out, rrd=False)
    assert (out / INCOMPLETE_MARKER).is_file() and not run_dir_complete(out)
    assert sorted(p.name for p in out.iterdir()) == [INCOMPLETE_MARKER, "metrics.json", "scenario.yaml",
                                                     "timeseries.csv"]
    assert len(read_timeseries_csv(out / "timeseries.csv")["t_s"]) > 0


def test_png_failure_beside_the_recording_keeps_the_recording_and_the_marker(tmp_path, monkeypatch):
    """The PNG is drawn in a worker thread beside the rrd: its failure is raised after the
    recording has been written, and the directory stays marked incomplete."""
    import harness.outputs as outputs
    from harness.outputs import INCOMPLETE_MARKER, run_dir_complete

    def broken_plot(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(outputs, "write_pixels", broken_plot)  # in the worker thread
    out = prepare_out_dir(tmp_path / "run", marker=True)
    with pytest.raises(OSError, match="No space left"):
        write_run_dir(circle_run(), circle_scenario(), out)
    assert (out / INCOMPLETE_MARKER).is_file() and not run_dir_complete(out)
    assert (out / "run.rrd").stat().st_size > 0 and not (out / "summary.png").exists()


def test_forced_rerun_clears_marker_and_temporary_files(tmp_path):
    from harness.outputs import INCOMPLETE_MARKER, run_dir_complete

    out = prepare_out_dir(tmp_path / "run", marker=True)
    (out / ".timeseries.partial-999.csv").write_text("half")
    prepare_out_dir(out, force=True, marker=True)
    assert sorted(p.name for p in out.iterdir()) == [INCOMPLETE_MARKER]
    write_run_dir(circle_run(), circle_scenario(), out, rrd=False)
    assert run_dir_complete(out)


# --------------------------------------------------------------------------- full disk
_FULL_DISK_SCN = """name: full
duration_s: 30
plant: kinematic
knowledge: truth
mission: {type: circle, radius_m: 80}
guidance: {controller: l1}
"""


def _harness_run(scn: Path, out: Path, *extra: str):
    import subprocess
    import sys

    root = Path(__file__).resolve().parent.parent
    return subprocess.run([sys.executable, "-m", "harness", "run", str(scn), "--out", str(out), "--no-progress",
                           *extra], capture_output=True, text=True, cwd=root, timeout=300)


@pytest.mark.parametrize("fails", ["timeseries.csv", "run.rrd"])
def test_a_full_disk_is_one_line_naming_the_file_and_what_was_kept(tmp_path: Path, fails: str) -> None:
    """issue 22: a full disk while the run directory was written ended in an OSError traceback
    after the whole flight, the marker saying the run "is still going, or it was killed"."""
    from support import fill_to, small_tmpfs

    scn = tmp_path / "full.yaml"
    scn.write_text(_FULL_DISK_SCN)
    ref = tmp_path / "ref"
    assert _harness_run(scn, ref).returncode == 0
    sizes = {p.name: p.stat().st_size for p in ref.iterdir()}
    page = 4096
    room = {"timeseries.csv": sizes["scenario.yaml"] + 2 * page,  # the marker and scenario.yaml fit
            "run.rrd": sum(-(-v // page) * page for k, v in sizes.items() if k != "run.rrd") + 4 * page}[fails]
    assert sizes["run.rrd"] > 8 * page and sizes["timeseries.csv"] > 8 * page
    with small_tmpfs(tmp_path / "disk", 8192) as disk:
        fill_to(disk, room)
        out = disk / "run"
        r = _harness_run(scn, out)
        assert r.returncode == 1, r.stderr
        assert "Traceback" not in r.stderr
        (line,) = [x for x in r.stderr.splitlines() if x.startswith("harness run:")]
        assert f"could not write {out / fails}: No space left on device" in line
        kept = [k for k in ("scenario.yaml", "timeseries.csv", "metrics.json", "summary.png") if (out / k).is_file()]
        assert kept and f"kept: {', '.join(kept)}" in line
        assert not (out / fails).exists() and not [p for p in out.iterdir() if ".partial-" in p.name]
        marker = (out / "INCOMPLETE").read_text()
        assert f"the run flew to its end, but {fails} could not be written (No space left on device)" in marker
        assert "still going" not in marker

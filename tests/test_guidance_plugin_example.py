"""The example plug-in examples/guidance-plugin (``pure_pursuit``), installed as a package:
it flies in ``harness run``, ``compare``, ``sweep`` and ``tune`` and its keys are in
``harness schema``, with no file of this repository naming it.

Skipped when the package is not installed (``pip install ./examples/guidance-plugin``),
except under ``CI=1`` (.ci/run installs it): there a missing plug-in fails.
"""

from __future__ import annotations

import json
import os
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import pytest

from controllers.registry import PLUGINS_ENV
from harness.cli import main

DIST = "fw-pure-pursuit"
ROOT = Path(__file__).resolve().parent.parent


def _installed() -> bool:
    try:
        distribution(DIST)
    except PackageNotFoundError:
        return False
    return True


INSTALLED = _installed()
if os.environ.get(PLUGINS_ENV) == "0":
    pytest.skip(f"{PLUGINS_ENV}=0: no plug-in is loaded", allow_module_level=True)
if not INSTALLED and os.environ.get("CI") != "1":
    pytest.skip(f"the example plug-in {DIST} is not installed (pip install ./examples/guidance-plugin; "
                "CI installs it and sets CI=1, which turns this skip into a failure)", allow_module_level=True)


def test_the_example_plugin_is_installed():
    assert INSTALLED, f"CI=1 but {DIST} is not installed: .ci/run installs ./examples/guidance-plugin"
    from controllers.registry import laws

    assert "pure_pursuit" in laws() and DIST in laws()["pure_pursuit"].origin


def test_no_file_of_the_harness_names_it():
    for base in ("harness", "controllers", "scenarios", "aircraft"):
        for path in (ROOT / base).rglob("*"):
            if path.is_file() and path.suffix in (".py", ".yaml", ".c"):
                assert "pure_pursuit" not in path.read_text(errors="replace"), path


def test_run_compare_and_schema(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["run", "line_crosswind", "--controller", "pure_pursuit", "--duration", "20", "--no-rrd",
                 "--out", str(run)]) == 0
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["controller"] == "pure_pursuit" and metrics["completed"]
    assert metrics["guidance_gains"]["lookahead_m"] == 40.0
    cmp = tmp_path / "cmp"
    assert main(["compare", "line_crosswind", "--controllers", "l1,npfg,pure_pursuit", "--duration", "10",
                 "--no-rrd", "--out", str(cmp)]) == 0
    assert json.loads((cmp / "compare.json").read_text())["controllers"] == ["l1", "npfg", "pure_pursuit"]
    capsys.readouterr()
    assert main(["schema", "--markdown"]) == 0
    md = capsys.readouterr().out
    for key in ("lookahead_m", "lookahead_s", "gain"):
        assert f"`guidance.pure_pursuit.{key}`" in md


def test_sweep_and_tune(tmp_path, capsys):
    campaign = tmp_path / "pp.yaml"
    campaign.write_text("name: pp\nscenarios: [examples/line_crosswind]\ncontrollers: [l1, pure_pursuit]\n"
                        "set: {duration_s: 10}\nseeds: [1]\n")
    assert main(["sweep", str(campaign), "--jobs", "1", "--no-progress", "--out", str(tmp_path / "sweep")]) == 0
    tune = tmp_path / "tune.yaml"
    tune.write_text("name: tune_pp\nscenarios: [tuning/tune_line_wind]\ncontrollers: [pure_pursuit]\n"
                    "set: {duration_s: 30}\nseeds: [1]\nkeep: metrics\n"
                    "grid: {guidance.pure_pursuit.lookahead_m: [30, 40], guidance.pure_pursuit.gain: [1.0, 1.2]}\n")
    assert main(["tune", "pure_pursuit", "--campaign", str(tune), "--jobs", "1", "--no-progress",
                 "--out", str(tmp_path / "tuned")]) == 0
    doc = json.loads((tmp_path / "tuned" / "tuning.json").read_text())
    assert doc["controller"] == "pure_pursuit" and set(doc["chosen"]) >= {"lookahead_m", "gain"}
    capsys.readouterr()

"""The documentation in ``docs/`` against the code: columns, metrics, paths, citations.

The project explains itself from its own files: these tests fail when the documented CSV
columns or ``metrics.json`` keys drift from what the code writes, when a doc names a file
that does not exist, or when anything cites a document outside the repository.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from harness.metrics import compute_metrics
from harness.runlog import COLUMNS

from support import DOCS, check_run_dir, documented_columns, documented_metrics, flatten
from test_metrics import circle_run

ROOT = Path(__file__).resolve().parent.parent


def test_csv_columns_are_the_documented_ones_in_order():
    assert list(COLUMNS) == documented_columns()


def test_the_code_writes_the_documented_columns_in_their_documented_order():
    documented = documented_columns()
    assert len(documented) >= 20 and documented[0] == "t_s"
    assert list(COLUMNS) == documented[: len(COLUMNS)]


@pytest.mark.parametrize("controller", ["nmpc", "l1"])
def test_metrics_keys_are_exactly_the_documented_ones(controller):
    metrics = flatten(compute_metrics(circle_run(controller=controller)))
    documented = documented_metrics()
    assert sorted(metrics) == sorted(documented), "docs/metrics.md and harness/metrics.py disagree"
    for key, value in metrics.items():
        types = documented[key]
        assert isinstance(value, types) and (bool in types or not isinstance(value, bool)), key


def test_contract_check_finds_a_broken_run_dir(tmp_path):
    """The contract check of the other tests is not vacuous: it names what is wrong."""
    (tmp_path / "timeseries.csv").write_text("t_s,north_m\n0,1\n0,2\n")
    (tmp_path / "metrics.json").write_text('{"scenario": "x", "completed": 1, "wall_time_s": NaN}')
    problems = check_run_dir(tmp_path)
    assert "missing scenario.yaml" in problems and "missing run.rrd" in problems
    assert any(p.startswith("timeseries.csv header") for p in problems)
    assert "timeseries.csv line 3: t_s not increasing" in problems
    assert any(p.startswith("metrics.json is not strict JSON") for p in problems)
    (tmp_path / "metrics.json").write_text('{"scenario": "x", "completed": 1}')
    problems = check_run_dir(tmp_path)
    assert "metrics.json completed has type int" in problems and "metrics.json lacks plant" in problems


USER_FACING = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
SOURCES = [p for folder in ("harness", "controllers", "tests", "benchmarks", "aircraft", "scenarios", "docs")
           for p in sorted((ROOT / folder).rglob("*")) if p.suffix in (".py", ".md", ".yaml", ".xml")]
#: Names of the internal documents the project must never send a reader to (built so that
#: this file does not match itself).
OUTSIDE = re.compile(r"\b(SP" r"EC|REFE" r"RENCE)\b|\.\./sha" r"red")


@pytest.mark.parametrize("path", [ROOT / "README.md", *SOURCES], ids=lambda p: str(p.relative_to(ROOT)))
def test_nothing_cites_a_document_outside_the_repository(path):
    hits = [f"{i}: {line.strip()}" for i, line in enumerate(path.read_text().splitlines(), 1)
            if OUTSIDE.search(line)]
    assert not hits


@pytest.mark.parametrize("path", USER_FACING, ids=lambda p: str(p.relative_to(ROOT)))
def test_links_and_named_repository_files_exist(path):
    text = path.read_text()
    links = [t for t in re.findall(r"\]\(([^)#\s]+)", text) if "://" not in t]
    missing = [t for t in links if not (path.parent / t).exists()]
    named = re.findall(r"`((?:harness|controllers|tests|benchmarks|aircraft|scenarios|docs)/[\w./-]+)`", text)
    missing += [t for t in named if "<" not in t and not (ROOT / t.rstrip("/")).exists()]
    assert not missing

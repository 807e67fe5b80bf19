"""Shared test helpers (imported by the test modules; pytest's default import mode puts
``tests/`` on the path): the run-directory contract of ``docs/run-directory.md`` and
``docs/metrics.md``, read from those files so that the tests hold the code to its docs."""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import re
from pathlib import Path

import numpy as np
import yaml

from harness.runlog import COLUMNS

DOCS: Path = Path(__file__).resolve().parent.parent / "docs"
RUN_DIRECTORY_DOC: Path = DOCS / "run-directory.md"
METRICS_DOC: Path = DOCS / "metrics.md"

_JSON_TYPES = {"string": (str,), "boolean": (bool,), "number": (int, float), "integer": (int,),
               "object": (dict,), "null": (type(None),), "list of strings": (list,), "list of numbers": (list,)}


def _section(text: str, heading: str) -> str:
    """The body of the ``## heading`` section of a Markdown text."""
    m = re.search(rf"^## {re.escape(heading)}\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    assert m, f"no section '## {heading}'"
    return m.group(1)


def documented_columns() -> list[str]:
    """The ``timeseries.csv`` columns of ``docs/run-directory.md``, in their documented order."""
    body = _section(RUN_DIRECTORY_DOC.read_text(), "`timeseries.csv`")
    rows = re.findall(r"^\| (\d+) \| `(\w+)` \|", body, flags=re.M)
    assert [int(n) for n, _ in rows] == list(range(1, len(rows) + 1)), "column numbers out of order"
    return [name for _, name in rows]


def documented_metrics() -> dict[str, tuple[type, ...]]:
    """``metrics.json`` key (nested ones dotted) -> allowed JSON types, from ``docs/metrics.md``."""
    body = _section(METRICS_DOC.read_text(), "Keys")
    out: dict[str, tuple[type, ...]] = {}
    for key, typ in re.findall(r"^\| `([\w.]+)` \| ([^|]+?) \|", body, flags=re.M):
        out[key] = tuple(t for part in typ.split(" or ") for t in _JSON_TYPES[part.strip()])
    return out


def flatten(doc: dict, prefix: str = "") -> dict:
    """Nested mapping -> ``{"a": {...}, "a.b": v, ...}`` (the object itself stays listed)."""
    out = {}
    for k, v in doc.items():
        key = f"{prefix}{k}"
        out[key] = v
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
    return out


def check_run_dir(run_dir: str | Path, want_rrd: bool = True) -> list[str]:
    """Problems of a run directory against the documented contract (empty when it holds).

    Files present; ``timeseries.csv`` header equal to the code's :data:`COLUMNS` (which
    ``tests/test_docs.py`` holds to the documented list), numeric rows of that width with
    ``t_s`` strictly increasing; ``metrics.json`` strict JSON with every documented key of
    its documented type; ``scenario.yaml`` a safe-loading mapping with the resolved keys.
    """
    run_dir = Path(run_dir)
    problems = []
    for name in ("scenario.yaml", "timeseries.csv", "metrics.json", "summary.png") + (("run.rrd",) if want_rrd else ()):
        if not (run_dir / name).is_file():
            problems.append(f"missing {name}")
    ts = run_dir / "timeseries.csv"
    if ts.is_file():
        with ts.open(newline="") as f:
            reader = csv.reader(f)
            header = next(reader, [])
            if header != list(COLUMNS):
                problems.append(f"timeseries.csv header {header} != {list(COLUMNS)}")
            last_t, rows = -math.inf, 0
            for i, row in enumerate(reader, start=2):
                rows += 1
                try:
                    vals = [float(v) for v in row]
                except ValueError:
                    problems.append(f"timeseries.csv line {i}: non-numeric value")
                    break
                if len(vals) != len(header):
                    problems.append(f"timeseries.csv line {i}: {len(vals)} fields")
                    break
                if not vals[0] > last_t:
                    problems.append(f"timeseries.csv line {i}: t_s not increasing")
                    break
                last_t = vals[0]
            if rows == 0:
                problems.append("timeseries.csv has no rows")
    mj = run_dir / "metrics.json"
    if mj.is_file():
        try:
            metrics = flatten(json.loads(mj.read_text(), parse_constant=_refuse_constant))
        except ValueError as e:
            problems.append(f"metrics.json is not strict JSON: {e}")
            metrics = {}
        for key, types in documented_metrics().items():
            if key not in metrics:
                problems.append(f"metrics.json lacks {key}")
            elif not isinstance(metrics[key], types) or (bool not in types and isinstance(metrics[key], bool)):
                problems.append(f"metrics.json {key} has type {type(metrics[key]).__name__}")
    sy = run_dir / "scenario.yaml"
    if sy.is_file():
        doc = yaml.safe_load(sy.read_text())
        for key in ("name", "duration_s", "plant", "initial", "setpoints", "wind", "guidance"):
            if key not in (doc or {}):
                problems.append(f"scenario.yaml (resolved) lacks {key}")
    return problems


def _refuse_constant(name: str):
    raise ValueError(f"non-standard JSON constant {name}")


#: A 24-run campaign of short JSBSim runs: 2 missions x 2 controllers x 3 winds x 2 seeds
#: (light turbulence, so the seed matters), used by the campaign tests.
CAMPAIGN_24 = """name: t24
description: test campaign, 24 short runs
scenarios: [examples/line_crosswind, examples/circle_calm]
controllers: [l1, nmpc]
set: {duration_s: 8, metrics.settle_s: 4, wind.turbulence: {model: dryden, severity: light}}
grid:
  wind.steady: [{speed_mps: 0, from_deg: 0}, {speed_mps: 4, from_deg: 90}, {speed_mps: 6, from_deg: 200}]
seeds: [1, 2]
"""


@contextlib.contextmanager
def local_dask_cluster(n_workers: int = 2):
    """A real Dask ``LocalCluster`` of worker processes on 127.0.0.1 whose workers import this
    checkout (``PYTHONPATH`` set for them); yields the scheduler address."""
    from distributed import LocalCluster

    root = str(Path(__file__).resolve().parent.parent)
    env_path = os.environ.get("PYTHONPATH", "")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (root, env_path) if p)  # the workers import harness
    try:
        with LocalCluster(n_workers=n_workers, processes=True, threads_per_worker=1, dashboard_address=None,
                          host="127.0.0.1") as cluster:
            yield cluster.scheduler_address
    finally:
        os.environ["PYTHONPATH"] = env_path


def assert_same_run_without_library(monkeypatch, module, scn, controller: str, duration_s: float) -> None:
    """Fly ``scn`` with ``module``'s compiled library, then with its ``_library`` unavailable
    (the Python path), and require every column but the wall-clock ``solve_ms`` equal bit
    for bit."""
    from harness.runner import RunOptions, simulate

    fast = simulate(scn, controller, options=RunOptions(progress=False, duration_s=duration_s))
    monkeypatch.setattr(module, "_library", lambda: None)
    slow = simulate(scn, controller, options=RunOptions(progress=False, duration_s=duration_s))
    assert fast.completed and slow.completed
    for name, col in fast.columns.items():
        if name != "solve_ms":
            assert np.array_equal(col, slow.columns[name], equal_nan=True), name


def without_compiler(monkeypatch, tmp_path: Path) -> None:
    """No C compiler on the PATH, an empty library cache, nothing loaded in this process and
    no missing-compiler warning given yet (so a test sees its own, whatever ran before)."""
    from harness import native_build

    monkeypatch.setenv("CC", "no-such-compiler-fw-harness")
    monkeypatch.setenv(native_build.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(native_build, "_loaded", {})
    monkeypatch.setattr(native_build, "_WARNED_NO_COMPILER", set())


def plugin_tunable_sections() -> dict[str, dict[str, float]]:
    """``guidance.<law>`` sections giving every tunable key of each installed tunable plug-in law
    its default (empty without one): with them a scenario sets every tunable key there is."""
    from harness.guidance_gains import SHIPPED_TUNABLE, TUNABLE, px4_defaults
    from harness.scenario import GuidanceSettings

    return {c: px4_defaults(GuidanceSettings.model_fields[c].annotation, c) for c in TUNABLE
            if c not in SHIPPED_TUNABLE}


@contextlib.contextmanager
def small_tmpfs(path: Path, size_kib: int):
    """A tmpfs of ``size_kib`` KiB mounted at ``path`` (a full disk on demand); the test is
    skipped where it cannot be mounted (not root, no mount permission)."""
    import subprocess

    import pytest

    path.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_kib}k", "tmpfs", str(path)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip() or r.returncode}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], capture_output=True)


def fill_to(path: Path, free_bytes: int) -> Path:
    """Write a ballast file into the file system of ``path`` until about ``free_bytes`` are free."""
    ballast = path / "ballast"
    free = os.statvfs(path).f_bavail * os.statvfs(path).f_frsize
    with ballast.open("wb") as f:
        f.write(b"\0" * max(0, free - free_bytes))
    return ballast

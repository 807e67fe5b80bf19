"""Shared test helpers (imported by the test modules; pytest's default import mode puts
``tests/`` on the path)."""

from __future__ import annotations

from pathlib import Path

#: ``shared/tools/check_run_dir.py``: the SPEC section 7 checker, in the ``shared/`` folder
#: that sits beside the repository (as on developer machines and in CI).
CHECKER: Path = Path(__file__).resolve().parents[2] / "shared" / "tools" / "check_run_dir.py"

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

"""Shared test helpers (imported by the test modules; pytest's default import mode puts
``tests/`` on the path)."""

from __future__ import annotations

from pathlib import Path

#: ``shared/tools/check_run_dir.py``: the SPEC section 7 checker, in the ``shared/`` folder
#: that sits beside the repository (as on developer machines and in CI).
CHECKER: Path = Path(__file__).resolve().parents[2] / "shared" / "tools" / "check_run_dir.py"

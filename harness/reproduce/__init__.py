"""The paper reproduction (``harness reproduce``): cases, claims and the report.

:func:`run_reproduction` flies :func:`paper_cases` from ``scenarios/paper/``, runs the
roll identification, judges each claim with :func:`evaluate_claims` and writes
``REPORT.md``, ``report.json``, ``figures/``, ``cases/<case_id>/`` run directories and
``sysid/``.
"""

from harness.reproduce.cases import Case, CaseOutcome, paper_cases
from harness.reproduce.claims import HOLDS, NOT_EVALUATED, NOT_HELD, PARTLY, VERDICTS, Claim, evaluate_claims
from harness.reproduce.report import REPORT_JSON, REPORT_MD, write_reproduction_report
from harness.reproduce.suite import run_reproduction

__all__ = [
    "Case", "CaseOutcome", "paper_cases", "HOLDS", "NOT_EVALUATED", "NOT_HELD", "PARTLY", "VERDICTS", "Claim",
    "evaluate_claims", "REPORT_JSON", "REPORT_MD", "write_reproduction_report", "run_reproduction",
]

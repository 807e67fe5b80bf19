"""Errors and exit statuses shared by the command-line modules (``harness/cli.py`` and the
command bodies it calls, e.g. ``harness/sysid/cli.py``), so none of them imports another's CLI.

Exit status 0 ok, 1 a run failed (partial outputs written, the reason in ``metrics.json``),
2 bad input (one message naming the file and the field; nothing written).
"""

from __future__ import annotations

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class BadInput(Exception):
    """Bad command-line input: reported with exit status 2."""

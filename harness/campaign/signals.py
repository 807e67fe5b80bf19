"""Signals in a campaign's worker processes. The campaign itself takes SIGINT/SIGTERM as a
stop request through :func:`harness.interrupt.graceful_interrupt` (first signal: finish the
tables of the runs done and exit ``128 + signal``; second: abort at once)."""

from __future__ import annotations

import signal


def ignore_in_worker() -> None:
    """For worker processes: ignore SIGINT (a terminal's Ctrl-C goes to the whole process
    group; the campaign decides what happens to its workers) and take the default SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

"""Signals in a campaign's worker processes. The campaign itself takes SIGINT/SIGTERM as a
stop request through :func:`harness.interrupt.graceful_interrupt` (first signal: finish the
tables of the runs done and exit ``128 + signal``; second: abort at once)."""

from __future__ import annotations

import signal

from harness.interrupt import forget_inherited


def ignore_in_worker() -> None:
    """For worker processes: ignore SIGINT (a terminal's Ctrl-C goes to the whole process
    group; the campaign decides what happens to its workers), take the default SIGTERM,
    and forget a stop the campaign had been asked for when the worker was forked
    (:func:`harness.interrupt.forget_inherited`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    forget_inherited()

"""Graceful interruption: SIGINT/SIGTERM ask long work to stop and keep what it has.

:func:`graceful_interrupt` installs handlers for SIGINT and SIGTERM for the duration of a
command. The first signal only *requests* a stop: the run loop
(:func:`harness.runner.simulate`) sees :func:`stop_requested` at its next guidance step,
ends the run with ``failure = "interrupted at t=... s"`` and returns the rows so far, so
the caller writes the partial run directory as usual; a command that flies several runs
(``compare``, ``reproduce``, ``sweep``) checks :func:`stop_requested` before each next run
and writes its tables for the runs it has. The command then exits with
:func:`exit_status` (130 for SIGINT, 143 for SIGTERM, the shell's 128 + signal number).
A second signal while the first is being honoured raises :class:`AbortNow` at once
(a ``KeyboardInterrupt``): nothing more is written, and files already being written are
never left half-done because every output goes through :mod:`harness.atomic`.

Use from any command (the future campaign runner included)::

    with graceful_interrupt() as stop:
        for run in runs:
            if stop.requested:
                break
            ...
    return stop.exit_status if stop.requested else 0

Signal handlers can only be installed from the main thread; elsewhere the context
manager does nothing (the stop flag can still be set with :meth:`StopRequest.request`).
"""

from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

log = logging.getLogger(__name__)

#: Signals turned into a stop request.
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)


class AbortNow(KeyboardInterrupt):
    """A second stop signal: abandon the work immediately (exit status in ``exit_status``)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"aborted by a second {signal.Signals(signum).name}")
        self.signum = signum
        self.exit_status = exit_status(signum)


class StoppedBeforeWork(AbortNow):
    """A stop signal honoured before any work was done (a campaign stopped while it was being
    planned): nothing was written, the exit status is the signal's (:func:`exit_status`)."""

    def __init__(self, signum: int, what: str) -> None:
        super().__init__(signum)
        self.args = (f"stopped by {signal.Signals(signum).name} while {what}; nothing was written",)


def raise_if_stopped(what: str) -> None:
    """Raise :class:`StoppedBeforeWork` when a stop was requested (:func:`stop_requested`);
    for long preparation that has nothing to keep (``what`` says what was going on)."""
    if _current.signum is not None:
        raise StoppedBeforeWork(_current.signum, what)


def exit_status(signum: int) -> int:
    """Process exit status for a stop by ``signum``: ``128 + signum`` (SIGINT 130, SIGTERM 143)."""
    return 128 + int(signum)


@dataclass
class StopRequest:
    """Whether (and by which signal) a stop was requested."""

    signum: int | None = None

    @property
    def requested(self) -> bool:
        """True once a stop signal arrived."""
        return self.signum is not None

    @property
    def exit_status(self) -> int:
        """130 / 143 after SIGINT / SIGTERM; 0 when nothing was requested."""
        return 0 if self.signum is None else exit_status(self.signum)

    def request(self, signum: int = signal.SIGINT) -> None:
        """Ask for a stop (what the first signal does; also usable from tests or threads)."""
        if self.signum is None:
            self.signum = int(signum)


_IDLE = StopRequest()
"""The stop request while no :func:`graceful_interrupt` is active (no handler sets it)."""
_current = _IDLE


def stop_requested() -> bool:
    """True when the active :func:`graceful_interrupt` received a stop signal (cheap: the
    run loop calls it every guidance step)."""
    return _current.signum is not None


def current() -> StopRequest:
    """The stop request of the innermost active :func:`graceful_interrupt` (or an idle one)."""
    return _current


def forget_inherited() -> None:
    """In a process forked inside :func:`graceful_interrupt` (a campaign's local worker):
    drop the stop request copied from the parent. A worker forked after the campaign's
    stop signal would otherwise see :func:`stop_requested` and end its first run at t = 0;
    the parent decides what happens to its workers."""
    global _current
    _current = _IDLE


def interrupted_failure(t_s: float) -> str:
    """The ``failure`` text of a run stopped at simulated time ``t_s`` (s)."""
    return f"interrupted at t={t_s:.2f} s"


@contextmanager
def graceful_interrupt() -> Iterator[StopRequest]:
    """Turn SIGINT/SIGTERM into a stop request while active; yields the :class:`StopRequest`.

    The first signal sets the request and logs a warning; a second one raises
    :class:`AbortNow` from the handler. Nested in an active one whose stop was already
    requested, it starts requested (by the same signal). The previous handlers and stop
    request are restored on exit, so the context manager nests and can be entered again.
    """
    global _current
    outer = _current
    # a signal the enclosing context already received (a campaign stopped while it was being
    # planned or its workers started) stops the work of this one too, before it begins
    stop = StopRequest(None if outer is _IDLE else outer.signum)
    _current = stop
    installed: dict[int, object] = {}

    def handler(signum: int, frame) -> None:  # noqa: ARG001
        if stop.requested:
            raise AbortNow(signum)
        stop.request(signum)
        log.warning("%s received: finishing the current step and writing what was done "
                    "(send it again to abort at once)", signal.Signals(signum).name)

    if threading.current_thread() is threading.main_thread():
        for sig in STOP_SIGNALS:
            installed[sig] = signal.signal(sig, handler)
    try:
        yield stop
    finally:
        for sig, previous in installed.items():
            signal.signal(sig, previous)  # type: ignore[arg-type]
        _current = outer

"""Stop requests for a running campaign: SIGINT and SIGTERM are recorded, not raised, so
the campaign can finish its tables for the runs done and exit ``128 + signal``."""

from __future__ import annotations

import logging
import signal
import threading
from types import FrameType
from typing import Self

log = logging.getLogger(__name__)

STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Context manager: while active, SIGINT/SIGTERM set :attr:`signum` instead of ending
    the process. The first signal restores the previous handlers, so a second one acts
    at once (Ctrl-C twice ends a campaign that is slow to wind down). Only the main thread
    can install handlers; elsewhere this is a no-op that never reports a stop."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, object] = {}

    @property
    def requested(self) -> bool:
        return self.signum is not None

    @property
    def exit_status(self) -> int:
        """``128 + signal number`` (130 for SIGINT, 143 for SIGTERM)."""
        if self.signum is None:
            raise RuntimeError("no stop was requested")
        return 128 + self.signum

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum
            log.warning("%s received: stopping after writing the tables of the finished runs",
                        signal.Signals(signum).name)
        self._restore()

    def _restore(self) -> None:
        for s, h in self._previous.items():
            signal.signal(s, h)  # type: ignore[arg-type]
        self._previous.clear()

    def __enter__(self) -> Self:
        if threading.current_thread() is threading.main_thread():
            for s in STOP_SIGNALS:
                self._previous[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        self._restore()


def ignore_in_worker() -> None:
    """For worker processes: ignore SIGINT (a terminal's Ctrl-C goes to the whole process
    group; the campaign decides what happens to its workers) and take the default SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

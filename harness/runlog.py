"""In-memory record of one run: the ``timeseries.csv`` rows (``docs/run-directory.md``) plus what rerun needs.

The run loop appends one row per guidance step; outputs (CSV, metrics, PNG, rerun) are
computed from a finished :class:`RunResult`, so they are the same for every controller.
"""

from __future__ import annotations

import math
import os
import tempfile
from array import array
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.mission.geometry import Segment

#: Column order of ``timeseries.csv`` (``docs/run-directory.md``).
COLUMNS: tuple[str, ...] = (
    "t_s", "north_m", "east_m", "alt_m", "airspeed_mps", "groundspeed_mps",
    "heading_air_rad", "course_rad", "bank_rad", "bank_rate_rps", "bank_ref_rad",
    "pitch_rad", "throttle", "wind_n_mps", "wind_e_mps", "wind_d_mps", "segment",
    "xtrack_m", "course_err_rad", "solve_ms",
    "est_north_m", "est_east_m", "est_wind_n_mps", "est_wind_e_mps",
    "est_xtrack_m", "latency_ms", "bank_ref_applied_rad", "airspeed_ref_mps",
)


#: Rows per block of :class:`RunLog` (the log grows by whole blocks, never by copying).
BLOCK_ROWS: int = 4096
#: Bytes of NMPC horizons :class:`HorizonStore` gathers before it writes them (256 KiB:
#: about 400 horizons of 40 stages).
SPOOL_FLUSH_BYTES: int = 1 << 18


class HorizonStore:
    """NMPC predicted trajectories of one run, spooled to an unlinked temporary file.

    A long run produces one horizon per guidance call (20 per second, ``(K, 2)`` floats
    each); keeping them as arrays in memory made an NMPC run grow by about a megabyte per
    simulated minute. Here each horizon goes to a temporary file as it arrives (float64,
    exact) and only its offset and length stay in memory (16 bytes per horizon); the
    recording reads them back in blocks (:data:`harness.recording.HORIZON_BLOCK`). The
    file has no name on disk (``tempfile.TemporaryFile``), so it disappears with the
    process, however that ends.

    Behaves as a read-only sequence of ``(K, 2)`` arrays ``[n, e]`` (m): ``len``,
    iteration, integer and slice indexing. Pickles by value.

    Horizons are gathered in memory up to :data:`SPOOL_FLUSH_BYTES` and written in one
    call (one system call per guidance step cost about as much as the rest of the
    logging); a read writes what is gathered first.
    """

    def __init__(self) -> None:
        # open for the spool's lifetime (closed with it), so no context manager
        self._file = tempfile.TemporaryFile(prefix="harness-horizons-")  # noqa: SIM115
        self._offsets = array("q")
        self._rows = array("q")
        self._end = 0  # bytes stored, written or gathered
        self._pending = bytearray()  # gathered, not yet written (they start at _end - len)

    def append(self, predicted_ne: np.ndarray) -> None:
        """Store one horizon (shape (K, 2), ``[n, e]`` in m)."""
        a = np.ascontiguousarray(predicted_ne, dtype="<f8").reshape(-1, 2)
        self._offsets.append(self._end)
        self._rows.append(a.shape[0])
        self._pending += a.tobytes()
        self._end += 16 * a.shape[0]
        if len(self._pending) >= SPOOL_FLUSH_BYTES:
            self._flush()

    def _flush(self) -> None:
        """Write the gathered horizons to the file."""
        pending = self._pending
        if pending:
            os.pwrite(self._file.fileno(), pending, self._end - len(pending))
            pending.clear()

    def _read(self, i: int) -> np.ndarray:
        self._flush()
        k = self._rows[i]
        data = os.pread(self._file.fileno(), 16 * k, self._offsets[i])
        return np.frombuffer(data, dtype="<f8").reshape(k, 2).copy()

    def __len__(self) -> int:
        return len(self._offsets)

    def __getitem__(self, index: int | slice) -> np.ndarray | list[np.ndarray]:
        if isinstance(index, slice):
            return [self._read(i) for i in range(*index.indices(len(self)))]
        n = len(self)
        i = index + n if index < 0 else index
        if not 0 <= i < n:
            raise IndexError("horizon index out of range")
        return self._read(i)

    def __iter__(self) -> Iterator[np.ndarray]:
        return (self._read(i) for i in range(len(self)))

    def __getstate__(self) -> dict[str, Any]:
        return {"horizons": list(self)}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__()
        for h in state["horizons"]:
            self.append(h)


class RunLog:
    """Row-wise recorder of the run loop: rows in blocks of :data:`BLOCK_ROWS`, NMPC
    horizons spooled to disk (:class:`HorizonStore`), so memory grows by only the rows
    themselves (8 bytes per column and guidance step)."""

    def __init__(self, capacity: int = 1024) -> None:
        # ``capacity`` (the expected row count) sizes the first block only: a long run
        # must not reserve its whole log up front
        self._block_rows = max(16, min(int(capacity), BLOCK_ROWS))
        self._blocks: list[np.ndarray] = [self._new_block()]
        self._n_last = 0
        self.horizons_t_s = array("d")
        self.horizons_ne = HorizonStore()
        self._lookahead = array("d")

    def _new_block(self) -> np.ndarray:
        return np.full((self._block_rows, len(COLUMNS)), math.nan)

    def append(self, row: tuple[float, ...] | list[float]) -> None:
        """Append one row in :data:`COLUMNS` order."""
        block = self._blocks[-1]
        if self._n_last == block.shape[0]:
            self._block_rows = BLOCK_ROWS
            block = self._new_block()
            self._blocks.append(block)
            self._n_last = 0
        block[self._n_last] = row
        self._n_last += 1

    def add_horizon(self, t_s: float, predicted_ne: np.ndarray) -> None:
        """Store an NMPC predicted trajectory (shape (K, 2), ``[n, e]``)."""
        self.horizons_t_s.append(t_s)
        self.horizons_ne.append(predicted_ne)

    def add_lookahead(self, t_s: float, lookahead_ne: np.ndarray) -> None:
        """Store the point ``[n, e]`` (m) guidance steered toward at ``t_s``."""
        self._lookahead.extend((t_s, float(lookahead_ne[0]), float(lookahead_ne[1])))

    def lookahead(self) -> np.ndarray:
        """The stored look-ahead points, shape (K, 3): ``[t_s, north_m, east_m]``."""
        return np.frombuffer(self._lookahead, dtype=float).reshape(-1, 3).copy()

    def __len__(self) -> int:
        return sum(b.shape[0] for b in self._blocks[:-1]) + self._n_last

    def columns(self) -> dict[str, np.ndarray]:
        """Column name -> 1-D array (copies)."""
        d = np.concatenate(self._blocks[:-1] + [self._blocks[-1][: self._n_last]])
        return {name: d[:, i].copy() for i, name in enumerate(COLUMNS)}


@dataclass
class RunResult:
    """Everything a finished (or failed) run produced, before it is written to disk.

    Attributes
    ----------
    scenario_name, controller, plant : identification
    columns : the ``timeseries.csv`` columns, name -> array (one row per guidance step)
    path : the mission's segments (for maps and the rerun ``world/path``), may be empty
    horizons_t_s, horizons_ne : NMPC predicted trajectories, one per solve (times in s;
        ``(K, 2)`` arrays ``[n, e]`` in m, a list or a :class:`HorizonStore`)
    lookahead : the points guidance steered toward (``GuidanceOutput.lookahead_ne``), shape
        (K, 3) ``[t_s, north_m, east_m]``; empty for laws that give none
    completed : True when the run reached its duration or finished its mission
    failure : None, or why the run stopped early (diverged plant, solver failure, ...)
    wall_time_s : wall-clock time of the simulation loop
    solver_failures : number of guidance calls that fell back
    segments_completed : segments the tracker finished
    settle_s : start of the "settled" window for ``*_settled_*`` metrics
    setpoints : ``{"airspeed_mps": ..., "alt_m": ...}``
    bank_limit_rad : the scenario's bank limit
    knowledge : what guidance was given: ``"truth"`` or ``"estimated"``
    extras : anything else worth keeping (free form)
    """

    scenario_name: str
    controller: str
    plant: str
    columns: dict[str, np.ndarray]
    path: list[Segment] = field(default_factory=list)
    horizons_t_s: Sequence[float] = field(default_factory=list)
    horizons_ne: Sequence[np.ndarray] = field(default_factory=list)
    lookahead: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    completed: bool = True
    failure: str | None = None
    wall_time_s: float = 0.0
    solver_failures: int = 0
    segments_completed: int = 0
    settle_s: float = 20.0
    setpoints: dict[str, float] = field(default_factory=dict)
    bank_limit_rad: float = math.radians(35.0)
    knowledge: str = "truth"
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def sim_duration_s(self) -> float:
        t = self.columns.get("t_s")
        return float(t[-1]) if t is not None and len(t) else 0.0

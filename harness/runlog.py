"""In-memory record of one run: the ``timeseries.csv`` rows (``docs/run-directory.md``) plus what rerun needs.

The run loop appends one row per guidance step; outputs (CSV, metrics, PNG, rerun) are
computed from a finished :class:`RunResult`, so they are the same for every controller.
"""

from __future__ import annotations

import math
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
    "est_xtrack_m", "latency_ms", "bank_ref_applied_rad",
)


class RunLog:
    """Row-wise recorder with preallocated growth (cheap appends in the hot loop)."""

    def __init__(self, capacity: int = 1024) -> None:
        self._data = np.full((max(capacity, 16), len(COLUMNS)), math.nan)
        self._n = 0
        self.horizons_t_s: list[float] = []
        self.horizons_ne: list[np.ndarray] = []

    def append(self, row: tuple[float, ...] | list[float]) -> None:
        """Append one row in :data:`COLUMNS` order."""
        if self._n == self._data.shape[0]:
            self._data = np.vstack([self._data, np.full_like(self._data, math.nan)])
        self._data[self._n] = row
        self._n += 1

    def add_horizon(self, t_s: float, predicted_ne: np.ndarray) -> None:
        """Store an NMPC predicted trajectory (shape (K, 2), ``[n, e]``)."""
        self.horizons_t_s.append(t_s)
        self.horizons_ne.append(np.asarray(predicted_ne, dtype=float))

    def __len__(self) -> int:
        return self._n

    def columns(self) -> dict[str, np.ndarray]:
        """Column name -> 1-D array (copies)."""
        d = self._data[: self._n]
        return {name: d[:, i].copy() for i, name in enumerate(COLUMNS)}


@dataclass
class RunResult:
    """Everything a finished (or failed) run produced, before it is written to disk.

    Attributes
    ----------
    scenario_name, controller, plant : identification
    columns : the ``timeseries.csv`` columns, name -> array (one row per guidance step)
    path : the mission's segments (for maps and the rerun ``world/path``), may be empty
    horizons_t_s, horizons_ne : NMPC predicted trajectories, one per solve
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
    horizons_t_s: list[float] = field(default_factory=list)
    horizons_ne: list[np.ndarray] = field(default_factory=list)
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

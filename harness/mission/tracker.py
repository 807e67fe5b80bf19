"""The mission tracker: which segment of a path is active (``docs/architecture.md``).

Owned by the harness and the same for every controller and for the metrics. Switching is
geometric: a line is finished once the aircraft's along-track position passes its end;
a finite arc once the angle swept about its centre, tracked continuously (unwrapped) from
the moment it became active, reaches the arc's sweep. Endless arcs (loiters) never finish.
"""

from __future__ import annotations

import math

import numpy as np

from harness.frames import wrap_pi
from harness.mission.builder import MissionPath
from harness.mission.geometry import Arc, Line, PathErrors, Segment

_TWO_PI = 2.0 * math.pi


class MissionTracker:
    """Follows the active segment of ``path`` as the aircraft flies.

    Parameters
    ----------
    path : the mission path; index 0 is active at the start
    """

    def __init__(self, path: MissionPath) -> None:
        self.path = path
        self._segments = path.segments
        self._index = 0
        self._completed = 0
        self._finished = False
        self._arc_progress_rad: float | None = None  # angle swept on the active finite arc
        self._arc_bearing_rad = 0.0  # bearing seen from the arc centre at the last update
        self._remaining_m = math.nan  # path left on the active segment at the last update

    # ------------------------------------------------------------------ state
    @property
    def index(self) -> int:
        """Index of the active segment in ``path.segments``."""
        return self._index

    @property
    def active(self) -> Segment:
        """The active segment (the last one stays active once a non-looped path is done)."""
        return self._segments[self._index]

    @property
    def next(self) -> Segment | None:
        """The segment after the active one (wrapping on a looped path), else None."""
        following = self.upcoming(1)
        return following[0] if following else None

    def upcoming(self, count: int) -> tuple[Segment, ...]:
        """Up to ``count`` segments after the active one, in flying order.

        A looped path wraps around (and may repeat segments when ``count`` exceeds its
        length); a finished path or an endless active arc has none.
        """
        if self._finished or self._is_endless(self.active) or count <= 0:
            return ()
        n = len(self._segments)
        out = []
        for j in range(self._index + 1, self._index + 1 + count):
            if j >= n and not self.path.loop:
                break
            out.append(self._segments[j % n])
            if self._is_endless(out[-1]):
                break
        return tuple(out)

    @property
    def segments_completed(self) -> int:
        """How many segments have been finished so far (laps of a loop keep counting)."""
        return self._completed

    @property
    def finished(self) -> bool:
        """True once the last segment of a non-looped path is finished."""
        return self._finished

    @property
    def arc_progress_rad(self) -> float | None:
        """Angle swept on the active finite arc, rad (None for lines and loiters)."""
        return self._arc_progress_rad

    @property
    def remaining_m(self) -> float:
        """Path length left on the active segment at the position of the last :meth:`update`, m.

        A line: its length minus the along-track position; a finite arc: the sweep not yet
        flown (the tracker's continuous progress) times the radius, so the start and the end
        of an arc that sweeps a full circle or more, one point on the map, are told apart; a
        loiter: ``inf``. Never negative; NaN before the first update. A by-product of the
        update's own switching test, so reading it costs nothing.
        """
        return max(self._remaining_m, 0.0) if not math.isnan(self._remaining_m) else math.nan

    # ------------------------------------------------------------------ update
    def update(self, p_ne: np.ndarray, groundvel_ne: np.ndarray | None = None) -> None:  # noqa: ARG002
        """Advance past every segment the aircraft at ``p_ne`` has finished.

        ``groundvel_ne`` (m/s, NED) is accepted for switching rules that need it; the
        present rules are purely geometric.
        """
        p_ne = np.asarray(p_ne, dtype=float)
        for _ in range(len(self._segments) + 1):  # a bound: never spin around a loop
            if self._finished or not self._active_done(p_ne):
                return
            self._completed += 1
            if self._index + 1 < len(self._segments):
                self._index += 1
            elif self.path.loop:
                self._index = 0
            else:
                self._finished = True
                return
            self._arc_progress_rad = None

    def errors(self, p_ne: np.ndarray, course_rad: float) -> PathErrors:
        """Path errors of ``p_ne`` / ground course ``course_rad`` against the active segment."""
        return self.active.errors(np.asarray(p_ne, dtype=float), course_rad)

    def track_errors(self, p_ne: np.ndarray, course_rad: float) -> tuple[float, float]:
        """``(xtrack_m, course_err_rad)`` of :meth:`errors` (the same bits), cheaper."""
        return self._segments[self._index].track_errors(p_ne, course_rad)

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _is_endless(seg: Segment) -> bool:
        return isinstance(seg, Arc) and not math.isfinite(seg.sweep_rad)

    def _active_done(self, p_ne: np.ndarray) -> bool:
        seg = self.active
        if isinstance(seg, Line):  # Line.is_finished, with the remaining length kept
            self._remaining_m = seg.length_m - seg.along_m(p_ne)
            return self._remaining_m <= 0.0
        if self._is_endless(seg):
            self._remaining_m = math.inf
            return False
        bearing = seg.bearing_of(p_ne)
        if self._arc_progress_rad is None:
            self._arc_progress_rad = self._entry_progress(seg, p_ne)
        else:
            self._arc_progress_rad += seg.direction * wrap_pi(bearing - self._arc_bearing_rad)
        self._arc_bearing_rad = bearing
        self._remaining_m = (seg.sweep_rad - self._arc_progress_rad) * seg.radius_m
        return self._arc_progress_rad >= seg.sweep_rad

    @staticmethod
    def _entry_progress(arc: Arc, p_ne: np.ndarray) -> float:
        """Angle already swept when the arc becomes active.

        Inside the arc's angular range this is the aircraft's angle from the start; in the
        gap outside it, the nearer end decides: before the start counts negative, past the
        end counts as done.
        """
        swept = arc.swept_rad(p_ne)  # [0, 2 pi)
        gap = _TWO_PI - arc.sweep_rad
        if gap > 0.0 and swept > arc.sweep_rad + 0.5 * gap:
            swept -= _TWO_PI
        return swept

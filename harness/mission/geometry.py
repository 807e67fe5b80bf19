"""Path segments (lines and arcs) and the path errors of ``docs/conventions.md``.

Frame: local north-east plane, points as ``[north_m, east_m]``. Bearings and courses are
clockwise from north. Arc direction ``+1`` is clockwise seen from above (north up),
``-1`` counter-clockwise.

Cross-track error ``e_t = (d - p) x T`` with ``a x b = a_n b_e - a_e b_n``, ``d`` the
closest path point and ``T`` the unit tangent there: positive when the aircraft is to
the right of the path. Course error ``e_chi = wrap(chi_d - chi)`` in [-pi, pi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Union

import numpy as np

from harness.frames import cross2, wrap_pi

CW: int = 1
CCW: int = -1


def direction_sign(direction: str | int) -> int:
    """``'cw'`` -> +1, ``'ccw'`` -> -1 (integers +-1 pass through)."""
    if isinstance(direction, (int, np.integer)):
        if direction not in (1, -1):
            raise ValueError(f"arc direction must be +1 or -1, got {direction}")
        return int(direction)
    d = str(direction).lower()
    if d == "cw":
        return CW
    if d == "ccw":
        return CCW
    raise ValueError(f"arc direction must be 'cw' or 'ccw', got {direction!r}")


@dataclass(frozen=True)
class PathErrors:
    """Errors of a position/course relative to one segment.

    Attributes
    ----------
    closest_ne : closest point on the (extended) segment, m
    tangent_ne : unit tangent at the closest point
    xtrack_m : cross-track error, positive right of the path, m
    course_err_rad : ``wrap(chi_d - chi)``, rad
    along_m : along-track distance from the segment start, m (may be < 0 or > length)
    """

    closest_ne: np.ndarray
    tangent_ne: np.ndarray
    xtrack_m: float
    course_err_rad: float
    along_m: float


class _TrackErrors:
    """:meth:`track_errors` of a segment whose ``_errors`` gives ``(d_n, d_e, t_n, t_e, e_t,
    e_chi, along)`` on plain floats (the numbers of its ``errors``)."""

    def track_errors(self, p_ne: np.ndarray, course_rad: float) -> tuple[float, float]:
        """``(xtrack_m, course_err_rad)`` of :meth:`errors`, the same bits, without building
        the result object (the run loop's per-step call)."""
        r = self._errors(p_ne, course_rad)  # type: ignore[attr-defined]
        return r[4], r[5]


@dataclass(frozen=True)
class Line(_TrackErrors):
    """Straight segment from ``start_ne`` to ``end_ne`` (both ``[n, e]`` in metres).

    Closest point and tangent refer to the infinite line through both points, so the
    cross-track error stays defined before the start and past the end.
    """

    start_ne: tuple[float, float]
    end_ne: tuple[float, float]

    def __post_init__(self) -> None:
        if self.length_m <= 1e-9:
            raise ValueError("line segment has zero length")

    @property
    def length_m(self) -> float:
        """Segment length, m."""
        return math.hypot(self.end_ne[0] - self.start_ne[0], self.end_ne[1] - self.start_ne[1])

    @cached_property
    def tangent_ne(self) -> np.ndarray:
        """Unit direction start -> end, read-only.

        Computed on first use and kept: the segment is frozen, and the tracker, the path
        errors and the guidance laws ask for it at every guidance step.
        """
        d = np.subtract(self.end_ne, self.start_ne)
        t = d / np.linalg.norm(d)
        t.flags.writeable = False
        return t

    @property
    def course_rad(self) -> float:
        """Bearing of the line, clockwise from north, rad."""
        t = self.tangent_ne
        return math.atan2(t[1], t[0])

    def start_pose(self) -> tuple[float, float, float]:
        """``(n, e, course_rad)`` at the start."""
        return (self.start_ne[0], self.start_ne[1], self.course_rad)

    def end_pose(self) -> tuple[float, float, float]:
        """``(n, e, course_rad)`` at the end."""
        return (self.end_ne[0], self.end_ne[1], self.course_rad)

    def point_at(self, s_m: float) -> np.ndarray:
        """Point at along-track distance ``s_m`` from the start."""
        return np.asarray(self.start_ne, dtype=float) + s_m * self.tangent_ne

    def tangent_at(self, s_m: float) -> np.ndarray:  # noqa: ARG002 - same everywhere
        """Unit tangent at along-track distance ``s_m``."""
        return self.tangent_ne

    def along_m(self, p_ne: np.ndarray) -> float:
        """Along-track distance of the projection of ``p_ne`` from the start, m."""
        return float(np.dot(np.subtract(p_ne, self.start_ne), self.tangent_ne))

    def _errors(self, p_ne: np.ndarray, course_rad: float) -> tuple[float, ...]:
        """``(d_n, d_e, t_n, t_e, e_t, e_chi, along)`` of :meth:`errors`, on plain floats
        (the same operations without numpy's cost per scalar)."""
        s = self.along_m(p_ne)
        (t_n, t_e), p_n, p_e = self.tangent_ne.tolist(), float(p_ne[0]), float(p_ne[1])
        d_n, d_e = float(self.start_ne[0]) + s * t_n, float(self.start_ne[1]) + s * t_e
        e_t = cross2(d_n - p_n, d_e - p_e, t_n, t_e)
        return d_n, d_e, t_n, t_e, e_t, wrap_pi(math.atan2(t_e, t_n) - course_rad), s

    def errors(self, p_ne: np.ndarray, course_rad: float) -> PathErrors:
        """Path errors of position ``p_ne`` flying ground course ``course_rad``."""
        d_n, d_e, _, _, e_t, e_chi, s = self._errors(p_ne, course_rad)
        return PathErrors(np.array([d_n, d_e]), self.tangent_ne, e_t, e_chi, s)

    def xtrack_m(self, north_m: float, east_m: float) -> float:
        """Cross-track error ``e_t`` of a position alone, m (the ``errors(...).xtrack_m`` of it,
        on plain floats: the run loop asks it every step of what guidance was given)."""
        (a_n, a_e), (b_n, b_e) = self.start_ne, self.end_ne
        length = math.hypot(b_n - a_n, b_e - a_e)
        return cross2(a_n - north_m, a_e - east_m, (b_n - a_n) / length, (b_e - a_e) / length)

    def is_finished(self, p_ne: np.ndarray) -> bool:
        """True once the projection of ``p_ne`` is past the end point."""
        return self.along_m(p_ne) >= self.length_m


@dataclass(frozen=True)
class Arc(_TrackErrors):
    """Circular arc.

    Parameters
    ----------
    center_ne : centre ``[n, e]``, m
    radius_m : radius, m (> 0)
    direction : +1 clockwise, -1 counter-clockwise (seen from above, north up)
    start_rad : bearing of the start point seen from the centre, clockwise from north
    sweep_rad : angle swept in ``direction`` (> 0); ``math.inf`` for an endless loiter
    """

    center_ne: tuple[float, float]
    radius_m: float
    direction: int
    start_rad: float = 0.0
    sweep_rad: float = math.inf

    def __post_init__(self) -> None:
        if not self.radius_m > 0.0:
            raise ValueError(f"arc radius must be > 0, got {self.radius_m}")
        if self.direction not in (1, -1):
            raise ValueError(f"arc direction must be +1 (cw) or -1 (ccw), got {self.direction}")
        if not self.sweep_rad > 0.0:
            raise ValueError(f"arc sweep must be > 0, got {self.sweep_rad}")

    @property
    def length_m(self) -> float:
        """Arc length, m (inf for a loiter)."""
        return self.radius_m * self.sweep_rad

    @property
    def end_rad(self) -> float:
        """Bearing of the end point seen from the centre (finite arcs)."""
        return self.start_rad + self.direction * self.sweep_rad

    def _point(self, bearing_rad: float) -> np.ndarray:
        c = self.center_ne
        return np.array([c[0] + self.radius_m * math.cos(bearing_rad),
                         c[1] + self.radius_m * math.sin(bearing_rad)])

    def _tangent(self, bearing_rad: float) -> np.ndarray:
        # r = (cos b, sin b); T = dir * (-r_e, r_n), multiplied out on plain floats (an array
        # times a scalar costs more than building the array)
        d = self.direction
        return np.array([d * -math.sin(bearing_rad), d * math.cos(bearing_rad)])

    def _pose(self, bearing_rad: float) -> tuple[float, float, float]:
        p, t = self._point(bearing_rad), self._tangent(bearing_rad)
        return (float(p[0]), float(p[1]), math.atan2(t[1], t[0]))

    def start_pose(self) -> tuple[float, float, float]:
        """``(n, e, course_rad)`` at the start."""
        return self._pose(self.start_rad)

    def end_pose(self) -> tuple[float, float, float]:
        """``(n, e, course_rad)`` at the end (finite arcs only)."""
        return self._pose(self.end_rad)

    def point_at(self, s_m: float) -> np.ndarray:
        """Point at arc length ``s_m`` from the start."""
        return self._point(self.start_rad + self.direction * s_m / self.radius_m)

    def tangent_at(self, s_m: float) -> np.ndarray:
        """Unit tangent at arc length ``s_m`` from the start."""
        return self._tangent(self.start_rad + self.direction * s_m / self.radius_m)

    def bearing_of(self, p_ne: np.ndarray) -> float:
        """Bearing of ``p_ne`` seen from the centre, rad."""
        return math.atan2(p_ne[1] - self.center_ne[1], p_ne[0] - self.center_ne[0])

    def swept_rad(self, p_ne: np.ndarray) -> float:
        """Angle from the start to ``p_ne``'s bearing in ``direction``, in [0, 2 pi)."""
        return (self.direction * (self.bearing_of(p_ne) - self.start_rad)) % (2.0 * math.pi)

    def along_m(self, p_ne: np.ndarray) -> float:
        """Arc length from the start to the closest point, in [0, 2 pi R)."""
        return self.radius_m * self.swept_rad(p_ne)

    def xtrack_m(self, north_m: float, east_m: float) -> float:
        """Cross-track error ``e_t`` of a position alone, m: ``direction (R - |p - c|)`` (the
        ``errors(...).xtrack_m`` of it, on plain floats)."""
        c_n, c_e = self.center_ne
        return self.direction * (self.radius_m - math.hypot(north_m - c_n, east_m - c_e))

    def _errors(self, p_ne: np.ndarray, course_rad: float) -> tuple[float, ...]:
        """``(d_n, d_e, t_n, t_e, e_t, e_chi, along)`` of :meth:`errors`, on plain floats
        (the operations of :meth:`_point` and :meth:`_tangent` without numpy's cost per scalar)."""
        c_n, c_e = float(self.center_ne[0]), float(self.center_ne[1])
        p_n, p_e = float(p_ne[0]), float(p_ne[1])
        r_n, r_e = p_n - c_n, p_e - c_e
        b = math.atan2(r_e, r_n) if math.hypot(r_n, r_e) > 1e-9 else self.start_rad
        cos_b, sin_b, d = math.cos(b), math.sin(b), self.direction
        d_n, d_e = c_n + self.radius_m * cos_b, c_e + self.radius_m * sin_b
        t_n, t_e = d * -sin_b, d * cos_b
        e_t = cross2(d_n - p_n, d_e - p_e, t_n, t_e)
        along = self.radius_m * ((d * (b - self.start_rad)) % (2.0 * math.pi))
        return d_n, d_e, t_n, t_e, e_t, wrap_pi(math.atan2(t_e, t_n) - course_rad), along

    def errors(self, p_ne: np.ndarray, course_rad: float) -> PathErrors:
        """Path errors of position ``p_ne`` flying ground course ``course_rad``.

        At the centre itself (within 1e-9 m) the closest point is undefined; the start
        bearing is used.
        """
        d_n, d_e, t_n, t_e, e_t, e_chi, along = self._errors(p_ne, course_rad)
        return PathErrors(np.array([d_n, d_e]), np.array([t_n, t_e]), e_t, e_chi, along)


Segment = Union[Line, Arc]

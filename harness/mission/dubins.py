"""Closed-form Dubins paths (six words) between poses in the north-east plane.

Poses are ``(north_m, east_m, heading_rad)`` with the heading clockwise from north.
Letters name the real turn direction seen from above with north up: ``R`` = right =
clockwise (:data:`~harness.mission.geometry.CW`, heading increases), ``L`` = left =
counter-clockwise. (A solver written for x-y axes with counter-clockwise angles, fed
``(n, e, heading)`` unchanged, mirrors the plane and so swaps L and R.)

The solver works with the turning circles directly: CSC words join the start and end
circles by a common tangent, CCC words by a third circle tangent to both. Each word is
returned as :class:`~harness.mission.geometry.Line` / :class:`~harness.mission.geometry.Arc`
segments (finite sweeps) chained end to start; zero-length pieces are dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.mission.geometry import CCW, CW, Arc, Line, Segment

Pose = tuple[float, float, float]
"""``(north_m, east_m, heading_rad)``, heading clockwise from north."""

WORDS: tuple[str, ...] = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_TURN = {"L": CCW, "R": CW}
_TWO_PI = 2.0 * math.pi
MIN_PIECE_M: float = 5e-7
"""Pieces shorter than this (m) are left out, the previous piece stretched to their end (the
direction of a shorter line, or of the tangent between closer circle centres, is mostly
rounding)."""
FULL_TURN_TOL_RAD: float = 1e-7
"""A turn this close to a full circle is a zero turn that rounding pushed below zero.

Where two turning circles just touch, the tangent points depend on the square root of the
rounding error (about 2e-8 rad), hence a tolerance well above ``1e-16``."""


@dataclass(frozen=True)
class DubinsPath:
    """One Dubins word between two poses.

    Attributes
    ----------
    word : e.g. ``"LSR"`` (``L`` counter-clockwise, ``R`` clockwise, ``S`` straight)
    length_m : total path length, m
    segments : the pieces in flying order (zero-length pieces left out)
    """

    word: str
    length_m: float
    segments: tuple[Segment, ...]


def turn_center(pose: Pose, radius_m: float, direction: int) -> np.ndarray:
    """Centre of the turning circle of ``pose`` for ``direction`` (+1 cw = on the right)."""
    n, e, h = pose
    return np.array([n - direction * radius_m * math.sin(h), e + direction * radius_m * math.cos(h)])


def tangent_point(center_ne: np.ndarray, radius_m: float, direction: int, tangent_ne: np.ndarray) -> np.ndarray:
    """Point of a circle flown in ``direction`` where the flight direction is ``tangent_ne``."""
    # arc tangent T = dir * (-r_e, r_n)  <=>  radial unit r = dir * (T_e, -T_n)
    return center_ne + direction * radius_m * np.array([tangent_ne[1], -tangent_ne[0]])


def circle_tangent(c1_ne: np.ndarray, d1: int, c2_ne: np.ndarray, d2: int,
                   radius_m: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Common tangent leaving circle 1 (flown in ``d1``) and joining circle 2 (``d2``).

    Returns the tangent points ``(p1, p2)`` (flying from ``p1`` to ``p2``), or None when
    the circles overlap too much for a crossing tangent (``d1 != d2`` and the centres
    are closer than ``2 R``). Equal radii. Coincident centres with ``d1 == d2`` give None.
    """
    delta = np.asarray(c2_ne, dtype=float) - np.asarray(c1_ne, dtype=float)
    dist = float(np.hypot(delta[0], delta[1]))
    if d1 == d2:
        if dist < 1e-12:
            return None
        u = delta / dist
    else:
        if dist < 2.0 * radius_m:
            return None
        straight = math.sqrt(max(dist * dist - 4.0 * radius_m * radius_m, 0.0))
        # c2 - c1 = L u + 2 R d1 (u_e, -u_n): rotate the centre line by d1 * atan2(2R, L)
        rot = d1 * math.atan2(2.0 * radius_m, straight)
        ca, sa = math.cos(rot), math.sin(rot)
        v = delta / dist
        u = np.array([ca * v[0] - sa * v[1], sa * v[0] + ca * v[1]])
    return tangent_point(c1_ne, radius_m, d1, u), tangent_point(c2_ne, radius_m, d2, u)


def _bearing(center_ne: np.ndarray, p_ne: np.ndarray) -> float:
    return math.atan2(p_ne[1] - center_ne[1], p_ne[0] - center_ne[0])


@dataclass(frozen=True)
class _Piece:
    """One piece of a word: a turn about ``center_ne`` (or straight if None) up to ``target_ne``."""

    center_ne: np.ndarray | None
    direction: int
    target_ne: np.ndarray


def _build(cur_ne: np.ndarray, piece: _Piece, radius_m: float) -> Segment | None:
    """Segment from ``cur_ne`` to the piece's target; None when it is (nearly) empty."""
    tgt = piece.target_ne
    if piece.center_ne is None:
        if math.hypot(tgt[0] - cur_ne[0], tgt[1] - cur_ne[1]) < MIN_PIECE_M:
            return None
        return Line((float(cur_ne[0]), float(cur_ne[1])), (float(tgt[0]), float(tgt[1])))
    c = piece.center_ne
    b0 = _bearing(c, cur_ne)
    sweep = (piece.direction * (_bearing(c, tgt) - b0)) % _TWO_PI
    if sweep * radius_m < MIN_PIECE_M or _TWO_PI - sweep < FULL_TURN_TOL_RAD:
        return None
    return Arc((float(c[0]), float(c[1])), radius_m, piece.direction, b0, sweep)


def _chain(start_ne: np.ndarray, pieces: list[_Piece], radius_m: float) -> tuple[float, list[Segment]]:
    """Segments flying the pieces in order from ``start_ne``.

    Each piece starts where the previous one ended, so positions are continuous by
    construction. An (almost) empty piece is dropped and the previous piece is stretched
    to its target (dropping that one too if it becomes empty), so the chain still ends
    exactly at the last target. If every piece collapses although the target is away
    from the start (e.g. a real full turn that the tolerances took for a zero turn), the
    word does not exist here: ``(inf, [])``.
    """
    start_ne = np.asarray(start_ne, dtype=float)
    stack: list[tuple[np.ndarray, _Piece, Segment]] = []  # (from point, piece, segment)
    for piece in pieces:
        cur = stack[-1][1].target_ne if stack else start_ne
        seg = _build(cur, piece, radius_m)
        while seg is None and stack:  # stretch the previous piece to this target
            prev_from, prev_piece, _ = stack.pop()
            piece = _Piece(prev_piece.center_ne, prev_piece.direction, piece.target_ne)
            cur = prev_from
            seg = _build(cur, piece, radius_m)
        if seg is not None:
            stack.append((cur, piece, seg))
    segs = [seg for _, _, seg in stack]
    end_ne = segs[-1].end_pose()[:2] if segs else start_ne
    target = pieces[-1].target_ne
    if math.hypot(end_ne[0] - target[0], end_ne[1] - target[1]) > MIN_PIECE_M:
        return math.inf, []
    return float(sum(seg.length_m for seg in segs)), segs


def _csc(start: Pose, end: Pose, radius_m: float, d1: int, d3: int) -> tuple[float, list[Segment]] | None:
    p0, p3 = np.array(start[:2], dtype=float), np.array(end[:2], dtype=float)
    c1, c3 = turn_center(start, radius_m, d1), turn_center(end, radius_m, d3)
    if d1 == d3 and np.hypot(*(c3 - c1)) < MIN_PIECE_M:  # same circle (a closer pair has no clear tangent)
        return _chain(p0, [_Piece(c1, d1, p3)], radius_m)
    tangent = circle_tangent(c1, d1, c3, d3, radius_m)
    if tangent is None:
        return None
    t1, t2 = tangent
    return _chain(p0, [_Piece(c1, d1, t1), _Piece(None, 0, t2), _Piece(c3, d3, p3)], radius_m)


def _ccc(start: Pose, end: Pose, radius_m: float, d1: int) -> tuple[float, list[Segment]] | None:
    """Both middle circles (either side of the centre line) are tried; the shorter path is kept."""
    p0, p3 = np.array(start[:2], dtype=float), np.array(end[:2], dtype=float)
    c1, c3 = turn_center(start, radius_m, d1), turn_center(end, radius_m, d1)
    delta = c3 - c1
    dist = float(np.hypot(delta[0], delta[1]))
    if dist > 4.0 * radius_m:
        return None
    base = math.atan2(delta[1], delta[0])
    half = math.acos(min(dist / (4.0 * radius_m), 1.0))
    candidates = []
    for side in (1.0, -1.0):
        ang = base + side * half
        c2 = c1 + 2.0 * radius_m * np.array([math.cos(ang), math.sin(ang)])
        pieces = [_Piece(c1, d1, 0.5 * (c1 + c2)), _Piece(c2, -d1, 0.5 * (c2 + c3)), _Piece(c3, d1, p3)]
        candidates.append(_chain(p0, pieces, radius_m))
    return min(candidates, key=lambda c: c[0])


def dubins_word(start_pose: Pose, end_pose: Pose, radius_m: float, word: str) -> DubinsPath | None:
    """The path of one word (``"LSL"``, ..., ``"LRL"``), or None when it does not exist.

    Parameters
    ----------
    start_pose, end_pose : ``(n_m, e_m, heading_rad)``, heading clockwise from north
    radius_m : turn radius, m (> 0)
    word : one of :data:`WORDS`
    """
    if not radius_m > 0.0 or not math.isfinite(radius_m):
        raise ValueError(f"Dubins turn radius must be finite and > 0, got {radius_m}")
    if word not in WORDS:
        raise ValueError(f"unknown Dubins word {word!r}; expected one of {WORDS}")
    d1, d3 = _TURN[word[0]], _TURN[word[2]]
    if word[1] == "S":
        res = _csc(start_pose, end_pose, radius_m, d1, d3)
    else:
        res = _ccc(start_pose, end_pose, radius_m, d1)
    if res is None or not math.isfinite(res[0]):
        return None
    length, segs = res
    return DubinsPath(word, float(length), tuple(segs))


def all_words(start_pose: Pose, end_pose: Pose, radius_m: float) -> dict[str, DubinsPath]:
    """Every feasible word between the poses, keyed by word."""
    out: dict[str, DubinsPath] = {}
    for word in WORDS:
        path = dubins_word(start_pose, end_pose, radius_m, word)
        if path is not None:
            out[word] = path
    return out


def dubins_path(start_pose: Pose, end_pose: Pose, radius_m: float) -> DubinsPath:
    """Shortest Dubins path from ``start_pose`` to ``end_pose`` with turn radius ``radius_m``.

    Poses are ``(n_m, e_m, heading_rad)`` (heading clockwise from north). The returned
    segments are continuous in position and heading and end at ``end_pose``.
    """
    paths = all_words(start_pose, end_pose, radius_m)
    # CSC words with equal turn directions always exist, so ``paths`` is never empty
    return min(paths.values(), key=lambda p: p.length_m)

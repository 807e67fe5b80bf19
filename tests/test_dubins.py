"""Dubins solver: end pose, continuity, lengths, optimality, and an independent reference.

The reference is the textbook closed form (Shkel & Lumelsky 2001, as in A. Walker's
``dubins.c``) written for x-y axes with counter-clockwise angles. Feeding it
``(n, e, heading)`` mirrors the plane, so its ``L`` is our ``R`` (headings turn the other way).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from harness.frames import wrap_pi
from harness.mission.dubins import (
    FULL_TURN_TOL_RAD,
    MIN_PIECE_M,
    WORDS,
    all_words,
    dubins_path,
    dubins_word,
    turn_center,
)
from harness.mission.geometry import CCW, CW, Arc, Line

TWO_PI = 2.0 * math.pi
pose = st.tuples(st.floats(-300.0, 300.0), st.floats(-300.0, 300.0), st.floats(-math.pi, math.pi))
radius = st.floats(10.0, 120.0)


# --------------------------------------------------------------------------- reference
def _mod2pi(a: float) -> float:
    m = a % TWO_PI
    return 0.0 if TWO_PI - m < FULL_TURN_TOL_RAD else m  # a rounded zero turn, not a full one


def _reference_words(start, end, r) -> dict[str, tuple[float, float, float]]:
    """Textbook (x-y, ccw) Dubins parameters ``(t, p, q)`` per word, in *our* letters."""
    dx, dy = end[0] - start[0], end[1] - start[1]
    d = math.hypot(dx, dy) / r
    phi = math.atan2(dy, dx)
    a, b = _mod2pi(start[2] - phi), _mod2pi(end[2] - phi)
    sa, sb, ca, cb, cab = math.sin(a), math.sin(b), math.cos(a), math.cos(b), math.cos(a - b)
    out: dict[str, tuple[float, float, float]] = {}
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= 0:
        t1 = math.atan2(cb - ca, d + sa - sb)
        out["LSL"] = (_mod2pi(t1 - a), math.sqrt(p2), _mod2pi(b - t1))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= 0:
        t1 = math.atan2(ca - cb, d - sa + sb)
        out["RSR"] = (_mod2pi(a - t1), math.sqrt(p2), _mod2pi(t1 - b))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        t2 = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out["LSR"] = (_mod2pi(t2 - a), p, _mod2pi(t2 - b))
    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        t2 = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out["RSL"] = (_mod2pi(a - t2), p, _mod2pi(b - t2))
    c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8
    if abs(c) <= 1:
        ph = math.atan2(ca - cb, d - sa + sb)
        p = _mod2pi(TWO_PI - math.acos(c))
        t = _mod2pi(a - ph + _mod2pi(p / 2))
        out["RLR"] = (t, p, _mod2pi(a - b - t + _mod2pi(p)))
    c = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8
    if abs(c) <= 1:
        ph = math.atan2(ca - cb, d + sa - sb)
        p = _mod2pi(TWO_PI - math.acos(c))
        t = _mod2pi(-a - ph + p / 2)
        out["LRL"] = (t, p, _mod2pi(_mod2pi(b) - a - t + _mod2pi(p)))
    mirror = {"L": "R", "R": "L", "S": "S"}
    return {"".join(mirror[ch] for ch in w): v for w, v in out.items()}


def _integrate_word(start, r, word: str, params, samples_per_unit: int = 200) -> np.ndarray:
    """Fly the word's pieces (our letters, R = clockwise = heading increasing).

    Unicycle ``n' = cos h, e' = sin h, h' = kappa`` per unit path length, Simpson steps.
    Returns rows ``(s_m, n_m, e_m)``.
    """
    n, e, h = start
    s_m = 0.0
    pts = [(s_m, n, e)]
    for letter, amount in zip(word, params):
        length = amount * r  # arc pieces: angle * R; the straight piece is normalised too
        kappa = {"R": 1.0 / r, "L": -1.0 / r, "S": 0.0}[letter]
        steps = max(1, int(samples_per_unit * amount))
        ds = length / steps
        for _ in range(steps):
            def f(hh: float) -> tuple[float, float]:
                return math.cos(hh), math.sin(hh)
            k1 = f(h)
            k2 = f(h + 0.5 * ds * kappa)
            k4 = f(h + ds * kappa)
            n += ds * (k1[0] + 4 * k2[0] + k4[0]) / 6  # exact heading, Simpson in position
            e += ds * (k1[1] + 4 * k2[1] + k4[1]) / 6
            h += ds * kappa
            s_m += ds
            pts.append((s_m, n, e))
    return np.array(pts)


# --------------------------------------------------------------------------- helpers
def _heading(t: np.ndarray) -> float:
    return math.atan2(t[1], t[0])


def _check_path(start, end, r, path, tol: float = 1e-6) -> None:
    segs = path.segments
    if not segs:
        assert path.length_m < tol
        assert math.dist(start[:2], end[:2]) < tol
        return
    first, last = segs[0].start_pose(), segs[-1].end_pose()
    assert math.dist(first[:2], start[:2]) < tol
    assert abs(wrap_pi(first[2] - start[2])) < tol
    assert math.dist(last[:2], end[:2]) < tol, f"{path.word} misses the end: {last} vs {end}"
    assert abs(wrap_pi(last[2] - end[2])) < tol
    for a, b in zip(segs, segs[1:]):
        pa, pb = a.end_pose(), b.start_pose()
        assert math.dist(pa[:2], pb[:2]) < tol
        assert abs(wrap_pi(pa[2] - pb[2])) < tol
    assert path.length_m == pytest.approx(sum(s.length_m for s in segs), abs=tol)
    for s in segs:
        assert math.isfinite(s.length_m) and s.length_m > 0
        if isinstance(s, Arc):
            assert s.radius_m == r and 0 < s.sweep_rad < TWO_PI
    letters = [("S" if isinstance(s, Line) else ("R" if s.direction == CW else "L")) for s in segs]
    it = iter(path.word)  # the pieces appear in word order (zero-length ones left out)
    assert all(ch in it for ch in letters), f"{letters} not a subsequence of {path.word}"


# --------------------------------------------------------------------------- tests
def test_turn_center_sides() -> None:
    # heading north: right (cw) circle to the east, left (ccw) to the west
    assert np.allclose(turn_center((0.0, 0.0, 0.0), 30.0, CW), [0.0, 30.0])
    assert np.allclose(turn_center((0.0, 0.0, 0.0), 30.0, CCW), [0.0, -30.0])
    # heading east: right circle to the south
    assert np.allclose(turn_center((0.0, 0.0, math.pi / 2), 30.0, CW), [-30.0, 0.0])


def test_known_geometry() -> None:
    r = 30.0
    # straight ahead: one line, word with zero arcs
    p = dubins_path((0.0, 0.0, 0.0), (200.0, 0.0, 0.0), r)
    assert p.length_m == pytest.approx(200.0)
    assert len(p.segments) == 1 and isinstance(p.segments[0], Line)
    # a right half-turn: from heading north to heading south, 2R to the east
    p = dubins_path((0.0, 0.0, 0.0), (0.0, 2 * r, math.pi), r)
    assert p.length_m == pytest.approx(math.pi * r)
    assert len(p.segments) == 1 and p.segments[0].direction == CW
    # and the mirror image to the west is a left half-turn
    p = dubins_path((0.0, 0.0, 0.0), (0.0, -2 * r, math.pi), r)
    assert p.length_m == pytest.approx(math.pi * r)
    assert p.segments[0].direction == CCW
    # quarter turn right then straight east
    p = dubins_path((0.0, 0.0, 0.0), (r, r + 100.0, math.pi / 2), r)
    assert p.word in ("RSR", "RSL") and p.length_m == pytest.approx(0.5 * math.pi * r + 100.0)
    assert p.segments[0].direction == CW


def test_close_reversal_needs_ccc() -> None:
    # end just beside the start, pointing back: CCC is the shortest
    r = 30.0
    p = dubins_path((0.0, 0.0, 0.0), (0.0, 10.0, math.pi), r)
    assert p.word in ("RLR", "LRL")
    _check_path((0.0, 0.0, 0.0), (0.0, 10.0, math.pi), r, p)


def test_tiny_backward_step_is_a_loop_not_an_empty_path() -> None:
    # found by hypothesis: 1 um straight behind the start; the CCC words' middle arc is a
    # real full turn that the rounding tolerance once took for a zero turn (empty path)
    start, end, r = (1e-6, 0.0, 0.0), (0.0, 0.0, 0.0), 10.0
    for path in all_words(start, end, r).values():
        if path is not None:
            _check_path(start, end, r, path)
    best = dubins_path(start, end, r)
    assert best.length_m == pytest.approx(2 * math.pi * r, rel=1e-6)
    _check_path(start, end, r, best)


def test_invalid_arguments() -> None:
    with pytest.raises(ValueError):
        dubins_path((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), 0.0)
    with pytest.raises(ValueError):
        dubins_word((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), 10.0, "SSS")


@settings(max_examples=300, deadline=None)
@given(start=pose, end=pose, r=radius)
def test_every_word_reaches_the_end_continuously(start, end, r) -> None:
    paths = all_words(start, end, r)
    assert "LSL" in paths and "RSR" in paths  # equal-turn CSC words always exist
    for path in paths.values():
        _check_path(start, end, r, path)


@settings(max_examples=300, deadline=None)
@given(start=pose, end=pose, r=radius)
def test_shortest_word_against_reference(start, end, r) -> None:
    assume(math.dist(start[:2], end[:2]) > 1e-6)  # the textbook form takes atan2(0, 0) there
    ours = all_words(start, end, r)
    ref = _reference_words(start, end, r)
    # Both sides treat a turn within FULL_TURN_TOL_RAD of a full circle as no turn, so a
    # word may differ by whole turns, and a length by the skipped sliver, R * tol.
    tol = 1e-5 + 2.0 * r * FULL_TURN_TOL_RAD

    def same_up_to_turns(a: float, b: float) -> bool:
        return min(abs(a - b - k * TWO_PI * r) for k in range(-2, 3)) < tol

    def on_feasibility_boundary(word: str) -> bool:
        c1 = turn_center(start, r, CW if word[0] == "R" else CCW)
        c3 = turn_center(end, r, CW if word[2] == "R" else CCW)
        gap = float(np.hypot(*(c3 - c1)))
        return abs(gap - (2.0 * r if word[1] == "S" else 4.0 * r)) < 1e-9 * r

    for w in WORDS:
        if (w in ours) != (w in ref):
            assert on_feasibility_boundary(w), w
            continue
        if w not in ours:
            continue
        if w[1] == "S":  # CSC words are unique: lengths agree word by word
            assert same_up_to_turns(ours[w].length_m, sum(ref[w]) * r), w
        else:  # CCC words have two middle circles; ours keeps the shorter
            ref_len = sum(ref[w]) * r
            assert ours[w].length_m <= ref_len + tol or same_up_to_turns(ours[w].length_m, ref_len), w
    best = dubins_path(start, end, r)
    assert best.length_m == min(p.length_m for p in ours.values())
    assert best.length_m == pytest.approx(min(sum(v) for v in ref.values()) * r, abs=tol)
    assert best.length_m >= math.dist(start[:2], end[:2]) - 1e-9


@settings(max_examples=60, deadline=None)
@given(start=pose, end=pose, r=radius)
def test_segments_agree_with_integrated_controls(start, end, r) -> None:
    """Sampled points of each CSC word match flying its textbook controls."""
    assume(math.dist(start[:2], end[:2]) > 1e-6)
    ours = all_words(start, end, r)
    ref = _reference_words(start, end, r)
    for w in ("LSL", "RSR", "LSR", "RSL"):
        if w not in ours or w not in ref:
            continue
        flown = _integrate_word(start, r, w, ref[w])
        path = ours[w]
        if not path.segments:
            continue
        # ours leaves out pieces under MIN_PIECE_M and takes turns within FULL_TURN_TOL_RAD
        # of a full circle for zero turns; the textbook controls keep them
        length_tol = 3 * MIN_PIECE_M + 2 * r * FULL_TURN_TOL_RAD + 1e-9
        assert flown[-1, 0] == pytest.approx(path.length_m, abs=length_tol)
        bounds = np.cumsum([0.0] + [seg.length_m for seg in path.segments])
        for s in np.linspace(0.0, path.length_m, 25):
            k = int(np.clip(np.searchsorted(bounds, s, side="right") - 1, 0, len(path.segments) - 1))
            ours_ne = path.segments[k].point_at(s - bounds[k])
            flown_ne = (np.interp(s, flown[:, 0], flown[:, 1]), np.interp(s, flown[:, 0], flown[:, 2]))
            assert math.dist(ours_ne, flown_ne) < 1e-3, (w, s)


@pytest.mark.parametrize("word", WORDS)
def test_each_word_direction_letters(word: str) -> None:
    """A case where every word exists with three pieces: letters match arc directions."""
    start, end, r = (0.0, 0.0, 0.0), (71.8, -30.1, -0.5), 30.0
    path = dubins_word(start, end, r, word)
    assert path is not None
    _check_path(start, end, r, path)
    assert len(path.segments) == 3
    turns = [s.direction for s in path.segments if isinstance(s, Arc)]
    assert turns == [CW if ch == "R" else CCW for ch in word if ch != "S"]

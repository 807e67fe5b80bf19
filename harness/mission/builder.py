"""Turn a scenario's mission (``docs/scenario-format.md``) into a path of Line/Arc segments.

Frame: local north-east plane, points ``[north_m, east_m]``, headings clockwise from
north, arc direction +1 clockwise / -1 counter-clockwise seen from above.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from harness.frames import min_turn_radius_m, wrap_pi
from harness.mission.dubins import dubins_path, tangent_point
from harness.mission.geometry import Arc, Line, Segment, direction_sign
from harness.scenario import (
    ArcItem,
    BoxMission,
    CircleMission,
    DubinsMission,
    LineMission,
    Scenario,
    SegmentsMission,
)

log = logging.getLogger(__name__)

DUBINS_RADIUS_MARGIN: float = 1.5
"""Default Dubins turn radius = this x ``V^2 / (g tan(mu_max))``: room for wind and for
the inner loop's lag, since a turn flown downwind needs more bank than in still air."""

CONTINUITY_WARN_M: float = 1.0
"""Explicit segments whose ends are further apart than this are logged as a warning."""
CONTINUITY_WARN_RAD: float = math.radians(10.0)
"""Explicit segments whose headings at a joint differ by more than this are logged."""

MissionModel = LineMission | CircleMission | BoxMission | DubinsMission | SegmentsMission


@dataclass(frozen=True)
class MissionPath:
    """A mission as a sequence of segments.

    Attributes
    ----------
    segments : the segments in flying order (at least one)
    loop : True when the last segment is followed by the first again
    kind : the mission type it was built from (``"line"``, ``"circle"``, ...)
    turn_radius_m : radius of the planned turns (box/dubins), else None
    """

    segments: tuple[Segment, ...]
    loop: bool = False
    kind: str = "segments"
    turn_radius_m: float | None = None

    def __post_init__(self) -> None:
        if not self.segments:
            raise ValueError("a mission path needs at least one segment")

    @property
    def length_m(self) -> float:
        """Length of one pass over the segments, m (inf with an endless loiter)."""
        return float(sum(s.length_m for s in self.segments))

    def __len__(self) -> int:
        return len(self.segments)


def build_path(mission_model: MissionModel, airspeed_mps: float, bank_limit_rad: float) -> MissionPath:
    """Build the path of a validated mission model.

    Parameters
    ----------
    mission_model : one of the mission models of :mod:`harness.scenario`
    airspeed_mps : airspeed setpoint, m/s; with ``bank_limit_rad`` it gives the minimum
        still-air turn radius ``V^2 / (g tan(mu_max))``
    bank_limit_rad : bank limit, rad (0 < mu_max < pi/2)

    Returns
    -------
    MissionPath
        line: one :class:`Line` (not looped: complete past ``end_m``);
        circle: one :class:`Arc` with infinite sweep (never complete);
        box: a rounded rectangle, looped, starting with the leg that flies north;
        dubins: the shortest Dubins path through the waypoint poses with radius
        ``turn_radius_m`` or, by default, :data:`DUBINS_RADIUS_MARGIN` (1.5) x the minimum
        turn radius; ``loop`` closes back to the first waypoint;
        segments: the explicit items (degrees converted), ``loop`` as given.

    Raises
    ------
    ValueError
        Non-positive airspeed, a bank limit outside (0, pi/2), a turn radius below the
        minimum turn radius, or a mission type this builder does not know.
    """
    if not (airspeed_mps > 0.0 and math.isfinite(airspeed_mps)):
        raise ValueError(f"airspeed_mps must be finite and > 0, got {airspeed_mps}")
    if not 0.0 < bank_limit_rad < 0.5 * math.pi:
        raise ValueError(f"bank_limit_rad must be in (0, pi/2), got {bank_limit_rad}")
    r_min = min_turn_radius_m(airspeed_mps, bank_limit_rad)
    if isinstance(mission_model, LineMission):
        return MissionPath((Line(tuple(mission_model.start_m), tuple(mission_model.end_m)),), False, "line")
    if isinstance(mission_model, CircleMission):
        _check_radius("mission.radius_m", mission_model.radius_m, r_min)
        arc = Arc(tuple(mission_model.center_m), mission_model.radius_m, direction_sign(mission_model.direction))
        return MissionPath((arc,), False, "circle")
    if isinstance(mission_model, BoxMission):
        _check_radius("mission.turn_radius_m", mission_model.turn_radius_m, r_min)
        return _box(mission_model)
    if isinstance(mission_model, DubinsMission):
        radius = mission_model.turn_radius_m
        if radius is None:
            radius = DUBINS_RADIUS_MARGIN * r_min
        _check_radius("mission.turn_radius_m", radius, r_min)
        return _dubins(mission_model, radius)
    if isinstance(mission_model, SegmentsMission):
        return _segments(mission_model, r_min)
    raise ValueError(f"unknown mission model {type(mission_model).__name__}")


def path_for_scenario(scn: Scenario) -> MissionPath:
    """:func:`build_path` with the scenario's mission, airspeed setpoint and bank limit."""
    if scn.mission is None:
        raise ValueError(f"scenario {scn.name!r} has no mission")
    return build_path(scn.mission, scn.setpoints.airspeed_mps, scn.guidance.bank_limit_rad)


# --------------------------------------------------------------------------- helpers
def _check_radius(field: str, radius_m: float, r_min_m: float) -> None:
    if radius_m < r_min_m - 1e-9:
        raise ValueError(f"{field}: radius {radius_m:g} m is tighter than the minimum turn radius "
                         f"{r_min_m:.2f} m (V^2 / (g tan mu_max))")


def _box(m: BoxMission) -> MissionPath:
    """Rounded rectangle: four legs joined by quarter turns; the first leg flies north.

    Clockwise boxes start on the west side, counter-clockwise ones on the east side. A side
    exactly ``2 turn_radius_m`` long has no straight leg.
    """
    d = direction_sign(m.direction)
    r = m.turn_radius_m
    cn, ce = m.center_m
    hn, he = 0.5 * m.size_m[0] - r, 0.5 * m.size_m[1] - r  # corner centres' offsets
    # corner centres in flying order: the start corner of each leg
    corners = [np.array([cn + a, ce + b]) for a, b in ((-hn, -d * he), (hn, -d * he), (hn, d * he), (-hn, d * he))]
    segments: list[Segment] = []
    for k in range(4):
        heading = d * k * 0.5 * math.pi  # north, then turning in the box's direction
        u = np.array([math.cos(heading), math.sin(heading)])
        a = tangent_point(corners[k], r, d, u)
        c = corners[(k + 1) % 4]
        b = tangent_point(c, r, d, u)
        if math.dist(a, b) > 1e-9:
            segments.append(Line((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
        b_in = math.atan2(b[1] - c[1], b[0] - c[0])
        segments.append(Arc((float(c[0]), float(c[1])), r, d, b_in, 0.5 * math.pi))
    return MissionPath(tuple(segments), True, "box", r)


def _dubins(m: DubinsMission, radius_m: float) -> MissionPath:
    poses = [(float(n), float(e), math.radians(h)) for n, e, h in m.waypoints]
    if m.loop:
        poses.append(poses[0])
    segments: list[Segment] = []
    for i, (a, b) in enumerate(zip(poses, poses[1:])):
        part = dubins_path(a, b, radius_m)
        if not part.segments:
            raise ValueError(f"mission.waypoints: no path between waypoints {i} and {(i + 1) % len(m.waypoints)}")
        log.debug("dubins leg %d: %s, %.1f m", i, part.word, part.length_m)
        segments.extend(part.segments)
    return MissionPath(tuple(segments), m.loop, "dubins", radius_m)


def _segments(m: SegmentsMission, r_min_m: float) -> MissionPath:
    segments: list[Segment] = []
    for i, item in enumerate(m.items):
        if isinstance(item, ArcItem):
            _check_radius(f"mission.items.{i}.radius_m", item.radius_m, r_min_m)
            segments.append(Arc(tuple(item.center_m), item.radius_m, direction_sign(item.direction),
                                math.radians(item.start_deg), math.radians(item.sweep_deg)))
        else:
            segments.append(Line(tuple(item.start_m), tuple(item.end_m)))
    joints = list(zip(range(len(segments) - 1), segments, segments[1:]))
    if m.loop:
        joints.append((len(segments) - 1, segments[-1], segments[0]))
    for i, a, b in joints:
        _warn_discontinuity(i, a, b, len(segments))
    return MissionPath(tuple(segments), m.loop, "segments")


def _warn_discontinuity(i: int, a: Segment, b: Segment, count: int) -> None:
    if isinstance(a, Arc) and not math.isfinite(a.sweep_rad):
        log.warning("mission.items.%d is an endless arc: the items after it are never reached", i)
        return
    pa, pb = a.end_pose(), b.start_pose()
    gap = math.dist(pa[:2], pb[:2])
    kink = abs(wrap_pi(pb[2] - pa[2]))
    j = (i + 1) % count
    if gap > CONTINUITY_WARN_M:
        log.warning("mission.items.%d ends %.1f m from the start of item %d", i, gap, j)
    if kink > CONTINUITY_WARN_RAD:
        log.warning("mission.items.%d ends with a %.0f deg heading change to item %d", i, math.degrees(kink), j)

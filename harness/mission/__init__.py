"""Missions: path geometry, Dubins planning, mission building and the segment tracker."""

from harness.mission.geometry import Arc, Line, PathErrors, Segment

__all__ = ["Arc", "Line", "PathErrors", "Segment"]

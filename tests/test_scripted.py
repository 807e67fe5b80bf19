"""Scripted bank reference: steps, 2-1-1 / doublet / pulse shapes, clamping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.guidance.base import GuidanceInput
from controllers.guidance.scripted import ScriptedGuidance, maneuver_value

A = math.radians(10)


def test_two_one_one_shape():
    t = np.arange(0.0, 6.0, 0.01)
    v = np.array([maneuver_value("2-1-1", 1.0, A, 0.5, x) for x in t])
    assert np.all(v[t < 1.0] == 0) and np.all(v[(t >= 1.0) & (t < 2.0)] == A)
    assert np.all(v[(t >= 2.0) & (t < 2.5)] == -A) and np.all(v[(t >= 2.5) & (t < 3.0)] == A)
    assert np.all(v[t >= 3.0] == 0)
    assert maneuver_value("doublet", 0.0, A, 1.0, 1.5) == -A
    assert maneuver_value("pulse", 0.0, A, 1.0, 0.5) == A


def test_steps_plus_maneuvers_and_clamp():
    g = ScriptedGuidance(math.radians(35), steps=[(2.0, math.radians(30))],
                         maneuvers=[("pulse", 3.0, math.radians(20), 1.0)])
    assert g.reference(1.0) == 0.0 and g.reference(2.5) == pytest.approx(math.radians(30))
    assert g.reference(3.5) == pytest.approx(math.radians(50))
    out = g.step(GuidanceInput(3.5, None, np.zeros(3), None, None))  # type: ignore[arg-type]
    assert out.bank_ref_rad == pytest.approx(math.radians(35))

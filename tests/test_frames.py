"""Conventions of ``docs/conventions.md``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from harness.frames import G_MPS2, cross2, min_turn_radius_m, wind_from_speed_dir, wrap_pi, wrap_pi_array


@given(st.floats(-1e4, 1e4))
def test_wrap_pi_range_and_equivalence(a):
    w = wrap_pi(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9) and math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)
    assert wrap_pi_array(np.array([a]))[0] == pytest.approx(w, abs=1e-12)


def test_cross_product_sign_and_wind_direction():
    assert cross2(1.0, 0.0, 0.0, 1.0) == 1.0  # north x east = +1
    assert wind_from_speed_dir(10.0, 90.0) == (0.0, -10.0)  # from the east blows west
    assert wind_from_speed_dir(5.0, 0.0) == (-5.0, 0.0)  # from the north blows south
    assert min_turn_radius_m(14.0, math.radians(35)) == pytest.approx(14.0**2 / (G_MPS2 * math.tan(math.radians(35))))

"""AircraftState: the fast constructor and the finiteness check."""

from __future__ import annotations

import dataclasses
import math

import pytest

from harness.plant.state import AircraftState

FIELDS = [f.name for f in dataclasses.fields(AircraftState)]


def values(**over: float) -> dict[str, float]:
    v = {name: 0.1 * (i + 1) for i, name in enumerate(FIELDS)}
    v.update(over)
    return v


def test_of_equals_the_dataclass_constructor() -> None:
    a, b = AircraftState(**values()), AircraftState.of(**values())
    assert a == b and hash(a) == hash(b)
    assert dataclasses.replace(b, north_m=5.0).north_m == 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.north_m = 1.0  # type: ignore[misc]


def test_of_requires_every_field_and_no_other() -> None:
    v = values()
    del v["throttle"]
    with pytest.raises(TypeError, match="missing.*throttle"):
        AircraftState.of(**v)
    with pytest.raises(TypeError, match="unknown.*speed"):
        AircraftState.of(**values(speed=1.0))


def test_from_dict_equals_the_constructor_and_checks_the_fields() -> None:
    assert AircraftState.from_dict(values()) == AircraftState(**values())
    v = values()
    del v["north_m"]
    with pytest.raises(TypeError, match="missing.*north_m"):
        AircraftState.from_dict(v)
    assert AircraftState.from_dict(values(), checked=False) == AircraftState(**values())


def test_is_finite_checks_fields_one_by_one_when_their_sum_overflows() -> None:
    big = values(north_m=1e308, east_m=1e308)  # finite fields whose sum is infinite
    assert AircraftState.from_dict(big).is_finite()
    assert not AircraftState.from_dict({**big, "alt_m": math.nan}).is_finite()


@pytest.mark.parametrize("field", ["north_m", "bank_rad", "wind_e_mps", "lateral_accel_mps2"])
def test_is_finite_flags_nan_and_inf(field: str) -> None:
    assert AircraftState.of(**values()).is_finite()
    assert not AircraftState.of(**values(**{field: math.nan})).is_finite()
    assert not AircraftState.of(**values(**{field: math.inf})).is_finite()


def test_is_finite_allows_an_unmodelled_throttle_but_not_an_infinite_one() -> None:
    assert AircraftState.of(**values(throttle=math.nan)).is_finite()
    assert not AircraftState.of(**values(throttle=-math.inf)).is_finite()

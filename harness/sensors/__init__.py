"""Simulated sensors beside the plant: GNSS, airspeed, attitude and IMU samples of the true
state (docs/sensors-and-estimation.md). Guidance never imports this package.

The suite is imported on first use of its names here (it imports numba)."""

from __future__ import annotations

from typing import Any

__all__ = ["GnssFix", "SensorSample", "SensorSuite"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from harness.sensors import suite

        return getattr(suite, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

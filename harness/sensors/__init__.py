"""Simulated sensors beside the plant: GNSS, airspeed, attitude and IMU samples of the true
state (docs/sensors-and-estimation.md). Guidance never imports this package."""

from harness.sensors.suite import GnssFix, SensorSample, SensorSuite

__all__ = ["GnssFix", "SensorSample", "SensorSuite"]

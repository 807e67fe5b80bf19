"""Physical limits a scenario must respect, checked at load time (no JSBSim needed).

A scenario that asks for something no run can honour is bad input (exit 2, nothing
written), not a run that fails later:

- airspeeds (``initial.airspeed_mps``, ``setpoints.airspeed_mps``) within the aircraft's
  envelope, ``aircraft/<name>/envelope.yaml``: ``stall_airspeed_mps`` (the lowest airspeed
  that trims level flight) to ``max_airspeed_mps`` (the highest). An aircraft folder
  without the file is not checked;
- altitudes (``initial.alt_m``, ``setpoints.alt_m``) at least :data:`MIN_ALT_M` above home
  (the run loop counts 0.5 m as hitting the ground; below this clearance the altitude
  loop's transients alone would reach it);
- ``duration_s`` at most :data:`MAX_DURATION_S` (a day of simulated flight; the loop's
  step count and the run log must stay finite).

A state the envelope admits can still fail JSBSim's trim (the CLI trims before it
creates anything, see :func:`harness.preflight.check_trim`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from harness.resources import AircraftFileError, aircraft_dir, read_aircraft_yaml

#: Lowest initial altitude and altitude setpoint, m above home.
MIN_ALT_M: float = 10.0
#: Longest simulated flight a scenario may ask for, s (24 h).
MAX_DURATION_S: float = 86400.0
ENVELOPE_FILE = "envelope.yaml"


@dataclass(frozen=True)
class Envelope:
    """Level-flight airspeed range of an aircraft, m/s (true airspeed)."""

    stall_airspeed_mps: float = 0.0
    max_airspeed_mps: float = math.inf

    def airspeed_problem(self, airspeed_mps: float) -> str | None:
        """Why ``airspeed_mps`` is outside the envelope, or None."""
        if airspeed_mps < self.stall_airspeed_mps:
            return (f"{airspeed_mps:g} m/s is below the aircraft's stall speed "
                    f"{self.stall_airspeed_mps:g} m/s (it cannot fly level)")
        if airspeed_mps > self.max_airspeed_mps:
            return (f"{airspeed_mps:g} m/s is above the aircraft's maximum level-flight airspeed "
                    f"{self.max_airspeed_mps:g} m/s")
        return None


@lru_cache(maxsize=16)
def load_envelope(aircraft: str) -> Envelope:
    """The aircraft folder's ``envelope.yaml`` (a shipped name or a folder path, see
    :func:`harness.resources.aircraft_dir`); an unbounded :class:`Envelope` when absent.
    A file that is not YAML, or lacks a positive ``stall_airspeed_mps`` or
    ``max_airspeed_mps``, raises :class:`harness.resources.AircraftFileError`."""
    path = aircraft_dir(aircraft) / ENVELOPE_FILE
    if not path.is_file():
        return Envelope()
    doc = read_aircraft_yaml(path)
    limits = []
    for key in ("stall_airspeed_mps", "max_airspeed_mps"):
        value = doc.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise AircraftFileError(f"{path}: {key}: expected a positive airspeed in m/s (got {value!r})")
        limits.append(float(value))
    return Envelope(stall_airspeed_mps=limits[0], max_airspeed_mps=limits[1])


def altitude_problem(alt_m: float) -> str | None:
    """Why ``alt_m`` (m above home) is too low to fly at, or None."""
    if alt_m < MIN_ALT_M:
        return f"{alt_m:g} m is below the minimum clearance of {MIN_ALT_M:g} m above home"
    return None

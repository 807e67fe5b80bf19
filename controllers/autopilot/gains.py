"""Autopilot gains as data: read from ``aircraft/<aircraft>/autopilot.yaml``.

Names follow PX4's parameters (``FW_R_TC`` -> ``roll.time_constant_s`` ...); the values
are tuned for our JSBSim Techpod, not copied from PX4 (PX4 ``src/lib/tecs``, ``fw_att_control``, ``fw_rate_control``).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from harness.resources import AircraftFileError, aircraft_dir, read_aircraft_yaml


class _Gains(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RateLoopGains(_Gains):
    """PX4 rate-controller form: ``u = sp FF s + (sp - rate) P s^2 + I``."""

    p: float = Field(ge=0)
    i: float = Field(ge=0)
    ff: float = Field(ge=0)
    i_max: float = Field(ge=0)
    rate_max_dps: float = Field(gt=0)


class AttitudeAxisGains(_Gains):
    """Angle loop (time constant) feeding a rate loop."""

    time_constant_s: float = Field(gt=0)
    rate: RateLoopGains


class YawGains(_Gains):
    """Turn coordination: yaw-rate loop plus lateral-acceleration centring."""

    rate: RateLoopGains
    lat_accel_p: float = Field(ge=0)
    lat_accel_i: float = Field(ge=0)
    lat_accel_i_max: float = Field(ge=0)
    aileron_to_rudder: float = 0.0


class TecsGains(_Gains):
    """Total-energy control (PX4 TECS form, ``src/lib/tecs/TECS.cpp``)."""

    alt_time_constant_s: float = Field(gt=0)
    speed_time_constant_s: float = Field(gt=0)
    climb_max_mps: float = Field(gt=0)
    sink_max_mps: float = Field(gt=0)
    throttle_min: float = Field(ge=0, le=1)
    throttle_max: float = Field(ge=0, le=1)
    throttle_time_constant_s: float = Field(gt=0)
    throttle_damping: float = Field(ge=0)
    throttle_integrator: float = Field(ge=0)
    pitch_damping: float = Field(ge=0)
    pitch_integrator: float = Field(ge=0)
    pitch_ff: float = Field(ge=0)
    pitch_min_deg: float
    pitch_max_deg: float
    speed_weight: float = Field(ge=0, le=2)
    roll_throttle_comp: float = Field(ge=0)
    ste_rate_per_throttle: float = Field(gt=0)
    airspeed_min_mps: float = Field(gt=0)


class AutopilotGains(_Gains):
    """All inner-loop gains of one aircraft."""

    trim_airspeed_mps: float = Field(gt=0)
    stall_airspeed_mps: float = Field(gt=0)
    bank_rate_limit_dps: float = Field(gt=0)
    roll: AttitudeAxisGains
    pitch: AttitudeAxisGains
    yaw: YawGains
    tecs: TecsGains


def load_gains(aircraft: str = "techpod", path: Path | None = None) -> AutopilotGains:
    """Read and validate ``<aircraft folder>/autopilot.yaml`` (or ``path``).

    ``aircraft`` is a shipped aircraft name or a path to an aircraft folder
    (:func:`harness.resources.aircraft_dir`). A file that is not YAML or not valid gains
    raises :class:`harness.resources.AircraftFileError` naming the file and the key.
    """
    path = Path(path) if path is not None else aircraft_dir(aircraft) / "autopilot.yaml"
    try:
        return AutopilotGains.model_validate(read_aircraft_yaml(path))
    except ValidationError as e:
        err = e.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        raise AircraftFileError(f"{path}: {where}: {err['msg']}") from None

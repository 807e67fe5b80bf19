"""Scenario files (``docs/scenario-format.md``): schema, loading, ``--set`` overrides, validation.

A scenario is YAML read with a safe loader and validated by pydantic models that reject
unknown keys. Angles may be given in degrees in the file (``*_deg`` keys); the models
keep the file's keys (so the resolved scenario reloads) and expose ``*_rad`` properties.
Every error is raised as :class:`ScenarioError` naming the file and the field path.
A field's description is the docstring under it (``use_attribute_docstrings``); the
generated ``docs/scenario-format.md`` and the JSON Schema of ``harness schema`` show it.
"""

from __future__ import annotations

import functools
import math
import re
import types
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union, get_args, get_origin

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from harness import SCENARIO_ROOT
from harness.atomic import write_text_atomic
from harness.envelope import MAX_DURATION_S, altitude_problem, load_envelope
from harness.frames import min_turn_radius_m, wind_from_speed_dir
from harness.guidance_gains import FILLED_KEY, TUNABLE, GainsFileError, gains_source, resolve_gains, tunable_settings
from harness.guidance_laws import PLUGIN_SECTIONS, extend_guidance_settings
from harness.resources import (
    AircraftFileError,
    UniqueKeySafeLoader,
    aircraft_dir,
    aircraft_problem,
    anchor_aircraft_path,
    is_aircraft_name,
    named_file,
    read_aircraft_yaml,
    shipped_scenarios,
)


class ScenarioError(ValueError):
    """A scenario that cannot be flown: names the file and the field path."""

    def __init__(self, source: str, field: str, message: str) -> None:
        self.source = source
        self.field = field
        self.message = message
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {message}")


def _member_types(tp: Any) -> set[Any]:
    """The types a field annotation admits: ``Annotated`` unwrapped, unions split, a
    ``Literal`` as the types of its values."""
    origin, args = get_origin(tp), get_args(tp)
    if origin is Annotated:
        return _member_types(args[0])
    if origin in (Union, types.UnionType):
        return set().union(*(_member_types(a) for a in args))
    if origin is Literal:
        return {type(a) for a in args}
    return {tp}


def _misplaced_bool(tp: Any, value: Any) -> bool:
    """Whether ``value`` is, or a list ``value`` holds, a boolean where the annotation ``tp``
    wants a number and no boolean."""
    if isinstance(value, bool):
        kinds = _member_types(tp)
        return bool(kinds & {float, int}) and not kinds & {bool, Any}
    if isinstance(value, (list, tuple)):
        for member in _member_types(tp):
            origin, args = get_origin(member), get_args(member)
            if origin is tuple and args and args[-1] is not Ellipsis:
                if any(_misplaced_bool(a, v) for a, v in zip(args, value)):
                    return True
            elif origin in (list, tuple) and args and any(_misplaced_bool(args[0], v) for v in value):
                return True
    return False


class _BoolForNumber(ValueError):
    """A boolean given for the key ``key`` of a model whose field wants a number."""

    def __init__(self, key: str, value: Any) -> None:
        self.key, self.value = key, value
        super().__init__("expected a number, not a boolean (YAML reads true/false, yes/no, on/off as booleans)")


class NoBoolForNumbers(BaseModel):
    """Base of the models of scenario and campaign files: a boolean is no number."""

    @model_validator(mode="before")
    @classmethod
    def _no_bool_for_numbers(cls, data: Any) -> Any:
        """Refuse a YAML boolean (``true``, ``yes``, ``on``, ...) for a number: pydantic would
        take it as 1 or 0 (``bank_deg: yes`` flying 1 deg)."""
        if isinstance(data, dict):
            fields = cls.model_fields
            for key, value in data.items():
                if isinstance(value, (bool, list, tuple)) and key in fields \
                        and _misplaced_bool(fields[key].annotation, value):
                    raise _BoolForNumber(key, value)
        return data


class _Model(NoBoolForNumbers):
    model_config = ConfigDict(extra="forbid", validate_assignment=False, use_attribute_docstrings=True,
                              allow_inf_nan=False)


#: Largest horizontal coordinate, m from home: the local flat-earth frame of the plant
#: is meant for a few kilometres, and larger numbers only overflow the geometry.
MAX_COORD_M: float = 1e6
Coord = Annotated[float, Field(ge=-MAX_COORD_M, le=MAX_COORD_M)]
Vec2 = tuple[Coord, Coord]
PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


# --------------------------------------------------------------------------- aircraft
class RollModel(_Model):
    """Closed-loop roll model ``mu_ddot = b0 mu_r - a1 mu_dot - a0 mu`` (1/s^2, 1/s, 1/s^2)."""

    b0: PosFloat = 13.48
    """Input gain on the bank reference, 1/s^2."""
    a1: PosFloat = 6.577
    """Damping coefficient on the roll rate, 1/s."""
    a0: PosFloat = 13.97
    """Stiffness coefficient on the bank angle, 1/s^2."""

    @property
    def omega_n_rps(self) -> float:
        return math.sqrt(self.a0)

    @property
    def zeta(self) -> float:
        return self.a1 / (2.0 * math.sqrt(self.a0))

    @property
    def dc_gain(self) -> float:
        return self.b0 / self.a0


class Initial(_Model):
    """Initial condition: position (NED, altitude up), airspeed, air-relative heading, bank."""

    north_m: Coord = 0.0
    """Start position north of home, m (local NED)."""
    east_m: Coord = 0.0
    """Start position east of home, m (local NED)."""
    alt_m: float = 100.0
    """Start altitude above home, m (positive up)."""
    airspeed_mps: PosFloat = 14.0
    """Start true airspeed, m/s (the plant is trimmed there in level or banked flight)."""
    heading_deg: float = 0.0
    """Start air-relative heading, deg clockwise from north."""
    bank_deg: Annotated[float, Field(ge=-60, le=60)] = 0.0
    """Start bank angle, deg (positive right wing down)."""

    @property
    def heading_rad(self) -> float:
        return math.radians(self.heading_deg)

    @property
    def bank_rad(self) -> float:
        return math.radians(self.bank_deg)


class Setpoints(_Model):
    """Airspeed and altitude held by TECS."""

    airspeed_mps: Annotated[float, Field(gt=5, le=40)] = 14.0
    """True airspeed held by TECS, m/s; also the airspeed the guidance laws plan with (NPFG's nominal airspeed;
    TECS holds NPFG's airspeed reference instead, within the aircraft's envelope)."""
    alt_m: float = 100.0
    """Altitude above home held by TECS, m (positive up)."""


# --------------------------------------------------------------------------- wind
class SteadyWind(_Model):
    """Steady wind, either as NED vector (blowing toward) or ``speed_mps`` + ``from_deg``."""

    north_mps: Optional[float] = None
    """Air-mass velocity toward north, m/s (not set: 0)."""
    east_mps: Optional[float] = None
    """Air-mass velocity toward east, m/s (not set: 0)."""
    down_mps: Optional[float] = None
    """Air-mass velocity downward, m/s (not set: 0); usable with either form."""
    speed_mps: Optional[NonNegFloat] = None
    """Wind speed, m/s; with `from_deg`, instead of `north_mps`/`east_mps`."""
    from_deg: Optional[float] = None
    """Direction the wind blows FROM, deg clockwise from north (meteorological: 90 is an east wind, blowing
    toward the west)."""

    @model_validator(mode="after")
    def _one_form(self) -> SteadyWind:
        vec = any(v is not None for v in (self.north_mps, self.east_mps))
        met = any(v is not None for v in (self.speed_mps, self.from_deg))
        if vec and met:
            raise ValueError("give either north_mps/east_mps or speed_mps/from_deg, not both")
        if met and (self.speed_mps is None or self.from_deg is None):
            raise ValueError("speed_mps and from_deg go together")
        return self

    def ned_mps(self) -> tuple[float, float, float]:
        """Air-mass velocity ``(n, e, d)``, blowing toward, m/s."""
        d = self.down_mps or 0.0
        if self.speed_mps is not None:
            n, e = wind_from_speed_dir(self.speed_mps, self.from_deg)  # type: ignore[arg-type]
            return (n, e, d)
        return (self.north_mps or 0.0, self.east_mps or 0.0, d)


class Turbulence(_Model):
    """JSBSim turbulence: MIL-spec Dryden or Tustin, with a severity."""

    model: Literal["dryden", "tustin"] = "dryden"
    """JSBSim turbulence model: MIL-spec Dryden or Tustin (JSBSim plant only; the kinematic plant
    ignores it)."""
    severity: Literal["light", "moderate", "severe"] = "light"
    """MIL-spec severity; sets the wind at 20 ft that scales the turbulence (light 7.7, moderate 15.4,
    severe 23.1 m/s)."""
    wind_at_20ft_mps: Optional[NonNegFloat] = None
    """Overrides the severity's wind at 20 ft above ground, m/s."""


class Gust(_Model):
    """1-cosine gust: wind rises to the vector and back over ``duration_s``."""

    start_s: NonNegFloat
    """Time the gust begins, s of simulated time."""
    duration_s: PosFloat
    """Length of the 1-cosine rise and fall, s."""
    north_mps: float = 0.0
    """Peak gust velocity toward north, m/s (added to the steady wind)."""
    east_mps: float = 0.0
    """Peak gust velocity toward east, m/s."""
    down_mps: float = 0.0
    """Peak gust velocity downward, m/s."""


class WindChange(_Model):
    """A scheduled change of the steady wind at ``at_s``."""

    at_s: NonNegFloat
    """Time the new steady wind takes over (a step), s; entries in increasing order."""
    steady: SteadyWind
    """The steady wind from `at_s` on (same forms as `wind.steady`)."""


class Wind(_Model):
    """The wind field: steady wind, optional turbulence, 1-cosine gusts and scheduled changes,
    summed. Wind is the air-mass velocity (NED, the direction it blows toward)."""

    steady: SteadyWind = Field(default_factory=lambda: SteadyWind(north_mps=0.0, east_mps=0.0, down_mps=0.0))
    """Steady wind at the start (default: still air)."""
    turbulence: Optional[Turbulence] = None
    """Seeded JSBSim turbulence on top of the steady wind (not set: none)."""
    gusts: list[Gust] = Field(default_factory=list)
    """1-cosine gusts added on top of the steady wind."""
    schedule: list[WindChange] = Field(default_factory=list)
    """Step changes of the steady wind during the run."""

    @field_validator("schedule")
    @classmethod
    def _sorted(cls, v: list[WindChange]) -> list[WindChange]:
        times = [c.at_s for c in v]
        if times != sorted(times):
            raise ValueError("schedule entries must be in increasing at_s")
        return v


# --------------------------------------------------------------------------- missions
Direction = Literal["cw", "ccw"]


class LineMission(_Model):
    type: Literal["line"]
    """A straight line from `start_m` to `end_m`; the mission is complete once the aircraft passes `end_m`."""
    start_m: Vec2
    """Start point `[north, east]`, m."""
    end_m: Vec2
    """End point `[north, east]`, m (distinct from `start_m`)."""

    @model_validator(mode="after")
    def _length(self) -> LineMission:
        if math.dist(self.start_m, self.end_m) < 1e-6:
            raise ValueError("start_m and end_m coincide: zero-length line")
        return self


class CircleMission(_Model):
    type: Literal["circle"]
    """An endless loiter (never complete; the run lasts `duration_s`)."""
    center_m: Vec2 = (0.0, 0.0)
    """Centre `[north, east]`, m."""
    radius_m: PosFloat
    """Radius, m; at least the still-air minimum turn radius V^2/(g tan(bank_limit)) at the airspeed
    setpoint."""
    direction: Direction = "cw"
    """Sense of the loiter seen from above, north up: `cw` clockwise (right turns), `ccw` counter-
    clockwise."""


class BoxMission(_Model):
    type: Literal["box"]
    """A rounded rectangle flown in a loop: four legs joined by quarter turns; the first leg flies north
    (clockwise boxes start on the west side, counter-clockwise ones on the east side)."""
    center_m: Vec2 = (0.0, 0.0)
    """Centre `[north, east]`, m."""
    size_m: tuple[PosFloat, PosFloat]
    """Outer size `[length north-south, width east-west]`, m."""
    turn_radius_m: PosFloat
    """Corner radius, m; at most half the shorter side and at least the minimum turn radius."""
    direction: Direction = "cw"
    """Sense of the loop seen from above: `cw` or `ccw`."""

    @model_validator(mode="after")
    def _fits(self) -> BoxMission:
        if 2.0 * self.turn_radius_m > min(self.size_m) + 1e-9:
            raise ValueError("turn_radius_m must be at most half the shorter side of size_m")
        return self


class DubinsMission(_Model):
    type: Literal["dubins"]
    """The shortest Dubins path (turn-straight-turn words) through a sequence of waypoint poses."""
    waypoints: list[tuple[Coord, Coord, float]] = Field(min_length=2)
    """Poses `[north_m, east_m, heading_deg]`; heading clockwise from north; consecutive positions
    distinct."""
    turn_radius_m: Optional[PosFloat] = None
    """Radius of every turn, m (not set: 1.5 x the still-air minimum turn radius at the airspeed setpoint
    and bank limit)."""
    loop: bool = False
    """Close the path back to the first waypoint and fly it again."""

    @model_validator(mode="after")
    def _distinct(self) -> DubinsMission:
        wps = self.waypoints + ([self.waypoints[0]] if self.loop else [])
        for i in range(len(wps) - 1):
            if math.dist(wps[i][:2], wps[i + 1][:2]) < 1e-6:
                raise ValueError(f"waypoints {i} and {(i + 1) % len(self.waypoints)} are at the same position")
        return self


#: A line item of a ``segments`` mission has the same form as a ``line`` mission.
LineItem = LineMission


class ArcItem(_Model):
    type: Literal["arc"]
    """A circular arc."""
    center_m: Vec2
    """Centre `[north, east]`, m."""
    radius_m: PosFloat
    """Radius, m (at least the minimum turn radius)."""
    direction: Direction = "cw"
    """Sense seen from above: `cw` or `ccw`."""
    start_deg: float = 0.0
    """Bearing of the arc's start point seen from its centre, deg clockwise from north."""
    sweep_deg: PosFloat
    """Angle swept from the start point in `direction`, deg."""


class SegmentsMission(_Model):
    type: Literal["segments"]
    """An explicit sequence of lines and arcs, flown in order (joints further apart than 1 m or 10 deg are
    logged as a warning)."""
    items: list[Annotated[Union[LineItem, ArcItem], Field(discriminator="type")]] = Field(min_length=1)
    """The segments: `{type: line, start_m, end_m}` or `{type: arc, center_m, radius_m, direction,
    start_deg, sweep_deg}`."""
    loop: bool = False
    """Fly the sequence again after the last item (else the mission is complete after it)."""


Mission = Annotated[
    Union[LineMission, CircleMission, BoxMission, DubinsMission, SegmentsMission],
    Field(discriminator="type"),
]


def fill_from_preset(data: Any, preset_key: str, presets: dict[str, dict[str, dict[str, Any]]],
                     default: str) -> Any:
    """A raw mapping with every section of its named preset filled in (``before`` validation).

    ``presets[name]`` maps section key -> that section's values; the keys a file gives under
    a section override the preset's. A bad preset name, or a section that is not a mapping,
    is passed through unchanged for field validation to report.
    """
    if not isinstance(data, dict):
        return data
    preset = data.get(preset_key, default)
    base = presets.get(preset) if isinstance(preset, str) else None
    if base is None:
        return data
    out = dict(data)
    for key, values in base.items():
        given = data.get(key)
        if given is None or isinstance(given, dict):
            out[key] = {**values, **(given or {})}
    return out


# --------------------------------------------------------------------------- sensors and estimation
class GnssSensor(_Model):
    """Simulated GNSS receiver: position and velocity fixes, delivered ``latency_s`` late.

    Position error = white noise (``pos_sigma_m`` per axis) + a slowly varying first-order
    Gauss-Markov part (stationary standard deviation ``pos_drift_sigma_m`` per axis, time
    constant ``pos_drift_tau_s``); velocity error = white noise ``vel_sigma_mps`` per axis.
    """

    rate_hz: Annotated[float, Field(gt=0, le=120)] = 5.0
    """Fix rate, Hz."""
    pos_sigma_m: NonNegFloat = 0.5
    """White position noise per horizontal axis, m (standard deviation)."""
    vel_sigma_mps: NonNegFloat = 0.15
    """White velocity noise per axis, m/s (standard deviation)."""
    pos_drift_sigma_m: NonNegFloat = 0.21
    """Stationary standard deviation of the slowly drifting (Gauss-Markov) position error per axis, m."""
    pos_drift_tau_s: PosFloat = 1100.0
    """Time constant of the drifting position error, s."""
    latency_s: Annotated[float, Field(ge=0, le=2.0)] = 0.1
    """Age of a fix when it arrives, s."""


class AirspeedSensor(_Model):
    """Simulated airspeed sensor: ``measured = scale * true airspeed + white noise``."""

    sigma_mps: NonNegFloat = 0.3
    """White airspeed noise, m/s (standard deviation)."""
    scale: Annotated[float, Field(gt=0.5, lt=1.5)] = 1.0
    """Calibration factor on the true airspeed (1: calibrated; 1.05 reads 5 % high)."""


class AttitudeSensor(_Model):
    """Attitude seen by guidance: the autopilot's attitude estimate with its errors.

    Roll/pitch errors (``sigma_deg``) and the yaw error (``heading_sigma_deg``) are
    first-order Gauss-Markov processes with time constant ``error_tau_s`` (an estimate
    that integrates gyros is smooth; its error wanders slowly), stationary standard
    deviations as given; ``error_tau_s: 0`` makes them white. The Euler roll rate carries
    white noise ``rate_sigma_dps``.
    """

    sigma_deg: NonNegFloat = 0.3
    """Error of the roll and pitch angles guidance sees, deg (stationary standard deviation)."""
    heading_sigma_deg: NonNegFloat = 1.0
    """Error of the yaw (heading) angle, deg (stationary standard deviation)."""
    rate_sigma_dps: NonNegFloat = 0.5
    """White noise on the Euler roll rate, deg/s."""
    error_tau_s: NonNegFloat = 10.0
    """Time constant of the roll, pitch and yaw errors (first-order Gauss-Markov), s; 0: white noise."""


class ImuSensor(_Model):
    """Accelerometer as the navigation filter uses it: white noise on the mean NED
    acceleration over one guidance interval (m/s^2 per axis)."""

    accel_sigma_mps2: NonNegFloat = 0.35
    """White noise on the mean NED acceleration over one guidance interval, m/s^2 per axis."""


def field_defaults(model: type[BaseModel]) -> dict[str, Any]:
    """The field defaults of a pydantic model class, by field name (fields with a default only)."""
    return {name: f.default for name, f in model.model_fields.items() if not f.is_required()}


#: Sensor presets (``sensors.preset``); per-sensor keys override single entries. The
#: ``typical`` numbers are the sensor models' field defaults (their sources are in
#: docs/sensors-and-estimation.md).
SENSOR_PRESETS: dict[str, dict[str, dict[str, float]]] = {
    "ideal": {
        "gnss": dict(rate_hz=20.0, pos_sigma_m=0.0, vel_sigma_mps=0.0, pos_drift_sigma_m=0.0,
                     pos_drift_tau_s=1100.0, latency_s=0.0),
        "airspeed": dict(sigma_mps=0.0, scale=1.0),
        "attitude": dict(sigma_deg=0.0, heading_sigma_deg=0.0, rate_sigma_dps=0.0, error_tau_s=10.0),
        "imu": dict(accel_sigma_mps2=0.0),
    },
    "typical": {
        "gnss": field_defaults(GnssSensor),
        "airspeed": field_defaults(AirspeedSensor),
        "attitude": field_defaults(AttitudeSensor),
        "imu": field_defaults(ImuSensor),
    },
}
DEFAULT_SENSOR_PRESET = "typical"


class SensorSettings(_Model):
    """Simulated sensors (used under ``knowledge: estimated``).

    The sensors start from ``preset`` (``ideal``: no noise, no delay; ``typical``:
    PX4-class numbers); keys given under ``gnss``/``airspeed``/``attitude``/``imu``
    override single entries. The resolved scenario records every number.
    """

    preset: Literal["ideal", "typical"] = DEFAULT_SENSOR_PRESET
    """Starting set of sensor numbers: `ideal` (no noise, no delay) or `typical` (PX4-class)."""
    gnss: GnssSensor = Field(default_factory=lambda: GnssSensor(**SENSOR_PRESETS[DEFAULT_SENSOR_PRESET]["gnss"]))
    """GNSS receiver (overrides the preset's entries)."""
    airspeed: AirspeedSensor = Field(
        default_factory=lambda: AirspeedSensor(**SENSOR_PRESETS[DEFAULT_SENSOR_PRESET]["airspeed"]))
    """Airspeed sensor (overrides the preset's entries)."""
    attitude: AttitudeSensor = Field(
        default_factory=lambda: AttitudeSensor(**SENSOR_PRESETS[DEFAULT_SENSOR_PRESET]["attitude"]))
    """Attitude as guidance sees it (overrides the preset's entries)."""
    imu: ImuSensor = Field(default_factory=lambda: ImuSensor(**SENSOR_PRESETS[DEFAULT_SENSOR_PRESET]["imu"]))
    """Accelerometer as the navigation filter uses it (overrides the preset's entries)."""

    @model_validator(mode="before")
    @classmethod
    def _from_preset(cls, data: Any) -> Any:
        """Fill every sensor from the preset, then apply the keys the file gives."""
        return fill_from_preset(data, "preset", SENSOR_PRESETS, DEFAULT_SENSOR_PRESET)


class NavigationSettings(_Model):
    """Navigation filter tuning (position/velocity Kalman filter fed by IMU and GNSS)."""

    accel_noise_mps2: PosFloat = 0.5
    """Acceleration noise the position/velocity filter assumes, m/s^2."""


class WindEstimatorSettings(_Model):
    """Wind EKF tuning: states ``[w_n, w_e, airspeed scale]`` (PX4 airspeed selector form)."""

    wind_nsd_mps2: PosFloat = 0.5
    """Process noise density of the wind states, m/s^2/sqrt(Hz) (how fast the estimate may follow a change)."""
    scale_nsd: PosFloat = 1e-4
    """Process noise density of the airspeed-scale state."""
    airspeed_noise_mps: PosFloat = 1.0
    """Airspeed measurement noise the filter assumes, m/s."""
    sideslip_noise_rad: PosFloat = 0.15
    """Sideslip pseudo-measurement noise the filter assumes, rad."""
    rate_hz: Optional[PosFloat] = None
    """How often the filter runs, Hz: unset, at every guidance call (the harness default, the
    noises above are tuned for it); `10` is PX4's airspeed selector schedule (every 100 ms),
    the estimate held in between."""


class EstimationSettings(_Model):
    """State and wind estimation, and the injected wind error for robustness studies.

    ``wind_error_ne_mps`` is added to the wind that guidance receives, under either
    knowledge mode (m/s, NED, blowing toward).
    """

    wind_error_ne_mps: Vec2 = (0.0, 0.0)
    """Constant error `[north, east]` added to the wind guidance receives, m/s (blowing toward), in either
    knowledge mode."""
    navigation: NavigationSettings = Field(default_factory=NavigationSettings)
    """Navigation filter tuning."""
    wind: WindEstimatorSettings = Field(default_factory=WindEstimatorSettings)
    """Wind estimator tuning."""


# --------------------------------------------------------------------------- guidance
class FilledGains(_Model):
    """What `guidance.baseline_gains` filled in: the source and the value of each key it filled."""

    source: Literal["tuned", "px4"]
    """Where the values came from: `tuned` (the aircraft's `guidance.yaml`) or `px4` (PX4's defaults)."""
    period_s: Optional[float] = None
    """The `period_s` filled in, s (not set: the scenario gave it)."""
    damping: Optional[float] = None
    """The `damping` filled in (not set: the scenario gave it)."""

    @model_validator(mode="after")
    def _some_value(self) -> FilledGains:
        if self.period_s is None and self.damping is None:
            raise ValueError("records no value: give period_s and/or damping, or leave filled out")
        return self


class FilledNmpcGains(_Model):
    """What `guidance.baseline_gains` filled in for the NMPC: the source and the value of each key it filled."""

    source: Literal["tuned", "px4"]
    """Where the values came from: `tuned` (the aircraft's `guidance.yaml`) or `px4` (the untuned `NmpcSettings`
    defaults, the reference of `harness tune nmpc`)."""
    tracking_weight_scale: Optional[float] = None
    """The `tracking_weight_scale` filled in (not set: the scenario gave it)."""
    disturbance_tau_s: Optional[float] = None
    """The `disturbance_tau_s` filled in, s (not set: the scenario gave it)."""

    @model_validator(mode="after")
    def _some_value(self) -> FilledNmpcGains:
        if self.tracking_weight_scale is None and self.disturbance_tau_s is None:
            raise ValueError("records no value: give tracking_weight_scale and/or disturbance_tau_s, or leave "
                             "filled out")
        return self


class _TunableSettings(_Model):
    """Settings of a baseline law whose period and damping `guidance.baseline_gains` fills in."""

    filled: Optional[FilledGains] = None
    """Written in a resolved `scenario.yaml` (a run directory's): which of `period_s`/`damping` were filled
    in from `guidance.baseline_gains`, from where, and their values. Read again (both keys set beside it),
    a key still equal to its recorded value keeps the recorded source, so a re-flight reports the run's
    `guidance_gains.source`; a key changed since counts as the scenario's. Leave it out of your own files
    (docs/tuning.md)."""


class L1Settings(_TunableSettings):
    """PX4 L1 guidance parameters. A key not set here comes from `guidance.baseline_gains`: the
    aircraft's tuned `guidance.yaml` (default) or PX4's default shown (docs/tuning.md)."""

    period_s: PosFloat = 20.0
    """L1 period, s (PX4 `FW_L1_PERIOD`, default 20): larger is smoother and slower to converge. Not set:
    from `guidance.baseline_gains`."""
    damping: Annotated[float, Field(gt=0, le=2)] = 0.75
    """L1 damping ratio (PX4 `FW_L1_DAMPING`, default 0.75). Not set: from `guidance.baseline_gains`."""


class NpfgSettings(_TunableSettings):
    """PX4 NPFG guidance parameters (PX4's names and defaults; `docs/guidance.md`). The nominal
    airspeed is `setpoints.airspeed_mps`, the maximum the aircraft's `envelope.yaml`. `period_s` and
    `damping`, when not set here, come from `guidance.baseline_gains` (docs/tuning.md)."""

    period_s: Annotated[float, Field(ge=1, le=100)] = 10.0
    """Nominal period, s (PX4 `NPFG_PERIOD`, default 10): larger is smoother and slower to converge. Not
    set: from `guidance.baseline_gains`."""
    damping: Annotated[float, Field(ge=0.1, le=1)] = 0.7
    """Damping ratio (PX4 `NPFG_DAMPING`, default 0.7). Not set: from `guidance.baseline_gains`."""
    roll_time_const_s: Annotated[float, Field(ge=0, le=2)] = 0.5
    """Roll response time constant, s (PX4 `NPFG_ROLL_TC`), for the period's lower bound; 0 disables the
    period bounds."""
    period_safety_factor: Annotated[float, Field(ge=1, le=10)] = 1.5
    """Factor on the lower period bounds (PX4 `NPFG_PERIOD_SF`; 1 bounds at marginal stability)."""
    period_lb: bool = True
    """Lower-bound the period from the roll time constant (PX4 `NPFG_LB_PERIOD`)."""
    period_ub: bool = True
    """Upper-bound the period on curved paths in wind for track keeping (PX4 `NPFG_UB_PERIOD`; only with
    `period_lb`)."""
    track_keeping: bool = True
    """In wind the aircraft cannot hold the bearing against, raise the ground speed demand to get back to
    the track (PX4 `NPFG_TRACK_KEEP`)."""
    min_groundspeed: bool = True
    """Raise the airspeed reference to hold `min_groundspeed_mps` forward (PX4 `NPFG_EN_MIN_GSP`)."""
    wind_excess_regulation: bool = True
    """Allow airspeed increments above the setpoint at all (PX4 `NPFG_WIND_REG`); off: always the setpoint
    airspeed, the other excess-wind options then do nothing."""
    min_groundspeed_mps: Annotated[float, Field(ge=0, le=40)] = 5.0
    """Minimum forward ground speed, m/s (PX4 `FW_GND_SPD_MIN`)."""
    track_keeping_groundspeed_max_mps: Annotated[float, Field(ge=0, le=10)] = 5.0
    """Largest track-keeping ground speed demand, m/s, reached at half the track-error bound (PX4
    `NPFG_GSP_MAX_TK`)."""
    switch_distance_multiplier: Annotated[float, Field(ge=0.1, le=1)] = 0.32
    """Times the track-error bound: behind a line's start and further from it than this, fly straight at
    the start (PX4 `NPFG_SW_DST_MLT`)."""


NMPC_WEIGHT_PRESETS: dict[str, dict[str, float]] = {
    # tstastny/ACADOscripts, nmptc_dubins_2D_coursefield_O2/sim_nmptc.m: the simulation
    # script of the paper's study, Q_output = QN_output = [0.1 10 0 0 0.1 0.01 10] over
    # [e_t, e_chi, int e_t, int e_chi, mu, mu_dot, mu_r], Q_prev = 100 (i/N - 1)^2.
    "acado_sim": dict(e_t=0.1, e_chi=10.0, mu=0.1, q_mu=0.01, mu_r=10.0, plan_change=100.0,
                      e_t_terminal=0.1, e_chi_terminal=10.0, mu_terminal=0.1,
                      q_mu_terminal=0.01),
    # The paper's printed simulation table (seed): Q = diag(0.01, 1, 0.1, 0.01, 100),
    # R = 10, P = diag(0.1, 10, 0, 0.01, 0).
    "paper_table": dict(e_t=0.01, e_chi=1.0, mu=0.1, q_mu=0.01, mu_r=10.0, plan_change=100.0,
                        e_t_terminal=0.1, e_chi_terminal=10.0, mu_terminal=0.0,
                        q_mu_terminal=0.01),
    # The paper's printed flight-test table: Q = P = diag(0.01, 10, 0.1, 0.01, 100), R = 10.
    "paper_flight": dict(e_t=0.01, e_chi=10.0, mu=0.1, q_mu=0.01, mu_r=10.0, plan_change=100.0,
                         e_t_terminal=0.01, e_chi_terminal=10.0, mu_terminal=0.1,
                         q_mu_terminal=0.01),
}
"""Named NMPC weight sets (``guidance.nmpc.weights_preset``), tabled in docs/guidance.md (NMPC weights)."""
DEFAULT_WEIGHTS_PRESET = "acado_sim"
_DEFAULT_WEIGHTS = NMPC_WEIGHT_PRESETS[DEFAULT_WEIGHTS_PRESET]


class NmpcWeights(_Model):
    """Diagonal weights of ``y = [e_t, e_chi, mu, q_mu, mu_r]`` (stage) and terminal ``y_N``.

    The field defaults are the :data:`DEFAULT_WEIGHTS_PRESET` set of
    :data:`NMPC_WEIGHT_PRESETS`; a scenario normally picks a preset with
    ``guidance.nmpc.weights_preset`` and overrides single weights here.
    """

    e_t: NonNegFloat = _DEFAULT_WEIGHTS["e_t"]
    """Stage weight on the cross-track error e_t (m)."""
    e_chi: NonNegFloat = _DEFAULT_WEIGHTS["e_chi"]
    """Stage weight on the course error e_chi (rad)."""
    mu: NonNegFloat = _DEFAULT_WEIGHTS["mu"]
    """Stage weight on the bank angle mu (rad)."""
    q_mu: NonNegFloat = _DEFAULT_WEIGHTS["q_mu"]
    """Stage weight on the bank rate (rad/s)."""
    mu_r: NonNegFloat = _DEFAULT_WEIGHTS["mu_r"]
    """Stage weight on the bank reference mu_r (rad)."""
    plan_change: NonNegFloat = _DEFAULT_WEIGHTS["plan_change"]
    """Weight W of the plan-change penalty W (i/N - 1)^2 on the difference between this solve's and the
    previous solve's bank reference at stage i (used when `deviation_penalty` is true)."""
    e_t_terminal: NonNegFloat = _DEFAULT_WEIGHTS["e_t_terminal"]
    """Terminal weight on e_t."""
    e_chi_terminal: NonNegFloat = _DEFAULT_WEIGHTS["e_chi_terminal"]
    """Terminal weight on e_chi."""
    mu_terminal: NonNegFloat = _DEFAULT_WEIGHTS["mu_terminal"]
    """Terminal weight on mu."""
    q_mu_terminal: NonNegFloat = _DEFAULT_WEIGHTS["q_mu_terminal"]
    """Terminal weight on the bank rate."""

    def scaled_tracking(self, scale: float) -> NmpcWeights:
        """These weights with the cross-track and course weights (stage and terminal) times
        ``scale`` (the others as they are); ``self`` when ``scale`` is 1."""
        if scale == 1.0:
            return self
        return self.model_copy(update={k: getattr(self, k) * scale
                                       for k in ("e_t", "e_chi", "e_t_terminal", "e_chi_terminal")})


WeightsPreset = Literal["acado_sim", "paper_table", "paper_flight"]


class NmpcSettings(_Model):
    """Lateral NMPC settings (paper defaults: N = 40, dt 0.1 s).

    ``weights`` starts from ``weights_preset`` (default ``acado_sim``, the original
    implementation's weights); keys given under ``weights`` override single entries. The
    resolved scenario records every weight.

    ``offset_free`` (default on) adds a ground-velocity disturbance estimate to the wind
    the model predicts with (low-pass of measured minus modelled ground velocity, time
    constant ``disturbance_tau_s``), so a wrong wind leaves no steady cross-track offset;
    ``false`` is the paper's formulation exactly.
    """

    horizon: Annotated[int, Field(ge=5, le=400)] = 40
    """Number of shooting intervals N."""
    dt_s: Annotated[float, Field(gt=0, le=1.0)] = 0.1
    """Shooting interval, s (the horizon spans N dt_s)."""
    deviation_penalty: bool = True
    """Penalise changes of the planned bank references between consecutive solves (the paper's plan-change
    penalty, weight `weights.plan_change`)."""
    course_field_gain: NonNegFloat = 0.0
    """k_chi of the desired course chi_d = path tangent - atan(k_chi e_t), 1/m (0: the paper's formulation,
    course along the path tangent)."""
    weights_preset: WeightsPreset = DEFAULT_WEIGHTS_PRESET
    """Named weight set the `weights` start from (docs/guidance.md, NMPC weights)."""
    weights: NmpcWeights = Field(default_factory=NmpcWeights)
    """Single weights overriding the preset's."""
    solver: Literal["rti", "converged"] = "rti"
    """`rti`: one Gauss-Newton real-time iteration per call (its QP solved exactly by a Riccati active set,
    HPIPM when that does not settle); `converged`: IPOPT to convergence (a reference, slow)."""
    codegen: bool = True
    """Run the RTI step as generated C, one compiled call per solve (cached on disk; without a C compiler a
    warning is logged and the interpreted CasADi functions with HPIPM are used: the same QP solution to
    HPIPM's tolerance)."""
    tracking_weight_scale: PosFloat = 1.0
    """Factor on the cross-track and course weights (stage and terminal) against the bank weights: above 1 the
    NMPC trades a busier bank reference for a tighter track (the tuned value comes from the aircraft's
    `guidance.yaml`, docs/tuning.md)."""
    switch_distance_m: PosFloat = 35.0
    """Distance to a segment's end within which the in-horizon switch to the next segment may happen, m."""
    integrator_substeps: Annotated[int, Field(ge=1, le=20)] = 1
    """RK4 substeps per shooting interval."""
    offset_free: bool = True
    """Offset-free NMPC: predict with the wind plus a low-passed ground-velocity disturbance estimate, so a
    wrong wind leaves no steady offset (false: the paper's formulation exactly; the reproduction's simulation
    study uses false)."""
    disturbance_tau_s: PosFloat = 0.025
    """Time constant of the offset-free disturbance estimate's low-pass, s. Short (at 20 Hz each call moves
    ``d`` two thirds of the way to the measured residual): the prediction starts from nearly the ground
    velocity the navigation filter measures, so it follows a wind change at once, before the wind estimate
    does, and a jump of the wind estimate passes into the prediction only for a call (docs/guidance.md)."""
    airspeed_tau_s: NonNegFloat = 1.0
    """Time constant of a low-pass of the measured airspeed the offset-free prediction uses, s (0: the
    measurement of each call). The airspeed sensor's noise is what makes the NMPC's bank reference busy under
    estimated knowledge (docs/guidance.md, NMPC options); 1 s removes most of it."""
    roll_bias_tau_s: NonNegFloat = 0.0
    """Time constant of an offset-free estimate of the roll model's input disturbance, s (0: off): what the
    aircraft's closed roll loop holds differently from the identified model in steady state (its DC gain, a
    bank offset)."""
    xtrack_integral_tau_s: NonNegFloat = 5.0
    """Integral action on arcs (0: off): the circle the prediction tracks moves by the integral of the
    cross-track error over this time constant, s, so no steady error on a circle remains whatever the model
    gets wrong in the turn (docs/guidance.md, NMPC options)."""
    excess_wind: bool = True
    """Excess-wind formulation (docs/results.md, wind stronger than the airspeed): below 3 m/s of predicted
    ground speed, and from a wind of 0.9x the airspeed on (fully at 1x), the course error hands over to the
    heading error toward the air velocity that best flies the desired course; from 0.9x on the desired course
    also turns toward the path over `excess_wind_bound_m` and the cross-track term is bounded by it. Identical to
    the paper's formulation while the wind stays 3 m/s or more below the airspeed; false: the paper's formulation
    in every wind."""
    excess_wind_bound_m: PosFloat = 20.0
    """Track-error bound of the excess-wind formulation, m: the desired course points 45 deg toward the path
    at this cross-track error, and the cross-track term of the cost saturates beyond it."""

    @model_validator(mode="before")
    @classmethod
    def _weights_from_preset(cls, data: Any) -> Any:
        """Fill ``weights`` from the preset, then apply the keys the file gives."""
        presets = {name: {"weights": w} for name, w in NMPC_WEIGHT_PRESETS.items()}
        return fill_from_preset(data, "weights_preset", presets, DEFAULT_WEIGHTS_PRESET)


class TunedNmpcSettings(NmpcSettings):
    """Lateral NMPC settings (`NmpcSettings`) with the record of the tuned keys filled in. `tracking_weight_scale`
    and `disturbance_tau_s`, when not set here, come from `guidance.baseline_gains`: the aircraft's tuned
    `guidance.yaml` (default) or the defaults shown (docs/tuning.md)."""

    filled: Optional[FilledNmpcGains] = None
    """Written in a resolved `scenario.yaml` (a run directory's): which of `tracking_weight_scale`/
    `disturbance_tau_s` were filled in from `guidance.baseline_gains`, from where, and their values (as for
    `guidance.l1.filled`). Leave it out of your own files (docs/tuning.md)."""


#: The record type of what ``baseline_gains`` filled in, per tunable controller.
FILLED_TYPES: dict[str, type[_Model]] = {"l1": FilledGains, "npfg": FilledGains, "nmpc": FilledNmpcGains}


class ScriptStep(_Model):
    """Bank reference held from ``at_s`` on."""

    at_s: NonNegFloat
    """Time the value starts to hold, s."""
    bank_deg: float
    """Bank reference held from `at_s` on, deg (clamped to the bank limit)."""


class ScriptManeuver(_Model):
    """A shaped input added on top of the steps: 2-1-1 (+A for 2u, -A for u, +A for u) or doublet."""

    type: Literal["2-1-1", "doublet", "pulse"] = "2-1-1"
    """Shape: `2-1-1` (+A for 2 units, -A for 1, +A for 1), `doublet` (+A, -A), `pulse` (+A for 1 unit)."""
    start_s: NonNegFloat
    """Time the manoeuvre starts, s."""
    amplitude_deg: float
    """Amplitude A, deg of bank reference."""
    unit_s: PosFloat = 1.0
    """Length of one unit of the shape, s."""


class ScriptedSettings(_Model):
    """Bank-reference schedule played by the ``scripted`` controller."""

    steps: list[ScriptStep] = Field(default_factory=list)
    """Held bank-reference values (0 before the first)."""
    maneuvers: list[ScriptManeuver] = Field(default_factory=list)
    """Shaped inputs added on top of the steps."""


def _registered_laws(schema: dict[str, Any]) -> None:
    """``guidance.controller`` in the schema: one of the registered laws."""
    from controllers.registry import available

    schema["enum"] = available()


class GuidanceSettings(_Model):
    """The outer loop: which guidance law commands the bank reference, how often, within which bound."""

    controller: Annotated[str, Field(json_schema_extra=_registered_laws)] = "nmpc"
    """Guidance law (`--controller` overrides): `nmpc` (the lateral NMPC), `l1` (PX4 L1), `npfg` (PX4 NPFG,
    which also sets the airspeed reference), `scripted` (the bank schedule of `guidance.scripted`), or a
    registered plug-in's (docs/guidance.md, "Writing a guidance law")."""
    rate_hz: Annotated[float, Field(gt=0, le=120)] = 20.0
    """Guidance rate, Hz; guidance runs every round(120 / rate_hz) plant steps of 1/120 s (20 Hz:
    every 6) and its bank reference is held in between."""
    bank_limit_deg: Annotated[float, Field(gt=0, lt=80)] = 35.0
    """Bound on the bank reference, deg (a hard constraint of the NMPC, a clamp for the others)."""
    baseline_gains: Literal["tuned", "px4"] = "tuned"
    """Where the tuned keys come from when a scenario does not set them (the period and damping of `l1` and
    `npfg`, the NMPC's `tracking_weight_scale` and `disturbance_tau_s`): `tuned`, the aircraft's `guidance.yaml`
    written by `harness tune` (the reference defaults if it has none); `px4`, the reference defaults: PX4's
    parameter defaults for `l1`/`npfg`, the untuned `NmpcSettings` defaults for `nmpc`. A key set under
    `guidance.<controller>` always wins (docs/tuning.md)."""
    latency_ms: Union[Annotated[float, Field(ge=0, le=1000)], Literal["measured"]] = 0.0
    """Delay from the state a bank reference was computed from to the autopilot receiving it, ms (rounded up to
    plant steps), or `measured`: the guidance call's own solve time."""
    nmpc: TunedNmpcSettings = Field(default_factory=TunedNmpcSettings)
    """Settings of the `nmpc` controller."""
    l1: L1Settings = Field(default_factory=L1Settings)
    """Settings of the `l1` controller."""
    npfg: NpfgSettings = Field(default_factory=NpfgSettings)
    """Settings of the `npfg` controller."""
    scripted: ScriptedSettings = Field(default_factory=ScriptedSettings)
    """Settings of the `scripted` controller."""
    @field_validator("controller")
    @classmethod
    def _registered(cls, v: str) -> str:
        from controllers.registry import laws, unknown_message

        if v not in laws():
            raise ValueError(unknown_message(v))
        return v

    @property
    def bank_limit_rad(self) -> float:
        return math.radians(self.bank_limit_deg)

    def gains_warnings(self, controller: str, aircraft: str | None = None) -> list[str]:
        """Why a tunable controller's gains may not be what ``baseline_gains`` suggests: a
        resolved file (a run directory's ``scenario.yaml``) keeps the values it recorded as
        filled from another source (``filled``); ``baseline_gains`` fills only keys not set.
        Given the ``aircraft``, the reference defaults recorded where it has no tuned values
        for the controller (what ``tuned`` falls back to) are no news."""
        settings = getattr(self, controller, None) if controller in TUNABLE else None
        filled = getattr(settings, FILLED_KEY, None) if settings is not None else None
        if filled is None or filled.source == self.baseline_gains:
            return []
        if aircraft is not None and filled.source == "px4" and self.baseline_gains == "tuned":
            from harness.guidance_gains import tuned_gains

            try:
                if controller not in tuned_gains(aircraft, {controller: type(settings)}):
                    return []
            except GainsFileError:
                pass
        keys = [k for k in TUNABLE[controller] if getattr(filled, k) is not None]
        return [f"guidance.{controller}: {' and '.join(keys)} fly the values filled from '{filled.source}' when "
                f"this file was resolved (guidance.{controller}.{FILLED_KEY}), not from guidance.baseline_gains: "
                f"{self.baseline_gains}, which fills only keys that are not set; remove {' and '.join(keys)} and "
                f"{FILLED_KEY} to take them from '{self.baseline_gains}'"]

    def gains_of(self, controller: str) -> dict[str, float | str] | None:
        """``{<tuned key>: value, ..., source}`` a tunable controller flies with (``period_s``, ``damping`` for
        the baselines, ``tracking_weight_scale``, ``disturbance_tau_s`` for the NMPC; None for the others);
        ``source`` read off the record of what was filled in (``filled``,
        :func:`harness.guidance_gains.gains_source`)."""
        settings = getattr(self, controller, None) if controller in TUNABLE else None
        if settings is None:
            return None
        out: dict[str, float | str] = {k: float(getattr(settings, k)) for k in TUNABLE[controller]}
        filled = getattr(settings, FILLED_KEY)
        out["source"] = gains_source(filled.model_dump(exclude_none=True) if filled else None, controller)
        return out


# a section per registered plug-in law (harness/guidance_laws.py)
GuidanceSettings = extend_guidance_settings(GuidanceSettings, _Model, FILLED_TYPES)  # type: ignore[misc]


class MetricsSettings(_Model):
    """How ``metrics.json`` is computed (``docs/run-directory.md``)."""

    settle_s: NonNegFloat = 20.0
    """Start of the settled window, s: the `*_settled_*` metrics count rows with t_s >= settle_s."""


# --------------------------------------------------------------------------- scenario
class Scenario(_Model):
    """A whole scenario file. Only ``name``, ``duration_s`` and ``mission`` are required
    (``mission`` may be omitted for the ``scripted`` controller)."""

    name: Annotated[str, Field(pattern=r"^[a-z0-9_-]+$")]
    """Scenario name, used in run-directory names."""
    description: str = ""
    """Free text (`harness list` shows its first line)."""
    duration_s: Annotated[float, Field(gt=0, le=MAX_DURATION_S)]
    """Simulated time to fly, s (a line mission may end earlier, when complete; at most 24 h)."""
    seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0
    """Seed of the turbulence and every other random draw."""
    aircraft: Annotated[str, Field(min_length=1)] = "techpod"
    """A shipped aircraft (`techpod`) or a path to an aircraft folder of one's own: a folder `NAME/`
    holding `NAME.xml` (JSBSim model), `Engines/`, `autopilot.yaml` (inner-loop gains) and optionally
    `roll_model.yaml`; a relative path is taken from the scenario file's folder (from the current
    directory in `--set`)."""
    plant: Literal["jsbsim", "kinematic"] = "jsbsim"
    """`jsbsim`: the JSBSim 6-DoF aircraft with the autopilot; `kinematic`: the NMPC's own model
    (kinematics + `roll_model`) as the plant, the paper's simulation study."""
    roll_model: Optional[RollModel] = None
    """Closed-loop roll model mu_r -> mu: the kinematic plant flies it, the NMPC predicts with it (not set:
    the aircraft's identified `roll_model.yaml`, else the paper's model)."""
    initial: Initial = Field(default_factory=Initial)
    """Initial state."""
    setpoints: Setpoints = Field(default_factory=Setpoints)
    """Airspeed and altitude setpoints."""
    wind: Wind = Field(default_factory=Wind)
    """The wind field."""
    mission: Optional[Mission] = None
    """The path to follow (exactly one type; may be omitted for the `scripted` controller)."""
    guidance: GuidanceSettings = Field(default_factory=GuidanceSettings)
    """The guidance law and its settings."""
    knowledge: Optional[Literal["truth", "estimated"]] = None
    """What guidance is given: `truth`, or `estimated` (from the simulated sensors through the navigation
    filter and wind estimator). Not set: `estimated` on the JSBSim plant, `truth` on the kinematic plant
    (the paper's study)."""
    sensors: SensorSettings = Field(default_factory=SensorSettings)
    """Simulated sensors (used under `knowledge: estimated`)."""
    estimation: EstimationSettings = Field(default_factory=EstimationSettings)
    """State and wind estimation, and an injected wind error."""
    metrics: MetricsSettings = Field(default_factory=MetricsSettings)
    """Metric settings."""

    @field_validator("aircraft")
    @classmethod
    def _aircraft_absolute(cls, v: str) -> str:
        """A path to an aircraft folder is recorded absolute (the resolved file reloads anywhere)."""
        return v if is_aircraft_name(v) else str(aircraft_dir(v))

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        if self.knowledge is None:  # what an aircraft could know, except in the paper's study
            self.knowledge = "estimated" if self.plant == "jsbsim" else "truth"
        problem = aircraft_problem(self.aircraft, needs_jsbsim=self.plant == "jsbsim")
        if problem:
            raise _FieldError("aircraft", problem)
        try:  # the folder's envelope and roll model: every run reads them
            load_envelope(self.aircraft)
            self.resolved_roll_model()
        except AircraftFileError as e:
            raise _FieldError("aircraft", str(e)) from None
        for ctrl, settings in tunable_settings(self.guidance).items():
            if getattr(settings, FILLED_KEY) is not None and set(TUNABLE[ctrl]) - settings.model_fields_set:
                raise _FieldError(f"guidance.{ctrl}.{FILLED_KEY}", f"records filled-in values of a resolved "
                                  f"scenario, which sets {' and '.join(TUNABLE[ctrl])} beside it; set both or "
                                  f"leave {FILLED_KEY} out")
        try:
            filled = resolve_gains(self.guidance, self.aircraft)
        except GainsFileError as e:
            raise _FieldError("guidance.baseline_gains", str(e)) from None
        for ctrl, record in filled.items():
            setattr(getattr(self.guidance, ctrl), FILLED_KEY,
                    FILLED_TYPES[ctrl].model_validate(record) if record else None)
        if self.mission is None and self.guidance.controller != "scripted":
            raise _FieldError("mission", "a mission is required unless guidance.controller is scripted")
        self._check_envelope()
        self._check_turn_radii()
        return self

    def _check_envelope(self) -> None:
        """Reject airspeeds and altitudes the aircraft cannot fly (harness/envelope.py)."""
        env = load_envelope(self.aircraft)
        for path, v in (("initial.airspeed_mps", self.initial.airspeed_mps),
                        ("setpoints.airspeed_mps", self.setpoints.airspeed_mps)):
            problem = env.airspeed_problem(v)
            if problem:
                raise _FieldError(path, problem)
        for path, h in (("initial.alt_m", self.initial.alt_m), ("setpoints.alt_m", self.setpoints.alt_m)):
            problem = altitude_problem(h)
            if problem:
                raise _FieldError(path, problem)

    def _arc_radii(self) -> list[tuple[str, float]]:
        """``(field path, radius_m)`` of every circular piece the mission asks for."""
        m = self.mission
        if isinstance(m, CircleMission):
            return [("mission.radius_m", m.radius_m)]
        if isinstance(m, (BoxMission, DubinsMission)) and m.turn_radius_m is not None:
            return [("mission.turn_radius_m", m.turn_radius_m)]
        if isinstance(m, SegmentsMission):
            return [(f"mission.items.{i}.radius_m", it.radius_m)
                    for i, it in enumerate(m.items) if isinstance(it, ArcItem)]
        return []

    def _check_turn_radii(self) -> None:
        """Reject arcs the bank limit cannot fly in still air at the airspeed setpoint."""
        r_min = min_turn_radius_m(self.setpoints.airspeed_mps, self.guidance.bank_limit_rad)
        for path, r in self._arc_radii():
            if r < r_min - 1e-9:
                raise _FieldError(path, f"radius {r:g} m is tighter than the {r_min:.1f} m that "
                                  f"{self.guidance.bank_limit_deg:g} deg of bank allows at "
                                  f"{self.setpoints.airspeed_mps:g} m/s (V^2/(g tan mu_max))")

    def feasibility_warnings(self) -> list[str]:
        """Arcs that the bank limit cannot hold on their downwind side in the steady wind.

        Downwind the ground speed is up to ``V + W`` and holding radius R needs
        ``tan(mu) = (V + W)^2 / (g R)``; such a mission is legal (the paper's strong-wind
        loiter is one) but some cross-track error is then unavoidable.
        """
        winds = [self.wind.steady] + [c.steady for c in self.wind.schedule]
        w_max = max(math.hypot(*w.ned_mps()[:2]) for w in winds)
        if w_max <= 0.0:
            return []
        r_need = min_turn_radius_m(self.setpoints.airspeed_mps + w_max, self.guidance.bank_limit_rad)
        return [f"{path} = {r:g} m: downwind in {w_max:g} m/s of wind it needs {r_need:.1f} m at "
                f"{self.guidance.bank_limit_deg:g} deg of bank; expect saturated bank and some "
                f"cross-track error there" for path, r in self._arc_radii() if r < r_need]

    def late_wind_warnings(self) -> list[str]:
        """Wind events that start after the end of the run (``wind.schedule.N.at_s`` or
        ``wind.gusts.N.start_s`` beyond ``duration_s``): never flown, so the run is not the
        one the file describes. A warning rather than an error: a campaign or a ``--duration``
        that shortens the run is allowed to leave the late part of a schedule unflown."""
        out = [f"wind.schedule.{i}.at_s = {c.at_s:g} s is after the end of the run (duration_s = "
               f"{self.duration_s:g} s): that wind change is never flown"
               for i, c in enumerate(self.wind.schedule) if c.at_s > self.duration_s]
        out += [f"wind.gusts.{i}.start_s = {g.start_s:g} s is after the end of the run (duration_s = "
                f"{self.duration_s:g} s): that gust is never flown"
                for i, g in enumerate(self.wind.gusts) if g.start_s > self.duration_s]
        return out

    def resolved_roll_model(self) -> RollModel:
        """The scenario's roll model, else the aircraft's identified ``roll_model.yaml``."""
        if self.roll_model is not None:
            return self.roll_model
        return load_aircraft_roll_model(self.aircraft)

    def resolved_dict(self) -> dict[str, Any]:
        """Every default filled in, ready to write as ``scenario.yaml``."""
        d = self.model_dump(mode="json", exclude_none=False)
        # a plug-in law's section only where it flies or was set: installing a plug-in changes no other file
        for name in PLUGIN_SECTIONS - {self.guidance.controller} - self.guidance.model_fields_set:
            d["guidance"].pop(name, None)
        d["roll_model"] = self.resolved_roll_model().model_dump(mode="json")
        return _strip_none(d)


class _FieldError(ValueError):
    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(message)


def _strip_none(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _strip_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list):
        return [_strip_none(v) for v in obj]
    return obj


def load_aircraft_roll_model(aircraft: str) -> RollModel:
    """Read ``<aircraft folder>/roll_model.yaml`` (keys ``b0, a1, a0`` at top level).

    The file (the identification report travels with it) is parsed once per version on disk:
    every run and every resolved scenario asks for it. A file that is not YAML or lacks a
    positive ``b0``, ``a1`` or ``a0`` raises :class:`harness.resources.AircraftFileError`."""
    path = aircraft_dir(aircraft) / "roll_model.yaml"
    if not path.is_file():
        return RollModel()
    st = path.stat()
    return _roll_model_file(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=32)
def _roll_model_file(path: str, mtime_ns: int, size: int) -> RollModel:  # noqa: ARG001 - cache key
    doc = read_aircraft_yaml(Path(path))
    try:
        return RollModel.model_validate({k: doc.get(k) for k in ("b0", "a1", "a0")})
    except ValidationError as e:
        field, message = validation_problem(e)
        raise AircraftFileError(f"{path}: {field}: {message}") from None


# --------------------------------------------------------------------------- loading
#: A dotted scenario key path (``guidance.nmpc.horizon``), as ``--set`` and campaign files take it.
DOTTED_KEY = re.compile(r"[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*")


def parse_override(text: str) -> tuple[list[str], Any]:
    """``'a.b=v'`` -> (``['a', 'b']``, YAML-typed ``v``)."""
    if "=" not in text:
        raise ScenarioError("--set", text, "expected KEY.PATH=VALUE")
    key, _, raw = text.partition("=")
    key = key.strip()
    if not DOTTED_KEY.fullmatch(key):
        raise ScenarioError("--set", key, "not a dotted key path")
    try:
        value = parse_yaml(raw) if raw.strip() else None
    except yaml.YAMLError as e:
        raise ScenarioError("--set", key, f"value is not valid YAML: {e}") from None
    return key.split("."), value


def apply_overrides(doc: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``--set a.b=v`` overrides to a raw scenario mapping (in place; returned)."""
    for text in overrides:
        path, value = parse_override(text)
        node = doc
        for i, k in enumerate(path[:-1]):
            nxt = node.get(k)
            if nxt is None:
                nxt = node[k] = {}
            if not isinstance(nxt, dict):
                raise ScenarioError("--set", ".".join(path[: i + 1]), "is not a mapping")
            node = nxt
        node[path[-1]] = value
    return doc


def _loc_to_path(loc: tuple[Any, ...]) -> str:
    parts: list[str] = []
    for p in loc:
        if isinstance(p, int):
            parts.append(str(p))
        elif (p in ("line", "circle", "box", "dubins", "segments", "arc") and parts
              and parts[-1] in ("mission",) + tuple(str(i) for i in range(1000))):
            continue  # discriminator tag inserted by pydantic
        elif isinstance(p, str) and not DOTTED_KEY.fullmatch(p):
            continue  # a tag pydantic inserts (``function-after``, ``constrained-float``, ``literal['measured']``)
        else:
            parts.append(str(p))
    return ".".join(parts)


def _short_repr(value: Any, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters (a bad value may be a megabyte string)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _models_of(tp: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation can hold (``Annotated``/unions/lists/dicts unwrapped)."""
    origin, args = get_origin(tp), get_args(tp)
    if origin is Annotated:
        return _models_of(args[0])
    if origin in (Union, types.UnionType, list, tuple, dict):
        return [m for a in (args[1:] if origin is dict else args) for m in _models_of(a)]
    return [tp] if isinstance(tp, type) and issubclass(tp, BaseModel) else []


def known_keys_at(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """The keys the mapping at ``loc`` (a pydantic error location under ``model``) accepts:
    every field name of the models that can stand there (empty when none is found).

    Parameters
    ----------
    model : the root model (:class:`Scenario`, a campaign file's model)
    loc : the location of the mapping, e.g. ``("guidance", "nmpc")``; list indices,
        discriminator tags (``box``) and pydantic's own tags are passed over
    """
    candidates: list[type[BaseModel]] = [model]
    for part in loc:
        step = [m for m in candidates if isinstance(part, str) and part in m.model_fields]
        if step:
            candidates = [t for m in step for t in _models_of(m.model_fields[part].annotation)]
        # anything else (an index, a tag like ``box`` or ``function-after``) leaves the
        # candidates; a union's members all stay, so their keys are offered together
        if not candidates:
            return []
    return sorted({name for m in candidates for name in m.model_fields})


def did_you_mean(word: str, known: list[str]) -> str:
    """``; did you mean 'x'?`` for the closest of ``known`` (:func:`difflib.get_close_matches`),
    or ``""`` when none is close."""
    import difflib

    close = difflib.get_close_matches(word, known, n=2, cutoff=0.6)
    if not close:
        return ""
    return "; did you mean " + " or ".join(repr(c) for c in close) + "?"


def validation_problem(error: ValidationError, model: type[BaseModel] | None = None) -> tuple[str, str]:
    """The dotted field path and the message of the first error pydantic reports, as a bad
    input message shows them (``mission.radius_m``, ``Input should be greater than 0 (got -1)``).

    Unknown keys read ``unknown key`` (with ``model``, the root model validated, followed by
    ``; did you mean 'x'?`` when a known key of that section is close), missing ones
    ``required key is missing``, a value where a section belongs ``expected a mapping of keys``; a refused
    value is shown (cut short) unless it is a mapping; a validator's own field path
    (:class:`_FieldError`, :class:`_BoolForNumber`) takes the place of pydantic's.
    """
    err = error.errors()[0]
    ctx_err = (err.get("ctx") or {}).get("error")
    if isinstance(ctx_err, _FieldError):
        return ctx_err.field, str(ctx_err)
    if isinstance(ctx_err, _BoolForNumber):
        where = _loc_to_path(tuple(err["loc"]))
        return f"{where}.{ctx_err.key}" if where else ctx_err.key, f"{ctx_err} (got {_short_repr(ctx_err.value)})"
    msg = err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
        if model is not None and err["loc"] and isinstance(err["loc"][-1], str):
            msg += did_you_mean(err["loc"][-1], known_keys_at(model, tuple(err["loc"][:-1])))
    elif err["type"] == "missing":
        msg = "required key is missing"
    elif err["type"] in ("model_type", "model_attributes_type", "dict_type"):
        msg = "expected a mapping of keys"  # pydantic's wording names its model classes
    elif msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    field = _loc_to_path(tuple(err["loc"]))
    # a union (``latency_ms``: a number or "measured") reports one error per alternative
    alternatives = [o["msg"] for o in error.errors()[1:]
                    if o["loc"][:-1] == err["loc"][:-1] and o["loc"] != err["loc"]
                    and _loc_to_path(tuple(o["loc"])) == field]
    if alternatives:
        msg = ", or ".join([msg, *alternatives])
    shown = err["type"] not in ("missing", "extra_forbidden") and not isinstance(err.get("input"), dict)
    extra = f" (got {_short_repr(err['input'])})" if shown else ""
    return field, msg + extra


def validate_scenario(doc: Any, source: str = "<scenario>") -> Scenario:
    """Validate a raw mapping; raise :class:`ScenarioError` naming the first bad field."""
    if not isinstance(doc, dict):
        raise ScenarioError(source, "", "a scenario must be a YAML mapping")
    try:
        return Scenario.model_validate(doc)
    except ValidationError as e:
        raise ScenarioError(source, *validation_problem(e, Scenario)) from None


def resolve_scenario_path(text: str) -> Path:
    """A path, or the name of a shipped scenario (``loiter_strong_wind``, ``examples/line_calm``)."""
    found = named_file(text, SCENARIO_ROOT)
    if found is not None:
        return found
    hits = [h for h in shipped_scenarios() if h.name == f"{Path(text).stem}.yaml"]
    if len(hits) == 1:
        return hits[0]
    return Path(text)  # load_scenario reports "no such scenario file" naming it


#: Largest scenario or campaign file read, bytes.
MAX_FILE_BYTES: int = 1 << 20
#: Deepest nesting of mappings/lists in a scenario document.
MAX_DEPTH: int = 32
#: Most values (mapping keys, list items and scalars, aliases counted once per use) in a
#: scenario document: bounds the work of validating one, e.g. of a "billion laughs" file
#: whose few lines of anchors expand to millions of values.
MAX_NODES: int = 100_000


def check_document_size(doc: Any, source: str, what: str = "scenario") -> None:
    """Raise :class:`ScenarioError` when ``doc`` nests deeper than :data:`MAX_DEPTH` or
    holds more than :data:`MAX_NODES` values (YAML aliases expanded); the error names the
    field where the limit was hit. The walk stops at the limit, so its cost is bounded."""
    count = 0
    stack: list[tuple[Any, tuple[str, ...]]] = [(doc, ())]
    while stack:
        node, path = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ScenarioError(source, ".".join(path), f"the document holds more than {MAX_NODES} values "
                                f"(YAML aliases expanded); a {what} is far smaller")
        if isinstance(node, (dict, list, tuple, set)):
            if len(path) >= MAX_DEPTH:
                raise ScenarioError(source, ".".join(path), f"nested deeper than {MAX_DEPTH} levels")
            items = node.items() if isinstance(node, dict) else enumerate(node)
            for k, v in items:
                stack.append((v, path + (str(k),)))


def parse_yaml(text: str) -> Any:
    """``text`` parsed as YAML with the safe loader, a repeated mapping key refused
    (:class:`~harness.resources.UniqueKeySafeLoader`); raises ``yaml.YAMLError``."""
    return yaml.load(text, Loader=UniqueKeySafeLoader)  # noqa: S506 - a SafeLoader subclass


def read_yaml_file(path: str | Path, what: str = "scenario") -> tuple[Any, str]:
    """The parsed document of a scenario or campaign file (``what`` names the kind in
    messages) and its text, read as ``harness run`` reads a scenario: safe YAML loader only,
    keys unique (:func:`parse_yaml`).

    Anything wrong with the file raises :class:`ScenarioError`: missing, larger than
    :data:`MAX_FILE_BYTES`, not UTF-8 text, not YAML (tags other than the standard ones
    included), nested too deeply or expanding to too many values
    (:func:`check_document_size`)."""
    path = Path(path)
    source = str(path)
    if path.is_dir():
        hint = (f"; to fly a run directory again, give its scenario.yaml ({path / 'scenario.yaml'})"
                if (path / "scenario.yaml").is_file() else "")
        raise ScenarioError(source, "", f"is a directory, not a {what} file{hint}")
    if not path.is_file():
        raise ScenarioError(source, "", f"no such {what} file")
    try:
        with path.open("rb") as fb:
            raw = fb.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ScenarioError(source, "", f"cannot read the file: {e.strerror or e}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(source, "", f"larger than {MAX_FILE_BYTES} bytes; not a {what} file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(source, "", f"not UTF-8 text (byte {e.start}: {raw[e.start:e.start + 1]!r})") from None
    try:
        doc = parse_yaml(text)
    except yaml.YAMLError as e:
        raise ScenarioError(source, "", f"not valid YAML: {e}") from None
    except RecursionError:
        raise ScenarioError(source, "", f"nested deeper than {MAX_DEPTH} levels") from None
    check_document_size(doc, source, what)
    return doc, text


def read_scenario_doc(path: str | Path) -> dict[str, Any]:
    """The raw mapping of a scenario file, read as ``harness run`` reads it
    (:func:`read_yaml_file`), a relative ``aircraft`` folder anchored at the file's folder;
    not yet validated. Anything wrong with the file, or a document that is not a mapping,
    raises :class:`ScenarioError`."""
    path = Path(path)
    doc, _ = read_yaml_file(path)
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ScenarioError(str(path), "", "a scenario must be a YAML mapping")
    anchor_aircraft_path(doc, path.resolve().parent)
    return doc


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read (:func:`read_scenario_doc`), override and validate a scenario file; anything wrong
    raises :class:`ScenarioError` naming the file and field."""
    return scenario_from_doc(read_scenario_doc(path), str(Path(path)), overrides)


def scenario_from_doc(doc: dict[str, Any], source: str, overrides: list[str] | None = None) -> Scenario:
    """Override (``--set`` texts, the mapping changed in place) and validate a raw scenario
    mapping as :func:`load_scenario` does a file's; errors name ``source``."""
    if overrides:
        try:
            apply_overrides(doc, overrides)
        except ScenarioError as e:
            raise ScenarioError(source, e.field, f"--set: {e.message}") from None
    try:
        return validate_scenario(doc, source)
    except ScenarioError as e:
        given = _override_of(e.field, overrides or [])
        if given is None:
            raise
        raise ScenarioError(source, e.field, f"{e.message} (from --set {given})") from None


def _override_of(field: str, overrides: list[str]) -> str | None:
    """The last ``--set KEY=VALUE`` whose key is ``field`` or a section holding it (the
    override that put the bad value there), or None when the value came from the file."""
    found = None
    for text in overrides:
        key = text.split("=", 1)[0].strip()
        if field == key or field.startswith(key + "."):
            found = text
    return found


#: libyaml's emitter when PyYAML was built with it (the same text as ``yaml.SafeDumper``, ~6x faster).
_YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def dump_scenario(scn: Scenario, path: str | Path) -> None:
    """Write the fully resolved scenario as YAML (atomically: temporary name, then rename)."""
    write_text_atomic(path, yaml.dump(scn.resolved_dict(), Dumper=_YAML_DUMPER, sort_keys=False))

"""Scenario files (SPEC section 4): schema, loading, ``--set`` overrides, validation.

A scenario is YAML read with a safe loader and validated by pydantic models that reject
unknown keys. Angles may be given in degrees in the file (``*_deg`` keys); the models
keep the file's keys (so the resolved scenario reloads) and expose ``*_rad`` properties.
Every error is raised as :class:`ScenarioError` naming the file and the field path.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from harness import AIRCRAFT_ROOT, SCENARIO_ROOT
from harness.atomic import write_text_atomic
from harness.envelope import MAX_DURATION_S, altitude_problem, load_envelope
from harness.frames import min_turn_radius_m, wind_from_speed_dir


class ScenarioError(ValueError):
    """A scenario that cannot be flown: names the file and the field path."""

    def __init__(self, source: str, field: str, message: str) -> None:
        self.source = source
        self.field = field
        self.message = message
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {message}")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=False, allow_inf_nan=False)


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
    a1: PosFloat = 6.577
    a0: PosFloat = 13.97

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
    east_m: Coord = 0.0
    alt_m: float = 100.0
    airspeed_mps: PosFloat = 14.0
    heading_deg: float = 0.0
    bank_deg: Annotated[float, Field(ge=-60, le=60)] = 0.0

    @property
    def heading_rad(self) -> float:
        return math.radians(self.heading_deg)

    @property
    def bank_rad(self) -> float:
        return math.radians(self.bank_deg)


class Setpoints(_Model):
    """Airspeed and altitude held by TECS."""

    airspeed_mps: Annotated[float, Field(gt=5, le=40)] = 14.0
    alt_m: float = 100.0


# --------------------------------------------------------------------------- wind
class SteadyWind(_Model):
    """Steady wind, either as NED vector (blowing toward) or ``speed_mps`` + ``from_deg``."""

    north_mps: Optional[float] = None
    east_mps: Optional[float] = None
    down_mps: Optional[float] = None
    speed_mps: Optional[NonNegFloat] = None
    from_deg: Optional[float] = None

    @model_validator(mode="after")
    def _one_form(self) -> "SteadyWind":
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
    severity: Literal["light", "moderate", "severe"] = "light"
    wind_at_20ft_mps: Optional[NonNegFloat] = None


class Gust(_Model):
    """1-cosine gust: wind rises to the vector and back over ``duration_s``."""

    start_s: NonNegFloat
    duration_s: PosFloat
    north_mps: float = 0.0
    east_mps: float = 0.0
    down_mps: float = 0.0


class WindChange(_Model):
    """A scheduled change of the steady wind at ``at_s``."""

    at_s: NonNegFloat
    steady: SteadyWind


class Wind(_Model):
    steady: SteadyWind = Field(default_factory=lambda: SteadyWind(north_mps=0.0, east_mps=0.0, down_mps=0.0))
    turbulence: Optional[Turbulence] = None
    gusts: list[Gust] = Field(default_factory=list)
    schedule: list[WindChange] = Field(default_factory=list)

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
    start_m: Vec2
    end_m: Vec2

    @model_validator(mode="after")
    def _length(self) -> "LineMission":
        if math.dist(self.start_m, self.end_m) < 1e-6:
            raise ValueError("start_m and end_m coincide: zero-length line")
        return self


class CircleMission(_Model):
    type: Literal["circle"]
    center_m: Vec2 = (0.0, 0.0)
    radius_m: PosFloat
    direction: Direction = "cw"


class BoxMission(_Model):
    type: Literal["box"]
    center_m: Vec2 = (0.0, 0.0)
    size_m: tuple[PosFloat, PosFloat]
    turn_radius_m: PosFloat
    direction: Direction = "cw"

    @model_validator(mode="after")
    def _fits(self) -> "BoxMission":
        if 2.0 * self.turn_radius_m > min(self.size_m) + 1e-9:
            raise ValueError("turn_radius_m must be at most half the shorter side of size_m")
        return self


class DubinsMission(_Model):
    type: Literal["dubins"]
    waypoints: list[tuple[Coord, Coord, float]] = Field(min_length=2)
    turn_radius_m: Optional[PosFloat] = None
    loop: bool = False

    @model_validator(mode="after")
    def _distinct(self) -> "DubinsMission":
        wps = self.waypoints + ([self.waypoints[0]] if self.loop else [])
        for i in range(len(wps) - 1):
            if math.dist(wps[i][:2], wps[i + 1][:2]) < 1e-6:
                raise ValueError(f"waypoints {i} and {(i + 1) % len(self.waypoints)} are at the same position")
        return self


#: A line item of a ``segments`` mission has the same form as a ``line`` mission.
LineItem = LineMission


class ArcItem(_Model):
    type: Literal["arc"]
    center_m: Vec2
    radius_m: PosFloat
    direction: Direction = "cw"
    start_deg: float = 0.0
    sweep_deg: PosFloat


class SegmentsMission(_Model):
    type: Literal["segments"]
    items: list[Annotated[Union[LineItem, ArcItem], Field(discriminator="type")]] = Field(min_length=1)
    loop: bool = False


Mission = Annotated[
    Union[LineMission, CircleMission, BoxMission, DubinsMission, SegmentsMission],
    Field(discriminator="type"),
]


# --------------------------------------------------------------------------- guidance
class L1Settings(_Model):
    """PX4 L1 guidance parameters."""

    period_s: PosFloat = 20.0
    damping: Annotated[float, Field(gt=0, le=2)] = 0.75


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
"""Named NMPC weight sets (``guidance.nmpc.weights_preset``), tabled in the README."""
DEFAULT_WEIGHTS_PRESET = "acado_sim"
_DEFAULT_WEIGHTS = NMPC_WEIGHT_PRESETS[DEFAULT_WEIGHTS_PRESET]


class NmpcWeights(_Model):
    """Diagonal weights of ``y = [e_t, e_chi, mu, q_mu, mu_r]`` (stage) and terminal ``y_N``.

    The field defaults are the :data:`DEFAULT_WEIGHTS_PRESET` set of
    :data:`NMPC_WEIGHT_PRESETS`; a scenario normally picks a preset with
    ``guidance.nmpc.weights_preset`` and overrides single weights here.
    """

    e_t: NonNegFloat = _DEFAULT_WEIGHTS["e_t"]
    e_chi: NonNegFloat = _DEFAULT_WEIGHTS["e_chi"]
    mu: NonNegFloat = _DEFAULT_WEIGHTS["mu"]
    q_mu: NonNegFloat = _DEFAULT_WEIGHTS["q_mu"]
    mu_r: NonNegFloat = _DEFAULT_WEIGHTS["mu_r"]
    plan_change: NonNegFloat = _DEFAULT_WEIGHTS["plan_change"]
    e_t_terminal: NonNegFloat = _DEFAULT_WEIGHTS["e_t_terminal"]
    e_chi_terminal: NonNegFloat = _DEFAULT_WEIGHTS["e_chi_terminal"]
    mu_terminal: NonNegFloat = _DEFAULT_WEIGHTS["mu_terminal"]
    q_mu_terminal: NonNegFloat = _DEFAULT_WEIGHTS["q_mu_terminal"]


WeightsPreset = Literal["acado_sim", "paper_table", "paper_flight"]


class NmpcSettings(_Model):
    """Lateral NMPC settings (paper defaults: N = 40, dt 0.1 s).

    ``weights`` starts from ``weights_preset`` (default ``acado_sim``, the original
    implementation's weights); keys given under ``weights`` override single entries. The
    resolved scenario records every weight.
    """

    horizon: Annotated[int, Field(ge=5, le=400)] = 40
    dt_s: Annotated[float, Field(gt=0, le=1.0)] = 0.1
    deviation_penalty: bool = True
    course_field_gain: NonNegFloat = 0.0
    weights_preset: WeightsPreset = DEFAULT_WEIGHTS_PRESET
    weights: NmpcWeights = Field(default_factory=NmpcWeights)
    solver: Literal["rti", "converged"] = "rti"
    codegen: bool = False
    switch_distance_m: PosFloat = 35.0
    integrator_substeps: Annotated[int, Field(ge=1, le=20)] = 1

    @model_validator(mode="before")
    @classmethod
    def _weights_from_preset(cls, data: Any) -> Any:
        """Fill ``weights`` from the preset, then apply the keys the file gives."""
        if not isinstance(data, dict):
            return data
        preset = data.get("weights_preset", DEFAULT_WEIGHTS_PRESET)
        base = NMPC_WEIGHT_PRESETS.get(preset) if isinstance(preset, str) else None
        given = data.get("weights")
        if base is None or not (given is None or isinstance(given, dict)):
            return data  # field validation reports the bad preset / weights
        return {**data, "weights": {**base, **(given or {})}}


class ScriptStep(_Model):
    """Bank reference held from ``at_s`` on."""

    at_s: NonNegFloat
    bank_deg: float


class ScriptManeuver(_Model):
    """A shaped input added on top of the steps: 2-1-1 (+A for 2u, -A for u, +A for u) or doublet."""

    type: Literal["2-1-1", "doublet", "pulse"] = "2-1-1"
    start_s: NonNegFloat
    amplitude_deg: float
    unit_s: PosFloat = 1.0


class ScriptedSettings(_Model):
    """Bank-reference schedule played by the ``scripted`` controller."""

    steps: list[ScriptStep] = Field(default_factory=list)
    maneuvers: list[ScriptManeuver] = Field(default_factory=list)


class GuidanceSettings(_Model):
    controller: Literal["nmpc", "l1", "npfg", "scripted"] = "nmpc"
    rate_hz: Annotated[float, Field(gt=0, le=120)] = 20.0
    bank_limit_deg: Annotated[float, Field(gt=0, lt=80)] = 35.0
    nmpc: NmpcSettings = Field(default_factory=NmpcSettings)
    l1: L1Settings = Field(default_factory=L1Settings)
    scripted: ScriptedSettings = Field(default_factory=ScriptedSettings)

    @property
    def bank_limit_rad(self) -> float:
        return math.radians(self.bank_limit_deg)


class MetricsSettings(_Model):
    settle_s: NonNegFloat = 20.0


# --------------------------------------------------------------------------- scenario
class Scenario(_Model):
    """A whole scenario file. Only ``name``, ``duration_s`` and ``mission`` are required
    (``mission`` may be omitted for the ``scripted`` controller)."""

    name: Annotated[str, Field(pattern=r"^[a-z0-9_-]+$")]
    description: str = ""
    duration_s: Annotated[float, Field(gt=0, le=MAX_DURATION_S)]
    seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0
    aircraft: Annotated[str, Field(pattern=r"^[A-Za-z0-9_-]+$")] = "techpod"
    plant: Literal["jsbsim", "kinematic"] = "jsbsim"
    roll_model: Optional[RollModel] = None
    initial: Initial = Field(default_factory=Initial)
    setpoints: Setpoints = Field(default_factory=Setpoints)
    wind: Wind = Field(default_factory=Wind)
    mission: Optional[Mission] = None
    guidance: GuidanceSettings = Field(default_factory=GuidanceSettings)
    metrics: MetricsSettings = Field(default_factory=MetricsSettings)

    @model_validator(mode="after")
    def _consistent(self) -> "Scenario":
        if not (AIRCRAFT_ROOT / self.aircraft).is_dir():
            raise _FieldError("aircraft", f"no aircraft folder {AIRCRAFT_ROOT / self.aircraft}")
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

    def resolved_roll_model(self) -> RollModel:
        """The scenario's roll model, else the aircraft's identified ``roll_model.yaml``."""
        if self.roll_model is not None:
            return self.roll_model
        return load_aircraft_roll_model(self.aircraft)

    def resolved_dict(self) -> dict[str, Any]:
        """Every default filled in, ready to write as ``scenario.yaml``."""
        d = self.model_dump(mode="json", exclude_none=False)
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
    """Read ``aircraft/<aircraft>/roll_model.yaml`` (keys ``b0, a1, a0`` at top level)."""
    path = AIRCRAFT_ROOT / aircraft / "roll_model.yaml"
    if not path.is_file():
        return RollModel()
    with path.open() as f:
        doc = yaml.safe_load(f) or {}
    return RollModel(b0=doc["b0"], a1=doc["a1"], a0=doc["a0"])


# --------------------------------------------------------------------------- loading
def parse_override(text: str) -> tuple[list[str], Any]:
    """``'a.b=v'`` -> (``['a', 'b']``, YAML-typed ``v``)."""
    if "=" not in text:
        raise ScenarioError("--set", text, "expected KEY.PATH=VALUE")
    key, _, raw = text.partition("=")
    key = key.strip()
    if not re.fullmatch(r"[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*", key):
        raise ScenarioError("--set", key, "not a dotted key path")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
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
        elif p in ("line", "circle", "box", "dubins", "segments", "arc") and parts and parts[-1] in ("mission",) + tuple(str(i) for i in range(1000)):
            continue  # discriminator tag inserted by pydantic
        elif isinstance(p, str) and p.startswith(("function-", "tagged-union")):
            continue
        else:
            parts.append(str(p))
    return ".".join(parts)


def _short_repr(value: Any, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters (a bad value may be a megabyte string)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def validate_scenario(doc: Any, source: str = "<scenario>") -> Scenario:
    """Validate a raw mapping; raise :class:`ScenarioError` naming the first bad field."""
    if not isinstance(doc, dict):
        raise ScenarioError(source, "", "a scenario must be a YAML mapping")
    try:
        return Scenario.model_validate(doc)
    except ValidationError as e:
        err = e.errors()[0]
        ctx_err = (err.get("ctx") or {}).get("error")
        if isinstance(ctx_err, _FieldError):
            raise ScenarioError(source, ctx_err.field, str(ctx_err)) from None
        field = _loc_to_path(tuple(err["loc"]))
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        elif err["type"] == "missing":
            msg = "required key is missing"
        elif msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        extra = f" (got {_short_repr(err['input'])})" if err["type"] not in ("missing", "extra_forbidden") and not isinstance(err.get("input"), dict) else ""
        raise ScenarioError(source, field, msg + extra) from None


def resolve_scenario_path(text: str) -> Path:
    """A path, or the name of a shipped scenario (``loiter_strong_wind``, ``examples/line_calm``)."""
    p = Path(text)
    if p.is_file():
        return p
    for cand in (SCENARIO_ROOT / text, SCENARIO_ROOT / f"{text}.yaml"):
        if cand.is_file():
            return cand
    hits = sorted(SCENARIO_ROOT.rglob(f"{Path(text).stem}.yaml"))
    if len(hits) == 1:
        return hits[0]
    return p  # load_scenario reports "no such scenario file" naming it


#: Largest scenario file read, bytes.
MAX_FILE_BYTES: int = 1 << 20
#: Deepest nesting of mappings/lists in a scenario document.
MAX_DEPTH: int = 32
#: Most values (mapping keys, list items and scalars, aliases counted once per use) in a
#: scenario document: bounds the work of validating one, e.g. of a "billion laughs" file
#: whose few lines of anchors expand to millions of values.
MAX_NODES: int = 100_000


def check_document_size(doc: Any, source: str) -> None:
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
                                "(YAML aliases expanded); a scenario is far smaller")
        if isinstance(node, (dict, list, tuple, set)):
            if len(path) >= MAX_DEPTH:
                raise ScenarioError(source, ".".join(path), f"nested deeper than {MAX_DEPTH} levels")
            items = node.items() if isinstance(node, dict) else enumerate(node)
            for k, v in items:
                stack.append((v, path + (str(k),)))


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read, override and validate a scenario file (safe YAML loader only).

    Anything wrong with the file raises :class:`ScenarioError`: missing, larger than
    :data:`MAX_FILE_BYTES`, not UTF-8 text, not YAML (tags other than the standard ones
    included), nested too deeply or expanding to too many values
    (:func:`check_document_size`), or failing validation."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise ScenarioError(source, "", "no such scenario file")
    try:
        with path.open("rb") as fb:
            raw = fb.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ScenarioError(source, "", f"cannot read the file: {e.strerror or e}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(source, "", f"larger than {MAX_FILE_BYTES} bytes; not a scenario file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(source, "", f"not UTF-8 text (byte {e.start}: {raw[e.start:e.start + 1]!r})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ScenarioError(source, "", f"not valid YAML: {e}") from None
    except RecursionError:
        raise ScenarioError(source, "", f"nested deeper than {MAX_DEPTH} levels") from None
    check_document_size(doc, source)
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ScenarioError(source, "", "a scenario must be a YAML mapping")
    if overrides:
        try:
            apply_overrides(doc, overrides)
        except ScenarioError as e:
            raise ScenarioError(source, e.field, f"--set: {e.message}") from None
    return validate_scenario(doc, source)


def dump_scenario(scn: Scenario, path: str | Path) -> None:
    """Write the fully resolved scenario as YAML (atomically: temporary name, then rename)."""
    write_text_atomic(path, yaml.safe_dump(scn.resolved_dict(), sort_keys=False))

"""Campaign files: schema, validation and expansion into resolved runs (docs/campaigns.md).

A campaign is YAML read with a safe loader::

    name: wind_rose
    scenarios: [paper/loiter_strong_wind, examples/box]   # shipped names or paths
    controllers: [nmpc, l1]
    set: {duration_s: 120}                  # fixed overrides (dotted keys, as --set)
    grid:                                   # full factorial (optional)
      wind.steady.speed_mps: [0, 4, 8, 12]
      wind.steady.from_deg: [0, 90, 180, 270]
      estimation.wind_error_ne_mps: {polar: {magnitude: [0, 1, 2], toward_deg: [0, 90, 180, 270]}}
    random: {n: 20, seed: 0, keys: {initial.heading_deg: {uniform: [0, 360]}}}
    seeds: [1, 2, 3]
    keep: metrics                           # metrics | timeseries | all

Every run is a base scenario with a list of ``--set`` overrides (``set``, then the grid
values, then the random values, then ``seed`` and ``guidance.controller``) applied to its
raw YAML and validated by :func:`harness.scenario.validate_scenario`, exactly as
``harness run BASE --set ... --seed N --controller C`` would. :func:`load_campaign` builds
and validates *every* run before anything is flown, so a key that the scenario schema does
not know, a value it refuses, or a start past the end of a non-looped mission
(:func:`harness.preflight.check_mission_start`, as ``harness run`` checks it; no JSBSim
trim) fails as a :class:`~harness.scenario.ScenarioError` naming the campaign file and the
campaign field (``grid.wind.steady.speed_mps``).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import ConfigDict, Field, ValidationError

from harness.campaign import CAMPAIGN_ROOT
from harness.interrupt import raise_if_stopped
from harness.preflight import check_mission_start
from harness.resources import named_file, shipped_campaigns
from harness.scenario import (
    DOTTED_KEY,
    NoBoolForNumbers,
    Scenario,
    ScenarioError,
    apply_overrides,
    did_you_mean,
    read_scenario_doc,
    read_yaml_file,
    resolve_scenario_path,
    validate_scenario,
    validation_problem,
)

log = logging.getLogger(__name__)

#: What each run leaves on disk besides its row in ``runs.csv``.
Keep = Literal["metrics", "timeseries", "all"]
#: Scenario keys a campaign sets through its own fields (``seeds``, ``controllers``).
RESERVED_KEYS: dict[str, str] = {"seed": "seeds", "guidance.controller": "controllers"}
#: Most runs a campaign may plan unless ``--max-runs`` raises it (docs/campaigns.md): about a
#: day of runs on a few dozen cores, and a plan that fits in memory.
DEFAULT_MAX_RUNS: int = 100_000
#: Polar grid components are rounded to this many decimals (so 90 deg gives exactly 0 north).
POLAR_DECIMALS: int = 12


class _Model(NoBoolForNumbers):
    model_config = ConfigDict(extra="forbid")


class PolarValues(_Model):
    """A 2-vector grid axis given as magnitude x direction: ``[m cos d, m sin d]`` (north,
    east), ``d`` the direction the vector points toward, clockwise from north, degrees.
    A zero magnitude has no direction and is flown once (with the first ``toward_deg``)."""

    magnitude: Annotated[list[Annotated[float, Field(ge=0)]], Field(min_length=1)]
    toward_deg: Annotated[list[float], Field(min_length=1)]


class PolarAxis(_Model):
    polar: PolarValues


class RandomKey(_Model):
    """One randomly drawn key: ``uniform: [lo, hi]`` (numbers or equal-length vectors, each
    component uniform on its interval) or ``choice: [v1, v2, ...]`` (equally likely)."""

    uniform: tuple[Any, Any] | None = None
    choice: Annotated[list[Any], Field(min_length=1)] | None = None


class RandomDraws(_Model):
    """``n`` draws, each drawing every key once; ``seed`` seeds the generator (numpy PCG64)."""

    n: Annotated[int, Field(ge=1)]
    seed: Annotated[int, Field(ge=0)] = 0
    keys: Annotated[dict[str, RandomKey], Field(min_length=1)]


class CampaignFile(_Model):
    """The campaign file as written (checked further by :func:`load_campaign`)."""

    name: Annotated[str, Field(pattern=r"^[a-z0-9_-]+$")]
    description: str = ""
    scenarios: Annotated[list[str], Field(min_length=1)]
    controllers: Annotated[list[str], Field(min_length=1)]
    set: dict[str, Any] = Field(default_factory=dict)
    grid: dict[str, Any] = Field(default_factory=dict)
    random: RandomDraws | None = None
    seeds: Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=1)] | None = None
    keep: Keep = "metrics"


@dataclass(frozen=True, eq=False)
class PlannedRun:
    """One run of a campaign, resolved and validated.

    Attributes
    ----------
    run_id : 16 hex digits of the SHA-256 of the resolved scenario (every default filled
        in, controller included) and the controller: equal ids fly identically
    scenario : the base scenario's ``name``
    base : the base scenario as the campaign file names it; ``base_path`` the file
    controller, seed : guidance law and turbulence/noise seed of this run
    overrides : the ``--set`` texts applied to the base (without seed and controller):
        ``harness run <base_path> --controller C --seed N --set ...`` flies the same run
    varied : varied-key column -> value (grid and random keys; vectors one column per
        component, ``key.0``, ``key.1``; polar axes ``key.magnitude``, ``key.toward_deg``)
    condition : label of the condition (the varied values; seeds and controllers excluded)
    resolved : the validated scenario the run flies
    """

    run_id: str
    scenario: str
    base: str
    base_path: Path
    controller: str
    seed: int
    overrides: tuple[str, ...]
    varied: dict[str, Any]
    condition: str
    resolved: Scenario

    def command(self) -> str:
        """The stand-alone ``harness run`` command line of this run."""
        sets = " ".join(f"--set '{o}'" for o in self.overrides)
        return f"harness run {self.base_path} --controller {self.controller} --seed {self.seed} {sets}".rstrip()


@dataclass(eq=False)
class Campaign:
    """A loaded campaign: the file, its source text and every planned run, in plan order
    (base scenario, condition, seed, controller); ``collapsed`` counts the combinations not
    planned because an earlier run flies the same (a calm wind from every direction)."""

    spec: CampaignFile
    source: Path
    text: str
    runs: list[PlannedRun]
    varied_columns: list[str]
    conditions: list[str] = field(default_factory=list)
    #: Combinations left out because they fly what an earlier run flies (:func:`flight_key`).
    collapsed: int = 0

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def keep(self) -> str:
        return self.spec.keep


@dataclass(frozen=True)
class _Axis:
    """One varied dimension: the scenario key it sets, per level the value and the columns."""

    origin: str                      # campaign field path, e.g. ``grid.wind.steady.speed_mps``
    key: str
    values: tuple[Any, ...]
    columns: tuple[dict[str, Any], ...]


class _FieldProblem(ValueError):
    def __init__(self, field_path: str, message: str) -> None:
        self.field = field_path
        super().__init__(message)


# --------------------------------------------------------------------------- helpers
def resolve_campaign_path(text: str) -> Path:
    """A path, or the name of a shipped campaign (``wind_rose`` -> ``scenarios/campaigns/wind_rose.yaml``)."""
    return named_file(text, CAMPAIGN_ROOT) or Path(text)


def override_text(key: str, value: Any) -> str:
    """``key=value`` as ``--set`` takes it, the value written as YAML that reads back equal.

    Raises
    ------
    ValueError
        the value does not survive the YAML round trip (it cannot be a scenario value)
    """
    text = yaml.safe_dump(value, default_flow_style=True, width=1 << 30, sort_keys=False).strip()
    if text.endswith("\n..."):
        text = text[: -len("\n...")].strip()
    elif text.endswith("..."):
        text = text[:-3].strip()
    if "\n" in text or yaml.safe_load(text) != value:
        raise ValueError(f"value {value!r} cannot be written as a one-line YAML override")
    return f"{key}={text}"


def flatten_value(key: str, value: Any) -> dict[str, Any]:
    """Columns for one varied value: a scalar under ``key``; lists and mappings dotted
    (``key.0``, ``key.sub``), recursively."""
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(flatten_value(f"{key}.{k}", v))
        return out
    if isinstance(value, (list, tuple)):
        out = {}
        for i, v in enumerate(value):
            out.update(flatten_value(f"{key}.{i}", v))
        return out
    return {key: value}


def condition_label(varied: Mapping[str, Any]) -> str:
    """``k1=v1, k2=v2`` (numbers with ``%g``), or ``base`` when nothing varies."""
    if not varied:
        return "base"
    return ", ".join(f"{k}={format(v, 'g') if isinstance(v, float) else v}" for k, v in varied.items())


def run_id_of(resolved: Scenario, controller: str) -> str:
    """16 hex digits of the SHA-256 of the resolved scenario (:meth:`Scenario.resolved_dict`;
    the aircraft's roll model file is parsed once per version on disk) and the controller."""
    doc = {"scenario": resolved.resolved_dict(), "controller": controller}
    blob = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _flown_wind(steady: Mapping[str, Any]) -> dict[str, float]:
    """A resolved steady wind as the vector it blows (m/s, rounded to :data:`POLAR_DECIMALS`):
    the same for every form and direction of one wind (a calm wind from anywhere)."""
    from harness.frames import wind_from_speed_dir

    if steady.get("speed_mps") is not None:
        n, e = wind_from_speed_dir(float(steady["speed_mps"]), float(steady["from_deg"]))
    else:
        n, e = float(steady.get("north_mps") or 0.0), float(steady.get("east_mps") or 0.0)
    d = float(steady.get("down_mps") or 0.0)
    return {k: round(v, POLAR_DECIMALS) + 0.0 for k, v in (("north_mps", n), ("east_mps", e), ("down_mps", d))}


def flight_key(resolved: Scenario, controller: str) -> str:
    """16 hex digits of the SHA-256 of what a run flies: the resolved scenario with every
    steady wind (``wind.steady``, each ``wind.schedule`` entry) as the vector it blows and
    the free-text ``description`` left out, and the controller. Two runs with equal keys fly
    the same flight (a wind of speed 0 from 0 and from 90 deg, or 4 m/s given as a vector and
    as speed and direction), whatever their :func:`run_id_of`."""
    doc = resolved.resolved_dict()
    doc.pop("description", None)
    wind = doc.get("wind") or {}
    if "steady" in wind:
        wind["steady"] = _flown_wind(wind["steady"])
    for change in wind.get("schedule") or []:
        change["steady"] = _flown_wind(change["steady"])
    blob = json.dumps({"scenario": doc, "controller": controller}, sort_keys=True, separators=(",", ":"),
                      allow_nan=False)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _check_key(origin: str, key: str) -> None:
    if not DOTTED_KEY.fullmatch(key):
        raise _FieldProblem(origin, "not a dotted scenario key")
    if key in RESERVED_KEYS:
        raise _FieldProblem(origin, f"set {key} through the campaign's `{RESERVED_KEYS[key]}` field")


def _grid_axis(key: str, raw: Any) -> _Axis:
    origin = f"grid.{key}"
    _check_key(origin, key)
    if isinstance(raw, Mapping):
        try:
            polar = PolarAxis.model_validate(raw).polar
        except ValidationError as e:
            sub, message = validation_problem(e, PolarAxis)
            raise _FieldProblem(f"{origin}.{sub}" if sub else origin, message) from None
        values, columns = [], []
        for m, d in itertools.product(polar.magnitude, polar.toward_deg):
            if m == 0.0 and any(v == [0.0, 0.0] for v in values):
                continue  # a zero vector has no direction: flown once
            vec = [round(m * math.cos(math.radians(d)), POLAR_DECIMALS) + 0.0,
                   round(m * math.sin(math.radians(d)), POLAR_DECIMALS) + 0.0]
            values.append(vec)
            columns.append({f"{key}.magnitude": float(m), f"{key}.toward_deg": float(d)})
        return _Axis(origin, key, tuple(values), tuple(columns))
    if not isinstance(raw, list) or not raw:
        raise _FieldProblem(origin, "expected a non-empty list of values or "
                                    "{polar: {magnitude: [...], toward_deg: [...]}}")
    return _Axis(origin, key, tuple(raw), tuple(flatten_value(key, v) for v in raw))


def _draw(rng: np.random.Generator, origin: str, spec: RandomKey) -> Any:
    if (spec.uniform is None) == (spec.choice is None):
        raise _FieldProblem(origin, "give exactly one of uniform: [lo, hi] or choice: [...]")
    if spec.choice is not None:
        return copy.deepcopy(spec.choice[int(rng.integers(len(spec.choice)))])
    lo, hi = spec.uniform  # type: ignore[misc]
    lo_v, hi_v = np.asarray(lo), np.asarray(hi)
    if lo_v.shape != hi_v.shape or lo_v.ndim > 1 or not (np.issubdtype(lo_v.dtype, np.number)
                                                       and np.issubdtype(hi_v.dtype, np.number)):
        raise _FieldProblem(f"{origin}.uniform", "lo and hi must be numbers or vectors of one length")
    if np.any(hi_v < lo_v):
        raise _FieldProblem(f"{origin}.uniform", "hi must not be below lo")
    x = rng.uniform(lo_v.astype(float), hi_v.astype(float))
    return float(x) if lo_v.ndim == 0 else [float(v) for v in x]


def _random_levels(draws: RandomDraws | None) -> list[tuple[list[tuple[str, Any]], dict[str, Any]]]:
    """Per draw: ``[(key, value), ...]`` and the columns (``random.draw`` first)."""
    if draws is None:
        return [([], {})]
    for key in draws.keys:
        _check_key(f"random.keys.{key}", key)
    rng = np.random.default_rng(draws.seed)
    levels = []
    for i in range(draws.n):
        pairs = [(k, _draw(rng, f"random.keys.{k}", s)) for k, s in draws.keys.items()]
        cols: dict[str, Any] = {"random.draw": i}
        for k, v in pairs:
            cols.update(flatten_value(k, v))
        levels.append((pairs, cols))
    return levels


def _blame(scn_field: str, keys: Sequence[tuple[str, str]]) -> str | None:
    """The campaign field (``grid.a.b``) whose scenario key caused an error at ``scn_field``."""
    for origin, key in keys:
        if key == scn_field or key.startswith(scn_field + ".") or scn_field.startswith(key + "."):
            return origin
    return None


# --------------------------------------------------------------------------- loading
def planned_run_count(spec: CampaignFile) -> int:
    """How many runs ``spec`` expands into, counted without expanding it: base scenarios x
    grid levels (the product of the axis lengths, a polar axis's zero vector once) x random
    draws x seeds x controllers. Raises the grid's own :class:`_FieldProblem` when an axis
    is malformed."""
    count = len(spec.scenarios) * len(spec.controllers) * (len(spec.seeds) if spec.seeds else 1)
    count *= spec.random.n if spec.random is not None else 1
    for key, raw in spec.grid.items():
        count *= _axis_length(key, raw)
    return count


def _axis_length(key: str, raw: Any) -> int:
    if isinstance(raw, Mapping):
        return len(_grid_axis(key, raw).values)  # magnitude x direction levels: a few dozen at most
    if not isinstance(raw, list) or not raw:
        return len(_grid_axis(key, raw).values)  # raises the axis's own message
    return len(raw)


def load_campaign(path: str | Path, *, max_runs: int = DEFAULT_MAX_RUNS) -> Campaign:
    """Read a campaign file, expand it into runs and validate every one of them.

    Parameters
    ----------
    path : the campaign file
    max_runs : most runs a campaign may plan (``harness sweep --max-runs``); the count is
        the product of the axis lengths (:func:`planned_run_count`), known before anything
        is expanded

    Raises
    ------
    ScenarioError
        naming the campaign file and the campaign field (for a run the scenario schema
        refuses, also the base scenario, its field and the offending combination); a
        campaign of more than ``max_runs`` runs, with the count
    harness.interrupt.StoppedBeforeWork
        a stop signal (SIGINT/SIGTERM under the CLI) arrived while the runs were planned
    """
    path = Path(path)
    source = str(path)
    if not path.exists():
        names = [p.stem for p in shipped_campaigns()]
        raise ScenarioError(source, "", "no such campaign file; the shipped campaigns are "
                            + (", ".join(names) or "none") + did_you_mean(path.stem, names))
    doc, text = read_yaml_file(path, "campaign")
    if not isinstance(doc, dict):
        raise ScenarioError(source, "", "a campaign must be a YAML mapping")
    try:
        spec = CampaignFile.model_validate(doc)
    except ValidationError as e:
        raise ScenarioError(source, *validation_problem(e, CampaignFile)) from None
    try:
        count = planned_run_count(spec)
        if count > max_runs:
            raise _FieldProblem("grid" if spec.grid else "seeds",
                                f"the campaign plans {count} runs ({_count_text(spec)}), more than the limit of "
                                f"{max_runs}; shrink it, or raise the limit with --max-runs {count}")
        log.info("campaign %s: planning %d runs", spec.name, count)
        return _expand(spec, path, text)
    except _FieldProblem as e:
        raise ScenarioError(source, e.field, str(e)) from None


def _count_text(spec: CampaignFile) -> str:
    """``2 scenarios x 3 controllers x 10 seeds x 10^7 grid levels`` for the limit's message."""
    parts = [f"{len(spec.scenarios)} scenarios", f"{len(spec.controllers)} controllers"]
    if spec.seeds:
        parts.append(f"{len(spec.seeds)} seeds")
    if spec.random is not None:
        parts.append(f"{spec.random.n} random draws")
    if spec.grid:
        parts.append(" x ".join(f"{_axis_length(k, v)} {k}" for k, v in spec.grid.items()))
    return " x ".join(parts)


def _expand(spec: CampaignFile, path: Path, text: str) -> Campaign:
    from controllers.registry import available, unknown_message

    source = str(path)
    for i, c in enumerate(spec.controllers):
        if c not in available():  # a plug-in that failed to load is named with its error
            raise _FieldProblem(f"controllers.{i}", unknown_message(c))
    if len(set(spec.controllers)) != len(spec.controllers):
        raise _FieldProblem("controllers", "a controller is listed twice")
    if spec.seeds is not None and len(set(spec.seeds)) != len(spec.seeds):
        raise _FieldProblem("seeds", "a seed is listed twice")
    for key in spec.set:
        _check_key(f"set.{key}", key)
    axes = [_grid_axis(k, v) for k, v in spec.grid.items()]
    levels = _random_levels(spec.random)
    random_keys = list(spec.random.keys) if spec.random else []
    varied_keys = [a.key for a in axes] + random_keys
    for i, key in enumerate(varied_keys):
        origin = axes[i].origin if i < len(axes) else f"random.keys.{key}"
        if key in varied_keys[:i]:
            raise _FieldProblem(origin, "the key is varied twice (grid and random)")
        if key in spec.set:
            raise _FieldProblem(origin, f"the key is also fixed in set.{key}")
    blame_keys = ([(a.origin, a.key) for a in axes] + [(f"random.keys.{k}", k) for k in random_keys]
                  + [(f"set.{k}", k) for k in spec.set] + [("seeds", "seed")])
    fixed = [override_text(k, v) for k, v in spec.set.items()]

    conditions: list[tuple[list[str], dict[str, Any]]] = []
    for i, combo in enumerate(itertools.product(*(range(len(a.values)) for a in axes))):
        if i % 1024 == 0:
            raise_if_stopped("planning the campaign")
        grid_over = [override_text(a.key, a.values[j]) for a, j in zip(axes, combo)]
        grid_cols: dict[str, Any] = {}
        for a, j in zip(axes, combo):
            grid_cols.update(a.columns[j])
        for pairs, rcols in levels:
            conditions.append((grid_over + [override_text(k, v) for k, v in pairs], {**grid_cols, **rcols}))
    varied_columns = list(dict.fromkeys(c for _, cols in conditions for c in cols))

    runs: list[PlannedRun] = []
    seen: dict[str, PlannedRun] = {}
    flights: set[str] = set()
    collapsed = 0
    names: dict[str, str] = {}
    for si, ref in enumerate(spec.scenarios):
        base_path = _resolve_base(ref, path)
        try:  # read exactly as `harness run BASE` reads it (size, text, depth, aircraft folder)
            base_doc = read_scenario_doc(base_path)
        except ScenarioError as e:
            raise ScenarioError(source, f"scenarios.{si}", f"{ref}: {e.message}") from None
        for overrides, cols in conditions:
            for seed in spec.seeds if spec.seeds is not None else [None]:
                for controller in spec.controllers:
                    raise_if_stopped("planning the campaign")  # validating a run takes a millisecond
                    tail = ([] if seed is None else [f"seed={seed}"]) + [f"guidance.controller={controller}"]
                    scn = _validated(base_doc, base_path, fixed + overrides + tail, source, f"scenarios.{si}",
                                     blame_keys, cols)
                    if scn.name in names and names[scn.name] != ref:
                        raise _FieldProblem(f"scenarios.{si}", f"scenario name {scn.name!r} is also the name of "
                                                               f"{names[scn.name]}; base scenarios need distinct names")
                    names[scn.name] = ref
                    rid = run_id_of(scn, controller)
                    if rid in seen:
                        raise _FieldProblem(f"scenarios.{si}", f"two runs resolve to the same scenario "
                                            f"({seen[rid].condition} and {condition_label(cols)}); "
                                            "remove the duplicate value")
                    flight = flight_key(scn, controller)
                    if flight in flights:  # physically an earlier run (a calm wind from another direction)
                        collapsed += 1
                        continue
                    flights.add(flight)
                    run = PlannedRun(run_id=rid, scenario=scn.name, base=ref, base_path=base_path,
                                     controller=controller, seed=scn.seed, overrides=tuple(fixed + overrides),
                                     varied={c: cols.get(c) for c in varied_columns},
                                     condition=condition_label(cols), resolved=scn)
                    seen[rid] = run
                    runs.append(run)
    late = {w: r for r in runs for w in r.resolved.late_wind_warnings()}
    for warning, r in late.items():  # once per distinct message, not once per run
        log.warning("%s: %s (%s, e.g. %s)", source, warning, r.base, r.condition)
    if collapsed:
        log.info("campaign %s: %d combinations fly what an earlier run flies; each flown once", spec.name, collapsed)
    return Campaign(spec=spec, source=path, text=text, runs=runs, varied_columns=varied_columns,
                    conditions=list(dict.fromkeys(r.condition for r in runs)), collapsed=collapsed)


def _resolve_base(ref: str, campaign_path: Path) -> Path:
    local = campaign_path.parent / ref
    for cand in (local, local.with_suffix(".yaml")):
        if cand.is_file():
            return cand
    return resolve_scenario_path(ref)


def _validated(base_doc: dict[str, Any], base_path: Path, overrides: list[str], source: str, scn_field: str,
               blame_keys: Sequence[tuple[str, str]], cols: Mapping[str, Any]) -> Scenario:
    doc = copy.deepcopy(base_doc)
    where = f" (with {condition_label(dict(cols))})" if cols else ""
    try:
        apply_overrides(doc, overrides)
        scn = validate_scenario(doc, str(base_path))
        check_mission_start(scn, str(base_path))  # what `harness run` refuses before flying
        return scn
    except ScenarioError as e:
        origin = _blame(e.field, blame_keys) or scn_field
        if e.field == "initial" and origin == scn_field:  # a start past the end: the varied mission's fault
            origin = _blame("mission", blame_keys) or scn_field
        what = ("unknown scenario key" + e.message[len("unknown key"):] if e.message.startswith("unknown key")
                else e.message)
        raise ScenarioError(source, origin, f"{what} ({base_path}: {e.field}{where})") from None

"""Tuned guidance gains: the reference defaults or the aircraft's tuned values (docs/tuning.md).

The tunable keys of a guidance law (:data:`TUNABLE`: the period and damping of the baseline
laws L1 and NPFG; the NMPC's ``tracking_weight_scale`` and ``disturbance_tau_s``) come, for
each key a scenario does not set itself, from one of two sources chosen by
``guidance.baseline_gains``:

- ``tuned`` (default): ``<aircraft folder>/guidance.yaml``, written by ``harness tune``;
  an aircraft without tuned values for a controller falls back to the reference defaults
  and says so (source ``px4``);
- ``px4``: the reference defaults, the defaults of the settings models: PX4's parameter
  defaults for the baselines (``FW_L1_PERIOD`` 20 s, ``FW_L1_DAMPING`` 0.75;
  ``NPFG_PERIOD`` 10 s, ``NPFG_DAMPING`` 0.7), the untuned ``NmpcSettings`` defaults for
  the NMPC.

A key the scenario gives explicitly always wins. The source of the values a run flew is
one of ``tuned``, ``px4``, ``scenario`` (both keys given), ``scenario+tuned`` or
``scenario+px4`` (one given, the other from the source); it is written to ``metrics.json``
as ``guidance_gains`` (:meth:`harness.scenario.GuidanceSettings.gains_of`).

What was filled in is recorded on the validated scenario, beside the numbers, as
``guidance.<controller>.filled`` = ``{source, <key>: value, ...}`` (the filled keys only),
so the resolved ``scenario.yaml`` says where its numbers came from. Validating such a file
again fills nothing (both keys are set) and takes the record for every key whose value is
still the recorded one: re-flying a run directory flies the same numbers, whatever the
aircraft's ``guidance.yaml`` holds by then, and reports the same source; a key changed
since (``--set``, an edit) counts as the scenario's.

``guidance.yaml`` layout::

    l1:
      period_s: 14.0
      damping: 0.8
      tuning: {...}      # provenance written by harness tune (free form, not read)
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from harness.resources import AircraftFileError, aircraft_dir, read_aircraft_yaml

#: Controllers whose gains ``harness tune`` searches, and the keys it tunes (exactly two each).
TUNABLE: dict[str, tuple[str, ...]] = {"l1": ("period_s", "damping"), "npfg": ("period_s", "damping"),
                                       "nmpc": ("tracking_weight_scale", "disturbance_tau_s")}
#: The tunable keys of the shipped laws (:data:`TUNABLE` also holds the tunable plug-ins',
#: harness/guidance_laws.py): the ``guidance_gains`` keys every run's ``metrics.json`` has.
SHIPPED_TUNABLE: dict[str, tuple[str, ...]] = dict(TUNABLE)
#: What the reference defaults (``baseline_gains: px4``, the values a tuning is measured against) are, per
#: controller, in words.
REFERENCE_NAME: dict[str, str] = {"l1": "PX4's defaults", "npfg": "PX4's defaults", "nmpc": "the NmpcSettings defaults"}
#: The tuned-values file of an aircraft folder.
GUIDANCE_FILE = "guidance.yaml"
#: ``guidance.baseline_gains`` values.
TUNED, PX4 = "tuned", "px4"
SCENARIO = "scenario"
#: Section of a controller's entry in ``guidance.yaml`` holding the provenance (not read).
PROVENANCE_KEY = "tuning"
#: Key of a tunable controller's settings recording what was filled in (``{source, <key>: value}``).
FILLED_KEY = "filled"


class GainsFileError(ValueError):
    """``guidance.yaml`` cannot be used: the message names the file and the field."""


def guidance_file(aircraft: str) -> Path:
    """``<aircraft folder>/guidance.yaml`` (not checked to exist)."""
    return aircraft_dir(aircraft) / GUIDANCE_FILE


def tunable_settings(guidance: Any) -> dict[str, BaseModel]:
    """Controller name -> its settings model on ``guidance`` for every tunable controller
    (a ``guidance`` section without one of them leaves it out)."""
    out = {}
    for ctrl in TUNABLE:
        settings = getattr(guidance, ctrl, None)
        if isinstance(settings, BaseModel):
            out[ctrl] = settings
    return out


def px4_defaults(settings_type: type[BaseModel], ctrl: str) -> dict[str, float]:
    """The reference defaults of a controller (``baseline_gains: px4``): the field defaults of its
    settings model (PX4's parameter defaults for L1/NPFG, the untuned ``NmpcSettings`` defaults)."""
    return {k: float(settings_type.model_fields[k].default) for k in TUNABLE[ctrl]}


def tuned_gains(aircraft: str, settings_types: dict[str, type[BaseModel]]) -> dict[str, dict[str, float]]:
    """The tuned values of ``aircraft`` (controller -> {key: value}); empty without a file.

    Each section is validated by the controller's own settings model
    (``settings_types[ctrl]``), so a tuned value obeys the same bounds as one written in a
    scenario. Sections of tunable controllers absent from this build are ignored.

    Raises
    ------
    GainsFileError
        the file is not YAML, not a mapping, names an unknown controller, or a value is
        missing or out of bounds (the message names the file and the field)
    """
    path = guidance_file(aircraft)
    doc = _gains_doc(path)  # only read here: no copy (every scenario validation comes here)
    out: dict[str, dict[str, float]] = {}
    for ctrl, section in doc.items():
        if ctrl not in TUNABLE:
            raise GainsFileError(f"{path}: {ctrl}: unknown controller section (a guidance-law plug-in's that is not "
                                 f"installed?); tunable: {', '.join(TUNABLE)}")
        if ctrl not in settings_types:
            continue  # a law the caller did not ask for
        if not isinstance(section, dict):
            raise GainsFileError(f"{path}: {ctrl}: expected a mapping with {', '.join(TUNABLE[ctrl])}")
        values = {k: v for k, v in section.items() if k != PROVENANCE_KEY}
        for k in TUNABLE[ctrl]:
            if k not in values:
                raise GainsFileError(f"{path}: {ctrl}.{k}: required key is missing")
        extra = sorted(set(values) - set(TUNABLE[ctrl]))
        if extra:
            raise GainsFileError(f"{path}: {ctrl}.{extra[0]}: unknown key")
        try:
            model = settings_types[ctrl].model_validate(values)
        except ValidationError as e:
            err = e.errors()[0]
            field = ".".join(str(p) for p in err["loc"])
            raise GainsFileError(f"{path}: {ctrl}.{field}: {err['msg']} (got {err.get('input')!r})") from None
        out[ctrl] = {k: float(getattr(model, k)) for k in TUNABLE[ctrl]}
    return out


def read_gains_file(path: Path) -> dict[str, Any]:
    """The mapping in a ``guidance.yaml`` as written (empty when there is none), parsed once per
    version on disk; a copy, free to change.

    Raises
    ------
    GainsFileError
        not YAML, or not a mapping
    """
    return copy.deepcopy(_gains_doc(path))


def _gains_doc(path: Path) -> dict[str, Any]:
    """The parsed ``guidance.yaml`` shared by every caller (not to be changed), once per version."""
    if not path.is_file():
        return {}
    st = path.stat()
    return _read_gains_file(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=32)
def _read_gains_file(path: str, mtime_ns: int, size: int) -> dict[str, Any]:  # noqa: ARG001 - cache key
    try:
        return read_aircraft_yaml(Path(path))
    except AircraftFileError as e:
        raise GainsFileError(str(e)) from None


def gains_source(filled: dict[str, Any] | None, ctrl: str) -> str:
    """The source of a controller's gains from the record of what was filled in
    (``{source, <key>: value, ...}``, empty or None when nothing was): ``scenario``, the
    record's source (every key filled) or ``scenario+<source>``."""
    n = sum(1 for k in TUNABLE[ctrl] if (filled or {}).get(k) is not None)
    if n == 0:
        return SCENARIO
    return str(filled["source"]) if n == len(TUNABLE[ctrl]) else f"{SCENARIO}+{filled['source']}"


def _record(settings: BaseModel) -> dict[str, Any]:
    """The ``filled`` record a settings model was given (empty without one, or for a model without the key)."""
    rec = getattr(settings, FILLED_KEY, None)
    if isinstance(rec, BaseModel):
        rec = rec.model_dump(exclude_none=True)
    return dict(rec or {})


def resolve_gains(guidance: Any, aircraft: str) -> dict[str, dict[str, Any]]:
    """Fill the tunable keys a scenario did not set, in place; return, per controller, the
    record of what was filled in (:func:`gains_source` reads the source off it).

    A settings model that sets every key and holds a ``filled`` record (a resolved
    scenario read again) keeps the record for the keys whose values still equal it.

    Parameters
    ----------
    guidance : the validated ``guidance`` section (``baseline_gains`` and one settings
        model per tunable controller present in this build)
    aircraft : the scenario's aircraft (name or folder)

    Returns
    -------
    dict
        controller -> ``{"source": "tuned" | "px4", <key>: value, ...}`` (the filled keys),
        or ``{}`` when every key is the scenario's own

    Raises
    ------
    GainsFileError
        the aircraft's ``guidance.yaml`` is needed and cannot be used
    """
    present = tunable_settings(guidance)
    tuned: dict[str, dict[str, float]] = {}
    if guidance.baseline_gains == TUNED and any(
            set(TUNABLE[c]) - s.model_fields_set for c, s in present.items()):
        tuned = tuned_gains(aircraft, {c: type(s) for c, s in present.items()})
    records: dict[str, dict[str, Any]] = {}
    for ctrl, settings in present.items():
        keys = TUNABLE[ctrl]
        given = [k for k in keys if k in settings.model_fields_set]
        if len(given) == len(keys):
            old = _record(settings)
            kept = {k: old[k] for k in keys if k in old and old[k] == getattr(settings, k)}
            records[ctrl] = {"source": old["source"], **kept} if kept else {}
            continue
        values = tuned.get(ctrl)
        base = TUNED if values is not None else PX4
        if values is None:
            values = px4_defaults(type(settings), ctrl)
        filled = {k: values[k] for k in keys if k not in given}
        for k, v in filled.items():
            setattr(settings, k, v)
        records[ctrl] = {"source": base, **filled}
    return records

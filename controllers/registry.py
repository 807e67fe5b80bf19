"""Guidance laws by name (``guidance.controller`` / ``--controller``): the registry.

A guidance law is a :class:`GuidanceLaw`: its name, its factory (scenario -> a
:class:`~controllers.guidance.base.Guidance`), the pydantic model of its settings (the
``guidance.<name>.*`` keys of a scenario, documented by ``harness schema``), its tunable keys
(``harness tune``), its plot colour and a description. The four shipped laws (``nmpc``,
``l1``, ``npfg``, ``scripted``) are registered here; other packages register theirs through
the entry-point group :data:`ENTRY_POINT_GROUP` (docs/guidance.md, "Writing a guidance
law")::

    [project.entry-points."fw_nmpc_harness.guidance"]
    my_law = "my_package.guidance:LAW"

The entry point's name is the law's name; it loads a :class:`GuidanceLaw` (or a callable
returning one). A plug-in that fails to import or to validate is reported once (a warning
naming its package, the entry point and the error) and left out; every other law still
flies, and asking for it is bad input naming the plug-in and its error
(:func:`check_available`). ``FW_NMPC_HARNESS_PLUGINS=0`` in the environment loads no
plug-in (the shipped laws only).
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from controllers.guidance.base import Guidance

log = logging.getLogger(__name__)

#: The entry-point group third-party guidance laws register in.
ENTRY_POINT_GROUP = "fw_nmpc_harness.guidance"
#: Set to ``0`` to load no plug-in.
PLUGINS_ENV = "FW_NMPC_HARNESS_PLUGINS"
#: What a law's name may be (a scenario key and part of run-directory names).
NAME_PATTERN = re.compile(r"^[a-z][a-z0-9_]*$")
#: Where the shipped laws come from (:attr:`GuidanceLaw.origin`).
SHIPPED = "fw-nmpc-harness"


@dataclass(frozen=True)
class GuidanceLaw:
    """A guidance law as the harness knows it.

    Attributes
    ----------
    name : str
        ``guidance.controller`` value and the settings section ``guidance.<name>``
        (lower case, digits, ``_``).
    factory : callable or str
        ``factory(scenario) -> Guidance``, or ``"module:attr"`` naming it: builds the law for
        one run from the validated scenario (its settings are ``scenario.guidance.<name>``, the bank limit
        ``scenario.guidance.bank_limit_rad``, rad).
    settings : type or str, optional
        The pydantic model of ``guidance.<name>`` (every field with a default; its field
        docstrings or descriptions document the keys in ``harness schema``), or
        ``"module:Class"`` naming it; None: the law has no settings.
    tunable : tuple of str
        Empty, or the two numeric settings keys ``harness tune <name>`` searches (their
        defaults are the reference the tuning is measured against).
    color : str, optional
        Plot colour (``#rrggbb`` or a matplotlib name); None: one of a cycle.
    description : str
        One line for ``--help`` and the docs.
    tune_campaign : str, optional
        The default campaign file of ``harness tune <name>`` (a path; shipped laws use
        ``scenarios/campaigns/tune_<name>.yaml``).
    origin : str
        Who registered it: ``fw-nmpc-harness`` or ``<package> (entry point <name> = <value>)``;
        set by the loader.
    """

    name: str
    factory: Callable[[Any], Guidance] | str
    settings: type | str | None = None
    tunable: tuple[str, ...] = ()
    color: str | None = None
    description: str = ""
    tune_campaign: str | None = None
    origin: str = field(default=SHIPPED, compare=False)

    def settings_model(self) -> type | None:
        """The settings model (a ``"module:Class"`` reference imported)."""
        return _resolve(self.settings) if isinstance(self.settings, str) else self.settings

    def make(self, scn: Any) -> Guidance:
        """The law for one run of the validated scenario ``scn``."""
        factory = _resolve(self.factory) if isinstance(self.factory, str) else self.factory
        return factory(scn)


def _resolve(ref: str) -> Any:
    """The object a ``"module:attr.attr"`` reference names (imported on first use: an L1 run
    does not pay for building the NMPC)."""
    import importlib

    module, _, path = ref.partition(":")
    obj: Any = importlib.import_module(module)
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


#: The shipped laws, registered by reference: their settings models live in
#: harness/scenario.py (``GuidanceSettings`` declares their sections itself), their classes
#: are imported when a run builds one.
SHIPPED_LAWS: tuple[GuidanceLaw, ...] = (
    GuidanceLaw("nmpc", "controllers.guidance.nmpc.controller:NmpcGuidance.from_scenario",
                "harness.scenario:TunedNmpcSettings", ("tracking_weight_scale", "disturbance_tau_s"), "#1f77b4",
                "the lateral NMPC of Stastny et al. 2017"),
    GuidanceLaw("l1", "controllers.guidance.l1:L1Guidance.from_scenario", "harness.scenario:L1Settings",
                ("period_s", "damping"), "#ff7f0e", "PX4's L1 guidance"),
    GuidanceLaw("npfg", "controllers.guidance.npfg:NpfgGuidance.from_scenario", "harness.scenario:NpfgSettings",
                ("period_s", "damping"), "#2ca02c",
                "PX4's nonlinear path-following guidance (also sets the airspeed reference)"),
    GuidanceLaw("scripted", "controllers.guidance.scripted:ScriptedGuidance.from_scenario",
                "harness.scenario:ScriptedSettings", (), "#7f7f7f", "the bank schedule of guidance.scripted"),
)


@dataclass(frozen=True)
class FailedPlugin:
    """A plug-in left out: its entry point and why."""

    name: str
    origin: str
    error: str

    def message(self) -> str:
        return f"guidance law plug-in {self.name!r} from {self.origin} could not be loaded: {self.error}"


@dataclass
class Registry:
    """The registered laws by name, and the plug-ins that failed."""

    laws: dict[str, GuidanceLaw]
    failed: dict[str, FailedPlugin]


def _check_plugin(law: Any, ep_name: str) -> GuidanceLaw:
    """``law`` as a valid :class:`GuidanceLaw` named ``ep_name``; ``ValueError`` otherwise."""
    if callable(law) and not isinstance(law, GuidanceLaw) and not isinstance(law, type):
        law = law()
    if not isinstance(law, GuidanceLaw):
        raise ValueError(f"the entry point loads {type(law).__name__}, not a controllers.registry.GuidanceLaw")
    if law.name != ep_name:
        raise ValueError(f"the entry point is named {ep_name!r} but its law {law.name!r}")
    if not NAME_PATTERN.match(law.name):
        raise ValueError(f"name {law.name!r}: lower-case letters, digits and _ only, starting with a letter")
    if not (callable(law.factory) or isinstance(law.factory, str)):
        raise ValueError("factory is neither callable nor a 'module:attr' reference")
    model = law.settings_model()
    if model is not None:
        from pydantic import BaseModel

        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            raise ValueError(f"settings {model!r} is not a pydantic model")
        try:
            model()
        except Exception as e:  # noqa: BLE001 - reported as the plug-in's error
            raise ValueError(f"settings {model.__name__}: every key needs a default ({e})") from None
    tunable = tuple(law.tunable)
    if tunable:
        fields = set(model.model_fields) if model is not None else set()
        if len(tunable) != 2 or len(set(tunable)) != 2:
            raise ValueError(f"tunable {tunable!r}: harness tune searches exactly two keys")
        missing = [k for k in tunable if k not in fields]
        if missing:
            raise ValueError(f"tunable key {missing[0]!r} is not a field of the settings model")
    return replace(law, tunable=tunable)


def _entry_points() -> list[Any]:
    from importlib.metadata import entry_points

    return list(entry_points(group=ENTRY_POINT_GROUP))


@lru_cache(maxsize=1)
def registry() -> Registry:
    """The shipped laws and the plug-ins, loaded once per process."""
    laws = {law.name: law for law in SHIPPED_LAWS}
    failed: dict[str, FailedPlugin] = {}
    if os.environ.get(PLUGINS_ENV, "1").strip() == "0":
        return Registry(laws, failed)
    for ep in sorted(_entry_points(), key=lambda e: e.name):
        dist = getattr(getattr(ep, "dist", None), "name", None) or "an unknown package"
        origin = f"package {dist} (entry point {ep.name} = {ep.value})"
        if ep.name in laws:
            kind = "a shipped law" if laws[ep.name].origin == SHIPPED else f"the law of {laws[ep.name].origin}"
            failed.setdefault(ep.name, FailedPlugin(ep.name, origin, f"the name is taken by {kind}"))
            log.warning("%s", failed[ep.name].message())
            continue
        try:
            law = replace(_check_plugin(ep.load(), ep.name), origin=origin)
        except Exception as e:  # noqa: BLE001 - a broken plug-in must not stop the others
            failed[ep.name] = FailedPlugin(ep.name, origin, f"{type(e).__name__}: {e}")
            log.warning("%s", failed[ep.name].message())
            continue
        laws[law.name] = law
    return Registry(laws, failed)


def mark_failed(name: str, error: str) -> None:
    """Leave out a registered plug-in found unusable later (its settings cannot be built),
    reporting it once as a plug-in that failed to load."""
    reg = registry()
    law = reg.laws.pop(name, None)
    if law is None or law.origin == SHIPPED:
        return
    reg.failed[name] = FailedPlugin(name, law.origin, error)
    log.warning("%s", reg.failed[name].message())


def laws() -> dict[str, GuidanceLaw]:
    """Name -> law, the shipped ones first."""
    return registry().laws


def get(name: str) -> GuidanceLaw:
    """The law named ``name``; ``KeyError`` with :func:`unknown_message` otherwise."""
    try:
        return laws()[name]
    except KeyError:
        raise KeyError(unknown_message(name)) from None


def available() -> list[str]:
    """Names of the controllers that exist."""
    return list(laws())


def unknown_message(name: str) -> str:
    """Why ``name`` cannot fly: a plug-in that failed (its package and error), or unknown
    (the registered names listed)."""
    bad = registry().failed.get(name)
    if bad is not None:
        return bad.message()
    return f"unknown controller {name!r}; available: {', '.join(available())}"


def check_available(name: str) -> None:
    """Raise :class:`harness.errors.BadInput` unless ``name`` is a registered law."""
    from harness.errors import BadInput

    if name not in laws():
        raise BadInput(unknown_message(name))


def make_guidance(name: str, scn) -> Guidance:
    """Build the named guidance law from a scenario; ``KeyError`` lists the known names."""
    return get(name).make(scn)

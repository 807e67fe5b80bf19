"""Guidance laws by name (``guidance.controller`` / ``--controller``)."""

from __future__ import annotations

from collections.abc import Callable

from controllers.guidance.base import Guidance


def _scripted(scn) -> Guidance:
    from controllers.guidance.scripted import ScriptedGuidance

    return ScriptedGuidance.from_scenario(scn)


def _l1(scn) -> Guidance:
    from controllers.guidance.l1 import L1Guidance

    return L1Guidance.from_scenario(scn)


def _npfg(scn) -> Guidance:
    from controllers.guidance.npfg import NpfgGuidance

    return NpfgGuidance.from_scenario(scn)


def _nmpc(scn) -> Guidance:
    from controllers.guidance.nmpc.controller import NmpcGuidance

    return NmpcGuidance.from_scenario(scn)


#: name -> factory(scenario) -> Guidance. Imports are lazy so that e.g. L1 runs do not
#: pay for building the NMPC.
REGISTRY: dict[str, Callable[..., Guidance]] = {
    "nmpc": _nmpc,
    "l1": _l1,
    "npfg": _npfg,
    "scripted": _scripted,
}


def available() -> list[str]:
    """Names of the controllers that exist."""
    return list(REGISTRY)


def make_guidance(name: str, scn) -> Guidance:
    """Build the named guidance law from a scenario; ``KeyError`` lists the known names."""
    try:
        factory = REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown controller {name!r}; available: {', '.join(available())}") from None
    return factory(scn)

"""The guidance interface shared by every outer-loop controller (``docs/architecture.md``).

The harness calls :meth:`Guidance.step` at ``rate_hz``; the returned bank reference is
held until the next call. The mission tracker (owned by the harness) hands the
controller the active and next path segments, and a few more upcoming ones.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from harness.mission.geometry import Segment
from harness.plant.state import AircraftState


@dataclass(frozen=True)
class GuidanceInput:
    """What a guidance law sees at one call.

    Attributes
    ----------
    t_s : simulation time, s
    state : aircraft state (SI, NED)
    wind_ned_mps : air-mass velocity known to guidance (truth by default), NED, m/s
    active : active path segment, or None (no mission)
    next : segment after the active one, or None
    upcoming : the segments after the active one in flying order (``upcoming[0]`` is
        ``next``), as many as the harness hands out; may be empty even when ``next`` is
        set (callers that only know the next segment)
    active_remaining_m : path length left on ``active`` before the tracker switches, m
        (the mission tracker's ``remaining_m`` after its update: ``inf`` for a loiter); None when the caller
        does not know it. Geometry alone cannot tell where on an arc that sweeps a full
        circle or more the aircraft is (its start and end are one point); the tracker can
    """

    t_s: float
    state: AircraftState
    wind_ned_mps: np.ndarray
    active: Segment | None
    next: Segment | None
    upcoming: tuple[Segment, ...] = ()
    active_remaining_m: float | None = None


@dataclass
class GuidanceOutput:
    """What a guidance law returns at one call.

    Attributes
    ----------
    bank_ref_rad : bank reference ``mu_r``, rad, within the bank limit
    solve_ms : time spent deciding, ms (NaN when not meaningful)
    status : short status text (``"ok"``, solver status, ...)
    failed : True when the controller had to fall back (solver failure, NaN)
    cost : objective value of an optimising controller, else NaN
    predicted_ne : predicted horizontal trajectory, shape (K, 2), or None
    airspeed_ref_mps : true airspeed the law asks TECS to hold, m/s; NaN (default): the
        scenario's airspeed setpoint. The run loop clamps it to the aircraft's envelope
        (``docs/guidance.md``)
    lookahead_ne : the point ``[n, e]`` (m) the law steers toward, drawn on the rerun map as
        ``world/<controller>/lookahead``, or None
    extras : free-form diagnostics of the call (not recorded)
    """

    bank_ref_rad: float
    solve_ms: float = math.nan
    status: str = "ok"
    failed: bool = False
    cost: float = math.nan
    predicted_ne: np.ndarray | None = None
    airspeed_ref_mps: float = math.nan
    lookahead_ne: np.ndarray | None = None
    extras: dict = field(default_factory=dict)


class Guidance(ABC):
    """Base class of outer-loop guidance laws.

    Subclasses set :attr:`name` and implement :meth:`step`. ``bank_limit_rad`` is the
    scenario's bank limit; the returned ``bank_ref_rad`` must respect it.
    """

    name: str = "guidance"
    diagnostics: bool = True
    """Whether :meth:`step` fills the diagnostics the run loop does not read (see
    :meth:`set_diagnostics`)."""

    @property
    def implementation(self) -> str:
        """What computes a step, for the run's ``metrics.json`` ``code_paths.guidance``:
        ``python`` unless a law runs compiled code (the NMPC names its solver path)."""
        return "python"

    def __init__(self, bank_limit_rad: float) -> None:
        self.bank_limit_rad = float(bank_limit_rad)

    def set_diagnostics(self, on: bool) -> None:
        """Whether :meth:`step` computes the diagnostics the run loop does not read
        (``GuidanceOutput.cost`` and ``extras``) where they cost time; on by default, off in
        ``harness run``. Laws that have them for free keep them; off, L1 leaves out its
        ``extras`` and the NMPC its predicted cross-track errors and plan arrays and, on the
        compiled path, its cost
        (:meth:`RtiSolver.diagnostics <controllers.guidance.nmpc.solver.RtiSolver.diagnostics>`).
        The bank and airspeed references are the same either way (one NMPC exception, a
        cost that overflows: ``docs/guidance.md``, Diagnostics)."""
        self.diagnostics = bool(on)

    def reset(self, inp: GuidanceInput) -> None:  # noqa: B027 - optional hook
        """Called once before the first :meth:`step` with the initial situation."""

    @abstractmethod
    def step(self, inp: GuidanceInput) -> GuidanceOutput:
        """Decide the bank reference for this call."""

    def clamp_bank(self, bank_rad: float) -> float:
        """Clamp to +-bank limit; NaN maps to 0 (wings level)."""
        if not math.isfinite(bank_rad):
            return 0.0
        return max(-self.bank_limit_rad, min(self.bank_limit_rad, bank_rad))

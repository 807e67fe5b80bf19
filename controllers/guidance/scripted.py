"""Scripted bank reference: plays a schedule of steps and shaped manoeuvres.

This is how the inner loop is tested and how roll identification excites the aircraft.
The reference is the sum of the held step value and every active manoeuvre:

- ``2-1-1``: +A for 2 units, -A for 1 unit, +A for 1 unit
- ``doublet``: +A for 1 unit, -A for 1 unit
- ``pulse``: +A for 1 unit
"""

from __future__ import annotations

import bisect
import math
import time

from controllers.guidance.base import Guidance, GuidanceInput, GuidanceOutput

#: Manoeuvre shapes as (duration in units, sign) pieces.
SHAPES: dict[str, tuple[tuple[float, float], ...]] = {
    "2-1-1": ((2.0, 1.0), (1.0, -1.0), (1.0, 1.0)),
    "doublet": ((1.0, 1.0), (1.0, -1.0)),
    "pulse": ((1.0, 1.0),),
}


def maneuver_value(kind: str, start_s: float, amplitude_rad: float, unit_s: float, t_s: float) -> float:
    """Value of one shaped manoeuvre at ``t_s`` (0 outside it), rad."""
    tau = t_s - start_s
    if tau < 0.0:
        return 0.0
    for units, sign in SHAPES[kind]:
        if tau < units * unit_s:
            return sign * amplitude_rad
        tau -= units * unit_s
    return 0.0


class ScriptedGuidance(Guidance):
    """Bank reference from a time schedule; ignores the path.

    Parameters
    ----------
    bank_limit_rad : references are clamped to +-this
    steps : ``[(at_s, bank_rad), ...]`` held values (0 before the first)
    maneuvers : ``[(kind, start_s, amplitude_rad, unit_s), ...]`` added on top
    """

    name = "scripted"

    def __init__(self, bank_limit_rad: float, steps: list[tuple[float, float]] | None = None,
                 maneuvers: list[tuple[str, float, float, float]] | None = None) -> None:
        super().__init__(bank_limit_rad)
        steps = sorted(steps or [])
        self._step_t = [s[0] for s in steps]
        self._step_v = [s[1] for s in steps]
        self.maneuvers = list(maneuvers or [])

    @classmethod
    def from_scenario(cls, scn) -> ScriptedGuidance:
        s = scn.guidance.scripted
        return cls(scn.guidance.bank_limit_rad,
                   [(st.at_s, math.radians(st.bank_deg)) for st in s.steps],
                   [(m.type, m.start_s, math.radians(m.amplitude_deg), m.unit_s) for m in s.maneuvers])

    def reference(self, t_s: float) -> float:
        """Unclamped scheduled bank reference at ``t_s``, rad."""
        i = bisect.bisect_right(self._step_t, t_s) - 1
        v = self._step_v[i] if i >= 0 else 0.0
        for kind, start, amp, unit in self.maneuvers:
            v += maneuver_value(kind, start, amp, unit, t_s)
        return v

    def step(self, inp: GuidanceInput) -> GuidanceOutput:
        t0 = time.perf_counter()
        bank = self.clamp_bank(self.reference(inp.t_s))
        return GuidanceOutput(bank_ref_rad=bank, solve_ms=(time.perf_counter() - t0) * 1e3)

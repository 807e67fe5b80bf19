"""Pure pursuit: steer the ground velocity toward a point a lookahead distance ahead on the path.

At each call the aim point is the point of the path ``L`` metres (along the path) ahead of
the aircraft's closest point on the active segment (continued onto the next segment when
the active one ends sooner). With ``eta`` the angle from the ground velocity to the line of
sight to the aim point (positive to the right) and ``d`` the distance to it, the lateral
acceleration of the circle through the aircraft and the aim point is
``a = 2 V^2 sin(eta) / d`` (``V`` the ground speed, m/s); the bank reference is
``mu_r = clamp(atan(gain * a / g), +-bank_limit)``, ``L = max(lookahead_m, V * lookahead_s)``; an
aim point behind the aircraft (``|eta| > 90 deg``) counts as abeam (``sin(eta) = +-1``).
Like L1 it sees only the ground velocity (no wind, no airspeed).
"""

from __future__ import annotations

import math
import time

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from controllers.guidance.base import Guidance, GuidanceInput, GuidanceOutput

G_MPS2 = 9.80665
#: Ground speed floor, m/s (the direction of a zero velocity is taken as north).
MIN_GROUNDSPEED_MPS = 0.1


class PurePursuitSettings(BaseModel):
    """Pure-pursuit guidance (`guidance.pure_pursuit`): aim at a point a lookahead distance ahead on the path."""

    model_config = ConfigDict(extra="forbid", use_attribute_docstrings=True)

    lookahead_m: float = Field(40.0, gt=0, le=1000)
    """Lookahead distance along the path, m (at least; see `lookahead_s`): larger is smoother and slower to
    converge."""
    lookahead_s: float = Field(0.0, ge=0, le=60)
    """Lookahead time, s: the lookahead distance grows to `lookahead_s` x ground speed when that is longer."""
    gain: float = Field(1.0, gt=0, le=5)
    """Factor on the pure-pursuit lateral acceleration (1: the classical law)."""


class PurePursuitGuidance(Guidance):
    """Pure-pursuit lateral guidance (see the module docstring)."""

    name = "pure_pursuit"

    def __init__(self, bank_limit_rad: float, lookahead_m: float = 40.0, lookahead_s: float = 0.0,
                 gain: float = 1.0) -> None:
        super().__init__(bank_limit_rad)
        self.lookahead_m = float(lookahead_m)
        self.lookahead_s = float(lookahead_s)
        self.gain = float(gain)

    @classmethod
    def from_scenario(cls, scn) -> PurePursuitGuidance:
        """Build from ``scn.guidance.pure_pursuit`` and the scenario's bank limit."""
        s = scn.guidance.pure_pursuit
        return cls(scn.guidance.bank_limit_rad, s.lookahead_m, s.lookahead_s, s.gain)

    def aim_point(self, inp: GuidanceInput, lookahead_m: float) -> np.ndarray:
        """The point ``lookahead_m`` ahead along the path of the closest point on the active segment, m."""
        seg = inp.active
        s = seg.along_m(inp.state.position_ne) + lookahead_m
        length = seg.length_m
        if inp.next is not None and math.isfinite(length) and s > length:
            return np.asarray(inp.next.point_at(s - length), dtype=float)
        return np.asarray(seg.point_at(s), dtype=float)

    def lateral_accel(self, p_ne: np.ndarray, v_ne: np.ndarray, aim_ne: np.ndarray) -> float:
        """``2 V^2 sin(eta) / d``, m/s^2, positive to the right."""
        speed = max(float(np.hypot(v_ne[0], v_ne[1])), MIN_GROUNDSPEED_MPS)
        d_ne = aim_ne - p_ne
        dist = float(np.hypot(d_ne[0], d_ne[1]))
        if dist < 1e-6:
            return 0.0
        eta = math.atan2(v_ne[0] * d_ne[1] - v_ne[1] * d_ne[0], v_ne[0] * d_ne[0] + v_ne[1] * d_ne[1])
        # an aim point behind (|eta| > 90 deg): turn toward it as hard as for one abeam (sin(eta) -> +-1),
        # not ever more gently as it comes to lie straight behind (sin(pi) = 0)
        s = math.sin(eta) if abs(eta) <= math.pi / 2 else math.copysign(1.0, eta)
        return 2.0 * speed**2 * s / dist

    def step(self, inp: GuidanceInput) -> GuidanceOutput:
        """Bank reference toward the aim point; wings level without an active segment."""
        t0 = time.perf_counter()
        if inp.active is None:
            return GuidanceOutput(bank_ref_rad=0.0, solve_ms=(time.perf_counter() - t0) * 1e3, status="level")
        p_ne = inp.state.position_ne
        v_ne = inp.state.ground_velocity_ne
        lookahead = max(self.lookahead_m, self.lookahead_s * float(np.hypot(v_ne[0], v_ne[1])))
        aim = self.aim_point(inp, lookahead)
        accel = self.gain * self.lateral_accel(p_ne, v_ne, aim)
        bank = self.clamp_bank(math.atan(accel / G_MPS2))
        return GuidanceOutput(bank_ref_rad=bank, solve_ms=(time.perf_counter() - t0) * 1e3, status="ok",
                              lookahead_ne=aim, extras={"lateral_accel_mps2": accel} if self.diagnostics else {})

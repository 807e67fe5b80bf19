"""PX4-style L1 guidance (``ECL_L1_Pos_Controller``: Park, Deyst & How 2004 with PX4's
extensions) as a bank-reference law.

Lines use the L1 waypoint law, arcs (endless loiters and the finite arcs of box and
Dubins paths alike) the loiter law with the arc's centre, radius and direction. L1 sees
only the ground velocity: no wind, no airspeed. The lateral acceleration ``a`` (m/s^2,
positive = to the right) becomes ``mu_r = clamp(atan(a / g), +-bank_limit)``.

Gains from the period ``T`` (s) and damping ``zeta``: ``L1 = zeta T / pi |v_g|``,
``K = 4 zeta^2``; loiter PD ``omega = 2 pi / T``, ``Kx = omega^2``, ``Kv = 2 zeta omega``.

Differences from PX4: no roll slew-rate limit (the harness's inner loop has its own
dynamics) and no "fly back to B" branch past a line's end: the harness's mission tracker
switches segments at the end point, and past the end of a finished mission the last line
is followed as an infinite line, as the path errors and the NMPC treat it.

Wind stronger than the airspeed: like PX4's L1, this law has no excess-wind logic. It
steers the ground velocity only, which then cannot point everywhere, and it drifts
(measured in docs/results.md, wind stronger than the airspeed): on a line across such a
wind it flies full circles, drifting about five times faster than heading into the wind
would; on a line into it, it keeps into the wind but leaves its cross-track offset
uncorrected and slides off the line; around a loiter it heads roughly into the wind. The one guard is PX4's ground-speed
floor :data:`MIN_GROUNDSPEED_MPS` in the L1 distance and gains: a zero or tiny ground
velocity gives a finite, small command (the direction of a zero vector is taken as 0).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np

from controllers.guidance.base import Guidance, GuidanceInput, GuidanceOutput
from harness.frames import G_MPS2, cross2
from harness.mission.geometry import Arc, Line

if TYPE_CHECKING:
    from harness.scenario import Scenario

MIN_GROUNDSPEED_MPS: float = 0.1
"""Ground speed floor against the singularity at rest (PX4)."""
OPPOSITE_TANGENT_SPEED_MPS: float = 2.0
"""Flying the circle the wrong way faster than this stops the PD term from turning further
the wrong way (PX4's ``l1_op_tan_vel``)."""


class L1Guidance(Guidance):
    """L1 nonlinear guidance with PX4's line and loiter laws.

    Parameters
    ----------
    bank_limit_rad : bank reference limit, rad
    period_s : L1 period ``T``, s (PX4 ``FW_L1_PERIOD``)
    damping : L1 damping ``zeta`` (PX4 ``FW_L1_DAMPING``)
    """

    name = "l1"

    def __init__(self, bank_limit_rad: float, period_s: float = 20.0, damping: float = 0.75) -> None:
        super().__init__(bank_limit_rad)
        if not period_s > 0.0:
            raise ValueError(f"L1 period must be > 0 s, got {period_s}")
        if not damping > 0.0:
            raise ValueError(f"L1 damping must be > 0, got {damping}")
        self.period_s = float(period_s)
        self.damping = float(damping)
        self.l1_ratio_s = self.damping * self.period_s / math.pi
        self.k_l1 = 4.0 * self.damping**2
        self._circle_mode = False

    @classmethod
    def from_scenario(cls, scn: Scenario) -> L1Guidance:
        """Build from ``scn.guidance.l1`` and ``scn.guidance.bank_limit_deg``."""
        g = scn.guidance
        return cls(g.bank_limit_rad, period_s=g.l1.period_s, damping=g.l1.damping)

    def reset(self, inp: GuidanceInput) -> None:
        """Forget the loiter mode (capture vs circle) of a previous run."""
        self._circle_mode = False

    # ------------------------------------------------------------------ laws
    def l1_distance_m(self, groundspeed_mps: float) -> float:
        """L1 distance ``zeta T / pi * max(|v_g|, 0.1)``, m."""
        return self.l1_ratio_s * max(groundspeed_mps, MIN_GROUNDSPEED_MPS)

    def line_accel(self, a_ne: np.ndarray, b_ne: np.ndarray, p_ne: np.ndarray, v_ne: np.ndarray) -> float:
        """Lateral acceleration (m/s^2, + right) to follow the line A -> B.

        From far behind A (further than L1 and more than 135 deg off the line's direction,
        seen from A) the aircraft flies to A first, as in PX4.
        """
        speed = max(float(np.hypot(v_ne[0], v_ne[1])), MIN_GROUNDSPEED_MPS)
        l1 = self.l1_distance_m(speed)
        ab = np.subtract(b_ne, a_ne)
        ab = ab / np.linalg.norm(ab)
        ap = np.subtract(p_ne, a_ne)
        dist_a = float(np.hypot(ap[0], ap[1]))
        along = float(np.dot(ap, ab))
        # the scalar arithmetic on plain floats (as in loiter_accel)
        (ab_n, ab_e), v_n, v_e = ab.tolist(), float(v_ne[0]), float(v_ne[1])
        if dist_a > l1 and along / max(dist_a, 1.0) < -0.7071:
            to_a = -ap / dist_a
            to_a_n, to_a_e = to_a.tolist()
            eta = math.atan2(cross2(v_n, v_e, to_a_n, to_a_e), float(np.dot(v_ne, to_a)))
        else:
            eta2 = math.atan2(cross2(v_n, v_e, ab_n, ab_e), float(np.dot(v_ne, ab)))
            ap_n, ap_e = ap.tolist()
            sin_eta1 = cross2(ap_n, ap_e, ab_n, ab_e) / max(l1, 0.1)  # + when left of the line
            eta = math.asin(min(1.0, max(-1.0, sin_eta1))) + eta2
        eta = min(0.5 * math.pi, max(-0.5 * math.pi, eta))
        return self.k_l1 * speed * speed / l1 * math.sin(eta)

    def loiter_accel(self, center_ne: np.ndarray, radius_m: float, direction: int,
                     p_ne: np.ndarray, v_ne: np.ndarray) -> float:
        """Lateral acceleration (m/s^2, + right) to circle ``center_ne`` at ``radius_m``.

        ``direction`` +1 clockwise, -1 counter-clockwise. Outside the circle a capture law
        heading for the centre is used while it turns less than the circle law (PX4).
        """
        omega = 2.0 * math.pi / self.period_s
        k_x, k_v = omega * omega, 2.0 * self.damping * omega
        speed = max(float(np.hypot(v_ne[0], v_ne[1])), MIN_GROUNDSPEED_MPS)
        l1 = self.l1_distance_m(speed)
        # the scalar arithmetic on plain floats (the same operations without numpy's cost per
        # scalar); np.hypot and np.dot stay, as their results may differ in the last bit
        ap_n, ap_e = float(p_ne[0]) - float(center_ne[0]), float(p_ne[1]) - float(center_ne[1])
        dist = float(np.hypot(ap_n, ap_e))
        u_n, u_e = (ap_n / dist, ap_e / dist) if dist > 1e-9 else (ap_n, ap_e)
        ap_unit = np.array([u_n, u_e])
        # capture: steer the velocity at the centre
        xtrack_vel_center = cross2(u_n, u_e, float(v_ne[0]), float(v_ne[1]))
        ltrack_vel_center = -float(np.dot(v_ne, ap_unit))
        eta = math.atan2(xtrack_vel_center, ltrack_vel_center)
        eta = min(0.5 * math.pi, max(-0.5 * math.pi, eta))
        accel_center = self.k_l1 * speed * speed / l1 * math.sin(eta)
        # circle: PD on the radial error plus the centripetal term
        radial_err = dist - radius_m
        radial_vel = -ltrack_vel_center
        accel_pd = radial_err * k_x + radial_vel * k_v
        tangent_vel = xtrack_vel_center * direction
        if tangent_vel < -OPPOSITE_TANGENT_SPEED_MPS and self._circle_mode:
            accel_pd = max(accel_pd, 0.0)
        accel_centripetal = tangent_vel * tangent_vel / max(0.5 * radius_m, radius_m + radial_err)
        accel_circle = direction * (accel_pd + accel_centripetal)
        capture = radial_err > 0.0 and (
            (direction > 0 and accel_center < accel_circle) or (direction < 0 and accel_center > accel_circle))
        self._circle_mode = not capture
        return accel_center if capture else accel_circle

    # ------------------------------------------------------------------ step
    def step(self, inp: GuidanceInput) -> GuidanceOutput:
        """Bank reference for the active segment; wings level without one."""
        t0 = time.perf_counter()
        p_ne = inp.state.position_ne
        v_ne = inp.state.ground_velocity_ne
        seg = inp.active
        if isinstance(seg, Line):
            self._circle_mode = False  # as PX4's navigate_waypoints
            accel, mode = self.line_accel(seg.start_ne, seg.end_ne, p_ne, v_ne), "line"
        elif isinstance(seg, Arc):
            accel = self.loiter_accel(seg.center_ne, seg.radius_m, seg.direction, p_ne, v_ne)
            mode = "circle" if self._circle_mode else "capture"
        else:
            accel, mode = 0.0, "level"
        bank = self.clamp_bank(math.atan(accel / G_MPS2))
        solve_ms = (time.perf_counter() - t0) * 1e3
        if not self.diagnostics:
            return GuidanceOutput(bank_ref_rad=bank, solve_ms=solve_ms, status="ok")
        extras = {"lateral_accel_mps2": accel, "l1_distance_m": self.l1_distance_m(float(np.hypot(v_ne[0], v_ne[1]))),
                  "mode": mode}
        return GuidanceOutput(bank_ref_rad=bank, solve_ms=solve_ms, status="ok", extras=extras)

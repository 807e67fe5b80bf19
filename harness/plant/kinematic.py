"""Kinematic plant: the NMPC's own prediction model flown as the "aircraft".

State ``[n, e, mu, xi, q_mu]`` (m, m, rad, rad, rad/s) with constant airspeed ``V`` and
constant altitude::

    n_dot    = V cos(xi) + w_n          e_dot = V sin(xi) + w_e
    mu_dot   = q_mu                     xi_dot = g tan(mu) / V
    q_mu_dot = b0 mu_r - a1 q_mu - a0 mu

``mu_r`` (``bank_ref_rad``) and the wind are held over a step; one step is
``substeps`` classical RK4 steps over ``dt_s`` (default 1/120 s, the JSBSim plant step).
Frames and signs: ``docs/conventions.md`` (NED, headings clockwise from north, bank positive
right). The bank reference is not limited here: limiting is the guidance's job.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from harness.frames import G_MPS2, wrap_pi
from harness.plant.state import AircraftState
from harness.scenario import RollModel

DEFAULT_DT_S: float = 1.0 / 120.0


_PAPER_ROLL = RollModel()


class KinematicPlant:
    """Point-mass lateral kinematics with the closed-loop roll model.

    Parameters
    ----------
    b0, a1, a0 : roll model ``mu_ddot = b0 mu_r - a1 q_mu - a0 mu`` (1/s^2, 1/s, 1/s^2;
        default: the paper's identified model)
    dt_s : plant step, s
    substeps : RK4 steps per plant step

    Attributes
    ----------
    dt_s : plant step, s
    t_s : simulation time, s
    """

    def __init__(self, b0: float = _PAPER_ROLL.b0, a1: float = _PAPER_ROLL.a1,
                 a0: float = _PAPER_ROLL.a0, dt_s: float = DEFAULT_DT_S, substeps: int = 1) -> None:
        if not dt_s > 0 or substeps < 1:
            raise ValueError("dt_s > 0 and substeps >= 1 are required")
        self.b0, self.a1, self.a0 = float(b0), float(a1), float(a0)
        self.dt_s = float(dt_s)
        self.substeps = int(substeps)
        self.t_s = 0.0
        self._x = [0.0, 0.0, 0.0, 0.0, 0.0]
        self._alt_m = 0.0
        self._airspeed_mps = 1.0
        self._wind = (0.0, 0.0, 0.0)
        self._bank_ref_rad = 0.0

    @classmethod
    def from_roll_model(cls, roll_model: RollModel, dt_s: float = DEFAULT_DT_S,
                        substeps: int = 1) -> KinematicPlant:
        """Plant flying ``roll_model`` (e.g. ``scenario.resolved_roll_model()``)."""
        return cls(roll_model.b0, roll_model.a1, roll_model.a0, dt_s, substeps)

    # ------------------------------------------------------------------ dynamics
    def derivatives(self, x: Sequence[float], bank_ref_rad: float, wind_n_mps: float,
                    wind_e_mps: float) -> list[float]:
        """``x_dot`` of ``[n, e, mu, xi, q_mu]`` (module docstring)."""
        _, _, mu, xi, q_mu = x
        v = self._airspeed_mps
        return [v * math.cos(xi) + wind_n_mps,
                v * math.sin(xi) + wind_e_mps,
                q_mu,
                G_MPS2 * math.tan(mu) / v,
                self.b0 * bank_ref_rad - self.a1 * q_mu - self.a0 * mu]

    def _rk4(self, x: list[float], u: float, wn: float, we: float, h: float) -> list[float]:
        f = self.derivatives
        k1 = f(x, u, wn, we)
        k2 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k1)], u, wn, we)
        k3 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k2)], u, wn, we)
        k4 = f([xi + h * ki for xi, ki in zip(x, k3)], u, wn, we)
        return [xi + (h / 6.0) * (a + 2.0 * b + 2.0 * c + d)
                for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]

    # ------------------------------------------------------------------ API
    def reset(self, north_m: float, east_m: float, alt_m: float, airspeed_mps: float,
              heading_rad: float, bank_rad: float = 0.0,
              wind_ned_mps: Sequence[float] = (0.0, 0.0, 0.0)) -> AircraftState:
        """Start at rest in roll (``q_mu = 0``) at time 0; returns the initial state.

        ``heading_rad`` is the air-relative heading ``xi``; ``wind_ned_mps`` only fills
        the returned state's ground velocity (the wind of each step is given to :meth:`step`).
        """
        if not airspeed_mps > 0:
            raise ValueError(f"airspeed must be > 0, got {airspeed_mps}")
        self.t_s = 0.0
        self._x = [float(north_m), float(east_m), float(bank_rad), float(heading_rad), 0.0]
        self._alt_m = float(alt_m)
        self._airspeed_mps = float(airspeed_mps)
        self._wind = tuple(float(w) for w in wind_ned_mps)  # type: ignore[assignment]
        self._bank_ref_rad = 0.0
        return self.state()

    def step(self, bank_ref_rad: float, wind_ned_mps: Sequence[float]) -> AircraftState:
        """Advance one plant step ``dt_s`` with ``mu_r`` and the wind ``(n, e, d)`` held."""
        wn, we = float(wind_ned_mps[0]), float(wind_ned_mps[1])
        wd = float(wind_ned_mps[2]) if len(wind_ned_mps) > 2 else 0.0
        u = float(bank_ref_rad)
        h = self.dt_s / self.substeps
        x = self._x
        for _ in range(self.substeps):
            x = self._rk4(x, u, wn, we, h)
        self._x = x
        self._wind = (wn, we, wd)
        self._bank_ref_rad = u
        self.t_s += self.dt_s
        return self.state()

    def state(self) -> AircraftState:
        """The current :class:`AircraftState`.

        Constant altitude (``vd = 0``, pitch 0, climb 0), zero sideslip (body yaw = ``xi``),
        body rates of a coordinated level turn (``p = q_mu``, ``q = xi_dot sin(mu)``,
        ``r = xi_dot cos(mu)``), ``lateral_accel_mps2 = V xi_dot`` (horizontal acceleration
        normal to the air velocity, positive right), throttle NaN (no engine model: the
        airspeed is held constant; ``timeseries.csv`` shows ``nan``, see
        ``docs/run-directory.md``).
        """
        n, e, mu, xi, q_mu = self._x
        wn, we, wd = self._wind
        v = self._airspeed_mps
        vn, ve = v * math.cos(xi) + wn, v * math.sin(xi) + we
        xi_dot = G_MPS2 * math.tan(mu) / v
        return AircraftState.from_dict({
            "t_s": self.t_s, "north_m": n, "east_m": e, "alt_m": self._alt_m, "airspeed_mps": v,
            "groundspeed_mps": math.hypot(vn, ve), "vn_mps": vn, "ve_mps": ve, "vd_mps": 0.0,
            "heading_air_rad": wrap_pi(xi), "course_rad": wrap_pi(math.atan2(ve, vn)), "bank_rad": mu,
            "bank_rate_rps": q_mu, "p_rps": q_mu, "q_rps": xi_dot * math.sin(mu), "r_rps": xi_dot * math.cos(mu),
            "pitch_rad": 0.0, "yaw_rad": wrap_pi(xi), "alpha_rad": 0.0, "beta_rad": 0.0, "throttle": math.nan,
            "wind_n_mps": wn, "wind_e_mps": we, "wind_d_mps": wd, "climb_rate_mps": 0.0,
            "lateral_accel_mps2": v * xi_dot,
        })

"""The inner loop's plant step, and flights of the JSBSim plant with the autopilot only.

:func:`autopilot_stepper` is the one place a plant step reads the autopilot's measurements,
steps the autopilot (one compiled call) and applies its commands; the run loop, the
benchmarks and :func:`fly_bank_schedule` all step through it. :func:`fly_bank_schedule`
follows a bank-reference schedule, for the inner-loop tests and roll identification
(``harness sysid``): no mission, no guidance law, the bank reference a function of time.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from controllers.autopilot import Autopilot, AutopilotGains, load_gains
from controllers.autopilot.autopilot import autopilot_step
from harness.plant.jsbsim_plant import JSBSimPlant

PLANT_RATE_HZ: int = 120
"""Plant steps per simulated second: the autopilot runs at 120 Hz."""
PLANT_DT_S: float = 1.0 / PLANT_RATE_HZ
"""The plant step of every JSBSim flight (s)."""


def autopilot_stepper(plant: JSBSimPlant, ap: Autopilot) -> tuple[Callable[[float, float, float], None], str]:
    """One plant step of the inner loop: ``step(bank_ref_rad, airspeed_sp_mps, alt_sp_m)``
    reads the plant's measurements, steps the autopilot and applies its surface and throttle
    commands (advancing the plant by one ``dt_s``).

    The step is one call of :func:`~controllers.autopilot.autopilot.autopilot_step` on
    ``ap``'s data (compiled by numba; interpreted under ``NUMBA_DISABLE_JIT=1``), a throttle
    override included. The state lives in ``ap.data``: each call reads and updates it, so
    ``ap.reset`` and ``ap.step`` act on the same autopilot before, between and after.

    Returns
    -------
    (step, implementation) : the step, and how the autopilot runs (``Autopilot.implementation``)
    """
    measure, apply = plant.measurements, plant.apply
    run, data = autopilot_step, ap.data

    def step(bank_ref_rad: float, airspeed_sp_mps: float, alt_sp_m: float) -> None:
        c = run(data, bank_ref_rad, airspeed_sp_mps, alt_sp_m, *measure())
        apply(c[0], c[1], c[2], c[3])

    return step, ap.implementation


def fly_bank_schedule(bank_ref_fn: Callable[[float], float], duration_s: float, *,
                      aircraft: str = "techpod", airspeed_mps: float = 14.0, alt_m: float = 100.0,
                      heading_rad: float = 0.0, wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0),
                      turbulence: tuple[str, str] | None = None, seed: int = 0,
                      sample_hz: float = 60.0, gains: AutopilotGains | None = None,
                      bank_limit_rad: float = math.radians(35.0),
                      throttle_override: float | None = None) -> dict[str, np.ndarray]:
    """Fly ``duration_s`` from trimmed level flight with ``bank_ref_fn(t_s)`` as reference.

    Parameters
    ----------
    bank_ref_fn : bank reference in rad as a function of time in s (positive right)
    turbulence : ``(model, severity)``, e.g. ``("dryden", "light")``, seeded by ``seed``
    sample_hz : output sample rate (a divisor of 120 Hz)
    gains : autopilot gains (default: the aircraft's ``autopilot.yaml``)
    throttle_override : fixed throttle instead of TECS's (stall tests)

    Returns
    -------
    dict of arrays sampled at ``sample_hz``: ``t_s, bank_ref_rad`` (the reference given),
    ``bank_rad, bank_rate_rps, beta_rad, alpha_rad, north_m, east_m, alt_m, airspeed_mps,
    groundspeed_mps, course_rad, heading_air_rad, throttle, wind_n_mps, wind_e_mps``.
    """
    plant = JSBSimPlant(aircraft, PLANT_DT_S)
    if turbulence is not None:
        plant.set_turbulence(turbulence[0], turbulence[1], seed)
    s0 = plant.reset(0.0, 0.0, alt_m, airspeed_mps, heading_rad, 0.0, wind_ned_mps)
    ap = Autopilot(gains or load_gains(aircraft), PLANT_DT_S, bank_limit_rad)
    ap.reset(plant.trim["throttle"], plant.trim["pitch_rad"], s0.airspeed_mps)
    ap.throttle_override = throttle_override
    step, _ = autopilot_stepper(plant, ap)
    decim = max(1, int(round(1.0 / (sample_hz * PLANT_DT_S))))
    n = int(round(duration_s / PLANT_DT_S))
    keys = ("t_s", "bank_ref_rad", "bank_rad", "bank_rate_rps", "beta_rad", "alpha_rad", "north_m",
            "east_m", "alt_m", "airspeed_mps", "groundspeed_mps", "course_rad", "heading_air_rad",
            "throttle", "wind_n_mps", "wind_e_mps")
    rows: list[tuple[float, ...]] = []
    ref = bank_ref_fn(0.0)
    for k in range(n + 1):
        t = k * PLANT_DT_S
        ref = bank_ref_fn(t)
        if k % decim == 0:
            s = plant.state()
            rows.append((t, ref, s.bank_rad, s.bank_rate_rps, s.beta_rad, s.alpha_rad, s.north_m,
                         s.east_m, s.alt_m, s.airspeed_mps, s.groundspeed_mps, s.course_rad,
                         s.heading_air_rad, s.throttle, s.wind_n_mps, s.wind_e_mps))
        if k == n:
            break
        plant.set_wind(wind_ned_mps)
        step(ref, airspeed_mps, alt_m)
    data = np.array(rows)
    return {key: data[:, i] for i, key in enumerate(keys)}


def fit_circle(north_m: np.ndarray, east_m: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle through track points: ``(center_n, center_e, radius_m)``."""
    a = np.c_[2 * north_m, 2 * east_m, np.ones_like(north_m)]
    sol = np.linalg.lstsq(a, north_m**2 + east_m**2, rcond=None)[0]
    return float(sol[0]), float(sol[1]), float(math.sqrt(sol[2] + sol[0] ** 2 + sol[1] ** 2))

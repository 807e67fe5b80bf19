"""``harness sysid``: fly 2-1-1 manoeuvres in JSBSim and identify the roll model."""

from __future__ import annotations

import logging
import math
import shutil
from pathlib import Path

import numpy as np

from harness.envelope import load_envelope
from harness.errors import BadInput
from harness.inner_loop import fly_bank_schedule
from harness.plant.jsbsim_plant import PlantError
from harness.preflight import load_jsbsim_aircraft
from harness.resources import AircraftFileError, aircraft_dir, aircraft_problem
from harness.sysid.experiment import SysidResult, SysidSettings, identify
from harness.sysid.report import write_report

log = logging.getLogger(__name__)

#: Sample rate of the recorded manoeuvres (a divisor of the 120 Hz plant rate).
SAMPLE_HZ = 60.0


def jsbsim_flyer(*, aircraft: str, airspeed_mps: float, bank_ref_fn, duration_s: float, seed: int,
                 turbulence=None, gains=None) -> dict[str, np.ndarray]:
    """The sysid flyer: the real autopilot on the JSBSim plant, from trimmed level flight.

    ``turbulence`` is None or ``(model, severity)``; ``gains`` overrides the aircraft's
    autopilot gains (to study how the identified model moves with them).
    """
    d = fly_bank_schedule(lambda t: float(bank_ref_fn(t)), duration_s, aircraft=aircraft,
                          airspeed_mps=airspeed_mps, turbulence=turbulence, seed=seed,
                          sample_hz=SAMPLE_HZ, gains=gains)
    return {k: d[k] for k in ("t_s", "bank_ref_rad", "bank_rad", "bank_rate_rps")}


def identify_jsbsim(aircraft: str = "techpod", airspeed_mps: float = 14.0, gains=None,
                    settings: SysidSettings | None = None) -> SysidResult:
    """Fly the default 2-1-1 plan through the autopilot in JSBSim and identify."""
    settings = settings or SysidSettings(aircraft=aircraft, airspeed_mps=airspeed_mps)

    def fly(**kw):
        return jsbsim_flyer(gains=gains, **kw)

    return identify(fly, settings)


def run_sysid(aircraft: str = "techpod", airspeed_mps: float = 14.0, out: Path | None = None,
              write: bool = False, force: bool = False) -> int:
    """CLI body: identify, write the report, optionally install the model. Returns the exit code."""
    from harness.outputs import prepare_out_dir, utc_stamp

    problem = aircraft_problem(aircraft, needs_jsbsim=True)
    if problem:
        raise BadInput(f"--aircraft {aircraft!r}: {problem}")
    try:  # before anything is created: a folder JSBSim or the autopilot cannot load, an airspeed it cannot fly
        load_jsbsim_aircraft(aircraft)
        envelope = load_envelope(aircraft)
    except (PlantError, AircraftFileError) as e:
        raise BadInput(f"--aircraft {aircraft!r}: {e}") from None
    problem = (envelope.airspeed_problem(airspeed_mps) if math.isfinite(airspeed_mps) and airspeed_mps > 0
               else "expected a positive airspeed")
    if problem:
        raise BadInput(f"--airspeed-mps {airspeed_mps:g}: {problem}")
    out_dir = prepare_out_dir(out or Path("runs") / f"sysid-{aircraft_dir(aircraft).name}-{utc_stamp()}", force=force,
                              artifacts=("roll_model.yaml", "sysid.md", "sysid.png", "sysid.rrd"))
    result = identify_jsbsim(aircraft, airspeed_mps)
    write_report(result, out_dir)
    fit = result.roll_model
    print(f"roll model b0={fit.b0:.3f} a1={fit.a1:.3f} a0={fit.a0:.3f} "
          f"(omega_n {fit.omega_n_rps:.2f} rad/s, zeta {fit.zeta:.2f}, DC gain {fit.dc_gain:.3f}), "
          f"validation fit {fit.fit_val_percent:.1f} %")
    for w in result.warnings:
        print(f"warning: {w}")
    print(f"report: {out_dir / 'sysid.md'}")
    if write:
        target = aircraft_dir(aircraft) / "roll_model.yaml"
        shutil.copyfile(out_dir / "roll_model.yaml", target)
        print(f"installed {target}")
    return 0

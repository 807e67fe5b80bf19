"""Checks a validated scenario must pass before anything is created for it.

The scenario model already rejects what can be decided from the numbers alone
(harness/envelope.py). What remains needs the plant: JSBSim's trimmer decides whether
the initial state can be flown at all. :func:`check_trim` runs that trim on a
throw-away plant (about 25 ms), so a command can refuse the scenario (exit 2) before it
creates a run directory.
"""

from __future__ import annotations

from harness.scenario import Scenario, ScenarioError
from harness.wind import WindField


def check_trim(scn: Scenario, source: str) -> None:
    """Raise :class:`ScenarioError` (field ``initial``) when the JSBSim plant cannot be
    initialised and trimmed at the scenario's initial state. The kinematic plant has no
    trim and always passes.

    Parameters
    ----------
    scn : validated scenario
    source : the scenario file, for the message
    """
    if scn.plant != "jsbsim":
        return
    from harness.plant.jsbsim_plant import JSBSimPlant, PlantError
    from harness.runner import PLANT_DT_S

    ic = scn.initial
    try:
        JSBSimPlant(scn.aircraft, PLANT_DT_S).reset(ic.north_m, ic.east_m, ic.alt_m, ic.airspeed_mps,
                                                   ic.heading_rad, ic.bank_rad, WindField(scn.wind)(0.0))
    except PlantError as e:
        raise ScenarioError(source, "initial", f"the {scn.aircraft} cannot be trimmed in this state "
                            f"(airspeed {ic.airspeed_mps:g} m/s, altitude {ic.alt_m:g} m, bank "
                            f"{ic.bank_deg:g} deg): {e}") from None

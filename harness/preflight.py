"""Checks a validated scenario must pass before anything is created for it.

The scenario model already rejects what can be decided from the numbers alone
(harness/envelope.py). What remains needs the plant or the mission path: JSBSim's trimmer
decides whether the initial state can be flown at all. :func:`check_trim` runs that trim
on a throw-away plant built as the run builds it (:func:`harness.runner.trimmed_jsbsim_plant`,
about 25 ms), and :func:`check_mission_start` asks the run's mission tracker whether the
mission is already over where the aircraft starts, so a command can refuse the scenario
(exit 2) before it creates a run directory.
"""

from __future__ import annotations

from harness.resources import AircraftFileError
from harness.scenario import Scenario, ScenarioError
from harness.wind import WindField


def load_jsbsim_aircraft(aircraft: str):
    """A fresh, untrimmed JSBSim plant of ``aircraft``, its autopilot gains read and checked
    too: what every JSBSim flight of the aircraft loads first (:func:`check_trim` loads the
    same through the run's trimmed plant).

    Raises
    ------
    harness.plant.jsbsim_plant.ModelLoadError
        JSBSim cannot load the aircraft's model
    harness.resources.AircraftFileError
        the folder's ``autopilot.yaml`` is not valid gains
    """
    from controllers.autopilot import load_gains
    from harness.plant.jsbsim_plant import JSBSimPlant
    from harness.runner import PLANT_DT_S

    plant = JSBSimPlant(aircraft, PLANT_DT_S)
    load_gains(aircraft)
    return plant


def check_trim(scn: Scenario, source: str) -> None:
    """Raise :class:`ScenarioError` (field ``aircraft``) when the aircraft folder's JSBSim
    model or autopilot gains cannot be loaded, (field ``initial``) when the JSBSim plant
    cannot be initialised and trimmed at the scenario's initial state. The kinematic plant
    has no trim and always passes.

    Parameters
    ----------
    scn : validated scenario
    source : the scenario file, for the message
    """
    if scn.plant != "jsbsim":
        return
    from controllers.autopilot import load_gains
    from harness.plant.jsbsim_plant import ModelLoadError, PlantError
    from harness.runner import trimmed_jsbsim_plant

    ic = scn.initial
    try:
        load_gains(scn.aircraft)  # the aircraft folder's autopilot gains, then its JSBSim model
        trimmed_jsbsim_plant(scn, WindField(scn.wind))
    except (ModelLoadError, AircraftFileError) as e:
        raise ScenarioError(source, "aircraft", str(e)) from None
    except PlantError as e:
        raise ScenarioError(source, "initial", f"the {scn.aircraft} cannot be trimmed in this state "
                            f"(airspeed {ic.airspeed_mps:g} m/s, altitude {ic.alt_m:g} m, bank "
                            f"{ic.bank_deg:g} deg): {e}") from None


def check_mission_start(scn: Scenario, source: str) -> None:
    """Raise :class:`ScenarioError` (field ``initial``) when the mission is finished at the
    initial position: a non-looped mission whose last segment the aircraft already starts
    past (e.g. beyond a line's end), which the run would end at t = 0 with nothing flown.
    The check is the run's own: the mission tracker fed the initial position.

    Parameters
    ----------
    scn : validated scenario
    source : the scenario file, for the message
    """
    if scn.mission is None:
        return
    import numpy as np

    from harness.mission.builder import path_for_scenario
    from harness.mission.tracker import MissionTracker

    ic = scn.initial
    tracker = MissionTracker(path_for_scenario(scn))
    tracker.update(np.array([ic.north_m, ic.east_m]))
    if tracker.finished:
        raise ScenarioError(source, "initial", f"the aircraft starts at north {ic.north_m:g} m, east "
                            f"{ic.east_m:g} m, past the end of the {scn.mission.type} mission: the run "
                            f"would end at once with nothing flown")

"""Plants: the JSBSim 6-DoF Techpod and the kinematic model the NMPC predicts with."""

from harness.plant.state import AircraftState

__all__ = ["AircraftState"]

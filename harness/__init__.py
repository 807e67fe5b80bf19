"""Simulation harness for fixed-wing path following (JSBSim Techpod, NMPC vs L1).

The package owns everything around the controllers: the scenario schema, the plants
(JSBSim and kinematic), wind fields, missions and path errors, the run loop, metrics,
outputs, rerun logging, roll identification and the paper reproduction.
"""

__version__ = "0.1.0"

# The shipped aircraft and scenario folders (package data of a wheel, or the checkout's
# top-level folders): see harness/resources.py.
from harness.resources import AIRCRAFT_ROOT, PROJECT_ROOT, SCENARIO_ROOT  # noqa: E402

__all__ = ["AIRCRAFT_ROOT", "PROJECT_ROOT", "SCENARIO_ROOT", "__version__"]

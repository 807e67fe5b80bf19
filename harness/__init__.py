"""Simulation harness for fixed-wing path following (JSBSim Techpod, NMPC vs L1).

The package owns everything around the controllers: the scenario schema, the plants
(JSBSim and kinematic), wind fields, missions and path errors, the run loop, metrics,
outputs, rerun logging, roll identification and the paper reproduction.
"""

from pathlib import Path

__version__ = "0.1.0"

#: Repository root (the package is installed editable, see README).
PROJECT_ROOT: Path = Path(__file__).resolve().parent.parent
AIRCRAFT_ROOT: Path = PROJECT_ROOT / "aircraft"
SCENARIO_ROOT: Path = PROJECT_ROOT / "scenarios"

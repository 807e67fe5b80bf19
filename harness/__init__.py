"""Simulation harness for fixed-wing path following (JSBSim Techpod, NMPC vs L1).

The package owns everything around the controllers: the scenario schema, the plants
(JSBSim and kinematic), wind fields, missions and path errors, the run loop, metrics,
outputs, rerun logging, roll identification and the paper reproduction.
"""

__version__ = "0.1.0"

# The shipped aircraft and scenario folders (package data of a wheel, or the checkout's
# top-level folders): see harness/resources.py.
from harness.resources import AIRCRAFT_ROOT, PROJECT_ROOT, SCENARIO_ROOT  # noqa: E402

# The Python API (docs/api.md), imported on first use so that ``import harness`` stays cheap.
# ``harness.compare`` is the module harness/compare.py, callable (its compare_controllers).
_API = {"simulate": "harness.simulation", "sweep": "harness.api", "SimulationResult": "harness.simulation",
        "ComparisonResult": "harness.compare", "SweepResult": "harness.api", "BadInput": "harness.errors",
        "ScenarioError": "harness.scenario", "load_scenario": "harness.scenario"}

__all__ = ["AIRCRAFT_ROOT", "PROJECT_ROOT", "SCENARIO_ROOT", "BadInput", "ComparisonResult", "ScenarioError",
           "SimulationResult", "SweepResult", "__version__", "compare", "load_scenario", "simulate", "sweep"]


def __getattr__(name: str):
    import importlib

    if name == "compare":
        return importlib.import_module("harness.compare")
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'harness' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})

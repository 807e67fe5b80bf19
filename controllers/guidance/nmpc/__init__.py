"""Lateral NMPC of Stastny et al. 2017: model, OCP, solver and guidance law kept apart.

- :mod:`.model`: symbolic dynamics and outputs (CasADi SX), segment parameters
- :mod:`.ocp`: multiple-shooting OCP (RK4, least squares, plan-change term)
- :mod:`.solver`: Gauss-Newton RTI with HPIPM (optionally compiled C), IPOPT reference
- :mod:`.controller`: :class:`NmpcGuidance` and a kinematic closed loop
"""

from controllers.guidance.nmpc.controller import KinematicLoopResult, NmpcGuidance, fly_kinematic
from controllers.guidance.nmpc.model import export_lateral_model, model_params, segment_params
from controllers.guidance.nmpc.ocp import LateralOcp, align_plan, plan_change_weights
from controllers.guidance.nmpc.solver import ConvergedSolver, RtiSolver, SolveResult, make_solver

__all__ = [
    "ConvergedSolver", "KinematicLoopResult", "LateralOcp", "NmpcGuidance", "RtiSolver",
    "SolveResult", "align_plan", "export_lateral_model", "fly_kinematic", "make_solver",
    "model_params", "plan_change_weights", "segment_params",
]

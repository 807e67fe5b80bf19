"""What the paper reproduction flies: one :class:`Case` per run, all from ``scenarios/paper/``.

Groups (see :func:`paper_cases`):

- ``simulation``: the paper's simulation study as the paper ran it, the NMPC's own model
  as the plant (``loiter_strong_wind_model``), horizon N = 40 and 80, with and without the
  plan-change penalty. The paper's printed weights (``paper_table``); the full suite
  repeats the four runs with the harness default weights (``acado_sim``).
- ``strong_wind``: the same loiter on the JSBSim Techpod, NMPC and L1 (a harness
  comparison, not a paper claim).
- ``calm``: flight-test-like calm-air loiter, box and Dubins missions on the JSBSim
  Techpod, NMPC and L1; the full suite adds the NMPC with the paper's flight weights.

The baseline laws (L1, and NPFG when this build has it: the list comes from the
controller registry) fly with the aircraft's tuned gains (the harness default,
docs/tuning.md); in the calm group each also flies with PX4's parameter defaults
(``guidance.baseline_gains=px4``), so claim C7 can be judged with both. The NMPC always
flies its untuned settings (:func:`load_overrides`), whatever the aircraft's ``guidance.yaml``
holds for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.runlog import RunResult
from harness.scenario import Scenario

SIMULATION = "simulation"
STRONG_WIND = "strong_wind"
CALM = "calm"

SIM_SCENARIO = "loiter_strong_wind_model"
STRONG_WIND_SCENARIO = "loiter_strong_wind"
CALM_SCENARIOS: tuple[str, ...] = ("calm_loiter", "calm_box", "calm_dubins")
HORIZONS: tuple[int, ...] = (40, 80)
#: The baseline guidance laws the reproduction compares with the NMPC, in this order.
BASELINES: tuple[str, ...] = ("l1", "npfg")
#: The override that flies a baseline with PX4's parameter defaults instead of the tuned gains.
PX4_GAINS_OVERRIDE = "guidance.baseline_gains=px4"


def load_overrides(case: Case) -> list[str]:
    """The ``--set`` overrides a case is loaded with: its own, the controller and, for an NMPC case,
    :data:`PX4_GAINS_OVERRIDE`, which for the NMPC means its untuned ``NmpcSettings`` defaults: the
    reproduction flies the paper's formulation with its own numbers, never an aircraft's tuned NMPC
    settings (``guidance.yaml`` ``nmpc:``, docs/tuning.md). The baselines' gains do not depend on it
    (an NMPC case flies no baseline)."""
    pin = [PX4_GAINS_OVERRIDE] if case.controller == "nmpc" and PX4_GAINS_OVERRIDE not in case.overrides else []
    return [*case.overrides, *pin, f"guidance.controller={case.controller}"]


def flies_px4_gains(case: Case) -> bool:
    """Whether a baseline case flies PX4's default gains (else the aircraft's tuned ones)."""
    return PX4_GAINS_OVERRIDE in case.overrides


@dataclass(frozen=True)
class Case:
    """One run of the suite.

    Attributes
    ----------
    case_id : unique name, also the run directory name under ``cases/``
    group : ``simulation``, ``strong_wind`` or ``calm``
    scenario : shipped scenario name (``harness list``)
    controller : guidance law
    overrides : ``--set`` style overrides applied to the scenario
    label : short legend label for figures

    The NMPC set-up a case flies (horizon, penalty, weights) is read back from its
    resolved scenario, not restated here.
    """

    case_id: str
    group: str
    scenario: str
    controller: str
    overrides: tuple[str, ...] = ()
    label: str = ""


def _nmpc_overrides(horizon: int, penalty: bool, weights: str) -> tuple[str, ...]:
    return (f"guidance.nmpc.horizon={horizon}", f"guidance.nmpc.deviation_penalty={str(penalty).lower()}",
            f"guidance.nmpc.weights_preset={weights}")


def simulation_cases(weights: str) -> list[Case]:
    """The four simulation-study runs (N x penalty) with one weight preset."""
    out = []
    for n in HORIZONS:
        for penalty in (True, False):
            tag = "penalty" if penalty else "no-penalty"
            out.append(Case(case_id=f"sim-{weights}-n{n}-{tag}", group=SIMULATION, scenario=SIM_SCENARIO,
                            controller="nmpc", overrides=_nmpc_overrides(n, penalty, weights),
                            label=f"N={n} {tag}"))
    return out


def paper_cases(quick: bool = False) -> list[Case]:
    """Every run of the suite, in flying order; ``quick`` leaves out the weight sensitivity runs."""
    cases = simulation_cases("paper_table")
    if not quick:
        cases += simulation_cases("acado_sim")
    base = list(BASELINES)
    cases.append(Case(case_id="strong-wind-nmpc", group=STRONG_WIND, scenario=STRONG_WIND_SCENARIO,
                      controller="nmpc", label="nmpc"))
    cases += [Case(case_id=f"strong-wind-{c}", group=STRONG_WIND, scenario=STRONG_WIND_SCENARIO, controller=c,
                   label=c) for c in base]
    for scn in CALM_SCENARIOS:
        cases.append(Case(case_id=f"{scn}-nmpc", group=CALM, scenario=scn, controller="nmpc", label="nmpc"))
        for c in base:
            cases += [Case(case_id=f"{scn}-{c}", group=CALM, scenario=scn, controller=c, label=f"{c} tuned"),
                      Case(case_id=f"{scn}-{c}-px4", group=CALM, scenario=scn, controller=c,
                           overrides=(PX4_GAINS_OVERRIDE,), label=f"{c} PX4 defaults")]
        if not quick:
            cases.append(Case(case_id=f"{scn}-nmpc-paper_flight", group=CALM, scenario=scn, controller="nmpc",
                              overrides=("guidance.nmpc.weights_preset=paper_flight",),
                              label="nmpc paper_flight"))
    return cases


@dataclass
class CaseOutcome:
    """A flown case: the resolved scenario, the run, its metrics and where it was written."""

    case: Case
    scenario: Scenario
    result: RunResult
    metrics: dict[str, Any]
    run_dir: Path

    @property
    def completed(self) -> bool:
        return bool(self.result.completed)

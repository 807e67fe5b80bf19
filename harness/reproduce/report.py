"""The reproduction's outputs: ``REPORT.md``, ``report.json`` and ``figures/*.png``.

``REPORT.md`` opens with the verdict table, then one section per claim (the paper's
statement, the rule, the verdict, the evidence table and a figure where one helps), then
every case flown with a link to its run directory. ``report.json`` holds the same
numbers unformatted.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import platform
import subprocess
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from harness.atomic import write_text_atomic
from harness.compare import gains_text, knowledge_text
from harness.outputs import write_json
from harness.plots import plot_comparison, plot_map_panels, plot_series_panels
from harness.reproduce.cases import CALM, SIMULATION, STRONG_WIND, CaseOutcome
from harness.reproduce.claims import Claim, fmt_number
from harness.resources import DATA_ROOT, PROJECT_ROOT
from harness.runlog import RunResult

log = logging.getLogger(__name__)

REPORT_MD = "REPORT.md"
REPORT_JSON = "report.json"
FIGURES_DIR = "figures"
REPORT_ARTIFACTS: tuple[str, ...] = (REPORT_MD, REPORT_JSON)

#: Known differences between this reproduction and the paper's own runs (the original ACADO
#: implementation, tstastny/ACADOscripts ``nmptc_dubins_2D_coursefield_O2``).
SETUP_DIFFERENCES: tuple[str, ...] = (
    "Solver: CasADi Gauss-Newton RTI with HPIPM (structure exploiting) instead of ACADO with full condensing "
    "and qpOASES; one SQP step per call in both.",
    "Prediction integrator: classical RK4 per 0.1 s shooting interval instead of implicit Gauss-Legendre 4.",
    "Simulation plant: the same model integrated with RK4 at 1/120 s instead of explicit Euler at 0.01 s.",
    "Applied control: the first node of a plan solved from the current state, with the previous plan "
    "time-aligned by half a node for the plan-change term; the paper's script applied the second node of a "
    "plan solved from a state one 10 ms step old, and compared node i with node i+1 of the previous plan.",
    "States: no integral-error states and no bounds on the predicted bank (+-35 deg) and bank rate "
    "(+-250 deg/s); only the bank reference is bounded, as a hard constraint.",
    "Flight tests: replaced by the JSBSim Techpod with a Pixhawk-like inner loop in calm air; the paper's "
    "flight missions' geometry is not published, so loiter, box and Dubins missions of similar size stand in.",
    "Baselines: L1 and NPFG fly with gains tuned for the Techpod by `harness tune` on "
    "training scenarios distinct from these missions (docs/tuning.md); the paper does not publish its L1 gains. "
    "The calm missions also fly them with PX4's parameter defaults.",
    "What guidance knows: the simulation study gives the NMPC the true state and wind, as the paper did; the "
    "JSBSim cases give every controller estimates from simulated PX4-class sensors (navigation filter and "
    "wind EKF), as a flight would, and the NMPC predicts with its offset-free disturbance estimate, which the "
    "paper's formulation (kept for the simulation study) does not have.",
)

#: Metrics copied per case into ``report.json`` and the case table.
CASE_METRICS: tuple[str, ...] = (
    "completed", "failure", "knowledge", "sensors", "guidance_gains", "xtrack_rms_settled_m", "xtrack_max_settled_m",
    "bank_ref_max_abs_deg",
    "bank_ref_limit_violations", "bank_ref_step_mean_deg", "solver_failures", "segments_completed",
    "realtime_factor", "solve_ms", "code_paths",
)


def git_commit() -> str | None:
    """Short commit hash of the checkout the harness runs from, or None (not a git checkout,
    e.g. an installed wheel, whose folder may sit inside somebody else's repository)."""
    if DATA_ROOT != PROJECT_ROOT:
        return None
    try:
        p = subprocess.run(["git", "-C", str(PROJECT_ROOT), "rev-parse", "--short", "HEAD"],
                           capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    if p.returncode != 0:
        return None
    return p.stdout.strip() or None


def versions() -> dict[str, str]:
    """Python and the simulation/optimisation libraries the numbers came from."""
    import casadi
    import jsbsim
    import numpy

    return {"python": platform.python_version(), "jsbsim": jsbsim.__version__, "casadi": casadi.__version__,
            "numpy": numpy.__version__, "machine": f"{platform.machine()}, {platform.system()}"}


# --------------------------------------------------------------------------- figures
def _runs(outcomes: Sequence[CaseOutcome]) -> dict[str, RunResult]:
    """Legend label -> run, for the comparison figures."""
    return {o.case.label: o.result for o in outcomes}


def write_figures(outcomes: Mapping[str, CaseOutcome], fig_dir: Path) -> dict[str, Path]:
    """Draw the report's figures from the flown cases; returns name -> path of those drawn."""
    fig_dir.mkdir(parents=True, exist_ok=True)
    drawn: dict[str, Path] = {}
    sim = [o for o in outcomes.values() if o.case.group == SIMULATION]
    by_preset: dict[str, list[CaseOutcome]] = {}
    for o in sim:
        by_preset.setdefault(o.scenario.guidance.nmpc.weights_preset, []).append(o)
    if by_preset:
        runs = next(iter(by_preset.values()))  # the paper's weights come first in the suite
        drawn["simulation_horizon.png"] = plot_comparison(_runs(runs), fig_dir / "simulation_horizon.png")
        panels: dict[str, dict[str, RunResult]] = {}
        for o in sim:
            s = o.scenario.guidance.nmpc
            panels.setdefault(f"N = {s.horizon}, weights {s.weights_preset}", {})[
                "penalty" if s.deviation_penalty else "no penalty"] = o.result
        drawn["simulation_plan_change.png"] = plot_series_panels(
            panels, "bank_ref_rad", fig_dir / "simulation_plan_change.png", ylabel="bank_ref [deg]",
            scale=math.degrees(1.0), bank_limits=True,
            title="applied bank reference with and without the plan-change penalty (paper model as plant)")
    calm: dict[str, dict[str, RunResult]] = {}
    for o in outcomes.values():
        if o.case.group == CALM:
            calm.setdefault(o.scenario.name, {})[o.case.label] = o.result
    if calm:
        drawn["calm_missions.png"] = plot_map_panels(calm, fig_dir / "calm_missions.png",
                                                     title="calm-air missions on the JSBSim Techpod")
    strong = [o for o in outcomes.values() if o.case.group == STRONG_WIND]
    if strong:
        drawn["strong_wind_jsbsim.png"] = plot_comparison(_runs(strong), fig_dir / "strong_wind_jsbsim.png")
    return drawn


# --------------------------------------------------------------------------- markdown
def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return lines


def code_paths_line(metrics: Iterable[Mapping[str, Any]]) -> str:
    """One sentence naming the code that computed the cases (``metrics.json`` ``code_paths``):
    the NMPC's solver path, whose interpreted and compiled forms agree to the QP solver's
    tolerance only, and whether the autopilot and the estimators ran compiled."""
    seen: dict[str, set[str]] = {"guidance": set(), "autopilot": set(), "estimation": set()}
    for m in metrics:
        for k, v in (m.get("code_paths") or {}).items():
            # the baseline laws are Python by construction; "none": not flown (kinematic, truth)
            if k in seen and v != "none" and not (k == "guidance" and v == "python"):
                seen[k].add(str(v).removeprefix("nmpc "))
    text = {k: ", ".join(f"`{v}`" for v in sorted(vals)) or "-" for k, vals in seen.items()}
    return (f"Code that ran (docs/metrics.md, `code_paths`): NMPC {text['guidance']}; autopilot "
            f"{text['autopilot']}; sensors and estimators {text['estimation']}.")


def report_markdown(claims: Sequence[Claim], outcomes: Mapping[str, CaseOutcome], *, out_dir: Path,
                    header: Mapping[str, Any], figures: Mapping[str, Path], sysid_dir: Path | None) -> str:
    """The text of ``REPORT.md``."""
    lines = ["# Reproduction of Stastny et al. 2017: lateral NMPC for fixed-wing path following", ""]
    v = header.get("versions", {})
    lines += [f"Generated {header['generated_utc']} ({header['mode']} suite, {header['wall_time_s']:.0f} s wall) "
              f"from commit `{header.get('commit') or 'unknown'}`; Python {v.get('python')}, JSBSim "
              f"{v.get('jsbsim')}, CasADi {v.get('casadi')}. Re-run with `harness reproduce"
              f"{' --quick' if header['mode'] == 'quick' else ''}`.", ""]
    lines += ["The simulation study flies the NMPC's own model as the plant with the paper's identified roll "
              "model and printed weights, as the paper did. The calm missions fly the JSBSim Techpod with the "
              "Pixhawk-like inner loop: they stand in for the paper's flight tests, they are not flights. "
              "In the simulation study guidance knows the true state and wind (as in the paper); on the "
              "JSBSim Techpod it knows what simulated sensors and estimators give it (column "
              "*guidance knew* of the case table; docs/sensors-and-estimation.md).", ""]
    lines += [code_paths_line(o.metrics for o in outcomes.values()), ""]
    lines += ["## Verdicts", ""]
    lines += _md_table(("", "claim", "verdict", "evidence"),
                       [(c.claim_id, c.title, f"**{c.verdict}**", c.evidence) for c in claims])
    for c in claims:
        lines += ["", f"## {c.claim_id}. {c.title}", "", f"> {c.paper}", "", f"**Rule.** {c.rule}", "",
                  f"**Verdict: {c.verdict}.** {c.evidence}", ""]
        if c.rows:
            lines += _md_table(c.header, c.rows)
        if c.figure and c.figure in figures:
            lines += ["", f"![{c.title}]({FIGURES_DIR}/{c.figure})"]
        if c.claim_id == "C8" and sysid_dir is not None:
            lines += ["", f"Identification report: [{sysid_dir.name}/sysid.md]({sysid_dir.name}/sysid.md)."]
    lines += ["", "## How this differs from the paper's set-up", ""]
    lines += [f"- {d}" for d in SETUP_DIFFERENCES]
    lines += ["", "## Cases flown", ""]
    rows = []
    for o in outcomes.values():
        m = o.metrics
        rel = o.run_dir.relative_to(out_dir)
        status = "completed" if o.completed else f"FAILED: {o.result.failure}"
        rows.append((o.case.case_id, o.scenario.name, o.scenario.plant, knowledge_text(m), o.case.controller,
                     gains_text(m), " ".join(f"`{x}`" for x in o.case.overrides) or "-", status,
                     fmt_number(m.get("xtrack_rms_settled_m")), fmt_number(m.get("xtrack_max_settled_m")),
                     fmt_number(m.get("realtime_factor"), ".0f"), f"[{rel}]({rel}/)"))
    lines += _md_table(("case", "scenario", "plant", "guidance knew", "controller", "guidance gains", "overrides",
                        "status",
                        "settled RMS [m]",
                        "settled max [m]", "real-time factor", "run directory"), rows)
    rrd_note = ("and `run.rrd` (open with `rerun <dir>/run.rrd`)" if header.get("rrd", True)
                else "(no rerun recordings: `--no-rrd`)")
    lines += ["", "Each run directory holds the resolved `scenario.yaml`, `timeseries.csv`, `metrics.json`, "
              f"`summary.png` {rrd_note}.", ""]
    return "\n".join(lines)


def json_safe(obj: Any) -> Any:
    """``obj`` with NaN/inf floats as None and numpy scalars as Python numbers (strict JSON)."""
    if isinstance(obj, Mapping):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item) and not isinstance(obj, (str, bytes)):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def report_json(claims: Sequence[Claim], outcomes: Mapping[str, CaseOutcome], *, out_dir: Path,
                header: Mapping[str, Any]) -> dict[str, Any]:
    """The content of ``report.json`` (strict JSON: non-finite numbers are null)."""
    return json_safe({
        **header,
        "setup_differences": list(SETUP_DIFFERENCES),
        "claims": [dataclasses.asdict(c) for c in claims],
        "cases": {cid: {"scenario": o.scenario.name, "plant": o.scenario.plant, "controller": o.case.controller,
                        "group": o.case.group, "overrides": list(o.case.overrides),
                        "run_dir": str(o.run_dir.relative_to(out_dir)),
                        "metrics": {k: o.metrics.get(k) for k in CASE_METRICS}}
                  for cid, o in outcomes.items()},
    })


def write_reproduction_report(out_dir: Path, claims: Sequence[Claim], outcomes: Mapping[str, CaseOutcome], *,
                              header: Mapping[str, Any], sysid_dir: Path | None = None) -> Path:
    """Write ``figures/``, ``REPORT.md`` and ``report.json`` into ``out_dir``; returns the report path."""
    try:
        figures = write_figures(outcomes, out_dir / FIGURES_DIR)
    except Exception:  # a figure must not cost the report
        log.exception("drawing the report figures failed")
        figures = {}
    write_json(report_json(claims, outcomes, out_dir=out_dir, header=header), out_dir / REPORT_JSON)
    path = out_dir / REPORT_MD
    write_text_atomic(path, report_markdown(claims, outcomes, out_dir=out_dir, header=header, figures=figures,
                                            sysid_dir=sysid_dir))
    return path

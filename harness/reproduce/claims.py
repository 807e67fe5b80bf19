"""The paper's claims and how the reproduction decides each verdict from the flown cases.

Every verdict is computed from the runs of this invocation (metrics and time series);
nothing is looked up or hard-coded. Verdicts: ``holds``, ``partly`` (true for some of
the set-ups it covers, or only in the weaker form stated in its rule), ``does not
hold``, ``not evaluated`` (a run it needs is missing or failed). Each claim carries its
rule in words, so the report says how it was decided.

Sources: Stastny et al. 2017 (simulation study, flight results, timing on the ODROID-U3)
and the original ACADO implementation (tstastny/ACADOscripts, ``nmptc_dubins_2D_coursefield_O2``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.compare import gains_text
from harness.frames import G_MPS2
from harness.reproduce.cases import CALM, CALM_SCENARIOS, SIMULATION, STRONG_WIND, CaseOutcome, flies_px4_gains
from harness.sysid import SysidResult

HOLDS = "holds"
PARTLY = "partly"
NOT_HELD = "does not hold"
NOT_EVALUATED = "not evaluated"
VERDICTS: tuple[str, ...] = (HOLDS, PARTLY, NOT_HELD, NOT_EVALUATED)

#: Bank references within this of the limit count as "on the limit".
ON_LIMIT_TOL_DEG: float = 0.05
#: The paper's steady-state accuracy in its calm-air flights, m.
FLIGHT_ACCURACY_M: float = 1.0
#: L1 counts as "similar" when its settled RMS is within this factor of the NMPC's ...
SIMILAR_FACTOR: float = 1.5
#: ... or itself within the flight accuracy.
SIMILAR_ABS_M: float = FLIGHT_ACCURACY_M
#: Validation fit at or above which the 2nd-order roll model "describes" the response, %.
ROLL_FIT_PERCENT: float = 80.0
#: The paper's identified roll model (as in the original implementation).
PAPER_ROLL_OMEGA_N_RPS: float = 3.74
PAPER_ROLL_ZETA: float = 0.88
#: The paper's largest NMPC node time on the ODROID-U3, ms.
PAPER_MAX_SOLVE_MS: float = 15.1


@dataclass
class Claim:
    """One claim of the paper with the reproduction's verdict.

    Attributes
    ----------
    claim_id : ``C1`` ... (``E1`` ... for harness comparisons that are not paper claims)
    title : short name
    paper : what the paper says
    rule : how the verdict is decided, in words
    verdict : one of :data:`VERDICTS`
    evidence : one sentence with the deciding numbers
    header, rows : the evidence table (formatted cells)
    data : the same numbers unformatted (for ``report.json``)
    figure : file name under ``figures/`` or None
    """

    claim_id: str
    title: str
    paper: str
    rule: str
    verdict: str = NOT_EVALUATED
    evidence: str = ""
    header: tuple[str, ...] = ()
    rows: list[tuple[str, ...]] = field(default_factory=list)
    data: list[dict[str, Any]] = field(default_factory=list)
    figure: str | None = None


def _count_verdict(ok: Sequence[bool]) -> str:
    if not ok:
        return NOT_EVALUATED
    if all(ok):
        return HOLDS
    return PARTLY if any(ok) else NOT_HELD


def _nmpc_setup(o: CaseOutcome) -> tuple[int, bool, str]:
    s = o.scenario.guidance.nmpc
    return s.horizon, s.deviation_penalty, s.weights_preset


def _settled(o: CaseOutcome) -> np.ndarray:
    return np.asarray(o.result.columns["t_s"]) >= o.result.settle_s


def _group(outcomes: Mapping[str, CaseOutcome], group: str, controller: str | None = None) -> list[CaseOutcome]:
    return [o for o in outcomes.values()
            if o.case.group == group and (controller is None or o.case.controller == controller)]


def _missing(outcomes: Sequence[CaseOutcome]) -> str | None:
    """Why a claim cannot be evaluated on ``outcomes`` (none, or a failed run), else None."""
    if not outcomes:
        return "no runs of this kind in this suite"
    failed = [o.case.case_id for o in outcomes if not o.completed]
    return f"failed runs: {', '.join(failed)}" if failed else None


def fmt_number(x: Any, fmt: str = ".2f") -> str:
    """A table cell: numbers with ``fmt``, ``n/a`` for None or non-finite, anything else as text."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return format(x, fmt)
    return str(x)


def bank_steps_deg(o: CaseOutcome) -> np.ndarray:
    """``|mu_r[k] - mu_r[k-1]|`` between consecutive guidance calls over the run, deg."""
    return np.degrees(np.abs(np.diff(np.asarray(o.result.columns["bank_ref_rad"], dtype=float))))


def required_downwind_bank_deg(o: CaseOutcome) -> float:
    """Bank that holds the circle at the downwind ground speed ``V + |w|``, deg (NaN if no circle).

    Ground-track radius R at ground speed V_g needs ``tan mu = V_g^2 / (g R)`` at the point
    where the aircraft flies straight downwind (heading rate = course rate there).
    """
    mission = o.scenario.mission
    radius = getattr(mission, "radius_m", None)
    if radius is None:
        return math.nan
    w = o.scenario.wind.steady.ned_mps()
    v_g = o.scenario.setpoints.airspeed_mps + math.hypot(w[0], w[1])
    return math.degrees(math.atan(v_g * v_g / (G_MPS2 * radius)))


# --------------------------------------------------------------------------- the claims
def claim_horizon(outcomes: Mapping[str, CaseOutcome]) -> Claim:
    c = Claim("C1", "A longer horizon anticipates the strong-wind deviation",
              "Strong-wind loiter in simulation: with N = 80 the NMPC sees the downwind deviation "
              "earlier than with N = 40 and starts banking sooner, so the path error is smaller.",
              "For every weight preset and penalty setting flown, settled RMS cross-track with N = 80 "
              "must be below N = 40. holds: all pairs; partly: some.",
              header=("weights", "plan-change penalty", "N=40 settled RMS [m]", "N=80 settled RMS [m]",
                      "change"), figure="simulation_horizon.png")
    runs = _group(outcomes, SIMULATION)
    why = _missing(runs)
    if why:
        c.evidence = why
        return c
    table: dict[tuple[str, bool], dict[int, float]] = {}
    for o in runs:
        n, pen, preset = _nmpc_setup(o)
        table.setdefault((preset, pen), {})[n] = float(o.metrics["xtrack_rms_settled_m"])
    ok = []
    for (preset, pen), by_n in table.items():
        if 40 not in by_n or 80 not in by_n:
            continue
        r40, r80 = by_n[40], by_n[80]
        ok.append(r80 < r40)
        c.rows.append((preset, "on" if pen else "off", fmt_number(r40), fmt_number(r80),
                       f"{100.0 * (r80 - r40) / r40:+.0f} %"))
        c.data.append({"weights": preset, "penalty": pen, "rms_n40_m": r40, "rms_n80_m": r80})
    c.verdict = _count_verdict(ok)
    c.evidence = (f"N = 80 lower in {sum(ok)} of {len(ok)} set-ups ("
                  + ", ".join(f"{r[3]} vs {r[2]} m" for r in c.rows) + ")")
    return c


def claim_bank_bound(outcomes: Mapping[str, CaseOutcome]) -> Claim:
    c = Claim("C2", "The bank-reference bound holds as a hard constraint",
              "The bank-reference limits are satisfied explicitly as constraints of the optimisation, "
              "also where the path asks for more bank than allowed.",
              "Every NMPC run: no bank reference beyond the limit (metric bank_ref_limit_violations = 0 "
              "and max |mu_r| <= limit). The table also says where the limit was reached.",
              header=("case", "max abs mu_r [deg]", "limit [deg]", "on the limit", "violations"))
    runs = [o for o in outcomes.values() if o.case.controller == "nmpc"]
    why = _missing(runs)
    if why:
        c.evidence = why
        return c
    ok, reached = [], 0
    for o in runs:
        m = o.metrics
        limit = float(m["bank_limit_deg"])
        peak = float(m["bank_ref_max_abs_deg"])
        on = peak >= limit - ON_LIMIT_TOL_DEG
        reached += on
        ok.append(int(m["bank_ref_limit_violations"]) == 0 and peak <= limit + 1e-9)
        c.rows.append((o.case.case_id, fmt_number(peak, ".3f"), fmt_number(limit, ".1f"), "yes" if on else "no",
                       str(m["bank_ref_limit_violations"])))
        c.data.append({"case": o.case.case_id, "max_abs_bank_ref_deg": peak, "limit_deg": limit,
                       "violations": int(m["bank_ref_limit_violations"])})
    c.verdict = HOLDS if all(ok) else NOT_HELD
    c.evidence = (f"{sum(ok)} of {len(ok)} NMPC runs within the limit; the limit was reached in {reached} "
                  "of them")
    return c


def claim_unavoidable_error(outcomes: Mapping[str, CaseOutcome]) -> Claim:
    c = Claim("C3", "Some error is unavoidable on the downwind side",
              "On the downwind side of the strong-wind loiter the ground speed is about 24 m/s and "
              "holding R = 60 m needs about 44 deg of bank, more than the 35 deg limit: some path "
              "error is unavoidable whatever the horizon.",
              "The downwind bank the circle needs (tan mu = (V + |w|)^2 / (g R)) must exceed the limit, "
              "and in every simulation run the bank reference must sit on the limit mostly downwind "
              "(more than half of the settled samples on the limit have ground speed above airspeed), "
              "with a larger mean |e_t| downwind than upwind. holds: all runs; partly: some.",
              header=("case", "needed downwind [deg]", "limit [deg]", "time on limit", "of it downwind",
                      "mean abs e_t downwind / upwind [m]"))
    runs = _group(outcomes, SIMULATION)
    why = _missing(runs)
    if why:
        c.evidence = why
        return c
    ok = []
    needed = math.nan
    for o in runs:
        cols = o.result.columns
        st = _settled(o)
        limit = float(o.metrics["bank_limit_deg"])
        needed = required_downwind_bank_deg(o)
        on = np.abs(np.degrees(np.asarray(cols["bank_ref_rad"]))) >= limit - ON_LIMIT_TOL_DEG
        downwind = np.asarray(cols["groundspeed_mps"]) > np.asarray(cols["airspeed_mps"])
        e = np.abs(np.asarray(cols["xtrack_m"]))
        n_on = int(np.sum(on & st))
        share = float(np.sum(on & st & downwind)) / n_on if n_on else 0.0
        e_dw = float(np.mean(e[st & downwind])) if np.any(st & downwind) else math.nan
        e_uw = float(np.mean(e[st & ~downwind])) if np.any(st & ~downwind) else math.nan
        ok.append(needed > limit and n_on > 0 and share > 0.5 and e_dw > e_uw)
        c.rows.append((o.case.case_id, fmt_number(needed, ".1f"), fmt_number(limit, ".1f"),
                       f"{100.0 * n_on / max(1, int(np.sum(st))):.0f} %", f"{100.0 * share:.0f} %",
                       f"{fmt_number(e_dw)} / {fmt_number(e_uw)}"))
        c.data.append({"case": o.case.case_id, "needed_downwind_bank_deg": needed, "limit_deg": limit,
                       "settled_share_on_limit": n_on / max(1, int(np.sum(st))), "on_limit_downwind_share": share,
                       "mean_abs_xtrack_downwind_m": e_dw, "mean_abs_xtrack_upwind_m": e_uw})
    c.verdict = _count_verdict(ok)
    c.evidence = (f"the circle needs {needed:.1f} deg downwind against a 35 deg limit; {sum(ok)} of {len(ok)} "
                  "runs sit on the limit mostly downwind with the larger error there")
    return c


def claim_plan_change(outcomes: Mapping[str, CaseOutcome]) -> Claim:
    c = Claim("C4", "Without the plan-change penalty the first control jumps",
              "If the deviation between consecutive NMPC plans is not penalised, the first node's "
              "control (the applied bank reference) can jump noticeably between solves.",
              "For every weight preset and horizon flown, the largest step of the applied bank "
              "reference between consecutive calls must be larger without the penalty than with it. "
              "holds: all pairs; partly: some.",
              header=("weights", "N", "max step with / without [deg]", "mean step with / without [deg]"),
              figure="simulation_plan_change.png")
    runs = _group(outcomes, SIMULATION)
    why = _missing(runs)
    if why:
        c.evidence = why
        return c
    table: dict[tuple[str, int], dict[bool, np.ndarray]] = {}
    for o in runs:
        n, pen, preset = _nmpc_setup(o)
        table.setdefault((preset, n), {})[pen] = bank_steps_deg(o)
    ok = []
    for (preset, n), by_pen in table.items():
        if True not in by_pen or False not in by_pen:
            continue
        on, off = by_pen[True], by_pen[False]
        ok.append(float(off.max()) > float(on.max()))
        c.rows.append((preset, str(n), f"{on.max():.2f} / {off.max():.2f}", f"{on.mean():.3f} / {off.mean():.3f}"))
        c.data.append({"weights": preset, "horizon": n, "max_step_penalty_deg": float(on.max()),
                       "max_step_no_penalty_deg": float(off.max()), "mean_step_penalty_deg": float(on.mean()),
                       "mean_step_no_penalty_deg": float(off.mean())})
    c.verdict = _count_verdict(ok)
    c.evidence = f"larger jumps without the penalty in {sum(ok)} of {len(ok)} set-ups"
    return c


def claim_real_time(outcomes: Mapping[str, CaseOutcome]) -> Claim:
    c = Claim("C5", "The NMPC runs in real time within the 50 ms period",
              f"The whole NMPC node took at most {PAPER_MAX_SOLVE_MS} ms on an ODROID-U3 against the 50 ms "
              "control period.",
              "Every NMPC call of every run must finish within the control period (1 / rate_hz). holds: "
              "no call over it; partly: p99 within the period but some calls over it (on this shared "
              "machine stalls of tens of ms occur, see docs/benchmarks.md); does not hold: p99 over it.",
              header=("case", "calls", "median [ms]", "p99 [ms]", "max [ms]", "period [ms]", "calls over"))
    runs = [o for o in outcomes.values() if o.case.controller == "nmpc"]
    why = _missing(runs)
    if why:
        c.evidence = why
        return c
    all_over, all_p99_ok, worst = 0, True, 0.0
    for o in runs:
        period_ms = 1e3 / o.scenario.guidance.rate_hz
        solve = np.asarray(o.result.columns["solve_ms"], dtype=float)
        solve = solve[np.isfinite(solve)]
        over = int(np.sum(solve > period_ms))
        p50, p99, mx = (float(np.percentile(solve, 50)), float(np.percentile(solve, 99)), float(solve.max()))
        all_over += over
        all_p99_ok &= p99 <= period_ms
        worst = max(worst, mx)
        c.rows.append((o.case.case_id, str(solve.size), fmt_number(p50, ".3f"), fmt_number(p99, ".3f"),
                       fmt_number(mx, ".2f"), fmt_number(period_ms, ".0f"), str(over)))
        c.data.append({"case": o.case.case_id, "calls": int(solve.size), "median_ms": p50, "p99_ms": p99,
                       "max_ms": mx, "period_ms": period_ms, "calls_over_period": over})
    c.verdict = HOLDS if all_over == 0 else (PARTLY if all_p99_ok else NOT_HELD)
    c.evidence = (f"slowest call {worst:.2f} ms over {sum(int(r[1]) for r in c.rows)} calls, "
                  f"{all_over} over the period")
    return c


def claim_calm_accuracy(outcomes: Mapping[str, CaseOutcome]) -> Claim:
    c = Claim("C6", "About 1 m of steady-state error in calm air (loiter, box, Dubins)",
              "In calm-air flights of loiter, box and Dubins missions the converged cross-track error "
              f"stays within about {FLIGHT_ACCURACY_M:.0f} m.",
              f"NMPC with the harness default weights on the calm JSBSim missions: holds when every settled "
              f"max |e_t| <= {FLIGHT_ACCURACY_M:.0f} m; partly when every settled RMS is within it but some "
              "maximum is not; does not hold otherwise. Runs with the paper's flight weights are listed "
              "for reference and do not enter the verdict.",
              header=("mission", "weights", "settled RMS [m]", "settled max [m]", "segments flown"),
              figure="calm_missions.png")
    runs = _group(outcomes, CALM, "nmpc")
    why = _missing(runs)
    if why:
        c.evidence = why
        return c
    judged = [o for o in runs if not o.case.overrides]
    rms = [float(o.metrics["xtrack_rms_settled_m"]) for o in judged]
    mx = [float(o.metrics["xtrack_max_settled_m"]) for o in judged]
    for o in runs:
        m = o.metrics
        c.rows.append((o.scenario.name, o.scenario.guidance.nmpc.weights_preset
                       + ("" if not o.case.overrides else " (reference)"),
                       fmt_number(m["xtrack_rms_settled_m"]), fmt_number(m["xtrack_max_settled_m"]),
                       str(m["segments_completed"])))
        c.data.append({"case": o.case.case_id, "in_verdict": not o.case.overrides,
                       "rms_settled_m": m["xtrack_rms_settled_m"], "max_settled_m": m["xtrack_max_settled_m"]})
    if not judged:
        c.evidence = "no default-weight NMPC runs"
        return c
    if all(x <= FLIGHT_ACCURACY_M for x in mx):
        c.verdict = HOLDS
    elif all(x <= FLIGHT_ACCURACY_M for x in rms):
        c.verdict = PARTLY
    else:
        c.verdict = NOT_HELD
    c.evidence = (f"settled RMS {', '.join(fmt_number(x) for x in rms)} m, "
                  f"settled max {', '.join(fmt_number(x) for x in mx)} m "
                  f"({', '.join(o.scenario.name for o in judged)})")
    return c


def claim_l1_similar(outcomes: Mapping[str, CaseOutcome]) -> Claim:
    c = Claim("C7", "In calm air L1 tracks about as well",
              "The same trajectories flown with L1 guidance in calm conditions give similar path "
              "tracking; the paper does not claim the NMPC beats L1 in general.",
              f"Per calm mission, L1 counts as similar when its settled RMS is within {SIMILAR_FACTOR:g}x the "
              f"NMPC's or itself within {SIMILAR_ABS_M:.0f} m. holds: every mission; partly: some. The verdict "
              "is judged on L1 with the aircraft's tuned gains (`harness tune l1`, the harness default): the "
              "paper's flights compared the NMPC with an L1 set up for their aircraft, not with PX4's "
              "airframe-independent defaults. The same test with PX4's defaults (period 20 s, damping 0.75) "
              "is reported beside it and named in the evidence; it does not change the verdict. NPFG is "
              "listed for reference.",
              header=("mission", "NMPC settled RMS [m]", "L1 tuned gains", "L1 tuned settled RMS [m]",
                      "similar (tuned)", "L1 PX4 defaults settled RMS [m]", "similar (PX4 defaults)",
                      "NPFG tuned / PX4 defaults settled RMS [m]"))
    nmpc = {o.scenario.name: o for o in _group(outcomes, CALM, "nmpc") if not o.case.overrides}
    l1 = {o.scenario.name: o for o in _group(outcomes, CALM, "l1") if not flies_px4_gains(o.case)}
    l1_px4 = {o.scenario.name: o for o in _group(outcomes, CALM, "l1") if flies_px4_gains(o.case)}
    npfg = {(o.scenario.name, flies_px4_gains(o.case)): o for o in _group(outcomes, CALM, "npfg")}
    why = _missing(list(nmpc.values()) + list(l1.values()) + list(l1_px4.values()) + list(npfg.values()))
    if why:
        c.evidence = why
        return c

    def similar(a: float, b: float) -> bool:
        return b <= SIMILAR_ABS_M or b <= SIMILAR_FACTOR * a

    ok, ok_px4 = [], []
    for name in CALM_SCENARIOS:
        if name not in nmpc or name not in l1:
            continue
        a = float(nmpc[name].metrics["xtrack_rms_settled_m"])
        b = float(l1[name].metrics["xtrack_rms_settled_m"])
        ok.append(similar(a, b))
        p = float(l1_px4[name].metrics["xtrack_rms_settled_m"]) if name in l1_px4 else None
        if p is not None:
            ok_px4.append(similar(a, p))
        n_t, n_p = npfg.get((name, False)), npfg.get((name, True))
        npfg_cell = ("-" if n_t is None and n_p is None else
                     f"{fmt_number(n_t.metrics['xtrack_rms_settled_m'] if n_t else None)} / "
                     f"{fmt_number(n_p.metrics['xtrack_rms_settled_m'] if n_p else None)}")
        c.rows.append((name, fmt_number(a), gains_text(l1[name].metrics), fmt_number(b), "yes" if ok[-1] else "no",
                       fmt_number(p), "-" if p is None else ("yes" if ok_px4[-1] else "no"), npfg_cell))
        c.data.append({"mission": name, "nmpc_rms_settled_m": a, "l1_rms_settled_m": b, "similar": ok[-1],
                       "l1_gains": l1[name].metrics.get("guidance_gains"),
                       "l1_px4_rms_settled_m": p, "similar_px4": ok_px4[-1] if p is not None else None,
                       "npfg_rms_settled_m": n_t.metrics["xtrack_rms_settled_m"] if n_t else None,
                       "npfg_px4_rms_settled_m": n_p.metrics["xtrack_rms_settled_m"] if n_p else None})
    c.verdict = _count_verdict(ok)
    sources = sorted({str((o.metrics.get("guidance_gains") or {}).get("source")) for o in l1.values()})
    c.evidence = (f"tuned L1 (gains source: {', '.join(sources)}) similar on {sum(ok)} of {len(ok)} missions; "
                  f"with PX4's defaults similar on {sum(ok_px4)} of {len(ok_px4)}")
    return c


def claim_roll_model(sysid: SysidResult | None, failure: str | None = None) -> Claim:
    c = Claim("C8", "Identified second-order closed-loop roll dynamics",
              "The attitude-controlled roll response mu_r -> mu is identified from flight data and "
              f"modelled as second order (paper: omega_n about {PAPER_ROLL_OMEGA_N_RPS} rad/s, zeta about "
              f"{PAPER_ROLL_ZETA}), good enough to predict with.",
              f"`harness sysid` on the JSBSim Techpod with the shipped gains: holds when the 2nd-order "
              f"model's validation fit on held-out 2-1-1 manoeuvres is >= {ROLL_FIT_PERCENT:.0f} %. The fit on "
              "the large-amplitude check manoeuvres is reported beside it.",
              header=("b0", "a1", "a0", "omega_n [rad/s]", "zeta", "validation fit", "check fit (30 deg)"))
    if sysid is None:
        c.evidence = failure or "identification not run"
        return c
    fit = sysid.roll_model
    c.rows.append((fmt_number(fit.b0, ".3f"), fmt_number(fit.a1, ".3f"), fmt_number(fit.a0, ".3f"),
                   fmt_number(fit.omega_n_rps), fmt_number(fit.zeta), f"{fit.fit_val_percent:.1f} %",
                   f"{sysid.check_fit_percent:.1f} %"))
    c.data.append({"b0": fit.b0, "a1": fit.a1, "a0": fit.a0, "omega_n_rps": fit.omega_n_rps, "zeta": fit.zeta,
                   "fit_validation_percent": fit.fit_val_percent, "fit_check_percent": sysid.check_fit_percent})
    c.verdict = HOLDS if fit.fit_val_percent >= ROLL_FIT_PERCENT else NOT_HELD
    c.evidence = (f"validation fit {fit.fit_val_percent:.1f} % (omega_n {fit.omega_n_rps:.2f} rad/s, "
                  f"zeta {fit.zeta:.2f}); check fit {sysid.check_fit_percent:.1f} %")
    return c


def comparison_strong_wind(outcomes: Mapping[str, CaseOutcome]) -> Claim:
    c = Claim("E1", "Harness comparison: NMPC vs L1 in the strong-wind loiter on JSBSim",
              "Not a claim of the paper (its strong-wind results are simulations of its own model, and "
              "it does not claim the NMPC beats L1); reported because users ask.",
              "holds when the NMPC's settled RMS cross-track is below L1's (tuned gains); NPFG is listed for "
              "reference.",
              header=("controller", "gains", "settled RMS [m]", "settled max [m]",
                      "bank ref max [deg]"),
              figure="strong_wind_jsbsim.png")
    runs = _group(outcomes, STRONG_WIND)
    why = _missing(runs)
    if why:
        c.evidence = why
        return c
    by = {o.case.controller: o for o in runs}
    for name, o in by.items():
        m = o.metrics
        c.rows.append((name, gains_text(o.metrics), fmt_number(m["xtrack_rms_settled_m"]),
                       fmt_number(m["xtrack_max_settled_m"]), fmt_number(m["bank_ref_max_abs_deg"], ".1f")))
        c.data.append({"controller": name, "rms_settled_m": m["xtrack_rms_settled_m"],
                       "max_settled_m": m["xtrack_max_settled_m"]})
    if "nmpc" in by and "l1" in by:
        a = float(by["nmpc"].metrics["xtrack_rms_settled_m"])
        b = float(by["l1"].metrics["xtrack_rms_settled_m"])
        c.verdict = HOLDS if a < b else NOT_HELD
        c.evidence = f"NMPC {a:.2f} m vs L1 {b:.2f} m settled RMS"
    return c


CASE_CLAIMS: tuple[Callable[[Mapping[str, CaseOutcome]], Claim], ...] = (
    claim_horizon, claim_bank_bound, claim_unavoidable_error, claim_plan_change, claim_real_time,
    claim_calm_accuracy, claim_l1_similar,
)


def evaluate_claims(outcomes: Mapping[str, CaseOutcome], sysid: SysidResult | None,
                    sysid_failure: str | None = None) -> list[Claim]:
    """Every claim (C1-C8) and harness comparison (E1), in report order."""
    claims = [f(outcomes) for f in CASE_CLAIMS]
    claims.append(claim_roll_model(sysid, sysid_failure))
    claims.append(comparison_strong_wind(outcomes))
    return claims

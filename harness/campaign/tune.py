"""``harness tune l1|npfg|nmpc``: the tuning of a guidance law's two tuned keys (docs/tuning.md).

A tuning is a campaign (:mod:`harness.campaign.spec`) whose grid is the two keys of
:data:`~harness.guidance_gains.TUNABLE` (``guidance.<controller>.period_s`` x ``.damping``
for L1/NPFG, ``guidance.nmpc.tracking_weight_scale`` x ``.disturbance_tau_s`` for the NMPC)
over training scenarios (shipped: ``scenarios/tuning/``, flown by
``scenarios/campaigns/tune_<controller>.yaml``) and seeds, flown by the campaign driver on
local processes or a Dask cluster. The grid must hold the reference defaults (PX4's for
L1/NPFG, the ``NmpcSettings`` defaults for the NMPC: the settings model's field defaults),
because the objective is measured against them:

- per run, the score ``s = xtrack_rms_settled_m + 0.25 xtrack_max_settled_m +
  1 m/deg x bank_ref_step_mean_deg`` (metres: the settled tracking error, its worst
  excursion, and a charge for a bank reference that jumps between guidance calls);
- per candidate, the objective ``J = mean over training (scenario, seed) of
  s(candidate) / s(reference defaults)``: every training scenario weighs the same whatever
  its error scale, and the reference defaults score exactly 1. A candidate with a failed run is not
  eligible (``J`` is null in the tables).

The candidates within 1 % of the least ``J`` count as equally good (a different
sensor-noise seed moves ``J`` about that much); the reference defaults stay when they are
among them (a tuning moves off them only beyond the noise), otherwise the gentlest law that
does as well (:data:`CHOICE_ORDER`: the longest period for L1/NPFG; the smallest tracking
weight scale, then the longest disturbance time constant for the NMPC), then the least ``J``.
The tuning directory holds the campaign files
(``plan.json``, ``runs.csv``, ``runs.parquet``, ``summary.*``, ``figures/``) and
``tuning.csv`` (one row per candidate), ``tuning.json``, ``tuning.md`` and
``objective.png``; ``--write`` also writes ``<aircraft folder>/guidance.yaml`` with the
provenance. Bad input (a controller that cannot be tuned, a campaign file that is not a
tuning) exits 2 before anything is written.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from harness.campaign.spec import Campaign
from harness.campaign.stats import number_text
from harness.guidance_gains import (
    PROVENANCE_KEY,
    REFERENCE_NAME,
    TUNABLE,
    GainsFileError,
    px4_defaults,
    read_gains_file,
)
from harness.scenario import ScenarioError

log = logging.getLogger(__name__)

#: Weight of the settled maximum cross-track error in the run score.
MAX_WEIGHT: float = 0.25
#: Charge for the mean bank-reference step, metres per degree.
BANK_STEP_WEIGHT_M_PER_DEG: float = 1.0
#: The metrics the score reads (``metrics.json`` keys, docs/metrics.md).
SCORE_METRICS: tuple[str, ...] = ("xtrack_rms_settled_m", "xtrack_max_settled_m", "bank_ref_step_mean_deg")
OBJECTIVE_TEXT: str = (
    f"J = mean over the training runs (scenario, seed) of s / s_px4, where s = xtrack_rms_settled_m + "
    f"{MAX_WEIGHT:g} * xtrack_max_settled_m + {BANK_STEP_WEIGHT_M_PER_DEG:g} m/deg * bank_ref_step_mean_deg "
    "(metres, from each run's metrics.json) and s_px4 is the score of the reference defaults (PX4's for l1/npfg, "
    "the NmpcSettings defaults for nmpc) on the same scenario and seed; they score 1, lower is better; a "
    "candidate with a failed run is not eligible")
#: Candidates within this relative margin of the least objective count as equally good: one
#: sensor-noise seed moves J of a candidate by about this much (docs/tuning.md).
TIE_RTOL: float = 0.01
#: The choice among the equally good candidates when the reference defaults are not among them, per
#: controller: (column of the candidate table, ascending), the gentlest law first, then the least J.
CHOICE_ORDER: dict[str, tuple[tuple[str, bool], ...]] = {
    "l1": (("period_s", False), ("objective", True), ("damping", False)),
    "npfg": (("period_s", False), ("objective", True), ("damping", False)),
    "nmpc": (("tracking_weight_scale", True), ("disturbance_tau_s", False), ("objective", True)),
}
#: The gentlest-law order of :data:`CHOICE_ORDER` in words.
GENTLEST_TEXT: dict[str, str] = {
    "l1": "the longest period is chosen, then the least J",
    "npfg": "the longest period is chosen, then the least J",
    "nmpc": "the smallest tracking_weight_scale is chosen, then the largest disturbance_tau_s, then the least J",
}

#: The choice among equally good candidates of a law without an entry above (a plug-in's): the least J.
DEFAULT_CHOICE_ORDER: tuple[tuple[str, bool], ...] = (("objective", True),)
DEFAULT_GENTLEST_TEXT = "the least J is chosen"


def default_campaign(ctrl: str) -> str:
    """The tuning campaign of ``harness tune CTRL`` without ``--campaign``: the law's own
    (:attr:`~controllers.registry.GuidanceLaw.tune_campaign`, a plug-in's) or the shipped
    ``tune_<ctrl>``."""
    from controllers.registry import laws

    law = laws().get(ctrl)
    return (law.tune_campaign if law is not None else None) or f"tune_{ctrl}"


def choice_text(ctrl: str) -> str:
    """The choice rule of a tuning of ``ctrl`` in words."""
    return (f"the candidates within {100 * TIE_RTOL:g} % of the least J count as equally good (one sensor-noise "
            f"seed moves J about that much); {REFERENCE_NAME[ctrl]} stay when they are among them, otherwise "
            f"{GENTLEST_TEXT.get(ctrl, DEFAULT_GENTLEST_TEXT)}")


#: The choice rule of the baseline tunings (l1, npfg) in words (:func:`choice_text`).
CHOICE_TEXT: str = choice_text("l1")
TUNE_PREFIX = "tune"
TUNING_CSV = "tuning.csv"
TUNING_JSON = "tuning.json"
TUNING_MD = "tuning.md"
OBJECTIVE_PNG = "objective.png"
#: Grid values closer than this to a reference default count as the default.
DEFAULT_MATCH_TOL: float = 1e-9


# --------------------------------------------------------------------------- checks
def tunable_controllers() -> dict[str, type]:
    """Controller -> its settings model, for the tunable controllers."""
    from harness.scenario import GuidanceSettings

    return {ctrl: GuidanceSettings.model_fields[ctrl].annotation for ctrl in TUNABLE}


def check_controller(ctrl: str) -> type:
    """The settings model of a tunable controller; :class:`~harness.errors.BadInput` otherwise."""
    from controllers.registry import registry, unknown_message
    from harness.errors import BadInput

    have = tunable_controllers()
    if ctrl in registry().failed:  # a plug-in that did not load
        raise BadInput(unknown_message(ctrl))
    if ctrl not in have:
        raise BadInput(f"controller {ctrl!r} cannot be tuned; tunable: {', '.join(have)}")
    return have[ctrl]


def grid_keys(ctrl: str) -> dict[str, str]:
    """Tuned key (``period_s``) -> its dotted scenario key (``guidance.l1.period_s``)."""
    return {k: f"guidance.{ctrl}.{k}" for k in TUNABLE[ctrl]}


def check_tuning_campaign(campaign: Campaign, ctrl: str, settings_type: type) -> str:
    """Check that a loaded campaign is a tuning of ``ctrl``; return the aircraft it trains on.

    Raises
    ------
    ScenarioError
        naming the campaign file and the field: other controllers, grid keys other than
        the tuned ones (or one missing), random draws, a grid without the reference defaults,
        training scenarios of different aircraft
    """
    spec, source = campaign.spec, str(campaign.source)
    if spec.controllers != [ctrl]:
        raise ScenarioError(source, "controllers", f"a tuning of {ctrl} flies exactly [{ctrl}], got {spec.controllers}")
    if spec.random is not None:
        raise ScenarioError(source, "random", "a tuning searches a grid; random draws are not allowed")
    keys = grid_keys(ctrl)
    for key in spec.grid:
        if key not in keys.values():
            raise ScenarioError(source, f"grid.{key}", f"a tuning of {ctrl} varies only {', '.join(keys.values())}")
    defaults = px4_defaults(settings_type, ctrl)
    for k, dotted in keys.items():
        if dotted not in spec.grid:
            raise ScenarioError(source, f"grid.{dotted}", "required key is missing")
        values = spec.grid[dotted]
        if not isinstance(values, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                   for v in values):
            raise ScenarioError(source, f"grid.{dotted}", "expected a list of numbers")
        if not any(abs(float(v) - defaults[k]) <= DEFAULT_MATCH_TOL for v in values):
            raise ScenarioError(source, f"grid.{dotted}", f"must hold the default {defaults[k]:g} "
                                f"({REFERENCE_NAME[ctrl]}): the objective is measured against them")
    aircraft = {r.resolved.aircraft for r in campaign.runs}
    if len(aircraft) != 1:
        raise ScenarioError(source, "scenarios", f"the training scenarios fly different aircraft "
                            f"({', '.join(sorted(aircraft))}); a tuning is for one aircraft")
    return aircraft.pop()


# --------------------------------------------------------------------------- objective
def run_score(metrics: Mapping[str, Any]) -> float:
    """The score ``s`` of one run from its metrics, m (see the module docstring)."""
    return (float(metrics["xtrack_rms_settled_m"]) + MAX_WEIGHT * float(metrics["xtrack_max_settled_m"])
            + BANK_STEP_WEIGHT_M_PER_DEG * float(metrics["bank_ref_step_mean_deg"]))


def objective_table(runs: pd.DataFrame, ctrl: str, settings_type: type) -> pd.DataFrame:
    """One row per candidate (its two tuned keys, e.g. ``period_s``, ``damping``): ``objective``
    (null when not eligible), ``runs``, ``failed``, ``mean_score_m`` and ``ratio.<scenario>``
    (the mean of s / s_px4 over that scenario's seeds), computed from the campaign's run table.

    Raises
    ------
    ValueError
        a run of the reference defaults failed (there is nothing to measure against)
    """
    keys = grid_keys(ctrl)
    names = list(TUNABLE[ctrl])
    df = pd.DataFrame({
        **{k: runs[keys[k]].astype(float) for k in names},
        "scenario": runs["scenario"].astype(str), "seed": runs["seed"].astype(int),
        "ok": runs["status"].astype(str) == "completed"})
    df["score_m"] = [run_score(r) if ok else math.nan
                     for r, ok in zip(runs[list(SCORE_METRICS)].to_dict("records"), df["ok"])]
    defaults = px4_defaults(settings_type, ctrl)
    base = df[_matches(df, defaults)].set_index(["scenario", "seed"])["score_m"]
    if base.isna().any() or base.empty:
        bad = ", ".join(f"{s} seed {k}" for s, k in base[base.isna()].index) or "all"
        raise ValueError(f"the reference defaults ({REFERENCE_NAME[ctrl]}) failed on {bad}: no reference to "
                         "measure the candidates against")
    df["ratio"] = df["score_m"].to_numpy() / base.loc[list(zip(df["scenario"], df["seed"]))].to_numpy()
    rows = []
    for values, g in df.groupby(names, sort=True):
        failed = int((~g["ok"]).sum())
        row: dict[str, Any] = {**{k: float(v) for k, v in zip(names, values)},
                               "objective": float(g["ratio"].mean()) if failed == 0 else None,
                               "runs": int(len(g)), "failed": failed,
                               "mean_score_m": float(g["score_m"].mean()) if failed == 0 else None}
        for scn, gs in g.groupby("scenario", sort=True):
            row[f"ratio.{scn}"] = float(gs["ratio"].mean()) if gs["ok"].all() else None
        rows.append(row)
    return pd.DataFrame(rows)


def _matches(df: pd.DataFrame, values: Mapping[str, float]) -> pd.Series:
    """Rows of ``df`` whose columns equal ``values`` (within :data:`DEFAULT_MATCH_TOL`)."""
    hit = pd.Series(True, index=df.index)
    for k, v in values.items():
        hit &= (df[k] - float(v)).abs() <= DEFAULT_MATCH_TOL
    return hit


def near_best(table: pd.DataFrame) -> pd.DataFrame:
    """The eligible candidates whose objective is within :data:`TIE_RTOL` of the least."""
    ok = table[table["objective"].notna()]
    if ok.empty:
        raise ValueError("no candidate completed every training run")
    return ok[ok["objective"] <= ok["objective"].min() * (1.0 + TIE_RTOL)]


def choose(table: pd.DataFrame, px4: Mapping[str, float] | None = None, ctrl: str = "l1") -> dict[str, Any]:
    """The chosen candidate among :func:`near_best`.

    The reference defaults (``px4``: the tuned keys' values) stay when they are among the
    equally good: a tuning moves off them only when a candidate beats them by more than the
    noise. Otherwise the gentlest law that is as good, in the order :data:`CHOICE_ORDER` of
    ``ctrl`` gives (L1/NPFG: the longest period, then the least objective, then the higher
    damping; NMPC: the smallest tracking weight scale, then the longest disturbance time
    constant, then the least objective).
    """
    near = near_best(table)
    if px4 is not None:
        hit = near[_matches(near, px4)]
        if not hit.empty:
            near = hit
    order = CHOICE_ORDER.get(ctrl, DEFAULT_CHOICE_ORDER)
    best = near.sort_values([c for c, _ in order], ascending=[a for _, a in order]).iloc[0]
    return {k: (None if v is None or (isinstance(v, float) and math.isnan(v)) else v) for k, v in best.items()}


def candidate(table: pd.DataFrame, values: Mapping[str, float]) -> dict[str, Any]:
    """The row of ``table`` with the tuned keys' ``values``."""
    hit = table[_matches(table, values)]
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in hit.iloc[0].items()}


# --------------------------------------------------------------------------- outputs
#: Axis and legend names of the tuned keys.
KEY_LABELS: dict[str, str] = {"period_s": "period [s]", "damping": "damping",
                              "tracking_weight_scale": "tracking weight scale",
                              "disturbance_tau_s": "disturbance tau [s]"}


def reference_label(ctrl: str) -> str:
    """How the tables and the figure name the reference candidate."""
    if ctrl in ("l1", "npfg"):
        return "PX4 defaults"
    return "NmpcSettings defaults" if ctrl == "nmpc" else REFERENCE_NAME[ctrl].removeprefix("the ")


def plot_objective(table: pd.DataFrame, chosen: Mapping[str, Any], px4: Mapping[str, Any], ctrl: str,
                   path: Path) -> Path:
    """``objective.png``: the objective against the first tuned key (the period; the tracking
    weight scale, on a log axis), one line per value of the second; the chosen candidate and
    the reference defaults marked."""
    from harness.plots import new_figure, save_figure

    kx, kl = TUNABLE[ctrl]
    ref = reference_label(ctrl)
    fig = new_figure(8, 5)
    ax = fig.add_subplot(1, 1, 1)
    for d, g in table.groupby(kl, sort=True):
        g = g.sort_values(kx)
        y = pd.to_numeric(g["objective"], errors="coerce")
        ax.plot(g[kx], y, marker="o", ms=3, label=f"{KEY_LABELS.get(kl, kl)} {d:g}")
    ax.plot([px4[kx]], [px4["objective"]], "ks", ms=9, mfc="none", label=ref)
    ax.plot([chosen[kx]], [chosen["objective"]], "r*", ms=14, label="chosen")
    ax.axhline(1.0, color="0.6", lw=0.8, ls="--")
    if kx == "tracking_weight_scale":
        ax.set_xscale("log")
    ax.set_xlabel(KEY_LABELS.get(kx, kx))
    ax.set_ylabel(f"objective J ({ref} = 1)")
    ax.set_title(f"harness tune {ctrl}: J = mean s / s_px4 over the training runs")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.11, top=0.92)
    return save_figure(fig, path)


def table_csv(table: pd.DataFrame) -> str:
    cols = list(table.columns)
    lines = [",".join(cols)]
    for rec in table.to_dict("records"):
        lines.append(",".join("" if v is None or (isinstance(v, float) and math.isnan(v)) else repr(v)
                              if isinstance(v, float) else str(v) for v in (rec[c] for c in cols)))
    return "\n".join(lines) + "\n"


def tuning_markdown(doc: Mapping[str, Any], table: pd.DataFrame) -> str:
    """``tuning.md``: objective, training set, the objective matrix, chosen vs the reference
    defaults per scenario."""
    ctrl, ch, px4 = doc["controller"], doc["chosen"], doc["px4_default"]
    kr, kc = TUNABLE[ctrl]
    ref = reference_label(ctrl)
    rows_v = sorted(table[kr].unique())
    cols_v = sorted(table[kc].unique())
    lines = [f"# harness tune {ctrl}", "",
             f"Aircraft `{doc['aircraft']}`, {doc['runs']} runs ({doc['failed_runs']} failed), "
             f"{doc['wall_time_s']:.0f} s wall; campaign `{doc['campaign']}`.", "",
             f"**Chosen: {values_text(ch, ctrl)}, J = {number_text(ch['objective'])}** "
             f"({ref} {values_text(px4, ctrl)}: J = {number_text(px4['objective'])}).", "",
             f"Objective: {doc['objective']}.", "", f"Choice: {doc['choice_rule']}.", "",
             f"Training scenarios: {', '.join(f'`{s}`' for s in doc['training'])}; seeds {doc['seeds']}.", "",
             f"## J per candidate (rows: {KEY_LABELS.get(kr, kr)}, columns: {KEY_LABELS.get(kc, kc)})", "",
             f"| {kr} | " + " | ".join(f"{d:g}" for d in cols_v) + " |",
             "| ---: | " + " | ".join("---:" for _ in cols_v) + " |"]
    for p in rows_v:
        cells = []
        for d in cols_v:
            hit = table[(table[kr] == p) & (table[kc] == d)]
            v = number_text(hit["objective"].iloc[0]) if len(hit) else ""
            if p == ch[kr] and d == ch[kc]:
                v = f"**{v}**"
            cells.append(v)
        lines.append(f"| {p:g} | " + " | ".join(cells) + " |")
    lines += ["", "## s / s_px4 per training scenario", "",
              f"| scenario | chosen | {ref} |", "| --- | ---: | ---: |"]
    for s in doc["training"]:
        lines.append(f"| {s} | {number_text(ch.get(f'ratio.{s}'))} | {number_text(px4.get(f'ratio.{s}'))} |")
    return "\n".join(lines) + "\n"


def values_text(rec: Mapping[str, Any], ctrl: str) -> str:
    """A candidate's tuned keys in words: ``period 14 s, damping 0.8``."""
    from harness.compare import GAINS_FORMATS

    return ", ".join(GAINS_FORMATS.get(k, f"{k} {{:g}}").format(float(rec[k])) for k in TUNABLE[ctrl])


def guidance_yaml_text(existing: Mapping[str, Any], ctrl: str, chosen: Mapping[str, Any],
                       provenance: Mapping[str, Any]) -> str:
    """The new ``guidance.yaml``: ``existing`` with the section of ``ctrl`` replaced."""
    doc = {k: v for k, v in existing.items() if k != ctrl}
    doc[ctrl] = {k: float(chosen[k]) for k in TUNABLE[ctrl]}
    doc[ctrl][PROVENANCE_KEY] = dict(provenance)
    doc = {k: doc[k] for k in [c for c in TUNABLE if c in doc] + [c for c in doc if c not in TUNABLE]}
    header = ("# Tuned guidance gains of this aircraft, written by `harness tune` (docs/tuning.md).\n"
              "# Scenarios that do not set guidance.<controller>.period_s/damping (nmpc: tracking_weight_scale/\n"
              "# disturbance_tau_s) fly these values unless guidance.baseline_gains is px4. Each section's\n"
              "# `tuning` entry records how they were found.\n")
    return header + yaml.safe_dump(doc, sort_keys=False, width=100)


def existing_gains(path: Path) -> dict[str, Any]:
    """The ``guidance.yaml`` that ``--write`` will update (empty when there is none);
    :class:`~harness.errors.BadInput` when it is not a YAML mapping."""
    from harness.errors import BadInput

    try:
        return read_gains_file(path)
    except GainsFileError as e:
        raise BadInput(str(e)) from None


def write_tuning(out: Path, campaign: Campaign, runs: pd.DataFrame, ctrl: str, settings_type: type, aircraft: str,
                 *, failed_runs: int, wall_time_s: float, write_to: Path | None = None,
                 existing: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Score the finished tuning campaign (``runs``: its run table, the content of
    ``out/runs.parquet``, :func:`harness.campaign.execute.run_table`) and write into ``out``
    ``tuning.csv``, ``tuning.json``, ``tuning.md``, ``objective.png`` and, when ``write_to``
    is given, the aircraft's ``guidance.yaml`` (``existing`` sections of other controllers
    kept). Returns the ``tuning.json`` document.

    Raises
    ------
    ValueError
        no choice can be made (a run of the reference defaults failed, or every candidate
        has a failed run); nothing is written then
    """
    from datetime import UTC, datetime

    from harness.atomic import write_text_atomic
    from harness.outputs import write_json
    from harness.reproduce.report import git_commit

    table = objective_table(runs, ctrl, settings_type)
    defaults = px4_defaults(settings_type, ctrl)
    chosen = choose(table, defaults, ctrl)
    px4 = candidate(table, defaults)
    grid = {k: [float(v) for v in campaign.spec.grid[d]] for k, d in grid_keys(ctrl).items()}
    training = list(dict.fromkeys(r.scenario for r in campaign.runs))
    seeds = sorted({r.seed for r in campaign.runs})
    doc = json_ready({
        "controller": ctrl, "aircraft": aircraft, "campaign": campaign.name, "campaign_file": str(campaign.source),
        "objective": OBJECTIVE_TEXT, "score_metrics": list(SCORE_METRICS),
        "weights": {"xtrack_max_settled_m": MAX_WEIGHT, "bank_ref_step_mean_deg_m_per_deg": BANK_STEP_WEIGHT_M_PER_DEG},
        "grid": grid, "training": training, "seeds": seeds, "runs": len(campaign.runs), "failed_runs": failed_runs,
        "wall_time_s": wall_time_s, "date_utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "commit": git_commit(), "choice_rule": choice_text(ctrl), "chosen": chosen, "px4_default": px4,
        "near_best": near_best(table)[[*TUNABLE[ctrl], "objective"]].to_dict("records"),
        "candidates": table.to_dict("records"),
        "written": str(write_to) if write_to is not None else None})
    write_json(doc, out / TUNING_JSON)
    write_text_atomic(out / TUNING_CSV, table_csv(table))
    write_text_atomic(out / TUNING_MD, tuning_markdown(doc, table))
    plot_objective(table, doc["chosen"], doc["px4_default"], ctrl, out / OBJECTIVE_PNG)
    if write_to is not None:
        provenance = {"date_utc": doc["date_utc"], "commit": doc["commit"], "objective": OBJECTIVE_TEXT,
                      "objective_value": doc["chosen"]["objective"],
                      "px4_default": {**defaults, "objective_value": doc["px4_default"]["objective"]},
                      "grid": grid, "training": training, "seeds": seeds, "campaign": campaign.name,
                      "choice_rule": choice_text(ctrl), "runs": len(campaign.runs), "failed_runs": failed_runs,
                      "wall_time_s": round(wall_time_s, 1)}
        write_text_atomic(write_to, guidance_yaml_text(existing or {}, ctrl, doc["chosen"], json_ready(provenance)))
    return doc


def json_ready(obj: Any) -> Any:
    """numpy scalars to Python, NaN to None (strict JSON and plain YAML)."""
    if isinstance(obj, Mapping):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj



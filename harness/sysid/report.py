"""Outputs of a roll identification: ``roll_model.yaml``, ``sysid.md``, ``sysid.png``, ``sysid.rrd``.

``roll_model.yaml`` has ``b0, a1, a0`` at top level (what
:func:`harness.scenario.load_aircraft_roll_model` reads), so ``harness sysid --write``
can copy it to ``aircraft/<aircraft>/roll_model.yaml`` as is.
"""

from __future__ import annotations

import datetime as _dt
import logging
import math
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from harness.sysid.experiment import ESTIMATION, VALIDATION, SysidResult, Trace

log = logging.getLogger(__name__)

ROLL_MODEL_FILE = "roll_model.yaml"
MARKDOWN_FILE = "sysid.md"
PLOT_FILE = "sysid.png"
RRD_FILE = "sysid.rrd"

ARX_METHODS = {
    "iv": "least squares refined with simplified refined instrumental variables (unbiased under "
          "measurement noise)",
    "ls": "plain least squares (biased by measurement noise)",
}

METHOD_NOTES = (
    "2-1-1 bank-reference manoeuvres (+A for 2 units, -A for 1, +A for 1) flown one per flight "
    "from wings-level trim, at every amplitude, both directions and several unit durations; one "
    "manoeuvre per (amplitude, direction) is held out for validation. The bank offset before the "
    "manoeuvre is removed and every simulation starts at rest.",
    "ARX orders A(q^-1) y = q^-nk B(q^-1) u (B starts at q^-1, so nk is the extra delay in samples; "
    "MATLAB's nk is this nk + 1) are fitted on the estimation manoeuvres at the ARX sample time "
    "(output sampled, input averaged over each hold interval) by {arx_method}, and scored by "
    "free-run simulation fit 100 (1 - |y - y_sim| / |y - mean(y)|) on the held-out manoeuvres.",
    "Order choice: the fewest parameters (na + nb, then smaller na) among the stable orders whose "
    "validation fit is within the tolerance of the best.",
    "Continuous model b0 / (s^2 + a1 s + a0): output-error least squares on the exact ZOH "
    "discretisation at the data's own sample rate, started from the best 2nd-order ARX converted by "
    "the log of its poles (DC gain kept). It is fitted directly, not converted, because the ARX "
    "with nb > 1 implies a zero that the NMPC model does not have.",
)


# --------------------------------------------------------------------------- YAML
def _utc_now_iso() -> str:
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def roll_model_document(result: SysidResult, identified_utc: str | None = None) -> dict[str, Any]:
    """The ``roll_model.yaml`` content (plain Python, YAML safe).

    Top level: ``b0, a1, a0`` (1/s^2, 1/s, 1/s^2), ``sample_time_s`` (ARX), ``fit_percent``
    (continuous model, held-out manoeuvres), ``omega_n_rps``, ``zeta``, ``dc_gain``,
    ``delay_s``, ``check_fit_percent`` (large-amplitude check); then ``arx`` (chosen order and
    coefficients), ``orders_tried`` (the table), ``experiment`` (settings and manoeuvres),
    ``warnings``, ``identified_utc``.
    Unstable orders have ``fit_est``/``fit_val`` ``null``.
    """
    rm = result.roll_model
    chosen = result.chosen
    rows = []
    for r in result.table:
        d = r.to_dict()
        d["fit_est"], d["fit_val"] = _finite_or_none(r.fit_est), _finite_or_none(r.fit_val)
        rows.append(d)
    return {
        "b0": float(rm.b0),
        "a1": float(rm.a1),
        "a0": float(rm.a0),
        "sample_time_s": float(result.arx_sample_time_s),
        "fit_percent": _finite_or_none(rm.fit_val_percent),
        "fit_est_percent": _finite_or_none(rm.fit_est_percent),
        "omega_n_rps": float(rm.omega_n_rps),
        "zeta": float(rm.zeta),
        "dc_gain": float(rm.dc_gain),
        "delay_s": float(rm.delay_s),
        "check_fit_percent": _finite_or_none(result.check_fit_percent),
        "method": rm.method,
        "arx": {**chosen.model.to_dict(), "fit_est": _finite_or_none(chosen.fit_est),
                "fit_val": _finite_or_none(chosen.fit_val)},
        "orders_tried": rows,
        "experiment": {
            **result.settings.to_dict(),
            "manoeuvres": [
                {"name": e.manoeuvre.name, "role": e.role,
                 "amplitude_deg": math.degrees(e.manoeuvre.signal.amplitude_rad),
                 "unit_s": e.manoeuvre.signal.unit_s, "start_s": e.manoeuvre.signal.start_s,
                 "duration_s": e.manoeuvre.duration_s, "sample_time_s": e.sample_time_s,
                 "bank_offset_rad": e.bank_offset_rad}
                for e in result.experiments
            ],
        },
        "warnings": list(result.warnings),
        "poor_fit": bool(result.poor_fit),
        "identified_utc": identified_utc or _utc_now_iso(),
    }


def write_roll_model_yaml(result: SysidResult, path: Path | str, identified_utc: str | None = None) -> Path:
    """Write :func:`roll_model_document` to ``path`` (YAML, keys in document order)."""
    path = Path(path)
    doc = roll_model_document(result, identified_utc)
    header = "# closed-loop roll model mu_r -> mu: b0 / (s^2 + a1 s + a0), written by harness sysid\n"
    path.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    return path


# --------------------------------------------------------------------------- Markdown
def _fmt_fit(value: float) -> str:
    return f"{value:.2f}" if math.isfinite(value) else "unstable"


def markdown_report(result: SysidResult, identified_utc: str | None = None) -> str:
    """``sysid.md``: chosen model, warnings, per-manoeuvre fits, order table, method notes."""
    rm, ch, st = result.roll_model, result.chosen, result.settings
    n_est = sum(e.role == ESTIMATION for e in result.experiments)
    n_val = sum(e.role == VALIDATION for e in result.experiments)
    lines = [
        f"# Roll identification: {st.aircraft} at {st.airspeed_mps:g} m/s",
        "",
        f"Identified {identified_utc or _utc_now_iso()}; {n_est} estimation and {n_val} held-out "
        f"2-1-1 manoeuvres (amplitudes {', '.join(f'{a:g}' for a in st.amplitudes_deg)} deg, "
        f"units {', '.join(f'{u:g}' for u in st.unit_durations_s)} s, both directions); "
        f"estimation took {result.identify_wall_s:.2f} s.",
        "",
        "## Model for the NMPC",
        "",
        "`G(s) = b0 / (s^2 + a1 s + a0)`",
        "",
        "| b0 (1/s^2) | a1 (1/s) | a0 (1/s^2) | omega_n (rad/s) | zeta | DC gain | fit est (%) | fit val (%) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
        f"| {rm.b0:.4g} | {rm.a1:.4g} | {rm.a0:.4g} | {rm.omega_n_rps:.4g} | {rm.zeta:.4g} | "
        f"{rm.dc_gain:.4g} | {_fmt_fit(rm.fit_est_percent)} | {_fmt_fit(rm.fit_val_percent)} |",
        "",
    ]
    if rm.delay_s > 0.0:
        lines += [f"Dead time found: {rm.delay_s:.3f} s (not part of the NMPC model).", ""]
    if st.check_amplitudes_deg:
        lines += [f"Large-amplitude check ({', '.join(f'{a:g}' for a in st.check_amplitudes_deg)} deg 2-1-1, "
                  f"units {', '.join(f'{u:g}' for u in st.check_unit_durations_s)} s, not used for the fit): "
                  f"the model fits them at {_fmt_fit(result.check_fit_percent)} %.", ""]
    lines += [
        f"Chosen ARX order: na={ch.na}, nb={ch.nb}, nk={ch.nk} ({ch.n_params} parameters, validation "
        f"fit {_fmt_fit(ch.fit_val)} %, tolerance {st.order_tolerance_percent:g} points, "
        f"sample time {result.arx_sample_time_s:g} s).",
        "",
        "## Warnings",
        "",
    ]
    lines += [f"- {w}" for w in result.warnings] or ["none"]
    lines += [
        "",
        "## Held-out manoeuvres",
        "",
        "| manoeuvre | fit continuous (%) | fit ARX (%) |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {t.name} | {_fmt_fit(t.fit_model_percent)} | {_fmt_fit(t.fit_arx_percent)} |"
              for t in result.validation_traces]
    best_val = max((r.fit_val for r in result.table if r.stable), default=-math.inf)
    lines += [
        "",
        "## ARX orders",
        "",
        "| na | nb | nk | parameters | fit est (%) | fit val (%) | |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in sorted(result.table, key=lambda r: (r.n_params, r.na, r.nk)):
        mark = "chosen" if r is ch else ("best" if r.stable and r.fit_val == best_val else "")
        lines.append(f"| {r.na} | {r.nb} | {r.nk} | {r.n_params} | {_fmt_fit(r.fit_est)} | "
                     f"{_fmt_fit(r.fit_val)} | {mark} |")
    method = ARX_METHODS.get(st.arx_method, st.arx_method)
    lines += ["", "## Method", ""] + [f"- {n.format(arx_method=method)}" for n in METHOD_NOTES] + [""]
    return "\n".join(lines)


# --------------------------------------------------------------------------- plot
def write_plot(result: SysidResult, path: Path | str) -> Path:
    """``sysid.png``: measured vs simulated bank (deg) for every held-out manoeuvre."""
    from harness.plots import new_figure, save_figure

    traces = result.validation_traces
    n = max(1, len(traces))
    ncols = 2 if n > 1 else 1
    nrows = math.ceil(n / ncols)
    fig = new_figure(6.0 * ncols, 2.6 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax, tr in zip(axes.flat, traces):
        ax.plot(tr.t_s, np.degrees(tr.bank_ref_rad), color="0.6", ls="--", lw=1.0, label="reference")
        ax.plot(tr.t_s, np.degrees(tr.bank_rad), color="k", lw=0.8, label="measured")
        ax.plot(tr.t_s, np.degrees(tr.bank_model_rad), color="tab:red", lw=1.4,
                label=f"b0/(s²+a1 s+a0) {_fmt_fit(tr.fit_model_percent)} %")
        ax.plot(tr.t_arx_s, np.degrees(tr.bank_arx_rad), color="tab:blue", ls=":", lw=1.4,
                label=f"ARX {_fmt_fit(tr.fit_arx_percent)} %")
        ax.set_title(tr.name, fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("bank (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    for ax in list(axes.flat)[len(traces):]:
        ax.set_visible(False)
    rm = result.roll_model
    fig.suptitle(f"held-out 2-1-1 manoeuvres: b0={rm.b0:.3g}, a1={rm.a1:.3g}, a0={rm.a0:.3g}, "
                 f"fit {_fmt_fit(rm.fit_val_percent)} %", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


# --------------------------------------------------------------------------- rerun
_SERIES = (
    # (entity leaf, legend, RGB)
    ("bank_ref_rad", "reference", (150, 150, 150)),
    ("bank_rad", "measured", (20, 20, 20)),
    ("bank_model_rad", "continuous model", (214, 39, 40)),
    ("bank_arx_rad", "ARX", (31, 119, 180)),
)


def trace_entity(trace: Trace) -> str:
    """Entity path prefix of a trace: ``sysid/<role>/<manoeuvre>``."""
    return f"sysid/{trace.role}/{trace.name}"


def write_rrd(result: SysidResult, path: Path | str) -> Path:
    """``sysid.rrd``: reference, measured, continuous-model and ARX bank (rad) per manoeuvre.

    One ``RecordingStream`` saved to file (never a viewer), series batched with
    ``send_columns`` on timeline ``sim_time`` (each manoeuvre's own time from 0);
    entities ``sysid/<estimation|validation>/<manoeuvre>/<bank_ref_rad|bank_rad|
    bank_model_rad|bank_arx_rad>``. Default blueprint: a grid of time-series views of
    the held-out manoeuvres, and one of the estimation ones.
    """
    import rerun as rr
    import rerun.blueprint as rrb

    path = Path(path)
    rec = rr.RecordingStream("harness_sysid", recording_id=str(uuid.uuid4()))
    views = {
        role: [rrb.TimeSeriesView(origin=trace_entity(t), name=t.name) for t in result.traces if t.role == role]
        for role in (VALIDATION, ESTIMATION)
    }
    blueprint = rrb.Blueprint(rrb.Tabs(
        *(rrb.Grid(*v, name=role) for role, v in views.items() if v)
    ), collapse_panels=True)
    rec.save(path, default_blueprint=blueprint)
    for tr in result.traces:
        base = trace_entity(tr)
        values = {"bank_ref_rad": (tr.t_s, tr.bank_ref_rad), "bank_rad": (tr.t_s, tr.bank_rad),
                  "bank_model_rad": (tr.t_s, tr.bank_model_rad), "bank_arx_rad": (tr.t_arx_s, tr.bank_arx_rad)}
        for leaf, name, rgb in _SERIES:
            t_s, v = values[leaf]
            rec.log(f"{base}/{leaf}", rr.SeriesLines(names=name, colors=[rgb]), static=True)
            rec.send_columns(
                f"{base}/{leaf}",
                indexes=[rr.TimeColumn("sim_time", duration=np.asarray(t_s, dtype=float))],
                columns=rr.Scalars.columns(scalars=np.asarray(v, dtype=float)),
            )
    rec.flush()
    rec.disconnect()
    return path


# --------------------------------------------------------------------------- all
def write_report(result: SysidResult, out_dir: Path | str, rrd: bool = True) -> dict[str, Path]:
    """Write ``roll_model.yaml``, ``sysid.md``, ``sysid.png`` and (``rrd``) ``sysid.rrd``.

    Creates ``out_dir`` if needed; returns file kind -> path.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stamp = _utc_now_iso()
    paths = {
        "roll_model": write_roll_model_yaml(result, out / ROLL_MODEL_FILE, stamp),
        "markdown": out / MARKDOWN_FILE,
        "plot": write_plot(result, out / PLOT_FILE),
    }
    paths["markdown"].write_text(markdown_report(result, stamp))
    if rrd:
        paths["rrd"] = write_rrd(result, out / RRD_FILE)
    log.info("sysid report written to %s", out)
    return paths

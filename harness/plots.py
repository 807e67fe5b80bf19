"""Static figures of a run (``summary.png``) and of a comparison (``compare.png``).

``summary.png``, written once per run, is drawn with :mod:`harness.chart` straight onto
the Agg renderer (fixed layout, a fraction of a ``Figure``'s cost); the comparison and
campaign figures use :class:`matplotlib.figure.Figure` with the Agg canvas. Neither uses
pyplot, changes the global backend or needs a display; PNGs are encoded by
:mod:`harness.png`. Maps are top-down with east on the
x axis and north on the y axis, equal aspect, so the picture is the path as seen from above
with north up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from harness.chart import Chart, LegendEntry, data_limits
from harness.estimation.knowledge import run_knowledge
from harness.mission.geometry import Arc, Line, Segment
from harness.png import write_png
from harness.runlog import RunResult

#: Colours per controller (others cycle through the tab10 palette).
CONTROLLER_COLORS: dict[str, str] = {
    "nmpc": "#1f77b4", "l1": "#ff7f0e", "npfg": "#2ca02c", "scripted": "#7f7f7f",
}
_CYCLE = ("#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf")
PATH_COLOR = "#444444"
DPI = 110
TITLE_Y = 1.01
"""Axes titles at a fixed height (axes fraction): matplotlib's automatic title placement
measures every tick label's box first, ~10 % of a figure's drawing time."""
#: Size of ``summary.png``, inches (at :data:`DPI`: 1430 x 880 pixels).
SUMMARY_SIZE_IN = (13.0, 8.0)
ALT_COLOR = "tab:purple"  # not a controller colour (NPFG is green)
_GRID = {"left": 0.06, "right": 0.94, "bottom": 0.07, "top": 0.92, "wspace": 0.22, "hspace": 0.28}


def controller_color(name: str, index: int = 0) -> str:
    """Hex colour of a controller: fixed for known names, cycling otherwise."""
    return CONTROLLER_COLORS.get(name, _CYCLE[index % len(_CYCLE)])


def sample_segment(seg: Segment, max_step_rad: float = math.radians(3.0)) -> np.ndarray:
    """Points along one segment, shape (K, 2) as ``[north_m, east_m]``.

    Lines give their two end points; arcs are sampled every ``max_step_rad`` or finer
    (a loiter, ``sweep_rad = inf``, is sampled as one full circle, closed).
    """
    if isinstance(seg, Line):
        return np.array([seg.start_ne, seg.end_ne], dtype=float)
    if isinstance(seg, Arc):
        sweep = 2.0 * math.pi if math.isinf(seg.sweep_rad) else seg.sweep_rad
        k = max(2, int(math.ceil(sweep / max_step_rad)) + 1)
        b = seg.start_rad + seg.direction * np.linspace(0.0, sweep, k)
        return np.column_stack([seg.center_ne[0] + seg.radius_m * np.cos(b),
                                seg.center_ne[1] + seg.radius_m * np.sin(b)])
    raise TypeError(f"unknown segment type {type(seg).__name__}")


def sample_path(path: Sequence[Segment]) -> list[np.ndarray]:
    """:func:`sample_segment` of every segment of a mission path."""
    return [sample_segment(s) for s in path]


def mean_wind_ne(result: RunResult) -> tuple[float, float]:
    """Mean horizontal wind at the aircraft over the run, ``(n, e)`` m/s (blowing toward)."""
    n = np.asarray(result.columns["wind_n_mps"], dtype=float)
    e = np.asarray(result.columns["wind_e_mps"], dtype=float)
    ok = np.isfinite(n) & np.isfinite(e)
    return (float(np.mean(n[ok])), float(np.mean(e[ok]))) if ok.any() else (0.0, 0.0)


# --------------------------------------------------------------------------- panels
def _draw_map(ax: Axes, runs: Mapping[str, RunResult]) -> None:
    """Top-down map: path (from the first run), tracks, start markers, mean wind arrow."""
    first = next(iter(runs.values()))
    for i, pts in enumerate(sample_path(first.path)):
        ax.plot(pts[:, 1], pts[:, 0], color=PATH_COLOR, lw=1.2, ls="--",
                label="path" if i == 0 else None)
    for i, (name, r) in enumerate(runs.items()):
        col = controller_color(name, i)
        n, e = r.columns["north_m"], r.columns["east_m"]
        ax.plot(e, n, color=col, lw=1.3, label=f"{name} track")
        if len(n):
            ax.plot(e[0], n[0], marker="o", color=col, ms=6, mec="k", ls="none")
    ax.set_aspect("equal", adjustable="datalim")
    wn, we = mean_wind_ne(first)
    speed = math.hypot(wn, we)
    if speed > 0.05:
        ax.annotate("", xy=(0.12 + 0.08 * we / speed, 0.88 + 0.08 * wn / speed), xytext=(0.12, 0.88),
                    xycoords="axes fraction", arrowprops={"arrowstyle": "-|>", "color": "tab:red", "lw": 2})
        ax.text(0.12, 0.81, f"wind {speed:.1f} m/s", transform=ax.transAxes, ha="center",
                color="tab:red", fontsize=8)
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title("top-down map (north up), o = start", y=TITLE_Y)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=7)


def _draw_series(ax: Axes, runs: Mapping[str, RunResult], column: str, *, scale: float = 1.0,
                 ylabel: str, label_suffix: str = "", ls: str = "-") -> None:
    for i, (name, r) in enumerate(runs.items()):
        ax.plot(r.columns["t_s"], np.asarray(r.columns[column]) * scale, color=controller_color(name, i),
                lw=1.0, ls=ls, label=f"{name}{label_suffix}")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def _draw_bank_limits(ax: Axes, bank_limit_rad: float) -> None:
    lim = math.degrees(bank_limit_rad)
    for s in (1.0, -1.0):
        ax.axhline(s * lim, color="k", lw=0.8, ls=":", label="bank limit" if s > 0 else None)


def _save(fig: Figure, path: str | Path) -> Path:
    """Draw ``fig`` on the Agg canvas at :data:`DPI` and write it as PNG
    (:func:`harness.png.write_png`)."""
    path = Path(path)
    fig.set_dpi(DPI)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return write_png(np.asarray(canvas.buffer_rgba()), path, dpi=DPI)


# --------------------------------------------------------------------------- figures
def plot_summary(result: RunResult, metrics: Mapping[str, Any], path: str | Path) -> Path:
    """Write ``summary.png`` (:func:`summary_chart`). Returns the path written."""
    return summary_chart(result, metrics).save(path)


def summary_chart(result: RunResult, metrics: Mapping[str, Any]) -> Chart:
    """The ``summary.png`` figure: map, cross-track, bank and bank reference (with limits),
    airspeed and altitude against time; :meth:`Chart.save` writes it.

    Drawn with :mod:`harness.chart` (straight onto the Agg renderer, fixed layout): the
    same figure through matplotlib's ``Figure`` took ~0.2 s, more than a short flight."""
    c = result.columns
    name = result.controller
    col = controller_color(name)
    deg = math.degrees(1.0)
    chart = Chart(*SUMMARY_SIZE_IN, DPI)
    cells = chart.grid(3, 2, width_ratios=(1.1, 1.0), **{**_GRID, "right": 0.925})  # room for altitude [m]
    left, bottom, width, _ = cells[2][0]
    map_rect = (left, bottom, width, cells[0][0][1] + cells[0][0][3] - bottom)

    # map: path, horizons, track, start, wind
    path_pts = sample_path(result.path)
    n, e = np.asarray(c["north_m"], dtype=float), np.asarray(c["east_m"], dtype=float)
    step = max(1, len(result.horizons_ne) // 40)
    horizons = list(result.horizons_ne[::step]) if len(result.horizons_ne) else []
    norths = [n, *(p[:, 0] for p in path_pts), *(h[:, 0] for h in horizons)]
    easts = [e, *(p[:, 1] for p in path_pts), *(h[:, 1] for h in horizons)]
    m = chart.panel(*map_rect, data_limits(*easts), data_limits(*norths), equal=True)
    m.frame(xlabel="east [m]", ylabel="north [m]")
    for pts in path_pts:
        m.line(pts[:, 1], pts[:, 0], PATH_COLOR, lw=1.2, ls="--")
    if horizons:
        m.lines([(h[:, 1], h[:, 0]) for h in horizons], col, lw=0.6, alpha=0.35)
    m.line(e, n, col, lw=1.3)
    if len(n):
        m.marker(e[0], n[0], col, 6.0)
    wn, we = mean_wind_ne(result)
    speed = math.hypot(wn, we)
    if speed > 0.05:
        arrow_px = 0.08 * m.w  # true direction on the map (the panel is not square)
        m.arrow((0.12, 0.88), (0.12 + arrow_px * we / speed / m.w, 0.88 + arrow_px * wn / speed / m.h), "tab:red")
        chart.text(*m.frac(0.12, 0.81), f"wind {speed:.1f} m/s", size=8, color="tab:red", ha="center")
    m.box()
    m.title("top-down map (north up), o = start")
    m.legend([LegendEntry("path", PATH_COLOR, "--", 1.2), LegendEntry(f"{name} track", col, "-", 1.3)]
             + ([LegendEntry(f"{name} horizons (every {step}th)" if step > 1 else f"{name} horizons", col, "-", 0.6)]
                if horizons else []), loc="lower right")

    # time series, sharing the time axis
    t = np.asarray(c["t_s"], dtype=float)
    tlim = data_limits(t)
    x = chart.panel(*cells[0][1], tlim, data_limits(c["xtrack_m"]))
    x.frame(x_labels=False, ylabel="cross-track [m]")
    x.line(t, c["xtrack_m"], col)
    x.vline(result.settle_s, lw=0.6, ls=":")
    x.box()
    x.title(f"xtrack rms {metrics['xtrack_rms_m']:.2f} m, settled rms "
            f"{metrics['xtrack_rms_settled_m']:.2f} m (settle_s: dotted)", size=9)

    lim = math.degrees(result.bank_limit_rad)
    bank, bank_ref = np.asarray(c["bank_rad"]) * deg, np.asarray(c["bank_ref_rad"]) * deg
    b = chart.panel(*cells[1][1], tlim, data_limits(bank, bank_ref, np.array([lim, -lim])))
    b.frame(x_labels=False, ylabel="bank [deg]")
    b.line(t, bank, col)
    b.line(t, bank_ref, col, ls="--")
    for sgn in (1.0, -1.0):
        b.hline(sgn * lim, lw=0.8, ls=":")
    b.box()
    b.legend([LegendEntry(f"{name} bank", col), LegendEntry(f"{name} bank_ref", col, "--"),
              LegendEntry("bank limit", "k", ":", 0.8)])

    # the airspeed TECS was asked to track: the setpoint, or a guidance law's reference (NPFG)
    ref = np.asarray(c["airspeed_ref_mps"], dtype=float) if "airspeed_ref_mps" in c else None
    sp = result.setpoints.get("airspeed_mps")
    extra = ref[np.isfinite(ref)] if ref is not None else np.array([] if sp is None else [sp])
    v = chart.panel(*cells[2][1], tlim, data_limits(c["airspeed_mps"], extra))
    h = chart.panel(*cells[2][1], tlim, data_limits(c["alt_m"]))
    v.frame(xlabel="t [s]", ylabel="airspeed [m/s]")
    h.frame(y_side="right", grid=False, ticks_x=False, ylabel="altitude [m]", label_color=ALT_COLOR)
    v.line(t, c["airspeed_mps"], col)
    if ref is not None:
        v.line(t, ref, "k", lw=0.6, ls=":")
    elif sp is not None:
        v.hline(float(sp), lw=0.6, ls=":")
    h.line(t, c["alt_m"], ALT_COLOR)
    v.box()
    status = "completed" if result.completed else f"FAILED: {result.failure}"
    chart.text(chart.width / 2.0, chart.height * 0.98, f"{result.scenario_name} / {name} / {result.plant} "
               f"({status}); guidance knew: {run_knowledge(result)}", size=11, ha="center", va="top")
    return chart


def plot_comparison(runs: Mapping[str, RunResult], path: str | Path) -> Path:
    """Write ``compare.png``: every controller's track over the path, cross-track, bank
    reference and airspeed against time. ``runs`` maps controller name -> result."""
    if not runs:
        raise ValueError("plot_comparison needs at least one run")
    first = next(iter(runs.values()))
    fig = Figure(figsize=(13, 8))
    gs = fig.add_gridspec(3, 2, width_ratios=(1.1, 1.0), **_GRID)
    _draw_map(fig.add_subplot(gs[:, 0]), runs)
    ax_x = fig.add_subplot(gs[0, 1])
    _draw_series(ax_x, runs, "xtrack_m", ylabel="cross-track [m]")
    ax_x.legend(loc="upper right", fontsize=7)
    ax_b = fig.add_subplot(gs[1, 1], sharex=ax_x)
    _draw_series(ax_b, runs, "bank_ref_rad", scale=math.degrees(1.0), ylabel="bank_ref [deg]")
    _draw_bank_limits(ax_b, first.bank_limit_rad)
    ax_v = fig.add_subplot(gs[2, 1], sharex=ax_x)
    _draw_series(ax_v, runs, "airspeed_mps", ylabel="airspeed [m/s]")
    ax_v.set_xlabel("t [s]")
    knew = "; ".join(dict.fromkeys(run_knowledge(r) for r in runs.values()))
    fig.suptitle(f"{first.scenario_name}: " + " vs ".join(runs) + f" ({knew})", fontsize=11)
    return _save(fig, path)


def plot_map_panels(panels: Mapping[str, Mapping[str, RunResult]], path: str | Path, *,
                    title: str = "") -> Path:
    """Write one top-down map per panel side by side; ``panels`` maps a panel title to the
    runs drawn on it (name -> result, the path taken from the first run)."""
    if not panels:
        raise ValueError("plot_map_panels needs at least one panel")
    fig = Figure(figsize=(5.2 * len(panels), 5.4))
    for k, (name, runs) in enumerate(panels.items()):
        ax = fig.add_subplot(1, len(panels), k + 1)
        _draw_map(ax, runs)
        ax.set_title(name, fontsize=10)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.1, top=0.86, wspace=0.25)
    return _save(fig, path)


def plot_series_panels(panels: Mapping[str, Mapping[str, RunResult]], column: str, path: str | Path, *,
                       ylabel: str, scale: float = 1.0, title: str = "", bank_limits: bool = False) -> Path:
    """Write one time-series panel of ``column`` per entry of ``panels`` (stacked, shared
    time axis); each panel overlays its runs (name -> result)."""
    if not panels:
        raise ValueError("plot_series_panels needs at least one panel")
    fig = Figure(figsize=(12, 2.8 * len(panels) + 0.8))
    ax0 = None
    for k, (name, runs) in enumerate(panels.items()):
        ax = fig.add_subplot(len(panels), 1, k + 1, sharex=ax0)
        ax0 = ax0 or ax
        _draw_series(ax, runs, column, scale=scale, ylabel=ylabel)
        if bank_limits:
            _draw_bank_limits(ax, next(iter(runs.values())).bank_limit_rad)
        ax.set_title(name, fontsize=10)
        ax.legend(loc="upper right", fontsize=7)
    if ax0 is not None:
        fig.axes[-1].set_xlabel("t [s]")
    if title:
        fig.suptitle(title, fontsize=11)
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.08, top=0.9, hspace=0.45)
    return _save(fig, path)

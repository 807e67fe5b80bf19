"""Every static figure of the harness, drawn by matplotlib: ``summary.png`` of a run,
``compare.png`` of a comparison, the reproduction's figures, and the figure factory and
PNG writer the campaign and tuning figures use (:func:`new_figure`, :func:`save_figure`).

The run figures share their panels: :func:`draw_map` (top-down map of path, tracks,
start markers, NMPC horizons and the wind of each phase) and :func:`draw_series` (one column
against time per run), with :func:`draw_bank_limits`, :func:`draw_wind_arrows` and
:func:`draw_wind_events` (wind changes and gust starts as vertical lines).

matplotlib's fast paths, measured on ``benchmarks/bench_outputs.py``:

- a :class:`~matplotlib.figure.Figure` on the Agg canvas (no pyplot, no global backend,
  no display), laid out by fixed grid fractions (no layout engine) and titles at a fixed
  height (:data:`TITLE_Y`: automatic placement measures every tick label first);
- the axes of ``summary.png`` and ``compare.png`` built once per thread and cleared of
  their data for each figure (:class:`_RunAxes`): building the axes and their tick
  artists was about a third of a new figure's cost (143 ms new, 100 ms reused);
- axis labels placed from the tick labels' advance widths (:func:`_place_axis_labels`),
  at most :data:`NBINS` ticks per axis, no repeated time labels on stacked panels, and
  unhinted text (:data:`RC`);
- time series decimated to the first, lowest, highest and last sample of each pixel
  column (:func:`decimate`) once a column holds several: the same picture, fewer vertices;
- PNG through Pillow at zlib level :data:`PNG_COMPRESS_LEVEL` (on ``summary.png``, level 6
  is 5 % smaller and 40 % slower), from pixels that :func:`render` takes off the canvas, so
  the encoding can run in another thread.

Maps are top-down with east on the x axis and north on the y axis, equal aspect, so the
picture is the path as seen from above with north up. Angles in the CSV are radians and
are drawn in degrees.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from PIL import Image

from controllers.registry import SHIPPED_LAWS, laws
from harness.estimation.knowledge import run_knowledge
from harness.mission.geometry import Arc, Line, Segment
from harness.runlog import RunResult

#: Colours of the shipped controllers (a law's own :attr:`~controllers.registry.GuidanceLaw.color`;
#: laws without one cycle through the tab10 palette).
CONTROLLER_COLORS: dict[str, str] = {law.name: law.color for law in SHIPPED_LAWS if law.color}
_CYCLE = ("#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf")
PATH_COLOR = "#444444"
WIND_COLOR = "tab:red"
ALT_COLOR = "tab:purple"  # not a controller colour (NPFG is green)
DPI = 110
TITLE_Y = 1.01
"""Axes titles at a fixed height (axes fraction): matplotlib's automatic title placement
measures every tick label's box first, ~10 % of a figure's drawing time."""
#: Size of ``summary.png`` and ``compare.png``, inches (at :data:`DPI`: 1430 x 880 pixels).
SUMMARY_SIZE_IN = (13.0, 8.0)
#: Most ticks per axis (:class:`~matplotlib.ticker.MaxNLocator`).
NBINS = 5
#: zlib level of the PNGs (1: fastest).
PNG_COMPRESS_LEVEL = 1
#: Samples per pixel column above which a time series is drawn as its min/max envelope.
DECIMATE_PER_PX = 2
#: NMPC horizons drawn on a summary map at most (every k-th of the run).
MAX_HORIZONS = 40
PNG_SOFTWARE = "fw-nmpc-harness"
#: rcParams while drawing: matplotlib renders text glyph by glyph, and unhinted glyphs cost
#: ~40 % less than hinted ones (text is the largest part of a run figure's drawing).
#: Set for the drawing only, under :data:`_RC_LOCK` (drawing holds the GIL throughout, so
#: threads lose nothing by drawing in turn).
RC: dict[str, Any] = {"text.hinting": "no_hinting"}
_RC_LOCK = threading.Lock()
#: Advance widths of DejaVu Sans (em) of what tick labels hold (other characters: 0.6 em).
_ADVANCE_EM = {**dict.fromkeys("0123456789", 0.636), "\u2212": 0.838, "-": 0.361, ".": 0.318, "e": 0.615,
               "+": 0.838}
#: Height of a line of tick labels (ascender to descender of DejaVu Sans), em.
_LINE_HEIGHT_EM = 1.17
_GRID = {"left": 0.06, "right": 0.94, "bottom": 0.07, "top": 0.92, "wspace": 0.22, "hspace": 0.28}


def controller_color(name: str, index: int = 0) -> str:
    """Colour of a controller: its registered law's (:mod:`controllers.registry`), cycling otherwise."""
    law = laws().get(name)
    return law.color if law is not None and law.color else _CYCLE[index % len(_CYCLE)]


# --------------------------------------------------------------------------- data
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


def decimate(x: np.ndarray, y: np.ndarray, width_px: float) -> tuple[np.ndarray, np.ndarray]:
    """A time series reduced to what ``width_px`` pixel columns show.

    Parameters
    ----------
    x, y : array, shape (N,)
        Samples, ``x`` increasing (time, s); NaN in ``y`` is kept as a gap.
    width_px : float
        Width of the panel, pixels.

    Returns
    -------
    x, y : array
        Unchanged when there are at most :data:`DECIMATE_PER_PX` samples per pixel column;
        otherwise, per column, its first sample, its minimum and maximum (in time order)
        and its last, so every extreme and every step between columns is drawn as
        before, with at most four vertices per column. Columns holding a NaN are kept
        whole (the gap stays where it was).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    cols = max(1, int(width_px))
    if x.size <= DECIMATE_PER_PX * cols or x.size < 2 or not (np.isfinite(x[0]) and np.isfinite(x[-1])):
        return x, y
    span = x[-1] - x[0]
    if not span > 0.0:
        return x, y
    col = np.minimum(((x - x[0]) * (cols / span)).astype(np.int64), cols - 1)
    starts = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])
    ends = np.r_[starts[1:], x.size]
    keep = np.zeros(x.size, dtype=bool)
    keep[starts] = True
    keep[ends - 1] = True
    gap = ~np.isfinite(y)
    yy = np.where(gap, 0.0, y)
    for extreme in (np.minimum, np.maximum):
        keep[_first_extreme(yy, starts, ends, extreme)] = True
    if gap.any():
        keep |= np.isin(col, np.unique(col[gap]))
    return x[keep], y[keep]


def _first_extreme(y: np.ndarray, starts: np.ndarray, ends: np.ndarray, extreme: np.ufunc) -> np.ndarray:
    """Index of the first minimum (``np.minimum``) or maximum (``np.maximum``) of every run
    ``y[starts[i]:ends[i]]`` (runs contiguous and covering ``y``)."""
    per_sample = np.repeat(extreme.reduceat(y, starts), ends - starts)
    hit = np.flatnonzero(y == per_sample)
    first = np.searchsorted(hit, starts)  # the first sample of each run equal to its extreme
    return hit[first]


# --------------------------------------------------------------------------- figures and PNG
def new_figure(width_in: float, height_in: float) -> Figure:
    """A :class:`~matplotlib.figure.Figure` of ``width_in`` x ``height_in`` inches at
    :data:`DPI` on its own Agg canvas (no pyplot state, no layout engine)."""
    fig = Figure(figsize=(width_in, height_in), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def render(fig: Figure) -> np.ndarray:
    """Draw ``fig`` (with :data:`RC`) and return its pixels, shape (H, W, 3) uint8, rows
    from the top (a copy: the figure may be drawn again or dropped while the pixels are
    encoded)."""
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    with _RC_LOCK, matplotlib.rc_context(RC):  # rcParams are global: one thread draws at a time
        canvas.draw()
    return np.array(np.asarray(canvas.buffer_rgba())[:, :, :3])


def write_pixels(pixels: np.ndarray, path: str | Path, *, dpi: float = DPI) -> Path:
    """Write pixels (H, W, 3) uint8 as PNG (Pillow, zlib level :data:`PNG_COMPRESS_LEVEL`,
    the resolution in ``pHYs``, ``Software`` in a text chunk). Pillow's encoder gives up
    the GIL, so this may run in a worker thread beside other work. Not atomic (see
    :func:`harness.atomic.atomic_path`)."""
    from PIL.PngImagePlugin import PngInfo

    path = Path(path)
    info = PngInfo()
    info.add_text("Software", PNG_SOFTWARE)
    Image.fromarray(pixels, "RGB").save(path, format="PNG", compress_level=PNG_COMPRESS_LEVEL, dpi=(dpi, dpi),
                                        pnginfo=info)
    return path


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Draw ``fig`` (:func:`render`) and write it as PNG (:func:`write_pixels`). Returns the path."""
    return write_pixels(render(fig), path, dpi=fig.dpi)


def _locate(*axes: Axes) -> None:
    for ax in axes:
        ax.xaxis.set_major_locator(MaxNLocator(nbins=NBINS))
        ax.yaxis.set_major_locator(MaxNLocator(nbins=NBINS))


def _width_px(ax: Axes) -> float:
    fig = ax.get_figure()
    return ax.get_position().width * fig.get_figwidth() * fig.dpi


def _tick_labels_width_pt(axis: Axis) -> float:
    """Width of the widest major tick label ``axis`` will draw at its view limits, points
    (from DejaVu Sans's advance widths, :data:`_ADVANCE_EM`)."""
    lo, hi = sorted(axis.get_view_interval())
    locs = [v for v in axis.get_major_locator().tick_values(lo, hi) if lo <= v <= hi]
    size = axis.get_ticklabels()[0].get_size() if axis.get_ticklabels() else 10.0
    labels = axis.get_major_formatter().format_ticks(locs)
    return max((sum(_ADVANCE_EM.get(ch, 0.6) for ch in s) * size for s in labels), default=0.0)


def _place_axis_labels(ax: Axes) -> None:
    """Put the axis labels beside the tick labels as matplotlib would (tick length, pad,
    the widest tick label, ``axes.labelpad``), but from the tick labels' advance widths:
    matplotlib's own placement lays out every tick label again at draw time (~15 % of a
    run figure). Call after the data and the limits are final."""
    fig = ax.get_figure()
    ax.apply_aspect()
    w_pt = ax.get_position().width * fig.get_figwidth() * 72.0
    h_pt = ax.get_position().height * fig.get_figheight() * 72.0
    y = ax.yaxis
    if y.get_visible():
        off = (matplotlib.rcParams["ytick.major.size"] + matplotlib.rcParams["ytick.major.pad"]
               + _tick_labels_width_pt(y) + y.labelpad)
        y.set_label_coords(1.0 + off / w_pt if y.get_label_position() == "right" else -off / w_pt, 0.5)
    x = ax.xaxis
    if x.get_visible():
        size = x.get_ticklabels()[0].get_size() if x.get_ticklabels() else 10.0
        off = (matplotlib.rcParams["xtick.major.size"] + matplotlib.rcParams["xtick.major.pad"]
               + _LINE_HEIGHT_EM * size + x.labelpad)
        x.set_label_coords(0.5, -off / h_pt)


# --------------------------------------------------------------------------- panels
#: Compass points of :func:`wind_text`.
_COMPASS = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")
#: Most wind phases drawn as arrows on a map; a longer schedule shows its first and last.
MAX_WIND_ARROWS = 4


def wind_text(north_mps: float, east_mps: float) -> str:
    """``from N 4.0 m/s``: where a horizontal wind (``north``, ``east``: the direction it
    blows toward, m/s) comes FROM (compass point, meteorological) and its speed."""
    speed = math.hypot(north_mps, east_mps)
    if speed <= 0.05:
        return "calm"
    from_deg = math.degrees(math.atan2(-east_mps, -north_mps)) % 360.0
    return f"from {_COMPASS[int((from_deg + 22.5) // 45.0) % 8]} ({from_deg:.0f} deg) {speed:.1f} m/s"


def wind_phases(result: RunResult) -> list[tuple[float, float, float]]:
    """The steady wind's phases of a run, ``(t_start_s, north, east)`` (m/s, blowing toward):
    the scenario's start and scheduled changes (``result.extras["wind_phases"]``), else one
    phase of the mean wind at the aircraft (a result built without them)."""
    phases = result.extras.get("wind_phases")
    if phases:
        return [(float(t), float(n), float(e)) for t, n, e in phases]
    n, e = mean_wind_ne(result)
    return [(0.0, n, e)]


def draw_wind_arrow(ax: Axes, wind_ne: tuple[float, float], *, slot: int = 0, label: str = "") -> None:
    """An arrow pointing where the wind blows (``wind_ne``: north, east, m/s), upper left of a
    map, ``slot`` places down, labelled ``label`` + :func:`wind_text`; calm (below 0.05 m/s)
    is written without an arrow."""
    wn, we = wind_ne
    speed = math.hypot(wn, we)
    y = 0.9 - 0.13 * slot
    if speed > 0.05:
        ax.annotate("", xy=(0.08 + 0.05 * we / speed, y + 0.05 * wn / speed), xytext=(0.08, y),
                    xycoords="axes fraction", arrowprops={"arrowstyle": "-|>", "color": WIND_COLOR, "lw": 2})
    ax.text(0.15, y, f"{label}wind {wind_text(wn, we)}", transform=ax.transAxes, ha="left", va="center",
            color=WIND_COLOR, fontsize=7)


def draw_wind_arrows(ax: Axes, phases: Sequence[tuple[float, float, float]]) -> None:
    """The wind of each phase (:func:`wind_phases`) as a labelled arrow blowing toward where
    it goes; a steady wind is one arrow, a schedule one per phase (``t >= 40 s: ...``), at
    most :data:`MAX_WIND_ARROWS` (else the initial and the final wind)."""
    if len(phases) == 1:
        draw_wind_arrow(ax, phases[0][1:])
        return
    shown = list(phases) if len(phases) <= MAX_WIND_ARROWS else [phases[0], phases[-1]]
    for slot, (t, n, e) in enumerate(shown):
        tag = "final " if len(shown) < len(phases) and slot == len(shown) - 1 else ""
        draw_wind_arrow(ax, (n, e), slot=slot, label=f"t >= {t:g} s: {tag}")


def wind_event_times(runs: Mapping[str, RunResult]) -> list[float]:
    """Times of the wind changes and gust starts of the runs (``extras["wind_events_s"]``), s."""
    return sorted({float(t) for r in runs.values() for t in r.extras.get("wind_events_s", ())})


def draw_wind_events(axes: Sequence[Axes], times: Sequence[float]) -> None:
    """Vertical lines at the wind changes and gust starts on the time panels (labelled
    ``wind change`` on the first panel's legend)."""
    for k, ax in enumerate(axes):
        for i, t in enumerate(times):
            ax.axvline(t, color=WIND_COLOR, lw=0.8, ls="-.", alpha=0.7,
                       label="wind change" if k == 0 and i == 0 else None)


def draw_map(ax: Axes, runs: Mapping[str, RunResult], *, horizons: bool = False,
             title: str = "top-down map (north up), o = start") -> None:
    """Top-down map (east right, north up, equal aspect; the caller adds the grid): the path of the first run
    (dashed), every run's track and start marker, the wind of the first run (an arrow per
    phase, :func:`draw_wind_arrows`) and,
    with ``horizons``, every k-th NMPC predicted horizon (at most :data:`MAX_HORIZONS`)."""
    first = next(iter(runs.values()))
    for i, pts in enumerate(sample_path(first.path)):
        ax.plot(pts[:, 1], pts[:, 0], color=PATH_COLOR, lw=1.2, ls="--", label="path" if i == 0 else None)
    for i, (name, r) in enumerate(runs.items()):
        col = controller_color(name, i)
        hs = r.horizons_ne if horizons else []
        if len(hs):
            step = max(1, len(hs) // MAX_HORIZONS)
            strips = list(hs[::step])
            xy = np.full((sum(len(h) + 1 for h in strips), 2), np.nan)  # NaN rows split the strips
            k = 0
            for h in strips:
                xy[k:k + len(h)] = np.asarray(h, dtype=float)[:, ::-1]
                k += len(h) + 1
            ax.plot(xy[:, 0], xy[:, 1], color=col, lw=0.6, alpha=0.35,
                    label=f"{name} horizons (every {step}th)" if step > 1 else f"{name} horizons")
        n, e = r.columns["north_m"], r.columns["east_m"]
        ax.plot(e, n, color=col, lw=1.3, label=f"{name} track")
        if len(n):
            ax.plot(e[0], n[0], marker="o", color=col, ms=6, mec="k", ls="none")
    ax.set_aspect("equal", adjustable="datalim")
    draw_wind_arrows(ax, wind_phases(first))
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(title, y=TITLE_Y)
    ax.legend(loc="lower right", fontsize=7)


def draw_series(ax: Axes, runs: Mapping[str, RunResult], column: str, *, scale: float = 1.0, ylabel: str,
                label_suffix: str = "", ls: str = "-", color: str | None = None) -> None:
    """``column`` (times ``scale``) against ``t_s`` for every run (decimated to the panel's
    pixel columns, :func:`decimate`), in the controllers' colours unless ``color`` (the
    y label too)."""
    width = _width_px(ax)
    for i, (name, r) in enumerate(runs.items()):
        t, y = decimate(r.columns["t_s"], np.asarray(r.columns[column], dtype=float) * scale, width)
        ax.plot(t, y, color=color or controller_color(name, i), lw=1.0, ls=ls, label=f"{name}{label_suffix}")
    ax.set_ylabel(ylabel, color=color or "k")


def draw_bank_limits(ax: Axes, bank_limit_rad: float) -> None:
    """Dotted lines at +-the bank limit (drawn in degrees)."""
    lim = math.degrees(bank_limit_rad)
    for s in (1.0, -1.0):
        ax.axhline(s * lim, color="k", lw=0.8, ls=":", label="bank limit" if s > 0 else None)


@dataclass
class _RunAxes:
    """The layout of ``summary.png`` and ``compare.png``: a map (left, full height) and
    three stacked time panels sharing their time axis (right); ``alt`` the altitude axis
    over the lowest panel (``summary.png`` only).

    Built once per thread (:func:`_run_axes`) and cleared of its data for every figure:
    the axes, their spines and their tick artists (most of a new figure's cost) are kept,
    everything drawn from a run is removed, so a figure's pixels do not depend on what
    the axes showed before (tested)."""

    fig: Figure
    map: Axes
    top: Axes
    mid: Axes
    low: Axes
    alt: Axes | None

    @property
    def axes(self) -> tuple[Axes, ...]:
        return tuple(a for a in (self.map, self.top, self.mid, self.low, self.alt) if a is not None)

    def clear_data(self) -> None:
        """Remove every line, patch, text, annotation and legend drawn from a run; empty
        the titles; let the limits follow the next data again."""
        for ax in self.axes:
            for artist in (*ax.lines, *ax.patches, *ax.texts, *ax.collections, *ax.images):
                artist.remove()
            if ax.get_legend() is not None:
                ax.get_legend().remove()
            ax.set_title("", y=TITLE_Y)
            ax.relim()
            ax.autoscale(True)
        self.fig.suptitle("")

    def fit(self) -> None:
        """Limits from the data drawn (after :meth:`clear_data` and drawing), and the axis
        labels placed for them (:func:`_place_axis_labels`)."""
        for ax in self.axes:
            ax.relim()
            ax.autoscale(True)
        for ax in self.axes:
            _place_axis_labels(ax)


def _build_run_axes(summary: bool) -> _RunAxes:
    fig = new_figure(*SUMMARY_SIZE_IN)
    gs = fig.add_gridspec(3, 2, width_ratios=(1.1, 1.0), **{**_GRID, "right": 0.925 if summary else _GRID["right"]})
    ax_map = fig.add_subplot(gs[:, 0])
    ax_top = fig.add_subplot(gs[0, 1])
    ax_mid = fig.add_subplot(gs[1, 1], sharex=ax_top)
    ax_low = fig.add_subplot(gs[2, 1], sharex=ax_top)
    for ax in (ax_top, ax_mid):
        ax.tick_params(labelbottom=False)
    ax_low.set_xlabel("t [s]")
    _locate(ax_map, ax_top, ax_mid, ax_low)
    for ax in (ax_map, ax_top, ax_mid, ax_low):
        ax.grid(True, alpha=0.3)
    ax_alt = None
    if summary:  # altitude on its own scale over the airspeed (room for its label: right = 0.925)
        ax_alt = ax_low.twinx()
        ax_alt.yaxis.set_major_locator(MaxNLocator(nbins=NBINS))
        ax_alt.tick_params(axis="y", labelcolor=ALT_COLOR)
    return _RunAxes(fig, ax_map, ax_top, ax_mid, ax_low, ax_alt)


_THREAD = threading.local()


def _run_axes(summary: bool) -> _RunAxes:
    """This thread's :class:`_RunAxes` for ``summary.png`` (``summary``) or ``compare.png``,
    cleared of the last figure's data (matplotlib artists must not be shared between threads)."""
    key = "summary" if summary else "compare"
    cache = _THREAD.__dict__
    if key not in cache:
        cache[key] = _build_run_axes(summary)
    else:
        cache[key].clear_data()
    return cache[key]


# --------------------------------------------------------------------------- run figures
def summary_pixels(result: RunResult, metrics: Mapping[str, Any]) -> np.ndarray:
    """The ``summary.png`` figure as pixels (H, W, 3) uint8 (:func:`render`): map (with the
    NMPC's horizons), cross-track (with the settling time), bank and bank reference (with
    the limits), airspeed (with what TECS was asked to hold) and altitude against time.
    ``metrics`` is :func:`harness.metrics.compute_metrics` of ``result`` (the RMS in the title)."""
    runs = {result.controller: result}
    name = result.controller
    ra = _run_axes(summary=True)
    draw_map(ra.map, runs, horizons=True)

    draw_series(ra.top, runs, "xtrack_m", ylabel="cross-track [m]")
    ra.top.axvline(result.settle_s, color="k", lw=0.6, ls=":")
    events = wind_event_times(runs)
    draw_wind_events((ra.top, ra.mid, ra.low), events)
    if events:
        ra.top.legend(loc="upper right", fontsize=7)
    ra.top.set_title(f"xtrack rms {metrics['xtrack_rms_m']:.2f} m, settled rms "
                     f"{metrics['xtrack_rms_settled_m']:.2f} m (settle_s: dotted)", fontsize=9, y=TITLE_Y)

    deg = math.degrees(1.0)
    draw_series(ra.mid, runs, "bank_rad", scale=deg, ylabel="bank [deg]", label_suffix=" bank")
    draw_series(ra.mid, runs, "bank_ref_rad", scale=deg, ylabel="bank [deg]", label_suffix=" bank_ref", ls="--")
    draw_bank_limits(ra.mid, result.bank_limit_rad)
    ra.mid.legend(loc="upper right", fontsize=7)

    # the airspeed TECS was asked to track: the setpoint, or a guidance law's reference (NPFG)
    draw_series(ra.low, runs, "airspeed_mps", ylabel="airspeed [m/s]")
    c = result.columns
    if "airspeed_ref_mps" in c:
        t, ref = decimate(c["t_s"], c["airspeed_ref_mps"], _width_px(ra.low))
        ra.low.plot(t, ref, color="k", lw=0.6, ls=":")
    elif "airspeed_mps" in result.setpoints:
        ra.low.axhline(float(result.setpoints["airspeed_mps"]), color="k", lw=0.6, ls=":")
    draw_series(ra.alt, runs, "alt_m", ylabel="altitude [m]", color=ALT_COLOR)
    status = "completed" if result.completed else f"FAILED: {result.failure}"
    ra.fig.suptitle(f"{result.scenario_name} / {name} / {result.plant} ({status}); "
                    f"guidance knew: {run_knowledge(result)}", fontsize=11)
    ra.fit()
    return render(ra.fig)


def plot_summary(result: RunResult, metrics: Mapping[str, Any], path: str | Path) -> Path:
    """Write ``summary.png`` (:func:`summary_pixels`). Returns the path written."""
    return write_pixels(summary_pixels(result, metrics), path)


def plot_comparison(runs: Mapping[str, RunResult], path: str | Path) -> Path:
    """Write ``compare.png``: every controller's track over the path, cross-track, bank
    reference and airspeed against time. ``runs`` maps controller name -> result."""
    if not runs:
        raise ValueError("plot_comparison needs at least one run")
    first = next(iter(runs.values()))
    ra = _run_axes(summary=False)
    draw_map(ra.map, runs)
    draw_series(ra.top, runs, "xtrack_m", ylabel="cross-track [m]")
    draw_wind_events((ra.top, ra.mid, ra.low), wind_event_times(runs))
    ra.top.legend(loc="upper right", fontsize=7)
    draw_series(ra.mid, runs, "bank_ref_rad", scale=math.degrees(1.0), ylabel="bank_ref [deg]")
    draw_bank_limits(ra.mid, first.bank_limit_rad)
    draw_series(ra.low, runs, "airspeed_mps", ylabel="airspeed [m/s]")
    knew = "; ".join(dict.fromkeys(run_knowledge(r) for r in runs.values()))
    ra.fig.suptitle(f"{first.scenario_name}: " + " vs ".join(runs) + f" ({knew})", fontsize=11)
    ra.fit()
    return write_pixels(render(ra.fig), path)


def plot_map_panels(panels: Mapping[str, Mapping[str, RunResult]], path: str | Path, *,
                    title: str = "") -> Path:
    """Write one top-down map per panel side by side; ``panels`` maps a panel title to the
    runs drawn on it (name -> result, the path taken from the first run)."""
    if not panels:
        raise ValueError("plot_map_panels needs at least one panel")
    fig = new_figure(5.2 * len(panels), 5.4)
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.1, top=0.86, wspace=0.25)
    for k, (name, runs) in enumerate(panels.items()):
        ax = fig.add_subplot(1, len(panels), k + 1)
        _locate(ax)
        ax.grid(True, alpha=0.3)
        draw_map(ax, runs, title=name)
        ax.title.set_fontsize(10)
    if title:
        fig.suptitle(title, fontsize=11)
    return save_figure(fig, path)


def plot_series_panels(panels: Mapping[str, Mapping[str, RunResult]], column: str, path: str | Path, *,
                       ylabel: str, scale: float = 1.0, title: str = "", bank_limits: bool = False) -> Path:
    """Write one time-series panel of ``column`` per entry of ``panels`` (stacked, shared
    time axis); each panel overlays its runs (name -> result)."""
    if not panels:
        raise ValueError("plot_series_panels needs at least one panel")
    fig = new_figure(12, 2.8 * len(panels) + 0.8)
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.08, top=0.9, hspace=0.45)
    ax0 = None
    for k, (name, runs) in enumerate(panels.items()):
        ax = fig.add_subplot(len(panels), 1, k + 1, sharex=ax0)
        ax0 = ax0 or ax
        _locate(ax)
        ax.grid(True, alpha=0.3)
        draw_series(ax, runs, column, scale=scale, ylabel=ylabel)
        if bank_limits:
            draw_bank_limits(ax, next(iter(runs.values())).bank_limit_rad)
        ax.set_title(name, fontsize=10, y=TITLE_Y)
        ax.legend(loc="upper right", fontsize=7)
    fig.axes[-1].set_xlabel("t [s]")
    if title:
        fig.suptitle(title, fontsize=11)
    return save_figure(fig, path)

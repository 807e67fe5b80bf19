"""Line charts drawn straight onto matplotlib's Agg renderer, for the per-run ``summary.png``.

A matplotlib :class:`~matplotlib.figure.Figure` builds every axis, tick, label and legend
entry as an artist and lays them out before drawing: for the five axes of a summary
figure that was ~150 ms per run, ten times the drawing itself. Here lines, markers and
boxes go straight to the same renderer (same antialiasing, same line styles and dash
patterns), and text is rendered by Pillow's FreeType from matplotlib's own DejaVu Sans
(matplotlib's text path re-renders every glyph through Python, ~1 ms per label) and
blended in last, over everything else. A :class:`Chart` is a pixel canvas, a
:class:`Panel` a rectangle on it with data limits, ticks from
:class:`matplotlib.ticker.MaxNLocator`, a grid, labels and a legend. Nothing is laid out
automatically: positions are fixed fractions of the figure.

Coordinates: panel rectangles in figure fractions from the bottom left (as matplotlib's
``subplots_adjust``), pixel points from the bottom left, sizes of lines and text in
points (1/72 inch). Not thread-safe per chart; separate charts may be drawn in separate
threads.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.colors import to_rgba
from matplotlib.font_manager import FontProperties, findfont
from matplotlib.path import Path as MplPath
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import Affine2D, Bbox, IdentityTransform
from PIL import Image, ImageDraw, ImageFont

from harness.png import write_png

#: Dash patterns in units of the line width (matplotlib's ``lines.*_pattern`` defaults).
DASHES: dict[str, tuple[float, ...] | None] = {"-": None, "--": (3.7, 1.6), ":": (1.0, 1.65)}
GRID_COLOR = "#b0b0b0"
#: Tick length and the gap from tick to label, points.
TICK_PT = 3.5
PAD_PT = 3.5
LABEL_PAD_PT = 4.0
MARGIN = 0.05
MINUS = "\u2212"
_IDENTITY = IdentityTransform()
_CIRCLE = MplPath.unit_circle()
_ANCHOR_H = {"left": "l", "center": "m", "right": "r"}
_ANCHOR_V = {"baseline": "s", "bottom": "d", "center": "m", "top": "a"}


@lru_cache(maxsize=64)
def _font(size_px: float, thread_id: int) -> ImageFont.FreeTypeFont:
    """The face at ``size_px`` pixels, one per thread (a FreeType face must not be shared
    between threads; matplotlib keys its font cache by thread the same way)."""
    return ImageFont.truetype(findfont(FontProperties(family="DejaVu Sans")), size_px,
                              layout_engine=ImageFont.Layout.BASIC)


def _blend(buf: np.ndarray, x0: int, y0: int, alpha: np.ndarray, rgb: tuple[int, int, int]) -> None:
    """Paint ``rgb`` into ``buf`` (H, W, 4) with coverage ``alpha`` (h, w) at top-left pixel (x0, y0), clipped."""
    h, w = alpha.shape
    ya, yb, xa, xb = max(0, y0), min(buf.shape[0], y0 + h), max(0, x0), min(buf.shape[1], x0 + w)
    if ya >= yb or xa >= xb:
        return
    a = alpha[ya - y0:yb - y0, xa - x0:xb - x0, None]
    region = buf[ya:yb, xa:xb, :3]
    region[...] = np.rint(region * (1.0 - a) + np.asarray(rgb, dtype=np.float32) * a)


def _rgb8(color: str) -> tuple[int, int, int]:
    return tuple(round(255 * v) for v in to_rgba(color)[:3])


@dataclass(frozen=True)
class LegendEntry:
    """One legend row: a line sample (``ls``), then the label."""

    label: str
    color: str
    ls: str | None = "-"
    lw: float = 1.0


def tick_labels(ticks: Sequence[float]) -> list[str]:
    """Tick values as text with the fewest decimals that tell them apart (minus sign U+2212)."""
    vals = np.asarray(ticks, dtype=float)
    for d in range(7):
        if np.allclose(vals, np.round(vals, d), rtol=0.0, atol=1e-9 * max(1.0, float(np.max(np.abs(vals), initial=0)))):
            break
    out = []
    for v in vals:
        s = f"{v:.{d}f}"
        if float(s) == 0.0:
            s = s.lstrip("-")
        out.append(s.replace("-", MINUS))
    return out


def data_limits(*arrays: np.ndarray, margin: float = MARGIN) -> tuple[float, float]:
    """Finite (lo, hi) of the arrays widened by ``margin`` of the span each side ((-1, 1) if none)."""
    vals = [np.asarray(a, dtype=float).ravel() for a in arrays]
    v = np.concatenate(vals) if vals else np.zeros(0)
    v = v[np.isfinite(v)]
    if not len(v):
        return -1.0, 1.0
    lo, hi = float(v.min()), float(v.max())
    if hi - lo < 1e-12 * max(1.0, abs(lo)):
        half = max(abs(lo) * 0.05, 0.5)
        return lo - half, hi + half
    pad = margin * (hi - lo)
    return lo - pad, hi + pad


class Chart:
    """A white canvas of ``width_in`` x ``height_in`` inches at ``dpi``."""

    def __init__(self, width_in: float, height_in: float, dpi: float) -> None:
        self.dpi = float(dpi)
        self.width = round(width_in * dpi)
        self.height = round(height_in * dpi)
        self.renderer = RendererAgg(self.width, self.height, self.dpi)
        np.asarray(self.renderer.buffer_rgba())[...] = 255
        self._fonts: dict[float, ImageFont.FreeTypeFont] = {}
        self._texts: list[tuple[float, float, str, float, str, str, float]] = []

    def pt(self, points: float) -> float:
        """Points -> pixels."""
        return points * self.dpi / 72.0

    def gc(self, color: str, lw: float = 1.0, ls: str | None = "-", alpha: float = 1.0,
           clip: Bbox | None = None):
        """A graphics context: colour, width (points), style ``-``/``--``/``:``, alpha, clip box (pixels)."""
        gc = self.renderer.new_gc()
        gc.set_foreground(color)
        gc.set_alpha(alpha)
        gc.set_linewidth(lw)
        gc.set_antialiased(True)
        gc.set_joinstyle("round")
        gc.set_capstyle("projecting" if ls in ("-", None) else "butt")
        pattern = DASHES.get(ls or "-")
        if pattern is not None:
            gc.set_dashes(0.0, [p * lw for p in pattern])
        if clip is not None:
            gc.set_clip_rectangle(clip)
        return gc

    def polyline(self, xy_px: np.ndarray, color: str, lw: float = 1.0, ls: str = "-", alpha: float = 1.0,
                 clip: Bbox | None = None) -> None:
        """One polyline through pixel points (N, 2), bottom-left origin; NaN breaks the line."""
        xy = np.asarray(xy_px, dtype=float)
        ok = np.all(np.isfinite(xy), axis=1)
        if ok.sum() < 2:
            return
        if not ok.all():  # start a new stroke after every gap
            codes = np.full(len(xy), MplPath.LINETO, dtype=np.uint8)
            codes[ok & ~np.r_[False, ok[:-1]]] = MplPath.MOVETO
            path = MplPath(xy[ok], codes[ok])
        else:
            path = MplPath(xy)
        self.renderer.draw_path(self.gc(color, lw, ls, alpha, clip), path, _IDENTITY)

    def polylines(self, strips: Sequence[np.ndarray], color: str, lw: float = 1.0, alpha: float = 1.0,
                  clip: Bbox | None = None) -> None:
        """Several polylines (pixel points each) drawn as one path."""
        strips = [np.asarray(s, dtype=float) for s in strips if len(s) >= 2]
        if not strips:
            return
        xy = np.vstack(strips)
        codes = np.full(len(xy), MplPath.LINETO, dtype=np.uint8)
        codes[np.cumsum([0] + [len(s) for s in strips[:-1]])] = MplPath.MOVETO
        self.renderer.draw_path(self.gc(color, lw, "-", alpha, clip), MplPath(xy, codes), _IDENTITY)

    def marker(self, x_px: float, y_px: float, color: str, size_pt: float = 6.0, edge: str = "k") -> None:
        """A filled circle of diameter ``size_pt`` with a 1 pt edge."""
        r = self.pt(size_pt) / 2.0
        tr = Affine2D().scale(r).translate(x_px, y_px)
        self.renderer.draw_path(self.gc(edge, 1.0), _CIRCLE, tr, to_rgba(color))

    def rect(self, x0: float, y0: float, x1: float, y1: float, *, edge: str | None, face: str | None,
             lw: float = 0.8, alpha: float = 1.0) -> None:
        """A rectangle between pixel corners: edge colour (width ``lw`` points) and/or fill."""
        path = MplPath([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], closed=True)
        gc = self.gc(edge or "k", lw if edge else 0.0, alpha=alpha)
        self.renderer.draw_path(gc, path, _IDENTITY, to_rgba(face) if face else None)

    def font(self, size: float) -> ImageFont.FreeTypeFont:
        """DejaVu Sans (matplotlib's default face, from its data folder) at ``size`` points."""
        if size not in self._fonts:
            self._fonts[size] = _font(round(self.pt(size) * 4) / 4, threading.get_ident())
        return self._fonts[size]

    def text(self, x_px: float, y_px: float, s: str, *, size: float = 10.0, color: str = "k",
             ha: str = "left", va: str = "baseline", rotation: float = 0.0) -> float:
        """Queue ``s`` anchored at a pixel point (bottom-left origin): ``ha``
        left/center/right along the text, ``va`` baseline/bottom/center/top across it (the
        font's descender, middle and ascender lines), ``rotation`` 0 or 90 deg
        (counter-clockwise). Text is drawn over everything else when the chart is saved.
        Returns the text's length, pixels."""
        if not s:
            return 0.0
        if rotation not in (0.0, 90.0):
            raise ValueError(f"text rotation must be 0 or 90 deg, got {rotation}")
        self._texts.append((x_px, self.height - y_px, s, size, color, _ANCHOR_H[ha] + _ANCHOR_V[va], rotation))
        return self.font(size).getlength(s)

    def text_width(self, s: str, size: float) -> float:
        """Length of ``s`` at ``size`` points, pixels."""
        return self.font(size).getlength(s)

    def grid(self, nrows: int, ncols: int, *, width_ratios: Sequence[float] | None = None, left: float = 0.125,
             right: float = 0.9, bottom: float = 0.11, top: float = 0.88, wspace: float = 0.2,
             hspace: float = 0.2) -> list[list[tuple[float, float, float, float]]]:
        """Cell rectangles ``(left, bottom, width, height)`` in figure fractions, rows from the
        top, spaced as matplotlib's ``GridSpec`` with the same parameters."""
        ratios = np.asarray(width_ratios if width_ratios is not None else [1.0] * ncols, dtype=float)
        cell_w = (right - left) / (ncols + wspace * (ncols - 1))
        cell_h = (top - bottom) / (nrows + hspace * (nrows - 1))
        widths = cell_w * ncols * ratios / ratios.sum()
        lefts = left + np.r_[0.0, np.cumsum(widths + wspace * cell_w)[:-1]]
        return [[(float(lefts[j]), top - (i + 1) * cell_h - i * hspace * cell_h, float(widths[j]), cell_h)
                 for j in range(ncols)] for i in range(nrows)]

    def panel(self, left: float, bottom: float, width: float, height: float, xlim: tuple[float, float],
              ylim: tuple[float, float], *, equal: bool = False) -> Panel:
        """A panel at figure fractions; ``equal`` widens one of the limits so a metre is
        the same length on both axes (matplotlib's ``adjustable="datalim"``)."""
        return Panel(self, (left * self.width, bottom * self.height, width * self.width, height * self.height),
                     xlim, ylim, equal=equal)

    def pixels(self) -> np.ndarray:
        """The finished canvas with its text, (H, W, 4) uint8 rows from the top (a view of
        the renderer's buffer)."""
        buf = np.asarray(self.renderer.buffer_rgba())
        for x, y, s, size, color, anchor, rotation in self._texts:
            font = self.font(size)
            left, top, right, bottom = font.getbbox(s, anchor=anchor)
            mask = Image.new("L", (math.ceil(right - left), math.ceil(bottom - top)), 0)
            ImageDraw.Draw(mask).text((-left, -top), s, font=font, fill=255, anchor=anchor)
            alpha = np.asarray(mask, dtype=np.float32) / 255.0
            if rotation:  # counter-clockwise about the anchor: (left, top) offsets turn to (top, -right)
                alpha = np.rot90(alpha)
                left, top = top, -right
            _blend(buf, round(x + left), round(y + top), alpha, _rgb8(color))
        self._texts.clear()
        return buf

    def save(self, path: str | Path) -> Path:
        """Write the canvas as PNG (:func:`harness.png.write_png`)."""
        return write_png(self.pixels(), path, dpi=self.dpi)


class Panel:
    """A rectangle of a :class:`Chart` with data limits: lines, ticks, grid, labels, legend."""

    def __init__(self, chart: Chart, rect_px: tuple[float, float, float, float], xlim: tuple[float, float],
                 ylim: tuple[float, float], *, equal: bool = False) -> None:
        self.chart = chart
        self.x0, self.y0, self.w, self.h = rect_px
        (xa, xb), (ya, yb) = xlim, ylim
        if equal:
            per_px = max((xb - xa) / self.w, (yb - ya) / self.h)
            cx, cy = (xa + xb) / 2.0, (ya + yb) / 2.0
            xa, xb = cx - per_px * self.w / 2.0, cx + per_px * self.w / 2.0
            ya, yb = cy - per_px * self.h / 2.0, cy + per_px * self.h / 2.0
        self.xlim, self.ylim = (xa, xb), (ya, yb)
        self.clip = Bbox.from_bounds(self.x0, self.y0, self.w, self.h)

    # coordinates
    def px(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Data -> pixel points (N, 2)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        (xa, xb), (ya, yb) = self.xlim, self.ylim
        return np.column_stack([self.x0 + (x.ravel() - xa) * (self.w / (xb - xa)),
                                self.y0 + (y.ravel() - ya) * (self.h / (yb - ya))])

    def frac(self, fx: float, fy: float) -> tuple[float, float]:
        """Panel fractions (0..1 from the bottom left) -> pixels."""
        return self.x0 + fx * self.w, self.y0 + fy * self.h

    # data
    def line(self, x: np.ndarray, y: np.ndarray, color: str, lw: float = 1.0, ls: str = "-",
             alpha: float = 1.0) -> None:
        """A polyline through data points, clipped to the panel (``lw`` points)."""
        self.chart.polyline(self.px(x, y), color, lw, ls, alpha, self.clip)

    def lines(self, strips: Sequence[tuple[np.ndarray, np.ndarray]], color: str, lw: float = 1.0,
              alpha: float = 1.0) -> None:
        """Several polylines ``(x, y)`` in data units as one path (one artist's cost)."""
        self.chart.polylines([self.px(x, y) for x, y in strips], color, lw, alpha, self.clip)

    def hline(self, y: float, color: str = "k", lw: float = 0.8, ls: str = "-") -> None:
        """A horizontal line across the panel at data ``y``."""
        self.line(np.array(self.xlim), np.array([y, y]), color, lw, ls)

    def vline(self, x: float, color: str = "k", lw: float = 0.8, ls: str = "-") -> None:
        """A vertical line across the panel at data ``x``."""
        self.line(np.array([x, x]), np.array(self.ylim), color, lw, ls)

    def marker(self, x: float, y: float, color: str, size_pt: float = 6.0) -> None:
        """A circle marker at a data point (skipped outside the panel)."""
        (px, py), = self.px(x, y)
        if self.x0 <= px <= self.x0 + self.w and self.y0 <= py <= self.y0 + self.h:
            self.chart.marker(px, py, color, size_pt)

    # decoration
    def frame(self, *, x_labels: bool = True, y_side: str = "left", grid: bool = True, nbins: int = 5,
              xlabel: str = "", ylabel: str = "", label_color: str = "k", ticks_x: bool = True) -> None:
        """Ticks (``MaxNLocator(nbins)``), their labels, grid and axis labels; the box itself
        is drawn by :meth:`box` (after the data, so lines do not cover it)."""
        c = self.chart
        tick, pad = c.pt(TICK_PT), c.pt(PAD_PT)
        loc = MaxNLocator(nbins=nbins)
        xt = [v for v in loc.tick_values(*self.xlim) if self.xlim[0] <= v <= self.xlim[1]] if ticks_x else []
        yt = [v for v in loc.tick_values(*self.ylim) if self.ylim[0] <= v <= self.ylim[1]]
        top, right = self.y0 + self.h, self.x0 + self.w
        if grid:
            grid_strips = [np.array([[p, self.y0], [p, top]]) for p, _ in self.px(xt, np.zeros(len(xt)))]
            grid_strips += [np.array([[self.x0, q], [right, q]]) for _, q in self.px(np.zeros(len(yt)), yt)]
            c.polylines(grid_strips, GRID_COLOR, 0.8, 0.3)
        ticks = []
        if xt:
            xs = self.px(xt, np.zeros(len(xt)))[:, 0]
            ticks += [np.array([[p, self.y0], [p, self.y0 - tick]]) for p in xs]
            if x_labels:
                for p, s in zip(xs, tick_labels(xt)):
                    c.text(p, self.y0 - tick - pad, s, ha="center", va="top")
        ys = self.px(np.zeros(len(yt)), yt)[:, 1]
        side = self.x0 if y_side == "left" else right
        sign = -1.0 if y_side == "left" else 1.0
        ticks += [np.array([[side, q], [side + sign * tick, q]]) for q in ys]
        c.polylines(ticks, "k", 0.8)
        widest = 0.0
        for q, s in zip(ys, tick_labels(yt)):
            widest = max(widest, c.text(side + sign * (tick + pad), q, s, ha="right" if sign < 0 else "left",
                                        va="center", color=label_color))
        if xlabel:
            c.text(self.x0 + self.w / 2.0, self.y0 - tick - pad - c.pt(10.0) - c.pt(LABEL_PAD_PT), xlabel,
                   ha="center", va="top")
        if ylabel:
            x = side + sign * (tick + pad + widest + c.pt(LABEL_PAD_PT))
            c.text(x, self.y0 + self.h / 2.0, ylabel, ha="center", va="bottom" if sign < 0 else "top",
                   rotation=90.0, color=label_color)

    def box(self) -> None:
        """The panel's frame, 0.8 pt black (drawn after the data)."""
        self.chart.rect(self.x0, self.y0, self.x0 + self.w, self.y0 + self.h, edge="k", face=None, lw=0.8)

    def title(self, s: str, size: float = 12.0) -> None:
        """Centred above the panel (matplotlib's ``y=1.01`` and 6 pt pad)."""
        c = self.chart
        c.text(self.x0 + self.w / 2.0, self.y0 + 1.01 * self.h + c.pt(6.0), s, size=size, ha="center")

    def legend(self, entries: Sequence[LegendEntry], loc: str = "upper right", size: float = 7.0) -> None:
        """A framed legend in a corner (``upper right``/``lower right``)."""
        if not entries:
            return
        c = self.chart
        fs = c.pt(size)
        row, sample, gap, border = 1.25 * fs, 2.0 * fs, 0.8 * fs, 0.5 * fs
        width = border * 2 + sample + gap + max(c.text_width(e.label, size) for e in entries)
        height = border * 2 + row * len(entries)
        x1 = self.x0 + self.w - c.pt(5.0)
        y1 = self.y0 + self.h - c.pt(5.0) if loc.startswith("upper") else self.y0 + c.pt(5.0) + height
        x0, y0 = x1 - width, y1 - height
        c.rect(x0, y0, x1, y1, edge="#cccccc", face="white", lw=0.8, alpha=0.9)
        for i, e in enumerate(entries):
            ym = y1 - border - row * (i + 0.5)
            if e.ls:
                c.polyline(np.array([[x0 + border, ym], [x0 + border + sample, ym]]), e.color, e.lw, e.ls)
            c.text(x0 + border + sample + gap, ym, e.label, size=size, va="center")

    def arrow(self, start: tuple[float, float], end: tuple[float, float], color: str, lw: float = 2.0) -> None:
        """An arrow between panel fractions with a filled head."""
        (xa, ya), (xb, yb) = self.frac(*start), self.frac(*end)
        c = self.chart
        length = math.hypot(xb - xa, yb - ya)
        if length < 1.0:
            return
        ux, uy = (xb - xa) / length, (yb - ya) / length
        head, half = c.pt(8.0), c.pt(3.0)
        bx, by = xb - ux * head, yb - uy * head
        c.polyline(np.array([[xa, ya], [bx, by]]), color, lw)
        tri = MplPath([(xb, yb), (bx - uy * half, by + ux * half), (bx + uy * half, by - ux * half), (xb, yb)],
                      closed=True)
        c.renderer.draw_path(c.gc(color, lw), tri, _IDENTITY, to_rgba(color))

"""Campaign figures (PNG) in ``figures/``:

- ``<metric>_vs_<key>.png``: the metric against each numeric varied key, one panel per
  scenario, one line per controller: the median over everything else at each value with
  the interquartile band (a scatter of the runs when the key has many values, e.g. random
  draws);
- ``polar_<metric>_<prefix>.png``: for a speed x direction pair of varied keys
  (``<prefix>.speed_mps`` with ``<prefix>.from_deg``, or ``<prefix>.magnitude`` with
  ``<prefix>.toward_deg``), one polar map per scenario and controller: direction
  clockwise from north, radius the speed, colour the median of the metric over seeds;
- ``box_<metric>.png``: the metric's distribution per controller, one panel per scenario.

Drawn through :mod:`harness.plots` like the run figures (:func:`~harness.plots.new_figure`,
:func:`~harness.plots.save_figure`: Agg canvas, fixed layout, no pyplot state), each
controller in its colour there (:func:`~harness.plots.controller_color`).

Only completed runs with data for the metric are drawn (:func:`harness.campaign.stats.metric_values`).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from harness.campaign.stats import SUMMARY_METRICS, metric_values
from harness.plots import controller_color, new_figure, save_figure

log = logging.getLogger(__name__)

FIGURES_DIR = "figures"
#: A varied key with more distinct values than this is drawn as a scatter of runs.
MAX_LINE_LEVELS: int = 16
#: Margins of a row of panels (no layout engine: it would double the drawing time).
_ROW_LAYOUT = {"left": 0.08, "right": 0.98, "bottom": 0.14, "top": 0.91, "wspace": 0.28}
POLAR_PAIRS: tuple[tuple[str, str], ...] = (("speed_mps", "from_deg"), ("magnitude", "toward_deg"))


def polar_pairs(varied_columns: Sequence[str]) -> list[tuple[str, str, str]]:
    """``(prefix, magnitude column, direction column)`` for every speed x direction pair."""
    cols = set(varied_columns)
    out = []
    for c in varied_columns:
        for mag, ang in POLAR_PAIRS:
            if c.endswith("." + mag):
                prefix = c[: -len(mag) - 1]
                if f"{prefix}.{ang}" in cols:
                    out.append((prefix, c, f"{prefix}.{ang}"))
    return out


def _numeric(df: pd.DataFrame, col: str) -> bool:
    return pd.api.types.is_numeric_dtype(df[col]) and not pd.api.types.is_bool_dtype(df[col])


def _safe(name: str) -> str:
    return name.replace("/", "_").replace(" ", "_")


def plot_metric_vs_key(df: pd.DataFrame, metric: str, key: str, controllers: Sequence[str], path: Path) -> Path:
    scenarios = list(dict.fromkeys(df["scenario"]))
    vals = metric_values(df, metric)
    x_all = df[key].astype("float64").to_numpy(na_value=np.nan)
    fig = new_figure(4.6 * len(scenarios), 3.6)
    axes = fig.subplots(1, len(scenarios), squeeze=False)
    fig.subplots_adjust(**_ROW_LAYOUT)
    for ax, scn in zip(axes[0], scenarios):
        for i, c in enumerate(controllers):
            col = controller_color(c, i)
            sel = ((df["scenario"] == scn) & (df["controller"] == c)).to_numpy(dtype=bool)
            x, y = x_all[sel], vals[sel]
            ok = np.isfinite(x) & np.isfinite(y)
            x, y = x[ok], y[ok]
            if not x.size:
                continue
            levels = np.unique(x)
            if levels.size > MAX_LINE_LEVELS:
                ax.scatter(x, y, s=10, alpha=0.6, color=col, label=c)
                continue
            q = np.array([np.percentile(y[x == lv], [25, 50, 75]) for lv in levels])
            ax.plot(levels, q[:, 1], marker="o", color=col, label=c)
            ax.fill_between(levels, q[:, 0], q[:, 2], color=col, alpha=0.2, linewidth=0)
        ax.set_title(scn)
        ax.set_xlabel(key)
        ax.set_ylabel(f"{metric} (median, IQR)")
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize="small")
    return save_figure(fig, path)


def plot_polar(df: pd.DataFrame, metric: str, mag_col: str, dir_col: str, controllers: Sequence[str],
               path: Path) -> Path:
    scenarios = list(dict.fromkeys(df["scenario"]))
    vals = metric_values(df, metric)
    work = pd.DataFrame({"scenario": df["scenario"].to_numpy(), "controller": df["controller"].to_numpy(),
                         "r": df[mag_col].astype("float64").to_numpy(na_value=np.nan),
                         "d": df[dir_col].astype("float64").to_numpy(na_value=np.nan), "v": vals})
    work = work[np.isfinite(work["v"]) & np.isfinite(work["r"]) & np.isfinite(work["d"])]
    med = work.groupby(["scenario", "controller", "r", "d"], sort=False)["v"].median().reset_index()
    fig = new_figure(3.8 * len(controllers) + 1.2, 3.9 * len(scenarios))
    axes = fig.subplots(len(scenarios), len(controllers), subplot_kw={"projection": "polar"}, squeeze=False)
    fig.subplots_adjust(left=0.05, right=0.95, bottom=0.06, top=1.0 - 0.8 / (3.9 * len(scenarios)),
                        hspace=0.45, wspace=0.35)
    for i, scn in enumerate(scenarios):
        row = med[med["scenario"] == scn]
        vmax = float(row["v"].max()) if len(row) else 1.0
        sc = None
        for j, c in enumerate(controllers):
            ax = axes[i][j]
            ax.set_theta_zero_location("N")
            ax.set_theta_direction(-1)
            part = row[row["controller"] == c]
            sc = ax.scatter(np.radians(part["d"]), part["r"], c=part["v"], cmap="viridis", vmin=0.0,
                            vmax=vmax if vmax > 0 else 1.0, s=160, edgecolors="k", linewidths=0.3)
            ax.set_title(f"{scn} / {c}", fontsize="medium", pad=14)
        if sc is not None:
            fig.colorbar(sc, ax=list(axes[i]), label=f"{metric} (median)", shrink=0.8, pad=0.08)
    fig.suptitle(f"{metric}: direction = {dir_col}, radius = {mag_col}", fontsize="medium")
    return save_figure(fig, path)


def plot_box(df: pd.DataFrame, metric: str, controllers: Sequence[str], path: Path) -> Path:
    scenarios = list(dict.fromkeys(df["scenario"]))
    vals = metric_values(df, metric)
    fig = new_figure(1.6 * len(controllers) * len(scenarios) + 2.0, 3.6)
    axes = fig.subplots(1, len(scenarios), squeeze=False)
    fig.subplots_adjust(**_ROW_LAYOUT)
    for ax, scn in zip(axes[0], scenarios):
        data = []
        for c in controllers:
            sel = ((df["scenario"] == scn) & (df["controller"] == c)).to_numpy(dtype=bool)
            y = vals[sel]
            data.append(y[np.isfinite(y)])
        ax.boxplot(data)
        ax.set_xticks(range(1, len(controllers) + 1), list(controllers))
        ax.set_title(scn)
        ax.set_ylabel(metric)
        ax.grid(True, axis="y", alpha=0.3)
    return save_figure(fig, path)


def write_figures(df: pd.DataFrame, varied_columns: Sequence[str], controllers: Sequence[str], out_dir: Path,
                  metrics: Sequence[str] = SUMMARY_METRICS) -> list[Path]:
    """Every figure of the module docstring into ``out_dir`` (created); returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    if not (df["status"] == "completed").any():
        log.warning("no completed run: no figures")
        return paths
    keys = [k for k in varied_columns if k != "random.draw" and _numeric(df, k) and df[k].nunique() > 1]
    for m in metrics:
        for k in keys:
            paths.append(plot_metric_vs_key(df, m, k, controllers, out_dir / f"{m}_vs_{_safe(k)}.png"))
        for prefix, mag, ang in polar_pairs(keys):
            paths.append(plot_polar(df, m, mag, ang, controllers, out_dir / f"polar_{m}_{_safe(prefix)}.png"))
        paths.append(plot_box(df, m, controllers, out_dir / f"box_{m}.png"))
    return paths

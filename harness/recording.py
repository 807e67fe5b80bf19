"""rerun recording of a run (``docs/run-directory.md``), batched with ``send_columns``.

One :class:`rerun.RecordingStream` per run (or per comparison), application id
:data:`APP_ID`, timeline :data:`TIMELINE` (a duration, seconds of simulated time). The
stream writes an ``.rrd`` file and, when asked, also streams live to a viewer spawned on
loopback (``spawn``) or to a running viewer/server (``connect_url``), both sinks at once.

World frame of the map entities: ``x = east_m``, ``y = north_m``, ``z = alt_m`` (ENU,
``ViewCoordinates.RFU`` at ``/``); the default top-down camera (:func:`map_eye`) shows north
up and east right, the picture of ``summary.png``/``compare.png``. Entities (under an
optional ``prefix``, e.g. ``nmpc/world/path``):

- ``world/path``: static line strips of the sampled mission segments, at the altitude setpoint
- ``world/trajectory``: one point per guidance step (the map shows all points up to the cursor)
- ``world/aircraft``: the aircraft position (latest at the cursor)
- ``world/wind``: arrow at the aircraft, wind velocity times :data:`WIND_ARROW_S` (metres)
- ``world/nmpc/horizon``: the predicted path of each NMPC solve (when horizons exist)
- ``world/<controller>/lookahead``: the point guidance steered toward (``world/npfg/lookahead``;
  when the law returns one, ``RunResult.lookahead``)
- ``world/estimate``: the position guidance was given (what it knew), one point per step
- ``world/wind_estimate``: arrow of the wind guidance was given, beside the true ``world/wind``
- ``info/knowledge``: a text naming what guidance knew (truth or estimated, sensors, latency),
  shown in a text view under the map
- ``errors/xtrack_m``, ``errors/est_xtrack_m`` (cross-track of the position guidance was
  given), ``estimate/pos_err_m``, ``estimate/wind_err_mps``, ``errors/course_err_deg`` (wrapped
  to [-180, 180) deg, the line broken where it wraps),
  ``bank/bank_rad``, ``bank/bank_ref_rad``,
  ``bank/limit_pos_rad``, ``bank/limit_neg_rad``, ``energy/airspeed_mps``, ``energy/alt_m``,
  ``energy/airspeed_setpoint_mps``, ``energy/airspeed_ref_mps`` (what TECS was asked to hold),
  ``energy/alt_setpoint_m``, ``solver/solve_ms``: scalars
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import math
import os
import shutil
import socket
import uuid
from collections.abc import Mapping, Sequence
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from harness.atomic import atomic_path
from harness.estimation.knowledge import knowledge_label
from harness.metrics import estimate_errors
from harness.plots import controller_color, sample_path
from harness.runlog import RunResult

log = logging.getLogger(__name__)

APP_ID: str = "fw-nmpc-harness"
TIMELINE: str = "sim_time"
LOOPBACK: str = "127.0.0.1"
DEFAULT_VIEWER_PORT: int = 9876
DEFAULT_CONNECT_URL: str = f"rerun+http://{LOOPBACK}:{DEFAULT_VIEWER_PORT}/proxy"
#: Length of the wind arrow per m/s of wind, m (the arrow shows where the air moves in this time).
WIND_ARROW_S: float = 3.0
#: Seconds allowed for the live sinks to take the data when the recording is closed.
FLUSH_TIMEOUT_S: float = 10.0
#: NMPC horizons sent per ``send_columns`` call (keeps the memory of long runs flat).
HORIZON_BLOCK: int = 1000
_URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")

#: (entity below the prefix, RunResult column, label, lightening of the run's colour in [0, 1])
#: of the scalar time series; bank_ref is drawn lighter than bank in the same view.
SCALAR_SERIES: tuple[tuple[str, str, str, float], ...] = (
    ("errors/xtrack_m", "xtrack_m", "cross-track [m]", 0.0),
    ("errors/est_xtrack_m", "est_xtrack_m", "cross-track, as guidance knew it [m]", 0.55),
    ("bank/bank_rad", "bank_rad", "bank [rad]", 0.0),
    ("bank/bank_ref_rad", "bank_ref_rad", "bank ref [rad]", 0.55),
    ("energy/airspeed_mps", "airspeed_mps", "airspeed [m/s]", 0.0),
    ("energy/airspeed_ref_mps", "airspeed_ref_mps", "airspeed ref (to TECS) [m/s]", 0.55),
    ("energy/alt_m", "alt_m", "altitude [m]", 0.0),
    ("solver/solve_ms", "solve_ms", "solve time [ms]", 0.0),
)


def entity(prefix: str, path: str) -> str:
    """Entity path ``prefix/path`` (``path`` alone for an empty prefix)."""
    return f"{prefix.strip('/')}/{path}" if prefix.strip("/") else path


def sim_time(t_s: np.ndarray) -> rr.TimeColumn:
    """:data:`TIMELINE` column of times in seconds, rounded to the nearest nanosecond
    (rerun's own float conversion truncates, so 2.05 s would become 2.049999999 s)."""
    ns = np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


def _rgb(hex_color: str) -> list[int]:
    h = hex_color.lstrip("#")
    return [int(h[i:i + 2], 16) for i in (0, 2, 4)]


def _enu(north: np.ndarray, east: np.ndarray, alt: np.ndarray | float) -> np.ndarray:
    """``[n], [e], [alt]`` -> (K, 3) ``[east, north, alt]`` map coordinates."""
    north = np.asarray(north, dtype=float)
    return np.column_stack([np.asarray(east, dtype=float), north, np.broadcast_to(alt, north.shape)])


def _horizon_strips(block: Sequence[np.ndarray], alt: np.ndarray) -> np.ndarray | list[np.ndarray]:
    """Map coordinates of predicted paths (``[n, e]`` arrays, one altitude each): one
    (M, K, 3) array when all have K points (rerun converts that in one step instead of
    one strip at a time), else a list of (K_i, 3) arrays."""
    if block and len({h.shape for h in block}) == 1:
        ne = np.stack(block)
        out = np.empty((*ne.shape[:2], 3))
        out[:, :, 0] = ne[:, :, 1]
        out[:, :, 1] = ne[:, :, 0]
        out[:, :, 2] = np.asarray(alt, dtype=float)[:, None]
        return out
    return [_enu(h[:, 0], h[:, 1], a) for h, a in zip(block, alt)]


# --------------------------------------------------------------------------- logging
def log_run(rec: rr.RecordingStream, result: RunResult, *, prefix: str = "", color: str | None = None) -> None:
    """Send one run's entities to ``rec`` (a handful of ``send_columns`` calls, no per-step ``log``).

    Parameters
    ----------
    rec : an open recording stream
    result : the run
    prefix : entity prefix (``"nmpc"`` puts everything under ``nmpc/...``), ``""`` for none
    color : hex colour of the track and series, default :func:`controller_color`
    """
    c = result.columns
    rgb = _rgb(color or controller_color(result.controller))
    t = np.asarray(c["t_s"], dtype=float)
    n = len(t)
    alt_sp = float(result.setpoints.get("alt_m", np.nanmedian(c["alt_m"]) if n else 0.0))

    strips = [_enu(p[:, 0], p[:, 1], alt_sp) for p in sample_path(result.path)]
    if strips:
        rec.log(entity(prefix, "world/path"),
                rr.LineStrips3D(strips, colors=[120, 120, 120], radii=rr.Radius.ui_points(1.5)), static=True)
    if n == 0:
        return

    pos = _enu(c["north_m"], c["east_m"], c["alt_m"])
    ok = np.all(np.isfinite(pos), axis=1)
    pos_times = [sim_time(t[ok])]
    rec.log(entity(prefix, "world/trajectory"),
            rr.Points3D.from_fields(colors=rgb, radii=rr.Radius.ui_points(1.5)), static=True)
    rec.send_columns(entity(prefix, "world/trajectory"), indexes=pos_times,
                     columns=rr.Points3D.columns(positions=pos[ok]))
    rec.log(entity(prefix, "world/aircraft"),
            rr.Points3D.from_fields(colors=rgb, radii=rr.Radius.ui_points(7.0),
                                    labels=result.controller, show_labels=bool(prefix)), static=True)
    rec.send_columns(entity(prefix, "world/aircraft"), indexes=pos_times,
                     columns=rr.Points3D.columns(positions=pos[ok]))

    wind = np.column_stack([c["wind_e_mps"], c["wind_n_mps"], -np.asarray(c["wind_d_mps"])]) * WIND_ARROW_S
    okw = ok & np.all(np.isfinite(wind), axis=1)
    rec.log(entity(prefix, "world/wind"), rr.Arrows3D.from_fields(colors=[220, 40, 40]), static=True)
    rec.send_columns(entity(prefix, "world/wind"), indexes=[sim_time(t[okw])],
                     columns=rr.Arrows3D.columns(origins=pos[okw], vectors=wind[okw]))

    _log_knowledge(rec, result, prefix, rgb, t, pos, okw)

    if len(result.horizons_ne):
        h_t = np.asarray(result.horizons_t_s, dtype=float)
        h_alt = np.interp(h_t, t[ok], pos[ok, 2]) if ok.any() else np.full(h_t.shape, alt_sp)
        rec.log(entity(prefix, "world/nmpc/horizon"),
                rr.LineStrips3D.from_fields(colors=rgb, radii=rr.Radius.ui_points(1.0)), static=True)
        # in blocks, flushed one by one: one call with every horizon of a long run would
        # hold all of them (and rerun's copy) in memory at once
        for i in range(0, len(h_t), HORIZON_BLOCK):
            h_strips = _horizon_strips(result.horizons_ne[i:i + HORIZON_BLOCK], h_alt[i:i + HORIZON_BLOCK])
            rec.send_columns(entity(prefix, "world/nmpc/horizon"), indexes=[sim_time(h_t[i:i + HORIZON_BLOCK])],
                             columns=rr.LineStrips3D.columns(strips=h_strips))
            with contextlib.suppress(RuntimeError):  # a live sink that lags: close_recording reports it
                rec.flush(timeout_sec=FLUSH_TIMEOUT_S)

    _log_lookahead(rec, result, prefix, rgb, t, pos, ok, alt_sp)

    label = f"{prefix} " if prefix else ""
    for path, column, name, lighten in SCALAR_SERIES:
        shade = [round(v + lighten * (255 - v)) for v in rgb]
        _send_scalar(rec, entity(prefix, path), t, c[column], f"{label}{name}", shade)
    chi_t, chi_deg = course_error_deg(t, c["course_err_rad"])
    _send_scalar(rec, entity(prefix, "errors/course_err_deg"), chi_t, chi_deg, f"{label}course error [deg]", rgb,
                 gaps=True)
    lim = float(result.bank_limit_rad)
    span = np.array([t[0], t[-1]])
    for path, value in (("bank/limit_pos_rad", lim), ("bank/limit_neg_rad", -lim)):
        _send_scalar(rec, entity(prefix, path), span, np.full(2, value), f"{label}bank limit", [200, 40, 40])
    for path, key in (("energy/airspeed_setpoint_mps", "airspeed_mps"), ("energy/alt_setpoint_m", "alt_m")):
        if key in result.setpoints:
            _send_scalar(rec, entity(prefix, path), span, np.full(2, float(result.setpoints[key])),
                         f"{label}setpoint", [90, 90, 90])


def _log_lookahead(rec: rr.RecordingStream, result: RunResult, prefix: str, rgb: list[int], t: np.ndarray,
                   pos: np.ndarray, ok: np.ndarray, alt_sp: float) -> None:
    """``world/<controller>/lookahead``: the point guidance steered toward, at the aircraft's altitude."""
    la = np.asarray(result.lookahead, dtype=float).reshape(-1, 3)
    la = la[np.all(np.isfinite(la), axis=1)]
    if not len(la):
        return
    alt = np.interp(la[:, 0], t[ok], pos[ok, 2]) if ok.any() else np.full(len(la), alt_sp)
    path = entity(prefix, f"world/{result.controller}/lookahead")
    rec.log(path, rr.Points3D.from_fields(colors=rgb, radii=rr.Radius.ui_points(4.0)), static=True)
    rec.send_columns(path, indexes=[sim_time(la[:, 0])],
                     columns=rr.Points3D.columns(positions=_enu(la[:, 1], la[:, 2], alt)))


def _log_knowledge(rec: rr.RecordingStream, result: RunResult, prefix: str, rgb: list[int], t: np.ndarray,
                   pos: np.ndarray, okw: np.ndarray) -> None:
    """What guidance knew beside the truth: estimated track, wind arrow, their errors, a label."""
    c = result.columns
    est = _enu(c["est_north_m"], c["est_east_m"], c["alt_m"])
    ok = np.all(np.isfinite(est), axis=1)
    light = [round(v + 0.6 * (255 - v)) for v in rgb]
    rec.log(entity(prefix, "world/estimate"),
            rr.Points3D.from_fields(colors=light, radii=rr.Radius.ui_points(1.0)), static=True)
    rec.send_columns(entity(prefix, "world/estimate"), indexes=[sim_time(t[ok])],
                     columns=rr.Points3D.columns(positions=est[ok]))
    west = np.column_stack([c["est_wind_e_mps"], c["est_wind_n_mps"], np.zeros(len(t))]) * WIND_ARROW_S
    okw = okw & np.all(np.isfinite(west), axis=1)
    rec.log(entity(prefix, "world/wind_estimate"), rr.Arrows3D.from_fields(colors=[240, 160, 30]), static=True)
    rec.send_columns(entity(prefix, "world/wind_estimate"), indexes=[sim_time(t[okw])],
                     columns=rr.Arrows3D.columns(origins=pos[okw], vectors=west[okw]))
    label = f"{prefix} " if prefix else ""
    pos_err, wind_err = estimate_errors(c)
    _send_scalar(rec, entity(prefix, "estimate/pos_err_m"), t, pos_err, f"{label}position error [m]", rgb)
    _send_scalar(rec, entity(prefix, "estimate/wind_err_mps"), t, wind_err, f"{label}wind error [m/s]",
                 [round(v + 0.55 * (255 - v)) for v in rgb])
    rec.log(entity(prefix, "info/knowledge"), rr.TextDocument(knowledge_label(result)), static=True)


def course_error_deg(t: np.ndarray, course_err_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The course error wrapped to [-180, 180) deg, a NaN sample (a gap in rerun's line)
    inserted between two samples where the wrap jumps, so no vertical line joins +180 to
    -180. Returns ``(t, degrees)``; the gap sample's time is the mean of its neighbours'."""
    t = np.asarray(t, dtype=float)
    deg = (np.degrees(np.asarray(course_err_rad, dtype=float)) + 180.0) % 360.0 - 180.0
    jumps = np.flatnonzero(np.abs(np.diff(deg)) > 180.0)
    if not len(jumps):
        return t, deg
    return (np.insert(t, jumps + 1, (t[jumps] + t[jumps + 1]) / 2.0),
            np.insert(deg, jumps + 1, np.nan))


def _send_scalar(rec: rr.RecordingStream, path: str, t: np.ndarray, values: np.ndarray,
                 name: str, rgb: list[int], *, gaps: bool = False) -> None:
    """One scalar series; non-finite samples are left out, or with ``gaps`` sent as NaN
    (the line is broken there)."""
    v = np.asarray(values, dtype=float)
    finite = np.isfinite(v)
    if not finite.any():
        return
    ok = np.isfinite(t) & (np.ones_like(finite) if gaps else finite)
    rec.log(path, rr.SeriesLines(colors=rgb, names=name, widths=1.5), static=True)
    rec.send_columns(path, indexes=[sim_time(t[ok])],
                     columns=rr.Scalars.columns(scalars=v[ok]))


# --------------------------------------------------------------------------- blueprint
#: Horizontal offset of the map's eye to the south of its target, as a fraction of its height
#: (:func:`map_eye`; 0.15: 8.5 degrees off the vertical).
MAP_TILT: float = 0.15
#: Height of a time-series plot in the default layout (two stacked tab groups beside the map
#: in a 1000 px tall window), px: sets the room kept free above the data for the legend.
PLOT_HEIGHT_PX: float = 300.0
#: Height of one legend entry, px (and the legend's margins, :data:`LEGEND_PAD_PX`).
LEGEND_ROW_PX: float = 19.0
LEGEND_PAD_PX: float = 14.0
#: Most of a plot's height the legend room may take.
MAX_LEGEND_FRACTION: float = 0.55


def map_eye(center_en: tuple[float, float], alt_m: float, height_m: float) -> rrb.EyeControls3D:
    """The map's camera: ``height_m`` above ``center_en`` (east, north) looking straight down,
    so the picture is the map of ``summary.png``/``compare.png``: north up, east right.

    rerun's orbit camera cannot look exactly along its up axis (``+z``): the eye is put
    :data:`MAP_TILT` of the height to the south of the target, looking north and down. An
    eye a hair (1 %) off the vertical was taken as on it and drawn turned 180 degrees
    (north down, east left) in rerun's web viewer."""
    cx, cy = center_en
    return rrb.EyeControls3D(position=(cx, cy - MAP_TILT * height_m, alt_m + height_m), look_target=(cx, cy, alt_m),
                             eye_up=(0.0, 0.0, 1.0))


def _map_view(runs: Mapping[str, RunResult]) -> rrb.Spatial3DView:
    """Top-down map over every run's path and track, north up, east right (:func:`map_eye`)."""
    pts = [np.column_stack([r.columns["east_m"], r.columns["north_m"]]) for r in runs.values()]
    pts += [p[:, ::-1] for r in runs.values() for p in sample_path(r.path)]
    xy = np.vstack([np.zeros((0, 2))] + pts)
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if not len(xy):
        xy = np.zeros((1, 2))
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    cx, cy = (lo + hi) / 2.0
    height = max(60.0, 1.3 * float(np.max(hi - lo)))
    alts = [np.asarray(r.columns["alt_m"], dtype=float) for r in runs.values()]
    alt = float(np.nanmedian(np.concatenate(alts))) if sum(a.size for a in alts) else 0.0
    alt = alt if math.isfinite(alt) else 0.0
    prefixes = list(runs)
    upto_cursor = rrb.VisibleTimeRanges(timeline=TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                        end=rrb.TimeRangeBoundary.cursor_relative())
    return rrb.Spatial3DView(
        name="map (top-down, north up)", origin="/",
        contents=[f"+ /{entity(p, 'world')}/**" for p in prefixes],
        eye_controls=map_eye((float(cx), float(cy)), alt, height),
        overrides={"/" + entity(p, "world/trajectory"): upto_cursor for p in prefixes},
    )


@dataclass(frozen=True)
class SeriesView:
    """A time-series view of the default layout: its title, the entities of every run (below
    the prefix) and the entities shown for the first run only (limits and setpoints, the
    same for every run of a scenario; :func:`_series_values` gives what each one plots)."""

    name: str
    paths: tuple[str, ...]
    first_only: tuple[str, ...] = ()


#: The two tab groups of time series beside the map (each tab one plot, half the height).
SERIES_TABS: tuple[tuple[SeriesView, ...], ...] = (
    (SeriesView("cross-track: truth, as guidance knew it [m]", ("errors/xtrack_m", "errors/est_xtrack_m")),
     SeriesView("course error [deg]", ("errors/course_err_deg",)),
     SeriesView("estimate errors [m, m/s]", ("estimate/pos_err_m", "estimate/wind_err_mps"))),
    (SeriesView("bank, bank ref, limits [rad]", ("bank/bank_rad", "bank/bank_ref_rad"),
                ("bank/limit_pos_rad", "bank/limit_neg_rad")),
     SeriesView("airspeed [m/s]", ("energy/airspeed_mps", "energy/airspeed_ref_mps"),
                ("energy/airspeed_setpoint_mps",)),
     SeriesView("altitude [m]", ("energy/alt_m",), ("energy/alt_setpoint_m",)),
     SeriesView("solve time [ms]", ("solver/solve_ms",))),
)


def _series_values(r: RunResult, path: str) -> np.ndarray | None:
    """What the entity ``path`` of run ``r`` plots (None when the run logs nothing there)."""
    c = r.columns
    column = {p: col for p, col, _, _ in SCALAR_SERIES}.get(path)
    if column is not None:
        v = np.asarray(c[column], dtype=float)
    elif path == "errors/course_err_deg":
        v = course_error_deg(c["t_s"], c["course_err_rad"])[1]
    elif path.startswith("estimate/"):
        v = estimate_errors(c)[0 if path.endswith("pos_err_m") else 1]
    elif path.startswith("bank/limit"):
        v = np.array([1.0, -1.0]) * float(r.bank_limit_rad) if len(c["t_s"]) else np.zeros(0)
    elif path == "energy/airspeed_setpoint_mps" and "airspeed_mps" in r.setpoints:
        v = np.array([float(r.setpoints["airspeed_mps"])])
    elif path == "energy/alt_setpoint_m" and "alt_m" in r.setpoints:
        v = np.array([float(r.setpoints["alt_m"])])
    else:
        return None
    return v if np.isfinite(v).any() else None


def legend_room_axis(values: Sequence[np.ndarray], entries: int,
                     plot_height_px: float = PLOT_HEIGHT_PX) -> rrb.ScalarAxis | None:
    """A y range that holds ``values`` in the lower part of the plot and keeps the top free
    for a legend of ``entries`` rows (drawn in the top-right corner), so the legend covers no
    data; None without finite values (rerun then fits the range itself)."""
    v = np.concatenate([np.asarray(a, dtype=float).ravel() for a in values]) if values else np.zeros(0)
    v = v[np.isfinite(v)]
    if not len(v):
        return None
    lo, hi = float(v.min()), float(v.max())
    span = hi - lo if hi > lo else max(1.0, abs(hi)) * 0.1
    bottom, top = lo - 0.05 * span, hi + 0.05 * span
    room = min(MAX_LEGEND_FRACTION, (LEGEND_ROW_PX * entries + LEGEND_PAD_PX) / plot_height_px)
    return rrb.ScalarAxis(range=(bottom, bottom + (top - bottom) / (1.0 - room)))


def _series_view(view: SeriesView, runs: Mapping[str, RunResult]) -> rrb.TimeSeriesView:
    prefixes = list(runs)
    shown = [(p, path) for p in prefixes for path in view.paths] + [(prefixes[0], path) for path in view.first_only]
    data = [(p, path, v) for p, path in shown if (v := _series_values(runs[p], path)) is not None]
    t_end = max((float(r.columns["t_s"][-1]) for r in runs.values() if len(r.columns["t_s"])), default=0.0)
    whole_run = rrb.TimeRange(start=rrb.TimeRangeBoundary.absolute(seconds=0.0),
                              end=rrb.TimeRangeBoundary.absolute(seconds=max(t_end, 1.0)))
    return rrb.TimeSeriesView(name=view.name, origin="/",
                              contents=[f"+ /{entity(p, path)}" for p, path in shown],
                              axis_x=rrb.TimeAxis(view_range=whole_run),
                              axis_y=legend_room_axis([v for _, _, v in data], len(data)),
                              plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop, visible=True))


def _knowledge_views(runs: Mapping[str, RunResult]) -> list[rrb.TextDocumentView]:
    """``info/knowledge`` of each run as a text view (what guidance knew)."""
    return [rrb.TextDocumentView(name=f"{p} guidance knew" if p else "guidance knew", origin="/",
                                 contents=[f"+ /{entity(p, 'info/knowledge')}"]) for p in runs]


def build_blueprint(runs: Mapping[str, RunResult]) -> rrb.Blueprint:
    """Default layout: the top-down map over what guidance knew (a text view per run), beside
    two stacked tab groups of time series (:data:`SERIES_TABS`: cross-track / course error in
    degrees / estimate errors over bank / airspeed / altitude / solve time), each plot half
    the height with its legend in a corner kept free of data (:func:`legend_room_axis`).

    ``runs`` maps entity prefix (``""`` for a single run) -> result."""
    tabs = [rrb.Tabs(*(_series_view(v, runs) for v in group), active_tab=0) for group in SERIES_TABS]
    left = rrb.Vertical(_map_view(runs), rrb.Horizontal(*_knowledge_views(runs)), row_shares=[9.0, 1.0])
    return rrb.Blueprint(rrb.Horizontal(left, rrb.Vertical(*tabs), column_shares=[1.1, 1.0]),
                         collapse_panels=False)


# --------------------------------------------------------------------------- streams
def check_connect_url(url: str) -> str:
    """Return ``url`` if it is a rerun gRPC URL (``rerun[+http[s]]://host:port/proxy``), else raise ValueError."""
    if not url.startswith(_URL_SCHEMES) or not url.rstrip("/").endswith("/proxy"):
        raise ValueError(f"--connect URL {url!r} must look like {DEFAULT_CONNECT_URL}")
    return url


def url_is_reachable(url: str, timeout_s: float = 1.0) -> bool:
    """True if something accepts TCP connections at the URL's host and port (True when the
    URL names no port: then rerun decides)."""
    parts = urlsplit(url)
    if parts.hostname is None or parts.port is None:
        return True
    try:
        socket.create_connection((parts.hostname, parts.port), timeout=timeout_s).close()
    except OSError:
        return False
    return True


def rerun_executable() -> str:
    """Path of the ``rerun`` binary shipped with rerun-sdk (``rerun_cli``), else ``rerun`` on PATH.

    The binary itself, not the Python wrapper script, so a spawned process is the viewer."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin is not None:
        exe = Path(spec.origin).parent / "rerun"
        if exe.is_file():
            return str(exe)
    return shutil.which("rerun") or "rerun"


def spawn_viewer(port: int = DEFAULT_VIEWER_PORT, *, executable_path: str | None = None) -> str:
    """Start a rerun viewer listening on loopback only (``--bind 127.0.0.1``) and return its URL.

    If a viewer already listens on ``port`` it is reused. ``executable_path`` defaults to
    :func:`rerun_executable`. The tests never start the real viewer (it needs a display)."""
    import rerun_bindings

    rerun_bindings.spawn(port=port, executable_path=executable_path or rerun_executable(),
                         extra_args=["--bind", LOOPBACK], extra_env=[("RERUN_APP_ONLY", "true")])
    return f"rerun+http://{LOOPBACK}:{port}/proxy"


def open_recording(rrd_path: str | Path | None, blueprint: rrb.Blueprint, *, recording_id: str | None = None,
                   spawn: bool = False, connect_url: str | None = None,
                   viewer_port: int = DEFAULT_VIEWER_PORT, viewer_executable: str | None = None,
                   name: str | None = None) -> rr.RecordingStream | None:
    """A recording stream with every requested sink attached (file, spawned viewer, server).

    A ``connect_url`` where nothing listens is skipped with a warning (the file is still
    written); None is returned when that leaves no sink. Raises ValueError when no sink is
    requested or the connect URL is malformed."""
    sinks: list[rr.FileSink | rr.GrpcSink] = []
    if rrd_path is not None:
        sinks.append(rr.FileSink(str(rrd_path)))
    if connect_url is not None:
        if url_is_reachable(check_connect_url(connect_url)):
            sinks.append(rr.GrpcSink(connect_url))
        else:
            log.warning("rerun live stream: nothing listens at %s; not streaming (start a viewer with "
                        "`rerun --bind 127.0.0.1`)", connect_url)
    if spawn:
        url = spawn_viewer(viewer_port, executable_path=viewer_executable)
        if connect_url != url:
            sinks.append(rr.GrpcSink(url))
    if rrd_path is None and not spawn and connect_url is None:
        raise ValueError("open_recording needs an rrd path, spawn or connect_url")
    if not sinks:
        return None
    rec = rr.RecordingStream(APP_ID, recording_id=recording_id or uuid.uuid4().hex)
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    if name:
        rec.send_recording_name(name)
    rec.log("/", rr.ViewCoordinates.RFU, static=True)
    return rec


def close_recording(rec: rr.RecordingStream, timeout_s: float = FLUSH_TIMEOUT_S) -> None:
    """Flush every sink and close them; the ``.rrd`` gets its footer. A live sink that
    cannot be reached is reported as a warning (the file is still complete)."""
    try:
        rec.flush(timeout_sec=timeout_s)
    except RuntimeError as e:
        log.warning("rerun live stream did not take all data: %s", e)
    rec.disconnect()


def record_runs(runs: Mapping[str, RunResult], rrd_path: str | Path | None, *, spawn: bool = False,
                connect_url: str | None = None, recording_id: str | None = None,
                viewer_executable: str | None = None) -> Path | None:
    """Record several runs into one recording, each under its prefix (the mapping's keys;
    ``""`` for a single run without prefix). Returns the ``.rrd`` path (or None)."""
    if not runs:
        raise ValueError("record_runs needs at least one run")
    first = next(iter(runs.values()))
    name = f"{first.scenario_name}: " + " vs ".join(r.controller for r in runs.values())
    if rrd_path is not None and not spawn and connect_url is None and not _room_for_file_sink(Path(rrd_path)):
        _record_to_file(runs, Path(rrd_path), recording_id=recording_id, name=name)
        return Path(rrd_path)
    with ExitStack() as stack:
        # the file is written under a temporary name and moved into place once closed
        tmp = None if rrd_path is None else stack.enter_context(atomic_path(rrd_path))
        rec = open_recording(tmp, build_blueprint(runs), recording_id=recording_id, spawn=spawn,
                             connect_url=connect_url, viewer_executable=viewer_executable, name=name)
        if rec is None:
            return None
        try:
            for i, (prefix, r) in enumerate(runs.items()):
                log_run(rec, r, prefix=prefix, color=controller_color(r.controller, i))
        finally:
            close_recording(rec)
    return None if rrd_path is None else Path(rrd_path)


#: Free space, bytes, on the file system of a ``.rrd`` above which rerun's own file sink writes
#: it (streaming: the memory of a long run's recording stays flat); below it the recording is
#: encoded in memory and written by :func:`_record_to_file`, so that a disk that fills during
#: the write is an error naming the file rather than a hang. A recording is about 1.7 MB per
#: two minutes of flight (``benchmarks/bench_logging.py``): this is hundreds of recordings.
FILE_SINK_MIN_FREE_BYTES: int = 1 << 30


def _room_for_file_sink(rrd_path: Path) -> bool:
    """Whether the file system that will hold ``rrd_path`` has :data:`FILE_SINK_MIN_FREE_BYTES` free."""
    folder = rrd_path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize >= FILE_SINK_MIN_FREE_BYTES


def _record_to_file(runs: Mapping[str, RunResult], rrd_path: Path, *, recording_id: str | None, name: str) -> None:
    """The ``.rrd`` file alone: rerun encodes into its binary stream, and the bytes are
    written here once the recording is closed (atomically, :func:`harness.atomic.atomic_path`).

    rerun's own file sink only logs a failed write and then never finishes closing (a full
    disk left ``harness run`` waiting for ever); written here, a full disk is an ``OSError``
    of this write, naming the file (:class:`harness.atomic.OutputWriteError`). The encoded
    recording is held in memory until then (rerun 0.41 writes a corrupt file when its binary
    stream is read before it is closed), about the size of the ``.rrd``: :func:`record_runs`
    uses it when the disk has less than :data:`FILE_SINK_MIN_FREE_BYTES` free, rerun's
    streaming file sink otherwise."""
    rec = rr.RecordingStream(APP_ID, recording_id=recording_id or uuid.uuid4().hex)
    stream = rec.binary_stream()
    try:
        # active as well as default: the recording store comes first in the stream, and a viewer
        # that saw it before the blueprint would otherwise keep its own heuristic layout
        rec.send_blueprint(build_blueprint(runs), make_active=True, make_default=True)
        rec.send_recording_name(name)
        rec.log("/", rr.ViewCoordinates.RFU, static=True)
        for i, (prefix, r) in enumerate(runs.items()):
            log_run(rec, r, prefix=prefix, color=controller_color(r.controller, i))
    finally:
        rec.disconnect()
    data = stream.read(flush=False) or b""
    with atomic_path(rrd_path) as tmp, tmp.open("wb") as f:
        f.write(data)


def record_run(result: RunResult, rrd_path: str | Path | None, *, spawn: bool = False,
               connect_url: str | None = None, recording_id: str | None = None) -> Path | None:
    """Record one run without prefix (``run.rrd``); see :func:`record_runs`."""
    return record_runs({"": result}, rrd_path, spawn=spawn, connect_url=connect_url, recording_id=recording_id)


def record_comparison(results: Mapping[str, RunResult], rrd_path: str | Path | None, *, spawn: bool = False,
                      connect_url: str | None = None) -> Path | None:
    """Record several controllers' runs in one recording (``compare.rrd``), each under
    its controller name (``nmpc/...``, ``l1/...``)."""
    return record_runs(dict(results), rrd_path, spawn=spawn, connect_url=connect_url)

"""Figures of a run and of a comparison (``harness/plots.py``): what the pixels and the
axes hold, that a figure does not depend on the one drawn before it, decimation, PNG."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from PIL import Image

import harness.plots as plots
from harness.metrics import compute_metrics
from harness.plots import (
    ALT_COLOR,
    DPI,
    SUMMARY_SIZE_IN,
    controller_color,
    decimate,
    plot_comparison,
    plot_summary,
    summary_pixels,
    write_pixels,
)

from test_metrics import circle_run

W, H = (round(v * DPI) for v in SUMMARY_SIZE_IN)


def _rgb(color: str) -> np.ndarray:
    from matplotlib.colors import to_rgb

    return np.array([round(255 * v) for v in to_rgb(color)])


def _near(a: np.ndarray, color: str, tol: int = 30) -> np.ndarray:
    return np.all(np.abs(a.astype(int) - _rgb(color)) < tol, axis=2)


def _tinted(a: np.ndarray, color: str) -> np.ndarray:
    """Pixels that are ``color`` blended on white with at least 30 % coverage (an
    antialiased 1-pixel line at a fractional position is two rows of about half cover)."""
    d = 255.0 - _rgb(color)
    v = 255.0 - a.astype(float)
    alpha = v @ d / (d @ d)
    return (alpha > 0.3) & (np.linalg.norm(v - alpha[..., None] * d, axis=2) < 25.0)


def _ink(a: np.ndarray) -> np.ndarray:
    """Pixels that are not white."""
    return np.any(a[:, :, :3] < 200, axis=2)


def _fresh_thread_axes() -> None:
    """Forget this thread's reusable run figures (the next figure builds them anew)."""
    plots._THREAD.__dict__.clear()


def test_summary_png_size_metadata_and_every_panel(tmp_path) -> None:
    res = circle_run()
    path = plot_summary(res, compute_metrics(res), tmp_path / "summary.png")
    with Image.open(path) as im:
        assert im.format == "PNG" and im.mode == "RGB" and im.size == (W, H)
        assert im.info["dpi"] == pytest.approx((DPI, DPI), abs=0.01)
        assert im.info["Software"] == plots.PNG_SOFTWARE
        a = np.asarray(im)
    run = _near(a, controller_color(res.controller))
    left, right = run[:, : W // 2], run[:, W // 2:]
    assert left.sum() > 500  # the track on the map
    upper, middle, lower = np.array_split(np.arange(H)[60:-60], 3)
    assert right[upper].sum() > 100 and right[middle].sum() > 100  # cross-track, bank
    purple = _near(a, ALT_COLOR)
    assert purple[lower, W // 2:].sum() > 200  # altitude on the lowest panel (over the airspeed)
    assert _ink(a[:40]).sum() > 500  # the title line


def test_summary_axes_hold_the_runs_data_and_metrics() -> None:
    """Read the panels back: the lines drawn are the run's columns, the titles its metrics."""
    res = circle_run()
    metrics = compute_metrics(res)
    summary_pixels(res, metrics)
    ra = plots._THREAD.__dict__["summary"]
    track = [ln for ln in ra.map.lines if ln.get_label() == f"{res.controller} track"]
    assert len(track) == 1
    np.testing.assert_array_equal(track[0].get_xdata(), res.columns["east_m"])
    np.testing.assert_array_equal(track[0].get_ydata(), res.columns["north_m"])
    assert f"{metrics['xtrack_rms_settled_m']:.2f} m" in ra.top.get_title()
    bank = {ln.get_label(): ln for ln in ra.mid.lines}
    np.testing.assert_allclose(bank[f"{res.controller} bank_ref"].get_ydata(), np.degrees(res.columns["bank_ref_rad"]))
    limits = sorted(ln.get_ydata()[0] for ln in ra.mid.lines if ln.get_linestyle() == ":")
    assert limits == pytest.approx([-math.degrees(res.bank_limit_rad), math.degrees(res.bank_limit_rad)])
    lo, hi = ra.alt.get_ylim()
    assert lo <= np.min(res.columns["alt_m"]) and np.max(res.columns["alt_m"]) <= hi
    assert ra.fig.get_suptitle().startswith(f"{res.scenario_name} / {res.controller} / ")


def test_a_summary_does_not_depend_on_the_figure_drawn_before() -> None:
    """The axes are reused per thread: run A after run B is pixel-identical to run A drawn
    on new axes."""
    a_run = circle_run(duration_s=30.0)
    b_run = circle_run(duration_s=60.0, offset_before_m=40.0, controller="l1", horizons=False,
                       bank_limit_rad=math.radians(25.0))
    a_m, b_m = compute_metrics(a_run), compute_metrics(b_run)
    _fresh_thread_axes()
    fresh = summary_pixels(a_run, a_m)
    after_b = (summary_pixels(b_run, b_m), summary_pixels(a_run, a_m))[1]
    assert not np.array_equal(summary_pixels(b_run, b_m), fresh)
    np.testing.assert_array_equal(after_b, fresh)


def test_summaries_drawn_in_threads_equal_the_serial_one() -> None:
    res = circle_run(duration_s=10.0)
    metrics = compute_metrics(res)
    serial = summary_pixels(res, metrics)
    with ThreadPoolExecutor(max_workers=3) as pool:
        drawn = list(pool.map(lambda _: summary_pixels(res, metrics), range(3)))
    for got in drawn:
        np.testing.assert_array_equal(got, serial)


def test_axis_labels_sit_where_matplotlib_would_put_them(monkeypatch) -> None:
    """The fixed label placement (advance widths) agrees with matplotlib's own, which lays
    out every tick label again at draw time, within 3 pixels."""
    res = circle_run()
    metrics = compute_metrics(res)

    def label_boxes() -> dict:
        _fresh_thread_axes()
        summary_pixels(res, metrics)
        ra = plots._THREAD.__dict__["summary"]
        renderer = ra.fig.canvas.get_renderer()
        return {(i, n): a.label.get_window_extent(renderer) for i, ax in enumerate(ra.axes)
                for n, a in (("x", ax.xaxis), ("y", ax.yaxis)) if a.get_visible() and a.label.get_text()}

    ours = label_boxes()
    monkeypatch.setattr(plots, "_place_axis_labels", lambda ax: None)
    theirs = label_boxes()
    _fresh_thread_axes()
    assert set(ours) == set(theirs) and len(ours) >= 7
    for k, box in ours.items():
        assert box.x0 == pytest.approx(theirs[k].x0, abs=3.0) and box.y0 == pytest.approx(theirs[k].y0, abs=3.0), k


def test_compare_png_shows_every_controller(tmp_path) -> None:
    runs = {"nmpc": circle_run(controller="nmpc"), "l1": circle_run(controller="l1", phase_rad=1.0, horizons=False,
                                                                offset_after_m=5.0, bank_wiggle_rad=0.08,
                                                                airspeed_bias_mps=1.5)}
    path = plot_comparison(runs, tmp_path / "compare.png")
    with Image.open(path) as im:
        assert im.size == (W, H)
        a = np.asarray(im.convert("RGB"))
    for name in runs:
        hit = _tinted(a, controller_color(name))
        assert hit[:, : W // 2].sum() > 300, name  # its track on the map
        lower = slice(2 * H // 3, H - 60)  # the airspeeds differ: both lines show there
        assert hit[lower, W // 2:].sum() > 300, name
    with pytest.raises(ValueError, match="at least one run"):
        plot_comparison({}, tmp_path / "none.png")


def test_decimate_keeps_what_each_pixel_column_shows() -> None:
    t = np.linspace(0.0, 100.0, 20001)
    y = np.sin(t) + 0.01 * np.cos(37.0 * t)
    y[5000] = 9.0  # a one-sample spike
    y[12000:12010] = np.nan  # a gap
    xd, yd = decimate(t, y, 400)
    assert xd.size <= 4 * 400 + 40 and xd.size < t.size / 10
    assert np.all(np.diff(xd) > 0)  # a subsequence, in time order
    assert np.nanmax(yd) == 9.0 and np.nanmin(yd) == np.nanmin(y)
    assert np.isnan(yd).sum() == 10
    cols = np.minimum((t / 100.0 * 400).astype(int), 399)
    kept_cols = np.minimum((xd / 100.0 * 400).astype(int), 399)
    finite = np.isfinite(y)
    for c in (0, 57, 200, 399):  # every column keeps its own extremes
        sel = (kept_cols == c) & np.isfinite(yd)
        assert yd[sel].max() == y[(cols == c) & finite].max() and yd[sel].min() == y[(cols == c) & finite].min()
    few = np.arange(50.0)
    assert decimate(few, few, 400)[0] is not None and decimate(few, few, 400)[0].size == 50


def test_decimated_series_draw_the_same_picture(tmp_path) -> None:
    """A series with 18 samples per pixel column, drawn whole and decimated to an eighth:
    the same picture (antialiased edges shift by a few levels; halving the samples moves
    them as much)."""
    t = np.linspace(0.0, 60.0, 12000)
    y = np.sin(0.7 * t) + 0.2 * np.sin(11.0 * t)
    pics = []
    xd, yd = decimate(t, y, 660)  # the axes' width, pixels
    assert xd.size < t.size / 7
    for xs, ys in ((t, y), (xd, yd)):
        fig = plots.new_figure(6.0, 3.0)
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_axis_off()
        ax.plot(xs, ys, color="k", lw=1.0)
        ax.set_xlim(0.0, 60.0)
        ax.set_ylim(-1.5, 1.5)
        pics.append(plots.render(fig)[:, :, 0].astype(int))
    ink = (pics[0] < 128).sum()
    diff = np.abs(pics[0] - pics[1])
    assert ink > 2000
    assert (diff > 64).sum() < 0.001 * ink  # no stroke moved or vanished
    assert diff.mean() < 1.5


def test_write_pixels_reads_back_exactly(tmp_path) -> None:
    rng = np.random.default_rng(1)
    px = rng.integers(0, 256, size=(37, 53, 3), dtype=np.uint8)
    path = write_pixels(px, tmp_path / "x.png", dpi=72)
    with Image.open(path) as im:
        assert im.size == (53, 37) and im.info["dpi"] == pytest.approx((72, 72), abs=0.01)
        np.testing.assert_array_equal(np.asarray(im), px)


def test_wind_text_says_where_the_wind_comes_from() -> None:
    assert plots.wind_text(-4.0, 0.0) == "from N (0 deg) 4.0 m/s"  # blowing toward the south
    assert plots.wind_text(0.0, -9.0) == "from E (90 deg) 9.0 m/s"
    assert plots.wind_text(0.0, 0.0) == "calm"


def test_a_changing_wind_is_drawn_per_phase_and_its_changes_marked_on_the_time_panels() -> None:
    """issue 22: 4 m/s from the north then 9 m/s from the east was one unlabelled arrow of the
    mean, 5.3 m/s toward the south-west."""
    r = circle_run(duration_s=30.0)
    r.extras["wind_phases"] = ((0.0, -4.0, 0.0), (12.0, 0.0, -9.0))
    r.extras["wind_events_s"] = (12.0, 20.0)
    summary_pixels(r, compute_metrics(r))
    ra = plots._THREAD.__dict__["summary"]
    texts = [t.get_text() for t in ra.map.texts]
    assert "t >= 0 s: wind from N (0 deg) 4.0 m/s" in texts
    assert "t >= 12 s: wind from E (90 deg) 9.0 m/s" in texts
    arrows = [a for a in ra.map.texts if hasattr(a, "xyann")]
    (dx0, dy0), (dx1, dy1) = [np.subtract(a.xy, a.xyann) for a in arrows]
    assert dy0 < 0 and abs(dx0) < 1e-9  # toward the south
    assert dx1 < 0 and abs(dy1) < 1e-9  # toward the west
    for ax in (ra.top, ra.mid, ra.low):
        xs = sorted(ln.get_xdata()[0] for ln in ax.lines if ln.get_linestyle() == "-.")
        assert xs == [12.0, 20.0]


def test_a_steady_wind_is_one_labelled_arrow(tmp_path) -> None:
    r = circle_run(duration_s=30.0)
    r.extras["wind_phases"] = ((0.0, 0.0, -3.0),)
    plot_comparison({"nmpc": r, "l1": circle_run(duration_s=30.0, controller="l1")}, tmp_path / "c.png")
    ra = plots._THREAD.__dict__["compare"]
    assert [t.get_text() for t in ra.map.texts] == ["", "wind from E (90 deg) 3.0 m/s"]
    assert not [ln for ln in ra.top.lines if ln.get_linestyle() == "-."]

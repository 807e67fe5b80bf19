"""Figures of a run (``harness/plots.py``): ``summary.png`` shows every panel, in any thread."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from PIL import Image

from harness.metrics import compute_metrics
from harness.plots import DPI, SUMMARY_SIZE_IN, controller_color, plot_summary, summary_chart

from test_metrics import circle_run


def _ink(a: np.ndarray) -> np.ndarray:
    """Pixels that are not white."""
    return np.any(a[:, :, :3] < 200, axis=2)


def test_summary_png_shows_every_panel(tmp_path) -> None:
    res = circle_run()
    path = plot_summary(res, compute_metrics(res), tmp_path / "summary.png")
    with Image.open(path) as im:
        a = np.asarray(im.convert("RGB"))
    w, h = (round(v * DPI) for v in SUMMARY_SIZE_IN)
    assert a.shape == (h, w, 3)
    rgb = np.array([int(controller_color(res.controller)[i:i + 2], 16) for i in (1, 3, 5)])
    run = np.all(np.abs(a.astype(int) - rgb) < 30, axis=2)
    left, right = run[:, : w // 2], run[:, w // 2:]
    assert left.sum() > 500  # the track on the map
    upper, middle, lower = np.array_split(np.arange(h)[60:-60], 3)
    assert right[upper].sum() > 100 and right[middle].sum() > 100  # cross-track, bank
    purple = (a[:, :, 0] > 120) & (a[:, :, 1] < 130) & (a[:, :, 2] > 160)  # tab:purple, 148/103/189
    assert purple[lower, w // 2:].sum() > 200  # altitude on the lowest panel (over the airspeed)
    assert _ink(a[:40]).sum() > 500  # the title line


def test_summary_charts_drawn_in_threads_equal_the_serial_one() -> None:
    """Fonts are cached per thread: charts drawn at once in worker threads are pixel-identical."""
    res = circle_run(duration_s=10.0)
    metrics = compute_metrics(res)
    serial = summary_chart(res, metrics).pixels().copy()
    with ThreadPoolExecutor(max_workers=3) as pool:
        charts = list(pool.map(lambda _: summary_chart(res, metrics).pixels().copy(), range(3)))
    for got in charts:
        np.testing.assert_array_equal(got, serial)

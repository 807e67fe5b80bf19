"""Charts on the Agg renderer (``harness/chart.py``): layout, ticks, lines, text, legend."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from harness.chart import Chart, LegendEntry, data_limits, tick_labels


def _ink(a: np.ndarray) -> np.ndarray:
    """Pixels that are not white."""
    return np.any(a[:, :, :3] < 200, axis=2)


def test_tick_labels_use_the_fewest_decimals_and_a_real_minus() -> None:
    assert tick_labels([-20.0, 0.0, 20.0]) == ["\u221220", "0", "20"]
    assert tick_labels([13.5, 14.0, 14.5]) == ["13.5", "14.0", "14.5"]
    assert tick_labels([-0.0, 0.25]) == ["0.00", "0.25"]


def test_data_limits_ignore_nan_and_widen_flat_data() -> None:
    assert data_limits(np.array([0.0, 10.0, np.nan])) == pytest.approx((-0.5, 10.5))
    lo, hi = data_limits(np.array([14.0, 14.0]))
    assert lo < 14.0 < hi
    assert data_limits(np.array([np.nan])) == (-1.0, 1.0)


def test_grid_cells_match_matplotlibs_gridspec() -> None:
    grid = {"left": 0.06, "right": 0.94, "bottom": 0.07, "top": 0.92, "wspace": 0.22, "hspace": 0.28}
    cells = Chart(13, 8, 50).grid(3, 2, width_ratios=(1.1, 1.0), **grid)
    fig = Figure(figsize=(13, 8))
    gs = fig.add_gridspec(3, 2, width_ratios=(1.1, 1.0), **grid)
    for i in range(3):
        for j in range(2):
            assert cells[i][j] == pytest.approx(tuple(gs[i, j].get_position(fig).bounds), abs=1e-12)


def test_lines_land_where_the_data_says_and_text_is_drawn() -> None:
    chart = Chart(4, 3, 100)
    p = chart.panel(0.1, 0.1, 0.8, 0.8, (0.0, 10.0), (0.0, 10.0))
    p.line(np.array([0.0, 10.0]), np.array([5.0, 5.0]), "#ff0000", lw=2.0)
    chart.text(200, 40, "label", size=10, ha="center", va="center")
    chart.text(20, 150, "rotated", size=10, ha="center", va="bottom", rotation=90.0)
    a = chart.pixels()
    assert a.shape == (300, 400, 4)
    row = 300 - 1 - 150  # y = 5 is half-way up the panel: pixel row 150 from the bottom
    red = (a[:, :, 0] > 200) & (a[:, :, 1] < 80) & (a[:, :, 2] < 80)
    rows = np.nonzero(red[:, 200])[0]
    assert rows.size and abs(rows.mean() - row) <= 1.5
    ink = _ink(a)
    ys, xs = np.nonzero(ink[250:275, 150:250])  # the horizontal label around (200, 40) from the bottom
    assert xs.size > 50 and 20 < xs.max() - xs.min() < 80 and ys.max() - ys.min() < 16
    ys, xs = np.nonzero(ink[100:200, 0:20])  # the rotated one: tall and narrow, left of x = 20
    assert ys.size > 50 and ys.max() - ys.min() > 3 * (xs.max() - xs.min())
    with pytest.raises(ValueError, match="rotation"):
        chart.text(0, 0, "x", rotation=45.0)


def test_equal_panels_keep_metres_square() -> None:
    p = Chart(6, 3, 100).panel(0.0, 0.0, 1.0, 1.0, (0.0, 10.0), (0.0, 10.0), equal=True)
    (x0, y0), (x1, y1) = p.px(np.array([0.0, 10.0]), np.array([0.0, 10.0]))
    assert x1 - x0 == pytest.approx(y1 - y0)
    assert p.xlim[0] < 0.0 and p.xlim[1] > 10.0 and p.ylim == pytest.approx((0.0, 10.0))


def test_legend_samples_and_labels() -> None:
    chart = Chart(4, 3, 100)
    p = chart.panel(0.1, 0.1, 0.8, 0.8, (0.0, 1.0), (0.0, 1.0))
    p.legend([LegendEntry("a", "#00ff00"), LegendEntry("b", "k", ":")])
    a = chart.pixels()
    green = (a[:, :, 1] > 200) & (a[:, :, 0] < 80) & (a[:, :, 2] < 80)
    ys, xs = np.nonzero(green)
    assert ys.size and ys.max() < 0.3 * 300 and xs.min() > 0.5 * 400  # upper right

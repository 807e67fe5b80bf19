"""Estimation beside the plant: the navigation filter and the wind estimator turn the
simulated sensors into what guidance is given (docs/sensors-and-estimation.md).
Guidance never imports this package.

The filters are imported on first use of their names here (they import numba, which
commands that never estimate, ``harness list``, need not load)."""

from __future__ import annotations

from typing import Any

__all__ = ["NavEstimate", "NavigationFilter", "WindEstimate", "WindEstimator"]


def __getattr__(name: str) -> Any:
    if name in ("NavEstimate", "NavigationFilter"):
        from harness.estimation import navigation

        return getattr(navigation, name)
    if name in ("WindEstimate", "WindEstimator"):
        from harness.estimation import wind

        return getattr(wind, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

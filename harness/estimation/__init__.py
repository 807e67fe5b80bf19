"""Estimation beside the plant: the navigation filter and the wind estimator turn the
simulated sensors into what guidance is given (docs/sensors-and-estimation.md).
Guidance never imports this package."""

from harness.estimation.navigation import NavEstimate, NavigationFilter
from harness.estimation.wind import WindEstimate, WindEstimator

__all__ = ["NavEstimate", "NavigationFilter", "WindEstimate", "WindEstimator"]

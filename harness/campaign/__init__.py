"""Campaigns: many runs across base scenarios, controllers, a grid and/or random draws over
any dotted scenario key, and seeds, with statistics (``harness sweep``, docs/campaigns.md).

- :mod:`harness.campaign.spec`: the campaign file (schema, validation) and its expansion
  into resolved runs, every combination validated against the scenario schema up front.
- :mod:`harness.campaign.execute`: one run (the same pure function of the resolved
  scenario as ``harness run``), local process and Dask distributed backends, the streamed
  ``runs.csv``, resume, interruption.
- :mod:`harness.campaign.table`: the column layout and dtypes of ``runs.csv``/``runs.parquet``.
- :mod:`harness.campaign.stats`: per-group statistics and paired controller comparisons.
- :mod:`harness.campaign.figures`: metric-vs-key plots, polar maps, box plots.
- :mod:`harness.campaign.tune`: the baseline tuning (a campaign over period x damping, its
  objective, choice and outputs; docs/tuning.md).
- :mod:`harness.campaign.cli`: ``harness sweep`` and ``harness tune``.
"""

from harness.resources import CAMPAIGN_ROOT

__all__ = ["CAMPAIGN_ROOT"]

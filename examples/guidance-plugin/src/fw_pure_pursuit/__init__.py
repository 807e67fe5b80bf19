"""Pure-pursuit lateral guidance as a guidance-law plug-in of the fw-nmpc-harness.

Registered through the entry point ``pure_pursuit = "fw_pure_pursuit:LAW"`` of the group
``fw_nmpc_harness.guidance``: once this package is installed beside the harness,
``harness run SCENARIO --controller pure_pursuit`` flies it and the scenario keys
``guidance.pure_pursuit.*`` (:class:`PurePursuitSettings`) appear in ``harness schema``.
Nothing here is imported before the harness asks for the law's settings or factory.
"""

from __future__ import annotations

from pathlib import Path

from controllers.registry import GuidanceLaw


def _factory(scn):
    from fw_pure_pursuit.law import PurePursuitGuidance

    return PurePursuitGuidance.from_scenario(scn)


#: The law as the harness registers it.
LAW = GuidanceLaw(
    name="pure_pursuit",
    factory=_factory,
    settings="fw_pure_pursuit.law:PurePursuitSettings",
    tunable=("lookahead_m", "gain"),
    color="#9467bd",
    description="pure pursuit of a point a lookahead distance ahead on the path",
    tune_campaign=str(Path(__file__).with_name("tune_pure_pursuit.yaml")),
)

__all__ = ["LAW"]

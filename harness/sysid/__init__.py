"""Closed-loop roll identification ``mu_r -> mu`` from 2-1-1 manoeuvres.

:func:`identify` flies the plan through an injectable flyer and fits ARX orders and the
continuous ``b0 / (s^2 + a1 s + a0)`` model the NMPC uses; :func:`write_report` writes
``roll_model.yaml``, ``sysid.md``, ``sysid.png`` and ``sysid.rrd``.
"""

from harness.sysid.arx import (
    ArxModel,
    OrderRow,
    RollData,
    RollModelFit,
    arx2_to_continuous,
    fit_arx,
    fit_arx_iv,
    fit_roll_model,
    nrmse_fit_percent,
    order_grid,
    select_order,
    simulate_arx,
    simulate_roll_model,
)
from harness.sysid.experiment import (
    BankFlyer,
    Experiment,
    Manoeuvre,
    SysidResult,
    SysidSettings,
    TwoOneOne,
    identify,
    identify_experiments,
    manoeuvre_plan,
    two_one_one,
)
from harness.sysid.report import roll_model_document, write_report, write_roll_model_yaml

__all__ = [
    "ArxModel", "OrderRow", "RollData", "RollModelFit", "arx2_to_continuous", "fit_arx", "fit_arx_iv",
    "fit_roll_model", "nrmse_fit_percent", "order_grid", "select_order", "simulate_arx",
    "simulate_roll_model", "BankFlyer", "Experiment", "Manoeuvre", "SysidResult", "SysidSettings",
    "TwoOneOne", "identify", "identify_experiments", "manoeuvre_plan", "two_one_one",
    "roll_model_document", "write_report", "write_roll_model_yaml",
]

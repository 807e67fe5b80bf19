"""Run metrics (``docs/metrics.md``), computed from a finished :class:`~harness.runlog.RunResult`.

Everything is derived from ``result.columns`` (the rows of ``timeseries.csv``) and a few
scalars of the result, with plain numpy, so recomputing from the CSV gives the same numbers.

Conventions
-----------
- Statistics use the finite samples of a column only (NaN rows, e.g. ``xtrack_m`` with no
  mission or ``solve_ms`` on a step without a solve, are skipped).
- A statistic with no samples (an empty settled window on a run shorter than ``settle_s``,
  a run without a mission) is ``0.0`` and its key is listed in ``metrics["no_data"]``, so
  ``metrics.json`` stays valid JSON with numbers where the contract asks for numbers.
- ``solve_ms`` values are ``null`` when no guidance call reported a solve time
  (``solve_ms["count"] == 0``).
- ``realtime_factor`` is ``sim_duration_s / wall_time_s``, ``0.0`` when the wall time is unknown.
- Angles are reported in degrees (``*_deg``), distances in metres, speeds in m/s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from harness.runlog import RunResult

#: Tolerance added to the bank limit before a bank reference counts as a violation, rad.
BANK_LIMIT_TOL_RAD: float = 1e-9


def _finite(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return x[np.isfinite(x)]


def _rms(x: np.ndarray) -> float | None:
    v = _finite(x)
    return float(np.sqrt(np.mean(v * v))) if v.size else None


def _max_abs(x: np.ndarray) -> float | None:
    v = _finite(x)
    return float(np.max(np.abs(v))) if v.size else None


def _mean_abs_step(x: np.ndarray) -> float | None:
    """Mean ``|x[k+1] - x[k]|`` over consecutive rows where both are finite."""
    d = np.diff(np.asarray(x, dtype=float))
    return _mean(np.abs(d))


def _mean(x: np.ndarray) -> float | None:
    v = _finite(x)
    return float(np.mean(v)) if v.size else None


def solve_time_stats(solve_ms: np.ndarray) -> dict[str, Any]:
    """``{mean, p50, p99, max, count}`` of the finite solve times (ms); ``None`` values when empty."""
    v = _finite(solve_ms)
    if not v.size:
        return {"mean": None, "p50": None, "p99": None, "max": None, "count": 0}
    return {
        "mean": float(np.mean(v)),
        "p50": float(np.percentile(v, 50)),
        "p99": float(np.percentile(v, 99)),
        "max": float(np.max(v)),
        "count": int(v.size),
    }


def _setpoint(result: RunResult, key: str) -> float:
    try:
        return float(result.setpoints[key])
    except KeyError:
        raise ValueError(f"RunResult.setpoints lacks {key!r} (needed for the *_err_rms metrics)") from None


def estimate_errors(columns: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Per row, how far what guidance knew was from the truth: horizontal position error, m,
    and horizontal wind error, m/s (from the CSV's ``est_*`` and true columns)."""
    c = columns
    pos_err = np.hypot(c["est_north_m"] - c["north_m"], c["est_east_m"] - c["east_m"])
    wind_err = np.hypot(c["est_wind_n_mps"] - c["wind_n_mps"], c["est_wind_e_mps"] - c["wind_e_mps"])
    return pos_err, wind_err


def compute_metrics(result: RunResult) -> dict[str, Any]:
    """The metrics of one run (``docs/metrics.md``) (JSON-ready: Python ``int``/``float``/``bool``/``str``/``None``).

    Parameters
    ----------
    result : the finished (or failed) run; ``result.setpoints`` must hold ``airspeed_mps``
        and ``alt_m``.

    Returns
    -------
    dict
        Every key of ``docs/metrics.md``, among them ``rows``, ``settle_s``, ``settled_rows``,
        ``bank_limit_deg``, ``bank_ref_rms_deg``, ``bank_rms_deg``, ``course_err_rms_settled_deg``,
        ``horizons``, ``no_data`` (keys whose statistic had no samples and reads 0.0).
        Cross-track errors are unsigned magnitudes (rms, max of ``|e_t|``) in metres.
    """
    c = result.columns
    t = np.asarray(c["t_s"], dtype=float)
    settled = t >= result.settle_s
    deg = math.degrees
    bank_ref = np.asarray(c["bank_ref_rad"], dtype=float)
    alt_err = np.asarray(c["alt_m"], dtype=float) - _setpoint(result, "alt_m")
    # against the airspeed TECS was asked to track: the setpoint, or a guidance law's reference
    tas_err = np.asarray(c["airspeed_mps"], dtype=float) - np.asarray(c["airspeed_ref_mps"], dtype=float)
    pos_err, wind_err = estimate_errors(c)

    stats: dict[str, float | None] = {
        "xtrack_rms_m": _rms(c["xtrack_m"]),
        "xtrack_max_m": _max_abs(c["xtrack_m"]),
        "xtrack_rms_settled_m": _rms(c["xtrack_m"][settled]),
        "xtrack_max_settled_m": _max_abs(c["xtrack_m"][settled]),
        "course_err_rms_deg": _scale(_rms(c["course_err_rad"]), deg),
        "course_err_rms_settled_deg": _scale(_rms(c["course_err_rad"][settled]), deg),
        "bank_ref_max_abs_deg": _scale(_max_abs(bank_ref), deg),
        "bank_ref_rms_deg": _scale(_rms(bank_ref), deg),
        "bank_ref_step_mean_deg": _scale(_mean_abs_step(bank_ref), deg),
        "bank_rms_deg": _scale(_rms(c["bank_rad"]), deg),
        "alt_err_rms_m": _rms(alt_err),
        "airspeed_err_rms_mps": _rms(tas_err),
        "airspeed_ref_mean_mps": _mean(c["airspeed_ref_mps"]),
        "airspeed_ref_max_mps": _max_abs(c["airspeed_ref_mps"]),
        # what guidance knew: its position and wind against the truth, and the cross-track
        # error of the position it was given (the part a guidance law can act on)
        "est_pos_err_rms_m": _rms(pos_err),
        "est_wind_err_rms_mps": _rms(wind_err),
        "est_xtrack_rms_settled_m": _rms(c["est_xtrack_m"][settled]),
        "latency_ms_mean": _mean(c["latency_ms"]),
        "latency_ms_max": _max_abs(c["latency_ms"]),
    }
    no_data = [k for k, v in stats.items() if v is None]

    sim_duration_s = float(result.sim_duration_s)
    wall_time_s = float(result.wall_time_s)
    finite_ref = bank_ref[np.isfinite(bank_ref)]
    violations = int(np.count_nonzero(np.abs(finite_ref) > result.bank_limit_rad + BANK_LIMIT_TOL_RAD))

    metrics: dict[str, Any] = {
        "scenario": str(result.scenario_name),
        "controller": str(result.controller),
        "plant": str(result.plant),
        "knowledge": str(result.knowledge),
        "sensors": str(result.extras.get("sensors", "none")),
        "latency_setting_ms": latency_setting(result.extras.get("latency_setting_ms", 0.0)),
        "wind_error_ne_mps": [float(v) for v in result.extras.get("wind_error_ne_mps", (0.0, 0.0))],
        "guidance_gains": guidance_gains(result.extras.get("guidance_gains")),
        "code_paths": code_paths(result.extras.get("code_paths")),
        "completed": bool(result.completed),
        "failure": None if result.failure is None else str(result.failure),
        "sim_duration_s": sim_duration_s,
        "wall_time_s": wall_time_s,
        "realtime_factor": sim_duration_s / wall_time_s if wall_time_s > 0.0 else 0.0,
    }
    metrics.update({k: (0.0 if v is None else v) for k, v in stats.items()})
    metrics.update({
        "bank_ref_limit_violations": violations,
        "solve_ms": solve_time_stats(c["solve_ms"]),
        "solver_failures": int(result.solver_failures),
        "segments_completed": int(result.segments_completed),
        "rows": int(t.size),
        "settle_s": float(result.settle_s),
        "settled_rows": int(np.count_nonzero(settled)),
        "bank_limit_deg": deg(result.bank_limit_rad),
        "horizons": len(result.horizons_t_s),
        "no_data": no_data,
    })
    return metrics


def latency_setting(latency_ms: Any) -> float | str:
    """``metrics.json``'s ``latency_setting_ms``: the scenario's fixed ``guidance.latency_ms``
    as a number of ms (``0.0``, ``25.0``), or the text ``measured``."""
    if isinstance(latency_ms, str) and latency_ms == "measured":
        return "measured"
    return float(latency_ms)


def code_paths(paths: Any) -> dict[str, str]:
    """``{guidance, autopilot, estimation}``: what code computed each (docs/metrics.md);
    ``unknown`` for a result that does not say."""
    paths = paths or {}
    return {k: str(paths.get(k, "unknown")) for k in ("guidance", "autopilot", "estimation")}


def guidance_gains(gains: Any) -> dict[str, Any]:
    """Every tuned key of every tunable law (``period_s``, ``damping``, ``tracking_weight_scale``,
    ``disturbance_tau_s``) and the source: the keys of the law that flew (L1/NPFG: period and
    damping; the NMPC: tracking weight scale and disturbance time constant) with their values, the
    others null; every key null and source ``none`` for a law without tuned keys (docs/tuning.md).
    The same keys in every run, so a campaign table has a column for each (a tunable plug-in law's
    keys are added in its own runs)."""
    from harness.guidance_gains import SHIPPED_TUNABLE

    out: dict[str, Any] = {k: None for keys in SHIPPED_TUNABLE.values() for k in keys}
    if not gains:
        return {**out, "source": "none"}
    return {**out, **{k: float(v) for k, v in gains.items() if k != "source"}, "source": str(gains["source"])}


def _scale(v: float | None, f: Any) -> float | None:
    return None if v is None else float(f(v))

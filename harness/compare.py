"""Comparison of several controllers on one scenario: ``compare.json``, ``compare.md``,
``compare.png``, ``compare.rrd``, plus the text summaries the CLI prints.

The best value of each ranked metric is marked (``**bold**`` in markdown, ``*`` in text);
values are compared as printed, ties are all marked, and a metric on which every controller
ties has no mark. Metrics without data (listed in ``metrics["no_data"]`` or ``None``)
read ``n/a`` and are not ranked.
"""

from __future__ import annotations

import logging
import sys
import types
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from harness.atomic import atomic_path, write_text_atomic
from harness.estimation.knowledge import describe_knowledge
from harness.interrupt import current as current_stop
from harness.outputs import DEFAULT_RUNS_ROOT, prepare_out_dir, utc_stamp, write_json, write_run_dir
from harness.plots import plot_comparison
from harness.recording import record_comparison
from harness.runlog import RunResult
from harness.scenario import Scenario

if TYPE_CHECKING:
    import pandas as pd

    from harness.simulation import Overrides, ScenarioLike, SimulationResult

log = logging.getLogger(__name__)

COMPARE_JSON = "compare.json"
COMPARE_MD = "compare.md"
COMPARE_PNG = "compare.png"
COMPARE_RRD = "compare.rrd"
COMPARE_ARTIFACTS: tuple[str, ...] = (COMPARE_JSON, COMPARE_MD, COMPARE_PNG, COMPARE_RRD)
#: Relative tolerance under which two values count as a tie for "best".
TIE_RTOL: float = 1e-9


@dataclass(frozen=True)
class KeyMetric:
    """A row of the comparison table: ``key`` (``a.b`` reaches into a sub-dict)."""

    key: str
    label: str
    better: Literal["min", "max"] | None
    fmt: str = ".2f"


KEY_METRICS: tuple[KeyMetric, ...] = (
    KeyMetric("xtrack_rms_m", "cross-track rms [m]", "min"),
    KeyMetric("xtrack_max_m", "cross-track max [m]", "min"),
    KeyMetric("xtrack_rms_settled_m", "cross-track rms, settled [m]", "min"),
    KeyMetric("xtrack_max_settled_m", "cross-track max, settled [m]", "min"),
    KeyMetric("course_err_rms_deg", "course error rms [deg]", "min"),
    KeyMetric("est_xtrack_rms_settled_m", "cross-track rms as guidance knew it, settled [m]", None),
    KeyMetric("est_pos_err_rms_m", "position estimate error rms [m]", None),
    KeyMetric("est_wind_err_rms_mps", "wind given to guidance, error rms [m/s]", None),
    KeyMetric("latency_ms_max", "command latency max [ms]", None, ".1f"),
    KeyMetric("bank_ref_max_abs_deg", "bank ref max abs [deg]", None, ".1f"),
    KeyMetric("bank_ref_limit_violations", "bank ref limit violations", "min", "d"),
    KeyMetric("bank_ref_step_mean_deg", "bank ref mean step [deg]", "min", ".3f"),
    KeyMetric("alt_err_rms_m", "altitude error rms [m]", "min"),
    KeyMetric("airspeed_err_rms_mps", "airspeed error rms [m/s]", "min"),
    KeyMetric("airspeed_ref_max_mps", "airspeed ref (to TECS) max [m/s]", None),
    KeyMetric("solve_ms.mean", "solve time mean [ms]", "min", ".3f"),
    KeyMetric("solve_ms.max", "solve time max [ms]", "min", ".3f"),
    KeyMetric("solver_failures", "solver failures", "min", "d"),
    KeyMetric("segments_completed", "segments completed", None, "d"),
    KeyMetric("realtime_factor", "real-time factor", "max", ".1f"),
)


def metric_value(metrics: Mapping[str, Any], key: str) -> float | None:
    """The numeric value of ``key`` (``a.b`` for sub-dicts); None when absent or without data."""
    if key in metrics.get("no_data", ()):
        return None
    node: Any = metrics
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        return None
    return float(node)


def shown_value(v: float, km: KeyMetric) -> float:
    """``v`` as the tables print it (rounded to ``km.fmt``'s precision): values that print
    alike are ties for "best"."""
    return float(round(v)) if km.fmt == "d" else float(format(v, km.fmt))


def best_controllers(by_controller: Mapping[str, Mapping[str, Any]]) -> dict[str, list[str]]:
    """Ranked key -> controllers holding the best value.

    Values are compared as printed (:func:`shown_value`; within :data:`TIE_RTOL` of each
    other after that), so a difference below the table's precision is a tie and ties are
    all marked. A metric on which every ranked controller ties (0 limit violations for
    all, or a single controller) has no best and is left out.
    """
    best: dict[str, list[str]] = {}
    for km in KEY_METRICS:
        if km.better is None:
            continue
        vals = {c: shown_value(v, km) for c, m in by_controller.items()
                if (v := metric_value(m, km.key)) is not None}
        if not vals:
            continue
        target = min(vals.values()) if km.better == "min" else max(vals.values())
        tol = TIE_RTOL * max(1.0, abs(target))
        winners = [c for c, v in vals.items() if abs(v - target) <= tol]
        if len(winners) < len(by_controller):  # every controller best is no distinction
            best[km.key] = winners
    return best


def _cell(metrics: Mapping[str, Any], km: KeyMetric) -> str:
    v = metric_value(metrics, km.key)
    if v is None:
        return "n/a"
    return format(int(round(v)), "d") if km.fmt == "d" else format(v, km.fmt)


def _status(metrics: Mapping[str, Any]) -> str:
    return "completed" if metrics.get("completed") else f"FAILED ({metrics.get('failure')})"


def comparison_markdown(by_controller: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown table: one row per key metric, one column per controller, best in bold."""
    ctrls = list(by_controller)
    best = best_controllers(by_controller)
    first = next(iter(by_controller.values()))
    lines = [f"# {first.get('scenario', '?')}: " + " vs ".join(ctrls), "",
             f"plant `{first.get('plant', '?')}`, {first.get('sim_duration_s', 0.0):.1f} s simulated, "
             f"settled window t >= {first.get('settle_s', 0.0):g} s. Best value in **bold**.", "",
             "| metric | " + " | ".join(ctrls) + " |",
             "| --- | " + " | ".join("---:" for _ in ctrls) + " |",
             "| status | " + " | ".join(_status(by_controller[c]).replace("|", "\\|") for c in ctrls) + " |",
             "| guidance knew | " + " | ".join(knowledge_text(by_controller[c]) for c in ctrls) + " |",
             "| guidance gains | " + " | ".join(gains_text(by_controller[c]) for c in ctrls) + " |"]
    for km in KEY_METRICS:
        cells = []
        for c in ctrls:
            s = _cell(by_controller[c], km)
            cells.append(f"**{s}**" if c in best.get(km.key, ()) else s)
        lines.append(f"| {km.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def comparison_frame(by_controller: Mapping[str, Mapping[str, Any]]):
    """The comparison table as a DataFrame: index the key metrics' ``metrics.json`` keys
    (:data:`KEY_METRICS`), a ``label`` column (with units), one float column per controller
    (NaN where a metric has no data)."""
    import pandas as pd

    data: dict[str, list[Any]] = {"label": [km.label for km in KEY_METRICS]}
    for c, m in by_controller.items():
        data[c] = [float("nan") if (v := metric_value(m, km.key)) is None else v for km in KEY_METRICS]
    return pd.DataFrame(data, index=pd.Index([km.key for km in KEY_METRICS], name="metric"))


def comparison_text(by_controller: Mapping[str, Mapping[str, Any]]) -> str:
    """Fixed-width text table for the terminal (best value followed by ``*``)."""
    ctrls = list(by_controller)
    best = best_controllers(by_controller)
    rows = [["metric", *ctrls], ["status", *(_status(by_controller[c]) for c in ctrls)],
            ["guidance knew", *(knowledge_text(by_controller[c]) for c in ctrls)],
            ["guidance gains", *(gains_text(by_controller[c]) for c in ctrls)]]
    for km in KEY_METRICS:
        rows.append([km.label, *(_cell(by_controller[c], km) + ("*" if c in best.get(km.key, ()) else " ")
                                 for c in ctrls)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    out = []
    for j, r in enumerate(rows):
        out.append("  ".join([r[0].ljust(widths[0])] + [v.rjust(w) for v, w in zip(r[1:], widths[1:])]))
        if j == 0:
            out.append("  ".join("-" * w for w in widths))
    return "\n".join(out) + "\n(* best)\n"


def knowledge_text(metrics: Mapping[str, Any]) -> str:
    """What guidance knew in a run, from its metrics (see :func:`describe_knowledge`)."""
    return describe_knowledge(str(metrics.get("knowledge", "truth")), str(metrics.get("sensors", "?")),
                              metrics.get("wind_error_ne_mps") or (0.0, 0.0),
                              metrics.get("latency_setting_ms", 0.0))


#: How :func:`gains_text` writes each tuned key, in this order.
GAINS_FORMATS: dict[str, str] = {"period_s": "period {:g} s", "damping": "damping {:g}",
                                 "tracking_weight_scale": "tracking weights x{:g}",
                                 "disturbance_tau_s": "disturbance tau {:g} s"}


def gains_text(metrics: Mapping[str, Any]) -> str:
    """The tuned keys a law flew with and their source (``metrics["guidance_gains"]``, docs/tuning.md),
    e.g. ``period 14 s, damping 0.8 (tuned)`` or ``tracking weights x2, disturbance tau 0.5 s (tuned)``;
    ``-`` for the laws without tuned keys. The NMPC's reference defaults (source ``px4``) read
    ``defaults``: they are the untuned ``NmpcSettings`` values, not PX4's."""
    g = metrics.get("guidance_gains") or {}
    parts = [fmt.format(g[k]) for k, fmt in GAINS_FORMATS.items() if g.get(k) is not None]
    parts += [f"{k} {g[k]:g}" for k in g if k not in GAINS_FORMATS and k != "source" and g[k] is not None]
    if not parts:
        return "-"
    source = str(g.get("source", "?"))
    if g.get("period_s") is None:  # not PX4's L1/NPFG: the reference defaults are the law's own
        source = source.replace("px4", "defaults")
    return f"{', '.join(parts)} ({source})"


def format_summary(metrics: Mapping[str, Any]) -> str:
    """A few lines summarising one run for the terminal."""
    def num(key: str, fmt: str = ".2f") -> str:
        v = metric_value(metrics, key)
        return "n/a" if v is None else format(v, fmt)

    solve = metrics.get("solve_ms") or {}
    solve_txt = (f"solve mean {num('solve_ms.mean', '.3f')} / p99 {num('solve_ms.p99', '.3f')} / "
                 f"max {num('solve_ms.max', '.3f')} ms over {solve.get('count', 0)} calls, "
                 f"{metrics.get('solver_failures', 0)} failures")
    gains = gains_text(metrics)
    return "\n".join([
        f"{metrics.get('scenario')} / {metrics.get('controller')} / {metrics.get('plant')}: {_status(metrics)}"
        + ("" if gains == "-" else f"; {gains}"),
        f"  guidance knew: {knowledge_text(metrics)}; position error rms {num('est_pos_err_rms_m')} m, "
        f"wind error rms {num('est_wind_err_rms_mps')} m/s, latency max {num('latency_ms_max', '.1f')} ms",
        f"  simulated {num('sim_duration_s', '.1f')} s in {num('wall_time_s', '.2f')} s wall "
        f"({num('realtime_factor', '.0f')}x real time), {metrics.get('segments_completed', 0)} segments completed",
        f"  cross-track rms {num('xtrack_rms_m')} m, max {num('xtrack_max_m')} m; settled "
        f"(t >= {metrics.get('settle_s', 0.0):g} s) rms {num('xtrack_rms_settled_m')} m, "
        f"max {num('xtrack_max_settled_m')} m",
        f"  course error rms {num('course_err_rms_deg')} deg; bank ref max {num('bank_ref_max_abs_deg', '.1f')} deg, "
        f"{metrics.get('bank_ref_limit_violations', 0)} limit violations, mean step "
        f"{num('bank_ref_step_mean_deg', '.3f')} deg",
        f"  altitude error rms {num('alt_err_rms_m')} m, airspeed error rms {num('airspeed_err_rms_mps')} m/s",
        f"  {solve_txt}",
    ])


def write_comparison(results: Mapping[str, tuple[RunResult, Mapping[str, Any]]], out_dir: str | Path, *,
                     rrd: bool = True, spawn: bool = False, connect_url: str | None = None) -> dict[str, Any]:
    """Write ``compare.json``, ``compare.md``, ``compare.png`` and ``compare.rrd`` into ``out_dir``.

    Parameters
    ----------
    results : controller name -> (run result, its metrics), in table column order
    out_dir : the comparison directory (created if missing; the per-controller run
        directories ``out_dir/<controller>/`` are written by the caller)

    Returns
    -------
    dict
        The ``compare.json`` document: ``scenario``, ``controllers``, ``metrics``
        (controller -> metrics) and ``best`` (ranked metric -> best controllers).
    """
    if not results:
        raise ValueError("write_comparison needs at least one controller")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    by_ctrl = {c: dict(m) for c, (_, m) in results.items()}
    first = next(iter(results.values()))[0]
    doc = {"scenario": first.scenario_name, "controllers": list(results), "metrics": by_ctrl,
           "best": best_controllers(by_ctrl)}
    write_json(doc, out / COMPARE_JSON)
    write_text_atomic(out / COMPARE_MD, comparison_markdown(by_ctrl))
    runs = {c: r for c, (r, _) in results.items()}
    with atomic_path(out / COMPARE_PNG) as tmp:
        plot_comparison(runs, tmp)
    if rrd or spawn or connect_url:
        record_comparison(runs, out / COMPARE_RRD if rrd else None, spawn=spawn, connect_url=connect_url)
    return doc


def default_compare_dir(scenario_name: str, *, root: str | Path = DEFAULT_RUNS_ROOT,
                        now: datetime | None = None) -> Path:
    """``runs/compare-<scenario>-<UTC timestamp>/``."""
    return Path(root) / f"compare-{scenario_name}-{utc_stamp(now)}"


def fly_controllers(scn: Scenario, controllers: Sequence[str], *, progress: bool | None = None,
                    before: Callable[[str], None] | None = None,
                    after: Callable[[str, Scenario, RunResult], None] | None = None,
                    ) -> dict[str, tuple[Scenario, RunResult]]:
    """Fly ``scn`` once per controller (its ``guidance.controller`` replaced), in order;
    ``before(c)`` is called before each flight, ``after(c, scenario, result)`` after it.
    A stop request (:mod:`harness.interrupt`) ends the current run early and flies no
    further controller. Returns controller -> (its scenario, its result)."""
    from harness.runner import RunOptions, simulate, warnings_once  # imports JSBSim: load it only here

    flown: dict[str, tuple[Scenario, RunResult]] = {}
    stop = current_stop()
    with warnings_once():
        for c in controllers:
            if stop.requested:
                log.warning("interrupted: not flying %s", c)
                break
            scn_c = scn.model_copy(update={"guidance": scn.guidance.model_copy(update={"controller": c})})
            if before is not None:
                before(c)
            result = simulate(scn_c, c, options=RunOptions(progress=progress))
            flown[c] = (scn_c, result)
            if after is not None:
                after(c, scn_c, result)
            log.info("%s: %s", c, "completed" if result.completed else f"failed: {result.failure}")
    return flown


def run_comparison(scn: Scenario, controllers: Sequence[str], out: str | Path | None = None, *,
                   force: bool = False, rrd: bool = True, spawn: bool = False, connect_url: str | None = None,
                   progress: bool | None = None) -> int:
    """``harness compare``: fly ``scn`` once per controller, write ``out/<controller>/`` run
    directories and the comparison files, print the table. Exit status: 0 when every run
    completed, 1 otherwise (all outputs are still written).

    Only ``compare.rrd`` is streamed live (``spawn``/``connect_url``); each run directory
    still gets its own ``run.rrd`` unless ``rrd`` is False.

    A stop request (:mod:`harness.interrupt`: SIGINT/SIGTERM under the CLI) ends the
    current run early (written as usual, ``failure: "interrupted at t=... s"``), flies no
    further controller, writes the comparison of the runs flown so far and returns 130
    (SIGINT) or 143 (SIGTERM).
    """
    out_dir = prepare_out_dir(out or default_compare_dir(scn.name), force, artifacts=COMPARE_ARTIFACTS)
    results: dict[str, tuple[RunResult, dict[str, Any]]] = {}
    run_dirs: dict[str, Path] = {}

    def before(c: str) -> None:
        run_dirs[c] = prepare_out_dir(out_dir / c, force, marker=True)

    def after(c: str, scn_c: Scenario, result: RunResult) -> None:
        results[c] = (result, write_run_dir(result, scn_c, run_dirs[c], rrd=rrd))

    fly_controllers(scn, controllers, progress=progress, before=before, after=after)
    stop = current_stop()
    if results:
        write_comparison(results, out_dir, rrd=rrd, spawn=spawn, connect_url=connect_url)
        print(comparison_text({c: m for c, (_, m) in results.items()}))
    print(f"comparison directory: {out_dir}")
    if stop.requested:
        return stop.exit_status
    return 0 if all(r.completed for r, _ in results.values()) else 1


# --------------------------------------------------------------------------- Python API (docs/api.md)
@dataclass
class ComparisonResult:
    """Several controllers flown on one scenario.

    Attributes
    ----------
    results : dict
        Controller name -> its :class:`SimulationResult`, in the order asked for.
    """

    results: dict[str, SimulationResult] = field(default_factory=dict)

    @cached_property
    def table(self) -> pd.DataFrame:
        """The comparison table of ``compare.md``: one row per key metric (index: the
        ``metrics.json`` key, e.g. ``xtrack_rms_m``; column ``label`` with its unit), one
        float column per controller (NaN where a metric has no data)."""
        return comparison_frame({c: r.metrics for c, r in self.results.items()})

    @property
    def best(self) -> dict[str, list[str]]:
        """Ranked metric key -> the controllers with its best value (ties included)."""
        return best_controllers({c: r.metrics for c, r in self.results.items()})

    def write(self, path: str | Path, *, rrd: bool = True, force: bool = False) -> Path:
        """Write what ``harness compare --out PATH`` writes: ``PATH/<controller>/`` run
        directories and ``compare.json``, ``compare.md``, ``compare.png`` (and with ``rrd``
        the recordings). Returns ``path``."""
        out = prepare_out_dir(path, force, artifacts=COMPARE_ARTIFACTS)
        runs = {}
        for c, r in self.results.items():
            run_dir = prepare_out_dir(out / c, force, marker=True)
            runs[c] = (r.run, write_run_dir(r.run, r.scenario, run_dir, rrd=rrd))
        write_comparison(runs, out, rrd=rrd)
        return out


def compare_controllers(scenario: ScenarioLike, controllers: Sequence[str] = ("nmpc", "l1", "npfg"),
                        seed: int | None = None, overrides: Overrides = None, *,
                        progress: bool = False) -> ComparisonResult:
    """Fly one scenario once per controller, as ``harness compare`` does.

    Parameters
    ----------
    scenario : str, Path or mapping
        As for :func:`harness.simulation.simulate`.
    controllers : sequence of str
        Registered guidance laws, each once (default ``nmpc``, ``l1``, ``npfg``).
    seed, overrides, progress
        As for :func:`harness.simulation.simulate` (the same for every controller).

    Returns
    -------
    ComparisonResult
        ``.results`` (controller -> :class:`SimulationResult`), ``.table`` (DataFrame),
        ``.best``, ``.write(path)``.

    Raises
    ------
    ScenarioError, BadInput
        as :func:`harness.simulation.simulate`; also an empty or repeated controller.
    """
    from harness.simulation import SimulationResult, load_compare_scenario

    controllers = [str(c) for c in controllers]
    scn = load_compare_scenario(scenario, controllers, seed=seed, overrides=overrides)
    flown = fly_controllers(scn, controllers, progress=progress)
    return ComparisonResult({c: SimulationResult(scn_c, run) for c, (scn_c, run) in flown.items()})


class _CallableModule(types.ModuleType):
    """This module, callable as :func:`compare_controllers`: ``harness.compare`` is both the
    module (``from harness.compare import ...``) and the API's function
    (``harness.compare("loiter_strong_wind", ["nmpc", "l1"])``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> ComparisonResult:
        return compare_controllers(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

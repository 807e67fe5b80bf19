"""The run loop: one scenario, one controller, one plant (``docs/architecture.md``).

Plant step 1/120 s; the autopilot runs every plant step (JSBSim plant); guidance runs
at ``rate_hz`` and its bank reference is held between calls. The mission tracker,
owned here, decides the active segment for every controller and for the metrics.
One row of ``timeseries.csv`` (``docs/run-directory.md``) is logged per guidance step.
"""

from __future__ import annotations

import gc
import logging
import math
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

from controllers.autopilot import Autopilot, load_gains
from controllers.guidance.base import Guidance, GuidanceInput
from controllers.registry import make_guidance
from harness.envelope import Envelope, load_envelope
from harness.estimation.knowledge import Knowledge
from harness.inner_loop import PLANT_DT_S, PLANT_RATE_HZ, autopilot_stepper
from harness.interrupt import interrupted_failure, stop_requested
from harness.mission.builder import MissionPath, path_for_scenario
from harness.mission.tracker import MissionTracker
from harness.runlog import RunLog, RunResult
from harness.scenario import Scenario
from harness.wind import WindField

if TYPE_CHECKING:
    from harness.plant.jsbsim_plant import JSBSimPlant
    from harness.plant.state import AircraftState

log = logging.getLogger(__name__)

#: Altitude below which the run counts as a crash (m above home; the skids touch at ~0.1 m).
GROUND_ALT_M: float = 0.5
#: Bank beyond which the aircraft counts as out of control.
UPSET_BANK_RAD: float = math.radians(85.0)
#: How many segments after the active one guidance is handed (``GuidanceInput.upcoming``).
UPCOMING_SEGMENTS: int = 4
#: Consecutive guidance fallbacks (``GuidanceOutput.failed``, e.g. NMPC solver failures)
#: allowed for this long, s; a longer streak ends the run (the fallback replays an
#: ageing plan, so after this the bank reference no longer reflects the state).
MAX_FALLBACK_STREAK_S: float = 2.0


@dataclass
class RunOptions:
    """How to run (not what to fly): progress bar, duration override."""

    progress: bool | None = None  # None: only on an interactive terminal
    duration_s: float | None = None


class CommandDelay:
    """The bank reference's way from guidance to the autopilot (``guidance.latency_ms``).

    A reference computed at plant step ``k`` reaches the autopilot at step ``k + n`` with
    ``n = ceil(latency / plant step)``; until then the previous one is held. A fixed latency
    is a number of milliseconds; ``"measured"`` uses each call's own solve time.

    Parameters
    ----------
    latency_ms : fixed delay in ms, or ``"measured"``
    plant_dt_s : plant step, s
    """

    def __init__(self, latency_ms: float | str, plant_dt_s: float) -> None:
        self.measured = latency_ms == "measured"
        self._fixed_ms = 0.0 if self.measured else float(latency_ms)
        self._dt_s = plant_dt_s
        self._pending: list[tuple[int, float]] = []
        self.applied = 0.0

    def steps_for(self, solve_ms: float) -> int:
        """Plant steps of delay for a call that took ``solve_ms`` (the solve time counts only
        when the latency is ``measured``; otherwise the fixed latency sets it)."""
        ms = solve_ms if self.measured else self._fixed_ms
        if not math.isfinite(ms) or ms <= 0.0:
            return 0
        return math.ceil(ms / (1e3 * self._dt_s) - 1e-9)

    def push(self, k: int, bank_ref: float, solve_ms: float) -> float:
        """Queue a reference computed at step ``k``; returns its delay in ms (whole plant steps)."""
        n = self.steps_for(solve_ms)
        self._pending.append((k + n, bank_ref))
        return n * self._dt_s * 1e3

    def at(self, k: int) -> float:
        """The reference the autopilot uses during plant step ``k``."""
        pending = self._pending
        while pending and pending[0][0] <= k:
            self.applied = pending.pop(0)[1]
        return self.applied


class _OnceFilter(logging.Filter):
    """Lets each distinct message through once."""

    def __init__(self) -> None:
        super().__init__()
        self._seen: set[str] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        msg = record.getMessage()
        if msg in self._seen:
            return False
        self._seen.add(msg)
        return True


@contextmanager
def warnings_once() -> Iterator[None]:
    """While active, each distinct message of this module is logged once (a comparison or
    the reproduction flies one scenario several times; its feasibility warning is news once)."""
    once = _OnceFilter()
    log.addFilter(once)
    try:
        yield
    finally:
        log.removeFilter(once)


def trimmed_jsbsim_plant(scn: Scenario, wind: WindField) -> tuple[JSBSimPlant, AircraftState]:
    """A fresh JSBSim plant of the scenario's aircraft (step :data:`PLANT_DT_S`), its seeded
    turbulence set, trimmed at the scenario's initial state in the wind at t = 0.

    Returns
    -------
    (plant, state) : the plant and its trimmed initial state (NED position in m from the
        scenario origin, airspeed in m/s, angles in rad)

    Raises
    ------
    harness.plant.jsbsim_plant.PlantError
        the model cannot be loaded, initialised or trimmed in that state
    """
    from harness.plant.jsbsim_plant import JSBSimPlant  # imports JSBSim: only when used

    ic = scn.initial
    plant = JSBSimPlant(scn.aircraft, PLANT_DT_S)
    if scn.wind.turbulence is not None:
        tb = scn.wind.turbulence
        plant.set_turbulence(tb.model, tb.severity, scn.seed, tb.wind_at_20ft_mps)
    state = plant.reset(ic.north_m, ic.east_m, ic.alt_m, ic.airspeed_mps, ic.heading_rad, ic.bank_rad, wind(0.0))
    return plant, state


def _make_plant(scn: Scenario, wind: WindField):
    """Build and trim the plant; returns ``(plant, autopilot or None, initial state)``."""
    ic = scn.initial
    if scn.plant == "jsbsim":
        plant, state = trimmed_jsbsim_plant(scn, wind)
        ap = Autopilot(load_gains(scn.aircraft), PLANT_DT_S, scn.guidance.bank_limit_rad)
        ap.reset(plant.trim["throttle"], plant.trim["pitch_rad"], state.airspeed_mps, state.bank_rad)
        return plant, ap, state
    from harness.plant.kinematic import KinematicPlant

    if scn.wind.turbulence is not None:
        log.warning("turbulence is applied by JSBSim only; the kinematic plant ignores it")
    rm = scn.resolved_roll_model()
    plant = KinematicPlant(b0=rm.b0, a1=rm.a1, a0=rm.a0, dt_s=PLANT_DT_S)
    state = plant.reset(ic.north_m, ic.east_m, ic.alt_m, ic.airspeed_mps, ic.heading_rad, ic.bank_rad)
    return plant, None, state


def progress_bar(enabled: bool | None, total: float, desc: str, *, unit: str = "sim s",
                 bar_format: str | None = None):
    """A tqdm bar on stderr, or None. ``enabled=None`` shows it on a terminal only."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, leave=False, bar_format=bar_format)


_SIM_BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} sim s [{elapsed}<{remaining}]"


def simulate(scn: Scenario, controller: str | None = None, *, guidance: Guidance | None = None,
             options: RunOptions | None = None) -> RunResult:
    """Fly one scenario and return the in-memory result (nothing is written here).

    Parameters
    ----------
    scn : validated scenario
    controller : guidance name overriding ``scn.guidance.controller``
    guidance : a ready guidance object (overrides ``controller``; used by sysid)
    options : progress display and duration override

    A diverged plant, a crash, a guidance exception or non-finite output, guidance
    falling back for longer than :data:`MAX_FALLBACK_STREAK_S`, an exception of the plant
    or autopilot, and a stop request (:func:`harness.interrupt.stop_requested`) end the
    run early with ``completed=False`` and the reason in ``failure``; the rows so far are
    kept.
    """
    options = options or RunOptions()
    name = guidance.name if guidance is not None else (controller or scn.guidance.controller)
    duration_s = options.duration_s or scn.duration_s
    for warning in [*scn.feasibility_warnings(), *scn.guidance.gains_warnings(name, scn.aircraft)]:
        log.warning("%s: %s", scn.name, warning)
    path: MissionPath | None = path_for_scenario(scn) if scn.mission is not None else None
    tracker = MissionTracker(path) if path is not None else None
    wind = WindField(scn.wind)
    plant, ap, state = _make_plant(scn, wind)
    if guidance is None:
        guid = make_guidance(name, scn)
        guid.set_diagnostics(False)  # the loop reads neither the cost nor the extras
    else:
        guid = guidance
    knowledge = Knowledge(scn)
    delay = CommandDelay(scn.guidance.latency_ms, PLANT_DT_S)

    decim = max(1, int(round(1.0 / (scn.guidance.rate_hz * PLANT_DT_S))))
    n_steps = int(round(duration_s / PLANT_DT_S))
    runlog = RunLog(capacity=n_steps // decim + 2)
    v_sp, h_sp = scn.setpoints.airspeed_mps, scn.setpoints.alt_m
    envelope = load_envelope(scn.aircraft)
    v_cmd = v_sp  # what TECS is asked to hold: the setpoint, or guidance's airspeed reference
    failure: str | None = None
    solver_failures = 0
    fallback_streak, max_streak = 0, max(1, math.ceil(MAX_FALLBACK_STREAK_S * scn.guidance.rate_hz))
    bank_ref = 0.0
    bar = progress_bar(options.progress, round(duration_s, 1), f"{scn.name}/{name}", bar_format=_SIM_BAR_FORMAT)
    first = True
    # the per-plant-step calls as local names (the loop below runs 120 times a simulated second)
    # the time of step k is k / 120 (correctly rounded), not k * (1/120), which carries the
    # rounding of 1/120 into the sample times (k = 23: 0.19166666666666665 for 23/120 =
    # 0.19166666666666668; 497 of the first 6000 steps differ in the last bit)
    rate_hz, wind_at, command_at = PLANT_RATE_HZ, wind.__call__, delay.at
    ap_implementation = "none"
    if ap is not None:
        set_wind = plant.set_wind
        inner_step, ap_implementation = autopilot_stepper(plant, ap)
    wall0 = time.perf_counter()
    k = 0
    # Objects alive before the loop (scenario, JSBSim wrapper, earlier runs' plots in a
    # compare) need no cyclic GC while flying: freezing them keeps the collector's
    # generation-2 passes from re-walking them every few hundred steps.
    gc.freeze()
    try:
        while k <= n_steps:
            t_s = k / rate_hz
            if k % decim == 0:
                if stop_requested():
                    failure = interrupted_failure(t_s)
                    break
                state = plant.state()
                bad = _diverged(state)
                if bad:
                    failure = f"plant diverged at t={t_s:.2f} s: {bad}"
                    break
                seen = knowledge.observe(state)
                est = seen.state
                active = nxt = remaining = None
                upcoming: tuple = ()
                seg_idx, e_t, e_chi, est_e_t = math.nan, math.nan, math.nan, math.nan
                if tracker is not None:
                    # the aircraft's navigator switches segments on what it knows; the
                    # errors logged and scored are the truth against that segment
                    est_p_ne = est.position_ne
                    tracker.update(est_p_ne, est.ground_velocity_ne)
                    active, upcoming = tracker.active, tracker.upcoming(UPCOMING_SEGMENTS)
                    nxt = upcoming[0] if upcoming else None
                    remaining = tracker.remaining_m
                    # given the truth, guidance's state is the plant's own: its position as well
                    e_t, e_chi = tracker.track_errors(est_p_ne if est is state else state.position_ne,
                                                      state.course_rad)
                    seg_idx = tracker.index
                    est_e_t = active.xtrack_m(est.north_m, est.east_m)
                inp = GuidanceInput(t_s, est, seen.wind_ned_mps, active, nxt, upcoming, remaining)
                if first:
                    guid.reset(inp)
                    first = False
                try:
                    out = guid.step(inp)
                except Exception as exc:  # a guidance bug must not lose the run
                    log.exception("guidance %s raised at t=%.2f s", name, t_s)
                    failure = f"guidance {name} raised at t={t_s:.2f} s: {exc!r}"
                    break
                bank_ref = out.bank_ref_rad
                if not math.isfinite(bank_ref):
                    failure = f"guidance {name} returned a non-finite bank reference at t={t_s:.2f} s"
                    break
                latency_ms = delay.push(k, bank_ref, out.solve_ms)
                v_cmd = airspeed_command(out.airspeed_ref_mps, v_sp, envelope)
                if out.lookahead_ne is not None:
                    runlog.add_lookahead(t_s, out.lookahead_ne)
                if out.failed:
                    solver_failures += 1
                fallback_streak = fallback_streak + 1 if out.failed else 0
                if out.predicted_ne is not None:
                    runlog.add_horizon(t_s, out.predicted_ne)
                runlog.append((t_s, state.north_m, state.east_m, state.alt_m, state.airspeed_mps,
                               state.groundspeed_mps, state.heading_air_rad, state.course_rad,
                               state.bank_rad, state.bank_rate_rps, bank_ref, state.pitch_rad,
                               state.throttle, state.wind_n_mps, state.wind_e_mps, state.wind_d_mps,
                               seg_idx, e_t, e_chi, out.solve_ms,
                               est.north_m, est.east_m, seen.wind_ned_mps[0], seen.wind_ned_mps[1],
                               est_e_t, latency_ms, delay.at(k), v_cmd))
                if bar is not None and k % (decim * 20) == 0:
                    bar.n = round(t_s, 1)
                    bar.refresh()
                if tracker is not None and tracker.finished:
                    log.info("mission complete at t=%.2f s", t_s)
                    break
                if fallback_streak >= max_streak:
                    failure = (f"guidance {name} fell back {fallback_streak} calls in a row "
                               f"(over {MAX_FALLBACK_STREAK_S:g} s) at t={t_s:.2f} s: {out.status}")
                    break
            if k == n_steps:
                break
            w = wind_at((k + 1) / rate_hz)  # the wind at the end of this step: the next t_s
            applied = command_at(k)
            if ap is not None:
                set_wind(w)
                inner_step(applied, v_cmd, h_sp)
            else:
                plant.step(applied, w)
            k += 1
    except Exception as exc:  # plant, autopilot or tracker: keep the rows flown so far
        log.exception("run loop raised at t=%.2f s", k / PLANT_RATE_HZ)
        failure = f"run loop raised at t={k / PLANT_RATE_HZ:.2f} s: {exc!r}"
    finally:
        gc.unfreeze()
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - wall0
    return RunResult(
        scenario_name=scn.name, controller=name, plant=scn.plant, columns=runlog.columns(),
        path=list(path.segments) if path is not None else [],
        horizons_t_s=runlog.horizons_t_s, horizons_ne=runlog.horizons_ne, lookahead=runlog.lookahead(),
        completed=failure is None, failure=failure, wall_time_s=wall,
        solver_failures=solver_failures,
        segments_completed=tracker.segments_completed if tracker is not None else 0,
        settle_s=scn.metrics.settle_s,
        setpoints={"airspeed_mps": v_sp, "alt_m": h_sp},
        bank_limit_rad=scn.guidance.bank_limit_rad,
        knowledge=knowledge.mode,
        extras={"sensors": scn.sensors.preset if knowledge.mode == "estimated" else "none",
                "latency_setting_ms": scn.guidance.latency_ms,
                "wind_error_ne_mps": tuple(scn.estimation.wind_error_ne_mps),
                "guidance_gains": scn.guidance.gains_of(name),
                "code_paths": {"guidance": guid.implementation,
                               "autopilot": ap_implementation,
                               "estimation": knowledge.implementation},
                "wind_phases": wind.phases(duration_s),
                "wind_events_s": wind.event_times(duration_s),
                "loop": bool(path.loop) if path is not None else False,
                "mission_finished": bool(tracker.finished) if tracker is not None else False},
    )


def airspeed_command(airspeed_ref_mps: float, setpoint_mps: float, envelope: Envelope) -> float:
    """The true airspeed TECS is asked to hold, m/s: guidance's reference clamped to the
    aircraft's envelope (stall to maximum level-flight airspeed), the setpoint when guidance
    gives none (NaN)."""
    if not math.isfinite(airspeed_ref_mps):
        return setpoint_mps
    return min(envelope.max_airspeed_mps, max(envelope.stall_airspeed_mps, airspeed_ref_mps))


def _diverged(state) -> str | None:
    """Why the plant state is unusable, or None."""
    if not state.is_finite():
        return "non-finite state"
    if state.alt_m < GROUND_ALT_M:
        return f"altitude {state.alt_m:.2f} m: hit the ground (below ground clearance {GROUND_ALT_M} m)"
    if abs(state.bank_rad) > UPSET_BANK_RAD:
        return f"bank {math.degrees(state.bank_rad):.0f} deg (upset)"
    return None

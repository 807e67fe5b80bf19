"""2-1-1 roll identification: experiment design, flights, and the identification pipeline.

A 2-1-1 manoeuvre commands the bank reference ``mu_r`` as ``+A`` for ``2 t_u``, ``-A``
for ``t_u``, ``+A`` for ``t_u`` and back to zero (``A`` signed: its sign is the
direction, positive = right wing down). The plan flies every amplitude, both
directions and a few unit durations, one flight per manoeuvre (from trim, wings level).

The flights go through an injectable callable ``fly`` with the signature of
``harness.runner.fly_bank_schedule``::

    fly(aircraft=..., airspeed_mps=..., bank_ref_fn=..., duration_s=..., seed=...,
        turbulence=...) -> {"t_s", "bank_ref_rad", "bank_rad", "bank_rate_rps"}

(uniformly sampled arrays; ``bank_ref_rad[k]`` is held over ``[t_k, t_{k+1})``), so tests
and dry runs can fly a synthetic plant. :func:`identify` then fits the ARX order grid on
the estimation manoeuvres, validates by simulation on the held-out ones, selects an
order, and fits the continuous ``b0 / (s^2 + a1 s + a0)`` the NMPC uses.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol

import numpy as np

from harness.sysid.arx import (
    ArxModel,
    OrderRow,
    RollData,
    RollModelFit,
    arx2_to_continuous,
    fit_roll_model,
    nrmse_fit_percent,
    order_grid,
    pooled_fit_percent,
    select_order,
    simulate_arx,
)

log = logging.getLogger(__name__)

ESTIMATION = "estimation"
VALIDATION = "validation"
#: Large-amplitude manoeuvres flown only to measure how far the linear model holds.
CHECK = "check"


# --------------------------------------------------------------------------- design
@dataclass(frozen=True)
class TwoOneOne:
    """2-1-1 bank-reference signal; call it with time (s, scalar or array) to get ``mu_r`` (rad)."""

    amplitude_rad: float
    unit_s: float
    start_s: float

    @property
    def end_s(self) -> float:
        """Time the reference returns to zero (s)."""
        return self.start_s + 4.0 * self.unit_s

    @property
    def breakpoints_s(self) -> tuple[float, float, float, float]:
        """Times the reference switches (s)."""
        s, u = self.start_s, self.unit_s
        return (s, s + 2.0 * u, s + 3.0 * u, s + 4.0 * u)

    def __call__(self, t_s: float | np.ndarray) -> float | np.ndarray:
        t = np.asarray(t_s, dtype=float)
        s0, s1, s2, s3 = self.breakpoints_s
        # a half-microsecond guard puts a sample taken exactly at a switch after it
        eps = 5e-7
        sign = np.where(t + eps < s0, 0.0,
               np.where(t + eps < s1, 1.0,
               np.where(t + eps < s2, -1.0,
               np.where(t + eps < s3, 1.0, 0.0))))
        out = self.amplitude_rad * sign
        return float(out) if out.ndim == 0 else out


def two_one_one(amplitude_rad: float, unit_s: float, start_s: float = 1.0) -> TwoOneOne:
    """2-1-1 bank reference of signed amplitude ``amplitude_rad`` and unit duration ``unit_s``.

    ``+A`` on ``[start, start+2u)``, ``-A`` on ``[start+2u, start+3u)``, ``+A`` on
    ``[start+3u, start+4u)``, zero elsewhere.
    """
    if unit_s <= 0.0 or start_s < 0.0:
        raise ValueError(f"need unit_s > 0 and start_s >= 0 (got {unit_s}, {start_s})")
    return TwoOneOne(float(amplitude_rad), float(unit_s), float(start_s))


@dataclass(frozen=True)
class SysidSettings:
    """What to fly and how to identify (defaults: 24 manoeuvres of 5.6-8 s).

    The default switch times (start 1 s, units multiples of 0.2 s) fall on the sample
    grid of every usual rate (20, 50, 60, 100, 120 Hz) and of the 0.05 s ARX grid.

    Attributes
    ----------
    aircraft, airspeed_mps, turbulence, seed : flight conditions (seed + manoeuvre index
        per flight)
    amplitudes_deg, directions, unit_durations_s : the manoeuvre grid. The default
        amplitudes keep the shipped loop linear: a 2-1-1 reverses the reference by 2 A,
        which asks the angle loop for a roll rate of 2 A / FW_R_TC; with 0.4 s and the
        90 deg/s rate limit that stays unsaturated up to A = 18 deg
    check_amplitudes_deg, check_unit_durations_s : extra manoeuvres (both directions)
        flown only to report how well the linear model holds beyond that range
        (roll-rate saturation); used neither for estimation nor for validation
    start_s, settle_s : quiet time before the 2-1-1 and after it (s)
    arx_sample_time_s : sample time for the ARX models (data are decimated to it)
    arx_method : ``"iv"`` (instrumental variables, default) or ``"ls"``
    na_values, nb_values, nk_values : the ARX order grid
    order_tolerance_percent : :func:`select_order` tolerance (percentage points)
    poor_fit_percent : validation fit below which the result is flagged
    structure_gap_percent : ARX-vs-continuous fit gap that is flagged
    max_delay_samples : dead-time scan of the continuous fit (0 = none)
    remove_initial_offset : subtract the mean bank before the manoeuvre starts
    """

    aircraft: str = "techpod"
    airspeed_mps: float = 14.0
    turbulence: Any = None
    seed: int = 0
    amplitudes_deg: tuple[float, ...] = (5.0, 10.0, 15.0)
    directions: tuple[int, ...] = (1, -1)
    unit_durations_s: tuple[float, ...] = (0.4, 0.6, 0.8, 1.0)
    check_amplitudes_deg: tuple[float, ...] = (30.0,)
    check_unit_durations_s: tuple[float, ...] = (0.6, 1.0)
    start_s: float = 1.0
    settle_s: float = 3.0
    arx_sample_time_s: float = 0.05
    arx_method: str = "iv"
    na_values: tuple[int, ...] = (1, 2, 3, 4)
    nb_values: tuple[int, ...] = (1, 2, 3, 4)
    nk_values: tuple[int, ...] = (0, 1, 2, 3)
    order_tolerance_percent: float = 1.0
    poor_fit_percent: float = 80.0
    structure_gap_percent: float = 5.0
    max_delay_samples: int = 0
    remove_initial_offset: bool = True

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python copy (YAML friendly)."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


@dataclass(frozen=True)
class Manoeuvre:
    """One planned flight: its reference, duration and role (estimation / validation)."""

    name: str
    signal: TwoOneOne
    duration_s: float
    role: str


def manoeuvre_plan(settings: SysidSettings) -> list[Manoeuvre]:
    """Every amplitude x direction x unit duration, with one held-out manoeuvre per group.

    Groups are ``(amplitude, direction)``; in group ``g`` the unit duration with index
    ``g mod n_units`` is held out for validation, so the validation set spans every
    amplitude, both directions and (rotating) every unit duration. With one unit
    duration nothing can be held out and a ValueError is raised.
    """
    units = list(settings.unit_durations_s)
    if len(units) < 2:
        raise ValueError("need at least two unit durations to hold manoeuvres out")
    plan = []
    group = 0
    for amp_deg in settings.amplitudes_deg:
        for direction in settings.directions:
            for i, unit_s in enumerate(units):
                role = VALIDATION if i == group % len(units) else ESTIMATION
                plan.append(_manoeuvre(amp_deg, direction, unit_s, role, settings))
            group += 1
    for amp_deg in settings.check_amplitudes_deg:
        for direction in settings.directions:
            for unit_s in settings.check_unit_durations_s:
                plan.append(_manoeuvre(amp_deg, direction, unit_s, CHECK, settings))
    return plan


def _manoeuvre(amp_deg: float, direction: int, unit_s: float, role: str, settings: SysidSettings) -> Manoeuvre:
    amp_rad = math.copysign(math.radians(abs(amp_deg)), direction)
    sig = two_one_one(amp_rad, unit_s, settings.start_s)
    side = "r" if direction > 0 else "l"
    name = f"a{abs(amp_deg):g}{side}_u{unit_s:g}".replace(".", "p")
    return Manoeuvre(name, sig, sig.end_s + settings.settle_s, role)


# --------------------------------------------------------------------------- flights
class BankFlyer(Protocol):
    """``harness.runner.fly_bank_schedule``-like callable."""

    def __call__(
        self,
        aircraft: str,
        airspeed_mps: float,
        bank_ref_fn: Callable[[float], float],
        duration_s: float,
        seed: int,
        turbulence: Any = None,
    ) -> dict[str, np.ndarray]: ...


@dataclass(frozen=True)
class Experiment:
    """One flown manoeuvre, uniformly sampled (offset removed if asked)."""

    manoeuvre: Manoeuvre
    t_s: np.ndarray
    bank_ref_rad: np.ndarray
    bank_rad: np.ndarray
    bank_rate_rps: np.ndarray
    sample_time_s: float
    bank_offset_rad: float = 0.0

    @property
    def role(self) -> str:
        return self.manoeuvre.role

    def roll_data(self) -> RollData:
        """The experiment for the continuous fit (native sample time, from rest)."""
        return RollData(self.bank_ref_rad, self.bank_rad, self.sample_time_s)

    def decimation(self, target_sample_time_s: float) -> int:
        """Decimation factor to approach ``target_sample_time_s`` (at least 1)."""
        return max(1, int(round(target_sample_time_s / self.sample_time_s)))

    def decimated(self, target_sample_time_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """``(t_s, u, y, sample_time_s)`` at about ``target_sample_time_s`` for the ARX.

        The output is sampled (``y[k m]``); the input is averaged over each hold interval
        ``[t_{km}, t_{(k+1)m})``, the equivalent zero-order-held input even when a step
        falls between the coarse samples. An incomplete last block is dropped.
        """
        m = self.decimation(target_sample_time_s)
        n = (len(self.bank_rad) // m) * m
        u = self.bank_ref_rad[:n].reshape(-1, m).mean(axis=1)
        return self.t_s[:n:m], u, self.bank_rad[:n:m], m * self.sample_time_s


def _uniform_sample_time(t_s: np.ndarray, name: str) -> float:
    if len(t_s) < 3:
        raise ValueError(f"{name}: only {len(t_s)} samples")
    steps = np.diff(t_s)
    dt = float(np.median(steps))
    if dt <= 0.0 or np.max(np.abs(steps - dt)) > 1e-6 * max(1.0, dt) + 1e-9:
        raise ValueError(f"{name}: samples are not uniform in time (dt {steps.min():.6g}..{steps.max():.6g} s)")
    return dt


def fly_plan(fly: BankFlyer, plan: Sequence[Manoeuvre], settings: SysidSettings) -> list[Experiment]:
    """Fly every manoeuvre of ``plan`` with ``fly`` and return the experiments."""
    experiments = []
    for i, man in enumerate(plan):
        rec = fly(
            aircraft=settings.aircraft,
            airspeed_mps=settings.airspeed_mps,
            bank_ref_fn=man.signal,
            duration_s=man.duration_s,
            seed=settings.seed + i,
            turbulence=settings.turbulence,
        )
        t = np.asarray(rec["t_s"], dtype=float)
        u = np.asarray(rec["bank_ref_rad"], dtype=float)
        y = np.asarray(rec["bank_rad"], dtype=float)
        r = np.asarray(rec["bank_rate_rps"], dtype=float)
        if not (len(t) == len(u) == len(y) == len(r)):
            raise ValueError(f"{man.name}: flight record columns differ in length")
        if not np.all(np.isfinite(y)):
            raise ValueError(f"{man.name}: non-finite bank in the flight record")
        dt = _uniform_sample_time(t, man.name)
        offset = 0.0
        if settings.remove_initial_offset:
            quiet = t - t[0] < man.signal.start_s - 1e-9
            if np.count_nonzero(quiet) >= 2:
                offset = float(np.mean(y[quiet]))
        experiments.append(Experiment(man, t - t[0], u, y - offset, r, dt, offset))
    return experiments


# --------------------------------------------------------------------------- result
@dataclass(frozen=True)
class Trace:
    """Measured vs simulated bank of one experiment.

    ``bank_model_rad``: continuous model at the native rate on ``t_s``;
    ``bank_arx_rad``: chosen ARX on the decimated times ``t_arx_s``.
    """

    name: str
    role: str
    t_s: np.ndarray
    bank_ref_rad: np.ndarray
    bank_rad: np.ndarray
    bank_model_rad: np.ndarray
    t_arx_s: np.ndarray
    bank_arx_rad: np.ndarray
    fit_model_percent: float
    fit_arx_percent: float


@dataclass
class SysidResult:
    """Everything :func:`identify` produced.

    Attributes
    ----------
    settings : what was asked
    experiments : the flown manoeuvres
    table : the ARX order table (:class:`OrderRow`)
    chosen : the selected order's row
    arx_sample_time_s : the ARX sample time actually used (s)
    roll_model : the continuous fit the NMPC uses
    traces : measured vs simulated, every experiment
    warnings : human-readable problems (empty when all is well)
    poor_fit : True when a validation fit is below ``settings.poor_fit_percent``
    identify_wall_s : wall time of the estimation (flights excluded)
    check_fit_percent : the continuous model's pooled fit on the large-amplitude
        :data:`CHECK` manoeuvres (NaN when none were flown)
    """

    settings: SysidSettings
    experiments: list[Experiment]
    table: list[OrderRow]
    chosen: OrderRow
    arx_sample_time_s: float
    roll_model: RollModelFit
    traces: list[Trace]
    warnings: list[str] = field(default_factory=list)
    poor_fit: bool = False
    identify_wall_s: float = math.nan
    check_fit_percent: float = math.nan

    @property
    def validation_traces(self) -> list[Trace]:
        """Traces of the held-out manoeuvres."""
        return [t for t in self.traces if t.role == VALIDATION]

    @property
    def chosen_arx(self) -> ArxModel:
        return self.chosen.model


# --------------------------------------------------------------------------- pipeline
def identify(fly: BankFlyer, settings: SysidSettings | None = None) -> SysidResult:
    """Fly the 2-1-1 plan and identify the ``mu_r -> mu`` closed-loop roll model.

    Steps: fly (:func:`fly_plan`), decimate for the ARX grid, :func:`order_grid` on the
    estimation manoeuvres validated by simulation on the held-out ones,
    :func:`select_order`, then the continuous fit (:func:`fit_roll_model`) at the
    native rate, started from the best 2nd-order ARX. Problems (poor validation fit,
    a chosen order other than 2, a continuous model well below the ARX) are logged as
    warnings and listed in the result.
    """
    settings = settings or SysidSettings()
    plan = manoeuvre_plan(settings)
    experiments = fly_plan(fly, plan, settings)
    return identify_experiments(experiments, settings)


def identify_experiments(experiments: Sequence[Experiment], settings: SysidSettings) -> SysidResult:
    """The estimation part of :func:`identify`, on already-flown experiments."""
    t_start = time.perf_counter()
    est = [e for e in experiments if e.role == ESTIMATION]
    val = [e for e in experiments if e.role == VALIDATION]
    if not est or not val:
        raise ValueError("need both estimation and validation experiments")

    dec = {id(e): e.decimated(settings.arx_sample_time_s) for e in experiments}
    arx_dts = {round(d[3], 9) for d in dec.values()}
    if len(arx_dts) != 1:
        raise ValueError(f"experiments decimate to different sample times {sorted(arx_dts)}")
    arx_dt = arx_dts.pop()

    def uy(group: Sequence[Experiment]) -> tuple[list[np.ndarray], list[np.ndarray]]:
        return [dec[id(e)][1] for e in group], [dec[id(e)][2] for e in group]

    (u_est, y_est), (u_val, y_val) = uy(est), uy(val)
    table = order_grid(u_est, y_est, u_val, y_val, arx_dt,
                       settings.na_values, settings.nb_values, settings.nk_values, settings.arx_method)
    chosen = select_order(table, settings.order_tolerance_percent)
    log.info("ARX order chosen: na=%d nb=%d nk=%d (validation fit %.2f %%)",
             chosen.na, chosen.nb, chosen.nk, chosen.fit_val)

    guess = _second_order_guess(table)
    roll = fit_roll_model([e.roll_data() for e in est], [e.roll_data() for e in val],
                          initial_guess=guess, max_delay_samples=settings.max_delay_samples)
    log.info("roll model b0=%.4g a1=%.4g a0=%.4g (validation fit %.2f %%)",
             roll.b0, roll.a1, roll.a0, roll.fit_val_percent)

    traces = [_trace(e, dec[id(e)], chosen.model, roll) for e in experiments]
    checks = [t for t in traces if t.role == CHECK]
    check_fit = (pooled_fit_percent([t.bank_rad for t in checks], [t.bank_model_rad for t in checks])
                 if checks else math.nan)
    warnings, poor = _assess(table, chosen, roll, settings)
    if checks and not check_fit >= settings.poor_fit_percent:
        warnings.append(
            f"beyond the identification amplitudes the loop is not linear (roll-rate saturation?): the "
            f"model fits the {', '.join(f'{a:g}' for a in settings.check_amplitudes_deg)} deg check "
            f"manoeuvres at {check_fit:.1f} %")
    for w in warnings:
        log.warning("sysid: %s", w)
    return SysidResult(
        settings=settings, experiments=list(experiments), table=table, chosen=chosen,
        arx_sample_time_s=arx_dt, roll_model=roll, traces=traces, warnings=warnings,
        poor_fit=poor, identify_wall_s=time.perf_counter() - t_start, check_fit_percent=check_fit,
    )


def _second_order_guess(table: Sequence[OrderRow]) -> tuple[float, float, float] | None:
    """Continuous start from the best stable na=2 ARX that converts (else None)."""
    rows = sorted((r for r in table if r.na == 2 and r.stable), key=lambda r: -r.fit_val)
    for r in rows:
        try:
            b0, a1, a0 = arx2_to_continuous(r.model)
        except ValueError:
            continue
        if b0 > 0 and a1 > 0 and a0 > 0:
            return b0, a1, a0
    return None


def _trace(e: Experiment, dec: tuple[np.ndarray, np.ndarray, np.ndarray, float],
           arx: ArxModel, roll: RollModelFit) -> Trace:
    delay = int(round(roll.delay_s / e.sample_time_s))
    y_model = e.roll_data().simulate(roll.b0, roll.a1, roll.a0, delay)
    t_arx, u_arx, y_arx, _ = dec
    with np.errstate(over="ignore", invalid="ignore"):
        y_arx_sim = simulate_arx(arx, u_arx, 0.0)
    return Trace(
        name=e.manoeuvre.name, role=e.role, t_s=e.t_s, bank_ref_rad=e.bank_ref_rad,
        bank_rad=e.bank_rad, bank_model_rad=y_model, t_arx_s=t_arx, bank_arx_rad=y_arx_sim,
        fit_model_percent=nrmse_fit_percent(e.bank_rad, y_model),
        fit_arx_percent=nrmse_fit_percent(y_arx, y_arx_sim),
    )


def _assess(table: Sequence[OrderRow], chosen: OrderRow, roll: RollModelFit,
            settings: SysidSettings) -> tuple[list[str], bool]:
    warnings = []
    limit = settings.poor_fit_percent
    poor = False
    if not roll.fit_val_percent >= limit:
        poor = True
        warnings.append(
            f"continuous 2nd-order model fits the held-out manoeuvres poorly: "
            f"{roll.fit_val_percent:.1f} % < {limit:.0f} % (nonlinear or differently structured loop?)")
    if not chosen.fit_val >= limit:
        poor = True
        warnings.append(f"best-structured ARX (na={chosen.na}, nb={chosen.nb}, nk={chosen.nk}) "
                        f"fits the held-out manoeuvres poorly: {chosen.fit_val:.1f} % < {limit:.0f} %")
    if chosen.na != 2:
        warnings.append(f"the data prefer na={chosen.na}, the NMPC model is 2nd order")
    best_arx = max(r.fit_val for r in table if r.stable)
    if best_arx - roll.fit_val_percent > settings.structure_gap_percent:
        hint = ""
        if chosen.nk > 0 and roll.delay_s == 0.0:
            hint = (f"; the chosen ARX has nk={chosen.nk} ({chosen.nk * chosen.model.sample_time_s:.2f} s "
                    f"dead time): try max_delay_samples")
        warnings.append(
            f"continuous b0/(s^2+a1 s+a0) fits {best_arx - roll.fit_val_percent:.1f} points below the "
            f"best ARX: the loop has dynamics it cannot represent (a zero, dead time, higher order){hint}")
    edge = [name for name, v, grid in (("na", chosen.na, settings.na_values), ("nb", chosen.nb, settings.nb_values),
                                       ("nk", chosen.nk, settings.nk_values)) if len(grid) > 1 and v == max(grid)]
    if edge:
        warnings.append(f"chosen order at the edge of the grid ({', '.join(edge)}): widen the grid")
    return warnings, poor

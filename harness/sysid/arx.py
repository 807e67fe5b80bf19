"""ARX estimation, order selection and the continuous 2nd-order roll model.

Discrete model (seed section 2.4), sample time ``T``, input ``u = mu_r`` and output
``y = mu`` in radians::

    A(q^-1) y_k = q^-nk B(q^-1) u_k + e_k
    A(q^-1) = 1 + a_1 q^-1 + ... + a_na q^-na
    B(q^-1) = b_1 q^-1 + ... + b_nb q^-nb

so ``y_k = -sum_i a_i y_{k-i} + sum_j b_j u_{k-nk-j}``. ``nk`` is the *extra* input
delay in samples beyond the one-sample delay already in ``B`` (no direct feedthrough);
MATLAB's ``arx`` calls this ``nk + 1``.

Continuous model the NMPC predicts with (seed section 2.5)::

    G(s) = mu(s) / mu_r(s) = b0 / (s^2 + a1 s + a0)        (b0, a0 in 1/s^2, a1 in 1/s)

Samples are taken to be zero-order held: ``u_k`` acts over ``[t_k, t_{k+1})`` and ``y_k``
is the bank at ``t_k``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import lfilter, lfiltic

ArrayLike = np.ndarray | Sequence[float]


# --------------------------------------------------------------------------- ARX
@dataclass(frozen=True)
class ArxModel:
    """Discrete ARX model ``A(q^-1) y = q^-nk B(q^-1) u`` (see module docstring).

    Attributes
    ----------
    na, nb, nk : orders (``nk`` = extra delay in samples)
    a : ``[a_1 .. a_na]``
    b : ``[b_1 .. b_nb]``
    sample_time_s : sample time ``T`` in seconds
    """

    na: int
    nb: int
    nk: int
    a: np.ndarray
    b: np.ndarray
    sample_time_s: float

    @property
    def n_params(self) -> int:
        """Number of estimated coefficients ``na + nb``."""
        return self.na + self.nb

    @property
    def n_lag(self) -> int:
        """Samples of history a prediction needs: ``max(na, nk + nb)``."""
        return max(self.na, self.nk + self.nb)

    @property
    def poles(self) -> np.ndarray:
        """Discrete poles (roots of ``z^na + a_1 z^(na-1) + ... + a_na``)."""
        return np.roots(np.concatenate(([1.0], self.a)))

    @property
    def is_stable(self) -> bool:
        """All poles strictly inside the unit circle."""
        return bool(np.all(np.abs(self.poles) < 1.0))

    @property
    def dc_gain(self) -> float:
        """Steady-state gain ``B(1) / A(1)`` (rad/rad)."""
        return float(np.sum(self.b) / (1.0 + np.sum(self.a)))

    def filter_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """``(num, den)`` in ``q^-1`` for :func:`scipy.signal.lfilter`."""
        num = np.concatenate((np.zeros(1 + self.nk), self.b))
        den = np.concatenate(([1.0], self.a))
        return num, den

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python description (YAML/JSON friendly)."""
        return {
            "na": self.na, "nb": self.nb, "nk": self.nk,
            "a": [float(v) for v in self.a], "b": [float(v) for v in self.b],
            "sample_time_s": float(self.sample_time_s),
        }


def _check_orders(na: int, nb: int, nk: int) -> None:
    if na < 0 or nb < 1 or nk < 0:
        raise ValueError(f"ARX orders need na >= 0, nb >= 1, nk >= 0 (got {na}, {nb}, {nk})")


def _regressors(u: np.ndarray, y: np.ndarray, na: int, nb: int, nk: int) -> tuple[np.ndarray, np.ndarray]:
    """Regressor matrix and target of one experiment, rows ``k = n_lag .. N-1``."""
    n0 = max(na, nk + nb)
    k = np.arange(n0, len(y))
    cols = [-y[k - i] for i in range(1, na + 1)] + [u[k - nk - j] for j in range(1, nb + 1)]
    return np.column_stack(cols), y[k]


def _as_experiments(u_list: Iterable[ArrayLike], y_list: Iterable[ArrayLike]) -> list[tuple[np.ndarray, np.ndarray]]:
    pairs = []
    for u, y in zip(u_list, y_list, strict=True):
        u_arr, y_arr = np.asarray(u, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
        if u_arr.shape != y_arr.shape:
            raise ValueError(f"input and output lengths differ ({u_arr.size} != {y_arr.size})")
        pairs.append((u_arr, y_arr))
    if not pairs:
        raise ValueError("no experiments given")
    return pairs


def fit_arx(
    u_list: Iterable[ArrayLike],
    y_list: Iterable[ArrayLike],
    na: int,
    nb: int,
    nk: int,
    sample_time_s: float = 1.0,
) -> ArxModel:
    """Least-squares ARX fit over several experiments.

    Regressors are built per experiment (a row never mixes samples of two experiments)
    and stacked; one linear least-squares problem gives ``[a_1..a_na, b_1..b_nb]``.

    Parameters
    ----------
    u_list, y_list : per-experiment input ``mu_r`` and output ``mu`` (rad), same lengths,
        sampled every ``sample_time_s``
    na, nb, nk : orders (module docstring)
    sample_time_s : sample time (s), stored in the model

    Raises
    ------
    ValueError : bad orders, or fewer usable rows than parameters
    """
    _check_orders(na, nb, nk)
    rows, targets = [], []
    for u, y in _as_experiments(u_list, y_list):
        if len(y) > max(na, nk + nb):
            phi, tgt = _regressors(u, y, na, nb, nk)
            rows.append(phi)
            targets.append(tgt)
    n_rows = sum(len(t) for t in targets)
    if n_rows < na + nb:
        raise ValueError(f"{n_rows} regression rows for {na + nb} parameters")
    theta, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(targets), rcond=None)
    return ArxModel(na, nb, nk, theta[:na].copy(), theta[na:].copy(), float(sample_time_s))


def fit_arx_iv(
    u_list: Iterable[ArrayLike],
    y_list: Iterable[ArrayLike],
    na: int,
    nb: int,
    nk: int,
    sample_time_s: float = 1.0,
    iterations: int = 4,
) -> ArxModel:
    """ARX coefficients by simplified refined instrumental variables (SRIV), from :func:`fit_arx`.

    Least squares on ARX regressors is biased when the measured output is noisy (the
    noise enters the regressors; the bias grows with the sampling rate). Each SRIV
    iteration (Young's method) takes the current estimate ``A, B``, prefilters input,
    output and the model's noise-free simulated output ``x`` with ``1/A(q^-1)``, and
    solves ``theta = (Z^T Phi)^-1 Z^T y_f`` with regressors ``Phi`` from the filtered
    data and instruments ``Z`` from the filtered simulation. The estimate is consistent
    and, for white output noise, asymptotically as accurate as the output-error
    (maximum-likelihood) fit of the same structure. An unstable iterate stops the
    iteration; the last stable estimate is returned (the LS one if none is).
    The data are taken to start at rest (the filters start from zero).
    """
    experiments = _as_experiments(u_list, y_list)
    model = fit_arx([u for u, _ in experiments], [y for _, y in experiments], na, nb, nk, sample_time_s)
    for _ in range(iterations):
        if not model.is_stable:
            break
        den = np.concatenate(([1.0], model.a))
        phi_rows, z_rows, targets = [], [], []
        for u, y in experiments:
            if len(y) <= model.n_lag:
                continue
            x = simulate_arx(model, u, 0.0)
            u_f, y_f, x_f = (lfilter([1.0], den, v) for v in (u, y, x))
            phi, tgt = _regressors(u_f, y_f, na, nb, nk)
            z, _ = _regressors(u_f, x_f, na, nb, nk)
            phi_rows.append(phi)
            z_rows.append(z)
            targets.append(tgt)
        z_all, phi_all = np.vstack(z_rows), np.vstack(phi_rows)
        theta, *_ = np.linalg.lstsq(z_all.T @ phi_all, z_all.T @ np.concatenate(targets), rcond=None)
        candidate = ArxModel(na, nb, nk, theta[:na].copy(), theta[na:].copy(), float(sample_time_s))
        if not candidate.is_stable:
            break
        model = candidate
    return model


def simulate_arx(model: ArxModel, u: ArrayLike, y_init: ArrayLike | float) -> np.ndarray:
    """Free-run (simulation, not one-step prediction) output of an ARX model.

    Parameters
    ----------
    model : the ARX model
    u : input sequence (rad)
    y_init : measured outputs at the start; the first ``model.n_lag`` samples are copied
        to the result and start the recursion. A scalar (or a shorter array) is extended
        backwards with its first value (the system at rest there).

    Returns
    -------
    Simulated output, same length as ``u``; only ``u`` and ``y_init`` are used.
    """
    u_arr = np.asarray(u, dtype=float).ravel()
    n0 = model.n_lag
    y0 = np.atleast_1d(np.asarray(y_init, dtype=float)).ravel()
    if y0.size < n0:
        y0 = np.concatenate((np.full(n0 - y0.size, y0[0] if y0.size else 0.0), y0))
    y0 = y0[:n0]
    if len(u_arr) <= n0:
        return y0[: len(u_arr)].copy()
    num, den = model.filter_coefficients()
    if not (np.any(y0) or np.any(u_arr[:n0])):  # at rest at zero: no initial state
        return np.concatenate((y0, lfilter(num, den, u_arr)[n0:]))
    zi = lfiltic(num, den, y=y0[::-1], x=u_arr[:n0][::-1])
    y_tail, _ = lfilter(num, den, u_arr[n0:], zi=zi)
    return np.concatenate((y0, y_tail))


def nrmse_fit_percent(y: ArrayLike, y_sim: ArrayLike) -> float:
    """Normalised fit ``100 (1 - ||y - y_sim|| / ||y - mean(y)||)`` in percent.

    100 is a perfect fit, 0 is no better than the mean, negative is worse. A non-finite
    simulation (unstable model) gives ``-inf``.
    """
    y_arr, ys_arr = np.asarray(y, dtype=float).ravel(), np.asarray(y_sim, dtype=float).ravel()
    if not np.all(np.isfinite(ys_arr)):
        return -math.inf
    denom = np.linalg.norm(y_arr - y_arr.mean())
    if denom == 0.0:
        return 100.0 if np.allclose(y_arr, ys_arr) else -math.inf
    with np.errstate(over="ignore", invalid="ignore"):
        value = 100.0 * (1.0 - np.linalg.norm(y_arr - ys_arr) / denom)
    return float(value) if math.isfinite(value) else -math.inf


def pooled_fit_percent(y_list: Sequence[ArrayLike], y_sim_list: Sequence[ArrayLike]) -> float:
    """:func:`nrmse_fit_percent` of all experiments' samples taken together."""
    y = np.concatenate([np.asarray(v, dtype=float).ravel() for v in y_list])
    ys = np.concatenate([np.asarray(v, dtype=float).ravel() for v in y_sim_list])
    return nrmse_fit_percent(y, ys)


def arx_simulation_fit(
    model: ArxModel, u_list: Sequence[ArrayLike], y_list: Sequence[ArrayLike], from_rest: bool = True
) -> float:
    """Pooled free-run fit (percent) of ``model`` on experiments.

    ``from_rest``: every simulation starts at rest at zero (experiments designed to
    start quiet, offset removed). Otherwise it starts from the first measured samples,
    whose noise a higher-order model turns into a start-up transient (that penalises
    orders unequally).
    """
    sims = []
    with np.errstate(over="ignore", invalid="ignore"):
        for u, y in zip(u_list, y_list, strict=True):
            sims.append(simulate_arx(model, u, 0.0 if from_rest else y))
    return pooled_fit_percent(y_list, sims)


@dataclass(frozen=True)
class OrderRow:
    """One entry of the order table.

    ``fit_est`` / ``fit_val``: pooled free-run fits (percent) on the estimation and the
    held-out validation experiments; ``-inf`` for an unstable model.
    """

    na: int
    nb: int
    nk: int
    n_params: int
    fit_est: float
    fit_val: float
    stable: bool
    model: ArxModel = field(repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """The table columns (no model)."""
        return {
            "na": self.na, "nb": self.nb, "nk": self.nk, "n_params": self.n_params,
            "fit_est": float(self.fit_est), "fit_val": float(self.fit_val), "stable": self.stable,
        }


def order_grid(
    u_est: Sequence[ArrayLike],
    y_est: Sequence[ArrayLike],
    u_val: Sequence[ArrayLike],
    y_val: Sequence[ArrayLike],
    sample_time_s: float,
    na_values: Iterable[int] = range(1, 5),
    nb_values: Iterable[int] = range(1, 5),
    nk_values: Iterable[int] = range(4),
    method: str = "iv",
) -> list[OrderRow]:
    """Fit every ``(na, nb, nk)`` on the estimation set, validate by simulation on the held-out set.

    Parameters
    ----------
    u_est, y_est : estimation experiments (rad), sampled every ``sample_time_s``
    u_val, y_val : held-out validation experiments (rad)
    sample_time_s : sample time (s)
    na_values, nb_values, nk_values : the grid (defaults: na 1..4, nb 1..4, nk 0..3)
    method : ``"iv"`` (:func:`fit_arx_iv`, SRIV, default: unbiased under output noise) or
        ``"ls"`` (:func:`fit_arx`, plain least squares)

    Returns
    -------
    One :class:`OrderRow` per order, in grid order. Fits are free-run simulations
    from rest (:func:`arx_simulation_fit`).
    """
    fitters = {"ls": fit_arx, "iv": fit_arx_iv}
    if method not in fitters:
        raise ValueError(f"unknown ARX method {method!r} (ls | iv)")
    fitter = fitters[method]
    rows = []
    na_list, nb_list, nk_list = list(na_values), list(nb_values), list(nk_values)
    for na in na_list:
        for nb in nb_list:
            for nk in nk_list:
                model = fitter(u_est, y_est, na, nb, nk, sample_time_s)
                stable = model.is_stable
                fit_est = arx_simulation_fit(model, u_est, y_est) if stable else -math.inf
                fit_val = arx_simulation_fit(model, u_val, y_val) if stable else -math.inf
                rows.append(OrderRow(na, nb, nk, model.n_params, fit_est, fit_val, stable, model))
    return rows


def select_order(table: Sequence[OrderRow], tolerance_percent: float = 1.0) -> OrderRow:
    """Lowest-complexity order whose validation fit is within ``tolerance_percent`` of the best.

    Among the stable rows with ``fit_val >= best - tolerance_percent`` (percentage
    points), pick the fewest parameters ``na + nb``; ties go to the smaller ``na``
    (fewer states for the NMPC), then to the better validation fit. The tolerance keeps
    noise-level differences from buying extra parameters.

    Raises
    ------
    ValueError : no stable row
    """
    usable = [r for r in table if r.stable and math.isfinite(r.fit_val)]
    if not usable:
        raise ValueError("no stable ARX model in the order table")
    best = max(r.fit_val for r in usable)
    candidates = [r for r in usable if r.fit_val >= best - tolerance_percent]
    return min(candidates, key=lambda r: (r.n_params, r.na, -r.fit_val))


# --------------------------------------------------------------------------- continuous model
def zoh_roll_matrices(b0: float, a1: float, a0: float, sample_time_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of ``x = [mu, mu_dot]``, ``mu_ddot = b0 u - a1 mu_dot - a0 mu``.

    Returns ``(Ad, Bd)`` with ``x_{k+1} = Ad x_k + Bd u_k`` (``Bd`` shape (2,)). Closed
    form (``scipy.linalg.expm`` costs far more for a 2x2): with ``M = A T``,
    ``s = tr(M)/2`` and ``q^2 = s^2 - det(M)``, ``exp(M) = e^s (cosh q I + sinh(q)/q (M - s I))``
    (cos/sin for ``q^2 < 0``, series near 0), and ``Bd = A^-1 (Ad - I) B`` (``a0 > 0``).
    """
    if a0 <= 0.0:
        raise ValueError(f"need a0 > 0 (got {a0})")
    t = sample_time_s
    m = np.array([[0.0, t], [-a0 * t, -a1 * t]])
    s = 0.5 * (m[0, 0] + m[1, 1])
    q2 = s * s - (m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0])
    if abs(q2) < 1e-8:
        c, sq = 1.0 + q2 / 2.0, 1.0 + q2 / 6.0
    elif q2 > 0.0:
        q = math.sqrt(q2)
        c, sq = math.cosh(q), math.sinh(q) / q
    else:
        w = math.sqrt(-q2)
        c, sq = math.cos(w), math.sin(w) / w
    ad = math.exp(s) * (c * np.eye(2) + sq * (m - s * np.eye(2)))
    a_inv = np.array([[-a1, -1.0], [a0, 0.0]]) / a0
    bd = a_inv @ ((ad - np.eye(2)) @ np.array([0.0, b0]))
    return ad, bd


def simulate_roll_model(
    b0: float,
    a1: float,
    a0: float,
    u: ArrayLike,
    sample_time_s: float,
    bank0_rad: float = 0.0,
    bank_rate0_rps: float = 0.0,
    delay_samples: int = 0,
) -> np.ndarray:
    """Bank response ``mu_k`` of ``b0 / (s^2 + a1 s + a0)`` to zero-order-held ``u`` (rad).

    Exact ZOH discretisation, evaluated with two IIR filters (forced response to ``u``,
    free response from the initial state ``(bank0_rad, bank_rate0_rps)``), so it costs
    microseconds per thousand samples. ``delay_samples`` delays the input (the input
    before the start is taken equal to ``u[0]``). ``mu_0 = bank0_rad``.
    """
    u_arr = np.asarray(u, dtype=float).ravel()
    n = len(u_arr)
    if delay_samples > 0:
        u_arr = np.concatenate((np.full(delay_samples, u_arr[0]), u_arr[: n - delay_samples]))
    ad, bd = zoh_roll_matrices(b0, a1, a0, sample_time_s)
    # 2x2 transfer functions with output mu = x[0]: den(z) = det(zI - Ad),
    # num(z) = [1 0] adj(zI - Ad) v = (z - Ad22) v0 + Ad01 v1
    den = np.array([1.0, -(ad[0, 0] + ad[1, 1]), ad[0, 0] * ad[1, 1] - ad[0, 1] * ad[1, 0]])

    def num(v: np.ndarray) -> np.ndarray:
        return np.array([0.0, v[0], -ad[1, 1] * v[0] + ad[0, 1] * v[1]])

    forced = lfilter(num(bd), den, u_arr)
    # free response: x_k = Ad^k x0 is the impulse response (delayed by one) of (Ad, x0, C)
    x0 = np.array([bank0_rad, bank_rate0_rps])
    impulse = np.zeros(n + 1)
    impulse[0] = 1.0
    free = lfilter(num(x0), den, impulse)[1:]
    # the forced response at k=0 is 0 and free[0] = bank0
    return forced + free


def arx2_to_continuous(model: ArxModel) -> tuple[float, float, float]:
    """Continuous ``(b0, a1, a0)`` from a 2nd-order ARX: log of the poles, DC gain kept.

    Discrete poles ``z_i`` map to ``s_i = ln(z_i) / T`` (a real negative pole, which has
    no continuous counterpart, uses ``|z_i|``); ``a1 = -(s_1 + s_2)``, ``a0 = s_1 s_2``,
    ``b0 = a0 * B(1)/A(1)``. The ARX zeros are not kept: ``G(s)`` has none.

    Raises
    ------
    ValueError : ``na != 2`` or a pole on/outside the unit circle
    """
    if model.na != 2:
        raise ValueError(f"need a 2nd-order ARX (na=2), got na={model.na}")
    z = model.poles.astype(complex)
    if np.any(np.abs(z) >= 1.0) or np.any(np.abs(z) == 0.0):
        raise ValueError(f"ARX poles {z} have no stable continuous counterpart")
    if np.all(np.abs(z.imag) < 1e-12):
        z = np.abs(z.real).astype(complex)
    s = np.log(z) / model.sample_time_s
    a1 = float(-(s[0] + s[1]).real)
    a0 = float((s[0] * s[1]).real)
    return a0 * model.dc_gain, a1, a0


@dataclass(frozen=True)
class RollModelFit:
    """Identified continuous roll model ``b0 / (s^2 + a1 s + a0)`` and its quality.

    Attributes
    ----------
    b0, a1, a0 : coefficients (1/s^2, 1/s, 1/s^2)
    fit_est_percent, fit_val_percent : pooled simulation fits on estimation / validation data
    delay_s : input dead time found (0 unless a delay scan was asked for); the NMPC
        model has none
    initial_guess : ``(b0, a1, a0)`` the optimiser started from
    method : how it was obtained (free text)
    """

    b0: float
    a1: float
    a0: float
    fit_est_percent: float
    fit_val_percent: float
    delay_s: float = 0.0
    initial_guess: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    method: str = ""

    @property
    def omega_n_rps(self) -> float:
        """Natural frequency ``sqrt(a0)`` (rad/s)."""
        return self.to_roll_model().omega_n_rps

    @property
    def zeta(self) -> float:
        """Damping ratio ``a1 / (2 sqrt(a0))``."""
        return self.to_roll_model().zeta

    @property
    def dc_gain(self) -> float:
        """Steady-state ``mu / mu_r`` = ``b0 / a0``."""
        return self.to_roll_model().dc_gain

    def to_roll_model(self) -> Any:
        """The scenario schema's :class:`harness.scenario.RollModel`."""
        from harness.scenario import RollModel

        return RollModel(b0=self.b0, a1=self.a1, a0=self.a0)


@dataclass(frozen=True)
class RollData:
    """One experiment for the continuous fit: ZOH samples every ``sample_time_s``.

    ``bank0_rad, bank_rate0_rps``: the initial state simulations start from. The
    default (rest at zero) suits experiments that start quiet with the offset removed;
    starting from noisy measured samples would add a start-up transient.
    """

    bank_ref_rad: np.ndarray
    bank_rad: np.ndarray
    sample_time_s: float
    bank0_rad: float = 0.0
    bank_rate0_rps: float = 0.0

    def simulate(self, b0: float, a1: float, a0: float, delay_samples: int = 0) -> np.ndarray:
        """Model bank for this experiment's input from its initial state."""
        return simulate_roll_model(b0, a1, a0, self.bank_ref_rad, self.sample_time_s,
                                   self.bank0_rad, self.bank_rate0_rps, delay_samples)


def roll_model_fit_percent(
    data: Sequence[RollData], b0: float, a1: float, a0: float, delay_s: float = 0.0
) -> float:
    """Pooled simulation fit (percent) of ``b0 / (s^2 + a1 s + a0)`` on experiments."""
    sims = [d.simulate(b0, a1, a0, int(round(delay_s / d.sample_time_s))) for d in data]
    return pooled_fit_percent([d.bank_rad for d in data], sims)


def _fallback_guess() -> tuple[float, float, float]:
    """Generic start: unit gain, omega_n 3 rad/s, zeta 0.7 (a well-tuned roll loop)."""
    omega, zeta = 3.0, 0.7
    return omega**2, 2.0 * zeta * omega, omega**2


def fit_roll_model(
    est: Sequence[RollData],
    val: Sequence[RollData] = (),
    initial_guess: tuple[float, float, float] | None = None,
    max_delay_samples: int = 0,
) -> RollModelFit:
    """Continuous ``b0 / (s^2 + a1 s + a0)`` by simulation-error (output-error) minimisation.

    Method: for parameters ``p = ln(b0, a1, a0)`` (positivity built in), each estimation
    experiment is simulated from its initial state with the exact ZOH
    discretisation of the continuous model (:func:`simulate_roll_model`) at the data's
    own sample time, and ``scipy.optimize.least_squares`` minimises the stacked
    simulation errors ``mu_sim - mu``. This is the maximum-likelihood estimate for white
    measurement noise, unlike an equation-error ARX fit, which noise biases; and it fits
    the NMPC's zero-free structure directly instead of dropping the zero an
    ``nb > 1`` ARX implies. Starts: ``initial_guess`` (typically
    :func:`arx2_to_continuous` of the 2nd-order ARX) and a generic one
    (``omega_n`` 3 rad/s, ``zeta`` 0.7, unit gain); the lower cost wins.

    The parameters are bounded (poles below the Nyquist rate, ``zeta`` below 10), which
    only binds when the data are not second order.

    With ``max_delay_samples > 0`` the fit is repeated (warm-started) for an input dead
    time of ``0..max_delay_samples`` samples of the estimation data and the best is
    kept. This is a diagnostic: the NMPC model has no dead time, and for it the
    delay-free fit (the default) is the better approximation of a loop with one.

    Parameters
    ----------
    est : estimation experiments
    val : held-out experiments for ``fit_val_percent`` (empty: ``nan``)
    initial_guess : ``(b0, a1, a0)`` start, or None
    max_delay_samples : dead-time scan range (samples)
    """
    if not est:
        raise ValueError("no estimation experiments")
    starts = [g for g in (initial_guess, _fallback_guess())
              if g is not None and all(v > 0 and math.isfinite(v) for v in g)]
    dt_ref = est[0].sample_time_s
    lower, upper = _log_bounds(min(d.sample_time_s for d in est))
    def solve(p0: np.ndarray, delay: int) -> tuple[float, np.ndarray, np.ndarray]:
        res = least_squares(
            lambda p: _residuals(p, est, delay * dt_ref),
            np.clip(p0, lower + 1e-9, upper - 1e-9),
            bounds=(lower, upper),
            method="trf",
            max_nfev=200,
        )
        return float(res.cost), res.x, p0

    best: tuple[float, np.ndarray, int, np.ndarray] | None = None
    x_prev = np.zeros(3)
    for delay in range(max_delay_samples + 1):
        # delay 0 from every start; each further delay warm-starts from the previous one
        p0s = [np.log(np.asarray(g, dtype=float)) for g in starts] if delay == 0 else [x_prev]
        cost, x_prev, p0 = min((solve(p0, delay) for p0 in p0s), key=lambda r: r[0])
        if best is None or cost < best[0]:
            best = (cost, x_prev, delay, p0)
    assert best is not None
    _, p, delay, start = best
    b0, a1, a0 = (float(v) for v in np.exp(p))
    delay_s = delay * dt_ref
    fit_val = roll_model_fit_percent(val, b0, a1, a0, delay_s) if val else math.nan
    return RollModelFit(
        b0=b0, a1=a1, a0=a0,
        fit_est_percent=roll_model_fit_percent(est, b0, a1, a0, delay_s),
        fit_val_percent=fit_val,
        delay_s=delay_s,
        initial_guess=tuple(float(v) for v in np.exp(start)),  # type: ignore[arg-type]
        method="output-error least squares on the ZOH-discretised continuous model",
    )


def _log_bounds(sample_time_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on ``ln(b0, a1, a0)``: poles below the Nyquist rate, damping below 10.

    They only matter when the data are not second order (a first-order loop drives a
    second pole towards infinity); they keep that fit finite and fast.
    """
    omega_max = math.pi / sample_time_s
    upper = np.log([10.0 * omega_max**2, 20.0 * omega_max, omega_max**2])
    lower = np.log([1e-6, 1e-6, 1e-3])
    return lower, upper


def _residuals(log_params: np.ndarray, data: Sequence[RollData], delay_s: float) -> np.ndarray:
    b0, a1, a0 = np.exp(log_params)
    out = []
    for d in data:
        out.append(d.simulate(b0, a1, a0, int(round(delay_s / d.sample_time_s))) - d.bank_rad)
    r = np.concatenate(out)
    return np.where(np.isfinite(r), r, 1e6)

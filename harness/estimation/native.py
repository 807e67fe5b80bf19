"""The sensors, the navigation filter and the wind EKF in one compiled C call per guidance step.

:class:`NativePipeline` does what :meth:`SensorSuite.sample
<harness.sensors.suite.SensorSuite.sample>`, :meth:`NavigationFilter.update
<harness.estimation.navigation.NavigationFilter.update>` and :meth:`WindEstimator.update
<harness.estimation.wind.WindEstimator.update>` do in turn, in one ``ctypes`` call:
about a tenth of their interpreted cost, which in the closed loop is the difference between
a tenth and a twentieth of a run's time (``benchmarks/bench_closed_loop.py``).

The Python classes are the definition; the C file :data:`SOURCE_FILE` (shipped beside this
module) is their transcription, statement by
statement in the same order of floating-point operations, and gives the same numbers bit
for bit (``tests/test_estimation_native.py`` compares every output of both on long runs
with turbulence, wind steps, re-initialisations, delayed and missing fixes, a wind
schedule and the ``ideal`` preset; a run's CSV is the same either way). What makes that
hold:

- IEEE double arithmetic in both, and no contraction into fused multiply-adds
  (``-ffp-contract=off``; on x86-64 and on ARM alike);
- ``sin``, ``cos``, ``exp``, ``sqrt``, ``fmod`` of the C library, which CPython's ``math``
  calls too; Python's float ``%`` and ``max`` written out with their exact semantics;
- the random numbers are not drawn here: the pipeline consumes the sensor suite's own
  streams of standard normals (its ``_normal_tuples`` iterators), which Python copies into
  buffers whenever one runs low, so the draws are the suite's, in its order;
- every constant (noise models, filter tuning, gates, limits) and the initial state (the
  GNSS drift and attitude errors the suite drew at its start) is read from the Python
  objects, never written twice.

The pipeline is built from freshly constructed Python objects (:meth:`NativePipeline.build`)
and replaces them for the run: they are not updated. Without a C compiler (or when the
compilation fails) :meth:`NativePipeline.build` returns None with one warning per process,
and :class:`~harness.estimation.knowledge.Knowledge` runs the Python classes: the same
results, slower.
"""

from __future__ import annotations

import ctypes
import itertools

import numpy as np

from harness import native_build
from harness.estimation import wind
from harness.estimation.navigation import NavigationFilter
from harness.estimation.wind import WindEstimator
from harness.sensors import suite
from harness.sensors.suite import SensorSuite

N_IN = 12
"""Inputs per call: ``t, north, east, alt, vn, ve, vd, airspeed, bank, bank_rate, pitch, yaw``
of the true state (s, m, m/s, rad, rad/s; NED, altitude up)."""
N_OUT = 14
"""Outputs per call: navigation ``north, east, down, vn, ve, vd``; wind ``w_n, w_e`` and the
airspeed scale; the sample's measured airspeed, roll, pitch, yaw (wrapped) and roll rate."""

#: Tuples of a stream's normals copied into its buffer per refill.
REFILL_TUPLES: int = 1024

#: Return codes of ``fw_est_step`` besides 0 (done) and the refill bit mask (1 << stream).
STATUS_TIME_BACKWARDS = -1
STATUS_NO_FIRST_FIX = -2

SOURCE_FILE = "pipeline.c"
"""The C source, shipped beside this module (package data)."""


def _config(sensors: SensorSuite, nav: NavigationFilter, west: WindEstimator) -> list[float]:
    """The C context's constants and initial state, in its ``C_*`` order, read from the Python
    objects (the module constants of the three modules included)."""
    return [
        sensors._gnss_rate_hz, sensors._gnss_latency_s, sensors._pos_sigma, sensors._vel_sigma,
        sensors._drift_sigma, sensors._drift_tau, sensors._as_scale, sensors._as_sigma, sensors._att_tau,
        sensors._rate_sigma_rad, sensors._accel_sigma, *sensors._att_sigma, suite.TIME_EPS_S,
        *sensors._drift, *sensors._att_err,
        nav._q2, nav._r_pos, nav._r_vel, nav._keep_s,
        west._qw, west._qk, west._r_tas, west._r_beta, west._period_s, wind.SCHEDULE_EPS_S,
        wind.AIRSPEED_GATE_SD, wind.SIDESLIP_GATE_SD, wind.REINIT_AFTER_S,
        wind.INIT_GROUND_VEL_SIGMA_MPS ** 2, wind.INIT_HEADING_SIGMA_RAD ** 2, wind.INIT_SIDESLIP_SIGMA_RAD ** 2,
        wind.INIT_SCALE_SIGMA ** 2, wind.MAX_WIND_VAR, wind.MAX_SCALE_VAR, *wind.SCALE_LIMITS,
        wind.MIN_BODY_X_SPEED_MPS, wind.SCALE_LEARN_MIN_BANK_RAD,
    ]


N_CFG = 44
"""Length of :func:`_config` (the C enum's ``N_CFG``)."""


def _declare(lib: ctypes.CDLL) -> None:
    vp = ctypes.c_void_p
    lib.fw_est_create.restype, lib.fw_est_create.argtypes = vp, [vp]
    lib.fw_est_free.restype, lib.fw_est_free.argtypes = None, [vp]
    lib.fw_est_set_stream.restype = None
    lib.fw_est_set_stream.argtypes = [vp, ctypes.c_int, vp, ctypes.c_long]
    lib.fw_est_stream_pos.restype, lib.fw_est_stream_pos.argtypes = ctypes.c_long, [vp, ctypes.c_int]
    lib.fw_est_resets.restype, lib.fw_est_resets.argtypes = ctypes.c_long, [vp]
    lib.fw_est_step.restype, lib.fw_est_step.argtypes = ctypes.c_int, [vp, vp, vp]


def _library() -> ctypes.CDLL | None:
    """The compiled pipeline (built once per cache, loaded once per process), or None."""
    return native_build.load_library(
        native_build.package_source(__package__, SOURCE_FILE), "fw_estimation", what="estimation", declare=_declare,
        fallback="running the Python sensors and estimators (the same numbers, slower)")


class NativePipeline(native_build.NativeHandle):
    """Sensors, navigation filter and wind EKF of one run in one C call (module docstring).

    Build with :meth:`build`; call :meth:`step` once per guidance step.

    Attributes
    ----------
    inputs : the true state of the call, :data:`N_IN` doubles (filled by the caller)
    outputs : the estimates of the last call, :data:`N_OUT` doubles
    """

    def __init__(self, lib: ctypes.CDLL, sensors: SensorSuite, nav: NavigationFilter,
                 west: WindEstimator) -> None:
        cfg = _config(sensors, nav, west)
        if len(cfg) != N_CFG:
            raise RuntimeError(f"estimation: {len(cfg)} constants for {N_CFG} slots")
        self._cfg = native_build.doubles(cfg)  # read by fw_est_create
        super().__init__(lib, "fw_est", ctypes.addressof(self._cfg))
        #: the suite's normal streams (iterators of tuples), continued exactly where it left
        #: them, in the C side's stream order (0 GNSS, 1 airspeed, 2 attitude, 3 IMU)
        self._streams = [sensors._z_gnss, sensors._z_air, sensors._z_att, sensors._z_imu]
        self._buffers: list[np.ndarray] = [np.zeros(0)] * len(self._streams)
        self.inputs = (ctypes.c_double * N_IN)()
        self.outputs = (ctypes.c_double * N_OUT)()
        step = lib.fw_est_step
        ctx, inp, out = self._ctx, ctypes.addressof(self.inputs), ctypes.addressof(self.outputs)
        # the bound call holds this handle (its default), so the C state it points at lives
        # as long as the call does, even when only the call is kept
        self._call = lambda _handle=self: step(ctx, inp, out)
        self._t_prev: float | None = None

    @classmethod
    def build(cls, sensors: SensorSuite, nav: NavigationFilter, west: WindEstimator) -> NativePipeline | None:
        """The compiled pipeline continuing these freshly built objects, or None without a
        compiled library (see the module docstring)."""
        lib = _library()
        return cls(lib, sensors, nav, west) if lib is not None else None

    def _refill(self, mask: int) -> None:
        """Copy the next normals of each stream in ``mask`` into a new buffer, after the ones
        not yet used."""
        for k, it in enumerate(self._streams):
            if mask & (1 << k):
                left = self._buffers[k][self._lib.fw_est_stream_pos(self._ctx, k):]
                drawn = [z for tup in itertools.islice(it, REFILL_TUPLES) for z in tup]
                buf = np.concatenate([left, np.array(drawn, dtype=float)])
                self._buffers[k] = buf  # kept alive here: the C context points into it
                self._lib.fw_est_set_stream(self._ctx, k, buf.ctypes.data, buf.size)

    def step(self) -> list[float]:
        """One guidance step on :attr:`inputs`; returns :attr:`outputs` as a list (see :data:`N_OUT`).

        Raises
        ------
        ValueError : the sample time went backwards, or the first sample had no GNSS fix
        """
        code = self._call()
        while code > 0:  # a stream ran low: nothing was done, refill and call again
            self._refill(code)
            code = self._call()
        if code < 0:
            t = self.inputs[0]
            if code == STATUS_TIME_BACKWARDS:
                raise ValueError(f"sensor sample times must increase: {t} after {self._t_prev}")
            raise ValueError(f"navigation filter needs a GNSS fix in its first sample (t = {t} s)")
        self._t_prev = self.inputs[0]
        return self.outputs[:]

    @property
    def resets(self) -> int:
        """Re-initialisations of the wind estimate so far (:attr:`WindEstimator.resets`)."""
        return int(self._lib.fw_est_resets(self._ctx))

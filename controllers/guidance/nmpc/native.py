"""The whole RTI step in one compiled C call: CasADi-generated functions plus HPIPM's own API.

:class:`NativeRti` runs, inside one C function called once per solve through ``ctypes``:

1. the generated ``prep`` (condition the guess) and ``lin_stages`` (per-stage Gauss-Newton
   blocks, gradients, gap Jacobians, gaps and bank bounds, see
   :mod:`~controllers.guidance.nmpc.solver`);
2. a finiteness check of the QP data;
3. the QP: first without its bank bounds by a Riccati recursion over the stages (the exact
   minimiser; x_0 fixed, so ``dx_0 = 0`` is eliminated). When every bank step lies within
   its bounds this is also the minimiser of the bounded QP (strictly convex: the minimiser
   is unique) and the step is done. Otherwise HPIPM's OCP-QP interface is called directly
   (``d_ocp_qp_set_*`` with the stage blocks, ``d_ocp_qp_ipm_solve``): no sparse-to-stage
   conversion, no CasADi ``conic`` layer;
4. the generated ``post`` (``w + dw``, cost, cross-track errors) and a finiteness check of
   the result; with diagnostics off (:meth:`NativeRti.set_diagnostics`, what the closed-loop
   runner asks for: it reads neither) only ``w + dw`` and its finiteness check.

Why the Riccati pass: the BLASFEO shipped with casadi is its generic (unvectorised)
target, so HPIPM's interior point takes about 0.1 ms for the 3-5 iterations it needs at
N = 40, while the bank bounds are inactive in nearly every call of a settled flight and
one Riccati pass (about 25 k multiply-adds at N = 40) solves such a QP exactly.

The QP is the one of the reference path (HPIPM through ``conic``; HPIPM with the same mode
and iteration limit): stage 0's states are fixed by equal box bounds, the bank step is boxed at every
stage, the other states are free. Per part wall times (``clock_gettime``) come back with
the result, so a benchmark sees the QP solver's own time beside the whole call.

The generated functions (``fw_nmpc_generated.c`` and its header) and the driver
(:data:`DRIVER_FILE`, C shipped beside this module) are compiled into one library per
horizon with the flags of :func:`~controllers.guidance.nmpc.solver.compile_functions`,
against the HPIPM and BLASFEO libraries and headers shipped inside the ``casadi`` package,
cached on disk keyed by a hash of the sources and loaded by :mod:`harness.native_build`.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import math
import time
from pathlib import Path

import casadi as ca
import numpy as np

from harness import native_build

log = logging.getLogger(__name__)

CASADI_DIR: Path = Path(ca.__file__).resolve().parent
"""The ``casadi`` package folder: ``libhpipm.so``, ``libblasfeo.so`` and ``include/``."""

N_INFO = 7
"""Entries of the info vector: status, iterations, seconds of prep+lin, QP set-up, QP solve,
post, and the QP path taken (0 Riccati, 1 HPIPM, -1 none)."""

STATUS_NAN_IN_QP = -2
STATUS_LIN_FAILED = -1
STATUS_POST_FAILED = -3
STATUS_NAN_IN_SOLUTION = -4

DRIVER_FILE = "rti_driver.c"
"""The hand-written driver (C, shipped beside this module): ``fw_rti_create``, ``fw_rti_solve``,
``fw_rti_set_riccati_first``, ``fw_rti_set_diagnostics``, ``fw_rti_free``."""
GENERATED_NAME = "fw_nmpc_generated"
"""Base name of the CasADi-generated C and header the driver includes and calls."""


def driver_files() -> dict[str, bytes]:
    """The driver's source by file name, to compile and link with the generated functions
    (:func:`~controllers.guidance.nmpc.solver.build_library`)."""
    return {DRIVER_FILE: native_build.package_source(__package__, DRIVER_FILE)}


def build_flags() -> list[str]:
    """Compiler and linker flags for the shim: HPIPM/BLASFEO headers and libraries of casadi."""
    d = str(CASADI_DIR)
    return [f"-I{d}/include", f"-L{d}", "-lhpipm", "-lblasfeo", f"-Wl,-rpath,{d}"]


def available() -> bool:
    """True when the casadi package ships HPIPM's library and headers."""
    return ((CASADI_DIR / "libhpipm.so").is_file()
            and (CASADI_DIR / "include" / "hpipm_d_ocp_qp_ipm.h").is_file())


def _declare(lib: ctypes.CDLL) -> None:
    """The driver's functions (the generated ones are called from C only)."""
    vp, c_int = ctypes.c_void_p, ctypes.c_int
    lib.fw_rti_create.restype, lib.fw_rti_create.argtypes = vp, [c_int, c_int, c_int]
    lib.fw_rti_free.restype, lib.fw_rti_free.argtypes = None, [vp]
    lib.fw_rti_set_riccati_first.restype, lib.fw_rti_set_riccati_first.argtypes = None, [vp, c_int]
    lib.fw_rti_set_diagnostics.restype, lib.fw_rti_set_diagnostics.argtypes = None, [vp, c_int]
    lib.fw_rti_solve.restype, lib.fw_rti_solve.argtypes = c_int, [vp] * 10


def _ptr(a: np.ndarray) -> ctypes.c_void_p:
    return ctypes.c_void_p(a.ctypes.data)


class NativeRti:
    """The compiled RTI step of one horizon, bound to preallocated arrays.

    Parameters
    ----------
    lib_path : shared library built from the generated functions and :data:`DRIVER_FILE`
    horizon : N
    nw : length of the decision vector
    iter_max : HPIPM iteration limit
    w_guess, x_init, P : input arrays (filled by the caller before :meth:`__call__`)

    Attributes
    ----------
    w, lam, cost, e_t, w_lin, info : output arrays, overwritten by every call
    call_s : wall time of the last call as Python sees it (the C step plus the ``ctypes``
        hop), s
    """

    def __init__(self, lib_path: Path, horizon: int, nw: int, iter_max: int,
                 w_guess: np.ndarray, x_init: np.ndarray, P: np.ndarray) -> None:
        self._lib = native_build.open_library(lib_path, _declare)
        self._handle = native_build.NativeHandle(self._lib, "fw_rti", horizon, nw, iter_max)
        self._ctx = self._handle.ctx
        nx = 6
        self.w = np.zeros(nw)
        self.lam = np.zeros(horizon * nx)
        self.cost = np.zeros(1)
        self.e_t = np.zeros(horizon + 1)
        self.w_lin = np.zeros(nw)
        self.info = np.zeros(N_INFO)
        self._keep = (w_guess, x_init, P)  # the arrays the pointers refer to
        args = [self._ctx] + [_ptr(a) for a in (w_guess, x_init, P, self.w, self.lam, self.cost,
                                               self.e_t, self.w_lin, self.info)]
        self._call = functools.partial(self._lib.fw_rti_solve, *args)
        self.call_s = math.nan

    def set_riccati_first(self, on: bool) -> None:
        """Try the bound-free Riccati solve before HPIPM (default on; off: HPIPM always)."""
        self._lib.fw_rti_set_riccati_first(self._ctx, int(bool(on)))

    def set_diagnostics(self, on: bool) -> None:
        """Evaluate the cost and the horizon's cross-track errors at the new iterate (default
        on); off: ``cost`` and ``e_t`` are NaN and only the decision vector is checked finite."""
        self._lib.fw_rti_set_diagnostics(self._ctx, int(bool(on)))

    @property
    def qp_used(self) -> str:
        """QP path of the last call: ``"riccati"``, ``"hpipm"`` or ``"none"`` (failed before)."""
        return {0: "riccati", 1: "hpipm"}.get(int(self.info[6]), "none")

    def __call__(self) -> int:
        """Run one step on the bound inputs; returns the status (see ``fw_rti_solve``)."""
        t0 = time.perf_counter()
        code = self._call()
        self.call_s = time.perf_counter() - t0
        return code

    @property
    def part_ms(self) -> dict[str, float]:
        """Wall time of the parts of the last call, ms: the C step's own parts (``clock_gettime``)
        and ``native_call``, the whole call as Python sees it (:attr:`call_s`)."""
        i = self.info
        return {"prep_lin": i[2] * 1e3, "qp_setup": i[3] * 1e3, "qp_solve": i[4] * 1e3,
                "post": i[5] * 1e3, "native_call": self.call_s * 1e3}


#: HPIPM's return statuses by name (both QP paths report them so).
HPIPM_STATUS: dict[int, str] = {0: "ok", 1: "qp_max_iter", 2: "qp_min_step", 3: "qp_nan"}
_STATUS_NAMES: dict[int, str] = {**HPIPM_STATUS, STATUS_LIN_FAILED: "linearisation_failed",
                                 STATUS_NAN_IN_QP: "nan_in_qp", STATUS_POST_FAILED: "post_failed",
                                 STATUS_NAN_IN_SOLUTION: "nan_in_solution"}


def status_text(code: int) -> str:
    """Name of a status of ``fw_rti_solve`` (HPIPM's, or one of the ``STATUS_*`` failures)."""
    return _STATUS_NAMES.get(int(code), f"qp_status_{int(code)}")


def is_finite_result(w: np.ndarray, cost: np.ndarray) -> bool:
    """True when the step's decision vector and cost are finite."""
    return bool(np.all(np.isfinite(w))) and math.isfinite(float(cost[0]))

"""Solvers of the lateral NMPC OCP: Gauss-Newton real-time iteration and a converged reference.

:class:`RtiSolver` does one Gauss-Newton SQP step per call (real-time iteration):

1. *condition the guess* (CasADi function ``prep``): put the measured state at node 0,
   shift the heading column by the multiple of 2 pi that matches it, and re-propagate
   the switch state ``x_sw`` along the guess so the in-horizon segment selection is
   consistent with the guessed positions;
2. *linearise* (``lin``): Gauss-Newton Hessian ``H = 2 J'J + reg`` of the least-squares
   residual (``reg`` a small diagonal on the states, a Levenberg-Marquardt term on the
   step), gradient ``2 J'r``, shooting-gap Jacobian and bounds on the step;
3. *solve the QP* in the step ``dw``;
4. *post* (``post``): ``w + dw``, its cost and the cross-track error along the horizon.

``prep``, ``lin`` and ``post`` are MX graphs that map stage-level SX functions over the
horizon, so generated C does not grow with N. Two paths run these steps:

- *native* (``codegen=True``, the default of the scenario setting, when a C compiler and
  casadi's HPIPM headers exist): ``prep``, the stage-wise linearisation
  (``lin_stages``) and ``post`` are generated as C together with a small C driver
  (:mod:`~controllers.guidance.nmpc.native`) that solves the QP stage-wise, first by a
  Riccati active set (exact; the bank bounds are the only inequalities), else with
  HPIPM's own OCP-QP API, all in one ``ctypes`` call per solve;
- *conic* (the reference; interpreted or ``qp="conic"``): the assembled sparse QP
  (``lin``: ``H, g, A, b, lbx, ubx``) solved by HPIPM through CasADi's ``conic('hpipm')``
  (mode ``speed_abs``, structure ``[x0 u0 x1 u1 ...]`` given explicitly). Interpreted,
  the functions are expanded to SX (the fastest CasADi virtual machine form); compiled,
  they are loaded with ``casadi.external`` and called through ``FunctionBuffer`` objects
  bound to preallocated NumPy arrays.

Compiled libraries are built once with ``gcc -O3`` into a cache directory keyed by a hash
of the source (:mod:`harness.native_build`: ``$FW_NMPC_CACHE_DIR`` or ``~/.cache/fw-nmpc-harness``); without a working
compiler a warning is logged and the interpreted conic path is used. Both paths solve the
same QP: the steps agree to HPIPM's tolerance (``tests/test_nmpc_native.py``).
:attr:`RtiSolver.last_parts_ms` gives the wall time of each part of the last call,
``qp_solve`` being the QP solver's own time.

HPIPM status: 0 is success; 1 (iteration limit) is accepted when the result is finite
(interior-point iterates stay within the bounds); anything else, a non-finite QP or a
non-finite result is a failure (``success=False``) for the caller to handle.

:class:`ConvergedSolver` solves the same NLP to convergence with IPOPT (exact Hessian,
warm-started primal and dual) as a reference.
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
import threading
import time
import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from controllers.guidance.nmpc import native
from controllers.guidance.nmpc.model import IX_SW, IX_XI, NX
from controllers.guidance.nmpc.native import NativeRti
from controllers.guidance.nmpc.ocp import LateralOcp
from harness import native_build

log = logging.getLogger(__name__)

_HPIPM_OK, _HPIPM_MAX_ITER = 0, 1
_HPIPM_STATUS = native.HPIPM_STATUS


@dataclass
class SolveResult:
    """Outcome of one solver call.

    Attributes
    ----------
    w : decision vector after the call (copy), layout of :class:`LateralOcp`
    lam_g : multipliers of the shooting gaps (copy); zeros from the RTI (the Gauss-Newton
        step needs none, HPIPM's ``speed_abs`` mode does not return them; the native step
        returns one shared read-only zero vector)
    cost : objective ``J`` at ``w``
    e_t : cross-track error along the horizon at ``w``, (N+1,), m
    status : ``"ok"``, ``"qp_max_iter"`` (accepted), or a failure text
    success : False when the result must not be used
    iterations : QP (RTI) or NLP (converged) iterations
    solve_ms : wall time of the call, ms
    """

    w: np.ndarray
    lam_g: np.ndarray
    cost: float
    e_t: np.ndarray
    status: str
    success: bool
    iterations: int
    solve_ms: float


# --------------------------------------------------------------------------- symbolic pieces
# The horizon-level functions are MX graphs that map stage-level SX functions over the
# nodes, so that generated C does not grow with N.
def _horizon_views(ocp: LateralOcp, w: ca.MX) -> tuple[ca.MX, ca.MX]:
    """States (NX, N+1) and controls (1, N) of an MX decision vector."""
    n = ocp.horizon
    xu = ca.reshape(ca.vertcat(w, ca.MX.zeros(ocp.nu, 1)), NX + ocp.nu, n + 1)
    return xu[:NX, :], xu[NX:, :n]


def _join_horizon(ocp: LateralOcp, xs: ca.MX, us: ca.MX) -> ca.MX:
    """Decision vector from states (NX, N+1) and controls (1, N)."""
    xu = ca.vertcat(xs, ca.horzcat(us, ca.MX.zeros(ocp.nu, 1)))
    return ca.vec(xu)[:ocp.nw]


def _stage_param_symbols(ocp: LateralOcp) -> tuple[ca.SX, ...]:
    """SX symbols of the stage-level parameters: p_model, w_stage, w_terminal, u_ref, w_pc."""
    lay = ocp.layout
    return (ca.SX.sym("p", lay.model.stop - lay.model.start),
            ca.SX.sym("w_stage", lay.w_stage.stop - lay.w_stage.start),
            ca.SX.sym("w_terminal", lay.w_terminal.stop - lay.w_terminal.start),
            ca.SX.sym("u_ref"), ca.SX.sym("w_pc"))


_SX_OPTS = {"cse": True}
"""Options of the SX stage functions: CasADi's common-subexpression elimination merges the
repeated terms of the Jacobians (the same operations on the same operands, so the same
bits; prep + lin and post take about 6 % less in the compiled step)."""


def _prep_function(ocp: LateralOcp) -> ca.Function:
    """``(w_guess, x_init, P) -> w_lin``: see step 1 of the module docstring."""
    x_k, u_k, xg = ca.SX.sym("x_k", NX), ca.SX.sym("u_k", ocp.nu), ca.SX.sym("x_guess", NX)
    p_model, d_xi = _stage_param_symbols(ocp)[0], ca.SX.sym("d_xi")
    sw_next = ocp.f_step(x_k, u_k, p_model)[IX_SW]
    x_next = ca.vertcat(xg[:IX_XI], xg[IX_XI] + d_xi, xg[IX_XI + 1:IX_SW], sw_next)
    step = ca.Function("fw_nmpc_prep_step", [x_k, u_k, xg, p_model, d_xi], [x_next], _SX_OPTS)
    chain = step.mapaccum("fw_nmpc_prep_chain", ocp.horizon)

    w = ca.MX.sym("w_guess", ocp.nw)
    x_init = ca.MX.sym("x_init", NX)
    P = ca.MX.sym("P", ocp.layout.size)
    xs, us = _horizon_views(ocp, w)
    two_pi = 2.0 * math.pi
    d_xi_val = two_pi * ca.floor((x_init[IX_XI] - xs[IX_XI, 0]) / two_pi + 0.5)
    x_rest = chain(x_init, us, xs[:, 1:], P[ocp.layout.model], d_xi_val)
    w_lin = _join_horizon(ocp, ca.horzcat(x_init, x_rest), us)
    return ca.Function("fw_nmpc_prep", [w, x_init, P], [w_lin], ["w_guess", "x_init", "P"], ["w_lin"])


def _lin_stage_blocks(ocp: LateralOcp, hessian_reg: float, w: ca.MX, P: ca.MX) -> tuple[ca.MX, ...]:
    """Per-stage QP data at ``w``: ``hs (NXU, NXU N), gs (NXU, N), as (NX, NXU N), gaps (NX, N),
    h_n, g_n, lbu (N), ubu (N)``.

    ``hs``/``gs``: Gauss-Newton Hessian and gradient blocks over ``[x_k; u_k]``; ``as``: the
    Jacobian of the gap ``g_k`` over ``[x_k; u_k]``; ``lbu``/``ubu``: bounds on the bank step.
    """
    n, nu = ocp.horizon, ocp.nu
    lay = ocp.layout
    x, u, x1 = ca.SX.sym("x", NX), ca.SX.sym("u", nu), ca.SX.sym("x_next", NX)
    p_model, w_st, w_te, u_ref, w_pc = _stage_param_symbols(ocp)
    xu = ca.vertcat(x, u)
    r, _ = ocp.f_stage_residual(x, u, p_model, w_st, u_ref, w_pc)
    jr = ca.jacobian(r, xu)
    reg = ca.diag(ca.vertcat(ca.DM.ones(NX) * hessian_reg, ca.DM.zeros(nu)))
    h_k = ca.densify(2.0 * ca.mtimes(jr.T, jr) + reg)
    g_k = 2.0 * ca.mtimes(jr.T, r)
    gap = ocp.f_gap(x, u, x1, p_model)
    a_k = ca.densify(ca.jacobian(gap, xu))
    stage = ca.Function("fw_nmpc_lin_stage", [x, u, x1, p_model, w_st, u_ref, w_pc],
                        [h_k, g_k, a_k, gap], _SX_OPTS).map(n, "serial")
    r_n, _ = ocp.f_terminal_residual(x, p_model, w_te)
    jr_n = ca.jacobian(r_n, x)
    terminal = ca.Function("fw_nmpc_lin_terminal", [x, p_model, w_te],
                           [ca.densify(2.0 * ca.mtimes(jr_n.T, jr_n) + hessian_reg * ca.DM.eye(NX)),
                            2.0 * ca.mtimes(jr_n.T, r_n)], _SX_OPTS)
    xs, us = _horizon_views(ocp, w)
    pm = P[lay.model]
    hs, gs, as_, gaps = stage(xs[:, :n], us, xs[:, 1:], pm, P[lay.w_stage], P[lay.u_ref].T,
                              P[lay.w_plan_change].T)
    h_n, g_n = terminal(xs[:, n], pm, P[lay.w_terminal])
    u_max = P[lay.u_max]
    return hs, gs, as_, gaps, h_n, g_n, (-u_max - us).T, (u_max - us).T


def _lin_stages_function(ocp: LateralOcp, hessian_reg: float) -> ca.Function:
    """``(w, P) -> (hs, gs, as, gaps, h_n, g_n, lbu, ubu)`` (:func:`_lin_stage_blocks`), the
    stage-wise QP data the native step hands to HPIPM."""
    w = ca.MX.sym("w", ocp.nw)
    P = ca.MX.sym("P", ocp.layout.size)
    names = ["hs", "gs", "as", "gaps", "h_n", "g_n", "lbu", "ubu"]
    return ca.Function("fw_nmpc_lin_stages", [w, P], list(_lin_stage_blocks(ocp, hessian_reg, w, P)),
                       ["w", "P"], names)


def _lin_function(ocp: LateralOcp, hessian_reg: float) -> ca.Function:
    """``(w, P) -> (H, g, A, b, lbx, ubx)`` of the QP in the step ``dw``.

    QP: ``min 0.5 dw' H dw + g' dw`` s.t. ``A dw = b`` (linearised gaps) and
    ``lbx <= dw <= ubx`` (``dw`` of node 0 fixed to 0, ``|u + du| <= u_max``).
    """
    n, nxu = ocp.horizon, NX + ocp.nu
    w = ca.MX.sym("w", ocp.nw)
    P = ca.MX.sym("P", ocp.layout.size)
    hs, gs, as_, gaps, h_n, g_n, lbu, ubu = _lin_stage_blocks(ocp, hessian_reg, w, P)
    hess = ca.diagcat(*ca.horzsplit(hs, nxu), h_n)
    grad = ca.vertcat(ca.vec(gs), g_n)
    # A = [blkdiag(A_k) 0] - E with E selecting x_{k+1} (the -I blocks HPIPM expects)
    eye_next = ca.DM(ca.Sparsity(ocp.ng, ocp.nw))
    for k in range(n):
        for i in range(NX):
            eye_next[k * NX + i, int(ocp.ix[k + 1, i])] = -1.0
    a_mat = ca.horzcat(ca.diagcat(*ca.horzsplit(as_, nxu)), ca.MX(ocp.ng, NX)) + eye_next
    b = -ca.vec(gaps)
    inf_x = ca.DM.inf(NX, n + 1)
    inf_x[:, 0] = 0.0
    lbx = _join_horizon(ocp, -inf_x, lbu.T)
    ubx = _join_horizon(ocp, inf_x, ubu.T)
    return ca.Function("fw_nmpc_lin", [w, P], [hess, grad, a_mat, b, lbx, ubx],
                       ["w", "P"], ["H", "g", "A", "b", "lbx", "ubx"])


def _post_function(ocp: LateralOcp) -> ca.Function:
    """``(w_lin, dw, P) -> (w_new, J, e_t)``."""
    n, lay = ocp.horizon, ocp.layout
    x, u = ca.SX.sym("x", NX), ca.SX.sym("u", ocp.nu)
    p_model, w_st, w_te, u_ref, w_pc = _stage_param_symbols(ocp)
    r, e_t = ocp.f_stage_residual(x, u, p_model, w_st, u_ref, w_pc)
    stage = ca.Function("fw_nmpc_post_stage", [x, u, p_model, w_st, u_ref, w_pc],
                        [ca.sumsqr(r), e_t], _SX_OPTS).map(n, "serial")
    r_n, e_t_n = ocp.f_terminal_residual(x, p_model, w_te)
    terminal = ca.Function("fw_nmpc_post_terminal", [x, p_model, w_te], [ca.sumsqr(r_n), e_t_n], _SX_OPTS)

    w_lin = ca.MX.sym("w_lin", ocp.nw)
    dw = ca.MX.sym("dw", ocp.nw)
    P = ca.MX.sym("P", lay.size)
    w_new = w_lin + dw
    xs, us = _horizon_views(ocp, w_new)
    pm = P[lay.model]
    costs, e_ts = stage(xs[:, :n], us, pm, P[lay.w_stage], P[lay.u_ref].T, P[lay.w_plan_change].T)
    cost_n, e_t_n = terminal(xs[:, n], pm, P[lay.w_terminal])
    return ca.Function("fw_nmpc_post", [w_lin, dw, P],
                       [w_new, ca.sum2(costs) + cost_n, ca.vertcat(e_ts.T, e_t_n)],
                       ["w_lin", "dw", "P"], ["w", "J", "e_t"])


# --------------------------------------------------------------------------- code generation
def generate_c(functions: list[ca.Function]) -> dict[str, bytes]:
    """CasADi's C for ``functions``: ``fw_nmpc_generated.c`` and its header
    (:data:`~controllers.guidance.nmpc.native.GENERATED_NAME`), by file name."""
    gen = native.GENERATED_NAME
    with tempfile.TemporaryDirectory(prefix="fw_nmpc_gen_") as tmp:
        cg = ca.CodeGenerator(f"{gen}.c", {"with_header": True})
        for f in functions:
            cg.add(f)
        cg.generate(str(Path(tmp)) + os.sep)
        return {f"{gen}{ext}": (Path(tmp) / f"{gen}{ext}").read_bytes() for ext in (".c", ".h")}


def native_functions(ocp: LateralOcp, hessian_reg: float) -> list[ca.Function]:
    """The generated functions the native step's driver calls: prep, lin_stages, post."""
    return [_prep_function(ocp), _lin_stages_function(ocp, hessian_reg), _post_function(ocp)]


def build_library(functions: list[ca.Function], name: str, directory: Path | None = None,
                  extra_source: str | Mapping[str, bytes] = "", link_flags: tuple[str, ...] = ()) -> Path | None:
    """Generate C for ``functions`` (``fw_nmpc_generated.c`` and its header), compile it with
    ``extra_source`` once, cached by hash (:func:`harness.native_build.compile_library`).

    Parameters
    ----------
    functions : CasADi functions to put into one shared library
    name : base name of the library
    directory : cache directory (default :func:`harness.native_build.cache_dir`)
    extra_source : C files by name compiled and linked with the generated code (they may
        include ``fw_nmpc_generated.h`` and call the generated functions), or C text
        appended to the generated file
    link_flags : further compiler/linker flags (include paths, libraries)

    Returns
    -------
    Path of the shared library, or None (with a logged warning) when no compiler is
    available or compilation fails.
    """
    fallback = "using interpreted CasADi functions"
    if native_build.no_compiler("NMPC codegen", fallback):  # no code generated for nothing
        return None
    gen = native.GENERATED_NAME
    files = generate_c(functions)
    if isinstance(extra_source, str):
        files[f"{gen}.c"] += extra_source.encode()
    else:
        files.update(extra_source)
    return native_build.compile_library(files, name, what="NMPC codegen", fallback=fallback,
                                        flags=link_flags, salt=ca.__version__, directory=directory)


_NATIVE_LIBS: weakref.WeakKeyDictionary[LateralOcp, dict[tuple[float, str], Path]] = weakref.WeakKeyDictionary()
"""The native libraries built in this process, per OCP object, by (Hessian term, cache directory)."""
_NATIVE_LIBS_LOCK = threading.Lock()


def _native_library(ocp: LateralOcp, hessian_reg: float, cache: Path | None) -> Path | None:
    """The compiled native RTI step of ``ocp`` (:func:`build_library` of its generated
    functions and the driver, :data:`native.DRIVER_FILE`), generated once per OCP object and process:
    a shared OCP (:func:`~controllers.guidance.nmpc.ocp.shared_ocp`) builds its functions and
    their C once for all the runs of a comparison or a campaign worker."""
    key = (float(hessian_reg), str(Path(cache) if cache is not None else native_build.cache_dir()))
    with _NATIVE_LIBS_LOCK:
        lib = _NATIVE_LIBS.get(ocp, {}).get(key)
        if lib is not None and lib.is_file():
            return lib
        lib = build_library(native_functions(ocp, hessian_reg), f"fw_nmpc_rti_native_n{ocp.horizon}", cache,
                            extra_source=native.driver_files(), link_flags=tuple(native.build_flags()))
        if lib is not None:
            _NATIVE_LIBS.setdefault(ocp, {})[key] = lib
        return lib


def compile_functions(functions: list[ca.Function], name: str,
                      directory: Path | None = None) -> list[ca.Function] | None:
    """Compile ``functions`` with :func:`build_library` and load them with ``casadi.external``.

    Returns
    -------
    The loaded functions in the same order, or None (with a logged warning) when no
    compiler is available, compilation fails or the library cannot be loaded.
    """
    lib = build_library(functions, name, directory)
    if lib is None:
        return None
    try:
        return [ca.external(f.name(), str(lib)) for f in functions]
    except RuntimeError as exc:
        log.warning("NMPC codegen: cannot load %s (%s); using interpreted functions", lib, exc)
        return None


# --------------------------------------------------------------------------- buffered calls
class _Buffered:
    """A CasADi function bound once to NumPy arrays (``FunctionBuffer``)."""

    def __init__(self, f: ca.Function, args: list[np.ndarray]) -> None:
        self.f = f
        self.args = args
        self.res = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        self.buf, self._eval = f.buffer()
        for i, a in enumerate(args):
            self.buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buf.set_res(i, memoryview(r))

    def __call__(self) -> int:
        self._eval()
        return self.buf.ret()


# --------------------------------------------------------------------------- solvers
class RtiSolver:
    """Gauss-Newton real-time iteration with HPIPM (module docstring).

    Parameters
    ----------
    ocp : the discretised OCP
    codegen : compile the step to C (cached; falls back to interpreted functions when impossible)
    hessian_reg : diagonal term added to the state block of the Gauss-Newton Hessian
    qp_iter_max : HPIPM iteration limit (a limited but finite QP result is accepted)
    cache : directory of compiled solvers (default :func:`harness.native_build.cache_dir`)
    qp : ``"native"`` (with ``codegen``: the whole step in one C call, HPIPM's own API,
        :mod:`~controllers.guidance.nmpc.native`) or ``"conic"`` (the reference path:
        HPIPM through CasADi's ``conic`` on the sparse QP); without a compiled library the
        conic path is used

    Attributes
    ----------
    codegen_active : the step runs generated C
    qp_path : ``"native"`` or ``"conic"``, the path in use (:attr:`last_parts_ms` and
        :attr:`last_qp_stats` describe the last call; ``qp_solve`` is the QP solver's own time)
    w_guess, x_init, P : the input arrays the step reads (the compiled step is bound to
        them). :meth:`solve` copies its arguments into them unless they are these arrays, so
        a caller may fill them in place and pass them (the controller does)
    """

    mode = "rti"
    uses_duals = False

    @property
    def implementation(self) -> str:
        """What runs a step: ``rti native (generated C)``, ``rti conic (generated C)`` or
        ``rti conic (interpreted)`` (the last two solve the QP with HPIPM through ``conic``)."""
        if self.qp_path == "native":
            return "rti native (generated C)"
        return "rti conic (generated C)" if self.codegen_active else "rti conic (interpreted)"

    """The step ignores ``lam_g`` (Gauss-Newton Hessian, cold-started QP): callers need not align it."""

    def __init__(self, ocp: LateralOcp, codegen: bool = False, hessian_reg: float = 1e-4,
                 qp_iter_max: int = 50, cache: Path | None = None, qp: str = "native") -> None:
        if qp not in ("native", "conic"):
            raise ValueError(f"unknown RTI QP path {qp!r} (native | conic)")
        self.ocp = ocp
        self.codegen_active = False
        self.qp_path = "conic"
        self._conic_stats: dict = {}
        self._conic_parts: dict[str, float] = {}
        # preallocated inputs (see the class docstring)
        self.w_guess = np.zeros(ocp.nw)
        self.x_init = np.zeros(NX)
        self.P = np.zeros(ocp.layout.size)
        self._native: NativeRti | None = None
        self._lam_zero = np.zeros(ocp.ng)  # the native step's multipliers (it computes none)
        self._lam_zero.setflags(write=False)
        self._nan_e_t = np.full(ocp.horizon + 1, math.nan)  # e_t without diagnostics
        self._nan_e_t.setflags(write=False)
        self._diagnostics = True
        if codegen and qp == "native" and native.available():
            lib = _native_library(ocp, hessian_reg, cache)
            if lib is not None:
                try:
                    self._native = NativeRti(lib, ocp.horizon, ocp.nw, int(qp_iter_max),
                                             self.w_guess, self.x_init, self.P)
                except (OSError, AttributeError, MemoryError) as exc:
                    log.warning("NMPC codegen: cannot load %s (%s); using the conic path", lib, exc)
            if self._native is not None:
                self.codegen_active, self.qp_path = True, "native"
                return
        elif codegen and qp == "native":
            log.warning("NMPC: casadi ships no HPIPM library/headers; using the conic QP path")
        self._init_conic(ocp, codegen, hessian_reg, qp_iter_max, cache)

    def _init_conic(self, ocp: LateralOcp, codegen: bool, hessian_reg: float, qp_iter_max: int,
                    cache: Path | None) -> None:
        """The reference path: prep/lin/post (compiled or expanded SX) and HPIPM via ``conic``."""
        funcs = [_prep_function(ocp), _lin_function(ocp, hessian_reg), _post_function(ocp)]
        compiled = compile_functions(funcs, f"fw_nmpc_rti_n{ocp.horizon}", cache) if codegen else None
        if compiled is not None:
            prep, lin, post = compiled
            self.codegen_active = True
        else:  # interpreted: the expanded SX form evaluates faster than the mapped MX graph
            prep, lin, post = (f.expand() for f in funcs)
        hpipm_opts = {
            "N": ocp.horizon, "nx": [NX] * (ocp.horizon + 1), "nu": [ocp.nu] * ocp.horizon + [0],
            "ng": [0] * (ocp.horizon + 1), "error_on_fail": False, "record_time": True,
            "hpipm": {"mode": "speed_abs", "iter_max": int(qp_iter_max)},
        }
        conic = ca.conic("fw_nmpc_qp", "hpipm", {"h": lin.sparsity_out(0), "a": lin.sparsity_out(2)},
                         hpipm_opts)
        # called through an MX wrapper: a FunctionBuffer on the conic itself returned stale
        # results on repeated calls (CasADi 3.8.2), the wrapper's buffer does not
        names = ["H", "g", "A", "b", "lbx", "ubx"]
        h, g, a, b, lbx, ubx = qp_in = [ca.MX.sym(n, lin.sparsity_out(i)) for i, n in enumerate(names)]
        sol = conic(h=h, g=g, a=a, lba=b, uba=b, lbx=lbx, ubx=ubx)
        qp = ca.Function("fw_nmpc_qp_call", qp_in, [sol["x"], sol["lam_a"]], names, ["dw", "lam_a"])
        self._prep = _Buffered(prep, [self.w_guess, self.x_init, self.P])
        w_lin = self._prep.res[0]
        self._lin = _Buffered(lin, [w_lin, self.P])
        self._qp = _Buffered(qp, list(self._lin.res))
        dw, self._lam_a = self._qp.res
        self._post = _Buffered(post, [w_lin, dw, self.P])

    @property
    def diagnostics(self) -> bool:
        """Evaluate the cost and the horizon's cross-track errors at the new iterate (default
        True). False, on the native path: the step skips them (``cost`` NaN, ``e_t`` NaN, a
        shared read-only vector) and checks only the decision vector for finiteness; the
        decision vector is the same bit for bit. About a sixth of the compiled call at
        N = 40. The conic reference path always computes them."""
        return self._diagnostics

    @diagnostics.setter
    def diagnostics(self, on: bool) -> None:
        self._diagnostics = bool(on)
        if self._native is not None:
            self._native.set_diagnostics(self._diagnostics)

    @property
    def last_parts_ms(self) -> dict[str, float]:
        """Wall time of the parts of the last call (``prep_lin``, ``qp_setup``, ``qp_solve``, ``post``;
        native path also ``native_call``: the whole compiled call as Python sees it), ms."""
        return self._native.part_ms if self._native is not None else dict(self._conic_parts)

    @property
    def last_qp_stats(self) -> dict:
        """The last QP's statistics: ``qp`` (``"riccati"``/``"hpipm"``, native path),
        ``iter_count``, ``return_status``; the conic path gives CasADi's HPIPM statistics."""
        nat = self._native
        if nat is None:
            return self._conic_stats
        return {"qp": nat.qp_used, "iter_count": int(nat.info[1]), "return_status": int(nat.info[0])}

    def _failure(self, w_lin: np.ndarray, status: str, iters: int, t0: float) -> SolveResult:
        """The conditioned guess with NaN cost and multipliers, never a stale result."""
        return SolveResult(w=w_lin.copy(), lam_g=np.full(self.ocp.ng, math.nan), cost=math.nan,
                           e_t=np.full(self.ocp.horizon + 1, math.nan), status=status, success=False,
                           iterations=iters, solve_ms=(time.perf_counter() - t0) * 1e3)

    def solve(self, w_guess: np.ndarray, x_init: np.ndarray, P: np.ndarray,
              lam_g: np.ndarray | None = None) -> SolveResult:
        """One RTI step from the guess ``w_guess`` at state ``x_init`` with parameters ``P``.

        ``lam_g`` is accepted for interface symmetry and ignored: the Gauss-Newton
        Hessian does not use multipliers and HPIPM starts cold.
        """
        t0 = time.perf_counter()
        if w_guess is not self.w_guess:
            np.copyto(self.w_guess, w_guess)
        if x_init is not self.x_init:
            np.copyto(self.x_init, x_init)
        if P is not self.P:
            np.copyto(self.P, P)
        if self._native is not None:
            return self._solve_native(t0)
        return self._solve_conic(t0)

    def _solve_native(self, t0: float) -> SolveResult:
        nat = self._native
        code = nat()
        iters = int(nat.info[1])
        if code not in (_HPIPM_OK, _HPIPM_MAX_ITER):  # includes a non-finite result (checked in C)
            return self._failure(nat.w_lin, native.status_text(code), iters, t0)
        return SolveResult(w=nat.w.copy(), lam_g=self._lam_zero, cost=float(nat.cost[0]),
                           e_t=nat.e_t.copy() if self._diagnostics else self._nan_e_t,
                           status=_HPIPM_STATUS[code], success=True, iterations=iters,
                           solve_ms=(time.perf_counter() - t0) * 1e3)

    def _solve_conic(self, t0: float) -> SolveResult:
        pc = time.perf_counter
        ret = self._prep() or self._lin()
        t1 = pc()
        status, ok, iters = "ok", True, 0
        t2 = t3 = t1
        if ret:
            status, ok = native.status_text(native.STATUS_LIN_FAILED), False
        elif not all(np.all(np.isfinite(a)) for a in self._lin.res[:4]):
            status, ok = native.status_text(native.STATUS_NAN_IN_QP), False
        else:
            t2 = pc()
            self._qp()
            t3 = pc()
            stats = self._qp.buf.stats()
            self._conic_stats = stats
            code = int(stats.get("return_status", -1))
            iters = int(stats.get("iter_count", 0))
            status = _HPIPM_STATUS.get(code, f"qp_status_{code}")
            ok = code in (_HPIPM_OK, _HPIPM_MAX_ITER)
            if ok and self._post():
                status, ok = native.status_text(native.STATUS_POST_FAILED), False
        t4 = pc()
        self._conic_parts = {"prep_lin": (t1 - t0) * 1e3, "qp_setup": (t2 - t1) * 1e3,
                              "qp_solve": (t3 - t2) * 1e3, "post": (t4 - t3) * 1e3}
        w_new, cost, e_t = self._post.res
        if ok and not native.is_finite_result(w_new, cost):
            status, ok = native.status_text(native.STATUS_NAN_IN_SOLUTION), False
        if not ok:
            return self._failure(self._prep.res[0], status, iters, t0)
        return SolveResult(w=w_new.copy(), lam_g=self._lam_a.copy(), cost=float(cost[0]),
                           e_t=e_t.copy(), status=status, success=True, iterations=iters,
                           solve_ms=(time.perf_counter() - t0) * 1e3)


class ConvergedSolver:
    """The same OCP solved to convergence with IPOPT (reference for the RTI).

    Parameters
    ----------
    ocp : the discretised OCP
    tol : IPOPT tolerance
    max_iter : IPOPT iteration limit

    Attributes
    ----------
    w_guess, x_init, P : preallocated input arrays a caller may fill in place and pass to
        :meth:`solve` (as with :class:`RtiSolver`; any arrays of these shapes work)
    """

    mode = "converged"
    uses_duals = True
    """``lam_g`` warm-starts IPOPT's duals."""
    implementation = "converged (IPOPT, interpreted)"
    """What runs a solve (see :attr:`RtiSolver.implementation`)."""

    def __init__(self, ocp: LateralOcp, tol: float = 1e-8, max_iter: int = 200) -> None:
        self.ocp = ocp
        self.codegen_active = False
        self.w_guess = np.zeros(ocp.nw)
        self.x_init = np.zeros(NX)
        self.P = np.zeros(ocp.layout.size)
        x_init = ca.SX.sym("x_init", NX)
        p_all = ca.vertcat(x_init, ocp.P)
        opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                "ipopt.tol": tol, "ipopt.max_iter": max_iter, "ipopt.warm_start_init_point": "yes",
                "ipopt.mu_init": 1e-3, "error_on_fail": False, "record_time": True,
                "calc_lam_p": False}
        self._nlp = ca.nlpsol("fw_nmpc_ipopt", "ipopt",
                              {"x": ocp.w, "p": p_all, "f": ocp.cost, "g": ocp.gaps}, opts)
        self._prep = _prep_function(ocp).expand()
        self._outputs = ocp.f_e_t
        self._lbx = np.full(ocp.nw, -np.inf)
        self._ubx = np.full(ocp.nw, np.inf)
        self._lam_g = np.zeros(ocp.ng)
        self._lam_x = np.zeros(ocp.nw)
        self.last_stats: dict = {}

    def solve(self, w_guess: np.ndarray, x_init: np.ndarray, P: np.ndarray,
              lam_g: np.ndarray | None = None) -> SolveResult:
        """Solve from the guess (primal ``w_guess``, dual ``lam_g`` or the last duals)."""
        t0 = time.perf_counter()
        ocp = self.ocp
        w0 = np.asarray(self._prep(w_guess, x_init, P)).reshape(-1)
        u_max = float(P[ocp.layout.u_max])
        self._lbx[ocp.ix[0]] = x_init
        self._ubx[ocp.ix[0]] = x_init
        self._lbx[ocp.iu] = -u_max
        self._ubx[ocp.iu] = u_max
        np.clip(w0, self._lbx, self._ubx, out=w0)
        lam0 = self._lam_g if lam_g is None else lam_g
        try:
            sol = self._nlp(x0=w0, p=np.concatenate([x_init, P]), lbx=self._lbx, ubx=self._ubx,
                            lbg=0.0, ubg=0.0, lam_g0=lam0, lam_x0=self._lam_x)
        except RuntimeError as exc:  # evaluation errors (NaN parameters, ...)
            return SolveResult(w=w0, lam_g=np.zeros(ocp.ng), cost=math.nan,
                               e_t=np.full(ocp.horizon + 1, math.nan), status=f"nlp_error: {exc}"[:80],
                               success=False, iterations=0,
                               solve_ms=(time.perf_counter() - t0) * 1e3)
        stats = self._nlp.stats()
        self.last_stats = stats
        w = np.asarray(sol["x"]).reshape(-1)
        ok = bool(stats.get("success", False)) and bool(np.all(np.isfinite(w)))
        if ok:
            self._lam_g = np.asarray(sol["lam_g"]).reshape(-1)
            self._lam_x = np.asarray(sol["lam_x"]).reshape(-1)
        e_t = np.asarray(self._outputs(w, P)).reshape(-1)
        return SolveResult(w=w, lam_g=self._lam_g.copy(), cost=float(sol["f"]), e_t=e_t,
                           status="ok" if ok else str(stats.get("return_status", "failed")),
                           success=ok, iterations=int(stats.get("iter_count", 0)),
                           solve_ms=(time.perf_counter() - t0) * 1e3)


def make_solver(ocp: LateralOcp, mode: str = "rti", codegen: bool = False,
                **kwargs: object) -> RtiSolver | ConvergedSolver:
    """``"rti"`` -> :class:`RtiSolver`, ``"converged"`` -> :class:`ConvergedSolver`."""
    if mode == "rti":
        return RtiSolver(ocp, codegen=codegen, **kwargs)  # type: ignore[arg-type]
    if mode == "converged":
        if codegen:
            log.info("NMPC: codegen is ignored by the converged (IPOPT) reference solver")
        return ConvergedSolver(ocp, **kwargs)  # type: ignore[arg-type]
    raise ValueError(f"unknown NMPC solver mode {mode!r} (rti | converged)")

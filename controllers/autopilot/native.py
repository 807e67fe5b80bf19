"""The inner loop's plant step (:meth:`Autopilot.step`) as one compiled C call.

The run loop steps the autopilot (:meth:`controllers.autopilot.autopilot.Autopilot.step`)
120 times a simulated second; interpreted, that is about
a fifth of an L1 run's time. :class:`NativeAutopilot` continues a reset
:class:`~controllers.autopilot.autopilot.Autopilot` (bank-reference clamp and rate limit,
:class:`~controllers.autopilot.tecs.Tecs`, the three
:class:`~controllers.autopilot.rate_loop.RateLoop` axes and turn coordination) in C.

The Python classes are the definition; the C file :data:`SOURCE_FILE` (shipped beside this
module) is their transcription, statement by
statement in the same order of floating-point operations, and gives the same numbers bit
for bit (no fused multiply-adds, ``-ffp-contract=off``; the C library's ``sin``, ``cos``,
``tan`` that Python's ``math`` uses too; every gain and the state after :meth:`Autopilot.reset
<controllers.autopilot.autopilot.Autopilot.reset>` read from the Python object).
``tests/test_autopilot_native.py`` compares both on random inputs that reach every limit
and on a closed-loop JSBSim run. Without a C compiler, or with a throttle override (the
stall tests), :meth:`NativeAutopilot.build` returns None and the Python autopilot runs.
"""

from __future__ import annotations

import ctypes

from controllers.autopilot.autopilot import Autopilot
from harness import native_build
from harness.frames import G_MPS2

N_IN = 12
"""Inputs per step, the arguments of :meth:`Autopilot.step` in order: bank reference (rad),
airspeed and altitude setpoints (m/s, m), bank, pitch (rad), body rates p, q, r (rad/s),
true airspeed (m/s), altitude (m), climb rate (m/s, up), lateral specific force (m/s^2)."""
N_OUT = 6
"""Outputs per step: aileron, elevator, rudder, throttle, bank and pitch setpoints
(:class:`~controllers.autopilot.autopilot.AutopilotCommand`)."""

SOURCE_FILE = "autopilot.c"
"""The C source, shipped beside this module (package data)."""

STATE_FIELDS: tuple[str, ...] = (
    "bank_sp_rad", "ay_integ", "roll.integ", "roll.sat", "pitch.integ", "pitch.sat", "yaw.integ", "yaw.sat",
    "tecs.throttle_trim", "tecs.pitch_trim_rad", "tecs.thr_integ", "tecs.pitch_integ", "tecs.v_prev",
    "tecs.v_dot", "tecs.throttle", "tecs.pitch_sp_rad")
"""The state the C step carries, in its ``S_*`` order (:meth:`NativeAutopilot.state`)."""


def _config(ap: Autopilot) -> list[float]:
    """The C context's constants, then the state, in its ``C_*``/``S_*`` order, read from a
    (reset) Python autopilot."""
    g, t = ap.gains, ap.tecs
    cfg = [ap.dt_s, ap.bank_limit_rad, ap._max_bank_step, g.stall_airspeed_mps, g.trim_airspeed_mps,
           g.roll.time_constant_s, g.pitch.time_constant_s, G_MPS2,
           g.yaw.lat_accel_i, g.yaw.lat_accel_i_max, g.yaw.lat_accel_p, g.yaw.aileron_to_rudder]
    for loop in (ap.roll, ap.pitch, ap.yaw):
        cfg += [loop.rate_max_rps, loop._p, loop._i, loop._ff, loop._i_max]
    tg = t.g
    cfg += [tg.airspeed_min_mps, t._v_dot_alpha, tg.climb_max_mps, tg.sink_max_mps, tg.alt_time_constant_s,
            tg.speed_time_constant_s, tg.roll_throttle_comp, tg.throttle_damping, t._k_thr, tg.throttle_min,
            tg.throttle_max, tg.throttle_integrator, t._thr_alpha, t.w_spe, t.w_ske, tg.pitch_ff,
            tg.pitch_damping, t.pitch_min_rad, t.pitch_max_rad, tg.pitch_integrator]
    return cfg + _state_of(ap)


def _state_of(ap: Autopilot) -> list[float]:
    t = ap.tecs
    return [ap.bank_sp_rad, ap._ay_integ, ap.roll.integ, ap.roll._sat, ap.pitch.integ, ap.pitch._sat,
            ap.yaw.integ, ap.yaw._sat, t.throttle_trim, t.pitch_trim_rad, t.thr_integ, t.pitch_integ,
            t._v_prev, t._v_dot, t.throttle, t.pitch_sp_rad]


N_CFG = 47 + len(STATE_FIELDS)
"""Length of :func:`_config` (the C enum's ``N_CFG``)."""


def _declare(lib: ctypes.CDLL) -> None:
    vp = ctypes.c_void_p
    lib.fw_ap_create.restype, lib.fw_ap_create.argtypes = vp, [vp]
    lib.fw_ap_free.restype, lib.fw_ap_free.argtypes = None, [vp]
    lib.fw_ap_state.restype, lib.fw_ap_state.argtypes = None, [vp, vp]
    lib.fw_ap_step.restype, lib.fw_ap_step.argtypes = None, [vp, vp, vp]


def _library() -> ctypes.CDLL | None:
    """The compiled step (built once per cache, loaded once per process), or None."""
    return native_build.load_library(native_build.package_source(__package__, SOURCE_FILE), "fw_autopilot",
                                     what="autopilot", declare=_declare,
                                     fallback="running the Python autopilot (the same numbers, slower)")


class NativeAutopilot(native_build.NativeHandle):
    """A reset :class:`~controllers.autopilot.autopilot.Autopilot` continued in C (module docstring).

    Fill :attr:`inputs` (the arguments of ``Autopilot.step`` in order, :data:`N_IN`), call
    :attr:`step` (no arguments), read :attr:`outputs` (:data:`N_OUT`). The Python
    autopilot it was built from is not updated.

    Attributes
    ----------
    inputs, outputs : ``ctypes`` double arrays bound to the compiled step
    step : the compiled step on :attr:`inputs`, writing :attr:`outputs`
    """

    def __init__(self, lib: ctypes.CDLL, ap: Autopilot) -> None:
        cfg = _config(ap)
        if len(cfg) != N_CFG:
            raise RuntimeError(f"autopilot: {len(cfg)} constants for {N_CFG} slots")
        self._cfg = native_build.doubles(cfg)  # read by fw_ap_create
        super().__init__(lib, "fw_ap", ctypes.addressof(self._cfg))
        self.inputs = (ctypes.c_double * N_IN)()
        self.outputs = (ctypes.c_double * N_OUT)()
        step, ctx = lib.fw_ap_step, self._ctx
        inp, out = ctypes.addressof(self.inputs), ctypes.addressof(self.outputs)
        # the bound call holds this handle (its default), so the C state it points at lives
        # as long as the call does, even when only the call is kept
        self.step = lambda _handle=self: step(ctx, inp, out)

    @classmethod
    def build(cls, ap: Autopilot) -> NativeAutopilot | None:
        """The compiled step continuing ``ap`` (just reset), or None without a compiled library
        or with a throttle override (the Python autopilot runs then)."""
        if ap.throttle_override is not None:
            return None
        lib = _library()
        return cls(lib, ap) if lib is not None else None

    def state(self) -> dict[str, float]:
        """The carried state by name (:data:`STATE_FIELDS`: setpoints, integrators, filters)."""
        buf = (ctypes.c_double * len(STATE_FIELDS))()
        self._lib.fw_ap_state(self._ctx, ctypes.addressof(buf))
        return dict(zip(STATE_FIELDS, buf[:]))


def python_state(ap: Autopilot) -> dict[str, float]:
    """The Python autopilot's carried state by the names of :data:`STATE_FIELDS`."""
    return dict(zip(STATE_FIELDS, _state_of(ap)))


"""The JSBSim 6-DoF plant: owns one ``FGFDMExec`` per run (``docs/architecture.md``).

Inputs are normalised surface commands and the wind field's air-mass velocity each
step; outputs are typed states in SI units and the local NED frame whose origin is the
scenario's home point (flat-earth projection of JSBSim's geodetic position).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import NamedTuple

import jsbsim

from harness.frames import FT_PER_M as FPS_PER_MPS
from harness.frames import G_MPS2, KTS_PER_MPS, M_PER_FT, wrap_pi
from harness.plant.state import AircraftState
from harness.resources import aircraft_dir

log = logging.getLogger(__name__)

#: Geodetic origin of the local frame (Zurich; any point works, the projection is local).
HOME_LAT_DEG = 47.4
HOME_LON_DEG = 8.5
_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3

#: JSBSim ``atmosphere/turb-type`` values (read back in tests: the header comment is stale).
TURB_TYPES = {"dryden": 3, "tustin": 4}
#: MIL-F-8785C probability-of-exceedance index used by JSBSim's ``milspec/severity``.
TURB_SEVERITY = {"light": 3, "moderate": 4, "severe": 6}
#: MIL-F-8785C low-altitude wind speed at 20 ft for each severity, m/s (15/30/45 kt).
TURB_WIND20_MPS = {"light": 7.7, "moderate": 15.4, "severe": 23.1}


#: JSBSim properties behind :class:`InnerMeasurements`, in its order (before unit conversion).
_MEASUREMENT_PROPERTIES: tuple[str, ...] = (
    "attitude/phi-rad", "attitude/theta-rad", "velocities/p-rad_sec", "velocities/q-rad_sec",
    "velocities/r-rad_sec", "velocities/vtrue-fps", "position/h-sl-ft", "velocities/v-down-fps",
    "accelerations/Ny",
)

#: JSBSim properties :meth:`JSBSimPlant.state` reads, in the order it unpacks them.
_STATE_PROPERTIES: tuple[str, ...] = (
    "velocities/v-north-fps", "velocities/v-east-fps", "velocities/v-down-fps",
    "atmosphere/total-wind-north-fps", "atmosphere/total-wind-east-fps", "atmosphere/total-wind-down-fps",
    "position/lat-geod-rad", "position/long-gc-rad", "position/h-sl-ft", "velocities/vtrue-fps",
    "attitude/phi-rad", "velocities/phidot-rad_sec", "velocities/p-rad_sec", "velocities/q-rad_sec",
    "velocities/r-rad_sec", "attitude/theta-rad", "attitude/psi-rad", "aero/alpha-rad", "aero/beta-rad",
    "fcs/throttle-pos-norm", "accelerations/Ny",
)


class PlantError(RuntimeError):
    """The JSBSim model could not be loaded, initialised or trimmed."""


class ModelLoadError(PlantError):
    """The aircraft folder's JSBSim model could not be loaded (missing or malformed files)."""


class InnerMeasurements(NamedTuple):
    """What the autopilot reads every plant step (SI, body rates in rad/s)."""

    bank_rad: float
    pitch_rad: float
    p_rps: float
    q_rps: float
    r_rps: float
    airspeed_mps: float
    alt_m: float
    climb_rate_mps: float
    lateral_accel_mps2: float


class _JSBSimLog(jsbsim.FGLogger):
    """Collect JSBSim's console records; warnings and errors go to Python logging, or, while
    :attr:`held` is a list (:func:`_held_jsbsim_errors`), errors are appended to it instead
    (for a caller that reports them in its own message)."""

    def __init__(self) -> None:
        super().__init__()
        self._level = None
        self._parts: list[str] = []
        self.held: list[str] | None = None

    def set_level(self, level) -> None:
        self._level = level
        self._parts = []

    def file_location(self, filename, line) -> None:
        pass

    def message(self, message) -> None:
        self._parts.append(message)

    def format(self, fmt) -> None:
        pass

    def flush(self) -> None:
        text = "".join(self._parts).strip()
        self._parts = []
        if not text:
            return
        if self._level in (jsbsim.LogLevel.ERROR, jsbsim.LogLevel.FATAL):
            if self.held is not None:
                self.held.append(text)
            else:
                log.error("JSBSim: %s", text)
        elif self._level == jsbsim.LogLevel.WARN:
            log.debug("JSBSim warning: %s", text)


class JSBSimPlant:
    """One JSBSim aircraft, stepped at ``dt_s`` (default 1/120 s).

    Parameters
    ----------
    aircraft : a shipped aircraft name or a path to an aircraft folder ``NAME/`` holding
        ``NAME.xml`` and ``Engines/`` (see :func:`harness.resources.aircraft_dir`)
    dt_s : integration step, s
    aircraft_root : folder containing the aircraft folders (default: the shipped ones);
        given, ``aircraft`` is a folder name under it
    """

    def __init__(self, aircraft: str = "techpod", dt_s: float = 1.0 / 120.0,
                 aircraft_root: Path | None = None) -> None:
        folder = Path(aircraft_root) / aircraft if aircraft_root is not None else aircraft_dir(aircraft)
        root, aircraft = folder.parent, folder.name
        xml = folder / f"{aircraft}.xml"
        if not xml.is_file():
            raise ModelLoadError(f"no JSBSim model at {xml}")
        _quiet_jsbsim()
        self.fdm = jsbsim.FGFDMExec(str(root.parent), None)
        self.fdm.set_debug_level(0)
        self.fdm.set_aircraft_path(str(root))
        self.fdm.set_engine_path(str(folder / "Engines"))
        self.fdm.set_systems_path(str(folder / "Systems"))
        try:
            loaded = self.fdm.load_model(aircraft)
        except jsbsim.BaseError as e:  # a malformed file raises rather than returning False
            raise ModelLoadError(f"JSBSim failed to load {xml}: {e}".rstrip()) from None
        if not loaded:
            raise ModelLoadError(f"JSBSim failed to load {xml} (engine files in {folder / 'Engines'})")
        self.aircraft = aircraft
        self.dt_s = float(dt_s)
        self.fdm.set_dt(self.dt_s)
        lat0 = math.radians(HOME_LAT_DEG)
        s2 = math.sin(lat0) ** 2
        self._r_north = _WGS84_A * (1 - _WGS84_E2) / (1 - _WGS84_E2 * s2) ** 1.5
        self._r_east = _WGS84_A / math.sqrt(1 - _WGS84_E2 * s2) * math.cos(lat0)
        self._lat0 = lat0
        self._lon0 = math.radians(HOME_LON_DEG)
        # the command setters of the cached property nodes: ``fdm[name] = v`` looks the
        # name up on every call (about 0.3 us; the node's setter 0.03 us), 4 per plant step
        pm = self.fdm.get_property_manager()
        self._set_cmd = tuple(pm.get_node(f"fcs/{n}-cmd-norm").set_double_value
                              for n in ("aileron", "elevator", "rudder", "throttle"))
        # and the getters of what the autopilot reads every plant step (the same values as
        # ``fdm[name]``, without the name lookup)
        self._get_meas = tuple(pm.get_node(name).get_double_value for name in _MEASUREMENT_PROPERTIES)
        self._get_state = tuple(pm.get_node(name).get_double_value for name in _STATE_PROPERTIES)
        self.trim: dict[str, float] = {}
        self._wind_mps: tuple[float, float, float] | None = None
        self._turbulence: tuple[int, int, float, int] | None = None

    # ------------------------------------------------------------------ set-up
    def set_turbulence(self, model: str, severity: str, seed: int,
                       wind_at_20ft_mps: float | None = None) -> None:
        """Enable JSBSim MIL-spec turbulence (``dryden`` or ``tustin``), seeded.

        Takes effect after the trim in :meth:`reset` (the trimmer cannot converge in
        turbulence); call it before :meth:`reset`.
        """
        w20 = TURB_WIND20_MPS[severity] if wind_at_20ft_mps is None else wind_at_20ft_mps
        self._turbulence = (TURB_TYPES[model], TURB_SEVERITY[severity], w20 * FPS_PER_MPS, int(seed))

    def _apply_turbulence(self) -> None:
        if self._turbulence is None:
            return
        turb_type, severity, w20_fps, seed = self._turbulence
        fdm = self.fdm
        fdm["atmosphere/randomseed"] = seed
        fdm["atmosphere/turb-type"] = turb_type
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20_fps
        fdm["atmosphere/turbulence/milspec/severity"] = severity

    def reset(self, north_m: float, east_m: float, alt_m: float, airspeed_mps: float,
              heading_rad: float, bank_rad: float = 0.0,
              wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> AircraftState:
        """Place the aircraft and trim it for level flight at ``airspeed_mps``.

        The electric motor cannot start from 0 rpm (torque = P / omega), so the
        propeller is spun up with a throttle ramp before JSBSim's trimmer runs. The
        trim is done in still air (JSBSim's initial-condition wind handling is not
        usable here); in a uniform wind the air-relative trim is the same, so the wind
        is then added by shifting the ground velocity by it (Galilean shift). The
        trimmed aileron/rudder commands are moved into the FCS trim inputs so the
        autopilot's commands start from zero; the trimmed throttle is kept in
        :attr:`trim` for the autopilot's feed-forward.
        """
        fdm = self.fdm
        lat = self._lat0 + north_m / self._r_north
        lon = self._lon0 + east_m / self._r_east
        fdm["ic/lat-geod-rad"] = lat
        fdm["ic/long-gc-rad"] = lon
        fdm["ic/h-sl-ft"] = alt_m * FPS_PER_MPS
        fdm["ic/terrain-elevation-ft"] = 0.0
        fdm["ic/vt-kts"] = airspeed_mps * KTS_PER_MPS
        fdm["ic/psi-true-rad"] = heading_rad % (2 * math.pi)
        fdm["ic/phi-rad"] = 0.0
        fdm["ic/gamma-deg"] = 0.0
        fdm["propulsion/set-running"] = -1
        fdm["fcs/throttle-cmd-norm"] = 0.002
        if not fdm.run_ic():
            raise PlantError("JSBSim run_ic failed")
        spin_steps = int(round(2.0 / self.dt_s))
        for i in range(spin_steps):  # spin the propeller up: from 0 rpm (torque P / omega) the trim blows up
            fdm["fcs/throttle-cmd-norm"] = min(0.3, 0.002 + 0.3 * i / (0.5 * spin_steps))
            fdm.run()
        rpm = fdm["propulsion/engine/propeller-rpm"]
        if not math.isfinite(rpm) or rpm <= 0:
            raise PlantError(f"propeller spin-up failed (rpm {rpm})")
        fdm.set_sim_time(0.0)
        if not fdm.run_ic():
            raise PlantError("JSBSim run_ic failed after spin-up")
        with _held_jsbsim_errors() as said:  # JSBSim's reason goes into the PlantError, not a log line
            try:
                fdm["simulation/do_simple_trim"] = 1
            except jsbsim.TrimFailureError as e:  # type: ignore[attr-defined]
                why = f" ({'; '.join(said)})" if said else ""
                raise PlantError(f"trim failed at {airspeed_mps} m/s: {e}{why}") from e
        self.trim = {
            "throttle": fdm["fcs/throttle-cmd-norm"],
            "elevator": fdm["fcs/pitch-trim-cmd-norm"],
            "aileron": fdm["fcs/aileron-cmd-norm"],
            "rudder": fdm["fcs/rudder-cmd-norm"],
            "alpha_rad": fdm["aero/alpha-rad"],
            "pitch_rad": fdm["attitude/theta-rad"],
        }
        fdm["fcs/roll-trim-cmd-norm"] = self.trim["aileron"]
        fdm["fcs/yaw-trim-cmd-norm"] = self.trim["rudder"]
        fdm["fcs/aileron-cmd-norm"] = 0.0
        fdm["fcs/rudder-cmd-norm"] = 0.0
        fdm["fcs/elevator-cmd-norm"] = 0.0
        self._reinit_in_wind(bank_rad, wind_ned_mps)
        self._apply_turbulence()
        fdm.run()  # one step so that derived outputs (airspeed, total wind) are current
        fdm.set_sim_time(0.0)
        log.debug("trimmed: %s", self.trim)
        return self.state()

    def _reinit_in_wind(self, bank_rad: float, wind_ned_mps: tuple[float, float, float]) -> None:
        """Re-initialise the trimmed state with bank and wind, keeping the air-relative velocity."""
        fdm = self.fdm
        phi, th, psi = bank_rad, fdm["attitude/theta-rad"], fdm["attitude/psi-rad"]
        u, v, w = fdm["velocities/u-fps"], fdm["velocities/v-fps"], fdm["velocities/w-fps"]
        wn, we, wd = (c * FPS_PER_MPS for c in wind_ned_mps)
        cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th), math.cos(psi), math.sin(psi)
        # NED -> body rotation applied to the wind
        wbx = ct * cp * wn + ct * sp * we - st * wd
        wby = (sf * st * cp - cf * sp) * wn + (sf * st * sp + cf * cp) * we + sf * ct * wd
        wbz = (cf * st * cp + sf * sp) * wn + (cf * st * sp - sf * cp) * we + cf * ct * wd
        fdm["ic/phi-rad"] = phi
        fdm["ic/theta-rad"] = th
        fdm["ic/psi-true-rad"] = psi
        fdm["ic/u-fps"] = u + wbx
        fdm["ic/v-fps"] = v + wby
        fdm["ic/w-fps"] = w + wbz
        fdm["ic/p-rad_sec"] = 0.0
        fdm["ic/q-rad_sec"] = 0.0
        fdm["ic/r-rad_sec"] = 0.0
        if not fdm.run_ic():
            raise PlantError("JSBSim run_ic failed when adding the wind")
        self._wind_mps = None  # run_ic reset the atmosphere's wind
        self.set_wind(wind_ned_mps)

    # ------------------------------------------------------------------ stepping
    def set_wind(self, wind_ned_mps: tuple[float, float, float]) -> None:
        """Set the mean air-mass velocity (NED, blowing toward, m/s); turbulence adds to it.

        Called every plant step; the same wind as the previous call costs one comparison.

        Parameters
        ----------
        wind_ned_mps : ``(north, east, down)`` air-mass velocity, m/s (any sequence of three)
        """
        wind_ned_mps = tuple(wind_ned_mps)  # (a tuple is returned as it is)
        if wind_ned_mps == self._wind_mps:
            return
        self._wind_mps = wind_ned_mps
        fdm = self.fdm
        fdm["atmosphere/wind-north-fps"] = wind_ned_mps[0] * FPS_PER_MPS
        fdm["atmosphere/wind-east-fps"] = wind_ned_mps[1] * FPS_PER_MPS
        fdm["atmosphere/wind-down-fps"] = wind_ned_mps[2] * FPS_PER_MPS

    def apply(self, aileron: float, elevator: float, rudder: float, throttle: float) -> None:
        """Apply normalised commands and advance one ``dt_s``.

        Surfaces in [-1, 1], throttle in [0, 1]. Signs (the Techpod FCS): aileron +
        rolls right, elevator + is trailing edge down (nose down), rudder + yaws left.
        """
        set_ail, set_ele, set_rud, set_thr = self._set_cmd
        set_ail(aileron)
        set_ele(elevator)
        set_rud(rudder)
        set_thr(throttle)
        self.fdm.run()

    @property
    def t_s(self) -> float:
        """Simulation time, s."""
        return self.fdm.get_sim_time()

    def measurements(self) -> InnerMeasurements:
        """The autopilot's inputs (cheap: read every plant step through cached property nodes)."""
        phi, theta, p, q, r, vt_fps, h_ft, vd_fps, ny = self._get_meas
        return InnerMeasurements(phi(), theta(), p(), q(), r(), vt_fps() * M_PER_FT, h_ft() * M_PER_FT,
                                 -vd_fps() * M_PER_FT, ny() * G_MPS2)

    def state(self) -> AircraftState:
        """Full typed state (SI, NED); wind is the true air-mass velocity incl. turbulence."""
        (v_north, v_east, v_down, wind_north, wind_east, wind_down, lat, lon, h_sl, vtrue, phi, phidot,
         p, q, r, theta, psi, alpha, beta, throttle, ny) = self._get_state
        vn = v_north() * M_PER_FT
        ve = v_east() * M_PER_FT
        vd = v_down() * M_PER_FT
        wn = wind_north() * M_PER_FT
        we = wind_east() * M_PER_FT
        wd = wind_down() * M_PER_FT
        # unchecked: the display names every field (tests/test_runner.py checks the keys)
        return AircraftState.from_dict({
            "t_s": self.fdm.get_sim_time(),
            "north_m": (lat() - self._lat0) * self._r_north, "east_m": (lon() - self._lon0) * self._r_east,
            "alt_m": h_sl() * M_PER_FT, "airspeed_mps": vtrue() * M_PER_FT,
            "groundspeed_mps": math.hypot(vn, ve), "vn_mps": vn, "ve_mps": ve, "vd_mps": vd,
            "heading_air_rad": math.atan2(ve - we, vn - wn), "course_rad": math.atan2(ve, vn),
            "bank_rad": phi(), "bank_rate_rps": phidot(), "p_rps": p(), "q_rps": q(), "r_rps": r(),
            "pitch_rad": theta(), "yaw_rad": wrap_pi(psi()), "alpha_rad": alpha(), "beta_rad": beta(),
            "throttle": throttle(), "wind_n_mps": wn, "wind_e_mps": we, "wind_d_mps": wd,
            "climb_rate_mps": -vd, "lateral_accel_mps2": ny() * G_MPS2,
        }, checked=False)

    def get(self, prop: str) -> float:
        """Read any JSBSim property (for tests and diagnostics)."""
        return self.fdm[prop]


#: The process's JSBSim logger, once :func:`_quiet_jsbsim` has installed it.
_LOGGER: _JSBSimLog | None = None


def _quiet_jsbsim() -> None:
    """Route JSBSim's own logging away from stdout once per process."""
    global _LOGGER
    if _LOGGER is not None:
        return
    _LOGGER = _JSBSimLog()
    jsbsim.set_logger(_LOGGER)


@contextmanager
def _held_jsbsim_errors() -> Iterator[list[str]]:
    """JSBSim's error records inside the block, as a list, instead of log lines."""
    held: list[str] = []
    logger = _LOGGER
    if logger is None:
        yield held
        return
    previous, logger.held = logger.held, held
    try:
        yield held
    finally:
        logger.held = previous

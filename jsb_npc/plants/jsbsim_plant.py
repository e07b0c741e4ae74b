"""JSBSim as the truth plant, behind the same `Plant` interface as the paper model.

- a fresh `FGFDMExec` per run (`reset`): reruns are bit-identical;
- silent: JSBSIM_DEBUG=0 before the first instance, no <output>/<input> in our aircraft, output
  disabled; nothing is written and no socket is opened;
- `set_dt` before `load_model` (actuators freeze dt at load);
- every property name is looked up in JSBSim's catalog once (JSBSim accepts typos silently) and then
  read and written through node handles;
- the one-frame input delay of `run()` (it integrates with the derivatives of the previous frame) is
  removed by a zero-length step after each control change, which refreshes the derivatives;
- phi is unwrapped across +-180 deg;
- `steady_wind_fps` (plant.wind_start = "steady"): the aircraft starts trimmed in a steady horizontal wind. The
  wind goes into the initial condition (ic/vw-mag-fps, ic/vw-dir-deg, after the attitude) and the body velocities
  written are the ground-relative ones, air-relative + wind: run_ic hands the wind to JSBSim's atmosphere and
  evaluates the first derivatives in it, so airspeed, alpha and beta at t = 0 are the trim ones. (JSBSim 1.3's
  initial condition carries no vertical wind, and its own ic/vt-fps and ic/alpha-rad assume the opposite sign of the
  wind from its atmosphere's, which is why the ground velocity is computed here.)
"""

from __future__ import annotations

import ctypes
import io
import math
import os
import sys
import tempfile
import threading
from contextlib import contextmanager, redirect_stdout
from pathlib import Path
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

os.environ["JSBSIM_DEBUG"] = "0"  # before the first FGFDMExec: no banner

import jsbsim  # noqa: E402
import numpy as np  # noqa: E402

from ..aircraft.data import aircraft_models_dir  # noqa: E402
from ..aircraft.flight_condition import FlightCondition  # noqa: E402
from ..aircraft.model import STATE_NAMES, as_controls, as_state  # noqa: E402
from ..aircraft.paper_xml import CONTROL_PROPERTIES, KINEMATICS_PROPERTY  # noqa: E402
from .base import AirData, ControlLimits, PlantError  # noqa: E402
from ..jit import jit  # noqa: E402
from .options import DEFAULT_INTEGRATORS, INPUT_DELAYS, INTEGRATORS  # noqa: E402

__all__ = ["OwnedControls", "JSBSimPlant", "LoopIO", "GUST_START", "STATE_PROPERTY", "STATE_PROPERTIES",
           "AIR_DATA_PROPERTIES", "refresh_derivatives", "KINEMATICS_PROPERTY", "unwrap", "WIND_PROPERTIES"]

#: JSBSim's property of each state
STATE_PROPERTY = {"p": "velocities/p-aero-rad_sec", "q": "velocities/q-aero-rad_sec", "r": "velocities/r-aero-rad_sec",
                  "alpha": "aero/alpha-rad", "beta": "aero/beta-rad", "phi": "attitude/phi-rad",
                  "theta": "attitude/theta-rad"}
STATE_PROPERTIES = tuple(STATE_PROPERTY[name] for name in STATE_NAMES)
#: what the INDI law measures: body angular accelerations (rad/s^2), alpha' and beta' (rad/s)
RATE_PROPERTIES = ("accelerations/pdot-rad_sec2", "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2",
                   "aero/alphadot-rad_sec", "aero/betadot-rad_sec")
AIR_DATA_PROPERTIES = ("velocities/vt-fps", "aero/qbar-psf", "velocities/mach", "position/h-sl-ft",
                       "forces/fbz-total-lbs", "inertia/weight-lbs")
_INTEGRATOR_PROPERTIES = ("simulation/integrator/rate/rotational", "simulation/integrator/rate/translational",
                          "simulation/integrator/position/rotational", "simulation/integrator/position/translational")
_IC = ("ic/h-sl-ft", "ic/phi-rad", "ic/theta-rad", "ic/psi-true-rad", "ic/u-fps", "ic/v-fps", "ic/w-fps",
       "ic/p-rad_sec", "ic/q-rad_sec", "ic/r-rad_sec")
#: the initial condition's horizontal wind: magnitude (ft/s) and the direction the air moves to (deg from north)
_IC_WIND = ("ic/vw-mag-fps", "ic/vw-dir-deg")
_TWO_PI = 2.0 * math.pi
#: JSBSim's steady wind (ft/s, where the air moves to), set in the atmosphere: it steps in at t = 0
WIND_PROPERTIES = ("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")
#: JSBSim's switch that starts its 1-cosine gust
GUST_START = "atmosphere/cosine-gust/start"
#: (aircraft, folder, property names) already checked against the aircraft's catalogue in this process
_CATALOGUE_CHECKED: set[tuple] = set()


_LIBC = ctypes.CDLL(None)


def _flush_cpp_stdout() -> None:
    """std::cout.flush() and fflush(NULL): what JSBSim's C++ code has buffered for stdout is written now."""
    try:
        cxx = ctypes.CDLL("libstdc++.so.6")  # the one JSBSim's extension uses, already loaded
        cout = ctypes.c_void_p.in_dll(cxx, "_ZSt4cout")
        flush = cxx._ZNSo5flushEv
        flush.argtypes = [ctypes.c_void_p]
        flush(ctypes.addressof(cout))
    except (OSError, ValueError, AttributeError):
        pass  # another C++ runtime: stdio's buffer at least
    _LIBC.fflush(None)


#: one load at a time redirects file descriptor 1 and Python's sys.stdout (both are the process's, whatever thread
#: loads: two at once left stdout on a closed file). JSBSim's own logger is not swapped for a collecting one: its
#: binding calls it from threads without the GIL, which crashed the interpreter now and then
_SILENCING = threading.Lock()


@contextmanager
def _stdout_silenced():
    """What JSBSim prints while an aircraft loads (its C++ code on file descriptor 1, its Python logger on
    sys.stdout) silenced meanwhile; yields a list that holds, afterwards, its lines (the reason of a failed load)."""
    printed: list[str] = []
    with _SILENCING, tempfile.TemporaryFile() as capture:
        sys.stdout.flush()
        saved = os.dup(1)
        logged = io.StringIO()
        try:
            os.dup2(capture.fileno(), 1)
            with redirect_stdout(logged):
                yield printed
        finally:
            _flush_cpp_stdout()  # what C++ left in its buffers goes there too
            os.dup2(saved, 1)
            os.close(saved)
            capture.seek(0)
            text = logged.getvalue() + capture.read(20_000).decode("utf-8", "replace")
            printed.extend(line.strip() for line in text.splitlines() if line.strip())


@jit
def unwrap(raw, state):
    """phi unwrapped across +-180 deg: state = (last raw phi, last unwrapped phi), both updated; returns the
    unwrapped phi (rad). A non-finite phi (a diverged run) stays non-finite; the departure check reports it."""
    jump = raw - state[0]
    if math.isfinite(jump):
        state[1] += jump - _TWO_PI * round(jump / _TWO_PI)
    else:
        state[1] = math.nan
    state[0] = raw
    return state[1]


#: the surface positions every JSBSim aircraft has (FGFCS's own properties), the law's three first
_STANDARD_SURFACES = ("fcs/left-aileron-pos-rad", "fcs/right-aileron-pos-rad", "fcs/rudder-pos-rad",
                      "fcs/elevator-pos-rad", "fcs/flap-pos-rad", "fcs/speedbrake-pos-rad", "fcs/spoiler-pos-rad")


def refresh_derivatives(fdm) -> None:
    """A zero-length step: JSBSim recomputes its derivatives (forces, moments, accelerations) at the current
    state and inputs without integrating, so that the next run() uses them."""
    fdm.suspend_integration()
    fdm.run()
    fdm.resume_integration()


def start_engines(fdm) -> None:
    """Every engine running at its steady state at the throttle set: JSBSim's init_running solves that state at full
    throttle (it sets the engines' throttle input to 1), so a zero-length step reloads the throttle and the steady
    state is solved again there (a spool's N1 and N2, a propeller's RPM)."""
    propulsion = fdm.get_propulsion()
    propulsion.init_running(-1)
    refresh_derivatives(fdm)
    propulsion.get_steady_state()


def _wind_in_body(north: float, east: float, phi: float, theta: float) -> tuple[float, float, float]:
    """A horizontal wind [north, east] (ft/s) in body axes at heading 0, roll phi and pitch theta (rad)."""
    sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    return ct * north, sp * st * north + cp * east, cp * st * north - sp * east


@dataclass(frozen=True)
class OwnedControls:
    """Controls a plant owns and writes itself (`LoopIO.apply_controls`), described so that the compiled loop can
    write them natively the same way: per channel value = min(max(trim + scale u, low), high), each written with
    the node's `attribute` (WRITE) set for the write only; `written(u)` tells the plant the last u written."""

    nodes: tuple
    trim: tuple[float, float, float]
    scale: tuple[float, float, float]
    low: tuple[float, float, float]
    high: tuple[float, float, float]
    attribute: Any
    written: Callable[[Sequence[float]], None]


@dataclass(frozen=True)
class LoopIO:
    """What the closed loop needs of a JSBSim plant to fly it step by step (the plant's I/O adapter)."""

    fdm: Any
    #: the 13 handles read each step: STATE_PROPERTIES (phi raw), then AIR_DATA_PROPERTIES
    readings: tuple
    #: the 3 handles the loop writes u to (empty: the plant writes its controls itself, `apply_controls`)
    controls: tuple
    #: what u = 0 commands (rad), written as trim + u every period where `offset`
    trim_surfaces: tuple[float, float, float]
    offset: bool
    #: a zero-length step after each control change (input_delay = refresh)
    refresh: bool
    #: how the plant's input delay is handled: refresh, predict or none
    input_delay: str
    #: the plant's own writer of its controls (None: the loop writes `controls`)
    apply_controls: Callable[[Sequence[float]], None] | None
    #: the speed hold: its 2 throttle handles, its state array (the loop's copy goes back there) and the plant's own
    #: steps under it (None: no speed hold)
    throttles: tuple
    hold: Any
    hold_steps: Callable[[int], None] | None
    #: a steady wind set in the atmosphere steps in at t = 0 (WIND_PROPERTIES)
    wind_step: bool
    #: the plant step at whose start JSBSim's 1-cosine gust starts (None: no gust)
    gust_frame: int | None
    gust_node: Any
    #: the plant's own state taken back after the loop: resume(phi unwrapping state, speed hold state or None,
    #: plant steps flown)
    resume: Callable[[Any, Any, int], None]
    #: the surface positions logged beside the law's controls (`JSBSimPlant.surface_readout`): 3 handles (none:
    #: the surfaces are the controls), and position = gain (reading - zero), law rad
    surfaces: tuple = ()
    surface_zero: tuple[float, float, float] = (0.0, 0.0, 0.0)
    surface_gain: tuple[float, float, float] = (1.0, 1.0, 1.0)
    #: `apply_controls` described for a native write (None: the loop calls apply_controls)
    owned: OwnedControls | None = None


class JSBSimPlant:
    """A JSBSim aircraft flown from the seven paper states; controls in rad on our own properties."""

    def __init__(self, aircraft: str, fc: FlightCondition, dt_s: float = 0.001, *, model_name: str = "jsbsim",
                 control_properties: Sequence[str] = CONTROL_PROPERTIES, settings: Mapping[str, float] | None = None,
                 integrators: Sequence[str] = DEFAULT_INTEGRATORS, refresh_derivatives: bool = True,
                 aircraft_dir: Path | None = None, input_delay: str = "refresh",
                 atmosphere: Mapping[str, float] | None = None, steady_wind_fps: Sequence[float] | None = None) -> None:
        self.aircraft = aircraft
        self.fc = fc
        self.dt_s = float(dt_s)
        self.model_name = model_name
        self.control_properties = tuple(control_properties)
        self.settings = dict(settings or {})
        #: atmosphere/ properties (turbulence, its random seed) set after run_ic, before the first run()
        self.atmosphere = dict(atmosphere or {})
        #: [north, east] (ft/s) of a wind the aircraft starts trimmed in (None: calm air at t = 0)
        self.steady_wind_fps = (float(steady_wind_fps[0]), float(steady_wind_fps[1])) if steady_wind_fps else None
        #: the frame at whose start JSBSim's 1-cosine gust starts (atmosphere/cosine-gust/start), None for no gust
        self.gust_start_frame: int | None = None
        self._frames = 0
        bad = [i for i in integrators if i not in INTEGRATORS]
        if bad or len(integrators) != 4:
            raise PlantError(f"integrators {list(integrators)}: need 4 of {', '.join(INTEGRATORS)}")
        self.integrators = tuple(integrators)
        if input_delay not in INPUT_DELAYS:
            raise PlantError(f"input_delay {input_delay!r}: allowed {', '.join(INPUT_DELAYS)}")
        #: how the one-frame input delay of run() is removed: refresh (a zero-length step after each control
        #: change), predict (the compiled loop writes u one step ahead from a prediction), none (accepted)
        self.input_delay = input_delay if refresh_derivatives else "none"
        self.refresh_derivatives = refresh_derivatives and input_delay != "none"
        self.aircraft_dir = Path(aircraft_dir) if aircraft_dir is not None else aircraft_models_dir()
        if not (self.aircraft_dir / aircraft / f"{aircraft}.xml").is_file():
            raise PlantError(f"no JSBSim aircraft {aircraft!r} in {self.aircraft_dir}")
        self.fdm = None

    #: further properties a subclass reads or writes (checked against the catalogue too)
    extra_properties: tuple[str, ...] = ()
    #: whether the surfaces can differ from the law's controls (actuators, an FCS): their positions are logged
    logs_surfaces: bool = False

    # -- construction ------------------------------------------------------------------------
    def _new_fdm(self):
        root = jsbsim.get_default_root_dir()
        fdm = jsbsim.FGFDMExec(root, None)
        fdm.set_debug_level(0)
        fdm.disable_output()
        fdm.disable_input()  # a stock aircraft's <input port=...> would listen on every interface from run_ic
        fdm.set_dt(self.dt_s)
        try:
            with _stdout_silenced() as printed:  # a malformed file's parse errors: the error below says them once
                loaded = fdm.load_model_with_paths(self.aircraft, str(self.aircraft_dir), os.path.join(root, "engine"),
                                                   os.path.join(root, "systems"))
        except jsbsim.BaseError as exc:  # a malformed file: JSBSim's parser throws
            detail = " ".join(str(exc).split())[:300]
            raise PlantError(f"JSBSim could not load aircraft {self.aircraft!r} from {self.aircraft_dir}: {detail}") from None
        if not loaded:  # JSBSim's own words, where it gave some: "Could not open file: ...", the file and line
            said = "; ".join(line for line in printed if not line.startswith("No filename given"))[:300]
            raise PlantError(f"JSBSim could not load aircraft {self.aircraft!r} from {self.aircraft_dir}"
                             + (f": {said}" if said else ""))
        wanted = (STATE_PROPERTIES + AIR_DATA_PROPERTIES + RATE_PROPERTIES + _INTEGRATOR_PROPERTIES + _IC + self.control_properties
                  + ("simulation/gravity-model",) + tuple(self.settings) + tuple(self.atmosphere) + self.extra_properties
                  + (_IC_WIND if self.steady_wind_fps else ()))
        checked = (self.aircraft, str(self.aircraft_dir), wanted)
        if checked not in _CATALOGUE_CHECKED:  # once per aircraft and property list (trims reset hundreds of times)
            catalog = {entry.split(" (")[0] for entry in fdm.get_property_catalog()}
            unknown = [name for name in wanted if name.replace("[0]", "") not in catalog]  # the catalogue omits [0]
            if unknown:
                hint = ""
                if set(unknown) & set(self.control_properties):  # the default map names surfaces it does not have
                    own = sorted(n for n in catalog if n.startswith("fcs/") and n.endswith("-pos-rad")
                                 and n not in _STANDARD_SURFACES and not n.startswith("fcs/mag-"))
                    standard = f"JSBSim's standard {', '.join(_STANDARD_SURFACES[:4])}"
                    found = (f"its FCS's surface positions {', '.join(own)} beside {standard}" if own else
                             f"it has only {standard}")
                    hint = (f"; map the law's controls to its own (--control NAME=PROPERTY for identify, [plant.controls] "
                            f"in a scenario): {found} (each moved only where the aircraft's FCS drives it)")
                raise PlantError(f"JSBSim aircraft {self.aircraft!r} has no properties {unknown}{hint}")
            _CATALOGUE_CHECKED.add(checked)
        manager = fdm.get_property_manager()
        node = manager.get_node
        self._state_nodes = [node(n) for n in STATE_PROPERTIES]
        self._phi_node = node(STATE_PROPERTY["phi"])
        self._air_nodes = [node(n) for n in AIR_DATA_PROPERTIES]
        self._control_nodes = [node(n) for n in self.control_properties]
        self._extra_nodes = {n: node(n) for n in self.extra_properties}
        self._rate_nodes = [node(n) for n in RATE_PROPERTIES]
        for name, code in zip(_INTEGRATOR_PROPERTIES, self.integrators):
            node(name).set_double_value(INTEGRATORS[code])
        for name, value in self.settings.items():
            node(name).set_double_value(value)
        return fdm, node

    def reset(self, x0: Sequence[float], u0: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        """A fresh FGFDMExec at the state x0 (at the plant's speed and altitude), its controls at u0 (rad) before
        the initial condition is run, so that the actuators start where holding u0 keeps them."""
        x0, u0 = as_state(x0, "x0"), as_controls(u0, "u0")  # ValueError naming a wrong length
        self.close()
        fdm, node = self._new_fdm()
        p, q, r, alpha, beta, phi, theta = (float(v) for v in x0)
        V, altitude = self.speed_altitude()
        self._before_ic(node, tuple(float(v) for v in u0))
        u, v, w = V * math.cos(alpha) * math.cos(beta), V * math.sin(beta), V * math.sin(alpha) * math.cos(beta)
        ic = {"ic/h-sl-ft": altitude, "ic/phi-rad": phi, "ic/theta-rad": theta, "ic/psi-true-rad": 0.0}
        if self.steady_wind_fps:  # the wind in the initial condition; the body velocities relative to the ground
            north, east = self.steady_wind_fps
            ic.update({"ic/vw-mag-fps": math.hypot(north, east), "ic/vw-dir-deg": math.degrees(math.atan2(east, north))})
            du, dv, dw = _wind_in_body(north, east, phi, theta)
            u, v, w = u + du, v + dv, w + dw
        ic.update({"ic/u-fps": u, "ic/v-fps": v, "ic/w-fps": w, "ic/p-rad_sec": p, "ic/q-rad_sec": q, "ic/r-rad_sec": r})
        for name, value in ic.items():  # this order: attitude, wind, then body velocities, then rates
            node(name).set_double_value(value)
        if not fdm.run_ic():
            raise PlantError(f"JSBSim run_ic failed for {self.aircraft!r}")
        self.fdm = fdm
        for name, value in self.atmosphere.items():  # the turbulence seed: after run_ic, before the first run()
            node(name).set_double_value(value)
        self._after_ic(fdm, node)
        #: (last raw phi, last unwrapped phi) for `unwrap`
        self.phi_state = np.array([phi, phi])
        self._unwrap_phi()
        self._u = None
        self._frames = 0

    def speed_altitude(self) -> tuple[float, float]:
        """Initial airspeed (ft/s) and altitude (ft)."""
        return self.fc.V_fps, self.fc.altitude_ft

    def trim_state(self) -> tuple[float, ...]:
        """The equilibrium the plant starts from: the paper's x* at this flight condition."""
        return (0.0, 0.0, 0.0, self.fc.alpha0_rad, 0.0, 0.0, self.fc.theta0_rad)

    def _before_ic(self, node, u0: tuple[float, ...]) -> None:
        """Hook before run_ic: the controls at u0 (rad)."""
        node("simulation/gravity-model").set_double_value(0)  # spherical planet, no J2
        for n, value in zip(self._control_nodes, u0):
            n.set_double_value(value)

    def _after_ic(self, fdm, node) -> None:
        """Hook after run_ic (engines, for instance)."""

    def schedule_gust(self, start_s: float) -> None:
        """Start the 1-cosine gust (its atmosphere/cosine-gust/ properties set with the atmosphere) at start_s, which
        must begin a step() call (a whole number of controller periods)."""
        self.gust_start_frame = round(start_s / self.dt_s)

    def _advance(self, n_steps: int) -> None:
        """Count the frames of a step() call about to run, starting the gust at its frame."""
        if self.gust_start_frame is not None and self._frames == self.gust_start_frame:
            self.fdm.get_property_manager().get_node(GUST_START).set_double_value(1.0)
        self._frames += n_steps

    def _unwrap_phi(self) -> None:
        unwrap(self._phi_node.get_double_value(), self.phi_state)

    def step(self, u: Sequence[float], n_steps: int) -> None:
        fdm = self.fdm
        if tuple(u) != self._u:
            for n, value in zip(self._control_nodes, u):
                n.set_double_value(value)
            self._u = tuple(u)
            if self.refresh_derivatives:
                refresh_derivatives(fdm)
        self._advance(n_steps)
        run = fdm.run
        for _ in range(n_steps):
            run()
        self._unwrap_phi()

    def state(self) -> tuple[float, ...]:
        p, q, r, alpha, beta, _, theta = (n.get_double_value() for n in self._state_nodes)
        return (p, q, r, alpha, beta, float(self.phi_state[1]), theta)

    def air_data(self) -> AirData:
        V, qbar, mach, h, fz, weight = (n.get_double_value() for n in self._air_nodes)
        return AirData(V, qbar, mach, h, -fz / weight)

    def loop_io(self) -> LoopIO:
        """The loop's adapter to this plant, after `reset`."""
        gust = self.gust_start_frame
        return LoopIO(fdm=self.fdm, readings=(*self._state_nodes, *self._air_nodes), controls=tuple(self._control_nodes),
                      trim_surfaces=(0.0, 0.0, 0.0), offset=False, refresh=self.refresh_derivatives,
                      input_delay=self.input_delay, wind_step=any(self.atmosphere.get(w) for w in WIND_PROPERTIES),
                      apply_controls=None, throttles=(), hold=None, hold_steps=None,
                      gust_frame=gust, gust_node=self.fdm.get_property_manager().get_node(GUST_START) if gust is not None
                      else None, resume=self.resume_after_loop, **self._surface_io())

    def state_derivative(self) -> np.ndarray:
        """dx/dt as JSBSim computed it in its last frame: the body angular accelerations, alpha' and beta', and phi',
        theta' by the Euler kinematics of the state read now (rad/s, rad/s^2; the INDI law's measurement)."""
        pdot, qdot, rdot, alphadot, betadot = (n.get_double_value() for n in self._rate_nodes)
        p, q, r, _, _, phi, theta = self.state()
        return np.array([pdot, qdot, rdot, alphadot, betadot,
                         p + math.tan(theta) * (q * math.sin(phi) + r * math.cos(phi)),
                         q * math.cos(phi) - r * math.sin(phi)])

    def surface_readout(self) -> tuple[tuple, tuple[float, ...], tuple[float, ...]]:
        """(handles, zero, gain) of the surface positions where `logs_surfaces`: position = gain (reading - zero), in
        the law's rad (the deviation from trim, like u); no handles here (the controls are the surfaces)."""
        return (), (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)

    def surface_positions(self) -> tuple[float, ...]:
        """The surface positions now (law rad), as the loop logs them; () where `logs_surfaces` is False."""
        handles, zero, gain = self.surface_readout()
        return tuple(g * (h.get_double_value() - z) for h, z, g in zip(handles, zero, gain))

    def _surface_io(self) -> dict[str, tuple]:
        handles, zero, gain = self.surface_readout()
        return {"surfaces": tuple(handles), "surface_zero": tuple(zero), "surface_gain": tuple(gain)}

    def resume_after_loop(self, phi_state: Sequence[float], hold: Sequence[float] | None, frames: int) -> None:
        """Take back what a loop flown on this plant's nodes changed: phi's unwrapping (last raw, last unwrapped),
        the speed hold's state, the plant steps flown (the gust's frame counter), so that state() and step() go on
        from there."""
        self.phi_state[:] = phi_state
        if hold is not None:
            self.hold[:] = hold
        self._frames += frames

    def control_limits_rad(self) -> ControlLimits:
        """The paper-matching aircraft has no actuators: no bounds."""
        return None

    def property(self, name: str) -> float:
        """Read any catalogued property (for diagnostics and tests)."""
        return self.fdm.get_property_manager().get_node(name).get_double_value()

    def close(self) -> None:
        self.fdm = None

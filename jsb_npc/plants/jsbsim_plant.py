"""JSBSim as the truth plant, behind the same `Plant` interface as the paper model.

- a fresh `FGFDMExec` per run (`reset`): reruns are bit-identical;
- silent: JSBSIM_DEBUG=0 before the first instance, no <output>/<input> in our aircraft, output
  disabled; nothing is written and no socket is opened;
- `set_dt` before `load_model` (actuators freeze dt at load);
- every property name is looked up in JSBSim's catalog once (JSBSim accepts typos silently) and then
  read and written through node handles;
- the one-frame input delay of `run()` (it integrates with the derivatives of the previous frame) is
  removed by a zero-length step after each control change, which refreshes the derivatives;
- phi is unwrapped across +-180 deg.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Sequence

os.environ["JSBSIM_DEBUG"] = "0"  # before the first FGFDMExec: no banner

import jsbsim  # noqa: E402

from ..flight_condition import AIRCRAFT_MODELS_DIR, FlightCondition  # noqa: E402
from .base import PlantError  # noqa: E402

__all__ = ["JSBSimPlant", "make_jsbsim_plant", "STATE_PROPERTIES", "AIR_DATA_PROPERTIES", "INTEGRATORS",
           "DEFAULT_INTEGRATORS"]

STATE_PROPERTIES = ("velocities/p-aero-rad_sec", "velocities/q-aero-rad_sec", "velocities/r-aero-rad_sec",
                    "aero/alpha-rad", "aero/beta-rad", "attitude/phi-rad", "attitude/theta-rad")
AIR_DATA_PROPERTIES = ("velocities/vt-fps", "aero/qbar-psf", "velocities/mach", "position/h-sl-ft",
                       "forces/fbz-total-lbs", "inertia/weight-lbs")
_INTEGRATOR_PROPERTIES = ("simulation/integrator/rate/rotational", "simulation/integrator/rate/translational",
                          "simulation/integrator/position/rotational", "simulation/integrator/position/translational")
#: JSBSim integrator codes
INTEGRATORS = {"none": 0, "euler": 1, "trapezoidal": 2, "ab2": 3, "ab3": 4, "ab4": 5, "ab5": 9}
#: (rate rotational, rate translational, position rotational, position translational): the most
#: accurate set in the doublet study against RK4 of the paper model (README, "JSBSim integrators")
DEFAULT_INTEGRATORS = ("ab2", "euler", "ab2", "ab2")
_IC = ("ic/h-sl-ft", "ic/phi-rad", "ic/theta-rad", "ic/psi-true-rad", "ic/u-fps", "ic/v-fps", "ic/w-fps",
       "ic/p-rad_sec", "ic/q-rad_sec", "ic/r-rad_sec")
_TWO_PI = 2.0 * math.pi


class JSBSimPlant:
    """A JSBSim aircraft flown from the seven paper states; controls in rad on our own properties."""

    def __init__(self, aircraft: str, fc: FlightCondition, dt_s: float = 0.001, *, model_name: str = "jsbsim",
                 control_properties: Sequence[str] = ("npc/aileron-rad", "npc/rudder-rad", "npc/elevator-rad"),
                 settings: dict[str, float] | None = None, integrators: Sequence[str] = DEFAULT_INTEGRATORS,
                 refresh_derivatives: bool = True, aircraft_dir: Path = AIRCRAFT_MODELS_DIR) -> None:
        self.aircraft = aircraft
        self.fc = fc
        self.dt_s = float(dt_s)
        self.model_name = model_name
        self.control_properties = tuple(control_properties)
        self.settings = dict(settings or {})
        bad = [i for i in integrators if i not in INTEGRATORS]
        if bad or len(integrators) != 4:
            raise PlantError(f"integrators {list(integrators)}: need 4 of {', '.join(INTEGRATORS)}")
        self.integrators = tuple(integrators)
        self.refresh_derivatives = refresh_derivatives
        self.aircraft_dir = Path(aircraft_dir)
        if not (self.aircraft_dir / aircraft / f"{aircraft}.xml").is_file():
            raise PlantError(f"no JSBSim aircraft {aircraft!r} in {self.aircraft_dir}; run scripts/generate_aircraft.py")
        self.fdm = None

    #: further properties a subclass reads or writes (checked against the catalogue too)
    extra_properties: tuple[str, ...] = ()

    # -- construction ------------------------------------------------------------------------
    def _new_fdm(self):
        root = jsbsim.get_default_root_dir()
        fdm = jsbsim.FGFDMExec(root, None)
        fdm.set_debug_level(0)
        fdm.disable_output()
        fdm.set_dt(self.dt_s)
        loaded = fdm.load_model_with_paths(self.aircraft, str(self.aircraft_dir), os.path.join(root, "engine"),
                                           os.path.join(root, "systems"))
        if not loaded:
            raise PlantError(f"JSBSim could not load aircraft {self.aircraft!r} from {self.aircraft_dir}")
        catalog = {entry.split(" (")[0] for entry in fdm.get_property_catalog()}
        wanted = (STATE_PROPERTIES + AIR_DATA_PROPERTIES + _INTEGRATOR_PROPERTIES + _IC + self.control_properties
                  + ("simulation/gravity-model",) + tuple(self.settings) + self.extra_properties)
        unknown = [name for name in wanted if name.replace("[0]", "") not in catalog]  # the catalogue omits [0]
        if unknown:
            raise PlantError(f"JSBSim aircraft {self.aircraft!r} has no properties {unknown}")
        manager = fdm.get_property_manager()
        node = manager.get_node
        self._state_nodes = [node(n) for n in STATE_PROPERTIES]
        self._air_nodes = [node(n) for n in AIR_DATA_PROPERTIES]
        self._control_nodes = [node(n) for n in self.control_properties]
        self._extra_nodes = {n: node(n) for n in self.extra_properties}
        for name, code in zip(_INTEGRATOR_PROPERTIES, self.integrators):
            node(name).set_double_value(INTEGRATORS[code])
        for name, value in self.settings.items():
            node(name).set_double_value(value)
        return fdm, node

    def reset(self, x0: Sequence[float]) -> None:
        """A fresh FGFDMExec at the state x0 (at the plant's speed and altitude)."""
        self.close()
        fdm, node = self._new_fdm()
        p, q, r, alpha, beta, phi, theta = (float(v) for v in x0)
        V, altitude = self.speed_altitude()
        self._before_ic(node)
        ic = {
            "ic/h-sl-ft": altitude, "ic/phi-rad": phi, "ic/theta-rad": theta, "ic/psi-true-rad": 0.0,
            "ic/u-fps": V * math.cos(alpha) * math.cos(beta), "ic/v-fps": V * math.sin(beta),
            "ic/w-fps": V * math.sin(alpha) * math.cos(beta),
            "ic/p-rad_sec": p, "ic/q-rad_sec": q, "ic/r-rad_sec": r,
        }
        for name in _IC:  # this order: attitude, then body velocities, then rates
            node(name).set_double_value(ic[name])
        if not fdm.run_ic():
            raise PlantError(f"JSBSim run_ic failed for {self.aircraft!r}")
        self.fdm = fdm
        self._after_ic(fdm, node)
        self._phi_raw = self._state_nodes[5].get_double_value()
        self._phi = phi + (self._phi_raw - phi - _TWO_PI * round((self._phi_raw - phi) / _TWO_PI))
        self._u = None

    def speed_altitude(self) -> tuple[float, float]:
        """Initial airspeed (ft/s) and altitude (ft)."""
        return self.fc.V_fps, self.fc.altitude_ft

    def trim_state(self) -> tuple[float, ...]:
        """The equilibrium the plant starts from: the paper's x* at this flight condition."""
        return (0.0, 0.0, 0.0, self.fc.alpha0_rad, 0.0, 0.0, self.fc.theta0_rad)

    def _before_ic(self, node) -> None:
        node("simulation/gravity-model").set_double_value(0)  # spherical planet, no J2
        for n in self._control_nodes:
            n.set_double_value(0.0)

    def _after_ic(self, fdm, node) -> None:
        """Hook after run_ic (engines, for instance)."""

    def _unwrap_phi(self) -> None:
        raw = self._state_nodes[5].get_double_value()
        jump = raw - self._phi_raw
        self._phi += jump - _TWO_PI * round(jump / _TWO_PI)
        self._phi_raw = raw

    def step(self, u: Sequence[float], n_steps: int) -> None:
        fdm = self.fdm
        if tuple(u) != self._u:
            for n, value in zip(self._control_nodes, u):
                n.set_double_value(value)
            self._u = tuple(u)
            if self.refresh_derivatives:
                fdm.suspend_integration()
                fdm.run()
                fdm.resume_integration()
        run = fdm.run
        for _ in range(n_steps):
            run()
        self._unwrap_phi()

    def state(self) -> tuple[float, ...]:
        p, q, r, alpha, beta, _, theta = (n.get_double_value() for n in self._state_nodes)
        return (p, q, r, alpha, beta, self._phi, theta)

    def air_data(self) -> tuple[float, float, float, float, float]:
        V, qbar, mach, h, fz, weight = (n.get_double_value() for n in self._air_nodes)
        return (V, qbar, mach, h, -fz / weight)

    def property(self, name: str) -> float:
        """Read any catalogued property (for diagnostics and tests)."""
        return self.fdm.get_property_manager().get_node(name).get_double_value()

    def close(self) -> None:
        self.fdm = None


def make_jsbsim_plant(scenario, fc: FlightCondition) -> JSBSimPlant:
    """The plant named by scenario.plant.model ('jsbsim') at flight condition `fc`."""
    from ..jsbsim_xml import KINEMATICS_PROPERTY, aircraft_name
    from ..scenario import ScenarioError

    model = scenario.plant.model
    if model == "jsbsim":
        paper = 1.0 if scenario.plant.kinematics == "paper" else 0.0
        return JSBSimPlant(aircraft_name(fc), fc, scenario.timing.plant_dt_s, settings={KINEMATICS_PROPERTY: paper})
    if model == "jsbsim-full":
        from .jsbsim_full import make_full_plant

        return make_full_plant(scenario, fc)
    raise ScenarioError(f"plant.model: {model!r} is not a JSBSim plant; allowed: jsbsim, jsbsim-full")

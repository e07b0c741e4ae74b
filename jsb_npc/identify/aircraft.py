"""`jsb-npc identify`: the paper's model of a JSBSim aircraft at one condition, written as a flight-condition
file with its provenance (aircraft, file hash, condition, trim, method, steps, fit residuals)."""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from ..aircraft.atmosphere import standard_atmosphere
from ..aircraft.flight_condition import DERIVATIVE_NAMES, FlightCondition, flight_condition_from_dict
from ..aircraft.names import CONTROL_NAMES
from ..errors import UserError
from ..plants.aircraft_files import (ControlChannel, aircraft_label, control_map_text, default_control_map,
                                     resolve_aircraft)
from ..plants.aircraft_trim import TRIM_TOLERANCE, trim_aircraft
from ..plants.jsbsim_aircraft import AircraftTrim, JSBSimAircraftPlant
from ..plants.jsbsim_plant import jsbsim
from ..toml_io import dumps_toml
from ..atomic import write_text_atomic
from .derivatives import STEPS, Fit, identify_derivatives

__all__ = ["Identification", "identify_aircraft", "IdentifyError", "condition_name", "IDENTIFY_DT_S"]

#: the plant step of the probes and the trim (a zero-length step does not integrate; the FCS advances by it)
IDENTIFY_DT_S = 0.001
#: a control whose every moment and force derivative is below this has no instantaneous effect
_NO_EFFECT = 1e-9


class IdentifyError(UserError):
    """An aircraft that cannot be identified (no trim, a control with no effect)."""


@dataclass(frozen=True)
class Identification:
    """The identified flight condition, with the trim and the fit of every derivative."""

    fc: FlightCondition
    trim: AircraftTrim
    fits: Mapping[str, Fit]
    probes: int
    inertia: Mapping[str, float]

    def write(self, path: str | Path) -> Path:
        """Write the flight-condition file (atomically); returns its path."""
        path = Path(path)
        header = (f"Flight condition {self.fc.name}: the paper's 7-state model identified from the JSBSim aircraft "
                  f"{self.fc.provenance['aircraft']}\nby jsb-npc identify (see [provenance]). GENERATED; rerun the "
                  "identification rather than editing it.")
        write_text_atomic(path, dumps_toml(self.fc.to_dict(), header=header))
        return path


def condition_name(aircraft: str, mach: float, altitude_ft: float) -> str:
    """A flight-condition name from the aircraft and condition, e.g. f16-M0.6-15000ft."""
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", f"{aircraft}-M{mach:g}-{altitude_ft:g}ft").lstrip("._-")
    return (name or "identified")[:64]


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def identify_aircraft(aircraft: str, mach: float, altitude_ft: float, *, aircraft_path: str | Path | None = None,
                      controls: Mapping[str, ControlChannel] | None = None, settings: Mapping[str, float] | None = None,
                      name: str | None = None, dt_s: float = IDENTIFY_DT_S) -> Identification:
    """Trim `aircraft` in level flight at (mach, altitude_ft) and identify every derivative of Eq. (26)."""
    if not (0.05 <= mach <= 5.0 and math.isfinite(mach)):
        raise IdentifyError(f"--mach {mach}: outside 0.05..5")
    try:
        standard_atmosphere(altitude_ft)
    except ValueError as exc:
        raise IdentifyError(f"--altitude-ft {altitude_ft}: {exc}") from None
    model, directory = resolve_aircraft(aircraft, aircraft_path)
    channels = default_control_map(model, controls)
    settings = dict(settings or {})
    trim = trim_aircraft(model, directory, channels, settings, mach, altitude_ft, dt_s)
    plant = JSBSimAircraftPlant(model, directory, trim, dt_s, controls=channels, settings=settings)
    plant.reset(plant.trim_state())
    inertia = plant.inertia()
    values, fits, probes = identify_derivatives(plant, trim)
    for i, control in enumerate(CONTROL_NAMES):
        column = [fits[n].value for n in _CONTROL_TERMS[control]]
        if max(abs(v) for v in column) < _NO_EFFECT:
            raise IdentifyError(f"{model}: the {control} ({channels[i].property}) has no instantaneous effect on the "
                                "moments or forces (a pilot command behind an actuator?); map it to the surface "
                                "position the aircraft's aerodynamics read")
    label = aircraft_label(model, directory)
    xml = directory / model / f"{model}.xml"
    air = standard_atmosphere(altitude_ft)
    qbar = 0.5 * air.density_slug_ft3 * trim.V_fps**2
    r = trim.residuals
    provenance = {
        "source": f"identified from the JSBSim aircraft {label} by jsb-npc identify (JSBSim {jsbsim.__version__})",
        "status": "IDENTIFIED from a simulator model, not flight data: the derivatives are those of the JSBSim "
                  "aircraft file at this trim",
        "aircraft": label,
        "aircraft_file": str(xml) if not label.startswith(("jsbsim:", "jsb-npc:")) else f"{label.split(':')[0]} package: "
                         f"{'aircraft/' if label.startswith('jsbsim:') else 'aircraft_models/'}{model}/{model}.xml",
        "aircraft_sha256": _sha256(xml),
        "condition": f"Mach {mach:g}, {altitude_ft:g} ft, V = {trim.V_fps:.4f} ft/s, qbar = {qbar:.3f} lbf/ft^2 (1976 "
                     "standard atmosphere), level flight, wings level",
        "trim": f"the project's least-squares trim on u', w', q': alpha = theta = {math.degrees(trim.alpha_rad):.6f} deg, "
                f"{channels[2].property} = {trim.controls[2]:.8g}, "
                + (f"throttle {trim.throttle:.6f}, thrust {trim.thrust_lbf:.1f} lbf" if trim.throttle is not None
                   else "no engines")
                + f"; residuals u'/g {r['udot_g']:.2g}, w'/g {r['wdot_g']:.2g}, q' {r['qdot_rad_s2']:.2g} rad/s^2 "
                  f"(tolerance {TRIM_TOLERANCE:g}), v'/g {r['vdot_g']:.2g}, p' {r['pdot_rad_s2']:.2g}, "
                  f"r' {r['rdot_rad_s2']:.2g} rad/s^2",
        "method": "central differences about the trim at three steps per variable, each probe a fresh FGFDMExec read "
                  "after zero-length steps (JSBSim's alpha' consistent with the state, engines at steady state, surfaces "
                  "held by the plant); derivative = d0 of the least-squares fit D(a) = d0 + d2 a^2; moment terms from "
                  "JSBSim's p', q', r' (full inertia tensor), force terms from alpha', beta' of the body accelerations "
                  "(aerodynamic and propulsive forces, exact kinematics); mixed differences for the alpha cross terms "
                  "and m_alphadot = -d2 q'/dp dbeta; i1 = (Iz - Iy)/Ix, i2 = (Iz - Ix)/Iy, i3 = (Iy - Ix)/Iz",
        "steps": f"angles {', '.join(f'{math.degrees(s):g}' for s in STEPS['angle'])} deg; rates "
                 f"{', '.join(f'{math.degrees(s):g}' for s in STEPS['rate'])} deg/s; controls "
                 f"{', '.join(f'{math.degrees(s):g}' for s in STEPS['control'])} deg of the law's u; {probes} probes",
        "controls": control_map_text(channels),
        "settings": ", ".join(f"{k} = {v:g}" for k, v in settings.items()) or "none",
        "inertia": f"Ixx {inertia['ixx']:.6g}, Iyy {inertia['iyy']:.6g}, Izz {inertia['izz']:.6g}, Ixz {inertia['ixz']:.6g} "
                   f"slug ft^2, mass {inertia['mass']:.6g} slug" + ("; the 7-state model has no Ixz products in its "
                   "gyroscopic terms" if abs(inertia["ixz"]) > 0 else ""),
        "units": "rad, s; moment terms per unit inertia (rad/s^2 per rad or per rad/s), force terms per m*V (1/s)",
    }
    provenance.update({f"fit_{n}": fits[n].as_text() for n in DERIVATIVE_NAMES if n in fits})
    data = {"name": name or condition_name(model, mach, altitude_ft), "mach": float(mach), "altitude_ft": float(altitude_ft),
            "alpha0_deg": math.degrees(trim.alpha_rad), "theta0_deg": math.degrees(trim.theta_rad),
            "provenance": provenance, "derivatives": {n: float(values[n]) for n in DERIVATIVE_NAMES}}
    fc = flight_condition_from_dict(data, where=f"identified {model}")
    return Identification(fc, trim, fits, probes, inertia)


#: the derivatives through which each control acts
_CONTROL_TERMS = {"aileron": ("l_da", "n_da", "y_da"), "rudder": ("l_dr", "n_dr", "y_dr"),
                  "elevator": ("mbar_de", "z_de")}

"""Generate the full-nonlinear, variable-speed JSBSim aircraft (model `jsbsim-full`).

`aircraft_models/npc_full/npc_full.xml`, one file for every flight condition: nondimensional
coefficients derived from FC1 with the airframe of airframe.toml, so forces and moments scale with
dynamic pressure and rate terms with b/2V or cbar/2V; the alpha cross terms kept; lift from a trim
CL, CL_alpha and CL_de (optionally a lift curve that saturates and falls past stall); a drag polar;
two J79-GE-11A turbines from the jsbsim package with direct thrusters and two fuel tanks; JSBSim's
standard atmosphere and its default planet (WGS84, rotating, with J2); actuators as JSBSim
<actuator> components with position and rate limits held in properties (configurable per run), each fed
through an optional first-order lag (a <lag_filter> with c1 = 1/tau in a property, and a <switch> that passes the
command itself while the lag is off, so the default flies exactly as without it). The lag filters the command's
deviation from a zero property (the plant sets it to the trim surface position): JSBSim starts a filter at 0, not
at its input, so the lagged surface starts at trim.

The pitch damping is split back into its physical parts: m_q = mbar_q - m_alphadot and
m_alpha = mbar_alpha - m_alphadot z_alpha, with the m_alphadot term driven by JSBSim's own alpha'.

Every coefficient is a function `npc/coef/<name>` of the derivative scales `npc/scale/<derivative>` (default 1.0,
set per run: `plant.derivative_scale`), so that the aircraft flown is the one this generator would write from FC1 with
each derivative multiplied by its scale: Cl_beta = s(l_beta) l_beta Ix/(qbar S b), and so on, each coefficient scaled
by the one derivative it comes from (l_beta scales Cl_beta, not its alpha cross term Cl_beta_alpha, which
l_beta_alpha scales: as on the other plants). The split pitch terms take the paper's combined derivatives, scaled:
Cm_alpha ~ s(mbar_alpha) mbar_alpha - s(m_alphadot) m_alphadot s(z_alpha) z_alpha, Cm_q ~ s(mbar_q) mbar_q -
s(m_alphadot) m_alphadot, Cm_de ~ s(mbar_de) mbar_de - s(m_alphadot) m_alphadot s(z_de) z_de, Cm_alphadot ~
s(m_alphadot) m_alphadot: mbar_alpha, mbar_q and mbar_de stay the aircraft's total responses to alpha, q and dE (what
`jsb-npc identify` measures) and m_alphadot moves only the alpha-dot part. With the stall model, s(z_alpha) scales the
lift curve's departure from CL_0 (slope and CL_max - CL_0 alike). A scale of 1.0 is exact: the nominal arithmetic is
unchanged bit for bit.

`MassOffsets` (plant.mass_scale, plant.inertia_scale, plant.cg_offset_in) writes a variant of the file with other mass
properties: the empty weight takes the change of total weight (the fuel stays as shipped), Ixx, Iyy, Izz are scaled,
and the CG moves with the fuel tanks (so the tanks add no parallel-axis inertia and burning fuel does not move the CG)
relative to the aerodynamic reference point and the engines, which stay where they are.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Mapping

from .atmosphere import G0_FPS2
from .flight_condition import FlightCondition
from .names import CONTROL_NAMES
from .paper_xml import SCALE_PROPERTIES, scale_property
from .xml_builder import axis, el, function, num, op, prop, to_text, val

__all__ = ["FULL_AIRCRAFT", "nondimensional_coefficients", "full_xml", "COMMAND_PROPERTIES",
           "POSITION_PROPERTIES", "STALL_PROPERTY", "actuator_properties", "lag_properties", "THROTTLE_PROPERTIES",
           "coefficient_property", "COEFFICIENT_DERIVATIVE", "MassOffsets", "NOMINAL_MASS"]

FULL_AIRCRAFT = "npc_full"
COMMAND_PROPERTIES = tuple(f"npc/{c}-cmd-rad" for c in CONTROL_NAMES)
POSITION_PROPERTIES = tuple(f"npc/{c}-pos-rad" for c in CONTROL_NAMES)
STALL_PROPERTY = "npc/stall-model"
THROTTLE_PROPERTIES = ("fcs/throttle-cmd-norm[0]", "fcs/throttle-cmd-norm[1]")

P, Q, R = "velocities/p-aero-rad_sec", "velocities/q-aero-rad_sec", "velocities/r-aero-rad_sec"
ALPHA, BETA = "aero/alpha-rad", "aero/beta-rad"
DA = "npc/delta-alpha-rad"
PHAT, QHAT, RHAT, ADOTHAT = "npc/p-hat", "npc/q-hat", "npc/r-hat", "npc/alphadot-hat"
AIL, RUD, ELE = POSITION_PROPERTIES
_S = scale_property
#: the derivative each coefficient is derived from alone (and scaled by); Cm_alpha, Cm_q, Cm_de combine several
#: (see the module docstring) and CL_0 = W/(qbar1 S) none
COEFFICIENT_DERIVATIVE = {
    "Cl_beta": "l_beta", "Cl_beta_alpha": "l_beta_alpha", "Cl_p": "l_p", "Cl_q": "l_q", "Cl_r": "l_r",
    "Cl_r_alpha": "l_r_alpha", "Cl_da": "l_da", "Cl_alpha_da": "l_alpha_da", "Cl_dr": "l_dr",
    "Cm_alphadot": "m_alphadot",
    "Cn_beta": "n_beta", "Cn_p": "n_p", "Cn_p_alpha": "n_p_alpha", "Cn_q": "n_q", "Cn_r": "n_r", "Cn_da": "n_da",
    "Cn_alpha_da": "n_alpha_da", "Cn_dr": "n_dr",
    "CL_alpha": "z_alpha", "CL_de": "z_de", "CY_beta": "y_beta", "CY_da": "y_da", "CY_dr": "y_dr",
}


def coefficient_property(name: str) -> str:
    """The property holding coefficient `name` (per rad, or per unit p b/2V, ...), scales applied."""
    return f"npc/coef/{name}"


@dataclass(frozen=True)
class MassOffsets:
    """jsbsim-full's mass properties against airframe.toml: total weight x mass_scale, Ixx, Iyy, Izz x their scales,
    the CG moved by cg_in = (aft, right, up) inches (JSBSim's structural frame: x aft, y right, z up)."""

    mass_scale: float = 1.0
    inertia_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    cg_in: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def nominal(self) -> bool:
        return self == NOMINAL_MASS


NOMINAL_MASS = MassOffsets()


def actuator_properties(control: str) -> tuple[str, str, str]:
    """(min rad, max rad, rate rad/s) property names of one actuator."""
    return (f"npc/{control}-min-rad", f"npc/{control}-max-rad", f"npc/{control}-rate-rad_sec")


def lag_properties(control: str) -> tuple[str, str, str]:
    """(on 0/1, c1 = 1/tau in 1/s, zero in rad) property names of one actuator's first-order lag."""
    return (f"npc/{control}-lag-on", f"npc/{control}-lag-c1-1_sec", f"npc/{control}-lag-zero-rad")


def _factors(fc1: FlightCondition, airframe: Mapping) -> tuple[float, ...]:
    """(roll, pitch, yaw, lat, lon, force): derivative -> coefficient factors at FC1 (inertia / (qbar S length),
    2V/b and 2V/c per unit of b/2V and c/2V, m V / (qbar S))."""
    q, V = fc1.qbar_psf, fc1.V_fps
    S, b, c = airframe["wing_area_ft2"], airframe["wingspan_ft"], airframe["chord_ft"]
    ix, iy, iz = airframe["ixx_slug_ft2"], airframe["iyy_slug_ft2"], airframe["izz_slug_ft2"]
    m = airframe["weight_lbf"] / G0_FPS2
    return ix / (q * S * b), iy / (q * S * c), iz / (q * S * b), 2.0 * V / b, 2.0 * V / c, m * V / (q * S)


def nondimensional_coefficients(fc1: FlightCondition, airframe: Mapping) -> dict[str, float]:
    """Coefficients per rad (rates per unit p b/2V, q c/2V, r b/2V, alpha' c/2V) from the FC1 derivatives."""
    d = fc1.derivatives
    roll, pitch, yaw, lat, lon, force = _factors(fc1, airframe)
    m_alpha = d["mbar_alpha"] - d["m_alphadot"] * d["z_alpha"]
    m_q = d["mbar_q"] - d["m_alphadot"]
    m_de = d["mbar_de"] - d["m_alphadot"] * d["z_de"]
    return {
        "Cl_beta": d["l_beta"] * roll, "Cl_beta_alpha": d["l_beta_alpha"] * roll, "Cl_p": d["l_p"] * roll * lat,
        "Cl_q": d["l_q"] * roll * lon, "Cl_r": d["l_r"] * roll * lat, "Cl_r_alpha": d["l_r_alpha"] * roll * lat,
        "Cl_da": d["l_da"] * roll, "Cl_alpha_da": d["l_alpha_da"] * roll, "Cl_dr": d["l_dr"] * roll,
        "Cm_alpha": m_alpha * pitch, "Cm_q": m_q * pitch * lon, "Cm_alphadot": d["m_alphadot"] * pitch * lon,
        "Cm_de": m_de * pitch,
        "Cn_beta": d["n_beta"] * yaw, "Cn_p": d["n_p"] * yaw * lat, "Cn_p_alpha": d["n_p_alpha"] * yaw * lat,
        "Cn_q": d["n_q"] * yaw * lon, "Cn_r": d["n_r"] * yaw * lat, "Cn_da": d["n_da"] * yaw,
        "Cn_alpha_da": d["n_alpha_da"] * yaw, "Cn_dr": d["n_dr"] * yaw,
        "CL_0": airframe["weight_lbf"] / (fc1.qbar_psf * airframe["wing_area_ft2"]), "CL_alpha": -d["z_alpha"] * force, "CL_de": -d["z_de"] * force,
        "CY_beta": d["y_beta"] * force, "CY_da": d["y_da"] * force, "CY_dr": d["y_dr"] * force,
    }


def _coefficient_functions(fc1: FlightCondition, k: Mapping[str, float], airframe: Mapping) -> list[ET.Element]:
    """npc/coef/<name> for every coefficient but CL_0, each the nominal value times its scales (the same arithmetic
    as nondimensional_coefficients, so scales of 1.0 give its numbers exactly)."""
    d = fc1.derivatives
    _, pitch, _, _, lon, _ = _factors(fc1, airframe)

    def scaled(value: float, *derivatives: str) -> ET.Element:
        return op("product", val(value), *(prop(_S(n)) for n in derivatives))

    def combined(name: str, total: str, other: str | None, *factors: float) -> ET.Element:
        """(s(total) total - s(m_alphadot) m_alphadot [s(other) other]) x factors"""
        alphadot = d["m_alphadot"] * d[other] if other else d["m_alphadot"]
        with_other = (other,) if other else ()
        body = op("difference", scaled(d[total], total), scaled(alphadot, "m_alphadot", *with_other))
        described = f"s({total}) {total} - s(m_alphadot) m_alphadot" + "".join(f" s({o}) {o}" for o in with_other)
        return function(coefficient_property(name), f"{name} = ({described}) x {' x '.join(map(repr, factors))}",
                        op("product", body, *(val(f) for f in factors)))

    functions = [function(coefficient_property(name), f"{name} = s({n}) x {k[name]!r}", scaled(k[name], n))
                 for name, n in COEFFICIENT_DERIVATIVE.items()]
    functions += [combined("Cm_alpha", "mbar_alpha", "z_alpha", pitch), combined("Cm_q", "mbar_q", None, pitch, lon),
                  combined("Cm_de", "mbar_de", "z_de", pitch)]
    return functions


def _terms(k: Mapping[str, float], terms: list[tuple[str, tuple[str, ...]]]) -> ET.Element:
    """sum of coefficient (its npc/coef/ property) x properties, coefficients that are zero at FC1 left out."""
    return op("sum", *(op("product", prop(coefficient_property(name)), *(prop(p) for p in props))
                       for name, props in terms if k[name] != 0.0))


def _stall_table(k: Mapping[str, float], full: Mapping, alpha0: float) -> ET.Element:
    """CL(alpha) table: linear to +-stall_linear_to_deg, then the given |CL| shape, mirrored."""
    linear_to = full["stall_linear_to_deg"]
    cl_lin = lambda a_deg: k["CL_0"] + k["CL_alpha"] * (math.radians(a_deg) - alpha0)  # noqa: E731
    points = [(-a, -cl) for a, cl in zip(reversed(full["stall_alpha_deg"]), reversed(full["stall_cl"]))]
    points += [(-linear_to, cl_lin(-linear_to)), (0.0, cl_lin(0.0)), (linear_to, cl_lin(linear_to))]
    points += list(zip(full["stall_alpha_deg"], full["stall_cl"]))
    rows = "\n" + "\n".join(f"          {math.radians(a)!r} {cl!r}" for a, cl in points) + "\n        "
    return el("table", el("independentVar", text=ALPHA, lookup="row"), el("tableData", text=rows))


def _aero(fc1: FlightCondition, k: Mapping[str, float], full: Mapping, airframe: Mapping) -> ET.Element:
    aero = el("aerodynamics")
    aero.append(el("property", text=STALL_PROPERTY, value="0"))
    aero.append(ET.Comment(" multipliers of the derivatives the coefficients come from (1 = nominal) "))
    for name in SCALE_PROPERTIES:
        aero.append(el("property", text=name, value="1"))
    aero.extend(_coefficient_functions(fc1, k, airframe))
    za = prop(_S("z_alpha"))
    aero.extend([
        function(DA, "alpha - alpha0 of FC1 (rad)", op("difference", prop(ALPHA), val(fc1.alpha0_rad))),
        function(PHAT, "p b/2V", op("product", prop(P), prop("aero/bi2vel"))),
        function(QHAT, "q cbar/2V", op("product", prop(Q), prop("aero/ci2vel"))),
        function(RHAT, "r b/2V", op("product", prop(R), prop("aero/bi2vel"))),
        function(ADOTHAT, "alpha' cbar/2V", op("product", prop("aero/alphadot-rad_sec"), prop("aero/ci2vel"))),
        function("npc/CL-linear", "CL_0 + CL_alpha (alpha - alpha0) + CL_de dE",
                 op("sum", val(k["CL_0"]), *_terms(k, [("CL_alpha", (DA,)), ("CL_de", (ELE,))]))),
        function("npc/CL-stall-table", "saturating lift curve past stall (table, nominal)",
                 _stall_table(k, full, fc1.alpha0_rad)),
        function("npc/CL-stall", "the table + (s(z_alpha) - 1)(table - CL_0) + CL_de dE",
                 op("sum", prop("npc/CL-stall-table"),
                    op("product", op("difference", za, val(1.0)),
                       op("difference", prop("npc/CL-stall-table"), val(k["CL_0"]))),
                    op("product", prop(coefficient_property("CL_de")), prop(ELE)))),
        function("npc/CL", "the linear lift curve, or with npc/stall-model = 1 the saturating one",
                 op("sum", op("product", op("difference", val(1.0), prop(STALL_PROPERTY)), prop("npc/CL-linear")),
                    op("product", prop(STALL_PROPERTY), prop("npc/CL-stall")))),
    ])
    qS = "aero/qbar-area"
    aero.append(axis("DRAG", function("aero/force/drag-lbf", f"qbar S (CD0 + k CL^2), CD0 = {full['cd0']:g}, k = {full['k_induced']:g}",
                                      op("product", prop(qS), op("sum", val(full["cd0"]),
                                         op("product", val(full["k_induced"]), prop("npc/CL"), prop("npc/CL")))))))
    aero.append(axis("SIDE", function("aero/force/side-lbf", "qbar S (CY_beta beta + CY_da dA + CY_dr dR)",
                                      op("product", prop(qS), _terms(k, [("CY_beta", (BETA,)), ("CY_da", (AIL,)),
                                                                         ("CY_dr", (RUD,))])))))
    aero.append(axis("LIFT", function("aero/force/lift-lbf", "qbar S CL", op("product", prop(qS), prop("npc/CL")))))
    roll = [("Cl_beta", (BETA,)), ("Cl_beta_alpha", (BETA, DA)), ("Cl_p", (PHAT,)), ("Cl_q", (QHAT,)),
            ("Cl_r", (RHAT,)), ("Cl_r_alpha", (RHAT, DA)), ("Cl_da", (AIL,)), ("Cl_alpha_da", (DA, AIL)),
            ("Cl_dr", (RUD,))]
    pitch = [("Cm_alpha", (DA,)), ("Cm_q", (QHAT,)), ("Cm_alphadot", (ADOTHAT,)), ("Cm_de", (ELE,))]
    yaw = [("Cn_beta", (BETA,)), ("Cn_p", (PHAT,)), ("Cn_p_alpha", (PHAT, DA)), ("Cn_q", (QHAT,)),
           ("Cn_r", (RHAT,)), ("Cn_da", (AIL,)), ("Cn_alpha_da", (DA, AIL)), ("Cn_dr", (RUD,))]
    aero.append(axis("ROLL", function("aero/moment/roll-lbfft", "qbar S b Cl", op("product", prop(qS), prop("metrics/bw-ft"), _terms(k, roll)))))
    aero.append(axis("PITCH", function("aero/moment/pitch-lbfft", "qbar S cbar Cm", op("product", prop(qS), prop("metrics/cbarw-ft"), _terms(k, pitch)))))
    aero.append(axis("YAW", function("aero/moment/yaw-lbfft", "qbar S b Cn", op("product", prop(qS), prop("metrics/bw-ft"), _terms(k, yaw)))))
    return aero


def _flight_control(actuators: Mapping) -> ET.Element:
    fcs = el("flight_control", name="npc-actuators")
    channel = el("channel", name="surfaces")
    for control, cmd, pos in zip(CONTROL_NAMES, COMMAND_PROPERTIES, POSITION_PROPERTIES):
        lo, hi, rate = actuator_properties(control)
        fcs.append(el("property", text=cmd, value="0"))
        fcs.append(el("property", text=lo, value=num(math.radians(actuators[f"{control}_min_deg"]))))
        fcs.append(el("property", text=hi, value=num(math.radians(actuators[f"{control}_max_deg"]))))
        fcs.append(el("property", text=rate, value=num(math.radians(actuators[f"{control}_rate_dps"]))))
        on, c1, zero = lag_properties(control)
        fcs.append(el("property", text=on, value="0"))
        fcs.append(el("property", text=c1, value="1"))
        fcs.append(el("property", text=zero, value="0"))
        deviation, lagged_deviation = f"npc/{control}-lag-input-rad", f"npc/{control}-lag-output-rad"
        lagged, selected = f"npc/{control}-lagged-rad", f"npc/{control}-actuator-input-rad"
        channel.append(el("summer", el("input", text=cmd), el("input", text=f"-{zero}"), el("output", text=deviation),
                          name=f"npc/{control}-lag-deviation"))
        channel.append(el("lag_filter", el("input", text=deviation), el("c1", text=c1),
                          el("output", text=lagged_deviation), name=f"npc/{control}-lag"))
        channel.append(el("summer", el("input", text=lagged_deviation), el("input", text=zero),
                          el("output", text=lagged), name=f"npc/{control}-lagged"))
        channel.append(el("switch", el("default", value=cmd), el("test", text=f"{on} GT 0.5", value=lagged),
                          el("output", text=selected), name=f"npc/{control}-lag-switch"))
        channel.append(el("actuator", el("input", text=selected), el("rate_limit", text=rate),
                          el("clipto", el("min", text=lo), el("max", text=hi)), el("output", text=pos),
                          name=f"npc/{control}-actuator"))
    fcs.append(channel)
    return fcs


def _location(xyz: tuple[float, float, float]) -> ET.Element:
    """<location unit="IN"> with x, y, z children."""
    return el("location", *(el(axis_, text=num(v)) for axis_, v in zip("xyz", xyz)), unit="IN")


def _propulsion(full: Mapping, cg_in: tuple[float, float, float]) -> ET.Element:
    propulsion = el("propulsion")
    for i, side in enumerate((-1.0, 1.0)):
        y = num(side * full["engine_lateral_offset_in"])
        location = lambda: el("location", el("x", text="0.0"), el("y", text=y), el("z", text="0.0"), unit="IN")  # noqa: E731
        orient = lambda: el("orient", el("pitch", text="0.0"), el("roll", text="0.0"), el("yaw", text="0.0"), unit="DEG")  # noqa: E731
        propulsion.append(el("engine", el("feed", text=str(i)),
                             el("thruster", location(), orient(), file="direct"), file="J79-GE-11A"))
    for i in range(2):  # the tanks at the CG (moved with it)
        propulsion.append(el("tank", _location(cg_in),
                             el("capacity", text=num(1.5 * full["fuel_per_tank_lbf"]), unit="LBS"),
                             el("contents", text=num(full["fuel_per_tank_lbf"]), unit="LBS"), type="FUEL", number=str(i)))
    return propulsion


def _mass_balance(airframe: Mapping, mass: MassOffsets) -> ET.Element:
    """Inertias (slug ft^2) and empty weight (lbf) with `mass` applied, and the CG (in)."""
    full = airframe["full"]
    inertias = [(tag, airframe[f"{tag}_slug_ft2"] * scale) for tag, scale in zip(("ixx", "iyy", "izz"), mass.inertia_scale)]
    empty = full["empty_weight_lbf"]
    if mass.mass_scale != 1.0:  # the total weight x mass_scale, the fuel as shipped
        empty = airframe["weight_lbf"] * mass.mass_scale - 2 * full["fuel_per_tank_lbf"]
    cg = el("location", text=" 0.0 0.0 0.0 ", name="CG", unit="IN") if mass.nominal else _location(mass.cg_in)
    cg.set("name", "CG")
    return el("mass_balance", *(el(tag, text=num(value), unit="SLUG*FT2") for tag, value in inertias),
              el("ixz", text=num(airframe["ixz_slug_ft2"]), unit="SLUG*FT2"),
              el("emptywt", text=num(empty), unit="LBS"), cg)


def full_xml(fc1: FlightCondition, airframe: Mapping, mass: MassOffsets = NOMINAL_MASS) -> str:
    """The jsbsim-full aircraft file text (with other mass properties: a variant for plant.mass_scale and the like)."""
    full = airframe["full"]
    k = nondimensional_coefficients(fc1, airframe)
    root = el("fdm_config", name=FULL_AIRCRAFT, version="2.0", release="BETA")
    root.append(ET.Comment(
        " GENERATED by jsb_npc.aircraft.full_xml from aircraft_models/fc1.toml and airframe.toml; do not edit. "
        "Full-nonlinear, variable-speed aircraft: nondimensional coefficients from the FC1 derivatives "
        "(RECONSTRUCTION, see fc1.toml); drag, engines, fuel and actuators assumed (airframe.toml). "))
    root.append(el("fileheader", el("author", text="jsb-npc generator"),
                   el("description", text="The NPC paper's roll-coupled airplane with speed left free: J79 engines, "
                      "drag polar, actuators; standard atmosphere; WGS84 rotating Earth.")))
    root.append(el("metrics",
                   el("wingarea", text=num(airframe["wing_area_ft2"]), unit="FT2"),
                   el("wingspan", text=num(airframe["wingspan_ft"]), unit="FT"),
                   el("chord", text=num(airframe["chord_ft"]), unit="FT"),
                   *(el("location", text=" 0.0 0.0 0.0 ", name=n, unit="IN") for n in ("AERORP", "EYEPOINT", "VRP"))))
    root.append(_mass_balance(airframe, mass))
    root.append(el("ground_reactions"))
    root.append(_propulsion(full, mass.cg_in))
    root.append(_flight_control(airframe["actuators"]))
    root.append(_aero(fc1, k, full, airframe))
    return to_text(root)

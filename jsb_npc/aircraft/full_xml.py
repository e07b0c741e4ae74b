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
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import Mapping

from .atmosphere import G0_FPS2
from .flight_condition import FlightCondition
from .model import CONTROL_NAMES
from .xml_builder import axis, el, function, num, op, prop, sum_of_terms, term, to_text, val

__all__ = ["FULL_AIRCRAFT", "nondimensional_coefficients", "full_xml", "COMMAND_PROPERTIES",
           "POSITION_PROPERTIES", "STALL_PROPERTY", "actuator_properties", "lag_properties", "THROTTLE_PROPERTIES"]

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


def actuator_properties(control: str) -> tuple[str, str, str]:
    """(min rad, max rad, rate rad/s) property names of one actuator."""
    return (f"npc/{control}-min-rad", f"npc/{control}-max-rad", f"npc/{control}-rate-rad_sec")


def lag_properties(control: str) -> tuple[str, str, str]:
    """(on 0/1, c1 = 1/tau in 1/s, zero in rad) property names of one actuator's first-order lag."""
    return (f"npc/{control}-lag-on", f"npc/{control}-lag-c1-1_sec", f"npc/{control}-lag-zero-rad")


def nondimensional_coefficients(fc1: FlightCondition, airframe: Mapping) -> dict[str, float]:
    """Coefficients per rad (rates per unit p b/2V, q c/2V, r b/2V, alpha' c/2V) from the FC1 derivatives."""
    d = fc1.derivatives
    q, V = fc1.qbar_psf, fc1.V_fps
    S, b, c = airframe["wing_area_ft2"], airframe["wingspan_ft"], airframe["chord_ft"]
    ix, iy, iz = airframe["ixx_slug_ft2"], airframe["iyy_slug_ft2"], airframe["izz_slug_ft2"]
    m = airframe["weight_lbf"] / G0_FPS2
    roll, pitch, yaw = ix / (q * S * b), iy / (q * S * c), iz / (q * S * b)
    lat, lon = 2.0 * V / b, 2.0 * V / c  # per unit of b/2V and c/2V
    m_alpha = d["mbar_alpha"] - d["m_alphadot"] * d["z_alpha"]
    m_q = d["mbar_q"] - d["m_alphadot"]
    m_de = d["mbar_de"] - d["m_alphadot"] * d["z_de"]
    force = m * V / (q * S)
    return {
        "Cl_beta": d["l_beta"] * roll, "Cl_beta_alpha": d["l_beta_alpha"] * roll, "Cl_p": d["l_p"] * roll * lat,
        "Cl_q": d["l_q"] * roll * lon, "Cl_r": d["l_r"] * roll * lat, "Cl_r_alpha": d["l_r_alpha"] * roll * lat,
        "Cl_da": d["l_da"] * roll, "Cl_alpha_da": d["l_alpha_da"] * roll, "Cl_dr": d["l_dr"] * roll,
        "Cm_alpha": m_alpha * pitch, "Cm_q": m_q * pitch * lon, "Cm_alphadot": d["m_alphadot"] * pitch * lon,
        "Cm_de": m_de * pitch,
        "Cn_beta": d["n_beta"] * yaw, "Cn_p": d["n_p"] * yaw * lat, "Cn_p_alpha": d["n_p_alpha"] * yaw * lat,
        "Cn_q": d["n_q"] * yaw * lon, "Cn_r": d["n_r"] * yaw * lat, "Cn_da": d["n_da"] * yaw,
        "Cn_alpha_da": d["n_alpha_da"] * yaw, "Cn_dr": d["n_dr"] * yaw,
        "CL_0": airframe["weight_lbf"] / (q * S), "CL_alpha": -d["z_alpha"] * force, "CL_de": -d["z_de"] * force,
        "CY_beta": d["y_beta"] * force, "CY_da": d["y_da"] * force, "CY_dr": d["y_dr"] * force,
    }


def _stall_table(k: Mapping[str, float], full: Mapping, alpha0: float) -> ET.Element:
    """CL(alpha) table: linear to +-stall_linear_to_deg, then the given |CL| shape, mirrored."""
    linear_to = full["stall_linear_to_deg"]
    cl_lin = lambda a_deg: k["CL_0"] + k["CL_alpha"] * (math.radians(a_deg) - alpha0)  # noqa: E731
    points = [(-a, -cl) for a, cl in zip(reversed(full["stall_alpha_deg"]), reversed(full["stall_cl"]))]
    points += [(-linear_to, cl_lin(-linear_to)), (0.0, cl_lin(0.0)), (linear_to, cl_lin(linear_to))]
    points += list(zip(full["stall_alpha_deg"], full["stall_cl"]))
    rows = "\n" + "\n".join(f"          {math.radians(a)!r} {cl!r}" for a, cl in points) + "\n        "
    return el("table", el("independentVar", text=ALPHA, lookup="row"), el("tableData", text=rows))


def _aero(fc1: FlightCondition, k: Mapping[str, float], full: Mapping) -> ET.Element:
    aero = el("aerodynamics")
    aero.append(el("property", text=STALL_PROPERTY, value="0"))
    aero.extend([
        function(DA, "alpha - alpha0 of FC1 (rad)", op("difference", prop(ALPHA), val(fc1.alpha0_rad))),
        function(PHAT, "p b/2V", op("product", prop(P), prop("aero/bi2vel"))),
        function(QHAT, "q cbar/2V", op("product", prop(Q), prop("aero/ci2vel"))),
        function(RHAT, "r b/2V", op("product", prop(R), prop("aero/bi2vel"))),
        function(ADOTHAT, "alpha' cbar/2V", op("product", prop("aero/alphadot-rad_sec"), prop("aero/ci2vel"))),
        function("npc/CL-linear", "CL_0 + CL_alpha (alpha - alpha0) + CL_de dE",
                 sum_of_terms([(k["CL_0"], ()), (k["CL_alpha"], (DA,)), (k["CL_de"], (ELE,))])),
        function("npc/CL-stall", "saturating lift curve past stall (table) + CL_de dE",
                 op("sum", _stall_table(k, full, fc1.alpha0_rad), term(k["CL_de"], ELE))),
        function("npc/CL", "the linear lift curve, or with npc/stall-model = 1 the saturating one",
                 op("sum", op("product", op("difference", val(1.0), prop(STALL_PROPERTY)), prop("npc/CL-linear")),
                    op("product", prop(STALL_PROPERTY), prop("npc/CL-stall")))),
    ])
    qS = "aero/qbar-area"
    aero.append(axis("DRAG", function("aero/force/drag-lbf", f"qbar S (CD0 + k CL^2), CD0 = {full['cd0']:g}, k = {full['k_induced']:g}",
                                      op("product", prop(qS), op("sum", val(full["cd0"]),
                                         op("product", val(full["k_induced"]), prop("npc/CL"), prop("npc/CL")))))))
    aero.append(axis("SIDE", function("aero/force/side-lbf", "qbar S (CY_beta beta + CY_da dA + CY_dr dR)",
                                      op("product", prop(qS), sum_of_terms([(k["CY_beta"], (BETA,)), (k["CY_da"], (AIL,)),
                                                                            (k["CY_dr"], (RUD,))])))))
    aero.append(axis("LIFT", function("aero/force/lift-lbf", "qbar S CL", op("product", prop(qS), prop("npc/CL")))))
    roll = [(k["Cl_beta"], (BETA,)), (k["Cl_beta_alpha"], (BETA, DA)), (k["Cl_p"], (PHAT,)), (k["Cl_q"], (QHAT,)),
            (k["Cl_r"], (RHAT,)), (k["Cl_r_alpha"], (RHAT, DA)), (k["Cl_da"], (AIL,)), (k["Cl_alpha_da"], (DA, AIL)),
            (k["Cl_dr"], (RUD,))]
    pitch = [(k["Cm_alpha"], (DA,)), (k["Cm_q"], (QHAT,)), (k["Cm_alphadot"], (ADOTHAT,)), (k["Cm_de"], (ELE,))]
    yaw = [(k["Cn_beta"], (BETA,)), (k["Cn_p"], (PHAT,)), (k["Cn_p_alpha"], (PHAT, DA)), (k["Cn_q"], (QHAT,)),
           (k["Cn_r"], (RHAT,)), (k["Cn_da"], (AIL,)), (k["Cn_alpha_da"], (DA, AIL)), (k["Cn_dr"], (RUD,))]
    aero.append(axis("ROLL", function("aero/moment/roll-lbfft", "qbar S b Cl", op("product", prop(qS), prop("metrics/bw-ft"), sum_of_terms(roll)))))
    aero.append(axis("PITCH", function("aero/moment/pitch-lbfft", "qbar S cbar Cm", op("product", prop(qS), prop("metrics/cbarw-ft"), sum_of_terms(pitch)))))
    aero.append(axis("YAW", function("aero/moment/yaw-lbfft", "qbar S b Cn", op("product", prop(qS), prop("metrics/bw-ft"), sum_of_terms(yaw)))))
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


def _propulsion(full: Mapping) -> ET.Element:
    propulsion = el("propulsion")
    for i, side in enumerate((-1.0, 1.0)):
        y = num(side * full["engine_lateral_offset_in"])
        location = lambda: el("location", el("x", text="0.0"), el("y", text=y), el("z", text="0.0"), unit="IN")  # noqa: E731
        orient = lambda: el("orient", el("pitch", text="0.0"), el("roll", text="0.0"), el("yaw", text="0.0"), unit="DEG")  # noqa: E731
        propulsion.append(el("engine", el("feed", text=str(i)),
                             el("thruster", location(), orient(), file="direct"), file="J79-GE-11A"))
    for i in range(2):
        propulsion.append(el("tank", el("location", el("x", text="0.0"), el("y", text="0.0"), el("z", text="0.0"), unit="IN"),
                             el("capacity", text=num(1.5 * full["fuel_per_tank_lbf"]), unit="LBS"),
                             el("contents", text=num(full["fuel_per_tank_lbf"]), unit="LBS"), type="FUEL", number=str(i)))
    return propulsion


def full_xml(fc1: FlightCondition, airframe: Mapping) -> str:
    """The jsbsim-full aircraft file text."""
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
    root.append(el("mass_balance",
                   *(el(tag, text=num(airframe[key]), unit="SLUG*FT2") for tag, key in
                     (("ixx", "ixx_slug_ft2"), ("iyy", "iyy_slug_ft2"), ("izz", "izz_slug_ft2"), ("ixz", "ixz_slug_ft2"))),
                   el("emptywt", text=num(full["empty_weight_lbf"]), unit="LBS"),
                   el("location", text=" 0.0 0.0 0.0 ", name="CG", unit="IN")))
    root.append(el("ground_reactions"))
    root.append(_propulsion(full))
    root.append(_flight_control(airframe["actuators"]))
    root.append(_aero(fc1, k, full))
    return to_text(root)

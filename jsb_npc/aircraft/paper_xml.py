"""Generate the paper-matching JSBSim aircraft (model `jsbsim`) from the flight-condition data.

One aircraft per flight condition, `aircraft_models/npc_<fc>/npc_<fc>.xml`:

- moments = inertia x the paper's p', q', r' terms (JSBSim adds the gyroscopic coupling; the small
  residual between the paper's i1, i2, i3 and the airframe's inertia ratios is added back, so the
  moment equations are the paper's exactly);
- lift = m g cos(alpha0 - theta0) - m V0 (z_alpha da + z_de dE): the paper's trim state is an exact
  equilibrium; side force = m V0 (y_beta beta + y_da dA + y_dr dR);
- drag = the weight component along the flight path + m K (V - V0): constant airspeed, as the paper
  assumes;
- `npc/paper-kinematics` = 1 adds lift and side-force terms that replace JSBSim's exact 6-DOF alpha'
  and beta' kinematics by the paper's small-angle ones (a verification switch: JSBSim then
  integrates Eq. 26 itself);
- a non-rotating spherical planet without J2, of radius 1e9 ft, with GM set for g0 at the flight
  condition's altitude: gravity is constant to 1e-6 and the Earth is flat to 1e-5 rad over a run;
- principal axes, CG at the aerodynamic reference point, controls in rad on npc/ properties;
- every aerodynamic derivative multiplied by its property `npc/scale/<name>` (default 1.0, which is exact: the
  nominal aircraft's arithmetic is unchanged), so a run can scale the truth plant's derivatives without a new file.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from typing import Mapping

from .flight_condition import QBAR_OVER_V_SCALED, QBAR_SCALED, FlightCondition
from .xml_builder import axis, el, function, num, op, prop, sum_of_terms, term, to_text, val

__all__ = [
    "paper_matching_xml", "aircraft_name", "CONTROL_PROPERTIES", "KINEMATICS_PROPERTY", "PLANET_RADIUS_FT",
    "SPEED_DRAG_GAIN_PER_S", "scale_property", "SCALE_PROPERTIES",
]

#: our control inputs, in rad (declared in the XML)
CONTROL_PROPERTIES = ("npc/aileron-rad", "npc/rudder-rad", "npc/elevator-rad")
#: 0: JSBSim's exact 6-DOF kinematics; 1: the paper's small-angle alpha', beta'
KINEMATICS_PROPERTY = "npc/paper-kinematics"
PLANET_RADIUS_FT = 1.0e9
SPEED_DRAG_GAIN_PER_S = 10.0  # K of the drag term m K (V - V0) that holds the speed at V0

P, Q, R = "velocities/p-aero-rad_sec", "velocities/q-aero-rad_sec", "velocities/r-aero-rad_sec"
ALPHA, BETA = "aero/alpha-rad", "aero/beta-rad"
PHI, THETA = "attitude/phi-rad", "attitude/theta-rad"
VT, MASS, G = "velocities/vt-fps", "inertia/mass-slugs", "accelerations/gravity-ft_sec2"
DA = "npc/delta-alpha-rad"


def scale_property(name: str) -> str:
    """The property multiplying derivative `name` in the paper-matching aircraft (default 1.0)."""
    return f"npc/scale/{name}"


#: the scaled derivatives' properties (the aerodynamic derivatives; the inertia ratios are the airframe's)
SCALE_PROPERTIES = tuple(scale_property(n) for n in (QBAR_SCALED + QBAR_OVER_V_SCALED))
_S = scale_property
AIL, RUD, ELE = CONTROL_PROPERTIES


def aircraft_name(fc: FlightCondition) -> str:
    """JSBSim model name (and folder) of the paper-matching aircraft at `fc`: npc_fc1, npc_fc2."""
    return "npc_" + re.sub(r"[^a-z0-9_]", "_", fc.name.lower())


# -- the aircraft ------------------------------------------------------------------------------
def _pre_functions(fc: FlightCondition) -> list[ET.Element]:
    s = lambda p: op("sin", prop(p))  # noqa: E731
    c = lambda p: op("cos", prop(p))  # noqa: E731
    g = fc.g_fps2
    return [
        function(DA, "Delta alpha = alpha - alpha0 (rad)", op("difference", prop(ALPHA), val(fc.alpha0_rad))),
        function("npc/grav-pitch-term-rad_sec", "(g/V0)(cos theta cos phi - cos theta0), 1/s",
                  op("product", val(fc.g_over_V), op("difference", op("product", c(THETA), c(PHI)),
                                                       val(math.cos(fc.theta0_rad))))),
        function("npc/g1-ft_sec2", "gravity along the wind x axis (flight path), ft/s^2",
                  op("product", prop(G), op("sum",
                      op("product", val(-1.0), s(THETA), c(ALPHA), c(BETA)),
                      op("product", c(THETA), s(PHI), s(BETA)),
                      op("product", c(THETA), c(PHI), s(ALPHA), c(BETA))))),
        function("npc/g2-ft_sec2", "gravity along the wind y axis, ft/s^2",
                  op("product", prop(G), op("sum",
                      op("product", s(THETA), c(ALPHA), s(BETA)),
                      op("product", c(THETA), s(PHI), c(BETA)),
                      op("product", val(-1.0), c(THETA), c(PHI), s(ALPHA), s(BETA))))),
        function("npc/g3-ft_sec2", "gravity along the stability z axis, ft/s^2",
                  op("product", prop(G), op("sum",
                      op("product", s(THETA), s(ALPHA)),
                      op("product", c(THETA), c(PHI), c(ALPHA))))),
        function("npc/trim-lift-accel-ft_sec2", "g cos(alpha0 - theta0), ft/s^2",
                  val(g * math.cos(fc.alpha0_rad - fc.theta0_rad))),
    ]


def _moment_axes(fc: FlightCondition, airframe: Mapping[str, float]) -> list[ET.Element]:
    d = fc.derivatives
    ix, iy, iz = airframe["ixx_slug_ft2"], airframe["iyy_slug_ft2"], airframe["izz_slug_ft2"]
    roll = [(d["l_beta"], (_S("l_beta"), BETA)), (d["l_q"], (_S("l_q"), Q)), (d["l_r"], (_S("l_r"), R)),
            (d["l_beta_alpha"], (_S("l_beta_alpha"), BETA, DA)), (d["l_r_alpha"], (_S("l_r_alpha"), R, DA)),
            (d["l_p"], (_S("l_p"), P)), (d["l_da"], (_S("l_da"), AIL)), (d["l_alpha_da"], (_S("l_alpha_da"), DA, AIL)),
            (d["l_dr"], (_S("l_dr"), RUD)), ((iz - iy) / ix - d["i1"], (Q, R))]
    pitch = [(d["mbar_alpha"], (_S("mbar_alpha"), DA)), (d["mbar_q"], (_S("mbar_q"), Q)),
             (-d["m_alphadot"], (_S("m_alphadot"), P, BETA)),
             (d["m_alphadot"], (_S("m_alphadot"), "npc/grav-pitch-term-rad_sec")), (d["mbar_de"], (_S("mbar_de"), ELE)),
             (d["i2"] - (iz - ix) / iy, (P, R))]
    yaw = [(d["n_beta"], (_S("n_beta"), BETA)), (d["n_r"], (_S("n_r"), R)), (d["n_p"], (_S("n_p"), P)),
           (d["n_p_alpha"], (_S("n_p_alpha"), P, DA)), (d["n_q"], (_S("n_q"), Q)), (d["n_da"], (_S("n_da"), AIL)),
           (d["n_alpha_da"], (_S("n_alpha_da"), DA, AIL)), (d["n_dr"], (_S("n_dr"), RUD)),
           ((iy - ix) / iz - d["i3"], (P, Q))]
    return [
        axis("ROLL", function("aero/moment/roll-lbfft",
              "Ix [l_beta beta + l_q q + l_r r + (l_beta_alpha beta + l_r_alpha r) da + l_p p + (l_da + l_alpha_da da) dA "
              "+ l_dr dR] + (Iz - Iy - i1 Ix) q r (JSBSim adds -(Iz - Iy) q r itself)",
              op("product", val(ix), sum_of_terms(roll)))),
        axis("PITCH", function("aero/moment/pitch-lbfft",
              "Iy [mbar_alpha da + mbar_q q - m_alphadot p beta + m_alphadot (g/V)(cos theta cos phi - cos theta0) "
              "+ mbar_de dE] + (i2 Iy - (Iz - Ix)) p r",
              op("product", val(iy), sum_of_terms(pitch)))),
        axis("YAW", function("aero/moment/yaw-lbfft",
              "Iz [n_beta beta + n_r r + n_p p + n_p_alpha p da + n_q q + (n_da + n_alpha_da da) dA + n_dr dR] "
              "+ (Iy - Ix - i3 Iz) p q",
              op("product", val(iz), sum_of_terms(yaw)))),
    ]


def _force_axes(fc: FlightCondition) -> list[ET.Element]:
    d = fc.derivatives
    V0 = fc.V_fps
    s = lambda p: op("sin", prop(p))  # noqa: E731
    c = lambda p: op("cos", prop(p))  # noqa: E731
    paper = prop(KINEMATICS_PROPERTY)
    lift = function("aero/force/lift-lbf", "m [g cos(alpha0 - theta0) - V0 (z_alpha da + z_de dE)]",
                     op("product", prop(MASS), op("sum", prop("npc/trim-lift-accel-ft_sec2"),
                         term(-V0 * d["z_alpha"], _S("z_alpha"), DA), term(-V0 * d["z_de"], _S("z_de"), ELE))))
    # L_corr = m [g3 - g cos(a0 - t0) - g cos(beta)(cos t cos p - cos t0) + (V0 - V cos beta)(z_a da + z_de dE)
    #             + V cos(beta) p beta - V sin(beta)(p cos a + r sin a)]
    lift_corr = function(
        "aero/force/lift-paper-kinematics-lbf",
        "with npc/paper-kinematics = 1: the lift that makes JSBSim's exact alpha' equal the paper's "
        "q - p beta + z_alpha da + z_de dE + (g/V)(cos theta cos phi - cos theta0)",
        op("product", paper, prop(MASS), op("sum",
            prop("npc/g3-ft_sec2"),
            op("product", val(-1.0), prop("npc/trim-lift-accel-ft_sec2")),
            op("product", val(-1.0), prop(VT), c(BETA), prop("npc/grav-pitch-term-rad_sec")),
            op("product", op("difference", val(V0), op("product", prop(VT), c(BETA))),
                op("sum", term(d["z_alpha"], _S("z_alpha"), DA), term(d["z_de"], _S("z_de"), ELE))),
            op("product", prop(VT), c(BETA), prop(P), prop(BETA)),
            op("product", val(-1.0), prop(VT), s(BETA),
                op("sum", op("product", prop(P), c(ALPHA)), op("product", prop(R), s(ALPHA)))))))
    side_terms = [(d["y_beta"], (_S("y_beta"), BETA)), (d["y_da"], (_S("y_da"), AIL)), (d["y_dr"], (_S("y_dr"), RUD))]
    side = function("aero/force/side-lbf", "m V0 (y_beta beta + y_da dA + y_dr dR)",
                     op("product", prop(MASS), val(V0), sum_of_terms(side_terms)))
    # Y_corr = m [(V - V0)(y_beta beta + y_da dA + y_dr dR) + V (p (sin a0 + da - sin a) - r (cos a0 - cos a))
    #             + g cos(theta) sin(phi) - g2]
    side_corr = function(
        "aero/force/side-paper-kinematics-lbf",
        "with npc/paper-kinematics = 1: the side force that makes JSBSim's exact beta' equal the paper's "
        "y_beta beta + y_da dA + y_dr dR + p (sin alpha0 + da) - r cos alpha0 + (g/V) cos theta sin phi",
        op("product", paper, prop(MASS), op("sum",
            op("product", op("difference", prop(VT), val(V0)), sum_of_terms(side_terms)),
            op("product", prop(VT), op("sum",
                op("product", prop(P), op("difference", op("sum", val(math.sin(fc.alpha0_rad)), prop(DA)), s(ALPHA))),
                op("product", val(-1.0), prop(R), op("difference", val(math.cos(fc.alpha0_rad)), c(ALPHA))))),
            op("product", prop(G), c(THETA), s(PHI)),
            op("product", val(-1.0), prop("npc/g2-ft_sec2")))))
    drag = function("aero/force/drag-lbf",
                     f"m [g1 + K (V - V0)], K = {SPEED_DRAG_GAIN_PER_S:g}/s: cancels gravity along the path, holds V = V0",
                     op("product", prop(MASS), op("sum", prop("npc/g1-ft_sec2"),
                         op("product", val(SPEED_DRAG_GAIN_PER_S), op("difference", prop(VT), val(V0))))))
    return [axis("DRAG", drag), axis("SIDE", side, side_corr), axis("LIFT", lift, lift_corr)]


def paper_matching_xml(fc: FlightCondition, airframe: Mapping[str, float]) -> str:
    """The JSBSim aircraft file text for flight condition `fc`."""
    name = aircraft_name(fc)
    gm = fc.g_fps2 * (PLANET_RADIUS_FT + fc.altitude_ft) ** 2
    root = el("fdm_config", name=name, version="2.0", release="BETA")
    root.append(ET.Comment(
        f" GENERATED by jsb_npc.aircraft.paper_xml from aircraft_models/{fc.name.lower()}.toml and airframe.toml; do not edit. "
        f"Paper-matching aircraft at {fc.name} (Mach {fc.mach:g}, {fc.altitude_ft:g} ft, V0 = {fc.V_fps:.3f} ft/s). "
        f"Derivatives: {fc.provenance.get('status', fc.provenance.get('derived_from', ''))} "))
    root.append(el("fileheader", el("author", text="jsb-npc generator"),
                    el("description", text="The 7-state roll-coupled model of the NPC paper, Eq. (26), as a JSBSim "
                        "aircraft: dimensional derivatives as aerodynamic functions, constant speed.")))
    root.append(el("planet",
                    el("semimajor_axis", text=num(PLANET_RADIUS_FT), unit="FT"),
                    el("semiminor_axis", text=num(PLANET_RADIUS_FT), unit="FT"),
                    el("rotation_rate", text="0.0", unit="RAD/SEC"),
                    el("GM", text=num(gm), unit="FT3/SEC2"),
                    el("J2", text="0.0"), name="flat-constant-g"))
    root.append(el("metrics",
                    el("wingarea", text=num(airframe["wing_area_ft2"]), unit="FT2"),
                    el("wingspan", text=num(airframe["wingspan_ft"]), unit="FT"),
                    el("chord", text=num(airframe["chord_ft"]), unit="FT"),
                    el("location", text=" 0.0 0.0 0.0 ", name="AERORP", unit="IN"),
                    el("location", text=" 0.0 0.0 0.0 ", name="EYEPOINT", unit="IN"),
                    el("location", text=" 0.0 0.0 0.0 ", name="VRP", unit="IN")))
    root.append(el("mass_balance",
                    el("ixx", text=num(airframe["ixx_slug_ft2"]), unit="SLUG*FT2"),
                    el("iyy", text=num(airframe["iyy_slug_ft2"]), unit="SLUG*FT2"),
                    el("izz", text=num(airframe["izz_slug_ft2"]), unit="SLUG*FT2"),
                    el("ixz", text=num(airframe["ixz_slug_ft2"]), unit="SLUG*FT2"),
                    el("emptywt", text=num(airframe["weight_lbf"]), unit="LBS"),
                    el("location", text=" 0.0 0.0 0.0 ", name="CG", unit="IN")))
    root.append(el("ground_reactions"))
    aero = el("aerodynamics")
    aero.append(ET.Comment(" inputs: controls in rad, and the kinematics switch "))
    for name in CONTROL_PROPERTIES + (KINEMATICS_PROPERTY,):
        aero.append(el("property", text=name, value="0"))
    aero.append(ET.Comment(" multipliers of the derivatives (1 = nominal) "))
    for name in SCALE_PROPERTIES:
        aero.append(el("property", text=name, value="1"))
    aero.extend(_pre_functions(fc))
    aero.extend(_force_axes(fc))
    aero.extend(_moment_axes(fc, airframe))
    root.append(aero)
    return to_text(root)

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
- principal axes, CG at the aerodynamic reference point, controls in rad on npc/ properties.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping

from .flight_condition import AIRCRAFT_MODELS_DIR, FlightCondition, load_flight_condition
from .toml_io import read_toml

__all__ = [
    "paper_matching_xml", "aircraft_name", "write_paper_matching", "CONTROL_PROPERTIES", "KINEMATICS_PROPERTY",
    "PLANET_RADIUS_FT", "SPEED_HOLD_GAIN", "load_airframe",
]

#: our control inputs, in rad (declared in the XML)
CONTROL_PROPERTIES = ("npc/aileron-rad", "npc/rudder-rad", "npc/elevator-rad")
#: 0: JSBSim's exact 6-DOF kinematics; 1: the paper's small-angle alpha', beta'
KINEMATICS_PROPERTY = "npc/paper-kinematics"
PLANET_RADIUS_FT = 1.0e9
SPEED_HOLD_GAIN = 10.0  # 1/s, drag term m K (V - V0)

P, Q, R = "velocities/p-aero-rad_sec", "velocities/q-aero-rad_sec", "velocities/r-aero-rad_sec"
ALPHA, BETA = "aero/alpha-rad", "aero/beta-rad"
PHI, THETA = "attitude/phi-rad", "attitude/theta-rad"
VT, MASS, G = "velocities/vt-fps", "inertia/mass-slugs", "accelerations/gravity-ft_sec2"
DA = "npc/delta-alpha-rad"
AIL, RUD, ELE = CONTROL_PROPERTIES


def load_airframe(directory: Path = AIRCRAFT_MODELS_DIR) -> dict[str, float]:
    """The assumed physical airframe (weight, areas, inertias) from airframe.toml."""
    return {k: float(v) for k, v in read_toml(directory / "airframe.toml").items()}


def aircraft_name(fc: FlightCondition, model: str = "jsbsim") -> str:
    """JSBSim model name: npc_fc1, npc_fc2 (paper-matching)."""
    return f"npc_{fc.name.lower()}"


# -- tiny XML builders -------------------------------------------------------------------------
def _num(value: float) -> str:
    return repr(float(value))


def _el(tag: str, *children, text: str | None = None, **attrs) -> ET.Element:
    element = ET.Element(tag, {k.rstrip("_"): v for k, v in attrs.items()})
    if text is not None:
        element.text = text
    element.extend(children)
    return element


def _prop(name: str) -> ET.Element:
    return _el("property", text=name)


def _val(value: float) -> ET.Element:
    return _el("value", text=_num(value))


def _term(coefficient: float, *props: str) -> ET.Element:
    """coefficient * prop1 * prop2 ..."""
    return _el("product", _val(coefficient), *(_prop(p) for p in props))


def _op(tag: str, *children: ET.Element) -> ET.Element:
    return _el(tag, *children)


def _function(name: str, description: str, body: ET.Element) -> ET.Element:
    return _el("function", _el("description", text=description), body, name=name)


def _axis(name: str, *functions: ET.Element) -> ET.Element:
    return _el("axis", *functions, name=name)


def _sum_of_terms(terms: list[tuple[float, tuple[str, ...]]]) -> ET.Element:
    return _op("sum", *(_term(c, *props) for c, props in terms if c != 0.0))


# -- the aircraft ------------------------------------------------------------------------------
def _pre_functions(fc: FlightCondition) -> list[ET.Element]:
    s = lambda p: _op("sin", _prop(p))  # noqa: E731
    c = lambda p: _op("cos", _prop(p))  # noqa: E731
    g = fc.g_fps2
    return [
        _function(DA, "Delta alpha = alpha - alpha0 (rad)", _op("difference", _prop(ALPHA), _val(fc.alpha0_rad))),
        _function("npc/grav-pitch-term-rad_sec", "(g/V0)(cos theta cos phi - cos theta0), 1/s",
                  _op("product", _val(fc.g_over_V), _op("difference", _op("product", c(THETA), c(PHI)),
                                                       _val(math.cos(fc.theta0_rad))))),
        _function("npc/g1-ft_sec2", "gravity along the wind x axis (flight path), ft/s^2",
                  _op("product", _prop(G), _op("sum",
                      _op("product", _val(-1.0), s(THETA), c(ALPHA), c(BETA)),
                      _op("product", c(THETA), s(PHI), s(BETA)),
                      _op("product", c(THETA), c(PHI), s(ALPHA), c(BETA))))),
        _function("npc/g2-ft_sec2", "gravity along the wind y axis, ft/s^2",
                  _op("product", _prop(G), _op("sum",
                      _op("product", s(THETA), c(ALPHA), s(BETA)),
                      _op("product", c(THETA), s(PHI), c(BETA)),
                      _op("product", _val(-1.0), c(THETA), c(PHI), s(ALPHA), s(BETA))))),
        _function("npc/g3-ft_sec2", "gravity along the stability z axis, ft/s^2",
                  _op("product", _prop(G), _op("sum",
                      _op("product", s(THETA), s(ALPHA)),
                      _op("product", c(THETA), c(PHI), c(ALPHA))))),
        _function("npc/trim-lift-accel-ft_sec2", "g cos(alpha0 - theta0), ft/s^2",
                  _val(g * math.cos(fc.alpha0_rad - fc.theta0_rad))),
    ]


def _moment_axes(fc: FlightCondition, airframe: Mapping[str, float]) -> list[ET.Element]:
    d = fc.derivatives
    ix, iy, iz = airframe["ixx_slug_ft2"], airframe["iyy_slug_ft2"], airframe["izz_slug_ft2"]
    roll = [(d["l_beta"], (BETA,)), (d["l_q"], (Q,)), (d["l_r"], (R,)), (d["l_beta_alpha"], (BETA, DA)),
            (d["l_r_alpha"], (R, DA)), (d["l_p"], (P,)), (d["l_da"], (AIL,)), (d["l_alpha_da"], (DA, AIL)),
            (d["l_dr"], (RUD,)), ((iz - iy) / ix - d["i1"], (Q, R))]
    pitch = [(d["mbar_alpha"], (DA,)), (d["mbar_q"], (Q,)), (-d["m_alphadot"], (P, BETA)),
             (d["m_alphadot"], ("npc/grav-pitch-term-rad_sec",)), (d["mbar_de"], (ELE,)),
             (d["i2"] - (iz - ix) / iy, (P, R))]
    yaw = [(d["n_beta"], (BETA,)), (d["n_r"], (R,)), (d["n_p"], (P,)), (d["n_p_alpha"], (P, DA)),
           (d["n_q"], (Q,)), (d["n_da"], (AIL,)), (d["n_alpha_da"], (DA, AIL)), (d["n_dr"], (RUD,)),
           ((iy - ix) / iz - d["i3"], (P, Q))]
    return [
        _axis("ROLL", _function("aero/moment/roll-lbfft",
              "Ix [l_beta beta + l_q q + l_r r + (l_beta_alpha beta + l_r_alpha r) da + l_p p + (l_da + l_alpha_da da) dA "
              "+ l_dr dR] + (Iz - Iy - i1 Ix) q r (JSBSim adds -(Iz - Iy) q r itself)",
              _op("product", _val(ix), _sum_of_terms(roll)))),
        _axis("PITCH", _function("aero/moment/pitch-lbfft",
              "Iy [mbar_alpha da + mbar_q q - m_alphadot p beta + m_alphadot (g/V)(cos theta cos phi - cos theta0) "
              "+ mbar_de dE] + (i2 Iy - (Iz - Ix)) p r",
              _op("product", _val(iy), _sum_of_terms(pitch)))),
        _axis("YAW", _function("aero/moment/yaw-lbfft",
              "Iz [n_beta beta + n_r r + n_p p + n_p_alpha p da + n_q q + (n_da + n_alpha_da da) dA + n_dr dR] "
              "+ (Iy - Ix - i3 Iz) p q",
              _op("product", _val(iz), _sum_of_terms(yaw)))),
    ]


def _force_axes(fc: FlightCondition) -> list[ET.Element]:
    d = fc.derivatives
    V0 = fc.V_fps
    s = lambda p: _op("sin", _prop(p))  # noqa: E731
    c = lambda p: _op("cos", _prop(p))  # noqa: E731
    paper = _prop(KINEMATICS_PROPERTY)
    lift = _function("aero/force/lift-lbf", "m [g cos(alpha0 - theta0) - V0 (z_alpha da + z_de dE)]",
                     _op("product", _prop(MASS), _op("sum", _prop("npc/trim-lift-accel-ft_sec2"),
                         _term(-V0 * d["z_alpha"], DA), _term(-V0 * d["z_de"], ELE))))
    # L_corr = m [g3 - g cos(a0 - t0) - g cos(beta)(cos t cos p - cos t0) + (V0 - V cos beta)(z_a da + z_de dE)
    #             + V cos(beta) p beta - V sin(beta)(p cos a + r sin a)]
    lift_corr = _function(
        "aero/force/lift-paper-kinematics-lbf",
        "with npc/paper-kinematics = 1: the lift that makes JSBSim's exact alpha' equal the paper's "
        "q - p beta + z_alpha da + z_de dE + (g/V)(cos theta cos phi - cos theta0)",
        _op("product", paper, _prop(MASS), _op("sum",
            _prop("npc/g3-ft_sec2"),
            _op("product", _val(-1.0), _prop("npc/trim-lift-accel-ft_sec2")),
            _op("product", _val(-1.0), _prop(VT), c(BETA), _prop("npc/grav-pitch-term-rad_sec")),
            _op("product", _op("difference", _val(V0), _op("product", _prop(VT), c(BETA))),
                _op("sum", _term(d["z_alpha"], DA), _term(d["z_de"], ELE))),
            _op("product", _prop(VT), c(BETA), _prop(P), _prop(BETA)),
            _op("product", _val(-1.0), _prop(VT), s(BETA),
                _op("sum", _op("product", _prop(P), c(ALPHA)), _op("product", _prop(R), s(ALPHA)))))))
    side_terms = [(d["y_beta"], (BETA,)), (d["y_da"], (AIL,)), (d["y_dr"], (RUD,))]
    side = _function("aero/force/side-lbf", "m V0 (y_beta beta + y_da dA + y_dr dR)",
                     _op("product", _prop(MASS), _val(V0), _sum_of_terms(side_terms)))
    # Y_corr = m [(V - V0)(y_beta beta + y_da dA + y_dr dR) + V (p (sin a0 + da - sin a) - r (cos a0 - cos a))
    #             + g cos(theta) sin(phi) - g2]
    side_corr = _function(
        "aero/force/side-paper-kinematics-lbf",
        "with npc/paper-kinematics = 1: the side force that makes JSBSim's exact beta' equal the paper's "
        "y_beta beta + y_da dA + y_dr dR + p (sin alpha0 + da) - r cos alpha0 + (g/V) cos theta sin phi",
        _op("product", paper, _prop(MASS), _op("sum",
            _op("product", _op("difference", _prop(VT), _val(V0)), _sum_of_terms(side_terms)),
            _op("product", _prop(VT), _op("sum",
                _op("product", _prop(P), _op("difference", _op("sum", _val(math.sin(fc.alpha0_rad)), _prop(DA)), s(ALPHA))),
                _op("product", _val(-1.0), _prop(R), _op("difference", _val(math.cos(fc.alpha0_rad)), c(ALPHA))))),
            _op("product", _prop(G), c(THETA), s(PHI)),
            _op("product", _val(-1.0), _prop("npc/g2-ft_sec2")))))
    drag = _function("aero/force/drag-lbf",
                     f"m [g1 + K (V - V0)], K = {SPEED_HOLD_GAIN:g}/s: cancels gravity along the path, holds V = V0",
                     _op("product", _prop(MASS), _op("sum", _prop("npc/g1-ft_sec2"),
                         _op("product", _val(SPEED_HOLD_GAIN), _op("difference", _prop(VT), _val(V0))))))
    return [_axis("DRAG", drag), _axis("SIDE", side, side_corr), _axis("LIFT", lift, lift_corr)]


def paper_matching_xml(fc: FlightCondition, airframe: Mapping[str, float]) -> str:
    """The JSBSim aircraft file text for flight condition `fc`."""
    name = aircraft_name(fc)
    gm = fc.g_fps2 * (PLANET_RADIUS_FT + fc.altitude_ft) ** 2
    root = _el("fdm_config", name=name, version="2.0", release="BETA")
    root.append(ET.Comment(
        f" GENERATED by jsb_npc.jsbsim_xml from aircraft_models/{fc.name.lower()}.toml and airframe.toml; do not edit. "
        f"Paper-matching aircraft at {fc.name} (Mach {fc.mach:g}, {fc.altitude_ft:g} ft, V0 = {fc.V_fps:.3f} ft/s). "
        f"Derivatives: {fc.provenance.get('status', fc.provenance.get('derived_from', ''))} "))
    root.append(_el("fileheader", _el("author", text="jsb-npc generator"),
                    _el("description", text="The 7-state roll-coupled model of the NPC paper, Eq. (26), as a JSBSim "
                        "aircraft: dimensional derivatives as aerodynamic functions, constant speed.")))
    root.append(_el("planet",
                    _el("semimajor_axis", text=_num(PLANET_RADIUS_FT), unit="FT"),
                    _el("semiminor_axis", text=_num(PLANET_RADIUS_FT), unit="FT"),
                    _el("rotation_rate", text="0.0", unit="RAD/SEC"),
                    _el("GM", text=_num(gm), unit="FT3/SEC2"),
                    _el("J2", text="0.0"), name="flat-constant-g"))
    root.append(_el("metrics",
                    _el("wingarea", text=_num(airframe["wing_area_ft2"]), unit="FT2"),
                    _el("wingspan", text=_num(airframe["wingspan_ft"]), unit="FT"),
                    _el("chord", text=_num(airframe["chord_ft"]), unit="FT"),
                    _el("location", text=" 0.0 0.0 0.0 ", name="AERORP", unit="IN"),
                    _el("location", text=" 0.0 0.0 0.0 ", name="EYEPOINT", unit="IN"),
                    _el("location", text=" 0.0 0.0 0.0 ", name="VRP", unit="IN")))
    root.append(_el("mass_balance",
                    _el("ixx", text=_num(airframe["ixx_slug_ft2"]), unit="SLUG*FT2"),
                    _el("iyy", text=_num(airframe["iyy_slug_ft2"]), unit="SLUG*FT2"),
                    _el("izz", text=_num(airframe["izz_slug_ft2"]), unit="SLUG*FT2"),
                    _el("ixz", text=_num(airframe["ixz_slug_ft2"]), unit="SLUG*FT2"),
                    _el("emptywt", text=_num(airframe["weight_lbf"]), unit="LBS"),
                    _el("location", text=" 0.0 0.0 0.0 ", name="CG", unit="IN")))
    root.append(_el("ground_reactions"))
    aero = _el("aerodynamics")
    aero.append(ET.Comment(" inputs: controls in rad, and the kinematics switch "))
    for prop in CONTROL_PROPERTIES + (KINEMATICS_PROPERTY,):
        aero.append(_el("property", text=prop, value="0"))
    aero.extend(_pre_functions(fc))
    aero.extend(_force_axes(fc))
    aero.extend(_moment_axes(fc, airframe))
    root.append(aero)
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_paper_matching(directory: Path = AIRCRAFT_MODELS_DIR) -> list[Path]:
    """Regenerate every paper-matching aircraft under `directory`; returns the written paths."""
    from .atomic import write_text_atomic

    airframe = load_airframe(directory)
    paths = []
    for fc_name in ("FC1", "FC2"):
        fc = load_flight_condition(fc_name, directory)
        path = directory / aircraft_name(fc) / f"{aircraft_name(fc)}.xml"
        write_text_atomic(path, paper_matching_xml(fc, airframe))
        paths.append(path)
    return paths

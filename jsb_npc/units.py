"""Internal signal names (s, rad, rad/s) to exported names with units (degrees at the user's edge), and back."""

from __future__ import annotations

import math

__all__ = ["export_name", "export_factor", "internal_name", "unit_of", "ANGLE_RATE_STATES", "ANGLE_STATES"]

ANGLE_RATE_STATES = ("p", "q", "r")
ANGLE_STATES = ("alpha", "beta", "phi", "theta")
_ANGLE_CONTROLS = ("aileron", "rudder", "elevator")
#: rate-valued signals beside the states: the certificate's ||s|| and its bound (rad/s inside)
_RATE_SIGNALS = ("s_norm", "s_bound")
_DEG = math.degrees(1.0)
_UNITS = {"s": "s", "dps": "deg/s", "deg": "deg", "fps": "ft/s", "psf": "lbf/ft^2", "ft": "ft", "g": "g"}


def _state(name: str) -> str:
    """A state's name, also for its measured column (theta_meas -> theta)."""
    return name.removesuffix("_meas")


def export_name(name: str, surfaces: bool = False) -> str:
    """Column name at the user's edge: degrees for angles, deg/s for rates, unit suffix always (also for a
    sensor's measured state: theta_meas -> theta_meas_deg, p_meas -> p_meas_dps). In a history that logs the
    surface positions (`surfaces`), a control is the law's command: elevator -> elevator_cmd_deg, beside
    elevator_pos -> elevator_pos_deg."""
    if name == "t":
        return "t_s"
    if _state(name) in ANGLE_RATE_STATES or name in _RATE_SIGNALS:
        return f"{name}_dps"
    if surfaces and name in _ANGLE_CONTROLS:
        return f"{name}_cmd_deg"
    if _state(name) in ANGLE_STATES or name in _ANGLE_CONTROLS or name.endswith(("_cmd", "_err", "_pos")):
        return f"{name}_deg"
    return name  # already carries its unit: V_fps, qbar_psf, mach, h_ft, nz_g, V_meas_fps, qbar_meas_psf


def internal_name(exported: str) -> str:
    """The inverse of `export_name`."""
    if exported == "t_s":
        return "t"
    base, _, suffix = exported.rpartition("_")
    if suffix == "dps" and (_state(base) in ANGLE_RATE_STATES or base in _RATE_SIGNALS):
        return base
    if suffix == "deg" and base.removesuffix("_cmd") in _ANGLE_CONTROLS:
        return base.removesuffix("_cmd")  # a control's command beside its surface position
    if suffix == "deg" and (_state(base) in ANGLE_STATES or base in _ANGLE_CONTROLS
                            or base.endswith(("_cmd", "_err", "_pos"))):
        return base
    return exported


def export_factor(name: str) -> float:
    """Multiplier from the internal unit to the exported one."""
    return _DEG if export_name(name).endswith(("_deg", "_dps")) else 1.0


def unit_of(exported: str) -> str:
    """Human unit of an exported column, from its suffix ('-' for Mach and anything without one)."""
    return _UNITS.get(exported.rsplit("_", 1)[-1], "-") if "_" in exported else "-"

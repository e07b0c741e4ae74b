"""Internal (rad) signal names to exported names with units, and the conversion factors."""

from __future__ import annotations

import math

__all__ = ["export_name", "export_factor", "unit_of", "ANGLE_RATE_STATES", "ANGLE_STATES"]

ANGLE_RATE_STATES = ("p", "q", "r")
ANGLE_STATES = ("alpha", "beta", "phi", "theta")
_ANGLE_CONTROLS = ("aileron", "rudder", "elevator")
_DEG = math.degrees(1.0)


def export_name(name: str) -> str:
    """Column name at the user's edge: degrees for angles, deg/s for rates, unit suffix always."""
    if name == "t":
        return "t_s"
    if name in ANGLE_RATE_STATES:
        return f"{name}_dps"
    if name in ANGLE_STATES or name in _ANGLE_CONTROLS or name.endswith(("_cmd", "_err")):
        return f"{name}_deg"
    return name  # already carries its unit: V_fps, qbar_psf, mach, h_ft, nz_g


def export_factor(name: str) -> float:
    """Multiplier from the internal unit to the exported one."""
    return _DEG if export_name(name).endswith(("_deg", "_dps")) else 1.0


def unit_of(exported: str) -> str:
    """Human unit of an exported column, from its suffix."""
    suffix = exported.rsplit("_", 1)[-1]
    return {"s": "s", "dps": "deg/s", "deg": "deg", "fps": "ft/s", "psf": "lbf/ft^2", "ft": "ft",
            "g": "g", "mach": "-"}.get(suffix, "-")

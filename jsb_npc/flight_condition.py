"""Flight conditions: the paper's dimensional derivatives at one speed and altitude.

FC1 is loaded from `aircraft_models/fc1.toml`. FC2 (and any other condition, such as the
scheduled law's current one) is derived from FC1 by dynamic-pressure scaling with the same
nondimensional coefficients (Mach effects ignored), see `FlightCondition.rescaled`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from .atmosphere import G0_FPS2, standard_atmosphere
from .toml_io import read_toml, write_toml

__all__ = [
    "FlightCondition",
    "DERIVATIVE_NAMES",
    "QBAR_SCALED",
    "QBAR_OVER_V_SCALED",
    "UNSCALED",
    "AIRCRAFT_MODELS_DIR",
    "load_flight_condition",
    "derive_fc2",
    "FC2_MACH",
    "FC2_ALTITUDE_FT",
    "FC2_HEADER",
    "write_fc2",
]

AIRCRAFT_MODELS_DIR = Path(__file__).resolve().parent.parent / "aircraft_models"

#: static and control moment terms: scale with qbar
QBAR_SCALED = (
    "l_beta", "l_beta_alpha", "l_da", "l_alpha_da", "l_dr",
    "n_beta", "n_da", "n_alpha_da", "n_dr", "mbar_alpha", "mbar_de",
)
#: rate-damping and force terms: scale with qbar / V
QBAR_OVER_V_SCALED = (
    "l_p", "l_q", "l_r", "l_r_alpha", "n_p", "n_p_alpha", "n_r", "n_q", "mbar_q",
    "m_alphadot", "z_alpha", "z_de", "y_beta", "y_da", "y_dr",
)
#: inertia ratios
UNSCALED = ("i1", "i2", "i3")
DERIVATIVE_NAMES = QBAR_SCALED + QBAR_OVER_V_SCALED + UNSCALED

FC2_MACH = 0.7
FC2_ALTITUDE_FT = 0.0


@dataclass(frozen=True)
class FlightCondition:
    """One flight condition: speed, air data, trim angles and the Eq. (26) derivatives.

    Angles in rad, speed in ft/s, dynamic pressure in lbf/ft^2, derivatives in rad and s.
    """

    name: str
    mach: float
    altitude_ft: float
    V_fps: float
    rho_slug_ft3: float
    alpha0_rad: float
    theta0_rad: float
    derivatives: Mapping[str, float]
    g_fps2: float = G0_FPS2
    provenance: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [n for n in DERIVATIVE_NAMES if n not in self.derivatives]
        extra = [n for n in self.derivatives if n not in DERIVATIVE_NAMES]
        if missing or extra:
            raise ValueError(f"flight condition {self.name}: missing derivatives {missing}, unknown {extra}")
        object.__setattr__(self, "derivatives", MappingProxyType(dict(self.derivatives)))
        object.__setattr__(self, "provenance", MappingProxyType(dict(self.provenance)))

    @property
    def qbar_psf(self) -> float:
        """Dynamic pressure 0.5 rho V^2, lbf/ft^2."""
        return 0.5 * self.rho_slug_ft3 * self.V_fps**2

    @property
    def g_over_V(self) -> float:
        """g / V, 1/s."""
        return self.g_fps2 / self.V_fps

    def __getitem__(self, name: str) -> float:
        return self.derivatives[name]

    def derivatives_at(self, V_fps: float, qbar_psf: float) -> dict[str, float]:
        """The derivatives rescaled to V and qbar: moment terms by qbar, rate and force terms by qbar/V."""
        k_qbar = qbar_psf / self.qbar_psf
        k_rate = (qbar_psf / V_fps) / (self.qbar_psf / self.V_fps)
        return {key: value * (k_qbar if key in QBAR_SCALED else k_rate if key in QBAR_OVER_V_SCALED else 1.0)
                for key, value in self.derivatives.items()}

    def rescaled(self, name: str, V_fps: float, qbar_psf: float, **air: float) -> "FlightCondition":
        """The same airplane at speed `V_fps` and dynamic pressure `qbar_psf`.

        Moment terms scale with qbar, rate and force terms with qbar/V, inertia ratios not at all.
        `air` may give mach, altitude_ft and rho_slug_ft3 for the new condition's record.
        """
        if V_fps <= 0.0 or qbar_psf <= 0.0:
            raise ValueError(f"rescaled needs positive V_fps and qbar_psf, got {V_fps}, {qbar_psf}")
        scaled = self.derivatives_at(V_fps, qbar_psf)
        rho = air.get("rho_slug_ft3", 2.0 * qbar_psf / V_fps**2)
        return replace(
            self,
            name=name,
            V_fps=V_fps,
            rho_slug_ft3=rho,
            mach=air.get("mach", math.nan),
            altitude_ft=air.get("altitude_ft", math.nan),
            derivatives=scaled,
            provenance={"derived_from": self.name, "rule": "qbar scaling of moment terms, qbar/V scaling of rate and force terms"},
        )

    def to_dict(self) -> dict:
        """The data-file form of this condition (angles in degrees)."""
        return {
            "name": self.name,
            "mach": self.mach,
            "altitude_ft": self.altitude_ft,
            "alpha0_deg": round(math.degrees(self.alpha0_rad), 12),
            "theta0_deg": round(math.degrees(self.theta0_rad), 12),
            "provenance": dict(self.provenance),
            "derivatives": {k: self.derivatives[k] for k in DERIVATIVE_NAMES},
        }


def _at_standard_air(name: str, mach: float, altitude_ft: float, alpha0_deg: float, theta0_deg: float,
                     derivatives: Mapping[str, float], provenance: Mapping[str, str]) -> FlightCondition:
    air = standard_atmosphere(altitude_ft)
    return FlightCondition(
        name=name,
        mach=mach,
        altitude_ft=altitude_ft,
        V_fps=mach * air.sound_speed_fps,
        rho_slug_ft3=air.density_slug_ft3,
        alpha0_rad=math.radians(alpha0_deg),
        theta0_rad=math.radians(theta0_deg),
        derivatives=derivatives,
        provenance=provenance,
    )


def _from_file(path: Path) -> FlightCondition:
    data = read_toml(path)
    try:
        return _at_standard_air(
            data["name"], float(data["mach"]), float(data["altitude_ft"]), float(data["alpha0_deg"]),
            float(data["theta0_deg"]), {k: float(v) for k, v in data["derivatives"].items()},
            {k: str(v) for k, v in data.get("provenance", {}).items()},
        )
    except KeyError as exc:
        raise ValueError(f"{path}: missing key {exc.args[0]!r}") from None


def derive_fc2(fc1: FlightCondition) -> FlightCondition:
    """FC2 (Mach 0.7, sea level) from FC1 by dynamic-pressure scaling in the standard atmosphere."""
    air = standard_atmosphere(FC2_ALTITUDE_FT)
    V = FC2_MACH * air.sound_speed_fps
    fc2 = fc1.rescaled("FC2", V, 0.5 * air.density_slug_ft3 * V * V, mach=FC2_MACH,
                       altitude_ft=FC2_ALTITUDE_FT, rho_slug_ft3=air.density_slug_ft3)
    provenance = {
        "derived_from": "FC1 (aircraft_models/fc1.toml)",
        "rule": "same nondimensional coefficients, Mach effects ignored: qbar2/qbar1 on l_beta, l_beta_alpha, l_da, "
                "l_alpha_da, l_dr, n_beta, n_da, n_alpha_da, n_dr, mbar_alpha, mbar_de; (qbar2/V2)/(qbar1/V1) on "
                "the rate-damping and force terms; i1, i2, i3 unchanged",
        "status": "RECONSTRUCTION (see fc1.toml); generated by scripts/generate_aircraft.py, do not edit",
    }
    return replace(fc2, provenance=provenance)


FC2_HEADER = ("Flight condition FC2 of the paper: Mach 0.7 at sea level.\n"
              "GENERATED from fc1.toml by jsb_npc.flight_condition.derive_fc2; do not edit by hand.")


def write_fc2(directory: Path = AIRCRAFT_MODELS_DIR) -> Path:
    """Regenerate `fc2.toml` from `fc1.toml` and return its path."""
    fc2 = derive_fc2(_from_file(directory / "fc1.toml"))
    path = directory / "fc2.toml"
    write_toml(path, fc2.to_dict(), header=FC2_HEADER)
    return path


def load_flight_condition(name: str, directory: Path = AIRCRAFT_MODELS_DIR) -> FlightCondition:
    """Load 'FC1' or 'FC2' (case-insensitive) from the data files in `directory`."""
    path = directory / f"{name.lower()}.toml"
    if not path.is_file():
        known = sorted(p.stem.upper() for p in directory.glob("fc*.toml"))
        raise ValueError(f"unknown flight condition {name!r}; known: {', '.join(known)}")
    return _from_file(path)

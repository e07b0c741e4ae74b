"""Flight conditions: the paper's dimensional derivatives at one speed and altitude.

FC1 is loaded from the shipped `aircraft_models/fc1.toml`; FC2 (and any other condition, such as the
scheduled law's current one) is derived from FC1 by dynamic-pressure scaling with the same
nondimensional coefficients (Mach effects ignored), see `FlightCondition.rescaled`. A user's own
condition is a file of the same form, given by its path.
"""

from __future__ import annotations

import functools
import math
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from ..errors import UserError
from .atmosphere import G0_FPS2, standard_atmosphere
from .data import SHIPPED_CONDITIONS, aircraft_models_dir

__all__ = [
    "FlightCondition",
    "FlightConditionError",
    "DERIVATIVE_NAMES",
    "QBAR_SCALED",
    "QBAR_OVER_V_SCALED",
    "UNSCALED",
    "load_flight_condition",
    "flight_condition_from_dict",
    "derive_fc2",
    "shipped_name",
    "FC2_MACH",
    "FC2_ALTITUDE_FT",
    "FC2_HEADER",
]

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
#: what a flight-condition file holds (units are in the key names; derivatives in rad and s)
_FILE_KEYS = ("name", "mach", "altitude_ft", "alpha0_deg", "theta0_deg", "derivatives", "provenance")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


class FlightConditionError(UserError):
    """A flight condition that cannot be loaded: unknown name, or a file that is not a flight-condition file."""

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

    @property
    def key(self) -> tuple:
        """A hashable identity of the condition's content (for caches such as the trim)."""
        return (self.name, self.mach, self.altitude_ft, self.V_fps, self.rho_slug_ft3, self.alpha0_rad,
                self.theta0_rad, self.g_fps2, tuple(self.derivatives[k] for k in DERIVATIVE_NAMES))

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


def _finite(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise FlightConditionError(f"{where}: {key} must be a finite number, got {value!r}")
    return float(value)


def flight_condition_from_dict(data: Mapping[str, Any], where: str = "flight condition") -> FlightCondition:
    """A condition from the data-file form, every key checked (FlightConditionError naming the bad one)."""
    unknown = [k for k in data if k not in _FILE_KEYS]
    missing = [k for k in _FILE_KEYS[:-1] if k not in data]
    if unknown or missing:
        raise FlightConditionError(f"{where}: not a flight-condition file (missing {missing}, unknown {unknown}); "
                                   f"a file needs {', '.join(_FILE_KEYS[:-1])} and may have provenance")
    name = data["name"]
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise FlightConditionError(f"{where}: name {name!r} must be 1-64 letters, digits, '.', '-' or '_'")
    mach = _finite(where, "mach", data["mach"])
    altitude = _finite(where, "altitude_ft", data["altitude_ft"])
    alpha0, theta0 = (_finite(where, k, data[k]) for k in ("alpha0_deg", "theta0_deg"))
    if not 0.05 <= mach <= 5.0:
        raise FlightConditionError(f"{where}: mach {mach} outside 0.05..5")
    if not (abs(alpha0) < 30.0 and abs(theta0) < 60.0):
        raise FlightConditionError(f"{where}: alpha0_deg {alpha0} or theta0_deg {theta0} outside +-30 / +-60 deg")
    table = data["derivatives"]
    if not isinstance(table, Mapping):
        raise FlightConditionError(f"{where}: derivatives must be a table of {len(DERIVATIVE_NAMES)} numbers")
    missing = [n for n in DERIVATIVE_NAMES if n not in table]
    unknown = [n for n in table if n not in DERIVATIVE_NAMES]
    if missing or unknown:
        raise FlightConditionError(f"{where}: derivatives missing {missing}, unknown {unknown}; "
                                   f"needed: {', '.join(DERIVATIVE_NAMES)}")
    derivatives = {k: _finite(where, f"derivatives.{k}", table[k]) for k in DERIVATIVE_NAMES}
    provenance = data.get("provenance", {})
    if not isinstance(provenance, Mapping):
        raise FlightConditionError(f"{where}: provenance must be a table of strings")
    try:
        return _at_standard_air(name, mach, altitude, alpha0, theta0, derivatives,
                                {k: str(v) for k, v in provenance.items()})
    except ValueError as exc:  # the altitude outside the standard atmosphere
        raise FlightConditionError(f"{where}: {exc}") from None


def _read(path: Path, where: str) -> FlightCondition:
    try:
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError) as exc:
        raise FlightConditionError(f"{where}: cannot read {str(path)[:200]!r} as TOML ({type(exc).__name__})") from None
    return flight_condition_from_dict(data, where)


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
              "GENERATED from fc1.toml by jsb_npc.aircraft.flight_condition.derive_fc2; do not edit by hand.")


def shipped_name(name: str) -> str | None:
    """The shipped condition called `name` (case-insensitive), or None."""
    return next((n for n in SHIPPED_CONDITIONS if n.lower() == name.lower()), None)


@functools.cache
def _shipped(path: Path, where: str) -> FlightCondition:
    """A shipped condition, read once per process (FlightCondition is immutable; a scenario asks for it often)."""
    return _read(path, where)


def load_flight_condition(name_or_path: str | Path, directory: Path | None = None,
                          where: str = "flight condition") -> FlightCondition:
    """A shipped condition by name ('FC1', 'FC2', case-insensitive) or a flight-condition file by path.

    Anything else is a FlightConditionError listing the shipped names; a file must parse as a
    flight-condition file (every key, finite numbers).
    """
    text = str(name_or_path)
    shipped = shipped_name(text)
    if shipped is not None:
        return _shipped((directory or aircraft_models_dir()) / f"{shipped.lower()}.toml", where)
    path = Path(text)
    try:
        is_file = path.suffix == ".toml" and path.is_file()
    except (OSError, ValueError):  # a name past the file system's limit, an embedded null byte
        is_file = False
    if not is_file:
        raise FlightConditionError(f"{where}: {text[:200]!r} is neither a shipped flight condition "
                                   f"({', '.join(SHIPPED_CONDITIONS)}) nor an existing .toml flight-condition file")
    return _read(path, f"{where} {text[:200]!r}")

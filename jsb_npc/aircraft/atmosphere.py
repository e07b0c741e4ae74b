"""U.S. Standard Atmosphere 1976, troposphere and lower stratosphere (0 to 65,617 ft), English units.

Altitudes are geometric (as JSBSim's `ic/h-sl-ft`); they are converted to geopotential inside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["AtmosphereState", "standard_atmosphere", "G0_FPS2"]

G0_FPS2 = 32.174  # standard gravity, ft/s^2
_R_AIR = 1716.49  # gas constant of air, ft*lbf/(slug*R)
_GAMMA = 1.4
_T0_R = 518.67  # sea-level temperature, Rankine
_P0_PSF = 2116.22  # sea-level pressure, lbf/ft^2
_LAPSE_R_PER_FT = 0.00356616  # troposphere lapse rate
_TROPOPAUSE_FT = 36089.24
_TOP_FT = 65616.8
_EARTH_RADIUS_FT = 20855531.5  # for the geometric -> geopotential conversion


@dataclass(frozen=True)
class AtmosphereState:
    """Air at one geometric altitude."""

    altitude_ft: float
    temperature_R: float
    pressure_psf: float
    density_slug_ft3: float
    sound_speed_fps: float


def standard_atmosphere(altitude_ft: float) -> AtmosphereState:
    """Temperature, pressure, density and speed of sound at geometric `altitude_ft`."""
    geopotential_ft = _EARTH_RADIUS_FT * altitude_ft / (_EARTH_RADIUS_FT + altitude_ft)
    if not 0.0 <= geopotential_ft <= _TOP_FT:
        raise ValueError(f"altitude_ft={altitude_ft} is outside the modelled range 0..{_TOP_FT:.0f} ft")
    exponent = G0_FPS2 / (_R_AIR * _LAPSE_R_PER_FT)
    if geopotential_ft <= _TROPOPAUSE_FT:
        temperature = _T0_R - _LAPSE_R_PER_FT * geopotential_ft
        pressure = _P0_PSF * (temperature / _T0_R) ** exponent
    else:
        temperature = _T0_R - _LAPSE_R_PER_FT * _TROPOPAUSE_FT
        p_tropopause = _P0_PSF * (temperature / _T0_R) ** exponent
        pressure = p_tropopause * math.exp(-G0_FPS2 * (geopotential_ft - _TROPOPAUSE_FT) / (_R_AIR * temperature))
    density = pressure / (_R_AIR * temperature)
    return AtmosphereState(
        altitude_ft=altitude_ft,
        temperature_R=temperature,
        pressure_psf=pressure,
        density_slug_ft3=density,
        sound_speed_fps=math.sqrt(_GAMMA * _R_AIR * temperature),
    )

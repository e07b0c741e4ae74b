"""Level-flight trim of any JSBSim aircraft (the project's own, by least squares): angle of attack, the
mapped elevator and, when the aircraft has engines, the throttle, on u', w', q' at the condition's speed.

Each trial point is the plant's own reset there (a fresh FGFDMExec, engines at their steady state,
derivatives refreshed), so a run starts exactly where the trim converged. The lateral accelerations
v', p', r' at the trim (zero for a symmetric aircraft) are reported and checked too. Trims are cached per
process and on disk (`plants.trim_cache`), keyed by the aircraft (and a hash of its files), its control map and
settings, the condition and the step.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..aircraft.atmosphere import G0_FPS2, standard_atmosphere
from .aircraft_files import ControlChannel
from .base import PlantError
from .jsbsim_aircraft import AircraftTrim, JSBSimAircraftPlant, jsbsim
from .trim_cache import cached_on_disk

__all__ = ["AircraftTrimError", "trim_aircraft", "TRIM_TOLERANCE", "LATERAL_TOLERANCE"]

#: the worst of |u'|/g, |w'|/g and 10 |q'| (rad/s^2) a trim must reach (as jsbsim-full's)
TRIM_TOLERANCE = 1e-6
#: the worst of |v'|/g, |p'| and |r'| (rad/s^2) accepted at the symmetric trim
LATERAL_TOLERANCE = 1e-5
_CACHE: dict[tuple, AircraftTrim] = {}


class AircraftTrimError(PlantError):
    """No level-flight trim at the requested condition."""


def trim_aircraft(aircraft: str, directory: Path, controls: Sequence[ControlChannel], settings: Mapping[str, float],
                  mach: float, altitude_ft: float, dt_s: float, speed_factor: float = 1.0) -> AircraftTrim:
    """The level-flight trim at Mach `mach` (times `speed_factor`) and `altitude_ft` (cached)."""
    key = (aircraft, str(directory), tuple(controls), tuple(sorted(settings.items())), float(mach), float(altitude_ft),
           float(dt_s), float(speed_factor))
    if key not in _CACHE:
        _CACHE[key] = cached_on_disk(
            key + (_aircraft_digest(Path(directory), aircraft), jsbsim.__version__),
            lambda: _solve(aircraft, Path(directory), tuple(controls), dict(settings), float(mach), float(altitude_ft),
                           float(dt_s), float(speed_factor)),
            lambda stored: AircraftTrim(**{**stored, "controls": tuple(stored["controls"])}))
    return _CACHE[key]


def _aircraft_digest(directory: Path, aircraft: str) -> str:
    """A hash of the aircraft's own files (its folder under `directory`): an edited aircraft trims again. Engines
    and systems come from the jsbsim package, whose version is in the key."""
    digest = hashlib.sha256()
    folder = directory / aircraft
    for path in sorted(p for p in folder.rglob("*") if p.is_file()) if folder.is_dir() else ():
        digest.update(str(path.relative_to(folder)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:24]


def _solve(aircraft: str, directory: Path, controls: tuple[ControlChannel, ...], settings: dict, mach: float,
           altitude_ft: float, dt_s: float, speed_factor: float) -> AircraftTrim:
    from scipy.optimize import least_squares  # here: a run whose trim is cached skips importing it (0.45 s)

    V = mach * standard_atmosphere(altitude_ft).sound_speed_fps * speed_factor
    where = (f"{aircraft} at Mach {mach:g} x {speed_factor:g}, {altitude_ft:g} ft (V = {V:.1f} ft/s)" if speed_factor != 1.0
             else f"{aircraft} at Mach {mach:g}, {altitude_ft:g} ft (V = {V:.1f} ft/s)")
    elevator = controls[2]
    lo_e = elevator.low if math.isfinite(elevator.low) else -1.0
    hi_e = elevator.high if math.isfinite(elevator.high) else 1.0

    def trial(z: np.ndarray) -> AircraftTrim:
        alpha, e = float(z[0]), float(z[1])
        throttle = float(z[2]) if len(z) > 2 else None
        return AircraftTrim(aircraft, mach, altitude_ft, V, alpha, alpha, (0.0, 0.0, e), throttle)

    def evaluate(z: np.ndarray) -> tuple[dict, float]:
        plant = JSBSimAircraftPlant(aircraft, directory, trial(z), dt_s, controls=controls, settings=settings)
        rates = plant.probe(plant.trim_state())
        return rates, plant.thrust_lbf()

    probe_plant = JSBSimAircraftPlant(aircraft, directory, trial(np.array([0.0, 0.0])), dt_s, controls=controls,
                                      settings=settings)
    probe_plant.reset(probe_plant.trim_state())
    engines = probe_plant.n_engines > 0

    def residual(z: np.ndarray) -> np.ndarray:
        rates, _ = evaluate(z)
        r = [rates["udot"] / G0_FPS2, rates["wdot"] / G0_FPS2, 10.0 * rates["qdot"]]
        return np.array(r if engines else r[1:])

    x0 = [math.radians(2.0), 0.5 * (lo_e + hi_e) if math.isfinite(elevator.low) and math.isfinite(elevator.high) else 0.0]
    lower, upper = [math.radians(-10.0), lo_e], [math.radians(30.0), hi_e]
    scale = [0.01, 0.01 * (hi_e - lo_e)]
    if engines:
        x0.append(0.5), lower.append(0.0), upper.append(1.0), scale.append(0.1)
    try:
        solution = least_squares(residual, x0=x0, bounds=(lower, upper), x_scale=scale, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    except (ArithmeticError, ValueError) as exc:
        raise AircraftTrimError(f"no level-flight trim for {where}: the search failed ({type(exc).__name__})") from None
    rates, thrust = evaluate(solution.x)
    residuals = {"udot_g": rates["udot"] / G0_FPS2, "wdot_g": rates["wdot"] / G0_FPS2, "qdot_rad_s2": rates["qdot"],
                 "vdot_g": rates["vdot"] / G0_FPS2, "pdot_rad_s2": rates["pdot"], "rdot_rad_s2": rates["rdot"]}
    worst = max(abs(residuals["udot_g"]), abs(residuals["wdot_g"]), 10.0 * abs(residuals["qdot_rad_s2"]))
    t = trial(solution.x)
    found = (f"alpha {math.degrees(t.alpha_rad):.2f} deg, {elevator.property} {t.controls[2]:.4g}"
             + (f", throttle {t.throttle:.3f}" if engines else ", no engines"))
    if not worst <= TRIM_TOLERANCE:
        unpowered = "" if engines else "; without an engine nothing balances the drag in level flight"
        raise AircraftTrimError(f"no level-flight trim for {where}: residual {worst:.2g} (u'/g, w'/g, 10 q') at "
                                f"{found}{unpowered}")
    lateral = max(abs(residuals["vdot_g"]), abs(residuals["pdot_rad_s2"]), abs(residuals["rdot_rad_s2"]))
    if not lateral <= LATERAL_TOLERANCE:
        raise AircraftTrimError(f"no symmetric level-flight trim for {where}: lateral residual {lateral:.2g} "
                                f"(v'/g, p', r') at {found}; the trim holds the aileron and rudder at zero")
    return AircraftTrim(aircraft, mach, altitude_ft, V, t.alpha_rad, t.theta_rad, t.controls, t.throttle, thrust,
                        residuals)

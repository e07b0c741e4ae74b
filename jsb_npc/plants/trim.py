"""Level-flight trim of `jsbsim-full`: angle of attack, elevator and throttle by least squares on u', w', q'.

Each trial point is evaluated by resetting the plant itself there, so a run starts exactly where the
trim converged (engines at their steady state, derivatives refreshed). Trims are cached in memory and on
disk (`$XDG_CACHE_HOME/jsb-npc/trim/`, one JSON file per trim, written atomically), keyed by the flight
condition's content, the options (the derivative scales and mass offsets among them: the trim is solved on the aircraft
the run flies) and the package's code fingerprint: a trim is solved once per machine,
and a changed aircraft or code solves it again. The stored numbers are the solver's, bit for bit.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..aircraft.atmosphere import G0_FPS2
from ..aircraft.flight_condition import FlightCondition
from ..aircraft.full_xml import NOMINAL_MASS, MassOffsets
from .base import PlantError
from .jsbsim_full import ACCELERATION_PROPERTIES, THRUST_PROPERTIES, FullJSBSimPlant, TrimPoint
from .trim_cache import cached_on_disk

__all__ = ["TrimError", "trim_level_flight"]

_CACHE: dict[tuple, TrimPoint] = {}


class TrimError(PlantError):
    """No level-flight trim at the requested condition."""


def trim_level_flight(fc: FlightCondition, V_fps: float, stall: bool, actuators: Mapping[str, tuple[float, float, float]],
                      dt_s: float, scales: Mapping[str, float] | None = None, mass: MassOffsets = NOMINAL_MASS) -> TrimPoint:
    """The level-flight trim of jsbsim-full at `fc`'s altitude and speed `V_fps` (cached in memory and on disk), with
    derivative `scales` and mass properties `mass` (FullJSBSimPlant's)."""
    scales = {k: float(v) for k, v in (scales or {}).items()}
    key = (fc.key, float(V_fps), bool(stall), tuple(sorted((k, tuple(v)) for k, v in actuators.items())), float(dt_s),
           tuple(sorted(scales.items())), mass)
    if key in _CACHE:
        return _CACHE[key]
    trim = cached_on_disk(key, lambda: _solve(fc, float(V_fps), bool(stall), dict(actuators), float(dt_s), scales, mass),
                          lambda stored: TrimPoint(**stored))
    _CACHE[key] = trim
    return trim


def _solve(fc: FlightCondition, V_fps: float, stall: bool, actuators: dict, dt_s: float, scales: dict,
           mass: MassOffsets) -> TrimPoint:
    from scipy.optimize import least_squares  # here: a run whose trim is cached skips importing it (0.45 s)

    lo, hi = (math.radians(v) for v in actuators["elevator"][:2])
    thrust = [math.nan]

    def residual(z: np.ndarray) -> np.ndarray:
        """u', w', q' right after the plant's own reset at the trial point (the state a run starts from)."""
        alpha, elevator, throttle = z
        trial = TrimPoint(fc.name, V_fps, fc.altitude_ft, alpha, elevator, throttle, math.nan, math.nan)
        plant = FullJSBSimPlant(fc, trial, dt_s, stall=stall, actuators=actuators, scales=scales, mass=mass)
        plant.reset(plant.trim_state())
        udot, wdot, qdot = (plant.property(n) for n in ACCELERATION_PROPERTIES)
        thrust[0] = sum(plant.property(n) for n in THRUST_PROPERTIES)
        return np.array([udot / G0_FPS2, wdot / G0_FPS2, 10.0 * qdot])

    solution = least_squares(residual, x0=[fc.alpha0_rad, 0.0, 0.6],
                             bounds=([math.radians(-5.0), lo, 0.0], [math.radians(25.0), hi, 0.99]),
                             x_scale=[0.01, 0.01, 0.1], xtol=1e-14, ftol=1e-14, gtol=1e-14)
    worst = float(np.max(np.abs(residual(solution.x))))
    alpha, elevator, throttle = solution.x
    if worst > 1e-6:
        variant = "".join(f", {k} x {v:g}" for k, v in sorted(scales.items())) + ("" if mass.nominal else f", {mass}")
        raise TrimError(f"no level-flight trim for jsbsim-full at {fc.name} ({fc.altitude_ft:g} ft, V = {V_fps:.1f} ft/s, "
                        f"stall={stall}{variant}): residual {worst:.2g} with throttle {throttle:.3f} (allowed 0..0.99, no "
                        f"afterburner), alpha {math.degrees(alpha):.2f} deg, elevator {math.degrees(elevator):.2f} deg")
    return TrimPoint(fc.name, V_fps, fc.altitude_ft, float(alpha), float(elevator), float(throttle),
                     float(thrust[0]), worst)

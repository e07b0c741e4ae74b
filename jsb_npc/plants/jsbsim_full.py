"""The full-nonlinear, variable-speed JSBSim aircraft (`jsbsim-full`): trim, throttle policies, actuators.

The plant starts trimmed for level flight at its flight condition's altitude and at
V = (1 + speed_offset_pct / 100) V_fc. The controller's u is the deviation from the trim surface
positions (as in the paper, where u = 0 at trim); the surfaces move through JSBSim actuators with
position and rate limits. No zero-length refresh step here: it would advance the rate-limited
actuators a second time per frame (measured), so the surfaces respond one frame (1 ms) after the
command, like a sampled servo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares

from ..flight_condition import FlightCondition, load_flight_condition
from ..jsbsim_full_xml import (COMMAND_PROPERTIES, FULL_AIRCRAFT, STALL_PROPERTY, THROTTLE_PROPERTIES,
                               actuator_properties)
from ..jsbsim_xml import load_airframe
from ..model import CONTROL_NAMES
from .base import PlantError
from .jsbsim_plant import JSBSimPlant

__all__ = ["FullJSBSimPlant", "TrimPoint", "TrimError", "trim_level_flight", "make_full_plant", "THROTTLE_POLICIES"]

THROTTLE_POLICIES = ("trim", "idle", "full", "speed-hold")
#: speed hold: throttle = trim + KP e + KI int(e), e = (V_ref - V) / V_ref
SPEED_HOLD_KP = 5.0
SPEED_HOLD_KI = 2.0  # 1/s
_ACCELERATIONS = ("accelerations/udot-ft_sec2", "accelerations/wdot-ft_sec2", "accelerations/qdot-rad_sec2")
_THRUST = ("propulsion/engine[0]/thrust-lbs", "propulsion/engine[1]/thrust-lbs")


class TrimError(PlantError):
    """No level-flight trim at the requested condition."""


@dataclass(frozen=True)
class TrimPoint:
    """Level-flight equilibrium: angle of attack and elevator (rad), throttle (0..1), thrust (lbf)."""

    condition: str
    V_fps: float
    altitude_ft: float
    alpha_rad: float
    elevator_rad: float
    throttle: float
    thrust_lbf: float
    residual: float


def _actuator_settings(actuators: Mapping[str, tuple[float, float, float]]) -> dict[str, float]:
    """{property: value} for (min_deg, max_deg, rate_dps) per control."""
    settings = {}
    for control, (lo, hi, rate) in actuators.items():
        names = actuator_properties(control)
        settings.update(zip(names, (math.radians(lo), math.radians(hi), math.radians(rate))))
    return settings


def default_actuators() -> dict[str, tuple[float, float, float]]:
    """(min_deg, max_deg, rate_dps) per control from airframe.toml [actuators]."""
    a = load_airframe()["actuators"]
    return {c: (a[f"{c}_min_deg"], a[f"{c}_max_deg"], a[f"{c}_rate_dps"]) for c in CONTROL_NAMES}


class FullJSBSimPlant(JSBSimPlant):
    """jsbsim-full at flight condition `fc` with a throttle policy and configurable actuators."""

    extra_properties = THROTTLE_PROPERTIES + _ACCELERATIONS + _THRUST

    def __init__(self, fc: FlightCondition, dt_s: float = 0.001, *, speed_offset_pct: float = 0.0,
                 throttle: str = "trim", stall: bool = False,
                 actuators: Mapping[str, tuple[float, float, float]] | None = None,
                 trim: TrimPoint | None = None) -> None:
        if throttle not in THROTTLE_POLICIES:
            raise PlantError(f"throttle {throttle!r}: allowed {', '.join(THROTTLE_POLICIES)}")
        self.actuators = dict(actuators or default_actuators())
        settings = {STALL_PROPERTY: 1.0 if stall else 0.0, **_actuator_settings(self.actuators)}
        super().__init__(FULL_AIRCRAFT, fc, dt_s, model_name="jsbsim-full", control_properties=COMMAND_PROPERTIES,
                         settings=settings, refresh_derivatives=False)
        self.throttle_policy = throttle
        self.stall = bool(stall)
        V = fc.V_fps * (1.0 + float(speed_offset_pct) / 100.0)
        self.trim = trim or trim_level_flight(fc.name, V, self.stall, tuple(sorted(self.actuators.items())), self.dt_s)

    def speed_altitude(self) -> tuple[float, float]:
        return self.trim.V_fps, self.fc.altitude_ft

    def trim_state(self) -> tuple[float, ...]:
        """Level flight: theta = alpha = trim alpha."""
        a = self.trim.alpha_rad
        return (0.0, 0.0, 0.0, a, 0.0, 0.0, a)

    @property
    def trim_surfaces(self) -> tuple[float, float, float]:
        """Aileron, rudder and elevator at trim (rad): u = 0 holds them."""
        return (0.0, 0.0, self.trim.elevator_rad)

    def _before_ic(self, node) -> None:
        for n, value in zip(self._control_nodes, self.trim_surfaces):
            n.set_double_value(value)
        self._set_throttle(self.trim.throttle)

    def _after_ic(self, fdm, node) -> None:
        propulsion = fdm.get_propulsion()
        propulsion.init_running(-1)
        propulsion.get_steady_state()
        fdm.suspend_integration()  # derivatives with the engines at their steady state, as in the trim
        fdm.run()
        fdm.resume_integration()
        self._V_ref = self.trim.V_fps
        self._integral = 0.0
        self._vt = self._air_nodes[0]
        self._set_throttle({"trim": self.trim.throttle, "idle": 0.0, "full": 1.0,
                            "speed-hold": self.trim.throttle}[self.throttle_policy])

    def _set_throttle(self, value: float) -> None:
        for name in THROTTLE_PROPERTIES:
            self._extra_nodes[name].set_double_value(value)

    def step(self, u: Sequence[float], n_steps: int) -> None:
        for n, trim, value in zip(self._control_nodes, self.trim_surfaces, u):
            n.set_double_value(trim + value)
        run = self.fdm.run
        if self.throttle_policy != "speed-hold":
            for _ in range(n_steps):
                run()
        else:
            for _ in range(n_steps):
                error = (self._V_ref - self._vt.get_double_value()) / self._V_ref
                command = self.trim.throttle + SPEED_HOLD_KP * error + SPEED_HOLD_KI * self._integral
                if 0.0 < command < 1.0:  # integrate only when not saturated (anti-windup)
                    self._integral += error * self.dt_s
                self._set_throttle(min(max(command, 0.0), 1.0))
                run()
        self._unwrap_phi()

    def control_limits_rad(self) -> tuple[tuple[float, float], ...]:
        """Actuator position limits as bounds on u (deviation from trim), rad."""
        return tuple((math.radians(self.actuators[c][0]) - t, math.radians(self.actuators[c][1]) - t)
                     for c, t in zip(CONTROL_NAMES, self.trim_surfaces))

    def throttle(self) -> float:
        """Current throttle command (0..1)."""
        return self._extra_nodes[THROTTLE_PROPERTIES[0]].get_double_value()


@lru_cache(maxsize=64)
def trim_level_flight(condition: str, V_fps: float, stall: bool, actuators: tuple, dt_s: float) -> TrimPoint:
    """Level-flight trim of jsbsim-full (alpha, elevator, throttle) by least squares on u', w', q'.

    Each trial point is evaluated by resetting the plant itself there, so a run starts exactly where the
    trim converged (engines at their steady state, derivatives refreshed).
    """
    fc = load_flight_condition(condition)
    lo, hi = (math.radians(v) for v in dict(actuators)["elevator"][:2])

    def residual(z: np.ndarray) -> np.ndarray:
        """u', w', q' right after the plant's own reset at the trial point (the state a run starts from)."""
        alpha, elevator, throttle = z
        trial = TrimPoint(condition, V_fps, fc.altitude_ft, alpha, elevator, throttle, math.nan, math.nan)
        plant = FullJSBSimPlant(fc, dt_s, stall=stall, actuators=dict(actuators), trim=trial)
        plant.reset(plant.trim_state())
        udot, wdot, qdot = (plant.property(n) for n in _ACCELERATIONS)
        residual.thrust = sum(plant.property(n) for n in _THRUST)
        return np.array([udot / 32.174, wdot / 32.174, 10.0 * qdot])

    solution = least_squares(residual, x0=[fc.alpha0_rad, 0.0, 0.6],
                             bounds=([math.radians(-5.0), lo, 0.0], [math.radians(25.0), hi, 0.99]),
                             x_scale=[0.01, 0.01, 0.1], xtol=1e-14, ftol=1e-14, gtol=1e-14)
    worst = float(np.max(np.abs(residual(solution.x))))
    alpha, elevator, throttle = solution.x
    if worst > 1e-6:
        raise TrimError(f"no level-flight trim for jsbsim-full at {condition} ({fc.altitude_ft:g} ft, V = {V_fps:.1f} ft/s, "
                        f"stall={stall}): residual {worst:.2g} with throttle {throttle:.3f} (allowed 0..0.99, no "
                        f"afterburner), alpha {math.degrees(alpha):.2f} deg, elevator {math.degrees(elevator):.2f} deg")
    return TrimPoint(condition, V_fps, fc.altitude_ft, float(alpha), float(elevator), float(throttle),
                     float(residual.thrust), worst)


def make_full_plant(scenario, fc: FlightCondition) -> FullJSBSimPlant:
    """jsbsim-full from a scenario's [plant] block."""
    p = scenario.plant
    actuators = default_actuators()
    for control, (lo, hi) in p.actuator_limits_deg.items():
        actuators[control] = (lo, hi, actuators[control][2])
    for control, rate in p.actuator_rates_dps.items():
        actuators[control] = (actuators[control][0], actuators[control][1], rate)
    return FullJSBSimPlant(fc, scenario.timing.plant_dt_s, speed_offset_pct=p.speed_offset_pct,
                           throttle=p.throttle, stall=p.stall, actuators=actuators)
